//! The CLI as a subprocess: exit codes, the JSON shape, one-line errors.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::tomstar;
use std::process::Command;

#[test]
fn plan_json_has_the_documented_keys() {
    let (code, out, _) = tomstar(&["plan", "maps/ryu1_stopover.map", "--json", "--repeat", "3"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for key in [
        "planner",
        "heuristic",
        "found",
        "length",
        "expanded",
        "generated",
        "iterations",
        "time_ms",
        "times_ms",
        "path",
        "segments",
        "admissible",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["times_ms"].as_array().unwrap().len(), 3);
    assert_eq!(v["segments"].as_array().unwrap().len(), 2);
    assert!((v["length"].as_f64().unwrap() - 45.769553).abs() < 1e-5);
    assert_eq!(v["path"][0], serde_json::json!([19, 3]));
    assert_eq!(out.trim().lines().count(), 1, "exactly one JSON object");
}

#[test]
fn tom_json_has_its_extra_keys() {
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/ryu1_symmetric.map",
        "--planner",
        "tom",
        "--json",
    ]);
    assert_eq!(code, 0, "{out}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(v["expanded"].is_null());
    for key in [
        "mmin",
        "mass_mode",
        "objective",
        "volume",
        "side_cells",
        "timing",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in [
        "assembly_ms",
        "factor_ms",
        "solve_ms",
        "filter_ms",
        "oc_ms",
        "extract_ms",
    ] {
        assert!(v["timing"].get(key).is_some(), "missing timing.{key}");
    }
}

#[test]
fn exit_codes() {
    assert_eq!(tomstar(&["plan", "maps/unreachable.map"]).0, 1);
    assert_eq!(
        tomstar(&["plan", "maps/unreachable.map", "--planner", "tom"]).0,
        1
    );
    let (code, _, err) = tomstar(&["plan", "maps/nope.map"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("nope.map") && err.lines().count() == 1,
        "{err}"
    );
    assert_eq!(
        tomstar(&["plan", "maps/maze.map", "--heuristic", "bogus"]).0,
        2
    );
    assert_eq!(tomstar(&["plan"]).0, 2);
    assert_eq!(
        tomstar(&["plan", "maps/maze.map", "--start", "0,0", "--goal", "999,0"]).0,
        2
    );
    assert_eq!(tomstar(&["--help"]).0, 0);
}

#[test]
fn bad_file_names_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let f = dir.join("bad.map");
    std::fs::write(&f, "3,0\n0,7\n").unwrap();
    let (code, _, err) = tomstar(&["plan", f.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.trim_end()
            .ends_with("bad.map:2:3: value 7 is outside 0..4"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
}

#[test]
fn compare_convert_refine() {
    let (code, out, _) = tomstar(&[
        "compare",
        "maps/ryu2_multipath.map",
        "--planners",
        "dijkstra,octile,manhattan",
        "--format",
        "csv",
    ]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().count(), 4);
    assert!(out.starts_with("method,found,length"));
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let r = dir.join("r.map");
    assert_eq!(
        tomstar(&[
            "refine",
            "maps/ryu2_multipath.map",
            r.to_str().unwrap(),
            "--factor",
            "2"
        ])
        .0,
        0
    );
    let (code, out, _) = tomstar(&["plan", r.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(out.contains("length 122.4264"), "{out}");
    let png = dir.join("m.png");
    assert_eq!(
        tomstar(&["convert", "maps/maze.map", png.to_str().unwrap()]).0,
        0
    );
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
}

// Issue findings, one test each: what a newcomer ran and what it must say.

#[test]
fn compare_optimum_follows_each_planners_rules() {
    for rules in [
        vec!["--connectivity", "4"],
        vec!["--corners", "no-cut"],
        vec![],
    ] {
        let mut args = vec![
            "compare",
            "maps/ryu2_multipath.map",
            "--planners",
            "dijkstra,octile,tom",
            "--format",
            "json",
        ];
        args.extend(&rules);
        let (code, out, err) = tomstar(&args);
        assert_eq!(code, 0, "{err}");
        let rows: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
        assert_eq!(rows.len(), 3);
        for r in &rows {
            let gap = r["gap_pct"].as_f64().unwrap();
            assert!(gap >= 0.0, "{rules:?}: negative gap {r}");
            if r["planner"] == "astar" {
                assert_eq!(gap, 0.0, "{rules:?}: Dijkstra and octile are optimal: {r}");
            }
        }
        // TOM plans under its own rule, and the row says which.
        assert_eq!(rows[2]["connectivity"], 8);
        assert_eq!(rows[2]["corners"], "cut");
        if rules.first() == Some(&"--connectivity") {
            assert_eq!(rows[0]["connectivity"], 4);
            assert!((rows[0]["length"].as_f64().unwrap() - 70.0).abs() < 1e-9);
            assert!(err.contains("move under different rules"), "{err}");
        }
    }
}

#[test]
fn options_a_planner_does_not_use_are_refused() {
    for args in [
        vec![
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--connectivity",
            "4",
        ],
        vec![
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--corners",
            "no-cut",
        ],
        vec![
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--heuristic",
            "octile",
        ],
        vec!["plan", "maps/ryu2_multipath.map", "--mmin", "0.05"],
        vec!["plan", "maps/ryu2_multipath.map", "--max-iter", "10"],
        vec![
            "compare",
            "maps/ryu2_multipath.map",
            "--planners",
            "octile",
            "--mass",
            "seed",
        ],
        vec!["plan", "maps/ryu2_multipath.map", "--repeat", "0"],
        vec![
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--mmin",
            "0",
        ],
        vec![
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--mmin",
            "1.5",
        ],
        vec![
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--max-iter",
            "0",
        ],
    ] {
        let (code, out, err) = tomstar(&args);
        assert_eq!(code, 2, "{args:?}: {out} {err}");
        assert!(out.is_empty(), "{args:?}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    let (_, _, err) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--planner",
        "tom",
        "--connectivity",
        "4",
    ]);
    assert!(
        err.contains("--connectivity 4 is read by none of the planners that run (TOM (auto))"),
        "{err}"
    );
}

#[test]
fn tom_stopped_early_is_not_a_path() {
    // One iteration: the field has not formed (the mass bound is still the whole map).
    let (code, out, err) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--planner",
        "tom",
        "--max-iter",
        "1",
        "--json",
    ]);
    assert_eq!(code, 3, "{out} {err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["found"], false);
    assert_eq!(v["outcome"], "planner_failed");
    assert_eq!(v["converged"], false);
    assert!(v["rounds"].is_u64());
    assert!(v["path"].as_array().unwrap().is_empty());
    assert!(
        v["message"]
            .as_str()
            .unwrap()
            .contains("stopped at its iteration cap after 1 iterations"),
        "{v}"
    );
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--planner",
        "tom",
        "--max-iter",
        "1",
    ]);
    assert_eq!(code, 3);
    assert!(
        out.contains("failed") && out.contains("stopped at its iteration cap"),
        "{out}"
    );
}

#[test]
fn planner_failure_where_a_path_exists_has_its_own_status() {
    // Far too little mass: TOM's material cannot connect, though a free path exists.
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--planner",
        "tom",
        "--mass",
        "seed",
        "--mmin",
        "0.005",
        "--json",
    ]);
    assert_eq!(code, 3, "{out}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["outcome"], "planner_failed");
    // No path exists at all: exit 1, "no_path", for both planners.
    for planner in ["astar", "tom"] {
        let (code, out, _) = tomstar(&[
            "plan",
            "maps/unreachable.map",
            "--planner",
            planner,
            "--json",
        ]);
        assert_eq!(code, 1);
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v["outcome"], "no_path");
        assert_eq!(
            v["message"], "no free path connects start and goal",
            "{planner}"
        );
    }
}

#[test]
fn endpoints_errors_say_which_and_where() {
    let (code, _, err) = tomstar(&["plan", "maps/maze.map", "--start", "3,3", "--goal", "3,3"]);
    assert_eq!(code, 2);
    assert!(err.contains("same cell (3, 3)"), "{err}");
    // (0, 0) is an obstacle on the maze (its border).
    let (code, _, err) = tomstar(&["plan", "maps/maze.map", "--start", "1,1", "--goal", "0,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("the goal (0, 0) is on an obstacle"), "{err}");
    let (code, _, err) = tomstar(&["plan", "maps/maze.map", "--start", "-1,3", "--goal", "5,5"]);
    assert_eq!(code, 2);
    assert!(err.contains("row -1 is outside the map"), "{err}");
    assert!(!err.contains("-- -1"), "{err}");
    let (code, _, err) = tomstar(&["plan", "maps/maze.map", "--start", "1,1", "--goal", "999,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("the goal (999, 0) is outside"), "{err}");
}

#[test]
fn messages_name_the_way_out() {
    // A map without start and goal (a ROS map's case).
    let tmp = tempfile::tempdir().unwrap();
    let bare = tmp.path().join("bare.map");
    std::fs::write(&bare, "0,0,0\n0,1,0\n0,0,0\n").unwrap();
    let (code, _, err) = tomstar(&["plan", bare.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--start") && err.contains("--far-apart"),
        "{err}"
    );
    let (code, out, err) = tomstar(&["plan", bare.to_str().unwrap(), "--far-apart"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("path found"), "{out}");
    // The OS error once.
    let (code, _, err) = tomstar(&["plan", "maps"]);
    assert_eq!(code, 2);
    assert_eq!(err.matches("os error").count(), 1, "{err}");
    // Pictures are PNG only.
    let jpg = tmp.path().join("out.jpg");
    let (code, _, err) = tomstar(&["plan", "maps/maze.map", "--png", jpg.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains(".png"), "{err}");
    assert!(!jpg.exists());
    let (code, _, _) = tomstar(&["convert", "maps/maze.map", jpg.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(!jpg.exists());
    // bench: a real-map folder that does not exist is an error, not a silent omission.
    let (code, _, err) = tomstar(&[
        "bench",
        "--realmaps",
        "/nonexistent-tomstar-folder",
        "--out",
        tmp.path().join("b").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent-tomstar-folder"), "{err}");
    let (_, help, _) = tomstar(&["bench", "--help"]);
    assert!(!help.contains("about a minute"), "{help}");
}

#[test]
fn bench_runs_outside_the_repository() {
    // The study's cases are compiled in: a bench from another folder works.
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args([
            "bench", "--quick", "--repeat", "1", "--sizes", "40", "--out", "b",
        ])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let report = std::fs::read_to_string(tmp.path().join("b/report.md")).unwrap();
    assert!(report.contains("Table 4.1"));
    assert!(report.contains("Re-planning: D* Lite repairs"), "{report}");
    // The shipped real maps are compiled in too: no maps/ is needed here.
    assert!(!err.contains("skipped"), "{err}");
    assert!(report.contains("nav2_depot.map (shipped)"), "{report}");
    // The hybrid's section: one row per study case and size, A* beside it.
    assert!(report.contains("## Hybrid TOM -> A*"));
    let csv = std::fs::read_to_string(tmp.path().join("b/hybrid.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for key in [
        "astar_expanded",
        "hybrid_expanded",
        "tom_ms",
        "hybrid_astar_ms",
        "gap_pct",
    ] {
        assert!(header.contains(&key), "{key} in {header:?}");
    }
    let gap = header.iter().position(|k| *k == "gap_pct").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Six cases, the size 40, and the two shipped real maps as scanned and
    // blocked.
    assert_eq!(
        rows.len(),
        11,
        "six cases, the size 40, four real-map rows: {csv}"
    );
    // Every study case has a path: the hybrid finds one (a gap) on each.
    assert!(rows.iter().all(|r| !r[gap].is_empty()), "{csv}");
}

#[test]
fn one_json_schema_for_plan_and_compare() {
    let (_, plan, _) = tomstar(&["plan", "maps/ryu1_stopover.map", "--json"]);
    let p: serde_json::Value = serde_json::from_str(plan.trim()).unwrap();
    assert_eq!(p["map"]["rows"], 40);
    assert_eq!(p["start"], serde_json::json!([19, 3]));
    assert_eq!(p["stops"].as_array().unwrap().len(), 1);
    assert_eq!(p["connectivity"], 8);
    assert_eq!(p["corners"], "cut");
    assert!(
        p["units"]["cells"]
            .as_str()
            .unwrap()
            .contains("row 0 at the top")
    );
    // A* has no iterations of its own: its work is `expanded`.
    assert!(p["iterations"].is_null());
    assert!(p["expanded"].as_u64().unwrap() > 0);
    // TOM's keys are present and null for A*.
    assert!(p.get("mmin").unwrap().is_null());
    let (_, cmp, _) = tomstar(&[
        "compare",
        "maps/ryu1_stopover.map",
        "--planners",
        "octile",
        "--format",
        "json",
    ]);
    let c: Vec<serde_json::Value> = serde_json::from_str(&cmp).unwrap();
    for key in [
        "planner",
        "heuristic",
        "outcome",
        "found",
        "length",
        "expanded",
        "iterations",
        "mmin",
        "message",
        "connectivity",
        "corners",
    ] {
        assert_eq!(
            c[0][key], p[key],
            "{key} differs between plan --json and compare json"
        );
    }
    // CSV: missing values are empty, never "-".
    let (_, csv, _) = tomstar(&[
        "compare",
        "maps/ryu1_stopover.map",
        "--planners",
        "octile",
        "--format",
        "csv",
    ]);
    assert!(!csv.contains(",-"), "{csv}");
    assert!(csv.lines().next().unwrap().contains("gap_pct"));
    // Bad input with --json: stdout stays empty, the error is on stderr.
    let (code, out, err) = tomstar(&["plan", "maps/nope.map", "--json"]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(err.contains("nope.map"));
}

#[test]
fn jps_and_theta_plan_without_corner_cutting_and_refuse_it() {
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/ryu1_stopover.map",
        "--planner",
        "jps",
        "--json",
    ]);
    assert_eq!(code, 0);
    let jps: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/ryu1_stopover.map",
        "--corners",
        "no-cut",
        "--json",
    ]);
    assert_eq!(code, 0);
    let astar: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(jps["planner"], "jps");
    assert_eq!(jps["corners"], "no-cut");
    let (j, a) = (
        jps["length"].as_f64().unwrap(),
        astar["length"].as_f64().unwrap(),
    );
    assert!(
        (j - a).abs() < 1e-9,
        "JPS {j} vs A* no-cut {a}, through the stopover"
    );
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/ryu1_stopover.map",
        "--planner",
        "theta",
        "--json",
    ]);
    assert_eq!(code, 0);
    let theta: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(theta["length"].as_f64().unwrap() <= a + 1e-9);
    let path = theta["path"].as_array().unwrap();
    assert_eq!(path.first().unwrap(), &serde_json::json!([19, 3]));
    assert!(
        path.contains(&serde_json::json!([5, 20])),
        "the stopover is a waypoint"
    );
    for planner in ["jps", "theta"] {
        let (code, _, err) = tomstar(&[
            "plan",
            "maps/ryu1_stopover.map",
            "--planner",
            planner,
            "--corners",
            "cut",
        ]);
        assert_eq!(code, 2, "{planner}");
        assert!(
            err.contains("--corners cut is read by none")
                && err.contains("always plans with --corners no-cut"),
            "{err}"
        );
        let (code, _, err) = tomstar(&[
            "plan",
            "maps/ryu1_stopover.map",
            "--planner",
            planner,
            "--connectivity",
            "4",
        ]);
        assert_eq!(code, 2, "{err}");
    }
    let (code, _, _) = tomstar(&["plan", "maps/unreachable.map", "--planner", "jps"]);
    assert_eq!(code, 1);
    let (code, _, _) = tomstar(&["plan", "maps/unreachable.map", "--planner", "theta"]);
    assert_eq!(code, 1);
}

#[test]
fn scen_json_is_one_object() {
    let (code, out, _) = tomstar(&[
        "scen",
        "tests/fixtures/movingai/maze-32-32-4-random-1.scen",
        "--planner",
        "jps",
        "--jobs",
        "2",
        "--json",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["problems"], 395);
    assert_eq!(v["matched"], 395);
    assert_eq!(v["mismatched"], 0);
    assert_eq!(v["jobs"], 2);
    assert!(v["search_ms"].as_f64().unwrap() > 0.0);
    assert!(v["expanded"].as_u64().unwrap() > 0);
}

#[test]
fn hybrid_json_has_its_extra_keys() {
    let (code, out, err) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--planner",
        "hybrid",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["planner"], "hybrid");
    assert!(v["tom_ms"].as_f64().unwrap() > 0.0);
    assert!(v["astar_ms"].as_f64().unwrap() >= 0.0);
    // The corridor is part of the 40x40 map, and here TOM's channel suffices.
    let corridor = v["corridor_cells"].as_u64().unwrap();
    assert!(corridor > 0 && corridor < 1600, "{corridor}");
    assert_eq!(v["widenings"], 0);
    assert_eq!(v["fallback"], false);
    assert!(v["length"].as_f64().unwrap() >= 61.2132 - 1e-4);
    let legs: u64 = v["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["work"].as_u64().unwrap())
        .sum();
    assert_eq!(v["expanded"].as_u64(), Some(legs));
    // No path exists: the whole-map A* says so, exit 1.
    let (code, out, _) = tomstar(&[
        "plan",
        "maps/unreachable.map",
        "--planner",
        "hybrid",
        "--json",
    ]);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["outcome"], "no_path");
    assert_eq!(v["fallback"], true);
    // A* planners have the keys, null.
    let (_, out, _) = tomstar(&["plan", "maps/ryu2_multipath.map", "--json"]);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(v["tom_ms"].is_null() && v["fallback"].is_null());
    // compare names it and carries the same extras in JSON.
    let (code, out, _) = tomstar(&[
        "compare",
        "maps/ryu2_multipath.map",
        "--planners",
        "octile,hybrid",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    let rows: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
    assert_eq!(rows[1]["planner"], "hybrid");
    assert_eq!(rows[1]["fallback"], false);
    assert!(rows[1]["corridor_cells"].as_u64().unwrap() > 0);
    assert!(rows[0]["corridor_cells"].is_null());
    // Options it does not use are refused, exit 2.
    for extra in [["--heuristic", "manhattan"], ["--mmin", "0.1"]] {
        let mut args = vec!["plan", "maps/ryu2_multipath.map", "--planner", "hybrid"];
        args.extend(extra);
        let (code, _, err) = tomstar(&args);
        assert_eq!(code, 2, "{extra:?}");
        assert!(err.contains(extra[0]), "{err}");
    }
}

#[test]
fn terrain_flags_plan_on_costs_clearance_and_inflation() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let map = d.join("m.map");
    // A wall with two gaps: a short route through column 2's top gap, a long
    // one round the bottom. A costly band over the short route sends A* round.
    std::fs::write(&map, "3,0,0,0,0\n0,1,0,1,0\n0,1,1,1,0\n0,0,0,0,4\n").unwrap();
    let costs = d.join("c.csv");
    std::fs::write(&costs, "1,1,50,1,1\n1,0,50,0,1\n1,0,0,0,1\n1,1,1,1,1\n").unwrap();
    let m = map.to_str().unwrap();
    let c = costs.to_str().unwrap();
    let (code, out, err) = tomstar(&["plan", m, "--costs", c, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let (len, cost) = (v["length"].as_f64().unwrap(), v["cost"].as_f64().unwrap());
    assert!(cost < 50.0, "the band is walked round: {out}");
    assert!(
        (cost - len).abs() < 1e-9,
        "round the bottom, every cell costs 1: {out}"
    );
    assert!(v["segments"][0]["cost"].as_f64().is_some());
    // A start inside the cleared zone: exit 1, naming it.
    let (code, out, _) = tomstar(&["plan", m, "--clearance", "1.5"]);
    assert_eq!(code, 1);
    assert!(
        out.contains("start (0, 0)") && out.contains("clearance"),
        "{out}"
    );
    // Inflation makes costs non-uniform: JPS refuses with exit 2.
    let (code, _, err) = tomstar(&["plan", m, "--inflation", "2,1", "--planner", "jps"]);
    assert_eq!(code, 2);
    assert!(err.contains("uniform cost"), "{err}");
    // Compare's gap is on cost.
    let (code, out, err) = tomstar(&[
        "compare",
        m,
        "--costs",
        c,
        "--planners",
        "octile,dijkstra",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
    for r in &rows {
        assert_eq!(r["gap_pct"].as_f64(), Some(0.0));
        assert_eq!(r["optimal"], r["cost"]);
    }
}

#[test]
fn bad_costs_files_exit_2_with_file_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let map = d.join("m.map");
    std::fs::write(&map, "3,0,0\n0,1,4\n").unwrap();
    for (text, want) in [
        (
            "1,1\n1,1,1\n",
            "c.csv:1:4: row has 2 costs, the map has 3 columns",
        ),
        (
            "1,1,1\n",
            "c.csv:2:1: the costs end after 1 rows, the map has 2 rows",
        ),
        (
            "1,0.5,1\n1,1,1\n",
            "c.csv:1:3: the cost 0.5 is not a number from 1 to 1000000",
        ),
        ("1,1,NaN\n1,1,1\n", "c.csv:1:5: the cost NaN"),
        ("1,1,1\ninf,1,1\n", "c.csv:2:1: the cost inf"),
        ("1,1,1\n1,1,carpet\n", "c.csv:2:5: 'carpet' is not a number"),
        ("", "c.csv:1:1: no costs"),
    ] {
        let costs = d.join("c.csv");
        std::fs::write(&costs, text).unwrap();
        let (code, out, err) = tomstar(&[
            "plan",
            map.to_str().unwrap(),
            "--costs",
            costs.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{text:?}: {err}");
        assert!(out.is_empty());
        assert!(
            err.contains(want),
            "{text:?}: {err:?} should contain {want:?}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    for bad in [
        ["--clearance", "-1"],
        ["--clearance", "nan"],
        ["--inflation", "3"],
        ["--inflation", "3,-1"],
    ] {
        let (code, _, err) = tomstar(&["plan", map.to_str().unwrap(), bad[0], bad[1]]);
        assert_eq!(code, 2, "{bad:?}: {err}");
        assert!(err.contains(bad[0]), "{err}");
    }
}

#[test]
fn a_terrain_map_keeps_costs_clearance_and_inflation_through_convert() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let src = d.join("t.tmap");
    let text = "tomstar terrain 1\nclearance 0.5\ninflation 3 1.5\nmap\n3,0,0,0\n0,0,1,0\n0,0,0,4\ncosts\n1,2,2,1\n1,1.5,1,1\n1,1,1,1\n";
    std::fs::write(&src, text).unwrap();
    let out = d.join("copy.map");
    let (code, _, err) = tomstar(&["convert", src.to_str().unwrap(), out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), text);
    let (code, a, _) = tomstar(&["plan", src.to_str().unwrap(), "--json"]);
    let (_, b, _) = tomstar(&["plan", out.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0);
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(a.trim()).unwrap(),
        serde_json::from_str(b.trim()).unwrap(),
    );
    assert_eq!(a["cost"], b["cost"]);
    assert!(a["cost"].as_f64().unwrap() > a["length"].as_f64().unwrap());
}

#[test]
fn ros_grey_levels_become_costs_with_grey_costs() {
    let tmp = tempfile::tempdir().unwrap();
    let pgm = tmp.path().join("grey.pgm");
    // 3 rows of 5: a mid-grey column in the middle (p = 0.5, between the
    // thresholds 0.196 and 0.65), free elsewhere.
    std::fs::write(
        &pgm,
        "P2\n5 3\n255\n254 254 128 254 254\n254 254 128 254 254\n254 254 128 254 254\n",
    )
    .unwrap();
    let p = pgm.to_str().unwrap();
    let args = ["plan", p, "--start", "1,0", "--goal", "1,4", "--json"];
    // Without the option grey is unknown, an obstacle: no path.
    let (code, _, _) = tomstar(&args);
    assert_eq!(code, 1);
    let mut with = args.to_vec();
    with.extend(["--grey-costs", "10"]);
    let (code, out, err) = tomstar(&with);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let (len, cost) = (v["length"].as_f64().unwrap(), v["cost"].as_f64().unwrap());
    // Crossing the grey column: two half steps at 1 + 9 (0.5 - 0.196) / (0.65 - 0.196).
    let c = 1.0 + 9.0 * ((127.0 / 255.0) - 0.196) / (0.65 - 0.196);
    assert!((len - 4.0).abs() < 1e-9, "{out}");
    assert!(
        (cost - (3.0 + c)).abs() < 1e-4,
        "{cost} against {}",
        3.0 + c
    );
    let (code, _, err) = tomstar(&["plan", p, "--grey-costs", "0.5"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn bench_only_runs_the_sections_asked_for() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    let (code, _, err) = tomstar(&[
        "bench",
        "--only",
        "planners,replan",
        "--repeat",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## More planners"), "{report}");
    // The shipped real maps are compiled in: their rows do not depend on
    // the folder the bench runs from (this one runs from the clone).
    assert!(report.contains("nav2_depot.map (shipped)"), "{report}");
    assert!(report.contains("Re-planning: D* Lite repairs"), "{report}");
    assert!(!report.contains("Table 4.1"), "{report}");
    assert!(!report.contains("## Hybrid TOM -> A*"), "{report}");
    // An unknown section is a usage error naming the choices.
    let (code, _, err) = tomstar(&[
        "bench",
        "--only",
        "everything",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("planners"), "{err}");
}

/// `--far-apart` places the ends under the strictest move rule of the
/// planners run: a corner-cutting placement would put an end on a diagonal
/// tail (cells meeting only at corners) that JPS, Theta* and no-cut A* cannot
/// leave.
#[test]
fn far_apart_follows_the_planners_move_rule() {
    let tmp = tempfile::tempdir().unwrap();
    let map = tmp.path().join("tail.map");
    std::fs::write(
        &map,
        "0,0,0,1,1,1\n0,0,0,1,1,1\n0,0,0,1,1,1\n1,1,1,0,1,1\n1,1,1,1,0,1\n1,1,1,1,1,0\n",
    )
    .unwrap();
    let m = map.to_str().unwrap();
    // Corner cutting: the tail's end is one end (5, 5) to (0, 0), 5 diagonals.
    let (code, out, err) = tomstar(&["plan", m, "--far-apart", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["found"], true);
    assert!((v["length"].as_f64().unwrap() - 5.0 * 2f64.sqrt()).abs() < 1e-9);
    // JPS and no-cut planners: both ends inside the 3x3 block.
    for args in [
        &["plan", m, "--far-apart", "--planner", "jps", "--json"][..],
        &["plan", m, "--far-apart", "--planner", "theta", "--json"][..],
        &["plan", m, "--far-apart", "--corners", "no-cut", "--json"][..],
    ] {
        let (code, out, err) = tomstar(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["found"], true, "{args:?}: {out}");
    }
    // compare: the strictest of its planners (JPS), so every row finds it.
    let (code, out, err) = tomstar(&[
        "compare",
        m,
        "--far-apart",
        "--planners",
        "octile,jps",
        "--format",
        "csv",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.lines().filter(|l| l.contains(",yes,")).count(),
        2,
        "{out}"
    );
}

/// Input the readers used to accept or misname: each is exit 2 with a line
/// naming the file and what is wrong.
#[test]
fn inputs_refused_with_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let at = |name: &str, bytes: &[u8]| {
        let p = tmp.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p.to_str().unwrap().to_string()
    };
    let over = at("over.pgm", b"P2\n2 2\n255\n0 255\n300 7\n");
    let p7 = at("p7.pgm", b"P7\nWIDTH 2\nHEIGHT 2\n");
    let empty = at("empty.scen", b"");
    for (args, says) in [
        (
            vec!["plan", &over, "--start", "0,0", "--goal", "0,1"],
            "above its maxval 255",
        ),
        (
            vec!["plan", &p7, "--start", "0,0", "--goal", "0,1"],
            "only greyscale PGM",
        ),
        (
            vec!["plan", "maps/maze.map", "--unknown-free"],
            "--unknown-free applies to ROS maps",
        ),
        (
            vec!["plan", "maps/maze.map", "--grey-costs", "3"],
            "--grey-costs applies to ROS maps",
        ),
        (vec!["scen", &empty], "empty"),
        (vec!["refine", "maps/maze.map", "x.map"], "--factor"),
    ] {
        let (code, out, err) = tomstar(&args);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: {out}");
    }
}

/// `bench --only tom`: a row per map, from the refinement series, the study's
/// cases and every map of a `--tom-maps` folder (a ROS map in a subfolder read
/// through its YAML, not its image alone), each with TOM's iterations, rounds
/// and solver; the quick run leaves the section out unless asked.
#[test]
fn bench_tom_section_has_a_row_per_map() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("maps");
    std::fs::create_dir_all(dir.join("ros")).unwrap();
    std::fs::copy("maps/maze.map", dir.join("maze.map")).unwrap();
    // A 24x24 ROS map: free (254) with a wall across the middle but a gap.
    let mut pgm = b"P5\n24 24\n255\n".to_vec();
    for r in 0..24 {
        for c in 0..24 {
            pgm.push(if r == 12 && c > 4 { 0 } else { 254 });
        }
    }
    std::fs::write(dir.join("ros/room.pgm"), pgm).unwrap();
    std::fs::write(
        dir.join("ros/room.yaml"),
        "image: room.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let out = tmp.path().join("b");
    let (code, _, err) = tomstar(&[
        "bench",
        "--quick",
        "--only",
        "tom",
        "--repeat",
        "1",
        "--sizes",
        "40",
        "--no-realmaps",
        "--tom-maps",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(out.join("tom_maps.csv")).unwrap();
    let names: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "ryu2_multipath.map refined to 40x40",
            "ryu1_symmetric.map",
            "ryu2_multipath.map",
            "astar_challenge.map",
            "maze.map",
            "ryu1_stopover.map",
            "ryu2_stopover.map",
            "maze.map",
            "ros/room.yaml",
        ],
        "{csv}"
    );
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        // A path, as long as the optimum or longer, after some iterations.
        let (astar, tom): (f64, f64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        assert!(tom >= astar - 1e-9 && tom < 1.2 * astar, "{line}");
        assert!(f[6].parse::<u64>().unwrap() >= 1, "{line}");
        assert!(["mg", "direct", "recycled"].contains(&f[8]), "{line}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## TOM on every map"), "{report}");
    // A quick run of every section leaves it out; the full run and --only keep it.
    use tomstar::bench::{BenchConfig, BenchSection};
    assert!(!BenchConfig::quick().runs(BenchSection::Tom));
    assert!(BenchConfig::full().runs(BenchSection::Tom));
    let only = BenchConfig {
        only: vec![BenchSection::Tom],
        ..BenchConfig::quick()
    };
    assert!(only.runs(BenchSection::Tom) && !only.runs(BenchSection::Study));
}
