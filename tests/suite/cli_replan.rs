//! `tomstar replan` as a subprocess: one JSON object per step, repaired
//! lengths equal to A* from scratch, every step run (exit 0) found or not, and
//! one-line errors naming the edit file's line (exit 2).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::tomstar;
use std::path::Path;

/// A 7x7 room, start (3, 0), goal (3, 6).
const ROOM: &str = "0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n3,0,0,0,0,0,4\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n";

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn every_step_is_a_json_line_and_matches_a_star_from_scratch() {
    let tmp = tempfile::tempdir().unwrap();
    let map = write(tmp.path(), "room.map", ROOM);
    // Step 1: a wall across column 3 with a gap at row 6; step 2: the gap
    // closes (no path); step 3: the middle opens again.
    let mut edits = String::from("step,row,col,value\n");
    for r in 0..6 {
        edits += &format!("1,{r},3,1\n");
    }
    edits += "2,6,3,1\n3,3,3,0\n";
    let edits = write(tmp.path(), "edits.csv", &edits);
    for corners in ["cut", "no-cut"] {
        let (code, out, err) = tomstar(&[
            "replan",
            &map,
            "--edits",
            &edits,
            "--corners",
            corners,
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let steps: Vec<serde_json::Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(steps.len(), 4);
        for (k, v) in steps.iter().enumerate() {
            assert_eq!(v["step"], k);
            for key in [
                "found",
                "length",
                "path",
                "expanded",
                "time_ms",
                "scratch_length",
                "scratch_expanded",
                "scratch_time_ms",
            ] {
                assert!(v.get(key).is_some(), "missing {key}");
            }
            let (a, b) = (v["length"].as_f64(), v["scratch_length"].as_f64());
            assert_eq!(a.is_some(), b.is_some(), "step {k}: {v}");
            assert!(
                a.zip(b).is_none_or(|(a, b)| (a - b).abs() < 1e-9),
                "step {k}: {v}"
            );
        }
        assert_eq!(steps[0]["length"], 6.0);
        assert_eq!(steps[0]["path"][0], serde_json::json!([3, 0]));
        // Around the wall through the gap at the bottom.
        let detour = steps[1]["length"].as_f64().unwrap();
        assert!(detour > 6.0 + 1e-9);
        assert_eq!(
            steps[1]["path"].as_array().unwrap().last().unwrap(),
            &serde_json::json!([3, 6])
        );
        assert_eq!(steps[2]["found"], false);
        assert!(steps[2]["length"].is_null());
        assert_eq!(steps[2]["path"], serde_json::json!([]));
        assert_eq!(steps[3]["found"], true);
        assert_eq!(steps[3]["length"], 6.0);
    }
    let (code, out, _) = tomstar(&["replan", &map, "--edits", &edits, "--connectivity", "4"]);
    assert_eq!(code, 0);
    let header = out.lines().next().unwrap();
    assert!(header.contains("scratch_expanded"), "{header}");
    // The header, four steps, and why step 2 has no path.
    assert_eq!(out.lines().count(), 6, "{out}");
    let why = out.lines().last().unwrap();
    assert!(why.starts_with("step 2: ") && why.contains("no"), "{out}");
}

#[test]
fn bad_edits_name_their_line() {
    let tmp = tempfile::tempdir().unwrap();
    let map = write(tmp.path(), "room.map", ROOM);
    let cases = [
        (
            "step,row,col,value\n1,1,1,1\n1,3,0,1\n",
            "edits.csv:3:1: cell (3, 0) is the start",
        ),
        (
            "step,row,col,value\n1,3,6,0\n",
            "edits.csv:2:1: cell (3, 6) is the goal",
        ),
        (
            "step,row,col,value\n1,7,0,1\n",
            "edits.csv:2:1: cell (7, 0) is outside the 7x7 map",
        ),
        (
            "step,row,col,value\n1,1,1,2\n",
            "edits.csv:2:7: value 2 is neither 0",
        ),
        (
            "step,row,col,value\n1,1,1\n",
            "edits.csv:2:1: expected 4 fields",
        ),
        (
            "step,row,col,value\n1,-1,1,1\n",
            "edits.csv:2:3: row '-1' is not a whole number",
        ),
        (
            "step,row,col,value\n0,1,1,1\n",
            "edits.csv:2:1: step 0 is the first plan",
        ),
        (
            "row,col,value\n",
            "edits.csv:1:1: expected the header 'step,row,col,value'",
        ),
    ];
    for (text, want) in cases {
        let edits = write(tmp.path(), "edits.csv", text);
        let (code, out, err) = tomstar(&["replan", &map, "--edits", &edits]);
        assert_eq!(code, 2, "{text}");
        assert!(out.is_empty());
        assert!(err.contains(want), "{err} lacks {want}");
        assert_eq!(err.trim().lines().count(), 1);
    }
    // An edit on a stopover: exit 2 with its line.
    let edits = write(
        tmp.path(),
        "edits.csv",
        "step,row,col,value\n1,1,1,1\n1,0,0,1\n",
    );
    let stops = write(tmp.path(), "stops.map", &ROOM.replacen("0", "2", 1));
    let (code, out, err) = tomstar(&["replan", &stops, "--edits", &edits]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(
        err.contains("edits.csv:3:1: cell (0, 0) is a stopover"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1);
    let (code, _, err) = tomstar(&["replan", &map, "--edits", "no/such.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("no/such.csv"), "{err}");
}

fn json_lines(out: &str) -> Vec<serde_json::Value> {
    out.lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn stopovers_are_replanned_leg_by_leg() {
    let tmp = tempfile::tempdir().unwrap();
    // Stops at (0, 3) and (6, 3): the path goes up, across, and down again.
    let mut rows: Vec<String> = ROOM.lines().map(str::to_string).collect();
    rows[0] = "0,0,0,2,0,0,0".into();
    rows[6] = "0,0,0,2,0,0,0".into();
    let map = write(tmp.path(), "stops.map", &(rows.join("\n") + "\n"));
    // Step 1: a wall across row 1 from column 1 to 5: the stop at the top is
    // reached round its ends.
    let mut edits = String::from("step,row,col,value\n");
    for c in 1..6 {
        edits += &format!("1,1,{c},1\n");
    }
    let edits = write(tmp.path(), "edits.csv", &edits);
    let (code, out, err) = tomstar(&["replan", &map, "--edits", &edits, "--json"]);
    assert_eq!(code, 0, "{err}");
    let steps = json_lines(&out);
    assert_eq!(steps.len(), 2);
    // Step 0 is what plan finds (the same leg order).
    let (code, planned, err) = tomstar(&["plan", &map, "--json"]);
    assert_eq!(code, 0, "{err}");
    let planned: serde_json::Value = serde_json::from_str(planned.trim()).unwrap();
    let first = steps[0]["length"].as_f64().unwrap();
    assert!((first - planned["length"].as_f64().unwrap()).abs() < 1e-9);
    for v in &steps {
        let path = v["path"].as_array().unwrap();
        assert_eq!(path[0], serde_json::json!([3, 0]));
        assert_eq!(path.last().unwrap(), &serde_json::json!([3, 6]));
        for stop in [[0, 3], [6, 3]] {
            assert!(path.contains(&serde_json::json!(stop)), "{v}");
        }
        let (a, b) = (v["length"].as_f64(), v["scratch_length"].as_f64());
        assert!((a.unwrap() - b.unwrap()).abs() < 1e-9, "{v}");
    }
    assert!(steps[1]["length"].as_f64().unwrap() > first + 1e-9);
}

#[test]
fn costs_replace_the_map_files_costs_as_in_plan() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // plan's terrain test map: a costly band over the short route.
    let map = write(d, "m.map", "3,0,0,0,0\n0,1,0,1,0\n0,1,1,1,0\n0,0,0,0,4\n");
    let costs = write(d, "c.csv", "1,1,50,1,1\n1,0,50,0,1\n1,0,0,0,1\n1,1,1,1,1\n");
    // Step 1 closes the long route round the bottom: through the band.
    let edits = write(d, "edits.csv", "step,row,col,value\n1,3,2,1\n");
    let (code, out, err) = tomstar(&[
        "replan", &map, "--edits", &edits, "--costs", &costs, "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let steps = json_lines(&out);
    let (code, planned, err) = tomstar(&["plan", &map, "--costs", &costs, "--json"]);
    assert_eq!(code, 0, "{err}");
    let planned: serde_json::Value = serde_json::from_str(planned.trim()).unwrap();
    let cost = |v: &serde_json::Value| v["cost"].as_f64().unwrap();
    assert!((cost(&steps[0]) - cost(&planned)).abs() < 1e-9, "{out}");
    assert!(cost(&steps[0]) < 50.0, "the band is walked round: {out}");
    assert!(cost(&steps[1]) > 50.0, "through the band: {out}");
    assert!((cost(&steps[1]) - steps[1]["scratch_cost"].as_f64().unwrap()).abs() < 1e-6);
    // Without --costs every cell costs 1: cost is length.
    let (_, out, _) = tomstar(&["replan", &map, "--edits", &edits, "--json"]);
    let plain = json_lines(&out);
    assert_eq!(plain[0]["cost"], plain[0]["length"]);
    // A bad costs file: exit 2, the file, its line and column, one line.
    let bad = write(
        d,
        "bad.csv",
        "1,1,1,1,1\n0.5,1,1,1,1\n1,1,1,1,1\n1,1,1,1,1\n",
    );
    let (code, out, err) = tomstar(&["replan", &map, "--edits", &edits, "--costs", &bad]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(
        err.contains("bad.csv:2:1: the cost 0.5 is not a number from 1 to 1000000"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1);
    let (code, _, err) = tomstar(&["replan", &map, "--edits", &edits, "--costs", "no/such.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("no/such.csv"), "{err}");
}

#[test]
fn clearance_and_inflation_follow_the_edits_as_plan_sees_them() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let map = write(d, "room.map", ROOM);
    // Step 1: an obstacle next to the start: with clearance 1 the start lies
    // in the cleared zone (no path); step 2 takes it away again.
    let edits = write(d, "edits.csv", "step,row,col,value\n1,2,0,1\n2,2,0,0\n");
    let (code, out, err) = tomstar(&[
        "replan",
        &map,
        "--edits",
        &edits,
        "--clearance",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let steps = json_lines(&out);
    assert_eq!(steps.len(), 3);
    assert_eq!(steps[0]["length"], 6.0);
    assert_eq!(steps[1]["found"], false, "{out}");
    assert_eq!(steps[1]["scratch_cost"], serde_json::Value::Null);
    assert_eq!(steps[2]["length"], 6.0);
    // Inflation: the costs replan repairs are the costs plan finds on the
    // edited map (a wall across the middle with a gap at the top).
    let mut wall = String::from("step,row,col,value\n");
    for r in 1..7 {
        wall += &format!("1,{r},3,1\n");
    }
    let wall = write(d, "wall.csv", &wall);
    let (code, out, err) = tomstar(&[
        "replan",
        &map,
        "--edits",
        &wall,
        "--inflation",
        "2,1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let steps = json_lines(&out);
    let mut walled: Vec<String> = ROOM.lines().map(str::to_string).collect();
    for row in walled.iter_mut().skip(1) {
        row.replace_range(6..7, "1");
    }
    let walled = write(d, "walled.map", &(walled.join("\n") + "\n"));
    for (k, file) in [(0, &map), (1, &walled)] {
        let (code, planned, err) = tomstar(&["plan", file, "--inflation", "2,1", "--json"]);
        assert_eq!(code, 0, "{err}");
        let planned: serde_json::Value = serde_json::from_str(planned.trim()).unwrap();
        let (a, b) = (
            steps[k]["cost"].as_f64().unwrap(),
            planned["cost"].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-6, "step {k}: {a} vs plan's {b}");
        assert!((a - steps[k]["scratch_cost"].as_f64().unwrap()).abs() < 1e-6);
    }
    assert!(steps[1]["cost"].as_f64().unwrap() > steps[1]["length"].as_f64().unwrap());
}

/// A `--png-step` the edits do not have is bad input found before anything
/// runs: exit 2, one line naming the edits file and the steps there are,
/// and nothing on stdout or on disk.
#[test]
fn a_png_step_without_edits_is_refused_first() {
    let dir = tempfile::tempdir().unwrap();
    let (png, paths) = (dir.path().join("r.png"), dir.path().join("r.csv"));
    let (code, out, err) = tomstar(&[
        "replan",
        "maps/ryu2_multipath.map",
        "--edits",
        "maps/ryu2_multipath_wall.csv",
        "--png",
        png.to_str().unwrap(),
        "--png-step",
        "9",
        "--path-out",
        paths.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{out}");
    assert!(out.is_empty(), "{out}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(
            "ryu2_multipath_wall.csv: --png-step 9: the edits have no such step (steps 0, 1, 2)"
        ),
        "{err}"
    );
    assert!(!png.exists() && !paths.exists());
}

/// A step without a path says why under the text table, as the JSON's
/// `message` does: here the start stands within the robot's clearance.
#[test]
fn a_step_without_a_path_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("m.map");
    std::fs::write(&map, "0,0,0,0,0\n3,1,0,0,4\n0,0,0,0,0\n").unwrap();
    let edits = dir.path().join("e.csv");
    std::fs::write(&edits, "step,row,col,value\n1,0,3,1\n").unwrap();
    let args = [
        "replan",
        map.to_str().unwrap(),
        "--edits",
        edits.to_str().unwrap(),
        "--clearance",
        "1.5",
    ];
    let (code, text, err) = tomstar(&args);
    assert_eq!(code, 0, "{err}");
    let why = "the start (1, 0) is within the robot's clearance of an obstacle";
    // Both steps share the reason: said once, at the first.
    assert_eq!(text.matches(why).count(), 1, "{text}");
    assert!(text.contains(&format!("step 0: {why}")), "{text}");
    let mut json = args.to_vec();
    json.push("--json");
    let (_, out, _) = tomstar(&json);
    for line in out.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["outcome"], "no_path");
        assert_eq!(v["message"], why);
    }
}
