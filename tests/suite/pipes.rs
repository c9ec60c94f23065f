//! Every CLI command survives a closed pipe (`tomstar ... | head -n 1`): no
//! panic, the same exit status as with an open one.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};

/// Runs `tomstar args` with stdout closed after `keep` lines have been read
/// (0: closed before the program writes anything); returns the exit status and stderr.
fn closed_pipe(args: &[&str], keep: usize) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    if keep > 0 {
        let mut lines = BufReader::new(stdout).lines();
        for _ in 0..keep {
            let _ = lines.next();
        }
    } else {
        drop(stdout);
    }
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (child.wait().unwrap().code().unwrap_or(-1), err)
}

fn open_pipe_status(args: &[&str]) -> i32 {
    Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
        .status
        .code()
        .unwrap_or(-1)
}

#[test]
fn every_command_survives_a_closed_pipe() {
    let tmp = tempfile::tempdir().unwrap();
    let out_map = tmp.path().join("o.map");
    let out_png = tmp.path().join("o.png");
    let bench_out = tmp.path().join("bench");
    let commands: Vec<Vec<&str>> = vec![
        vec!["--help"],
        vec!["--version"],
        vec!["plan", "maps/ryu1_stopover.map"],
        vec!["plan", "maps/ryu1_stopover.map", "--json"],
        vec!["plan", "maps/unreachable.map"],
        vec!["plan", "maps/nope.map"],
        vec!["plan", "maps/ryu1_symmetric.map", "--planner", "tom"],
        vec![
            "compare",
            "maps/ryu2_multipath.map",
            "--planners",
            "dijkstra,octile",
        ],
        vec![
            "compare",
            "maps/ryu2_multipath.map",
            "--planners",
            "dijkstra,octile",
            "--format",
            "json",
        ],
        vec!["convert", "maps/maze.map", out_map.to_str().unwrap()],
        vec!["convert", "maps/maze.map", out_png.to_str().unwrap()],
        vec![
            "refine",
            "maps/maze.map",
            out_map.to_str().unwrap(),
            "--factor",
            "2",
        ],
        vec![
            "scen",
            "tests/fixtures/movingai/maze-32-32-4-random-1.scen",
            "--verbose",
        ],
    ];
    for args in &commands {
        let expected = open_pipe_status(args);
        for keep in [0, 1] {
            let (code, err) = closed_pipe(args, keep);
            assert!(!err.contains("panicked"), "{args:?}: {err}");
            assert_eq!(code, expected, "{args:?} (kept {keep} lines): {err}");
        }
    }
    // The benchmark, as small as it goes (every case once, one size).
    let bench = [
        "bench",
        "--quick",
        "--repeat",
        "1",
        "--sizes",
        "40",
        "--no-realmaps",
        "--out",
        bench_out.to_str().unwrap(),
    ];
    let (code, err) = closed_pipe(&bench, 0);
    assert!(!err.contains("panicked"), "bench: {err}");
    assert_eq!(code, 0, "bench: {err}");
    assert!(bench_out.join("report.md").exists());
}

/// A stdout that cannot take the output (a full disk: `/dev/full`) is an
/// error, exit 2 with one line saying so, not a success with the result cut
/// off; a closed pipe stays silent (above).
#[test]
fn a_full_stdout_is_an_error_not_a_success() {
    let full = std::path::Path::new("/dev/full");
    if !full.exists() {
        eprintln!("skipped: no /dev/full here");
        return;
    }
    for args in [
        vec!["plan", "maps/ryu1_stopover.map", "--json"],
        vec!["compare", "maps/ryu1_stopover.map"],
        vec!["plan", "--help"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_tomstar"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(std::fs::OpenOptions::new().write(true).open(full).unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.trim_end()
                .ends_with("stdout: No space left on device (os error 28)"),
            "{args:?}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    }
}
