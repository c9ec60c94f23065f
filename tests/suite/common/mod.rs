//! Helpers shared by the integration tests: the binary run as a user runs
//! it, and an independent plain Dijkstra.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use tomstar::map::{Map, Pos};

/// Runs the `tomstar` binary in the repository's folder (so that `maps/...`
/// resolves) and returns its exit status (-1 if killed by a signal), stdout
/// and stderr.
pub fn tomstar(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Writes case 2 refined to `side` x `side` (`tomstar refine --factor
/// side/40`, as `bench` refines it) into `dir` and returns the file's path.
pub fn refined_case2(dir: &std::path::Path, side: usize) -> String {
    let out = dir.join(format!("ryu2_refined_{side}.map"));
    let factor = (side / 40).to_string();
    let (code, _, err) = tomstar(&[
        "refine",
        "maps/ryu2_multipath.map",
        out.to_str().unwrap(),
        "--factor",
        &factor,
    ]);
    assert_eq!(code, 0, "{err}");
    out.to_str().unwrap().to_string()
}

/// Shortest 8-connected (or 4-connected) path length from `a` to `b`, written
/// from scratch here (a simple O(n^2) Dijkstra over an array), independent of the
/// library's search code.
pub fn plain_dijkstra(map: &Map, a: Pos, b: Pos, eight: bool, cut: bool) -> Option<f64> {
    let (rows, cols) = (map.rows() as i64, map.cols() as i64);
    let free = |r: i64, c: i64| {
        r >= 0 && c >= 0 && r < rows && c < cols && map.cells()[(r * cols + c) as usize].passable()
    };
    let n = (rows * cols) as usize;
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let src = a.0 * map.cols() + a.1;
    dist[src] = 0.0;
    let mut frontier: Vec<usize> = vec![src];
    loop {
        // Pick the unfinished cell of least distance among the frontier.
        let mut best: Option<(usize, usize)> = None;
        for (k, &i) in frontier.iter().enumerate() {
            if best.is_none_or(|(_, j)| dist[i] < dist[j]) {
                best = Some((k, i));
            }
        }
        let (k, u) = best?;
        frontier.swap_remove(k);
        if done[u] {
            continue;
        }
        done[u] = true;
        if u == b.0 * map.cols() + b.1 {
            return Some(dist[u]);
        }
        let (r, c) = ((u as i64) / cols, (u as i64) % cols);
        for dr in -1i64..=1 {
            for dc in -1i64..=1 {
                if (dr, dc) == (0, 0) || (!eight && dr != 0 && dc != 0) {
                    continue;
                }
                let (nr, nc) = (r + dr, c + dc);
                if !free(nr, nc) {
                    continue;
                }
                if dr != 0 && dc != 0 && !cut && (!free(r, nc) || !free(nr, c)) {
                    continue;
                }
                let v = (nr * cols + nc) as usize;
                let w = if dr != 0 && dc != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                if !done[v] && dist[u] + w < dist[v] {
                    dist[v] = dist[u] + w;
                    frontier.push(v);
                }
            }
        }
    }
}

/// Loads a map from the project's `maps/` folder.
pub fn case(name: &str) -> Map {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("maps")
        .join(name);
    tomstar::io::read_map(&p, Default::default()).unwrap()
}
