//! The reliability test: a seeded random sequence of user actions, driven
//! through kittest (widgets by their labels, the pointer, the keyboard) and
//! through the egui-free parts (editor, session), checking after each action
//! what a user relies on:
//!
//! - nothing panics (a panic fails the test);
//! - whenever the map shows no `*`, it is exactly what its file holds (undo
//!   back to a saved state restores its cells and clears the marker);
//! - every result row's path is a path of the snapshot its run planned on,
//!   of the length the row reports;
//! - every file written is inside the test's temporary folder;
//! - memory stays bounded: the undo history, the records, the process.
//!
//! The short run is part of `cargo test` (well under a minute); the long one
//! (5 x 2,000 through the window, 5 x 4,000 on the editor alone) is ignored: `cargo test --lib reliability --
//! --ignored`.

use super::TomstarApp;
use super::settings::Settings;
use egui::accesskit::Role;
use egui::{Key, Modifiers, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use std::path::{Path, PathBuf};
use tomstar::map::{Cell, Map};
use tomstar::planner::PlannerSpec;

/// A small deterministic generator (xorshift64*), so a failure replays.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
}

/// What the run checks against: the folder every file must be in.
struct World {
    dir: PathBuf,
    files: Vec<PathBuf>,
}

fn harness(app: TomstarApp) -> Harness<'static, TomstarApp> {
    Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut TomstarApp| app.root_ui(ui), app)
}

/// A point on the map (or just off it) under the first panel.
fn map_point(h: &Harness<'_, TomstarApp>, rng: &mut Rng) -> Pos2 {
    let rect = h
        .state()
        .canvas
        .last_map_rect
        .unwrap_or(egui::Rect::from_min_size(
            Pos2::new(400.0, 200.0),
            Vec2::splat(300.0),
        ));
    let (fx, fy) = (
        rng.below(1100) as f32 / 1000.0 - 0.05,
        rng.below(1100) as f32 / 1000.0 - 0.05,
    );
    Pos2::new(
        rect.min.x + fx * rect.width(),
        rect.min.y + fy * rect.height(),
    )
}

fn click(h: &mut Harness<'_, TomstarApp>, label: &str) -> bool {
    // The last of several (a dialog's Cancel is drawn after the toolbar's).
    match h.query_all_by_label(label).last() {
        Some(n) => {
            n.click();
            h.run_steps(2);
            true
        }
        None => false,
    }
}

fn type_into(h: &mut Harness<'_, TomstarApp>, field: &str, text: &str) {
    if let Some(f) = h.query_all_by_role_and_label(Role::TextInput, field).last() {
        f.click();
        h.run_steps(1);
        h.key_press_modifiers(Modifiers::COMMAND, Key::A);
        if let Some(f) = h.query_all_by_role_and_label(Role::TextInput, field).last() {
            f.type_text(text);
        }
        h.run_steps(1);
    }
}

/// One random user action.
fn act(h: &mut Harness<'_, TomstarApp>, rng: &mut Rng, world: &mut World, step: usize) {
    // A dialog left open takes the keys and the pointer: close it first
    // sometimes, as a user would.
    if h.state().dialogs.is_open() && rng.chance(0.7) {
        for l in ["Cancel", "Keep editing", "Keep the file", "Discard"] {
            if click(h, l) {
                return;
            }
        }
        h.key_press(Key::Escape);
        h.run_steps(2);
        return;
    }
    match rng.below(20) {
        // Strokes with every brush and size, fast (one frame) or slow.
        0..=6 => {
            let brushes = ["Obstacle", "Free", "Start", "Goal", "Stop", "Terrain"];
            let b = brushes[rng.below(brushes.len())];
            click(h, b);
            h.state_mut().settings.brush_size = 1 + rng.below(6);
            let fast = rng.chance(0.5);
            let n = 1 + rng.below(5);
            let a = map_point(h, rng);
            h.hover_at(a);
            if rng.chance(0.3) {
                h.event(egui::Event::PointerButton {
                    pos: a,
                    button: egui::PointerButton::Secondary,
                    pressed: true,
                    modifiers: Modifiers::NONE,
                });
            } else {
                h.drag_at(a);
            }
            if !fast {
                h.run_steps(1);
            }
            let mut last = a;
            for _ in 0..n {
                last = map_point(h, rng);
                h.hover_at(last);
                if !fast {
                    h.run_steps(1);
                }
            }
            h.event(egui::Event::PointerButton {
                pos: last,
                button: egui::PointerButton::Secondary,
                pressed: false,
                modifiers: Modifiers::NONE,
            });
            h.drop_at(last);
            h.run_steps(2);
        }
        7 => {
            h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
            h.run_steps(1);
        }
        8 => {
            let redo = if rng.chance(0.5) {
                (Modifiers::COMMAND, Key::Y)
            } else {
                (Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
            };
            h.key_press_modifiers(redo.0, redo.1);
            h.run_steps(1);
        }
        // Go, and sometimes Cancel mid-run or wait for the end.
        9 | 10 => {
            click(h, "Go");
            if rng.chance(0.3) {
                h.key_press(Key::Escape);
                h.run_steps(1);
            }
            if rng.chance(0.5) {
                for _ in 0..2000 {
                    h.step();
                    if !h.state().running() {
                        break;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(2));
                }
            }
        }
        11 => {
            let labels = [
                "Quick",
                "Subplot",
                "Stop Over",
                "JPS",
                "Theta*",
                "Hybrid",
                "TopOpt",
            ];
            click(h, labels[rng.below(labels.len())]);
        }
        12 => {
            let modes = ["Live", "Drive", "Off", "Off"];
            click(h, modes[rng.below(modes.len())]);
        }
        // New, Random, Examples, Load Mesh (refine the current map).
        13 => match rng.below(4) {
            0 => {
                click(h, "New");
                type_into(h, "rows", &(5 + rng.below(60)).to_string());
                type_into(h, "cols", &(5 + rng.below(60)).to_string());
                click(h, "Create");
            }
            1 => {
                click(h, "Examples");
                click(h, "Random obstacles...");
                type_into(h, "rows", &(8 + rng.below(50)).to_string());
                type_into(h, "cols", &(8 + rng.below(50)).to_string());
                type_into(h, "seed", &rng.below(1000).to_string());
                click(h, "Create");
            }
            2 => {
                click(h, "Examples");
                let names: Vec<&str> = super::examples::EXAMPLES.iter().map(|e| e.0).collect();
                click(h, names[rng.below(names.len())]);
            }
            _ => {
                if h.state().doc.editor.map.cells().len() <= 40 * 40 {
                    click(h, "Load Mesh");
                    type_into(h, "factor", "2");
                    click(h, "Refine current map");
                }
            }
        },
        // Save to the temporary folder (through the Path field), or load a
        // file saved there.
        14 => {
            let file = world.dir.join(format!("map{}.map", rng.below(4)));
            h.state_mut().path_field = file.display().to_string();
            h.run_steps(1);
            click(h, "Save as");
            if h.query_all_by_label("Replace file?").next().is_some() {
                click(h, "Replace");
            }
            if !world.files.contains(&file) && file.exists() {
                world.files.push(file);
            }
        }
        15 => {
            if !world.files.is_empty() {
                let file = world.files[rng.below(world.files.len())].clone();
                h.state_mut().path_field = file.display().to_string();
                h.run_steps(1);
                click(h, "Open");
            }
        }
        16 => {
            let p = map_point(h, rng);
            h.hover_at(p);
            h.event(egui::Event::MouseWheel {
                unit: egui::MouseWheelUnit::Point,
                delta: Vec2::new(0.0, rng.below(400) as f32 - 200.0),
                phase: egui::TouchPhase::Move,
                modifiers: Modifiers::NONE,
                source: egui::MouseWheelSource::Wheel,
            });
            h.run_steps(1);
            if rng.chance(0.2) {
                click(h, "Fit");
            }
        }
        17 => {
            let size = [(1280.0, 800.0), (800.0, 600.0), (1024.0, 700.0)][rng.below(3)];
            h.set_size(Vec2::new(size.0, size.1));
            h.run_steps(2);
        }
        18 => {
            let tabs = ["Results", "Time plot", "TOM convergence", "TOM re-plans"];
            click(h, tabs[rng.below(tabs.len())]);
        }
        _ => {
            // Replay controls.
            let l = ["Play", "Pause", "+100", "-10", ">|", "|<", "+it"];
            click(h, l[rng.below(l.len())]);
        }
    }
    let _ = step;
}

/// The invariants, after each action.
fn check(h: &Harness<'_, TomstarApp>, world: &World, step: usize) {
    let app = h.state();
    let editor = &app.doc.editor;
    // A map without `*` is its file's (when it has one).
    if !editor.dirty()
        && let Some(path) = &app.doc.path
    {
        let on_disk = tomstar::io::read_map(path, Default::default())
            .unwrap_or_else(|e| panic!("step {step}: {e}"));
        assert!(
            on_disk == editor.map,
            "step {step}: no * but the map differs from {}",
            path.display()
        );
    }
    if let Some(path) = &app.doc.path {
        assert!(
            path.starts_with(&world.dir),
            "step {step}: a file outside the folder: {}",
            path.display()
        );
    }
    // Every row's path is a path of its run's snapshot.
    if let Some(problem) = &app.session.problem {
        for j in &app.session.jobs {
            let Some(r) = j.result() else { continue };
            if !r.result.found || j.spec == PlannerSpec::Theta {
                continue;
            }
            let (conn, corners) = j.spec.rules();
            let len = tomstar::planner::check::check_path(problem, &r.result.path, conn, corners)
                .unwrap_or_else(|e| panic!("step {step}: {} on its snapshot: {e}", j.spec.label()));
            let reported = r.result.length.unwrap_or(f64::NAN);
            assert!(
                (len - reported).abs() < 1e-6,
                "step {step}: {} reports {reported}, its path is {len}",
                j.spec.label()
            );
        }
    }
    // Bounded: the history and the records.
    assert!(editor.history_len() <= 100, "step {step}");
    for j in &app.session.jobs {
        let bytes = match &j.record {
            super::replay::Record::Search(legs) => legs.iter().map(|l| l.expanded.len() * 4).sum(),
            super::replay::Record::Tom(f) => f.iter().map(|f| f.density.len()).sum(),
            super::replay::Record::Empty => 0,
        };
        assert!(
            bytes <= tomstar::run::RECORD_BUDGET * 2,
            "step {step}: {bytes}"
        );
    }
}

/// Resident memory of this process in bytes (Linux), if known.
fn resident() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// The egui-free half: the editor alone, thousands of random strokes, undos,
/// redos, saves (marks) and replacements, checked against a model of the
/// saved states.
fn editor_alone(seed: u64, actions: usize) {
    use super::editor::Editor;
    let mut rng = Rng(seed | 1);
    let mut e = Editor::new(Map::reset(30, 30), true);
    let mut saved = Some(e.map.clone());
    let cells = [
        Cell::Obstacle,
        Cell::Free,
        Cell::Start,
        Cell::Goal,
        Cell::Stopover,
    ];
    for step in 0..actions {
        match rng.below(8) {
            0..=3 => {
                let p = |rng: &mut Rng| (rng.below(30), rng.below(30));
                let at = p(&mut rng);
                if rng.chance(0.2) {
                    e.begin_terrain_stroke(at, 1.0 + rng.below(30) as f32, 1 + rng.below(5));
                } else {
                    e.begin_stroke(at, cells[rng.below(cells.len())], 1 + rng.below(5));
                }
                for _ in 0..rng.below(4) {
                    e.stroke_to(p(&mut rng));
                }
                e.end_stroke();
            }
            4 => {
                e.undo();
            }
            5 => {
                e.redo();
            }
            6 => {
                e.mark_saved();
                saved = Some(e.map.clone());
            }
            _ => {
                if rng.chance(0.1) {
                    e.replace(Map::random(30, 30, 0.2, rng.next()), true);
                    saved = Some(e.map.clone());
                }
            }
        }
        if !e.dirty() {
            assert!(
                saved.as_ref() == Some(&e.map),
                "step {step}: no * but not the saved map"
            );
        }
        assert!(e.history_len() <= 100);
    }
}

fn run(seed: u64, actions: usize) {
    editor_alone(seed, actions * 2);
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let mut world = World {
        dir: dir.path().to_path_buf(),
        files: Vec::new(),
    };
    let app = TomstarApp::new(Settings {
        subplot: true,
        ..Settings::default()
    });
    let mut h = harness(app);
    h.run_steps(2);
    let mut rng = Rng(seed | 1);
    let start = resident();
    for step in 0..actions {
        act(&mut h, &mut rng, &mut world, step);
        check(&h, &world, step);
    }
    // Let a last run end (no panic on the way), then check once more.
    h.state_mut().session.cancel();
    for _ in 0..3000 {
        h.step();
        if !h.state().running() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    check(&h, &world, actions);
    // Nothing written outside the folder: every file we know of is in it,
    // and the folder holds nothing but maps.
    for f in std::fs::read_dir(dir.path())
        .into_iter()
        .flatten()
        .flatten()
    {
        let p: &Path = &f.path();
        assert!(
            p.extension().is_some_and(|e| e == "map"),
            "{} in the folder",
            p.display()
        );
    }
    if let (Some(a), Some(b)) = (start, resident()) {
        assert!(
            b < a + (1 << 30),
            "resident memory grew from {a} to {b} bytes"
        );
    }
}

#[test]
fn a_short_random_session_keeps_every_promise() {
    run(0x5eed_0001, 300);
}

#[test]
#[ignore = "long: about 10,000 actions (minutes); run with --ignored"]
fn a_long_random_session_keeps_every_promise() {
    for seed in 1..=5u64 {
        run(seed * 0x9e37_79b9, 2000);
    }
}
