//! Every command's JSON against the one schema (`tomstar::schema`'s types):
//! each record parses into its type (no key it does not define, every value
//! of its type) and writes back the same keys (every key it defines present),
//! and the README's key tables list exactly those keys.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::tomstar;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::collections::BTreeSet;
use tomstar::schema::{self, PlanRecord, ReplanStep, ScenRecord};

/// Keys of an object, recursively (`timing.solve_ms`), so that a nested
/// record is checked too.
fn key_paths(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    if let Value::Object(m) = v {
        for (k, v) in m {
            let p = format!("{prefix}{k}");
            key_paths(v, &format!("{p}."), out);
            out.insert(p);
        }
    }
}

/// `v` is a valid `T`: it parses (unknown keys and wrong types fail) and
/// writes back with the same keys (a missing key fails).
fn validate<T: Serialize + DeserializeOwned>(v: &Value, what: &str) {
    let t: T = serde_json::from_value(v.clone())
        .unwrap_or_else(|e| panic!("{what}: does not fit the schema: {e}\n{v}"));
    let back = serde_json::to_value(&t).unwrap();
    let (mut a, mut b) = (BTreeSet::new(), BTreeSet::new());
    key_paths(v, "", &mut a);
    key_paths(&back, "", &mut b);
    assert_eq!(a, b, "{what}: keys differ from the schema's");
}

#[test]
fn every_commands_json_fits_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    // plan, every planner, found and not; --json and --format json alike.
    for args in [
        &["plan", "maps/ryu1_stopover.map", "--json"][..],
        &[
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--json",
        ],
        &[
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "jps",
            "--format",
            "json",
        ],
        &[
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "theta",
            "--json",
        ],
        &[
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "hybrid",
            "--json",
        ],
        &["plan", "maps/unreachable.map", "--planner", "tom", "--json"],
        &[
            "plan",
            "maps/ryu2_multipath.map",
            "--planner",
            "tom",
            "--max-iter",
            "2",
            "--json",
        ],
    ] {
        let (code, out, err) = tomstar(args);
        assert!(matches!(code, 0 | 1 | 3), "{args:?}: {err}");
        assert_eq!(out.lines().count(), 1, "{args:?}");
        let v: Value = serde_json::from_str(&out).unwrap();
        validate::<PlanRecord>(&v, &format!("{args:?}"));
    }
    // compare: an array of the same records, with --format json and --json.
    for flag in [&["--format", "json"][..], &["--json"]] {
        let mut args = vec![
            "compare",
            "maps/ryu2_multipath.map",
            "--planners",
            "dijkstra,octile,jps,theta,hybrid,tom",
        ];
        args.extend_from_slice(flag);
        let (code, out, err) = tomstar(&args);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        let rows = v.as_array().unwrap();
        assert_eq!(rows.len(), 6);
        for row in rows {
            validate::<PlanRecord>(row, "compare row");
            assert!(
                !row["path"].as_array().unwrap().is_empty(),
                "the compared path is there"
            );
            assert!(
                !row["heuristic"].is_null() || row["planner"] == "tom",
                "{row}"
            );
        }
    }
    // replan: one record per line, an unreachable step with its reason.
    let edits = dir.path().join("e.csv");
    let ring: String = [
        (1, 1),
        (1, 2),
        (1, 3),
        (2, 1),
        (2, 3),
        (3, 1),
        (3, 2),
        (3, 3),
    ]
    .iter()
    .map(|(r, c)| format!("1,{r},{c},1\n"))
    .collect();
    std::fs::write(&edits, format!("step,row,col,value\n{ring}")).unwrap();
    let (code, out, err) = tomstar(&[
        "replan",
        "maps/ryu2_multipath.map",
        "--edits",
        edits.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let steps: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(steps.len(), 2);
    for s in &steps {
        validate::<ReplanStep>(s, "replan step");
    }
    assert_eq!(steps[1]["found"], false, "{}", steps[1]);
    assert_eq!(steps[1]["outcome"], "no_path");
    assert!(steps[1]["message"].is_string());
    let (code, out, _) = tomstar(&[
        "replan",
        "maps/ryu2_multipath.map",
        "--edits",
        "maps/ryu2_multipath_wall.csv",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    for l in out.lines() {
        validate::<ReplanStep>(&serde_json::from_str(l).unwrap(), "replan step");
    }
    // scen, with and without --baseline: speedup only when measured.
    for (flags, measured) in [
        (&["--json"][..], false),
        (&["--json", "--baseline", "--jobs", "2"], true),
    ] {
        let mut args = vec!["scen", "tests/fixtures/movingai/maze-32-32-4-random-1.scen"];
        args.extend_from_slice(flags);
        let (code, out, err) = tomstar(&args);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        validate::<ScenRecord>(&v, "scen");
        let cores = std::thread::available_parallelism().unwrap().get();
        if measured && cores > 1 {
            assert!(v["speedup"].is_number(), "{v}");
        } else if !measured {
            assert!(v["speedup"].is_null(), "{v}");
        }
    }
    let (_, text, _) = tomstar(&["scen", "tests/fixtures/movingai/maze-32-32-4-random-1.scen"]);
    assert!(text.contains("395 matched, 0 mismatched"), "{text}");
}

/// The README's key tables list exactly each record type's keys.
#[test]
fn the_readme_documents_every_key_of_the_schema() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = |title: &str| -> BTreeSet<String> {
        let start = readme
            .find(title)
            .unwrap_or_else(|| panic!("README has no {title}"));
        let rest = &readme[start..];
        let table_start = rest.find("| key |").unwrap();
        let mut keys = BTreeSet::new();
        for line in rest[table_start..].lines().skip(2) {
            if !line.starts_with('|') {
                break;
            }
            let first = line.split('|').nth(1).unwrap();
            for k in first.split(',') {
                let k = k.trim().trim_matches('`');
                if !k.is_empty() {
                    keys.insert(k.to_string());
                }
            }
        }
        keys
    };
    let keys = |v: Vec<String>| v.into_iter().collect::<BTreeSet<_>>();
    assert_eq!(
        section("<!-- schema: plan -->"),
        keys(schema::keys::<PlanRecord>())
    );
    assert_eq!(
        section("<!-- schema: replan -->"),
        keys(schema::keys::<ReplanStep>())
    );
    assert_eq!(
        section("<!-- schema: scen -->"),
        keys(schema::keys::<ScenRecord>())
    );
}

/// A ROS map made in place: 5 columns, 3 rows, a wall in the middle row,
/// 0.05 m cells, the lower-left corner at (1, 2).
fn tiny_ros(dir: &std::path::Path) -> String {
    std::fs::write(
        dir.join("tiny.pgm"),
        "P2\n5 3\n255\n254 254 254 254 254\n254 0 0 0 254\n254 254 254 254 254\n",
    )
    .unwrap();
    let yaml = dir.join("tiny.yaml");
    std::fs::write(
        &yaml,
        "image: tiny.pgm\nresolution: 0.05\norigin: [1.0, 2.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n",
    )
    .unwrap();
    yaml.to_str().unwrap().to_string()
}

/// Metres: --start-m/--goal-m pick the cells holding the points (map_server's
/// frame: origin at the lower-left corner, rows flipped), and the JSON has
/// the path and its length in metres.
#[test]
fn metres_in_and_out() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = tiny_ros(dir.path());
    // Cell (0, 1)'s centre: x = 1 + 1.5 * 0.05, y = 2 + (3 - 1 - 0 + 0.5) * 0.05.
    let (code, out, err) = tomstar(&[
        "plan",
        &yaml,
        "--start-m",
        "1.075,2.125",
        "--goal-m",
        "1.18,2.01",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    validate::<PlanRecord>(&v, "plan in metres");
    assert_eq!(v["start"], serde_json::json!([0, 1]));
    assert_eq!(v["goal"], serde_json::json!([2, 3]));
    let first = &v["path_m"][0];
    assert!((first[0].as_f64().unwrap() - 1.075).abs() < 1e-9, "{first}");
    assert!((first[1].as_f64().unwrap() - 2.125).abs() < 1e-9, "{first}");
    let (l, lm) = (
        v["length"].as_f64().unwrap(),
        v["length_m"].as_f64().unwrap(),
    );
    assert!((lm - 0.05 * l).abs() < 1e-12, "{l} {lm}");
    // The same plan by cells; the summary says metres beside cells.
    let (_, text, _) = tomstar(&["plan", &yaml, "--start", "0,1", "--goal", "2,3"]);
    assert!(
        text.contains(&format!("length {l:.4} cells ({lm:.3} m)")),
        "{text}"
    );
    // Outside the map, and a map without a frame, are bad input.
    let (code, _, err) = tomstar(&["plan", &yaml, "--start-m", "0,0", "--goal", "2,3"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--start-m") && err.contains("outside"),
        "{err}"
    );
    let (code, _, err) = tomstar(&["plan", "maps/ryu1_stopover.map", "--goal-m", "1,1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--goal-m") && err.contains("resolution"),
        "{err}"
    );
    // A map without a frame has null metres.
    let (_, out, _) = tomstar(&["plan", "maps/ryu1_stopover.map", "--json"]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!(v["path_m"].is_null() && v["length_m"].is_null());
}

/// --path-out on plan, compare and replan, as CSV and JSON; --png on compare
/// and replan.
#[test]
fn paths_and_pictures_out() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let yaml = tiny_ros(dir.path());
    let (code, _, err) = tomstar(&[
        "plan",
        &yaml,
        "--start",
        "0,1",
        "--goal",
        "2,3",
        "--path-out",
        &d("p.csv"),
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(d("p.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("method,step,waypoint,row,col,x_m,y_m"));
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first[..5], ["A* Diagonal", "", "0", "0", "1"]);
    let xy: Vec<f64> = first[5..].iter().map(|v| v.parse().unwrap()).collect();
    assert!(
        (xy[0] - 1.075).abs() < 1e-9 && (xy[1] - 2.125).abs() < 1e-9,
        "{xy:?}"
    );
    assert_eq!(
        lines.last().map(|l| l.split(',').nth(3).unwrap()),
        Some("2")
    );
    let (code, _, err) = tomstar(&[
        "compare",
        "maps/ryu2_multipath.map",
        "--planners",
        "octile,theta",
        "--path-out",
        &d("c.json"),
        "--png",
        &d("c.png"),
    ]);
    assert_eq!(code, 0, "{err}");
    let paths: Vec<schema::PathOut> =
        serde_json::from_str(&std::fs::read_to_string(d("c.json")).unwrap()).unwrap();
    assert_eq!(paths.len(), 2);
    assert_eq!(paths[1].method, "Theta*");
    assert!(
        paths[1].path.len() < paths[0].path.len(),
        "Theta*'s waypoints"
    );
    assert!(paths[0].path_m.is_none());
    let png = std::fs::read(d("c.png")).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(&png));
    let info = decoder.read_info().unwrap();
    let (w, h) = (info.info().width, info.info().height);
    assert_eq!(w, 2 * h + 4, "two square tiles 4 px apart");
    let (code, _, err) = tomstar(&[
        "replan",
        "maps/ryu2_multipath.map",
        "--edits",
        "maps/ryu2_multipath_wall.csv",
        "--path-out",
        &d("r.csv"),
        "--png",
        &d("r.png"),
        "--png-step",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(d("r.csv")).unwrap();
    let steps: BTreeSet<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(steps, ["0", "1", "2"].into_iter().collect());
    assert!(std::fs::read(d("r.png")).unwrap().starts_with(b"\x89PNG"));
    let (code, _, err) = tomstar(&["plan", "maps/ryu2_multipath.map", "--path-out", &d("x.txt")]);
    assert_eq!(code, 2, "{err}");
}

/// A map converted to MovingAI's format feeds `scen`: the fixture's 395
/// problems against the rewritten map all match.
#[test]
fn movingai_writer_feeds_scen() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("maze-32-32-4.map");
    let (code, _, err) = tomstar(&[
        "convert",
        "tests/fixtures/movingai/maze-32-32-4.map",
        out.to_str().unwrap(),
        "--to",
        "movingai",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .starts_with("type octile\nheight 32\nwidth 32\nmap\n")
    );
    let scen = dir.path().join("s.scen");
    std::fs::copy("tests/fixtures/movingai/maze-32-32-4-random-1.scen", &scen).unwrap();
    let (code, out, err) = tomstar(&["scen", scen.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["matched"], 395);
}

/// The tiny ROS map's cell centre in metres, by map_server's formula written
/// out: x = origin_x + (col + 0.5) res, y = origin_y + (rows - 1 - row + 0.5) res.
fn tiny_centre((r, c): (u64, u64)) -> [f64; 2] {
    [1.0 + (c as f64 + 0.5) * 0.05, 2.0 + (2.5 - r as f64) * 0.05]
}

/// A JSON `[[a, b], ...]` as pairs.
fn pairs<T: serde::de::DeserializeOwned>(v: &Value) -> Vec<[T; 2]> {
    serde_json::from_value(v.clone()).unwrap()
}

/// Every cell of a JSON path against its metres, by map_server's formula.
fn metres_agree(record: &Value) {
    let cells: Vec<[u64; 2]> = pairs(&record["path"]);
    let metres: Vec<[f64; 2]> = pairs(&record["path_m"]);
    assert!(!cells.is_empty(), "{record}");
    assert_eq!(cells.len(), metres.len());
    for (c, m) in cells.iter().zip(&metres) {
        let e = tiny_centre((c[0], c[1]));
        assert!(
            (e[0] - m[0]).abs() < 1e-9 && (e[1] - m[1]).abs() < 1e-9,
            "{c:?}: {m:?} against {e:?}"
        );
    }
    let (l, lm) = (
        record["length"].as_f64().unwrap(),
        record["length_m"].as_f64().unwrap(),
    );
    assert!((lm - 0.05 * l).abs() < 1e-12, "{l} {lm}");
}

/// Metres on `compare` and `replan` as on `plan`: the ends and a stop given
/// in metres are the cells holding them, every row's and every step's path
/// has its metres and its length in metres, and `--path-out` writes them.
#[test]
fn metres_on_compare_and_replan() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = tiny_ros(dir.path());
    // (0, 0) -> stop (2, 2) -> (0, 4): around the wall on both sides.
    let ends = [
        "--start-m",
        "1.025,2.125",
        "--goal-m",
        "1.225,2.125",
        "--stop-m",
        "1.13,2.03",
    ];
    let mut args = vec![
        "compare",
        yaml.as_str(),
        "--planners",
        "octile,dijkstra,theta",
    ];
    args.extend(ends);
    args.push("--json");
    let (code, out, err) = tomstar(&args);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Value> = serde_json::from_str(&out).unwrap();
    assert_eq!(rows.len(), 3);
    for row in &rows {
        validate::<PlanRecord>(row, "compare in metres");
        assert_eq!(row["start"], serde_json::json!([0, 0]));
        assert_eq!(row["goal"], serde_json::json!([0, 4]));
        assert_eq!(row["stops"], serde_json::json!([[2, 2]]));
        let stops_m: Vec<[f64; 2]> = pairs(&row["stops_m"]);
        assert!((stops_m[0][0] - 1.125).abs() < 1e-9 && (stops_m[0][1] - 2.025).abs() < 1e-9);
        let path: Vec<[u64; 2]> = pairs(&row["path"]);
        assert!(path.contains(&[2, 2]), "{}: {path:?}", row["method"]);
        metres_agree(row);
    }
    // The A* rows' length: 1 + sqrt 2 + 1 each way round the wall.
    let l = rows[0]["length"].as_f64().unwrap();
    assert!(
        (l - 2.0 * (2.0 + std::f64::consts::SQRT_2)).abs() < 1e-9,
        "{l}"
    );

    // The text table's lengths are in cells; the metres follow it.
    let mut text_args: Vec<&str> = args[..args.len() - 1].to_vec();
    text_args.retain(|a| *a != "--json");
    let (_, text, _) = tomstar(&text_args);
    let expect = format!(
        "lengths in metres (0.05 m per cell): A* Diagonal {:.3} m",
        0.05 * l
    );
    assert!(text.contains(&expect), "{text}");
    // replan: the ends in metres, a block on the top route at step 1.
    let edits = dir.path().join("e.csv");
    std::fs::write(&edits, "step,row,col,value\n1,0,2,1\n").unwrap();
    let out_csv = dir.path().join("r.csv");
    let (code, out, err) = tomstar(&[
        "replan",
        &yaml,
        "--edits",
        edits.to_str().unwrap(),
        "--start-m",
        "1.025,2.125",
        "--goal-m",
        "1.225,2.025",
        "--json",
        "--path-out",
        out_csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let steps: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(steps.len(), 2);
    for s in &steps {
        validate::<ReplanStep>(s, "replan in metres");
        metres_agree(s);
    }
    let after: Vec<[u64; 2]> = pairs(&steps[1]["path"]);
    assert!(
        !after.contains(&[0, 2]) && after.contains(&[1, 0]),
        "{after:?}"
    );
    // --path-out has every step's waypoints in metres too.
    let csv = std::fs::read_to_string(&out_csv).unwrap();
    let last = csv.lines().last().unwrap();
    let f: Vec<&str> = last.split(',').collect();
    assert_eq!(f[1..5], ["1", &(after.len() - 1).to_string(), "2", "4"]);
    let (x, y): (f64, f64) = (f[5].parse().unwrap(), f[6].parse().unwrap());
    assert!(
        (x - 1.225).abs() < 1e-9 && (y - 2.025).abs() < 1e-9,
        "{last}"
    );

    // plan's summary gives each leg in metres beside cells too.
    let (code, text, err) = tomstar(&[
        "plan", &yaml, "--start", "0,0", "--goal", "0,4", "--stop", "2,2",
    ]);
    assert_eq!(code, 0, "{err}");
    let leg = 2.0 + std::f64::consts::SQRT_2;
    let expect = format!(
        "  leg (0, 0) -> (2, 2): length {leg:.4} cells ({:.3} m)",
        0.05 * leg
    );
    assert!(text.contains(&expect), "{text}");
    // Metres on a map without a world frame: refused by compare and replan
    // too, one line naming the file and the flag, exit 2.
    for args in [
        &[
            "compare",
            "maps/ryu2_multipath.map",
            "--start-m",
            "1,1",
            "--goal",
            "37,37",
        ][..],
        &[
            "replan",
            "maps/ryu2_multipath.map",
            "--edits",
            "maps/ryu2_multipath_wall.csv",
            "--start-m",
            "1,1",
            "--goal",
            "37,37",
        ],
    ] {
        let (code, out, err) = tomstar(args);
        assert_eq!(code, 2, "{args:?}: {out}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains(
                "ryu2_multipath.map: --start-m needs a map with a resolution and an origin"
            ),
            "{err}"
        );
    }
    // replan through a stop given in cells: one D* Lite per leg.
    let (code, out, err) = tomstar(&[
        "replan",
        &yaml,
        "--edits",
        edits.to_str().unwrap(),
        "--start",
        "0,0",
        "--goal",
        "0,4",
        "--stop",
        "2,2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    for line in out.lines() {
        let s: Value = serde_json::from_str(line).unwrap();
        assert!(pairs::<u64>(&s["path"]).contains(&[2, 2]), "{s}");
    }
}

/// `--stop` and `--stop-m`: repeatable or a list, they replace the map's
/// stops; a stop that would not be visited as given is one line, exit 2.
#[test]
fn stops_from_the_command_line() {
    // The study's case 2 has no stops; two given as a list are visited.
    let (code, out, err) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--stop",
        "5,30;30,5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["stops"], serde_json::json!([[5, 30], [30, 5]]));
    assert_eq!(v["segments"].as_array().unwrap().len(), 3);
    let path: Vec<[u64; 2]> = pairs(&v["path"]);
    assert!(path.contains(&[5, 30]) && path.contains(&[30, 5]));
    // Repeated flags are the same stops.
    let (_, again, _) = tomstar(&[
        "plan",
        "maps/ryu2_multipath.map",
        "--stop",
        "30,5",
        "--stop",
        "5,30",
        "--json",
    ]);
    let w: Value = serde_json::from_str(&again).unwrap();
    assert_eq!((&w["path"], &w["length"]), (&v["path"], &v["length"]));
    // The stopover map's own stop is replaced.
    let (_, own, _) = tomstar(&["plan", "maps/ryu1_stopover.map", "--json"]);
    let own: Value = serde_json::from_str(&own).unwrap();
    let start: [u64; 2] = serde_json::from_value(own["start"].clone()).unwrap();
    let elsewhere = format!("{},{}", start[0], start[1] + 1);
    let (code, out, err) = tomstar(&[
        "plan",
        "maps/ryu1_stopover.map",
        "--stop",
        &elsewhere,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["stops"], serde_json::json!([[start[0], start[1] + 1]]));

    let dir = tempfile::tempdir().unwrap();
    let yaml = tiny_ros(dir.path());
    let base = ["plan", yaml.as_str(), "--start", "0,0", "--goal", "0,4"];
    for (extra, says) in [
        (&["--stop", "1,2"][..], "--stop 1,2 is on an obstacle"),
        (&["--stop", "0,0"], "--stop 0,0 is the start"),
        (&["--stop", "0,4"], "--stop 0,4 is the goal"),
        (&["--stop", "3,0"], "--stop 3,0 is outside the 3x5 map"),
        (
            &["--stop", "2,2", "--stop-m", "1.13,2.03"],
            "--stop-m 1.13,2.03 (cell 2,2) is the same cell as --stop 2,2",
        ),
        (&["--stop-m", "0,0"], "--stop-m 0,0 is outside the map"),
    ] {
        let mut args = base.to_vec();
        args.extend(extra);
        let (code, out, err) = tomstar(&args);
        assert_eq!(code, 2, "{extra:?}: {out}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("tiny.yaml") && err.contains(says),
            "{extra:?}: {err}"
        );
    }
    // Metres on a map without a world frame: refused, one line.
    let (code, _, err) = tomstar(&["plan", "maps/ryu2_multipath.map", "--stop-m", "1,1"]);
    assert_eq!(code, 2);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("ryu2_multipath.map")
            && err.contains("--stop-m")
            && err.contains("resolution"),
        "{err}"
    );
}
