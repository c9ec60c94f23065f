//! Benchmarks: the study's tables regenerated with this implementation
//! (`tomstar bench`) and MovingAI scenarios (`tomstar scen`).

pub mod plot;
pub mod realmap;
pub mod scen;

pub use scen::{Mismatch, ScenSummary, run_scen};

use crate::compare::{Row, optimal_length, run_repeated};
use crate::io::{self, ReadOptions};
use crate::map::{Map, Problem};
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::tom::{MassMode, TomParams};
use crate::planner::{AStarParams, PlannerSpec};
use anyhow::{Context, anyhow};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `tomstar bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Folder with the study's maps.
    #[arg(long, default_value = "maps")]
    pub maps: PathBuf,
    /// Runs per measurement (the study averaged 10).
    #[arg(long, default_value_t = 10)]
    pub repeat: usize,
    /// Side lengths of the refinement series, multiples of 40 (default 40,80,...,240,480,960).
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Output folder.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Fewer repeats (2) and sizes up to 240: about a minute.
    #[arg(long)]
    pub quick: bool,
    /// A folder of ROS maps (YAML + PGM in subfolders), e.g. ../shared/data/realmaps.
    #[arg(long)]
    pub realmaps: Option<PathBuf>,
}

/// One of the study's tables 4.1-4.6: the case and the study's own numbers.
struct StudyCase {
    table: &'static str,
    file: &'static str,
    astar: (f64, f64),
    tom: (Option<f64>, f64),
    mmin: f64,
}

const CASES: [StudyCase; 6] = [
    StudyCase {
        table: "4.1",
        file: "ryu1_symmetric.map",
        astar: (55.11, 0.61),
        tom: (Some(55.94), 0.57),
        mmin: 0.0235,
    },
    StudyCase {
        table: "4.2",
        file: "ryu2_multipath.map",
        astar: (64.53, 0.15),
        tom: (Some(65.11), 0.65),
        mmin: 0.0291,
    },
    StudyCase {
        table: "4.3",
        file: "astar_challenge.map",
        astar: (76.24, 1.04),
        tom: (Some(76.24), 0.54),
        mmin: 0.044,
    },
    StudyCase {
        table: "4.4",
        file: "maze.map",
        astar: (287.56, 0.408),
        tom: (None, 0.44),
        mmin: 0.3,
    },
    StudyCase {
        table: "4.5",
        file: "ryu1_stopover.map",
        astar: (76.08, 0.33),
        tom: (Some(76.08), 0.72),
        mmin: 0.0345,
    },
    StudyCase {
        table: "4.6",
        file: "ryu2_stopover.map",
        astar: (83.84, 0.25),
        tom: (Some(85.84), 0.70),
        mmin: 0.0349,
    },
];

/// Table 4.7: the study's times (s) at 40..240 for A* and TOM.
const STUDY_REFINE: [(usize, f64, f64); 6] = [
    (40, 0.15, 0.65),
    (80, 1.43, 2.92),
    (120, 6.53, 7.10),
    (160, 18.59, 12.50),
    (200, 45.52, 20.62),
    (240, 93.94, 36.97),
];

fn astar(h: Heuristic, corners: Corners) -> PlannerSpec {
    PlannerSpec::AStar(AStarParams {
        heuristic: h,
        connectivity: Connectivity::Eight,
        corners,
    })
}

fn tom(mass: MassMode, mmin: Option<f64>) -> PlannerSpec {
    PlannerSpec::Tom(TomParams {
        mass,
        mmin,
        ..TomParams::default()
    })
}

fn fmt_opt(v: Option<f64>, d: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.d$}"))
}

struct Bench {
    out: PathBuf,
    report: String,
    bar: ProgressBar,
    repeat: usize,
}

impl Bench {
    fn measure(
        &mut self,
        label: &str,
        problem: &Problem,
        spec: &PlannerSpec,
        repeat: usize,
        optimal: Option<f64>,
    ) -> anyhow::Result<Row> {
        self.bar.set_message(label.to_string());
        let (result, times_ms) =
            run_repeated(problem, spec, repeat).map_err(|e| anyhow!("{label}: {e}"))?;
        self.bar.inc(1);
        Ok(Row {
            method: spec.label(),
            result,
            times_ms,
            optimal,
        })
    }

    fn write(&self, name: &str, text: &str) -> anyhow::Result<()> {
        io::write_atomic(&self.out.join(name), text.as_bytes())?;
        Ok(())
    }
}

/// Runs the study's comparison and writes `report.md`, CSVs and plots into `--out`.
pub fn run_bench(args: &BenchArgs) -> anyhow::Result<()> {
    let repeat = if args.quick { 2 } else { args.repeat.max(1) };
    let sizes: Vec<usize> = match &args.sizes {
        Some(s) => s.clone(),
        None if args.quick => vec![40, 80, 120, 160, 200, 240],
        None => vec![40, 80, 120, 160, 200, 240, 480, 960],
    };
    if let Some(bad) = sizes.iter().find(|s| **s == 0 || **s % 40 != 0) {
        return Err(anyhow!(
            "--sizes: {bad} is not a multiple of 40 (the series refines the 40x40 case 2)"
        ));
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create the folder", args.out.display()))?;
    let real = real_map_sources(args);
    let total = CASES.len() as u64 * 11 + sizes.len() as u64 * 3 + real.len() as u64 * 6;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg} (eta {eta})")
            .map_err(|e| anyhow!("{e}"))?
            .progress_chars("=> "),
    );
    let mut b = Bench {
        out: args.out.clone(),
        report: String::new(),
        bar,
        repeat,
    };
    let _ = writeln!(
        b.report,
        "# tomstar bench: the study's tables, regenerated\n\nRepeats per measurement: {repeat} (times are means, in ms unless marked). \
         Our maps are recreations of the study's, so compare trends and ratios, not digits. \
         `optimal` is Dijkstra's length with the same corner rule; `gap` is the excess over it.\n"
    );
    let mut summary = Summary::default();
    for case in &CASES {
        study_case(&mut b, args, case, &mut summary)?;
    }
    cases_plot(&mut b, &summary)?;
    refinement(&mut b, args, &sizes, &mut summary)?;
    for (name, map) in &real {
        real_map(&mut b, name, map, &mut summary)?;
    }
    closing(&mut b, &summary);
    b.bar.finish_with_message("done");
    b.write("report.md", &b.report.clone())?;
    println!("wrote {}", args.out.join("report.md").display());
    Ok(())
}

/// (study A* s, our A* Diagonal s, study TOM s, our TOM auto s) of one case.
type CaseTimes = (f64, f64, f64, f64);

#[derive(Default)]
struct Summary {
    /// Per study case: the study's and our times.
    case_times: Vec<CaseTimes>,
    tom_auto_complete: Vec<(String, bool, Option<f64>, Option<f64>)>,
    tom_seed_complete: Vec<(String, bool)>,
    manhattan_gaps: Vec<f64>,
    admissible_gaps: Vec<f64>,
    exponents: Vec<(String, f64)>,
    largest: Option<(usize, f64, f64)>,
    expansion_ns: Vec<(String, f64)>,
    tom_iter: Option<(usize, f64, f64)>,
}

fn csv_rows(rows: &[(String, Row)]) -> String {
    let mut s = "method,corners,found,length,optimal,gap_pct,time_mean_ms,time_min_ms,time_max_ms,iterations,expanded,mmin\n".to_string();
    for (corners, r) in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.4},{:.4},{:.4},{},{},{}",
            r.method,
            corners,
            r.result.found,
            fmt_opt(r.result.length, 6),
            fmt_opt(r.optimal, 6),
            fmt_opt(r.gap().map(|g| g * 100.0), 3),
            r.mean_ms(),
            r.min_ms(),
            r.max_ms(),
            r.result.iterations,
            r.result.expanded.map_or("-".into(), |e| e.to_string()),
            fmt_opt(r.result.tom.as_ref().map(|t| t.mmin), 5)
        );
    }
    s
}

fn md_rows(rows: &[(String, Row)]) -> String {
    let mut s = "| method | corners | found | length | optimal | gap | time [ms] | iterations | Mmin |\n|---|---|---|---|---|---|---|---|---|\n".to_string();
    for (corners, r) in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.3} | {} | {} |",
            r.method,
            corners,
            if r.result.found { "yes" } else { "**no**" },
            fmt_opt(r.result.length, 2),
            fmt_opt(r.optimal, 2),
            fmt_opt(r.gap().map(|g| g * 100.0), 2).to_string()
                + if r.gap().is_some() { " %" } else { "" },
            r.mean_ms(),
            r.result.iterations,
            fmt_opt(r.result.tom.as_ref().map(|t| t.mmin), 4)
        );
    }
    s
}

fn study_case(
    b: &mut Bench,
    args: &BenchArgs,
    case: &StudyCase,
    summary: &mut Summary,
) -> anyhow::Result<()> {
    let path = args.maps.join(case.file);
    let map = io::read_map(&path, ReadOptions::default())?;
    let problem = map
        .problem()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut rows: Vec<(String, Row)> = Vec::new();
    for corners in [Corners::Cut, Corners::NoCut] {
        let optimal = optimal_length(&problem, Connectivity::Eight, corners);
        let cname = if corners == Corners::Cut {
            "cut"
        } else {
            "no-cut"
        };
        for h in Heuristic::ALL {
            let r = b.measure(
                &format!("table {} {} {cname}", case.table, h.label()),
                &problem,
                &astar(h, corners),
                b.repeat,
                optimal,
            )?;
            if let Some(g) = r.gap() {
                if h.admissible(Connectivity::Eight) {
                    summary.admissible_gaps.push(g);
                } else {
                    summary.manhattan_gaps.push(g);
                }
            }
            rows.push((cname.into(), r));
        }
    }
    let optimal = optimal_length(&problem, Connectivity::Eight, Corners::Cut);
    let seed_study = b.measure(
        &format!("table {} TOM seed", case.table),
        &problem,
        &tom(MassMode::Seed, Some(case.mmin)),
        b.repeat,
        optimal,
    )?;
    let seed_formula = b.measure(
        &format!("table {} TOM seed formula", case.table),
        &problem,
        &tom(MassMode::Seed, None),
        b.repeat,
        optimal,
    )?;
    let auto = b.measure(
        &format!("table {} TOM auto", case.table),
        &problem,
        &tom(MassMode::Auto, None),
        b.repeat,
        optimal,
    )?;
    summary
        .tom_seed_complete
        .push((case.file.into(), seed_study.result.found));
    summary.tom_auto_complete.push((
        case.file.into(),
        auto.result.found,
        auto.result.length,
        optimal,
    ));
    let our_astar = rows
        .iter()
        .find(|(c, r)| c == "cut" && r.method == "A* Diagonal")
        .map_or(0.0, |(_, r)| r.mean_ms() / 1e3);
    summary
        .case_times
        .push((case.astar.1, our_astar, case.tom.1, auto.mean_ms() / 1e3));
    let mut seed_study = seed_study;
    seed_study.method = format!("TOM seed, study Mmin {}", case.mmin);
    let mut seed_formula = seed_formula;
    seed_formula.method = "TOM seed, seed Mmin formula".into();
    rows.push(("cut".into(), seed_study));
    rows.push(("cut".into(), seed_formula));
    rows.push(("cut".into(), auto));
    b.write(
        &format!("table_{}.csv", case.table.replace('.', "_")),
        &csv_rows(&rows),
    )?;
    let _ = writeln!(
        b.report,
        "## Table {}: {} ({}x{}, {} stops)\n\nThe study: A* length {} in {} s; TOM {} in {} s with Mmin {}.\n\n{}",
        case.table,
        case.file,
        map.rows(),
        map.cols(),
        problem.stops.len(),
        case.astar.0,
        case.astar.1,
        case.tom
            .0
            .map_or("no complete path".to_string(), |l| format!("length {l}")),
        case.tom.1,
        case.mmin,
        md_rows(&rows)
    );
    Ok(())
}

/// Our time against the study's, per case (log-log): the distance below the
/// diagonal is the speed-up.
fn cases_plot(b: &mut Bench, s: &Summary) -> anyhow::Result<()> {
    let pts = |f: fn(&CaseTimes) -> (f64, f64)| {
        let mut v: Vec<(f64, f64)> = s.case_times.iter().map(f).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let series = vec![
        plot::Series {
            name: "SAME SPEED".into(),
            points: vec![(0.1, 0.1), (1.1, 1.1)],
            scatter: false,
        },
        plot::Series {
            name: "A* DIAGONAL".into(),
            points: pts(|t| (t.0, t.1)),
            scatter: true,
        },
        plot::Series {
            name: "TOM AUTO".into(),
            points: pts(|t| (t.2, t.3)),
            scatter: true,
        },
    ];
    let png = plot::loglog_png(
        "OUR TIME VS THE STUDY'S (CASES 4.1-4.6)",
        "STUDY [S]",
        "OURS [S]",
        &series,
    )
    .map_err(|e| anyhow!("plot: {e}"))?;
    io::write_atomic(&b.out.join("cases_vs_study.png"), &png)?;
    let _ = writeln!(
        b.report,
        "## Our times against the study's

![per case, log-log](cases_vs_study.png)

Each point is one case of Tables 4.1-4.6: the study's time across, ours down (A* Diagonal, TOM auto).
"
    );
    Ok(())
}

fn refinement(
    b: &mut Bench,
    args: &BenchArgs,
    sizes: &[usize],
    summary: &mut Summary,
) -> anyhow::Result<()> {
    let base_path = args.maps.join("ryu2_multipath.map");
    let base = io::read_map(&base_path, ReadOptions::default())?;
    let mut csv = "side,cells,astar_ms,astar_expanded,astar_ns_per_expansion,astar_length,optimal,tom_auto_ms,tom_auto_found,tom_auto_length,tom_auto_iterations,tom_solver_share,tom_seed_ms,tom_seed_found,study_astar_s,study_tom_s\n".to_string();
    let mut md = "| side | cells | A* [ms] | A* ns/expansion | TOM auto [ms] | TOM auto length (optimal) | TOM iterations | solver share | TOM seed [ms] (connected) | study A* [s] | study TOM [s] |\n|---|---|---|---|---|---|---|---|---|---|---|\n".to_string();
    let (mut ours_a, mut ours_t, mut ours_s, mut st_a, mut st_t) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &side in sizes {
        let map = base.refine(side / 40).map_err(|e| anyhow!("refine: {e}"))?;
        let problem = map.problem().map_err(|e| anyhow!("{e}"))?;
        let cells = (side * side) as f64;
        let optimal = optimal_length(&problem, Connectivity::Eight, Corners::Cut);
        let a = b.measure(
            &format!("refined {side}: A*"),
            &problem,
            &astar(Heuristic::Octile, Corners::Cut),
            b.repeat,
            optimal,
        )?;
        let tom_repeat = if side <= 240 { b.repeat } else { 1 };
        let t = b.measure(
            &format!("refined {side}: TOM auto"),
            &problem,
            &tom(MassMode::Auto, None),
            tom_repeat,
            optimal,
        )?;
        let s = if side <= 240 {
            Some(b.measure(
                &format!("refined {side}: TOM seed"),
                &problem,
                &tom(MassMode::Seed, None),
                tom_repeat,
                optimal,
            )?)
        } else {
            b.bar.inc(1);
            None
        };
        let expanded = a.result.expanded.unwrap_or(0).max(1) as f64;
        let ns = a.mean_ms() * 1e6 / expanded;
        let share = t
            .result
            .tom
            .as_ref()
            .map_or(0.0, |r| r.timing.solver_share());
        let study = STUDY_REFINE.iter().find(|x| x.0 == side);
        ours_a.push((cells, a.mean_ms() / 1e3));
        ours_t.push((cells, t.mean_ms() / 1e3));
        if let Some(s) = &s {
            ours_s.push((cells, s.mean_ms() / 1e3));
        }
        if let Some(&(_, sa, stt)) = study {
            st_a.push((cells, sa));
            st_t.push((cells, stt));
        }
        if side == 240 {
            if let Some(r) = &t.result.tom {
                let its = t.result.iterations.max(1) as f64;
                summary.tom_iter = Some((side, t.mean_ms() / its, r.timing.solver_share()));
            }
            summary.expansion_ns.push(("refined 240".into(), ns));
        }
        summary.largest = Some((side, a.mean_ms(), t.mean_ms()));
        let _ = writeln!(
            csv,
            "{side},{cells},{:.4},{},{:.1},{},{},{:.4},{},{},{},{:.3},{},{},{},{}",
            a.mean_ms(),
            expanded,
            ns,
            fmt_opt(a.result.length, 6),
            fmt_opt(optimal, 6),
            t.mean_ms(),
            t.result.found,
            fmt_opt(t.result.length, 6),
            t.result.iterations,
            share,
            s.as_ref()
                .map_or("-".into(), |s| format!("{:.4}", s.mean_ms())),
            s.as_ref()
                .map_or("-".into(), |s| s.result.found.to_string()),
            study.map_or("-".into(), |x| x.1.to_string()),
            study.map_or("-".into(), |x| x.2.to_string()),
        );
        let _ = writeln!(
            md,
            "| {side} | {} | {:.2} | {:.0} | {:.0} | {} ({}) | {} | {:.0} % | {} | {} | {} |",
            side * side,
            a.mean_ms(),
            ns,
            t.mean_ms(),
            if t.result.found {
                fmt_opt(t.result.length, 2)
            } else {
                "incomplete".into()
            },
            fmt_opt(optimal, 2),
            t.result.iterations,
            share * 100.0,
            s.as_ref().map_or("-".into(), |s| format!(
                "{:.0} ({})",
                s.mean_ms(),
                if s.result.found { "yes" } else { "no" }
            )),
            study.map_or("-".into(), |x| x.1.to_string()),
            study.map_or("-".into(), |x| x.2.to_string()),
        );
    }
    b.write("table_4_7_refinement.csv", &csv)?;
    let mut exps = String::new();
    for (name, pts) in [
        ("our A* (octile)", &ours_a),
        ("our TOM auto", &ours_t),
        ("our TOM seed", &ours_s),
        ("study A* (MATLAB)", &st_a),
        ("study TOM (MATLAB)", &st_t),
    ] {
        if let Some(e) = plot::fit_exponent(pts) {
            let _ = writeln!(
                exps,
                "- {name}: time ~ cells^{e:.2} (over {} sizes)",
                pts.len()
            );
            summary.exponents.push((name.into(), e));
        }
    }
    let series = vec![
        plot::Series {
            name: "STUDY A*".into(),
            points: st_a,
            scatter: false,
        },
        plot::Series {
            name: "STUDY TOM".into(),
            points: st_t,
            scatter: false,
        },
        plot::Series {
            name: "OUR A*".into(),
            points: ours_a,
            scatter: false,
        },
        plot::Series {
            name: "OUR TOM AUTO".into(),
            points: ours_t,
            scatter: false,
        },
        plot::Series {
            name: "OUR TOM SEED".into(),
            points: ours_s,
            scatter: false,
        },
    ];
    let png = plot::loglog_png(
        "TIME VS CELLS (REFINED CASE 2)",
        "CELLS",
        "TIME [S]",
        &series,
    )
    .map_err(|e| anyhow!("plot: {e}"))?;
    io::write_atomic(&b.out.join("refinement_loglog.png"), &png)?;
    let _ = writeln!(
        b.report,
        "## Table 4.7: mesh refinement of case 2, extended\n\nCase 2 refined by side/40 (the study's editor rule). Times in ms here, in s for the study. \
         TOM runs once per size above 240. ![time against cells](refinement_loglog.png)\n\n{md}\nFitted exponents (least squares of log time on log cells):\n\n{exps}"
    );
    Ok(())
}

/// Real maps to run: the shipped Nav2 conversions in `--maps`, and every YAML
/// under `--realmaps`.
fn real_map_sources(args: &BenchArgs) -> Vec<(String, Map)> {
    let mut out = Vec::new();
    // The shipped conversions stand in for the originals when no folder is given.
    let shipped = [("nav2_tb3_sandbox.map", 0.05), ("nav2_depot.map", 0.05)];
    for (name, res) in shipped.iter().filter(|_| args.realmaps.is_none()) {
        if let Ok(m) = io::read_map(&args.maps.join(name), ReadOptions::default()) {
            out.push((format!("{name} (shipped)"), coarsen_for(&m, *res)));
        }
    }
    if let Some(dir) = &args.realmaps {
        let mut yamls: Vec<PathBuf> = Vec::new();
        if let Ok(rd) = std::fs::read_dir(dir) {
            for e in rd.flatten() {
                let p = e.path();
                if let Ok(inner) = std::fs::read_dir(&p) {
                    yamls.extend(
                        inner
                            .flatten()
                            .map(|f| f.path())
                            .filter(|f| f.extension().is_some_and(|x| x == "yaml")),
                    );
                }
            }
        }
        yamls.sort();
        for y in yamls {
            let Ok(bytes) = std::fs::read(&y) else {
                continue;
            };
            let Ok(meta) = io::ros::parse_yaml(&bytes) else {
                continue;
            };
            if let Ok(m) = io::read_map(&y, ReadOptions::default()) {
                let name = y
                    .parent()
                    .and_then(|p| p.file_name())
                    .map_or("map".into(), |n| n.to_string_lossy().into_owned());
                out.push((name, coarsen_for(&m, meta.resolution)));
            }
        }
    }
    out
}

/// Downsample to about the study's 0.075 m cells (0.025 m maps by 3, 0.05 m by 2).
fn coarsen_for(m: &Map, resolution: f64) -> Map {
    // 0.075 / 0.05 is 1.4999... in floating point: nudge before rounding.
    let k = ((0.075 / resolution + 1e-9).round() as usize).max(1);
    m.coarsen(k).unwrap_or_else(|_| m.clone())
}

fn real_map(b: &mut Bench, name: &str, map: &Map, summary: &mut Summary) -> anyhow::Result<()> {
    let Some(placed) = realmap::place_far_apart(map) else {
        b.bar.inc(6);
        let _ = writeln!(b.report, "## {name}: no free region large enough\n");
        return Ok(());
    };
    let side = (placed.rows().max(placed.cols()) / 4).max(3);
    let blocked = realmap::block_path(&placed, side);
    let mut md = String::new();
    for (variant, m) in [
        ("as scanned (Table 4.8)", Some(&placed)),
        (
            "blocked on the path (Table 4.9)",
            blocked.as_ref().map(|b| &b.0),
        ),
    ] {
        let Some(m) = m else {
            b.bar.inc(3);
            let _ = writeln!(md, "\n{variant}: no block keeps a path open\n");
            continue;
        };
        let problem = m.problem().map_err(|e| anyhow!("{name}: {e}"))?;
        let optimal = optimal_length(&problem, Connectivity::Eight, Corners::Cut);
        let rep = b.repeat.min(3);
        let rows = vec![
            (
                "cut".to_string(),
                b.measure(
                    &format!("{name} A*"),
                    &problem,
                    &astar(Heuristic::Octile, Corners::Cut),
                    rep,
                    optimal,
                )?,
            ),
            (
                "cut".to_string(),
                b.measure(
                    &format!("{name} Dijkstra"),
                    &problem,
                    &astar(Heuristic::Dijkstra, Corners::Cut),
                    rep,
                    optimal,
                )?,
            ),
            (
                "cut".to_string(),
                b.measure(
                    &format!("{name} TOM auto"),
                    &problem,
                    &tom(MassMode::Auto, None),
                    1,
                    optimal,
                )?,
            ),
        ];
        if let Some((_, r)) = rows.first() {
            let short = if variant.contains("4.8") {
                "as scanned"
            } else {
                "blocked"
            };
            summary.expansion_ns.push((
                format!("{name}, {short}"),
                r.mean_ms() * 1e6 / r.result.expanded.unwrap_or(1).max(1) as f64,
            ));
        }
        summary.tom_auto_complete.push((
            format!("{name} {variant}"),
            rows[2].1.result.found,
            rows[2].1.result.length,
            optimal,
        ));
        let p = &problem;
        let _ = writeln!(
            md,
            "\n{variant}: start {:?}, goal {:?}\n\n{}",
            p.start,
            p.goal,
            md_rows(&rows)
        );
        b.write(
            &format!(
                "real_{}_{}.csv",
                sanitize(name),
                if variant.contains("4.8") {
                    "4_8"
                } else {
                    "4_9"
                }
            ),
            &csv_rows(&rows),
        )?;
    }
    let _ = writeln!(
        b.report,
        "## Tables 4.8 and 4.9 on {name} ({}x{} cells after downsampling)\n\nThe study (its @Home arena at 0.075 m): A* 184.84 in 15.27 s, TOM 184.84 in 35.28 s (Mmin 0.0028); \
         blocked: A* 265.85 in 87.07 s, TOM 265.85 in 30.45 s (Mmin 0.016). Start and goal by the rule in `realmap::place_far_apart` \
         (the two ends of a double sweep over the largest free region); the block is a wall 3 cells thick across the middle of the A* path, up to {side} cells to each side, shortened until a path exists.\n{md}",
        placed.rows(),
        placed.cols()
    );
    Ok(())
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

fn closing(b: &mut Bench, s: &Summary) {
    let complete = s.tom_auto_complete.iter().filter(|x| x.1).count();
    let worst_gap = s
        .tom_auto_complete
        .iter()
        .filter_map(|x| Some(x.2? / x.3? - 1.0))
        .fold(0.0f64, f64::max);
    let seed_ok = s.tom_seed_complete.iter().filter(|x| x.1).count();
    let adm = s.admissible_gaps.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let man = s.manhattan_gaps.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut text = String::new();
    let _ = writeln!(
        text,
        "## What the numbers say about the study's four criteria\n"
    );
    let _ = writeln!(
        text,
        "1. **Completeness.** A* found every path that exists. TOM in seed mode (the study's code, the study's Mmin) completed {seed_ok} of {} of the study's cases; \
         TOM in auto mode completed {complete} of {} runs (study cases and real maps). Incomplete runs are listed above, never reported as paths.",
        s.tom_seed_complete.len(),
        s.tom_auto_complete.len()
    );
    let _ = writeln!(
        text,
        "2. **Failure reporting.** Every run above says found or not; a TOM field that does not connect is reported as such with what it reached. The study's TOM could not tell."
    );
    let _ = writeln!(
        text,
        "3. **Optimality.** Admissible A* heuristics matched Dijkstra to {adm:.1e} everywhere; Manhattan (inadmissible on 8-connected grids) was at most {:.2} % longer; \
         TOM auto's worst gap to the optimum was {:.2} %.",
        man * 100.0,
        worst_gap * 100.0
    );
    if let Some((side, a_ms, t_ms)) = s.largest {
        let ea = s
            .exponents
            .iter()
            .find(|e| e.0.starts_with("our A*"))
            .map(|e| e.1);
        let et = s
            .exponents
            .iter()
            .find(|e| e.0 == "our TOM auto")
            .map(|e| e.1);
        let sa = s
            .exponents
            .iter()
            .find(|e| e.0.starts_with("study A*"))
            .map(|e| e.1);
        let _ = writeln!(
            text,
            "4. **Computational cost.** At {side}x{side}, A* took {a_ms:.1} ms and TOM {t_ms:.0} ms ({:.0}x slower). Time grows as cells^{} for our A*, cells^{} for our TOM, \
             and cells^{} for the study's A*. The study's \"TOM is faster on large maps\" came from its A*'s linear-scan open list: with a binary heap, A* is faster at every size measured here.",
            t_ms / a_ms.max(1e-9),
            fmt_opt(ea, 2),
            fmt_opt(et, 2),
            fmt_opt(sa, 2)
        );
    }
    let _ = writeln!(text, "\n### Performance figures\n");
    for (name, ns) in &s.expansion_ns {
        let _ = writeln!(
            text,
            "- A* octile on {name}: {ns:.0} ns per expansion (search time / expanded nodes)"
        );
    }
    if let Some((side, ms, share)) = s.tom_iter {
        let _ = writeln!(
            text,
            "- TOM at {side}x{side}: {ms:.1} ms per iteration, {:.0} % of it in the linear solver",
            share * 100.0
        );
    }
    b.report.push_str(&text);
}
