//! JPS and Theta* against A* (all three 8-connected without corner cutting,
//! MovingAI's rule, which is JPS's): on the study's cases, case 2 refined to
//! 240x240 and the real maps. JPS must match A*'s length and be faster; Theta*
//! is any-angle, so its gain is how much shorter its straight segments are
//! than the grid's optimum, and its price is the time over A*'s.

use super::{Bench, BenchError, astar};
use crate::map::Problem;
use crate::planner::PlannerSpec;
use crate::planner::grid::Corners;
use crate::planner::heuristic::Heuristic;

/// Measurements per map: A* (octile), JPS and Theta*.
pub const MEASUREMENTS: u64 = 3;

/// One map's three rows, as the report shows them.
struct Line {
    name: String,
    astar_length: Option<f64>,
    astar_ms: f64,
    astar_expanded: u64,
    jps_length: Option<f64>,
    jps_ms: f64,
    jps_expanded: u64,
    theta_length: Option<f64>,
    theta_ms: f64,
}

fn fmt_len(l: Option<f64>) -> String {
    l.map_or("no path".into(), |l| format!("{l:.4}"))
}

/// Times the three planners on every named problem and appends the section
/// (and `planners.csv`). Times are medians of the bench's repeats (at least 5:
/// each run takes milliseconds).
pub(super) fn section(b: &mut Bench, maps: &[(String, Problem)]) -> Result<(), BenchError> {
    let repeat = b.repeat.max(5);
    let mut lines = Vec::new();
    for (name, problem) in maps {
        let a = b.measure(
            &format!("{name}: A* no-cut"),
            problem,
            &astar(Heuristic::Octile, Corners::NoCut),
            repeat,
            None,
        )?;
        let j = b.measure(
            &format!("{name}: JPS"),
            problem,
            &PlannerSpec::Jps,
            repeat,
            None,
        )?;
        let t = b.measure(
            &format!("{name}: Theta*"),
            problem,
            &PlannerSpec::Theta,
            repeat,
            None,
        )?;
        if j.result.length.map(|l| (l * 1e6).round()) != a.result.length.map(|l| (l * 1e6).round())
        {
            return Err(BenchError::Run(format!(
                "{name}: JPS length {} differs from A*'s {}",
                fmt_len(j.result.length),
                fmt_len(a.result.length)
            )));
        }
        lines.push(Line {
            name: name.clone(),
            astar_length: a.result.length,
            astar_ms: a.median_ms(),
            astar_expanded: a.result.expanded.unwrap_or(0),
            jps_length: j.result.length,
            jps_ms: j.median_ms(),
            jps_expanded: j.result.expanded.unwrap_or(0),
            theta_length: t.result.length,
            theta_ms: t.median_ms(),
        });
    }
    let mut md = String::from(
        "## More planners: JPS and Theta* against A*\n\n\
         All three 8-connected without corner cutting (MovingAI's rule, JPS's). JPS returns A*'s \
         optimal length (checked here: the run fails otherwise); its expansions are jump points. \
         Theta*'s length is the sum of its straight segments between cell centres, so its gain is \
         how much shorter than the grid optimum an any-angle path is. Times are medians of \
         the repeats, in ms.\n\n\
         | map | length (A*, JPS) | A* ms | A* expanded | JPS ms | JPS expanded | JPS speed-up | \
         Theta* length | Theta* gain | Theta* ms | Theta* / A* time |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "map,length,astar_ms,astar_expanded,jps_ms,jps_expanded,jps_speedup,theta_length,theta_gain_pct,theta_ms,theta_time_ratio\n",
    );
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    for l in &lines {
        // No path: no gain to speak of ("-", empty in the CSV), not 0 %.
        let gain = match (l.astar_length, l.theta_length) {
            (Some(a), Some(t)) if a > 0.0 => Some((a - t) / a * 100.0),
            _ => None,
        };
        debug_assert_eq!(l.jps_length.is_some(), l.astar_length.is_some());
        md += &format!(
            "| {} | {} | {:.3} | {} | {:.3} | {} | {:.2}x | {} | {} | {:.3} | {:.2}x |\n",
            l.name,
            fmt_len(l.astar_length),
            l.astar_ms,
            l.astar_expanded,
            l.jps_ms,
            l.jps_expanded,
            ratio(l.astar_ms, l.jps_ms),
            fmt_len(l.theta_length),
            gain.map_or("-".to_string(), |g| format!("{g:.2} %")),
            l.theta_ms,
            ratio(l.theta_ms, l.astar_ms),
        );
        csv += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            l.name.replace(',', ";"),
            l.astar_length.unwrap_or(f64::NAN),
            l.astar_ms,
            l.astar_expanded,
            l.jps_ms,
            l.jps_expanded,
            ratio(l.astar_ms, l.jps_ms),
            l.theta_length.unwrap_or(f64::NAN),
            gain.map_or(String::new(), |g| g.to_string()),
            l.theta_ms,
            ratio(l.theta_ms, l.astar_ms),
        );
    }
    md += "\nOn the study's 40x40 cases every search takes microseconds, so the ratios there \
           are mostly fixed costs (JPS builds its bit planes per plan); the larger maps show \
           the algorithms.\n\n";
    b.report += &md;
    b.write("planners.csv", csv.as_bytes())
}
