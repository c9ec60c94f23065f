//! The README's figures cannot drift: every `$ ` example of its fenced
//! blocks runs in a scratch folder (the repository's `maps/` and `tests/`
//! linked in) and prints what the README shows, word for word, except the
//! times and what depends on the machine (threads), which `bench`
//! re-measures. Lengths, costs, expansions, iterations, counts and messages
//! must match.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::path::Path;
use std::process::Command;

/// A fenced block with prompts: each command and the output the README shows.
fn examples(readme: &str) -> Vec<Vec<(String, Vec<String>)>> {
    let mut blocks = Vec::new();
    let mut block: Option<Vec<&str>> = None;
    for line in readme.lines() {
        if line.trim_start().starts_with("```") {
            match block.take() {
                Some(lines) if lines.iter().any(|l| l.starts_with("$ ")) => {
                    let mut cmds: Vec<(String, Vec<String>)> = Vec::new();
                    for l in lines {
                        if let Some(c) = l.strip_prefix("$ ") {
                            cmds.push((c.to_string(), Vec::new()));
                        } else if let Some(last) = cmds.last_mut()
                            && !l.trim().is_empty()
                        {
                            last.1.push(l.to_string());
                        }
                    }
                    blocks.push(cmds);
                }
                Some(_) => {}
                None => block = Some(Vec::new()),
            }
        } else if let Some(b) = block.as_mut() {
            b.push(line);
        }
    }
    blocks
}

/// Whether the `i`-th word of a README line is a time or depends on the
/// machine: a number before a unit of time or a thread count, a ratio
/// (`1.49x`), or in a table column whose header ends in `_ms`.
fn varies(words: &[&str], i: usize, header: Option<&[&str]>) -> bool {
    let bare = |w: &str| w.trim_matches(|c: char| "(),;:".contains(c)).to_string();
    let w = bare(words[i]);
    let number = |s: &str| s.parse::<f64>().is_ok();
    // Columns counted from the right: a label may have two words.
    if let Some(h) = header
        && (h.len() + i)
            .checked_sub(words.len())
            .and_then(|k| h.get(k))
            .is_some_and(|h| h.ends_with("_ms"))
    {
        return true;
    }
    if w.ends_with('x') && number(&w[..w.len() - 1]) {
        return true;
    }
    let next = words.get(i + 1).map(|n| bare(n)).unwrap_or_default();
    number(&w) && ["ms", "s", "M", "ns", "threads", "thread"].contains(&next.as_str())
}

fn same(expected: &str, got: &str, header: Option<&[&str]>) -> bool {
    let (e, g): (Vec<&str>, Vec<&str>) = (
        expected.split_whitespace().collect(),
        got.split_whitespace().collect(),
    );
    e.len() == g.len() && (0..e.len()).all(|i| e[i] == g[i] || varies(&e, i, header))
}

#[test]
fn every_readme_example_prints_what_the_readme_shows() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_tomstar")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut checked = 0;
    let mut wrong = Vec::new();
    for block in examples(&readme) {
        let dir = tempfile::tempdir().unwrap();
        for sub in ["maps", "tests"] {
            std::os::unix::fs::symlink(root.join(sub), dir.path().join(sub)).unwrap();
        }
        for (cmd, expected) in block {
            // A command whose output the README does not show (it follows
            // in prose or another block) still runs, for the next ones.
            let shown = !expected.is_empty();
            let out = Command::new("sh")
                .arg("-c")
                .arg(format!("{{ {cmd}; }} 2>&1"))
                .env("PATH", &path)
                .current_dir(dir.path())
                .output()
                .unwrap();
            let got: Vec<String> = String::from_utf8_lossy(&out.stdout)
                .lines()
                .filter(|l| !l.trim().is_empty())
                .map(str::to_string)
                .collect();
            // A table's header names its columns for the rows below it.
            let mut header: Option<Vec<&str>> = None;
            let ok = got.len() == expected.len()
                && expected.iter().zip(&got).all(|(e, g)| {
                    let words: Vec<&str> = e.split_whitespace().collect();
                    if words.iter().any(|w| w.ends_with("_ms")) {
                        header = Some(words.clone());
                    }
                    same(e, g, header.as_deref())
                });
            if !shown {
                continue;
            }
            checked += 1;
            if !ok {
                wrong.push(format!(
                    "$ {cmd}\n--- README\n{}\n--- got\n{}",
                    expected.join("\n"),
                    got.join("\n")
                ));
            }
        }
    }
    assert!(checked >= 10, "only {checked} examples found");
    assert!(wrong.is_empty(), "{}", wrong.join("\n\n"));
}

#[test]
fn the_comparison_ignores_times_only() {
    assert!(same(
        "length 45.7696, 0.111 ms",
        "length 45.7696, 9.999 ms",
        None
    ));
    assert!(!same(
        "length 45.7696, 0.111 ms",
        "length 45.7697, 0.111 ms",
        None
    ));
    assert!(!same("72 expanded", "73 expanded", None));
    let h = ["method", "length", "time_mean_ms"];
    assert!(same("A* 61.2 0.068", "A* 61.2 0.5", Some(&h)));
    assert!(!same("A* 61.2 0.068", "A* 61.3 0.068", Some(&h)));
}

/// `compare --planners octile,hybrid --json` on a map: each row's
/// expansions, cost and corridor cells (0 for A*).
fn octile_and_hybrid(map: &str) -> Vec<(u64, f64, u64)> {
    let out = Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args(["compare", map, "--planners", "octile,hybrid", "--json"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{map}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    rows.iter()
        .map(|r| {
            (
                r["expanded"].as_u64().unwrap(),
                r["cost"].as_f64().unwrap(),
                r["corridor_cells"].as_u64().unwrap_or(0),
            )
        })
        .collect()
}

/// The hybrid table's expansions (A* and the hybrid, the rows of shipped
/// maps that `compare` plans as `bench` does) and the terrain sentence's
/// costs are what a fresh run gives; times are `bench`'s to re-measure.
#[test]
fn the_readme_hybrid_figures_hold() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let first = |s: &str| s.split([' ', ',']).next().unwrap_or_default().to_string();
    let tmp = tempfile::tempdir().unwrap();
    let mut checked = 0;
    // The table's rows: from its header to the first line that is not a row.
    let table = readme
        .lines()
        .skip_while(|l| !l.starts_with("| map | A* expanded | hybrid expanded |"))
        .take_while(|l| l.starts_with('|'));
    for line in table {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let maps: Vec<String> = match cells.get(1).copied() {
            Some("ryu1_stopover, ryu2_stopover") => {
                vec![
                    "maps/ryu1_stopover.map".into(),
                    "maps/ryu2_stopover.map".into(),
                ]
            }
            Some(n) if n.ends_with("(40x40)") => vec![format!("maps/{}.map", first(n))],
            Some(n @ ("refined 120 (120x120)" | "refined 240 (240x240)")) => {
                vec![format!("maps/ryu2_refined_{}.map", &n[8..11])]
            }
            // Not shipped: refined from case 2 as the bench does.
            Some(n @ ("refined 480 (480x480)" | "refined 960 (960x960)")) => {
                let side: usize = n[8..11].parse().unwrap();
                vec![crate::common::refined_case2(tmp.path(), side)]
            }
            _ => continue,
        };
        // "72, 65" for two maps, "204 (0.79x)" for one.
        let astar: Vec<&str> = cells[2].split(", ").collect();
        let hybrid: Vec<String> = cells[3].split(", ").map(first).collect();
        for (k, map) in maps.iter().enumerate() {
            let rows = octile_and_hybrid(map);
            let fresh = (rows[0].0.to_string(), rows[1].0.to_string());
            assert_eq!(
                (astar[k].to_string(), hybrid[k].clone()),
                fresh,
                "README's row {line}"
            );
            assert!(
                (rows[0].1 - rows[1].1).abs() < 1e-9,
                "{map}: the hybrid's gap is 0"
            );
            if maps.len() == 1 {
                // "41 %": the corridor's share of the map's free cells.
                let m = tomstar::io::read_map(
                    &Path::new(env!("CARGO_MANIFEST_DIR")).join(map),
                    Default::default(),
                )
                .unwrap();
                let free = m.cells().iter().filter(|c| c.passable()).count();
                let share = 100.0 * rows[1].2 as f64 / free as f64;
                assert_eq!(cells[6], format!("{share:.0} %"), "README's row {line}");
            }
            checked += 1;
        }
    }
    assert_eq!(
        checked, 10,
        "the hybrid table's rows of case 2 and its refinements"
    );
    let rows = octile_and_hybrid("maps/ryu2_terrain.tmap");
    let key = "its\ncorridor takes the long, cheap route and the hybrid's path costs ";
    let at = readme.find(key).expect("the terrain sentence") + key.len();
    let said = &readme[at..at + 5];
    assert_eq!(
        said,
        format!("{:.2}", rows[1].1),
        "the hybrid's cost on terrain"
    );
    assert_eq!(said, format!("{:.2}", rows[0].1), "A*'s optimum on terrain");
}
