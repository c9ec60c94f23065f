//! The README's deterministic figures (lengths, expansions, iterations,
//! counts) that the other README tests do not reach, against fresh runs:
//! "TOM on every map", JPS and Theta* against A*, the real-map rows of Tables
//! 4.8-4.9 and the full-resolution arena, and the MovingAI scenario counts.
//! Rows whose maps come from outside the repository (the public data beside
//! the clone, `../shared/data`, see `maps/SOURCES.md`) are checked when that
//! folder is there and skipped, saying so, when it is not. Times are for
//! `bench` to re-measure and are never compared.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::tomstar;
use std::path::{Path, PathBuf};

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

/// The rows of the first Markdown table in `text` whose header line starts
/// with `header`, without the header and its rule, each row's cells trimmed
/// (the first cell names the row).
fn table(text: &str, header: &str) -> Vec<Vec<String>> {
    text.lines()
        .skip_while(|l| !l.starts_with(header))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let l = l.trim().trim_start_matches('|').trim_end_matches('|');
            l.split('|').map(|c| c.trim().to_string()).collect()
        })
        .collect()
}

/// A folder of the public data beside the clone, when it is there.
fn shared(name: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(name);
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("{} is not here: its rows are skipped", dir.display());
        None
    }
}

/// Runs `tomstar bench ARGS --out DIR` and returns DIR's `report.md`.
fn bench(args: &[&str], out: &Path) -> String {
    let mut all: Vec<&str> = vec!["bench"];
    all.extend_from_slice(args);
    let out_arg = out.to_str().unwrap();
    all.extend(["--out", out_arg]);
    let (code, _, stderr) = tomstar(&all);
    assert_eq!(code, 0, "tomstar {all:?}: {stderr}");
    std::fs::read_to_string(out.join("report.md")).unwrap()
}

/// Checks the README's rows of a table against the fresh report's rows of
/// the same name, on the given columns. Every fresh row must be in the
/// README; a README row missing from the fresh run is allowed only when
/// `optional` says its map is from outside the repository and absent. Returns
/// how many rows were compared.
fn same_rows(
    said: &[Vec<String>],
    fresh: &[Vec<String>],
    columns: &[usize],
    optional: impl Fn(&str) -> bool,
    what: &str,
) -> usize {
    assert!(!said.is_empty(), "{what}: no such table in the README");
    let mut compared = 0;
    for row in said {
        let Some(new) = fresh.iter().find(|f| f[0] == row[0]) else {
            assert!(
                optional(&row[0]),
                "{what}: the fresh run has no row {:?}",
                row[0]
            );
            continue;
        };
        let pick =
            |r: &[String]| -> Vec<String> { columns.iter().map(|&c| r[c].clone()).collect() };
        assert_eq!(
            pick(row),
            pick(new),
            "{what}, row {:?} (columns {columns:?}): README against a fresh run",
            row[0]
        );
        compared += 1;
    }
    for new in fresh {
        assert!(
            said.iter().any(|r| r[0] == new[0]),
            "{what}: the README has no row {:?} ({new:?})",
            new[0]
        );
    }
    compared
}

/// The number that follows `key` in the README's running text (the first
/// such place), as written.
fn number_after(text: &str, key: &str) -> String {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("the README no longer says {key:?}"))
        + key.len();
    text[at..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect()
}

/// "TOM on every map": every column but the times, for the shipped maps and
/// the refinement series, and for the MovingAI and ROS maps when they are
/// beside the clone; and the sentences below it that quote the depot's,
/// AR0011SR's and the full-resolution arena's counts.
#[test]
fn the_tom_on_every_map_table_holds() {
    let readme = readme();
    let out = tempfile::tempdir().unwrap();
    let (movingai, realmaps) = (shared("movingai"), shared("realmaps"));
    let mut args = vec!["--only", "tom", "--repeat", "1"];
    for dir in [&movingai, &realmaps].into_iter().flatten() {
        args.extend(["--tom-maps", dir.to_str().unwrap()]);
    }
    let report = bench(&args, out.path());
    let header = "| map | cells | A* length | TOM length | gap | TOM ms | iterations |";
    let (said, fresh) = (table(&readme, header), table(&report, header));
    // map, cells, A* length, TOM length, gap, (ms), iterations, rounds,
    // solver, CG iterations, factorisations, (x size)
    let all_here = movingai.is_some() && realmaps.is_some();
    let compared = same_rows(
        &said,
        &fresh,
        &[1, 2, 3, 4, 6, 7, 8, 9, 10],
        |_| !all_here,
        "TOM on every map",
    );
    assert_eq!(compared, fresh.len());
    let row = |name: &str| fresh.iter().find(|r| r[0] == name);
    let depot = row("nav2_depot.map (shipped)").unwrap();
    let (iterations, cg): (f64, f64) = (depot[6].parse().unwrap(), depot[9].parse().unwrap());
    let text = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert_eq!(
        number_after(&text, "what its size predicts: "),
        depot[6],
        "the depot's iterations"
    );
    assert_eq!(
        number_after(&text, "and its solves average "),
        format!("{:.0}", cg / iterations),
        "CG iterations a solve on the depot"
    );
    let key = format!(
        "{} iterations, no restart ({} against A*'s {})",
        depot[6], depot[3], depot[2]
    );
    assert!(text.contains(&key), "the README should say {key:?}");
    // The depot with the direct solver: its factorisations, the same path.
    let (code, json, stderr) = tomstar(&[
        "plan",
        "maps/nav2_depot.map",
        "--far-apart",
        "--planner",
        "tom",
        "--solver",
        "direct",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let direct: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        number_after(&text, "With `--solver direct` the same run makes "),
        direct["timing"]["factorisations"].to_string()
    );
    assert_eq!(
        format!("{:.2}", direct["length"].as_f64().unwrap()),
        depot[3]
    );
    if let Some(ar) = row("AR0011SR.map") {
        let key = format!(
            "{} iterations, no restart, {} factorisations",
            ar[6], ar[10]
        );
        assert_eq!(ar[7], "0", "no restart");
        assert!(text.contains(&key), "the README should say {key:?}");
    }
    if let Some(arena) = row("rwc2019_sydney_athome/map.yaml") {
        assert_eq!(number_after(&readme, "37 ms (length "), arena[2]);
        let key = format!("{} (+{}) in {} iterations", arena[3], arena[4], arena[6]);
        assert!(text.contains(&key), "the README should say {key:?}");
    }
}

/// JPS and Theta* against A* (`bench --only planners`): lengths and
/// expansions of all three, and Theta*'s gain.
#[test]
fn the_jps_and_theta_star_table_holds() {
    let readme = readme();
    let out = tempfile::tempdir().unwrap();
    let report = bench(&["--only", "planners", "--repeat", "1"], out.path());
    let header = "| map | length (A*, JPS) | A* ms | A* expanded | JPS ms | JPS expanded |";
    let compared = same_rows(
        &table(&readme, header),
        &table(&report, header),
        // length, A* expanded, JPS expanded, Theta* length, Theta* gain
        &[1, 3, 5, 7, 8],
        |_| false,
        "JPS and Theta*",
    );
    assert_eq!(compared, 9);
}

/// Tables 4.8-4.9 from the ROS maps themselves (`bench --realmaps`), when
/// they are beside the clone: each map's grid after downsampling, the
/// optimum and TOM's length in both variants, and the count of runs where
/// TOM is above the optimum that the study's section quotes.
#[test]
fn the_real_map_rows_hold_when_the_ros_maps_are_here() {
    let Some(realmaps) = shared("realmaps") else {
        return;
    };
    let readme = readme();
    let out = tempfile::tempdir().unwrap();
    let report = bench(
        &[
            "--realmaps",
            realmaps.to_str().unwrap(),
            "--sizes",
            "40",
            "--repeat",
            "1",
            "--only",
            "study",
        ],
        out.path(),
    );
    let header = "| map (cells) | source | optimum | A* time | TOM auto length |";
    let said = table(&readme, header);
    let (mut above, mut gaps) = (0, Vec::new());
    for (folder, name, source) in [
        ("nav2_tb3_sandbox", "Nav2 tb3_sandbox", "original YAML"),
        ("nav2_depot", "Nav2 depot", "original YAML"),
        (
            "rwc2019_sydney_athome",
            "RoboCup@Home arena, RWC 2019",
            "external",
        ),
        ("brsu_c069_athome_lab", "b-it-bots @Home lab", "external"),
        ("wrs2020_arena", "WRS 2020 arena", "external"),
    ] {
        let row = said
            .iter()
            .find(|r| r[0].starts_with(&format!("{name} (")) && r[1].starts_with(source))
            .unwrap_or_else(|| panic!("the README's {name} row from the {source}"));
        // "(395x363)" against the report's "on NAME (395x363 cells after downsampling)".
        let size = row[0].rsplit('(').next().unwrap().trim_end_matches(')');
        assert!(
            report.contains(&format!("## Tables 4.8 and 4.9 on {folder} ({size} cells")),
            "{name}: the grid after downsampling is not {size}"
        );
        let runs = |table: &str| {
            super::readme_bench::rows(&out.path().join(format!("real_{folder}_{table}.csv")))
        };
        let (open, blocked) = (runs("4_8"), runs("4_9"));
        let fresh = [
            super::readme_bench::said(&open["A* Dijkstra"], false),
            super::readme_bench::said(&open["TOM (auto)"], true),
            super::readme_bench::said(&blocked["A* Dijkstra"], false),
            super::readme_bench::said(&blocked["TOM (auto)"], true),
        ];
        let readme_says = [2, 4, 6, 8].map(|c| super::readme_bench::cell(&row[c]));
        assert_eq!(readme_says, fresh, "{name} from the {source}");
        for tom in [&open["TOM (auto)"], &blocked["TOM (auto)"]] {
            let gap: f64 = tom["gap_pct"].parse().unwrap();
            if gap >= 0.005 {
                above += 1;
                gaps.push(gap);
            }
        }
    }
    gaps.sort_by(f64::total_cmp);
    let words = ["no", "one", "two", "three", "four", "five", "six"];
    let key = format!(
        "{} real-map runs (+{:.2} to +{:.2} %, below)",
        words[above],
        gaps[0],
        gaps[gaps.len() - 1]
    );
    assert!(readme.contains(&key), "the README should say {key:?}");
}

/// The terrain section's figures (`bench --quick --sizes 40 --only
/// terrain`): on the banded case 2, A*'s length and cost, TOM's cost and
/// iterations; on the sandbox with clearance and inflation, both planners'
/// lengths, costs and TOM's gap.
#[test]
fn the_terrain_figures_hold() {
    let text = readme().split_whitespace().collect::<Vec<_>>().join(" ");
    let out = tempfile::tempdir().unwrap();
    let report = bench(&["--quick", "--only", "terrain"], out.path());
    // The report says when and where its times were measured.
    let when = report.lines().nth(2).unwrap();
    assert!(
        when.starts_with("Run from 20") && when.contains(" cores, load average "),
        "{when}"
    );
    let csv = std::fs::read_to_string(out.path().join("terrain.csv")).unwrap();
    let mut lines = csv.lines();
    let header = super::readme_bench::split_csv(lines.next().unwrap());
    let rows: Vec<std::collections::HashMap<String, String>> = lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(super::readme_bench::split_csv(l))
                .collect()
        })
        .collect();
    let find = |map: &str, method: &str| {
        rows.iter()
            .find(|r| r["map"].starts_with(map) && r["method"] == method)
            .unwrap_or_else(|| panic!("terrain.csv has no {method} row on {map}"))
    };
    let num =
        |r: &std::collections::HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    let (a, t) = (
        find("case 2 with a band", "A* Diagonal"),
        find("case 2 with a band", "TOM (auto)"),
    );
    assert_eq!(a["cost"], a["optimal"]);
    assert_eq!(t["cost"], a["cost"], "TOM auto the same cost");
    let mut said = vec![
        format!(
            "A* Diagonal length {} = cost {} (the optimum)",
            a["length"], a["cost"]
        ),
        format!("({} iterations); on `nav2_tb3_sandbox`", t["iterations"]),
        format!("(cost {:.2}, gap 0;", num(t, "cost")),
    ];
    let (a, t) = (
        find("nav2_tb3_sandbox", "A* Diagonal"),
        find("nav2_tb3_sandbox", "TOM (auto)"),
    );
    said.push(format!(
        "A* length {:.2}, cost {:.2} in",
        num(a, "length"),
        num(a, "cost")
    ));
    said.push(format!(
        "TOM length {:.2}, cost {:.2} (+{:.1} %)",
        num(t, "length"),
        num(t, "cost"),
        num(t, "gap_pct")
    ));
    for s in said {
        assert!(text.contains(&s), "the README should say {s:?}");
    }
}

/// "On the real maps with start and goal far apart, no map falls back": the
/// hybrid's first corridor holds a path on every real map (the shipped ones,
/// and the ROS maps when they are here), never shorter than A*'s.
#[test]
fn the_hybrid_does_not_fall_back_on_the_real_maps() {
    // The README says so, with each map's gap to A*'s length.
    let text = readme().split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        text.contains(
            "On the real maps with start and goal far apart (`--far-apart`), no map falls back"
        ),
        "the README's sentence on the real maps"
    );
    let mut maps: Vec<PathBuf> = ["maps/nav2_depot.map", "maps/nav2_tb3_sandbox.map"]
        .iter()
        .map(PathBuf::from)
        .collect();
    if let Some(dir) = shared("realmaps") {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            for f in std::fs::read_dir(e.path()).into_iter().flatten().flatten() {
                if f.path().extension().is_some_and(|x| x == "yaml") {
                    maps.push(f.path());
                }
            }
        }
    }
    for map in &maps {
        let name = map.to_str().unwrap();
        let run = |planner: &str| -> serde_json::Value {
            let (code, out, err) =
                tomstar(&["plan", name, "--far-apart", "--planner", planner, "--json"]);
            assert_eq!(code, 0, "{name}: {err}");
            serde_json::from_str(&out).unwrap()
        };
        let (hybrid, astar) = (run("hybrid"), run("astar"));
        assert_eq!(hybrid["fallback"], false, "{name}");
        assert_eq!(hybrid["widenings"], 0, "{name}");
        let (h, a) = (
            hybrid["length"].as_f64().unwrap(),
            astar["length"].as_f64().unwrap(),
        );
        assert!(h >= a - 1e-9, "{name}: {h} below A*'s {a}");
    }
}
