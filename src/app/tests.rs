//! egui_kittest tests: the editor driven headless, as a user drives it: by
//! widget labels, the mouse and the keyboard.

use super::TomstarApp;
use super::settings::Settings;
use egui::accesskit::Role;
use egui::{Key, Modifiers, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use tomstar::map::{Cell, Map};
use tomstar::planner::PlannerKind;

fn harness(app: TomstarApp) -> Harness<'static, TomstarApp> {
    Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut TomstarApp| app.root_ui(ui), app)
}

/// An editor whose runs show results at once (no replay keeps it busy).
fn quick_app() -> TomstarApp {
    TomstarApp::new(Settings {
        quick: true,
        ..Settings::default()
    })
}

/// Where the first panel drew the map in the last frame.
fn map_rect(h: &Harness<'_, TomstarApp>) -> egui::Rect {
    h.state()
        .canvas
        .last_map_rect
        .unwrap_or(egui::Rect::NOTHING)
}

fn cell_pos(h: &Harness<'_, TomstarApp>, (r, c): (usize, usize)) -> Pos2 {
    let app = h.state();
    let rect = map_rect(h);
    let (rows, cols) = (
        app.doc.editor.map.rows() as f32,
        app.doc.editor.map.cols() as f32,
    );
    Pos2::new(
        rect.min.x + (c as f32 + 0.5) * rect.width() / cols,
        rect.min.y + (r as f32 + 0.5) * rect.height() / rows,
    )
}

/// A click on a cell with the left button (press, settle, release, settle).
fn paint_cell(h: &mut Harness<'_, TomstarApp>, cell: (usize, usize)) {
    let p = cell_pos(h, cell);
    h.hover_at(p);
    h.drag_at(p);
    h.run();
    h.drop_at(p);
    h.run();
}

/// Steps until the run has ended (the worker is a real thread, so no settling
/// while it is live).
fn wait_done(h: &mut Harness<'_, TomstarApp>) {
    for _ in 0..4000 {
        h.step();
        if !h.state().running() {
            h.step();
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("the run did not finish");
}

#[test]
fn a_fast_drag_paints_an_unbroken_wall_and_ctrl_z_removes_it() {
    let mut h = harness(quick_app());
    h.run();
    let before = h.state().doc.editor.map.clone();
    // Row 20 of case 2, columns 2..=30, in two pointer moves only.
    let a = cell_pos(&h, (20, 2));
    let m = cell_pos(&h, (20, 16));
    let b = cell_pos(&h, (20, 30));
    h.hover_at(a);
    h.drag_at(a);
    h.run();
    h.hover_at(m);
    h.run();
    h.hover_at(b);
    h.run();
    h.drop_at(b);
    h.run();
    let map = &h.state().doc.editor.map;
    for c in 2..=30 {
        if before.get((20, c)) == Some(Cell::Free) {
            assert_eq!(map.get((20, c)), Some(Cell::Obstacle), "col {c}");
        }
    }
    assert!(h.state().doc.editor.dirty());
    assert!(h.state().doc.title().starts_with("* "));
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(
        h.state().doc.editor.map,
        before,
        "one stroke is one undo step"
    );
    assert!(
        !h.state().doc.editor.dirty(),
        "undone to the saved state: no *"
    );
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(h.state().doc.editor.map.get((20, 16)), Some(Cell::Obstacle));
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run();
    assert_eq!(h.state().doc.editor.map.get((20, 16)), Some(Cell::Obstacle));
}

#[test]
fn shortcuts_in_a_text_field_edit_the_text_and_never_freeze() {
    let mut h = harness(quick_app());
    h.run();
    let before = h.state().doc.editor.map.clone();
    let field = h.get_by_role(Role::TextInput);
    field.click();
    h.run();
    h.get_by_role(Role::TextInput).type_text("abc");
    h.run();
    assert_eq!(h.state().path_field, "abc");
    // Ctrl+Z belongs to the field: the map is untouched.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().doc.editor.map, before);
    // Enter ends the edit; it does not start a run (and does not deadlock).
    h.key_press(Key::Enter);
    h.run();
    assert!(!h.state().running());
    assert!(h.state().session.jobs.is_empty());
    // With the focus back on the canvas, Enter is Go.
    let p = cell_pos(&h, (1, 1));
    h.hover_at(p);
    h.run();
    h.key_press(Key::Enter);
    h.step();
    wait_done(&mut h);
    assert_eq!(h.state().session.rows().len(), 2);
}

#[test]
fn enter_runs_and_esc_cancels_and_the_replay_plays_pauses_and_steps() {
    let mut app = TomstarApp::new(Settings::default());
    app.settings.select(PlannerKind::Tom, false);
    let mut h = harness(app);
    h.run();
    h.key_press(Key::Enter);
    h.step();
    wait_done(&mut h);
    // Replay: playing, not at the end yet, no path drawn yet.
    let s = &h.state().session;
    assert!(s.playback.playing);
    assert!(s.jobs[0].shown_path().is_empty());
    h.get_by_label("Pause").click();
    h.step();
    assert!(!h.state().session.playback.playing);
    let p0 = h.state().session.jobs[0].position;
    h.get_by_label("+100").click();
    h.step();
    assert_eq!(h.state().session.jobs[0].position, p0.floor() + 100.0);
    h.get_by_label("-10").click();
    h.step();
    assert_eq!(h.state().session.jobs[0].position, p0.floor() + 90.0);
    h.get_by_label(">|").click();
    h.step();
    assert!(!h.state().session.jobs[0].shown_path().is_empty());
    // The table shows the optimum of case 2 (length and optimal columns).
    h.step();
    assert!(h.get_all_by_label("61.2132").count() >= 2);

    // Esc cancels a long run.
    let mut app = quick_app();
    app.settings.select(PlannerKind::AStar, false);
    app.doc.editor.replace(Map::random(400, 400, 0.2, 3), true);
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.step();
    assert!(h.state().running());
    h.key_press(Key::Escape);
    let t = std::time::Instant::now();
    wait_done(&mut h);
    assert!(t.elapsed().as_secs_f64() < 5.0);
    assert_eq!(
        h.state().message.as_ref().map(|m| m.text.as_str()),
        Some("cancelled")
    );
}

#[test]
fn the_stop_brush_places_single_stops() {
    let mut app = quick_app();
    app.settings.stopover = true;
    let mut h = harness(app);
    h.run();
    h.get_by_label("Stop").click();
    h.run();
    h.state_mut().settings.brush_size = 4;
    let a = cell_pos(&h, (10, 10));
    let b = cell_pos(&h, (10, 20));
    h.hover_at(a);
    h.drag_at(a);
    h.run();
    h.hover_at(b);
    h.run();
    h.drop_at(b);
    h.run();
    assert_eq!(
        h.state().doc.editor.map.find(Cell::Stopover),
        vec![(10, 10)]
    );
}

#[test]
fn saving_an_untitled_map_never_overwrites_another_file() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let other = dir.path().join("big.map");
    let big = Map::reset(60, 60);
    tomstar::io::save_map(&other, &big).unwrap_or_else(|e| panic!("{e}"));
    let mut app = quick_app();
    app.path_field = other.display().to_string();
    let mut h = harness(app);
    h.run();
    h.get_by_label("Open").click();
    h.run();
    assert_eq!(h.state().doc.path.as_deref(), Some(other.as_path()));
    // An example makes the document untitled and clears the Path field.
    h.get_by_label("Examples").click();
    h.run();
    h.get_by_label("maze").click();
    h.run();
    assert!(h.state().doc.path.is_none());
    assert!(h.state().path_field.is_empty());
    // Typing the other file's path and saving asks first; Cancel keeps it.
    h.state_mut().path_field = other.display().to_string();
    h.run();
    h.get_by_label("Save as").click();
    h.run();
    assert!(h.query_by_label("Replace file?").is_some());
    h.get_by_label("Keep the file").click();
    h.run();
    let on_disk =
        tomstar::io::read_map(&other, Default::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(on_disk, big);
    // Replace writes it, and the document now belongs to it.
    h.get_by_label("Save as").click();
    h.run();
    h.get_by_label("Replace").click();
    h.run();
    let on_disk =
        tomstar::io::read_map(&other, Default::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(on_disk, h.state().doc.editor.map);
    assert_eq!(h.state().doc.path.as_deref(), Some(other.as_path()));
    // Ctrl+S on the titled document saves in place, without asking.
    paint_cell(&mut h, (1, 1));
    assert!(h.state().doc.editor.dirty());
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert!(!h.state().doc.editor.dirty());
    let on_disk =
        tomstar::io::read_map(&other, Default::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(on_disk, h.state().doc.editor.map);
}

#[test]
fn ctrl_s_on_an_untitled_map_and_ctrl_o_ask_where() {
    let mut h = harness(quick_app());
    h.run();
    assert!(h.state().doc.path.is_none());
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert!(h.state().files.is_pending() || h.state().message.is_some());
    assert!(
        h.state().doc.path.is_none(),
        "nothing saved without a place"
    );
    // Without a desktop portal the dialog returns at once: the window says so.
    for _ in 0..100 {
        h.step();
        if !h.state().files.is_pending() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    assert!(h.state().files.is_pending() || h.state().message.is_some());
}

#[test]
fn unsaved_changes_are_guarded_by_a_modal_dialog() {
    let mut h = harness(quick_app());
    h.run();
    paint_cell(&mut h, (10, 10));
    let painted = h.state().doc.editor.map.clone();
    h.get_by_label("Examples").click();
    h.run();
    h.get_by_label("maze").click();
    h.run();
    assert!(h.query_by_label("Unsaved changes").is_some());
    // Modal: painting behind it does nothing.
    paint_cell(&mut h, (12, 12));
    assert_eq!(h.state().doc.editor.map, painted);
    // A click outside the dialog dismisses it, as Keep editing does.
    assert!(h.query_by_label("Unsaved changes").is_none());
    h.get_by_label("Examples").click();
    h.run();
    h.get_by_label("maze").click();
    h.run();
    h.get_by_label("Keep editing").click();
    h.run();
    assert_eq!(h.state().doc.editor.map, painted);
    h.get_by_label("Examples").click();
    h.run();
    h.get_by_label("maze").click();
    h.run();
    h.get_by_label("Discard").click();
    h.run();
    assert_ne!(h.state().doc.editor.map, painted);
    assert!(!h.state().doc.editor.dirty());
}

#[test]
fn the_cell_under_the_pointer_stays_under_it_while_zooming() {
    let mut h = harness(quick_app());
    h.run();
    let p = cell_pos(&h, (13, 27)) + Vec2::new(1.5, -2.0);
    h.hover_at(p);
    h.run();
    assert_eq!(h.state().canvas.hovered, Some((13, 27)));
    for _ in 0..4 {
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: Vec2::new(0.0, 120.0),
            phase: egui::TouchPhase::Move,
            modifiers: Modifiers::NONE,
            source: egui::MouseWheelSource::Wheel,
        });
        h.run();
    }
    assert!(h.state().canvas.view.zoom.is_some(), "the wheel zoomed");
    h.hover_at(p + Vec2::new(0.0, 0.01));
    h.run();
    assert_eq!(h.state().canvas.hovered, Some((13, 27)));
    h.get_by_label("Fit").click();
    h.run();
    assert_eq!(h.state().canvas.view, super::ui::view::View::FIT);
}

#[test]
fn a_bad_file_shows_an_error_and_keeps_the_map() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let bad = dir.path().join("bad.map");
    std::fs::write(&bad, "0,0\n0,x\n").unwrap_or_else(|e| panic!("{e}"));
    let mut app = quick_app();
    app.path_field = bad.display().to_string();
    let before = app.doc.editor.map.clone();
    let mut h = harness(app);
    h.run();
    h.get_by_label("Open").click();
    h.run();
    assert!(
        h.query_by_label_contains("bad.map:2:3: 'x' is not an integer")
            .is_some()
    );
    assert_eq!(h.state().doc.editor.map, before);
}

#[test]
fn go_without_a_goal_is_a_message_not_a_crash() {
    let mut app = quick_app();
    let g = app.doc.editor.map.find(Cell::Goal)[0];
    let mut m = app.doc.editor.map.clone();
    m.set(g, Cell::Free);
    app.doc.editor.replace(m, true);
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.run();
    assert!(
        h.query_by_label_contains("cannot plan: the map has no goal")
            .is_some()
    );
    assert!(!h.state().running());
}

/// A scripted run (`gui --go`, `--results`...) whose map cannot be opened,
/// or has no goal, ends with that error (exit status 2 from `run`) instead
/// of running on the default map or waiting for a run that never starts.
#[test]
fn a_scripted_run_on_a_bad_map_ends_with_its_error() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let bad = dir.path().join("bad.map");
    std::fs::write(&bad, "0,0\n0,x\n").unwrap_or_else(|e| panic!("{e}"));
    let failure = || std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
    let said = |f: &std::sync::Arc<std::sync::Mutex<Option<String>>>| {
        f.lock()
            .map(|f| f.clone())
            .unwrap_or_else(|e| panic!("{e}"))
    };
    for path in [bad.clone(), dir.path().join("missing.map")] {
        let f = failure();
        let mut app = quick_app();
        app.scripted = Some(f.clone());
        app.script_pending = true;
        app.go_at_start = true;
        app.open_at_start(path.clone());
        let text = said(&f).unwrap_or_else(|| panic!("{}: no failure", path.display()));
        assert!(text.contains(&path.display().to_string()), "{text}");
        assert!(app.allow_close && !app.go_at_start, "{text}");
    }
    // A map without a goal: Go cannot start.
    let no_goal = |app: &mut TomstarApp| {
        let g = app.doc.editor.map.find(Cell::Goal)[0];
        let mut m = app.doc.editor.map.clone();
        m.set(g, Cell::Free);
        app.doc.editor.replace(m, true);
    };
    let f = failure();
    let mut app = quick_app();
    app.scripted = Some(f.clone());
    app.script_pending = true;
    no_goal(&mut app);
    app.go();
    let text = said(&f).unwrap_or_else(|| panic!("no failure"));
    assert!(text.contains("the map has no goal"), "{text}");
    assert!(!app.running() && app.allow_close);
    // Once the scripted Go has run, the user edits in the window: a Go that
    // cannot start is a message, the window stays.
    let f = failure();
    let mut app = quick_app();
    app.scripted = Some(f.clone());
    app.script_pending = true;
    let mut h = harness(app);
    h.run();
    h.state_mut().go();
    wait_done(&mut h);
    no_goal(h.state_mut());
    h.state_mut().go();
    h.run();
    assert!(said(&f).is_none() && !h.state().allow_close);
    assert!(
        h.query_by_label_contains("cannot plan: the map has no goal")
            .is_some()
    );
    // Not scripted: the message only, the window stays.
    let mut app = quick_app();
    app.open_at_start(bad);
    assert!(!app.allow_close);
}

/// A stroke whose pointer runs off the map (a fast drag past its edge) is
/// painted up to the edge, not cut at the last position over the map.
#[test]
fn a_stroke_that_runs_off_the_map_is_painted_to_its_edge() {
    let mut h = harness(quick_app());
    h.run();
    let before = h.state().doc.editor.map.clone();
    let map = map_rect(&h);
    let start = cell_pos(&h, (34, 11));
    h.hover_at(start);
    h.drag_at(start);
    h.run();
    // Straight down, well past the bottom edge, in one move.
    let below = Pos2::new(start.x, map.max.y + 40.0);
    h.hover_at(below);
    h.drop_at(below);
    h.run();
    let after = &h.state().doc.editor.map;
    for r in 34..40 {
        if before.get((r, 11)) == Some(Cell::Free) {
            assert_eq!(after.get((r, 11)), Some(Cell::Obstacle), "row {r}");
        }
    }
    assert_eq!(before.get((39, 11)), Some(Cell::Free), "the test's column");
}

/// Enter in the Path field opens the file typed there (no Go), and the
/// unsaved-changes dialog says what it guards.
#[test]
fn enter_in_the_path_field_opens_the_file() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let file = dir.path().join("other.map");
    let other = Map::reset(12, 9);
    tomstar::io::save_map(&file, &other).unwrap_or_else(|e| panic!("{e}"));
    let mut h = harness(quick_app());
    h.run();
    h.get_by_role(Role::TextInput).click();
    h.run();
    h.get_by_role(Role::TextInput)
        .type_text(&file.display().to_string());
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().doc.editor.map.rows(), 12, "Enter did not open it");
    assert!(!h.state().running(), "Enter in the field pressed Go");
    // With unsaved changes, the dialog names the file about to replace them.
    paint_cell(&mut h, (5, 5));
    h.get_by_role(Role::TextInput).click();
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert!(
        h.query_by_label_contains(&format!("Opening {} throws them away", file.display()))
            .is_some()
    );
}

#[test]
fn editing_during_a_run_keeps_the_gap_against_the_snapshot() {
    let mut app = quick_app();
    app.settings.select(PlannerKind::Tom, false);
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.step();
    // Wall off a corridor right away, while the run may still go on.
    let p = cell_pos(&h, (20, 2));
    h.hover_at(p);
    h.drag_at(p);
    h.step();
    h.drop_at(p);
    wait_done(&mut h);
    h.run();
    assert!(h.state().session.jobs.iter().all(|j| j.stale));
    assert!(h.query_all_by_label_contains("(stale").next().is_some());
    let rows = h.state().session.rows();
    assert!(
        rows.iter().all(|r| r.gap() == Some(0.0)),
        "the optimum is the snapshot's"
    );
    // The edit taken back: the results are of this map again; redone, not.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert!(h.state().session.jobs.iter().all(|j| !j.stale));
    assert!(h.query_all_by_label_contains("(stale").next().is_none());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run();
    assert!(h.state().session.jobs.iter().all(|j| j.stale));
}

#[test]
fn file_and_run_shortcuts_work_with_the_focus_in_a_text_field() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let file = dir.path().join("case.map");
    let mut app = quick_app();
    tomstar::io::save_map(&file, &app.doc.editor.map).unwrap_or_else(|e| panic!("{e}"));
    app.path_field = file.display().to_string();
    let mut h = harness(app);
    h.run();
    h.get_by_label("Open").click();
    h.run();
    // Paint, then put the focus in the Path field.
    paint_cell(&mut h, (10, 10));
    assert!(h.state().doc.editor.dirty());
    h.get_by_role(Role::TextInput).click();
    h.run();
    // Ctrl+Y and Ctrl+Shift+Z belong to the field: no map redo, no undo.
    let painted = h.state().doc.editor.map.clone();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(h.state().doc.editor.map, painted);
    // Ctrl+S saves the document from anywhere.
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert!(!h.state().doc.editor.dirty());
    let on_disk =
        tomstar::io::read_map(&file, Default::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(on_disk, painted);
    // Ctrl+O asks for a file from anywhere.
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    assert!(h.state().files.is_pending() || h.state().message.is_some());
    // Esc cancels a run from anywhere.
    let mut app = quick_app();
    app.settings.select(PlannerKind::AStar, false);
    app.doc.editor.replace(Map::random(400, 400, 0.2, 3), true);
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.step();
    h.get_by_role(Role::TextInput).click();
    h.step();
    h.key_press(Key::Escape);
    wait_done(&mut h);
    assert_eq!(
        h.state().message.as_ref().map(|m| m.text.as_str()),
        Some("cancelled")
    );
}

#[test]
fn jps_and_theta_star_run_beside_a_star_with_jps_scans_replayed() {
    use super::replay::{Cursor, Layer, Record};
    use tomstar::planner::PlannerSpec;
    use tomstar::planner::jps::SCANNED;
    let mut h = harness(TomstarApp::new(Settings::default()));
    h.run();
    h.get_by_label("TopOpt").click();
    h.get_by_label("JPS").click();
    h.get_by_label("Theta*").click();
    h.run();
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    let s = &h.state().session;
    let specs: Vec<&PlannerSpec> = s.jobs.iter().map(|j| &j.spec).collect();
    assert_eq!(specs.len(), 3, "{specs:?}");
    assert_eq!(specs[1], &PlannerSpec::Jps);
    assert_eq!(specs[2], &PlannerSpec::Theta);
    // JPS's record: jump points expanded, and the cells its jumps scanned.
    let Record::Search(legs) = &s.jobs[1].record else {
        panic!("JPS recorded no search");
    };
    assert!(!legs[0].scanned.is_empty());
    // Theta* is replayed expansion by expansion, as A* is.
    assert!(matches!(&s.jobs[2].record, Record::Search(l) if !l[0].expanded.is_empty()));
    let mut cursor = Cursor::default();
    let cells = h.state().doc.editor.map.cells().len();
    cursor.seek(&s.jobs[1].record, cells, s.jobs[1].record.len());
    assert!(matches!(&cursor.layer, Layer::Marks(m) if m.contains(&SCANNED)));
    // Each planner's gap is under its own rules: A* cuts corners (the
    // study's rule), JPS does not, and both are optimal.
    let rows = s.rows();
    assert_eq!(rows[0].gap(), Some(0.0));
    assert_eq!(rows[1].gap(), Some(0.0));
    let (jps, theta) = (rows[1].result.length, rows[2].result.length);
    assert!(theta.unwrap_or(f64::MAX) <= jps.unwrap_or(0.0) + 1e-9);
    // The replay's end draws every path; Theta*'s is its few waypoints.
    h.get_by_label(">|").click();
    h.step();
    let s = &h.state().session;
    assert!(s.jobs.iter().all(|j| !j.shown_path().is_empty()));
    assert!(s.jobs[2].shown_path().len() < s.jobs[1].shown_path().len());
}

#[test]
fn the_hybrid_runs_beside_a_star_over_its_corridor() {
    use super::replay::{Cursor, Layer, Record};
    use tomstar::planner::PlannerSpec;
    use tomstar::planner::astar::CLOSED;
    use tomstar::planner::hybrid::CORRIDOR;
    let mut h = harness(TomstarApp::new(Settings::default()));
    h.run();
    h.get_by_label("TopOpt").click();
    h.get_by_label("Hybrid").click();
    h.run();
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    let s = &h.state().session;
    assert_eq!(s.jobs.len(), 2);
    assert!(matches!(s.jobs[1].spec, PlannerSpec::Hybrid(_)));
    // Its A* was recorded, and its corridor is known: the replay's end shows
    // the closed set over the corridor, the corridor where A* did not go.
    assert!(matches!(&s.jobs[1].record, Record::Search(legs) if !legs.is_empty()));
    let corridor = s.jobs[1].corridor().expect("the hybrid's corridor");
    let cells = h.state().doc.editor.map.cells().len();
    assert_eq!(corridor.len(), cells);
    assert!(corridor.iter().filter(|&&c| c).count() < cells);
    let mut cursor = Cursor::default();
    cursor.set_corridor(Some(corridor));
    cursor.seek(&s.jobs[1].record, cells, s.jobs[1].record.len());
    let Layer::Marks(marks) = &cursor.layer else {
        panic!("no search picture");
    };
    assert!(marks.contains(&CORRIDOR) && marks.contains(&CLOSED));
    // Nothing outside the corridor was searched or drawn as corridor.
    assert!(
        marks
            .iter()
            .zip(corridor)
            .all(|(&m, &c)| c || m != CORRIDOR && m != CLOSED)
    );
    // The table: found, never shorter than the optimum.
    let rows = s.rows();
    assert!(rows[1].result.found);
    assert!(rows[1].gap().is_some_and(|g| g >= 0.0));
    // The --planners list names it too.
    let mut settings = Settings::default();
    settings.select_planners("octile,hybrid").unwrap();
    assert!(settings.selected(PlannerKind::Hybrid) && !settings.selected(PlannerKind::Tom));
}

#[test]
fn live_mode_is_switched_by_label_and_plans_at_once() {
    let mut h = harness(quick_app());
    h.run();
    h.get_by_label("Live").click();
    for _ in 0..5 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_eq!(h.state().live.config.mode, super::live::LiveMode::Live);
    assert!(
        !h.state().live.dstar.path.is_empty(),
        "{}",
        h.state().live.status
    );
    assert!(h.state().canvas.live.is_some());
    h.get_by_label("Drive").click();
    h.step();
    h.step();
    assert_eq!(h.state().live.config.mode, super::live::LiveMode::Drive);
    assert!(h.state().live.robot.cell.is_some());
    h.get_by_label("Off").click();
    h.step();
    h.step();
    assert_eq!(h.state().live.config.mode, super::live::LiveMode::Off);
    assert!(h.state().canvas.live.is_none());
}

/// Live on a map over the cells it plans on switches itself off and says
/// why in the status bar: left on, its legend said "no path" on a map
/// with one, and TOM's row waited for a plan that never came.
#[test]
fn live_switches_off_on_a_map_too_big_for_it() {
    let mut app = quick_app();
    let side = 501; // 251,001 cells, one row and column past the limit
    let mut map = tomstar::map::Map::new(side, side);
    map.set((0, 0), tomstar::map::Cell::Start);
    map.set((side - 1, side - 1), tomstar::map::Cell::Goal);
    app.doc.editor.replace(map, true);
    let mut h = harness(app);
    h.run();
    h.get_by_label("Live").click();
    for _ in 0..3 {
        h.step();
    }
    assert_eq!(h.state().live.config.mode, super::live::LiveMode::Off);
    assert!(h.state().canvas.live.is_none());
    let said = h.state().message.as_ref().map(|m| m.text.clone());
    assert!(
        said.as_deref()
            .is_some_and(|t| t.contains("501x501 is over the 250000 cells")),
        "{said:?}"
    );
}

#[test]
fn the_terrain_brush_and_the_robot_controls_edit_the_map_and_save_keeps_them() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let file = dir.path().join("terrain.tmap");
    let mut h = harness(quick_app());
    h.run();
    h.get_by_label("Terrain").click();
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "Terrain cost")
        .set_value_accesskit(7.0);
    h.run();
    assert_eq!(h.state().settings.terrain_cost, 7.0);
    // Case 2: (20, 5) is free ground left of the long wall.
    paint_cell(&mut h, (20, 5));
    let map = &h.state().doc.editor.map;
    assert_eq!(map.cost((20, 5)), 7.0);
    assert_eq!(
        map.get((20, 5)),
        Some(Cell::Free),
        "the brush paints cost, not cells"
    );
    assert!(h.state().doc.editor.dirty());
    // The robot's clearance: the cleared zone is computed and drawn.
    h.get_by_role_and_label(Role::SpinButton, "Clearance")
        .set_value_accesskit(1.5);
    h.run();
    h.run();
    assert_eq!(h.state().doc.editor.map.terrain().clearance, 1.5);
    let cleared = h.state().canvas.cleared().map(<[bool]>::to_vec);
    let cleared = cleared.unwrap_or_else(|| panic!("no cleared zone drawn"));
    // (12, 9) is one cell left of the wall at column 10: cleared; (20, 5) is not.
    assert!(cleared[12 * 40 + 9] && !cleared[20 * 40 + 5]);
    h.get_by_label("Inflation").click();
    h.run();
    assert!(h.state().doc.editor.map.terrain().inflation.is_some());
    // Save keeps costs, clearance and inflation.
    h.state_mut().path_field = file.display().to_string();
    h.run();
    h.get_by_label("Save as").click();
    h.run();
    let back = tomstar::io::read_map(&file, Default::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, h.state().doc.editor.map);
    assert_eq!(back.cost((20, 5)), 7.0);
    assert_eq!(back.terrain().clearance, 1.5);
    assert!(back.terrain().inflation.is_some());
    // One undo step per control: inflation, clearance, then the stroke.
    for _ in 0..3 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run();
    }
    assert_eq!(h.state().doc.editor.map.terrain().clearance, 0.0);
    assert_eq!(h.state().doc.editor.map.cost((20, 5)), 1.0);
}

#[test]
fn live_mode_shows_both_detours_around_a_wall_painted_across_the_channel() {
    let mut h = harness(quick_app());
    h.run();
    h.get_by_label("Live").click();
    let settle = |h: &mut Harness<'_, TomstarApp>| {
        for _ in 0..3000 {
            h.step();
            let live = &h.state().live;
            if !live.dstar.path.is_empty() && !live.busy() && !live.tom_running() {
                h.step();
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        panic!("Live did not settle: {}", h.state().live.tom.status);
    };
    settle(&mut h);
    let before = h.state().live.dstar.path.clone();
    assert!(
        before.iter().any(|&(r, c)| r == 20 && c <= 9),
        "down the left channel: {before:?}"
    );
    // A wall across case 2's left channel: row 20, columns 0 to 9.
    let a = cell_pos(&h, (20, 0));
    let b = cell_pos(&h, (20, 9));
    h.hover_at(a);
    h.drag_at(a);
    h.run();
    h.hover_at(b);
    h.run();
    h.drop_at(b);
    h.run();
    settle(&mut h);
    let map = h.state().doc.editor.map.clone();
    let problem = map.problem().unwrap_or_else(|e| panic!("{e}"));
    let live = &h.state().live;
    assert_eq!(live.ghost.path, before, "the blocked path is ghosted");
    let rules = (
        tomstar::planner::Connectivity::Eight,
        tomstar::planner::Corners::Cut,
    );
    let check = |p: &[(usize, usize)]| {
        tomstar::planner::check::check_path(&problem, p, rules.0, rules.1)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let d = check(&live.dstar.path);
    let t = check(&live.tom.path);
    assert!(d > 61.3 && t >= d - 1e-9, "{d} {t}");
    let overlay = h
        .state()
        .canvas
        .live
        .clone()
        .unwrap_or_else(|| panic!("no overlay"));
    assert_eq!(overlay.ghost, before);
    assert_eq!(overlay.tom_path, h.state().live.tom.path);
    let legend: Vec<_> = overlay.legend.iter().map(|l| l.text.clone()).collect();
    assert!(
        legend[1].ends_with(&format!("detour: {d:.3}")),
        "{legend:?}"
    );
    assert!(
        legend[2].starts_with(&format!("TOM detour: {t:.3}")),
        "{legend:?}"
    );
    // The row reports TOM's warm re-plan against the cold start.
    let status = h.state().live.tom.status.clone();
    h.get_by_label(&status);
    assert!(status.contains("cold start on the same map"), "{status}");
}

/// Map > Place start and goal far apart, with JPS ticked, keeps both ends
/// where JPS can leave them: not on a diagonal tail of cells that meet only
/// at corners (which the corner-cutting placement picks without it).
#[test]
fn far_apart_in_the_menu_follows_the_planners_ticked() {
    let tail = |r: usize, c: usize| {
        if r < 3 && c < 3 || r >= 3 && r == c {
            Cell::Free
        } else {
            Cell::Obstacle
        }
    };
    let cells = (0..36).map(|i| tail(i / 6, i % 6)).collect();
    let map = Map::from_cells(6, 6, cells).unwrap();
    let ends = |h: &Harness<'_, TomstarApp>| {
        let m = &h.state().doc.editor.map;
        [m.find(Cell::Start)[0], m.find(Cell::Goal)[0]]
    };
    let mut app = quick_app();
    app.settings.select(PlannerKind::Tom, false);
    app.doc.editor.replace(map, true);
    let mut h = harness(app);
    h.run();
    h.get_by_role_and_label(Role::Button, "Map").click();
    h.run();
    h.get_by_label("Place start and goal far apart").click();
    h.run();
    // A* with corner cutting only: the tail's end is one of the two.
    assert!(ends(&h).contains(&(5, 5)), "{:?}", ends(&h));
    h.get_by_label("JPS").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "Map").click();
    h.run();
    h.get_by_label("Place start and goal far apart").click();
    h.run();
    for (r, c) in ends(&h) {
        assert!(r < 3 && c < 3, "{:?}", ends(&h));
    }
}

/// Quick mode: every panel shows the run that just happened. A second run on
/// a changed map (clearance 1) draws its own density field, not the first
/// run's, and the convergence tab says that a Quick run keeps no curves.
#[test]
fn quick_runs_show_their_own_tom_field_and_say_they_kept_no_curves() {
    use super::replay::Layer;
    let mut app = quick_app();
    app.settings.select(PlannerKind::AStar, false);
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    h.run();
    let field = |h: &Harness<'_, TomstarApp>| {
        let r = h.state().session.jobs[0].result().cloned();
        let tom = r.and_then(|r| r.result.tom).unwrap_or_default();
        tom.density
            .iter()
            .map(|&x| tomstar::run::quantise(x))
            .collect::<Vec<u8>>()
    };
    let first = field(&h);
    assert_eq!(
        h.state().canvas.job_layer(0),
        Some(&Layer::Density(first.clone()))
    );
    h.state_mut().handle(super::action::Action::SetRobot {
        clearance: 1.0,
        inflation: None,
    });
    h.run();
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    h.run();
    let second = field(&h);
    assert_ne!(first, second, "clearance 1 changes TOM's field");
    assert_eq!(h.state().canvas.job_layer(0), Some(&Layer::Density(second)));
    h.get_by_label("TOM convergence").click();
    h.run();
    assert!(h.query_by_label_contains("This run was Quick").is_some());
    assert!(h.query_by_label_contains("No TOM run yet").is_none());
}

/// Map > Place start and goal far apart keeps the stopovers.
#[test]
fn far_apart_keeps_the_stopovers() {
    let mut app = quick_app();
    app.settings.stopover = true;
    let mut map = Map::reset(20, 20);
    map.set((5, 10), Cell::Stopover);
    map.set((12, 3), Cell::Stopover);
    app.doc.editor.replace(map, true);
    let mut h = harness(app);
    h.run();
    h.get_by_role_and_label(Role::Button, "Map").click();
    h.run();
    h.get_by_label("Place start and goal far apart").click();
    h.run();
    let m = &h.state().doc.editor.map;
    assert_eq!(m.find(Cell::Stopover), vec![(5, 10), (12, 3)]);
    assert_eq!(m.find(Cell::Start).len(), 1);
    assert!(h.query_by_label_contains("2 stop(s) kept").is_some());
}

/// Theta*'s gap says what it is against (it may be negative).
#[test]
fn theta_stars_gap_is_labelled_by_what_it_is_against() {
    let mut app = quick_app();
    app.settings.select(PlannerKind::Tom, false);
    app.settings.select(PlannerKind::Theta, true);
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    h.run();
    let rows = h.state().session.rows();
    let theta = rows.iter().find(|r| r.any_angle()).map(|r| r.gap());
    assert!(theta.flatten().is_some_and(|g| g < 0.0), "{theta:?}");
    assert_eq!(h.query_all_by_label_contains("vs 8-conn.").count(), 1);
    let text = tomstar::compare::format_table(&rows, tomstar::compare::TableFormat::Table);
    assert!(text.contains(tomstar::compare::ANY_ANGLE_GAP));
    let csv = tomstar::compare::format_table(&rows, tomstar::compare::TableFormat::Csv);
    assert!(!csv.contains("any-angle"));
}

/// The status bar forgets a message about a map that was replaced.
#[test]
fn the_status_bar_drops_messages_about_a_replaced_map() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let file = dir.path().join("depot_edited.map");
    let mut app = quick_app();
    app.path_field = file.display().to_string();
    let mut h = harness(app);
    h.run();
    h.get_by_label("Save as").click();
    h.run();
    assert!(h.query_by_label_contains("saved ").is_some());
    h.get_by_label("Examples").click();
    h.run();
    h.get_by_label("maze").click();
    h.run();
    assert!(h.state().doc.path.is_none());
    assert!(h.query_by_label_contains("depot_edited").is_none());
}

/// The frame that carries out an undo or a redo asks for the next one, which
/// draws the map as it now is (no pointer move needed).
#[test]
fn undo_and_redo_repaint_without_a_pointer_move() {
    let mut h = harness(quick_app());
    h.run();
    paint_cell(&mut h, (10, 10));
    for (m, k) in [
        (Modifiers::COMMAND, Key::Z),
        (Modifiers::COMMAND, Key::Y),
        (Modifiers::COMMAND, Key::Z),
        (Modifiers::COMMAND | Modifiers::SHIFT, Key::Z),
    ] {
        h.key_press_modifiers(m, k);
        // `run` stops at the first frame that asks for no other.
        h.run();
        let app = h.state();
        assert!(app.doc.editor.changed.is_empty(), "{k:?}: cells not drawn");
        assert_eq!(
            app.canvas.drawn_generation(),
            Some(app.doc.editor.generation),
            "{k:?}: the canvas shows an older map"
        );
    }
    assert_eq!(h.state().doc.editor.map.get((10, 10)), Some(Cell::Obstacle));
}

/// A slow frame carries several pointer moves: the stroke follows each of
/// them in order (an L painted as an L, not as its diagonal).
#[test]
fn a_stroke_follows_every_pointer_event_of_a_slow_frame() {
    let mut h = harness(quick_app());
    h.run();
    let before = h.state().doc.editor.map.clone();
    let (a, b, c) = ((20, 2), (20, 8), (26, 8));
    h.hover_at(cell_pos(&h, a));
    h.run();
    // Press, two moves and the release, all in one frame.
    h.drag_at(cell_pos(&h, a));
    h.hover_at(cell_pos(&h, b));
    h.hover_at(cell_pos(&h, c));
    h.drop_at(cell_pos(&h, c));
    h.run();
    let map = &h.state().doc.editor.map;
    let cells = (2..=8).map(|c| (20, c)).chain((20..=26).map(|r| (r, 8)));
    for p in cells {
        if before.get(p) == Some(Cell::Free) {
            assert_eq!(map.get(p), Some(Cell::Obstacle), "{p:?} lost");
        }
    }
    // Moves before the release, press in an earlier frame: the same.
    let mut h = harness(quick_app());
    h.run();
    h.hover_at(cell_pos(&h, a));
    h.drag_at(cell_pos(&h, a));
    h.run();
    h.hover_at(cell_pos(&h, b));
    h.hover_at(cell_pos(&h, c));
    h.run();
    h.drop_at(cell_pos(&h, c));
    h.run();
    let map = &h.state().doc.editor.map;
    assert_eq!(map.get((20, 5)), Some(Cell::Obstacle));
    assert_eq!(map.get((23, 8)), Some(Cell::Obstacle));
}

/// Where the map is drawn, panel by panel (the first panel's map square and
/// the last panel).
fn map_place(h: &Harness<'_, TomstarApp>) -> (Option<egui::Rect>, Option<egui::Rect>) {
    (
        h.state().canvas.last_map_rect,
        h.state().canvas.last_panel(),
    )
}

/// The map moves only when the user resizes or zooms: not on Go, not when a
/// results tab is chosen, not when Live or Drive is switched on.
#[test]
fn the_map_stays_put_on_go_tabs_and_live_modes() {
    let mut app = quick_app();
    app.settings.subplot = true;
    let mut h = harness(app);
    h.run();
    let at_start = map_place(&h);
    assert!(at_start.0.is_some());
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    h.run();
    assert_eq!(map_place(&h), at_start, "Go moved the map");
    for tab in ["Time plot", "TOM convergence", "TOM re-plans", "Results"] {
        h.get_by_label(tab).click();
        h.run();
        assert_eq!(map_place(&h), at_start, "the {tab} tab moved the map");
    }
    for mode in ["Live", "Drive", "Off"] {
        h.get_by_label(mode).click();
        for _ in 0..3 {
            h.step();
        }
        assert_eq!(map_place(&h), at_start, "{mode} moved the map");
    }
    // One panel and a selector: the selector row is there before a run too.
    let mut app = quick_app();
    app.settings.subplot = false;
    let mut h = harness(app);
    h.run();
    let at_start = map_place(&h);
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    h.run();
    assert_eq!(map_place(&h), at_start, "Go moved the single panel");
}

/// A press beside the map, on a tile's title or on the results panel's
/// edge never paints, however the drag goes on over the map.
#[test]
fn a_press_that_starts_off_the_map_never_paints() {
    let mut h = harness(quick_app());
    h.run();
    let before = h.state().doc.editor.map.clone();
    let map = map_rect(&h);
    let inside = cell_pos(&h, (20, 5));
    let drag = |h: &mut Harness<'_, TomstarApp>, from: Pos2| {
        h.hover_at(from);
        h.drag_at(from);
        h.run();
        h.hover_at(inside);
        h.run();
        h.hover_at(inside + Vec2::new(30.0, 0.0));
        h.run();
        h.drop_at(inside + Vec2::new(30.0, 0.0));
        h.run();
    };
    // Beside the map (left of the square), above it (a tile's title), and
    // on the results panel's top edge, just under the map.
    drag(&mut h, Pos2::new(map.min.x - 5.0, map.center().y));
    drag(&mut h, Pos2::new(map.center().x, map.min.y - 9.0));
    drag(&mut h, Pos2::new(map.center().x, map.max.y + 7.0));
    assert_eq!(h.state().doc.editor.map, before);
    assert!(!h.state().doc.editor.dirty());
}

/// Typing a number into a dialog's field gives that number.
#[test]
fn dialog_number_fields_take_typed_numbers() {
    let mut h = harness(quick_app());
    h.run();
    h.get_by_label("New").click();
    h.run();
    for (field, text) in [("rows", "1000"), ("cols", "30")] {
        let f = h.get_by_role_and_label(Role::TextInput, field);
        f.click();
        h.run();
        h.key_press_modifiers(Modifiers::COMMAND, Key::A);
        h.get_by_role_and_label(Role::TextInput, field)
            .type_text(text);
        h.run();
    }
    h.get_by_label("Create").click();
    h.run();
    let m = &h.state().doc.editor.map;
    assert_eq!((m.rows(), m.cols()), (1000, 30));
    // Not a number: Create waits and the field says why.
    h.get_by_label("New").click();
    h.run();
    h.get_by_role_and_label(Role::TextInput, "rows").click();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "rows")
        .type_text("12x");
    h.run();
    assert!(
        h.query_by_label_contains("a number from 2 to 4096")
            .is_some()
    );
    h.get_by_label("Create").click();
    h.run();
    assert_eq!(h.state().doc.editor.map.rows(), 1000);
}

/// File > Export figure: the canvas as shown, as an SVG a parser reads
/// (an image per panel, the paths as polylines, the markers as circles, the
/// titles and the legend as text) and as PNG at 2x.
#[test]
fn export_figure_writes_an_svg_and_a_png_of_the_panels() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let svg = dir.path().join("fig.svg");
    let png = dir.path().join("fig.png");
    let mut h = harness(quick_app());
    h.run();
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    h.run();
    for (file, scale) in [(&svg, "1"), (&png, "2")] {
        h.get_by_label("File").click();
        h.run();
        h.get_by_label("Export figure...").click();
        h.run();
        let field = h.get_by_role_and_label(Role::TextInput, "file");
        field.click();
        h.run();
        h.key_press_modifiers(Modifiers::COMMAND, Key::A);
        h.get_by_role_and_label(Role::TextInput, "file")
            .type_text(&file.display().to_string());
        h.get_by_role_and_label(Role::TextInput, "PNG scale")
            .click();
        h.run();
        h.key_press_modifiers(Modifiers::COMMAND, Key::A);
        h.get_by_role_and_label(Role::TextInput, "PNG scale")
            .type_text(scale);
        h.run();
        h.get_by_label("Export").click();
        h.run();
        assert!(
            h.query_by_label_contains("figure written to").is_some(),
            "{:?}",
            h.state().message
        );
    }
    let text = std::fs::read_to_string(&svg).unwrap_or_else(|e| panic!("{e}"));
    let mut count = std::collections::HashMap::<String, usize>::new();
    let mut words = String::new();
    for e in xml::reader::EventReader::new(text.as_bytes()) {
        match e.unwrap_or_else(|e| panic!("not XML: {e}")) {
            xml::reader::XmlEvent::StartElement { name, .. } => {
                *count.entry(name.local_name).or_default() += 1;
            }
            xml::reader::XmlEvent::Characters(t) => words.push_str(&t),
            _ => {}
        }
    }
    assert_eq!(count.get("svg"), Some(&1));
    assert_eq!(count.get("image"), Some(&2), "{count:?}");
    assert_eq!(count.get("polyline"), Some(&2), "{count:?}");
    assert_eq!(count.get("circle"), Some(&4), "start and goal twice");
    assert!(words.contains("A* Diagonal: length 61.21"), "{words}");
    assert!(words.contains("TOM"), "{words}");
    for name in ["obstacle", "start", "goal", "path", "TOM density 1"] {
        assert!(words.contains(name), "legend lacks {name}: {words}");
    }
    let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("{e}"));
    assert!(tomstar::io::image::looks_like_png(&bytes));
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().unwrap_or_else(|e| panic!("{e}"));
    let (w, _) = reader.info().size();
    let figure = h
        .state()
        .canvas
        .figure(&h.state().doc.editor.map, &h.state().session)
        .unwrap_or_else(|| panic!("no figure"));
    assert_eq!(w, (figure.width * 2.0).ceil() as u32);
}

/// `--screenshot` says what it does: the replay is skipped to its end, not
/// waited for (the run's ending is what it waits for).
#[test]
fn the_screenshot_option_says_the_replay_is_skipped() {
    use clap::Args;
    let cmd = super::GuiArgs::augment_args(clap::Command::new("gui"));
    let help = |name: &str| {
        cmd.get_arguments()
            .find(|a| a.get_id() == name)
            .and_then(|a| a.get_help())
            .map(|h| h.to_string())
            .unwrap_or_default()
    };
    assert!(
        help("screenshot").contains("skipped to its end"),
        "{}",
        help("screenshot")
    );
    assert!(!help("screenshot").contains("replay have ended"));
    assert!(help("figure").contains("SVG"));
}

/// At 800x600 every toolbar slider keeps its label inside the window (they
/// wrap onto new rows), and the results panel's row of tabs and buttons
/// wraps instead of widening the panel past the window's edge (which left
/// the table's right columns with nothing to scroll).
#[test]
fn at_800x600_the_sliders_and_the_results_row_stay_in_the_window() {
    let mut h = Harness::builder()
        .with_size(Vec2::new(800.0, 600.0))
        .build_ui_state(|ui, app: &mut TomstarApp| app.root_ui(ui), quick_app());
    h.run();
    h.get_by_label("Go").click();
    wait_done(&mut h);
    h.run();
    for label in [
        "timeline",
        "exp/s",
        "it/s",
        "Fit",
        "Copy CSV",
        "Copy Markdown",
    ] {
        // A slider's value field carries its label too.
        for node in h.get_all_by_label(label) {
            let r = node.rect();
            assert!(
                r.min.x >= 0.0 && r.max.x <= 800.0 && r.max.y <= 600.0,
                "{label}: {r:?}"
            );
        }
    }
}

/// The README's table "The window's times against the CLI's" says that Go
/// in the editor finds the lengths `tomstar compare` finds on the 240x240
/// refinement of case 2 (A* Diagonal and TOM auto: "367.2792 both" in both
/// rows): the editor, opened on the map with the planners `--planners
/// octile,tom` selects (the replay on, the default), gives the library's
/// compare's lengths, called as the CLI calls it, and they are the README's.
#[test]
fn the_editor_and_compare_give_the_readmes_lengths_on_the_240x240_map() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("maps").join("ryu2_refined_240.map");
    let mut app = TomstarApp::new(Settings::default());
    app.settings
        .select_planners("octile,tom")
        .unwrap_or_else(|e| panic!("{e}"));
    app.path_field = file.display().to_string();
    let mut h = harness(app);
    h.run();
    h.get_by_label("Open").click();
    h.run();
    assert_eq!(h.state().doc.path.as_deref(), Some(file.as_path()));
    h.get_by_label("Go").click();
    h.step();
    wait_done(&mut h);
    let lengths = |rows: &[tomstar::compare::Row]| -> Vec<(String, Option<f64>)> {
        rows.iter()
            .map(|r| (r.method.clone(), r.result.length))
            .collect()
    };
    let editor = lengths(&h.state().session.rows());
    // `tomstar compare MAP --planners octile,tom`, as src/cli/compare.rs runs it.
    let map = tomstar::io::read_map(&file, Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let problem = map.problem().unwrap_or_else(|e| panic!("{e}"));
    let astar = tomstar::planner::AStarParams {
        heuristic: tomstar::planner::Heuristic::Octile,
        ..Default::default()
    };
    let specs: Vec<_> =
        tomstar::compare::parse_chosen_list("octile,tom", astar, &Default::default())
            .unwrap_or_else(|e| panic!("{e}"))
            .into_iter()
            .map(|c| c.spec)
            .collect();
    let cli = tomstar::compare::compare(&problem, &specs, 1).unwrap_or_else(|e| panic!("{e}"));
    let cli = lengths(&cli);
    assert_eq!(
        cli.iter().map(|(m, _)| m.as_str()).collect::<Vec<_>>(),
        ["A* Diagonal", "TOM (auto)"]
    );
    assert_eq!(editor, cli, "the editor's table against compare's");
    // The README's column "lengths", in its `compare` row and its editor row.
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap_or_else(|e| panic!("{e}"));
    let said: Vec<&str> = ["| `compare`, mean of 3 ", "| editor, mean of 3 "]
        .iter()
        .map(|head| {
            let line = readme
                .lines()
                .find(|l| l.starts_with(head))
                .unwrap_or_else(|| panic!("no README row {head}"));
            line.trim_end_matches(" |")
                .rsplit(" | ")
                .next()
                .unwrap_or(line)
        })
        .collect();
    for (_, length) in &editor {
        let length = length.unwrap_or_else(|| panic!("no path: {editor:?}"));
        let want = format!("{length:.4} both");
        assert_eq!(said, [want.as_str(); 2], "{editor:?}");
    }
}
