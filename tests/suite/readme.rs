//! The README stands alone: every file a fenced example reads exists in the
//! repository (files an example writes, with `--png`, `--out`, `>` or as the
//! output of `convert`/`refine`, are exempt), and nothing points outside it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::path::Path;

/// The command lines of the README's fenced blocks: lines after a `$ ` prompt
/// in blocks that have prompts (the rest is output), every line otherwise.
fn commands(readme: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut block: Option<Vec<&str>> = None;
    for line in readme.lines() {
        if line.trim_start().starts_with("```") {
            match block.take() {
                Some(lines) => {
                    let prompted = lines.iter().any(|l| l.starts_with("$ "));
                    for l in lines {
                        if prompted {
                            if let Some(c) = l.strip_prefix("$ ") {
                                out.push(c.to_string());
                            }
                        } else {
                            out.push(l.to_string());
                        }
                    }
                }
                None => block = Some(Vec::new()),
            }
        } else if let Some(b) = block.as_mut() {
            b.push(line);
        }
    }
    out
}

fn looks_like_file(tok: &str) -> bool {
    let exts = [
        ".map", ".scen", ".yaml", ".pgm", ".png", ".csv", ".md", ".json", ".cff", ".toml",
    ];
    exts.iter().any(|e| tok.ends_with(e))
        || ["maps/", "tests/", "assets/", "src/"]
            .iter()
            .any(|d| tok.starts_with(d))
}

/// The files a command line reads (its file-like words that it does not write).
fn inputs(cmd: &str) -> Vec<String> {
    let words: Vec<&str> = cmd
        .split(|c: char| c.is_whitespace() || c == ';' || c == '|' || c == '(' || c == ')')
        .filter(|w| !w.is_empty())
        .collect();
    let mut files = Vec::new();
    let mut positional_after_sub = 0;
    let mut sub: Option<&str> = None;
    for (i, w) in words.iter().enumerate() {
        let prev = if i > 0 { words[i - 1] } else { "" };
        if sub.is_none() && ["convert", "refine"].contains(w) {
            sub = Some(w);
            continue;
        }
        let is_output_flag =
            ["--png", "--screenshot", "--out", "--results", ">", "-o"].contains(&prev);
        if sub.is_some() && !w.starts_with('-') && !prev.starts_with("--") {
            positional_after_sub += 1;
            if positional_after_sub == 2 {
                continue; // convert/refine IN OUT: OUT is written
            }
        }
        let w = w.trim_matches(|c| c == '`' || c == '"' || c == '\'');
        if w.starts_with('>') || is_output_flag || w.contains('*') || w.starts_with('-') {
            continue;
        }
        if looks_like_file(w) {
            files.push(w.to_string());
        }
    }
    files
}

#[test]
fn every_file_a_readme_example_reads_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let cmds = commands(&readme);
    assert!(cmds.len() > 10, "the README has examples");
    let mut written: Vec<String> = Vec::new();
    let mut missing = Vec::new();
    for c in &cmds {
        for f in inputs(c) {
            if !root.join(&f).exists() && !written.contains(&f) {
                missing.push(format!("{f} (in `{c}`)"));
            }
        }
        // What this line writes may be read by the next ones.
        let words: Vec<&str> = c.split_whitespace().collect();
        for (i, w) in words.iter().enumerate() {
            if i > 0 && ["--png", "--out", "--results", ">", "--screenshot"].contains(&words[i - 1])
            {
                written.push(w.to_string());
            }
            if let Some(t) = w.strip_prefix('>') {
                written.push(t.to_string());
            }
        }
        if let Some(pos) = words.iter().position(|w| *w == "convert" || *w == "refine")
            && let Some(out) = words[pos + 1..]
                .iter()
                .filter(|w| !w.starts_with('-'))
                .nth(1)
        {
            written.push(out.to_string());
        }
    }
    assert!(
        missing.is_empty(),
        "README examples name files not in the repository: {missing:?}"
    );
}

#[test]
fn the_readme_does_not_point_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    assert!(!readme.contains("../shared"), "README points to ../shared");
    assert!(
        !readme.contains("spec/tom.md"),
        "README points to a spec outside the repository"
    );
    for f in ["CITATION.cff", "maps/SOURCES.md", "LICENSE"] {
        assert!(root.join(f).exists(), "{f}");
    }
}

#[test]
fn the_inputs_rule_reads_commands_as_meant() {
    assert_eq!(
        inputs("tomstar plan maps/maze.map --png out.png"),
        vec!["maps/maze.map"]
    );
    assert_eq!(
        inputs("tomstar convert maps/a.map b.map --coarsen 2"),
        vec!["maps/a.map"]
    );
    assert_eq!(inputs("printf '1\\n' > bad.map"), Vec::<String>::new());
}
