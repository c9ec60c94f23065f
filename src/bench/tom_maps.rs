//! TOM on every map at full resolution: the refinement series (`--sizes`),
//! the study's cases, the shipped scans (unless `--no-realmaps`) and the maps
//! of any `--tom-maps` folders (real maps, MovingAI maps; one with a shipped
//! scan's obstacles is that scan, its row once), start and goal far apart
//! (`plan --far-apart`'s rule). A row per map:
//! TOM's time, iterations, mass restarts (rounds), linear solver and its work,
//! and the time a map of its size should take by the refinement series, so
//! that a map whose walls (not its size) make it slow stands out.

use super::{Bench, BenchConfig, BenchError, astar, cases, realmap, study};
use crate::io::{self, ReadOptions};
use crate::map::{Cell, Map, Problem};
use crate::planner::PlannerSpec;
use crate::planner::grid::Corners;
use crate::planner::heuristic::Heuristic;
use crate::planner::tom::TomParams;
use std::path::Path;

/// TOM runs per map, at most (a walled scan takes seconds a run).
pub const TOM_REPEATS: usize = 3;

/// Measurements per map: A* for the optimum, then TOM.
pub const MEASUREMENTS: u64 = 2;

/// The extensions read from a `--tom-maps` folder (the formats `plan` reads).
const EXTENSIONS: [&str; 5] = ["map", "yaml", "tmap", "pgm", "png"];

/// The maps of the section, named, with start and goal far apart.
pub(super) fn maps(config: &BenchConfig) -> Result<Vec<(String, Problem)>, BenchError> {
    let mut out = Vec::new();
    let push = |name: String, map: &Map, out: &mut Vec<(String, Problem)>| {
        if let Some(placed) = realmap::place_far_apart(map) {
            let problem = placed
                .problem()
                .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
            out.push((name, problem));
        }
        Ok::<(), BenchError>(())
    };
    let case2 = cases::load(config, study::REFINED_CASE)?;
    for &side in &config.sizes {
        let refined = case2
            .refine(side / case2.rows().max(1))
            .map_err(|e| BenchError::Run(format!("refine to {side}: {e}")))?;
        push(
            format!("{} refined to {side}x{side}", study::REFINED_CASE.file),
            &refined,
            &mut out,
        )?;
    }
    for case in &study::CASES {
        push(case.file.to_string(), &cases::load(config, case)?, &mut out)?;
    }
    let mut shipped = Vec::new();
    for (name, _, text) in super::realmaps::SHIPPED {
        if config.skip_realmaps {
            break;
        }
        let map = io::study::parse(text.as_bytes())
            .map_err(|e| BenchError::Run(format!("{name} (compiled in): {e}")))?;
        push(format!("{name} (shipped)"), &map, &mut out)?;
        shipped.push(map);
    }
    // The same obstacles as a shipped map (its source scan in a folder
    // given) would be the same row twice: the shipped row stands.
    let obstacles = |m: &Map| {
        let walls: Vec<bool> = m.cells().iter().map(|&c| c == Cell::Obstacle).collect();
        (m.rows(), m.cols(), walls)
    };
    let shipped: Vec<_> = shipped.iter().map(obstacles).collect();
    for dir in &config.tom_maps {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .map_err(|source| io::FileError::Io {
                path: dir.clone(),
                source,
            })?
            .flatten()
            .map(|e| e.path())
            .flat_map(|p| {
                // A ROS map sits in a subfolder of its own (YAML + image).
                if p.is_dir() {
                    std::fs::read_dir(&p)
                        .map(|d| d.flatten().map(|e| e.path()).collect())
                        .unwrap_or_default()
                } else {
                    vec![p]
                }
            })
            .filter(|p| {
                p.extension()
                    .and_then(|x| x.to_str())
                    .is_some_and(|x| EXTENSIONS.contains(&x))
            })
            .collect();
        files.sort();
        // A ROS map's image is read through its YAML, not on its own.
        let with_yaml: Vec<_> = files
            .iter()
            .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
            .map(|p| p.parent().map(Path::to_path_buf))
            .collect();
        for f in &files {
            let image = f.extension().is_some_and(|x| x == "pgm" || x == "png");
            if image && with_yaml.contains(&f.parent().map(Path::to_path_buf)) {
                continue;
            }
            let map = io::read_map(f, ReadOptions::default())?;
            if shipped.contains(&obstacles(&map)) {
                continue;
            }
            push(display_name(dir, f), &map, &mut out)?;
        }
    }
    Ok(out)
}

/// A file's name as the report shows it: its path under the folder given.
fn display_name(dir: &Path, file: &Path) -> String {
    file.strip_prefix(dir).unwrap_or(file).display().to_string()
}

/// One map's row.
struct Line {
    name: String,
    cells: usize,
    optimal: Option<f64>,
    length: Option<f64>,
    ms: f64,
    iterations: u64,
    rounds: u64,
    solver: String,
    cg: usize,
    factorisations: usize,
}

/// Times TOM (auto) on every map of [`maps`] and appends the section (and
/// `tom_maps.csv`).
pub(super) fn section(b: &mut Bench, maps: &[(String, Problem)]) -> Result<(), BenchError> {
    let repeat = b.repeat.min(TOM_REPEATS);
    let mut lines = Vec::new();
    for (name, problem) in maps {
        let a = b.measure(
            &format!("{name}: A*"),
            problem,
            &astar(Heuristic::Octile, Corners::Cut),
            1,
            None,
        )?;
        let t = b.measure(
            &format!("{name}: TOM"),
            problem,
            &PlannerSpec::Tom(TomParams::default()),
            repeat,
            None,
        )?;
        let report = t.result.tom.clone().unwrap_or_default();
        lines.push(Line {
            name: name.clone(),
            cells: problem.map.rows() * problem.map.cols(),
            optimal: a.result.length,
            length: t.result.length,
            ms: t.mean_ms(),
            iterations: t.result.iterations.unwrap_or(0),
            rounds: report.rounds as u64,
            solver: report
                .timing
                .solver
                .map_or("-".to_string(), |s| s.name().to_string()),
            cg: report.timing.cg_iterations,
            factorisations: report.timing.factorisations,
        });
    }
    // The refinement series says what open ground costs at each size: a map's
    // expected time is the series' time interpolated at its cell count.
    let series: Vec<(f64, f64)> = lines
        .iter()
        .filter(|l| l.name.contains(" refined to "))
        .map(|l| (l.cells as f64, l.ms))
        .collect();
    let mut md = format!(
        "## TOM on every map\n\n\
         TOM (auto, `plan --planner tom --far-apart`) at full resolution, start and goal far \
         apart; times are means of {repeat} runs, in ms. `rounds` are mass restarts; `x size` is \
         the time over the refinement series' time at the map's cell count (interpolated between \
         the two nearest sizes on log scales: 1 = as open ground of that size; the aim is at most \
         3).\n\n\
         | map | cells | A* length | TOM length | gap | TOM ms | iterations | rounds | solver | \
         CG iterations | factorisations | x size |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    let mut csv = String::from(
        "map,cells,astar_length,tom_length,gap_pct,tom_ms,iterations,rounds,solver,cg_iterations,factorisations,x_size\n",
    );
    for l in &lines {
        let gap = match (l.optimal, l.length) {
            // TOM's path is never shorter than the optimum; a -1e-14 is rounding.
            (Some(o), Some(t)) if o > 0.0 => Some(((t - o) / o * 100.0).max(0.0)),
            _ => None,
        };
        let x_size = open_ground_ms(&series, l.cells as f64).map(|e| l.ms / e);
        let len = |v: Option<f64>| v.map_or("no path".to_string(), |v| format!("{v:.2}"));
        md += &format!(
            "| {} | {} | {} | {} | {} | {:.1} | {} | {} | {} | {} | {} | {} |\n",
            l.name,
            l.cells,
            len(l.optimal),
            len(l.length),
            gap.map_or("-".to_string(), |g| format!("{g:.2} %")),
            l.ms,
            l.iterations,
            l.rounds,
            l.solver,
            l.cg,
            l.factorisations,
            x_size.map_or("-".to_string(), |x| format!("{x:.1}")),
        );
        csv += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            l.name.replace(',', ";"),
            l.cells,
            l.optimal.unwrap_or(f64::NAN),
            l.length.unwrap_or(f64::NAN),
            gap.map_or(String::new(), |g| g.to_string()),
            l.ms,
            l.iterations,
            l.rounds,
            l.solver,
            l.cg,
            l.factorisations,
            x_size.map_or(String::new(), |x| x.to_string()),
        );
    }
    md += "\n";
    b.report += &md;
    b.write("tom_maps.csv", csv.as_bytes())
}

/// The time `series` (cells, ms) gives for `cells`: linear in log cells and
/// log time between the two sizes around it, extended along the nearest pair
/// beyond them; `None` without two sizes.
fn open_ground_ms(series: &[(f64, f64)], cells: f64) -> Option<f64> {
    let mut points: Vec<(f64, f64)> = series
        .iter()
        .filter(|(c, ms)| *c > 0.0 && *ms > 0.0)
        .map(|&(c, ms)| (c.ln(), ms.ln()))
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points.dedup_by(|a, b| a.0 == b.0);
    if points.len() < 2 {
        return None;
    }
    let x = cells.ln();
    let i = points
        .windows(2)
        .position(|w| x <= w[1].0)
        .unwrap_or(points.len() - 2);
    let ((x0, y0), (x1, y1)) = (points[i], points[i + 1]);
    Some((y0 + (y1 - y0) * (x - x0) / (x1 - x0)).exp())
}

#[cfg(test)]
mod tests {
    use super::open_ground_ms;

    #[test]
    fn open_ground_follows_the_series_between_and_beyond_its_sizes() {
        let series = [(1600.0, 10.0), (6400.0, 40.0), (25600.0, 80.0)];
        let at = |c: f64| open_ground_ms(&series, c).unwrap();
        assert!((at(6400.0) - 40.0).abs() < 1e-9);
        // Halfway in log cells is halfway in log time: sqrt(10 * 40).
        assert!((at(3200.0) - 20.0).abs() < 1e-9);
        // Beyond the last size, along the last pair: 4x the cells, 2x the time.
        assert!((at(102400.0) - 160.0).abs() < 1e-9);
        // Below the first, along the first pair.
        assert!((at(400.0) - 2.5).abs() < 1e-9);
        assert_eq!(open_ground_ms(&series[..1], 100.0), None);
    }
}
