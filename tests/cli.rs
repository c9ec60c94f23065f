//! The CLI as a subprocess: exit codes, the JSON shape, one-line errors.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::process::Command;

fn tomstar(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tomstar"))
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
    let dir = std::env::temp_dir().join(format!("tomstar-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    let dir = std::env::temp_dir().join(format!("tomstar-cli2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
