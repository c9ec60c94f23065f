//! Every planner option is honoured or refused, never ignored: a walk over
//! every (command, planner, option) combination, against a table written
//! here independently of the library's.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::tomstar;
use serde_json::Value;

const MAP: &str = "maps/ryu2_multipath.map";

/// The JSON without what changes from run to run (times) or says what was
/// asked (`method`), so that two runs compare by what they planned.
fn planned(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !k.ends_with("_ms") && !k.ends_with("_s") && *k != "method")
                .map(|(k, v)| (k.clone(), planned(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(planned).collect()),
        v => v.clone(),
    }
}

/// The options with the values walked: for each, a value other than the
/// default and, for the move options, the default too.
const OPTIONS: [(&str, &[&str]); 8] = [
    ("--heuristic", &["dijkstra"]),
    ("--connectivity", &["4", "8"]),
    ("--corners", &["no-cut", "cut"]),
    ("--mmin", &["0.1"]),
    ("--mass", &["seed", "auto"]),
    ("--mass-factor", &["3"]),
    ("--max-iter", &["5"]),
    ("--solver", &["direct"]),
];

/// Whether `planner` (a `plan --planner` or a `compare --planners` name)
/// reads `option = value`, as the README says: `Some(true)` reads it and
/// plans differently, `Some(false)` reads it and the value is what it plans
/// with anyway, `None` does not read it (refused).
fn expected(planner: &str, option: &str, value: &str) -> Option<bool> {
    let astar_names = ["astar", "dijkstra", "euclidean", "manhattan", "octile"];
    let tom_named = ["tom-seed", "tom-euclidean"];
    let is_astar = astar_names.contains(&planner);
    let is_tom = planner == "tom" || tom_named.contains(&planner);
    match option {
        // Only plan has --heuristic, and only its A* reads it.
        "--heuristic" => (planner == "astar").then_some(true),
        // JPS and Theta* plan 8-connected without corner cutting, TOM
        // 8-connected with it: their own rule given is accepted.
        "--connectivity" => match planner {
            _ if is_astar || planner == "hybrid" => Some(value == "4"),
            _ => (value == "8").then_some(false),
        },
        "--corners" => match planner {
            _ if is_astar || planner == "hybrid" => Some(value == "no-cut"),
            "jps" | "theta" => (value == "no-cut").then_some(false),
            _ => (value == "cut").then_some(false),
        },
        "--mmin" | "--max-iter" | "--solver" => is_tom.then_some(true),
        // tom-seed and tom-euclidean name their mass.
        "--mass" => (planner == "tom").then_some(value != "auto"),
        "--mass-factor" => (planner == "tom").then_some(true),
        _ => unreachable!(),
    }
}

fn walk(command: &str, planners: &[&str]) {
    let json_flag: &[&str] = if command == "plan" {
        &["--json"]
    } else {
        &["--format", "json"]
    };
    let planner_flag = if command == "plan" {
        "--planner"
    } else {
        "--planners"
    };
    for &planner in planners {
        let mut base_args = vec![command, MAP, planner_flag, planner];
        base_args.extend_from_slice(json_flag);
        let (code, out, err) = tomstar(&base_args);
        assert!(matches!(code, 0 | 3), "{base_args:?}: {code} {err}");
        let base = planned(&serde_json::from_str(out.trim()).unwrap());
        for (option, values) in OPTIONS {
            if option == "--heuristic" && command != "plan" {
                continue;
            }
            for value in values.iter().copied() {
                let mut args = base_args.clone();
                args.extend_from_slice(&[option, value]);
                let (code, out, err) = tomstar(&args);
                match expected(planner, option, value) {
                    None => {
                        assert_eq!(code, 2, "{args:?} should be refused: {out}");
                        assert!(out.is_empty(), "{args:?}: stdout {out}");
                        assert!(
                            err.contains(option) && err.lines().count() == 1,
                            "{args:?}: the refusal names the option on one line: {err}"
                        );
                    }
                    Some(changes) => {
                        assert!(matches!(code, 0 | 3), "{args:?} should run: {code} {err}");
                        let got = planned(&serde_json::from_str(out.trim()).unwrap());
                        assert_eq!(
                            got != base,
                            changes,
                            "{args:?}: {}",
                            if changes {
                                "the option is accepted but changes nothing"
                            } else {
                                "the planner's own rule, given, changes what it plans"
                            }
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn plan_honours_or_refuses_every_option_for_every_planner() {
    walk("plan", &["astar", "tom", "jps", "theta", "hybrid"]);
}

#[test]
fn compare_honours_or_refuses_every_option_for_every_planner() {
    walk(
        "compare",
        &[
            "dijkstra",
            "euclidean",
            "manhattan",
            "octile",
            "tom",
            "tom-seed",
            "tom-euclidean",
            "jps",
            "theta",
            "hybrid",
        ],
    );
}

/// The options that turn each other off (issue 21, items 1 and 4).
#[test]
fn options_another_option_switches_off_are_refused() {
    for args in [
        &["--planner", "tom", "--mass", "seed", "--mass-factor", "3"][..],
        &[
            "--planner",
            "tom",
            "--mass",
            "euclidean",
            "--mass-factor",
            "3",
        ],
        &["--planner", "tom", "--mmin", "0.1", "--mass-factor", "3"],
        &["--connectivity", "4", "--corners", "no-cut"],
        &["--connectivity", "4", "--corners", "cut"],
        &[
            "--planner",
            "hybrid",
            "--connectivity",
            "4",
            "--corners",
            "cut",
        ],
    ] {
        let mut a = vec!["plan", MAP, "--json"];
        a.extend_from_slice(args);
        let (code, out, err) = tomstar(&a);
        assert_eq!(code, 2, "{a:?}: {out}");
        assert!(err.lines().count() == 1, "{err}");
    }
    // A 4-connected run has no corner rule to report.
    let (code, out, _) = tomstar(&["plan", MAP, "--connectivity", "4", "--json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["connectivity"], 4);
    assert!(v["corners"].is_null(), "{}", v["corners"]);
}

/// `compare`: a mass another row's name fixes is refused when no `tom` row
/// reads it, and two names that plan the same are one planner twice.
#[test]
fn compare_mass_reaches_only_the_tom_row() {
    let (code, _, err) = tomstar(&["compare", MAP, "--planners", "tom-seed", "--mass", "auto"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--mass"), "{err}");
    let (code, _, err) = tomstar(&[
        "compare",
        MAP,
        "--planners",
        "tom,tom-seed",
        "--mass",
        "seed",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("same planner"), "{err}");
}

/// `bench --repeat`: refused at 0 as in plan, and honoured with --quick.
#[test]
fn bench_repeat_is_honoured_or_refused() {
    let (code, _, err) = tomstar(&["bench", "--repeat", "0", "--quick"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--repeat"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, _, err) = tomstar(&[
        "bench", "--quick", "--repeat", "3", "--only", "replan", "--out", out,
    ]);
    assert_eq!(code, 0, "{err}");
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        report.contains("Repeats per measurement: 3"),
        "{}",
        report.lines().take(5).collect::<Vec<_>>().join("\n")
    );
}

/// `refine --coarsen` and `convert --coarsen` lose nothing without a word:
/// two of start, goal and stops in one block is refused, naming them.
#[test]
fn coarsening_refuses_to_lose_an_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cs.map");
    let out = out.to_str().unwrap();
    for k in ["20", "100"] {
        let (code, _, err) = tomstar(&["refine", "maps/ryu1_stopover.map", out, "--coarsen", k]);
        assert_eq!(code, 2, "--coarsen {k}: {err}");
        assert!(
            err.contains("ryu1_stopover.map") && err.contains("would lose the"),
            "{err}"
        );
        assert!(!std::path::Path::new(out).exists(), "nothing written");
    }
    // A factor that keeps them apart keeps all three; a side k does not
    // divide keeps its partial block (40 by 3: 14).
    let (code, _, err) = tomstar(&["refine", "maps/ryu1_stopover.map", out, "--coarsen", "3"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("(14x14)"), "{err}");
    let (code, json, _) = tomstar(&["plan", out, "--json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(json.trim()).unwrap();
    assert_eq!(v["stops"].as_array().unwrap().len(), 1);
    let (_, help, _) = tomstar(&["refine", "--help"]);
    assert!(!help.contains("loses its last partial block"), "{help}");
}

/// A map written as PNG reads back as the same map: cells, start, goal, stops.
#[test]
fn a_map_written_as_png_reads_back_the_same() {
    let dir = tempfile::tempdir().unwrap();
    for map in ["maps/ryu1_stopover.map", "maps/ryu2_multipath.map"] {
        let png = dir.path().join("x.png");
        let back = dir.path().join("back.map");
        let (code, _, err) = tomstar(&["convert", map, png.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let (code, _, err) = tomstar(&["convert", png.to_str().unwrap(), back.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let original = std::fs::read_to_string(map).unwrap();
        let again = std::fs::read_to_string(&back).unwrap();
        let cells = |s: &str| -> Vec<String> {
            s.lines()
                .map(|l| l.trim().replace(' ', ""))
                .filter(|l| !l.is_empty())
                .collect()
        };
        assert_eq!(cells(&again), cells(&original), "{map}");
        let (a, plan_png, _) = tomstar(&["plan", png.to_str().unwrap(), "--json"]);
        let (b, plan_map, _) = tomstar(&["plan", map, "--json"]);
        assert_eq!((a, b), (0, 0));
        let (p, q): (Value, Value) = (
            serde_json::from_str(plan_png.trim()).unwrap(),
            serde_json::from_str(plan_map.trim()).unwrap(),
        );
        assert_eq!(p["path"], q["path"]);
        assert_eq!(p["length"], q["length"]);
    }
}

/// A cost beyond the bound is refused where it is read, naming the bound;
/// a planner's numerical failure is that row's failure, the others' rows stay.
#[test]
fn costs_are_bounded_and_a_failure_is_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("m.map");
    std::fs::write(&map, "3,0\n0,4\n").unwrap();
    let costs = dir.path().join("c.csv");
    std::fs::write(&costs, "1,3e38\n3e38,1\n").unwrap();
    let (m, c) = (map.to_str().unwrap(), costs.to_str().unwrap());
    for args in [
        &["plan", m, "--planner", "tom", "--costs", c][..],
        &["compare", m, "--costs", c],
    ] {
        let (code, out, err) = tomstar(args);
        assert_eq!(code, 2, "{args:?}: {out}");
        assert!(
            err.contains("c.csv:1:3") && err.contains("1000000") && !err.contains('{'),
            "{err}"
        );
    }
    let (code, _, err) = tomstar(&["plan", m, "--grey-costs", "1e7"]);
    assert_eq!(code, 2);
    assert!(err.contains("1000000"), "{err}");
}

/// TOM says what happened: a bound its schedule never reached is not "the
/// iteration cap", and a tiny Mmin is not printed as 0.00000.
#[test]
fn tom_says_what_happened_to_its_mass() {
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--planner",
        "tom",
        "--mmin",
        "1e-9",
    ]);
    assert_eq!(code, 3, "{out}");
    assert!(!out.contains("0.00000"), "{out}");
    assert!(!out.contains("stopped early"), "{out}");
    assert!(out.contains("before its mass schedule"), "{out}");
    // The bound printed is the last round's: the restarts raised the one given.
    assert!(
        out.contains("Mmin 3.375e-9 (--mmin 1.000e-9 raised by the mass restarts)")
            && out.contains("3 mass restarts"),
        "{out}"
    );
    assert!(!out.contains(", converged,"), "{out}");
}

/// Every command's --help says what its exit statuses mean.
#[test]
fn help_gives_the_exit_statuses() {
    let (_, top, _) = tomstar(&["--help"]);
    assert!(top.contains("Exit status"), "{top}");
    for (command, codes) in [
        ("plan", &["0", "1", "2", "3"][..]),
        ("compare", &["0", "1", "2", "3"]),
        ("convert", &["0", "2"]),
        ("refine", &["0", "2"]),
        ("scen", &["0", "1", "2"]),
        ("replan", &["0", "2"]),
        ("bench", &["0", "2"]),
    ] {
        let (code, help, _) = tomstar(&[command, "--help"]);
        assert_eq!(code, 0);
        let section = help
            .split("Exit status")
            .nth(1)
            .unwrap_or_else(|| panic!("{command}: {help}"));
        for c in codes {
            assert!(
                section.contains(&format!("  {c} ")),
                "{command} {c}: {section}"
            );
        }
    }
}

/// A scenario line that contradicts its map, or starts on a wall, is bad
/// input (exit 2, naming the file and line), not a "mismatch".
#[test]
fn scen_lines_are_checked_against_their_map() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        "tests/fixtures/movingai/maze-32-32-4.map",
        dir.path().join("maze-32-32-4.map"),
    )
    .unwrap();
    let scen = dir.path().join("s.scen");
    let run = |body: &str| {
        std::fs::write(&scen, body).unwrap();
        tomstar(&["scen", scen.to_str().unwrap()])
    };
    // Claims 64x64 for a 32x32 map.
    let (code, out, err) =
        run("version 1\n0\tmaze-32-32-4.map\t64\t64\t28\t13\t27\t15\t2.41421356\n");
    assert_eq!(code, 2, "{out}");
    assert!(err.contains("s.scen:2:") && err.contains("32x32"), "{err}");
    // x 0, y 0 is '@'.
    let (code, out, err) =
        run("version 1\n0\tmaze-32-32-4.map\t32\t32\t0\t0\t27\t15\t2.41421356\n");
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains("s.scen:2:") && err.contains("blocked"),
        "{err}"
    );
    // The column points at the field: the goal's x, outside the map.
    let (code, out, err) =
        run("version 1\n0\tmaze-32-32-4.map\t32\t32\t28\t13\t99\t15\t2.41421356\n");
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains(
            "s.scen:2:32: the goal (x 99, y 15) is outside maze-32-32-4.map (width 32, height 32)"
        ),
        "{err}"
    );
    // An optimal length that is no length, and a negative coordinate.
    for (field, want) in [
        (
            "nan",
            "s.scen:2:38: field 9 (optimal length) 'nan' is not a number >= 0",
        ),
        (
            "-1",
            "s.scen:2:38: field 9 (optimal length) '-1' is not a number >= 0",
        ),
    ] {
        let (code, _, err) = run(&format!(
            "version 1\n0\tmaze-32-32-4.map\t32\t32\t28\t13\t27\t15\t{field}\n"
        ));
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(want), "{err}");
    }
    let (code, _, err) =
        run("version 1\n0\tmaze-32-32-4.map\t32\t32\t-3\t13\t27\t15\t2.41421356\n");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("s.scen:2:26: field 5 (start x) '-3' is not a whole number >= 0"),
        "{err}"
    );
    // A map that is not there is the line's error.
    let (code, _, err) = run("version 1\n0\tnowhere.map\t32\t32\t28\t13\t27\t15\t2.41421356\n");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("s.scen:2:3: its map: ") && err.contains("nowhere.map"),
        "{err}"
    );
    // A BOM is skipped.
    let (code, _, err) =
        run("\u{feff}version 1\n0\tmaze-32-32-4.map\t32\t32\t28\t13\t27\t15\t2.41421356\n");
    assert_eq!(code, 0, "{err}");
    // More jobs than cores run on the cores; --verbose lines have a header.
    let (code, out, _) = tomstar(&[
        "scen",
        "tests/fixtures/movingai/maze-32-32-4-random-1.scen",
        "--jobs",
        "1000",
        "--json",
    ]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    let cores = std::thread::available_parallelism().unwrap().get() as u64;
    assert!(v["jobs"].as_u64().unwrap() <= cores, "{v}");
    let (code, out, _) = tomstar(&[
        "scen",
        "tests/fixtures/movingai/maze-32-32-4-random-1.scen",
        "--verbose",
    ]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().next(), Some("line\tstart\tgoal\texpected\tgot"));
}

/// ROS YAML as strict as map_server; a missing image names the YAML.
#[test]
fn ros_yaml_is_as_strict_as_map_server() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tiny.pgm"),
        "P2\n5 3\n255\n254 254 254 254 254\n254 0 0 0 254\n254 254 254 254 254\n",
    )
    .unwrap();
    let yaml = dir.path().join("tiny.yaml");
    let good = "image: tiny.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n";
    let run = |body: &str| {
        std::fs::write(&yaml, body).unwrap();
        tomstar(&[
            "plan",
            yaml.to_str().unwrap(),
            "--start",
            "0,1",
            "--goal",
            "2,3",
        ])
    };
    assert_eq!(run(good).0, 0);
    assert_eq!(run(&format!("\u{feff}{good}")).0, 0, "a BOM is skipped");
    for (body, says) in [
        ("image: tiny.pgm\nresolution: 0.05\n", "origin"),
        (
            &good.replace("0.65", "0.1").replace("0.196", "0.9")[..],
            "free_thresh 0.9 is not below occupied_thresh 0.1",
        ),
        (
            &good.replace("image: tiny.pgm", "image: [unclosed")[..],
            "not a file name",
        ),
        (&good.replace("tiny.pgm", "gone.pgm")[..], "gone.pgm"),
        (&good.replace("0.65", "1.5")[..], "outside [0, 1]"),
    ] {
        let (code, out, err) = run(body);
        assert_eq!(code, 2, "{body}: {out}");
        assert!(
            err.contains("tiny.yaml") && err.contains(says),
            "{body}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

/// A BOM before a study map is skipped; the size limit and the inflation's
/// terms are in the help.
#[test]
fn bom_size_limit_and_inflation_help() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("b.map");
    std::fs::write(&m, "\u{feff}3,0\n0,4\n").unwrap();
    let (code, _, err) = tomstar(&["plan", m.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (_, help, _) = tomstar(&["plan", "--help"]);
    assert!(help.contains("8192x8192"), "{help}");
    let inflation = help.split("--inflation").nth(1).unwrap();
    let inflation = &inflation[..inflation.find("\n  -").unwrap_or(inflation.len())];
    assert!(inflation.contains("CLEARANCE is"), "{inflation}");
}

/// A planner that fails is its row's failure, really run: TOM capped at one
/// iteration has not formed a field (its mass bound is still the whole map),
/// a failure although a path exists. `compare` keeps the A* row and says
/// `planner_failed` for TOM's, exit 0 while a row found the path and 3 when
/// every row failed; `plan` exits 3. (Costs are bounded where they are read,
/// so they no longer make TOM's factorisation fail; the numerical failure
/// itself is injected in `compare`'s unit test.) No Rust debug value is
/// printed in any format.
#[test]
fn a_failing_planner_is_its_rows_failure() {
    let debug = |s: &str| {
        ["{ index", "Some(", "NonPositivePivot", "None"]
            .iter()
            .any(|d| s.contains(d))
    };
    let map = "maps/ryu2_multipath.map";
    let (code, out, err) = tomstar(&[
        "compare",
        map,
        "--planners",
        "octile,tom",
        "--max-iter",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Value> = serde_json::from_str(&out).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["method"], "A* Diagonal");
    assert_eq!(rows[0]["outcome"], "found");
    assert_eq!(rows[0]["length"], rows[0]["optimal"]);
    assert_eq!(rows[1]["outcome"], "planner_failed");
    assert_eq!(rows[1]["found"], false);
    assert!(rows[1]["path"].as_array().unwrap().is_empty());
    let message = rows[1]["message"].as_str().unwrap();
    assert!(message.contains("iteration cap"), "{message}");
    assert!(!debug(message) && !debug(&err), "{message} {err}");
    for format in ["table", "csv", "markdown"] {
        let (code, out, err) = tomstar(&[
            "compare",
            map,
            "--planners",
            "octile,tom",
            "--max-iter",
            "1",
            "--format",
            format,
        ]);
        assert_eq!(code, 0, "{format}: {err}");
        let lines: Vec<&str> = out
            .lines()
            .filter(|l| l.contains("A* Diagonal") || l.contains("TOM (auto)"))
            .collect();
        assert_eq!(lines.len(), 2, "{format}: {out}");
        assert!(lines[0].contains("61.2132"), "{format}: {out}");
        assert!(!debug(&out) && !debug(&err), "{format}: {out} {err}");
    }
    // Every row failing: exit 3, and every row is there.
    let (code, out, err) = tomstar(&[
        "compare",
        map,
        "--planners",
        "tom,tom-seed",
        "--max-iter",
        "1",
        "--json",
    ]);
    assert_eq!(code, 3, "{out} {err}");
    let rows: Vec<Value> = serde_json::from_str(&out).unwrap();
    assert_eq!(rows.len(), 2);
    assert!(
        rows.iter().all(|r| r["outcome"] == "planner_failed"),
        "{out}"
    );
    let (code, out, err) = tomstar(&["plan", map, "--planner", "tom", "--max-iter", "1"]);
    assert_eq!(code, 3, "{out} {err}");
    assert!(
        out.contains("failed") && !debug(&out) && !debug(&err),
        "{out} {err}"
    );
}

/// A command-line mistake is one line on stderr naming what is wrong and
/// where to read more, with exit status 2: clap's usage block and tips are
/// not printed, a negative number reads as a bad value (not an unknown
/// flag), a bad factor blames the option, a broken YAML is read as the ROS
/// YAML it claims to be, and an off-map start names the last row and column.
#[test]
fn usage_errors_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("broken.yaml");
    std::fs::write(&yaml, "not: [valid\n").unwrap();
    let out = dir.path().join("out.map");
    let yaml = yaml.display().to_string();
    let out = out.display().to_string();
    for (args, says) in [
        (
            vec!["plan", MAP, "--planner", "foo"],
            "invalid value 'foo' for '--planner <PLANNER>' [possible values: astar, tom, jps, theta, hybrid] (see tomstar plan --help)",
        ),
        (
            vec!["plan", MAP, "--repeat", "-3"],
            "'-3' is not a whole number of at least 1",
        ),
        (
            vec!["frobnicate"],
            "unrecognized subcommand 'frobnicate' (see tomstar --help)",
        ),
        (
            vec!["plan"],
            "not provided: <MAP> (see tomstar plan --help)",
        ),
        (
            vec!["plan", MAP, "--json", "--format", "text"],
            "cannot be used with",
        ),
        (
            vec!["plan", MAP, "--start", "100,100", "--goal", "1,1"],
            "(rows 0 to 39, columns 0 to 39)",
        ),
        (
            vec!["refine", MAP, &out, "--factor", "0"],
            "tomstar: --factor 0: the factor must be at least 1",
        ),
        (vec!["plan", &yaml], "map_server requires image"),
        // A number the standard library could not parse, in plain words.
        (
            vec!["refine", MAP, &out, "--factor", "-1"],
            "invalid value '-1' for '--factor <FACTOR>': not a whole number of at least 0",
        ),
        (
            vec!["bench", "--sizes", ""],
            "for '--sizes <SIZES>': empty: give a whole number",
        ),
        // Options no chosen part reads.
        (
            vec!["bench", "--only", "planners", "--sizes", "80"],
            "--sizes is read only by the sections study, hybrid, tom, which this --only leaves out",
        ),
        (
            vec!["bench", "--only", "terrain", "--tom-maps", "maps"],
            "--tom-maps is read only by the section tom",
        ),
        (
            vec![
                "plan",
                "maps/nav2_depot.map",
                "--unknown-free",
                "--grey-costs",
                "10",
            ],
            "cannot be used with",
        ),
    ] {
        let (code, stdout, stderr) = tomstar(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}: {stdout}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("tomstar: "), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
    assert!(!std::path::Path::new(&out).exists());
}

/// `generate` keeps what its help promises: a start and a goal (a size too
/// small for both is refused), no option it does not read, no picture
/// format but PNG; a `.tmap` name gives the terrain format, in `generate`
/// and `convert` alike, and it reads back as the same map.
#[test]
fn generate_refuses_what_it_cannot_keep_and_tmap_names_give_tmap() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name).display().to_string();
    for (args, says) in [
        (vec!["office", "--size", "5x5"], "too small for an office"),
        (vec!["maze", "--size", "2x2"], "too small for a maze"),
        (
            vec!["maze", "--size", "50x50", "--room", "5"],
            "--room does not apply to a maze",
        ),
        (
            vec!["office", "--size", "99x99", "--density", "0.3"],
            "--density does not apply",
        ),
        // A room below the least the generator builds, refused rather
        // than raised to it without a word.
        (
            vec!["office", "--size", "200x200", "--room", "5"],
            "--room 5: a room needs at least 12 cells a side",
        ),
    ] {
        let out = at("x.map");
        let mut full = vec!["generate", args[0], &out];
        full.extend(&args[1..]);
        let (code, _, stderr) = tomstar(&full);
        assert_eq!(code, 2, "{full:?}: {stderr}");
        assert!(stderr.contains(says), "{full:?}: {stderr}");
        assert!(!std::path::Path::new(&out).exists(), "{full:?} wrote a map");
    }
    let jpg = at("x.jpg");
    let (code, _, stderr) = tomstar(&["generate", "office", &jpg, "--size", "99x99"]);
    assert_eq!(code, 2, "{stderr}");
    let (tmap, plain) = (at("r.tmap"), at("r.map"));
    for out in [&tmap, &plain] {
        let (code, _, stderr) = tomstar(&["generate", "random", out, "--size", "30x30"]);
        assert_eq!(code, 0, "{stderr}");
    }
    let text = std::fs::read_to_string(&tmap).unwrap();
    assert!(text.starts_with("tomstar terrain"), "{text:.40}");
    let converted = at("c.tmap");
    let (code, _, _) = tomstar(&["convert", &plain, &converted]);
    assert_eq!(code, 0);
    assert!(
        std::fs::read_to_string(&converted)
            .unwrap()
            .starts_with("tomstar terrain")
    );
    let plan = |m: &str| tomstar(&["plan", m, "--json"]).1;
    let length = |json: String| serde_json::from_str::<Value>(&json).unwrap()["length"].clone();
    assert_eq!(length(plan(&tmap)), length(plan(&plain)));
    assert_eq!(length(plan(&converted)), length(plan(&plain)));
}
