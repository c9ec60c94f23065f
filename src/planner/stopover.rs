//! The order in which to visit stopovers: start -> stops -> goal, shortest in total.
//!
//! Exact (Held-Karp dynamic programming over subsets) for up to [`EXACT_LIMIT`]
//! stops; beyond that, nearest neighbour improved by 2-opt.
//!
//! ```
//! use tomstar::planner::stopover::visiting_order;
//! // Points on a line: start 0, stops at 3 and 1, goal at 4.
//! let x = [0.0, 3.0, 1.0, 4.0];
//! let d: Vec<Vec<f64>> = x.iter().map(|a| x.iter().map(|b| f64::abs(a - b)).collect()).collect();
//! assert_eq!(visiting_order(&d), Some(vec![2, 1]));
//! ```

/// Up to this many stops the order is exact.
pub const EXACT_LIMIT: usize = 12;

/// Given pairwise distances between points `0` (start), `1..=k` (stops) and `k+1`
/// (goal), the stops in visiting order. `None` if some stop cannot be reached.
pub fn visiting_order(dist: &[Vec<f64>]) -> Option<Vec<usize>> {
    let n = dist.len();
    if n < 2 {
        return None;
    }
    let k = n - 2;
    let goal = n - 1;
    let order = if k <= EXACT_LIMIT {
        held_karp(dist, k)
    } else {
        two_opt(dist, nearest_neighbour(dist, k))
    };
    let total = tour_length(dist, &order);
    total
        .is_finite()
        .then_some(order)
        .filter(|o| o.len() == k && (k > 0 || dist[0][goal].is_finite()))
}

/// Length of start -> order -> goal.
pub fn tour_length(dist: &[Vec<f64>], order: &[usize]) -> f64 {
    let goal = dist.len() - 1;
    let mut prev = 0;
    let mut total = 0.0;
    for &s in order {
        total += dist[prev][s];
        prev = s;
    }
    total + dist[prev][goal]
}

fn held_karp(dist: &[Vec<f64>], k: usize) -> Vec<usize> {
    if k == 0 {
        return Vec::new();
    }
    let full = 1usize << k;
    // best[mask * k + j]: shortest start -> (stops in mask) ending at stop j.
    let mut best = vec![f64::INFINITY; full * k];
    let mut from = vec![usize::MAX; full * k];
    for j in 0..k {
        best[(1 << j) * k + j] = dist[0][j + 1];
    }
    for mask in 1..full {
        for j in 0..k {
            let cur = best[mask * k + j];
            if mask & (1 << j) == 0 || !cur.is_finite() {
                continue;
            }
            for t in 0..k {
                if mask & (1 << t) != 0 {
                    continue;
                }
                let next = mask | (1 << t);
                let cand = cur + dist[j + 1][t + 1];
                if cand < best[next * k + t] {
                    best[next * k + t] = cand;
                    from[next * k + t] = j;
                }
            }
        }
    }
    let goal = k + 1;
    let last_mask = full - 1;
    let mut last = 0;
    let mut best_total = f64::INFINITY;
    for j in 0..k {
        let t = best[last_mask * k + j] + dist[j + 1][goal];
        if t < best_total {
            best_total = t;
            last = j;
        }
    }
    let mut order = Vec::with_capacity(k);
    let mut mask = last_mask;
    let mut j = last;
    loop {
        order.push(j + 1);
        let prev = from[mask * k + j];
        mask &= !(1 << j);
        if prev == usize::MAX {
            break;
        }
        j = prev;
    }
    order.reverse();
    order
}

fn nearest_neighbour(dist: &[Vec<f64>], k: usize) -> Vec<usize> {
    let mut left: Vec<usize> = (1..=k).collect();
    let mut order = Vec::with_capacity(k);
    let mut at = 0;
    while !left.is_empty() {
        let (pos, _) = left
            .iter()
            .enumerate()
            .fold((0, f64::INFINITY), |acc, (p, &s)| {
                if dist[at][s] < acc.1 {
                    (p, dist[at][s])
                } else {
                    acc
                }
            });
        at = left.swap_remove(pos);
        order.push(at);
    }
    order
}

fn two_opt(dist: &[Vec<f64>], mut order: Vec<usize>) -> Vec<usize> {
    let mut improved = true;
    while improved {
        improved = false;
        for i in 0..order.len() {
            for j in i + 1..order.len() {
                let before = tour_length(dist, &order);
                order[i..=j].reverse();
                if tour_length(dist, &order) + 1e-12 < before {
                    improved = true;
                } else {
                    order[i..=j].reverse();
                }
            }
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(x: &[f64]) -> Vec<Vec<f64>> {
        x.iter()
            .map(|a| x.iter().map(|b| (a - b).abs()).collect())
            .collect()
    }

    #[test]
    fn exact_order_on_a_line() {
        let d = line(&[0.0, 5.0, 2.0, 9.0, 7.0, 10.0]);
        assert_eq!(visiting_order(&d), Some(vec![2, 1, 4, 3]));
        assert_eq!(tour_length(&d, &[2, 1, 4, 3]), 10.0);
    }

    #[test]
    fn heuristic_order_beyond_the_exact_limit() {
        let xs: Vec<f64> = (0..EXACT_LIMIT + 4)
            .map(|i| ((i * 7) % 17) as f64)
            .collect();
        let mut x = vec![-1.0];
        x.extend(xs);
        x.push(20.0);
        let d = line(&x);
        let o = visiting_order(&d).unwrap();
        assert_eq!(tour_length(&d, &o), 21.0);
    }

    #[test]
    fn unreachable_stop() {
        let mut d = line(&[0.0, 1.0, 2.0]);
        d[0][1] = f64::INFINITY;
        d[1][0] = f64::INFINITY;
        d[1][2] = f64::INFINITY;
        d[2][1] = f64::INFINITY;
        assert_eq!(visiting_order(&d), None);
    }
}
