//! Terrain costs and the robot's clearance: what a map's ground costs to cross
//! and how close to an obstacle the robot's centre may come.
//!
//! The rules, the one definition every planner, the checker and the editor use:
//!
//! - **Cost.** Each traversable cell has a cost `c >= 1` (1 = plain floor).
//!   A step from `a` to `b` costs its length (1 or sqrt 2) times
//!   `(c(a) + c(b)) / 2`. With every cost 1 a path's cost is its length.
//! - **Clearance** (hard): with the robot's radius `R` in cells (a real `>= 0`),
//!   a free cell whose centre lies within Euclidean distance `<= R` of the
//!   centre of an obstacle cell is blocked (the map's border is not an
//!   obstacle). `R = 0` blocks nothing.
//! - **Inflation** (soft, after Nav2's inflation layer, `inflation_radius` and
//!   `cost_scaling_factor`): a passable cell at distance `d` from the nearest
//!   obstacle centre, with `R < d <= radius`, costs
//!   `c + INFLATION_PEAK * exp(-scale * (d - R))` instead of `c`.
//!   [`INFLATION_PEAK`] = 4 puts the cell at the edge of the cleared zone at
//!   five times plain floor, as NavFn's `50 + 0.8 * 252` against its neutral
//!   cost 50.
//!
//! ```
//! use tomstar::map::{Cell, Map};
//! use tomstar::terrain::Terrain;
//!
//! let mut map = Map::new(1, 5);
//! map.set((0, 0), Cell::Obstacle);
//! map.set_terrain(Terrain { clearance: 1.5, ..Terrain::default() })?;
//! let field = map.terrain().field(&map);
//! // (0, 1) is 1 from the obstacle: cleared; (0, 2) is 2 away: free.
//! assert_eq!(field.blocked, vec![true, true, false, false, false]);
//! assert!(field.costs.is_none()); // no costs: uniform
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use crate::map::terrain::{
    INFLATION_PEAK, Inflation, MAX_COST, Terrain, TerrainError, valid_cost,
};
use crate::map::{Cell, Map};

/// What the planners see of a terrain on one map: the cells the clearance
/// blocks and the cost of every cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Passable cells the clearance blocks, row-major (obstacles are `true` too).
    pub blocked: Vec<bool>,
    /// Cost per cell (terrain plus inflation), `None` when every passable cell costs 1.
    pub costs: Option<Vec<f32>>,
    /// The least cost of a passable, unblocked cell (1 when there is none).
    pub least: f64,
}

impl Terrain {
    /// The blocked cells and the cost of every cell on `map` (whose terrain
    /// this is, validated).
    pub fn field(&self, map: &Map) -> Field {
        let cells = map.cells();
        let n = cells.len();
        let mut blocked: Vec<bool> = cells.iter().map(|&c| c == Cell::Obstacle).collect();
        let reach = self
            .inflation
            .map_or(self.clearance, |i| i.radius.max(self.clearance));
        let dist2 = (reach > 0.0).then(|| obstacle_distance2(map));
        if let Some(d2) = &dist2 {
            let r2 = self.clearance * self.clearance;
            for (b, &d) in blocked.iter_mut().zip(d2) {
                if d <= r2 {
                    *b = true;
                }
            }
        }
        let mut costs: Option<Vec<f32>> = self.costs.clone();
        if let (Some(inf), Some(d2)) = (self.inflation, &dist2) {
            let c = costs.get_or_insert_with(|| vec![1.0; n]);
            for i in 0..n {
                if !blocked[i] && d2[i].is_finite() {
                    let extra = inf.extra(d2[i].sqrt(), self.clearance);
                    if extra > 0.0 {
                        c[i] = (f64::from(c[i]) + extra) as f32;
                    }
                }
            }
        }
        let mut least = f64::INFINITY;
        if let Some(c) = &costs {
            for i in 0..n {
                if !blocked[i] {
                    least = least.min(f64::from(c[i]));
                }
            }
            // Every cost 1 on the passable cells: the uniform fast path.
            if (0..n).all(|i| blocked[i] || c[i] == 1.0) {
                costs = None;
            }
        }
        Field {
            blocked,
            costs,
            least: if least.is_finite() { least } else { 1.0 },
        }
    }
}

/// Squared Euclidean distance from every cell centre to the nearest obstacle
/// cell centre (infinite on a map without obstacles): Felzenszwalb and
/// Huttenlocher's exact transform, one pass down the columns, one along the rows.
pub fn obstacle_distance2(map: &Map) -> Vec<f64> {
    let (rows, cols) = (map.rows(), map.cols());
    // A large finite stand-in for "no obstacle" keeps the parabola arithmetic finite.
    const FAR: f64 = 1e30;
    let mut d: Vec<f64> = map
        .cells()
        .iter()
        .map(|&c| if c == Cell::Obstacle { 0.0 } else { FAR })
        .collect();
    let mut f = Vec::new();
    let mut out = Vec::new();
    let mut v = Vec::new();
    let mut z = Vec::new();
    for c in 0..cols {
        f.clear();
        f.extend((0..rows).map(|r| d[r * cols + c]));
        transform_1d(&f, &mut out, &mut v, &mut z);
        for r in 0..rows {
            d[r * cols + c] = out[r];
        }
    }
    for r in 0..rows {
        f.clear();
        f.extend_from_slice(&d[r * cols..(r + 1) * cols]);
        transform_1d(&f, &mut out, &mut v, &mut z);
        d[r * cols..(r + 1) * cols].copy_from_slice(&out);
    }
    for x in d.iter_mut() {
        if *x >= FAR * 0.5 {
            *x = f64::INFINITY;
        }
    }
    d
}

/// The 1D squared distance transform of `f` (the lower envelope of parabolas).
fn transform_1d(f: &[f64], out: &mut Vec<f64>, v: &mut Vec<usize>, z: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, 0.0);
    if n == 0 {
        return;
    }
    v.clear();
    v.resize(n, 0);
    z.clear();
    z.resize(n + 1, 0.0);
    let mut k = 0usize;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let meet = |q: usize, p: usize| {
        ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64)
    };
    for q in 1..n {
        let mut s = meet(q, v[k]);
        // z[0] is minus infinity, so k never goes below 0.
        while s <= z[k] {
            k -= 1;
            s = meet(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    let mut k = 0usize;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *o = dq * dq + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the nearest obstacle centre by trying every obstacle.
    fn brute(map: &Map) -> Vec<f64> {
        let obstacles = map.find(Cell::Obstacle);
        (0..map.cells().len())
            .map(|i| {
                let (r, c) = map.pos(i);
                obstacles
                    .iter()
                    .map(|&(a, b)| {
                        let (dr, dc) = (r as f64 - a as f64, c as f64 - b as f64);
                        dr * dr + dc * dc
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    #[test]
    fn the_distance_transform_is_exact() {
        for seed in 0..40 {
            let (r, c) = (1 + (seed % 9) as usize, 1 + (seed % 13) as usize);
            let m = Map::random(r, c, 0.15 * (seed % 4) as f64, seed);
            assert_eq!(obstacle_distance2(&m), brute(&m), "seed {seed}");
        }
    }

    #[test]
    fn clearance_blocks_within_r_and_inflation_falls_off() {
        let mut m = Map::new(1, 6);
        m.set((0, 0), Cell::Obstacle);
        let t = Terrain {
            costs: None,
            clearance: 1.0,
            inflation: Some(Inflation {
                radius: 3.0,
                scale: 1.0,
            }),
        };
        let f = t.field(&m);
        assert_eq!(f.blocked, vec![true, true, false, false, false, false]);
        let c = f.costs.unwrap();
        // d = 2: 1 + 4 e^-1; d = 3: 1 + 4 e^-2; d = 4: beyond the radius.
        assert!((f64::from(c[2]) - (1.0 + 4.0 * (-1.0f64).exp())).abs() < 1e-6);
        assert!((f64::from(c[3]) - (1.0 + 4.0 * (-2.0f64).exp())).abs() < 1e-6);
        assert_eq!(c[4], 1.0);
        assert_eq!(f.least, 1.0);
    }

    #[test]
    fn validation_names_the_bad_value() {
        let t = Terrain {
            costs: Some(vec![1.0, 0.5, 1.0, 1.0]),
            ..Terrain::default()
        };
        assert_eq!(
            t.validate(2, 2),
            Err(TerrainError::BadCost {
                value: 0.5,
                pos: (0, 1)
            })
        );
        assert!(matches!(t.validate(1, 3), Err(TerrainError::Shape { .. })));
        let t = Terrain {
            clearance: f64::NAN,
            ..Terrain::default()
        };
        assert!(t.validate(1, 1).is_err());
    }
}
