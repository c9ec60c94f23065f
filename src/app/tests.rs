//! egui_kittest tests: the editor driven headless by its labels and the mouse.

use super::{Settings, TomstarApp};
use egui::{Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use tomstar::map::Cell;

fn harness(app: TomstarApp) -> Harness<'static, TomstarApp> {
    Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut TomstarApp| app.root_ui(ui), app)
}

fn cell_pos(h: &Harness<'_, TomstarApp>, (r, c): (usize, usize)) -> Pos2 {
    let app = h.state();
    let rect = app.last_map_rect.unwrap();
    let (rows, cols) = (app.editor.map.rows() as f32, app.editor.map.cols() as f32);
    Pos2::new(
        rect.min.x + (c as f32 + 0.5) * rect.width() / cols,
        rect.min.y + (r as f32 + 0.5) * rect.height() / rows,
    )
}

/// Steps until the run has ended (the workers are real threads).
fn wait_done(h: &mut Harness<'_, TomstarApp>) {
    for _ in 0..2000 {
        h.step();
        if !h.state().running() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("the run did not finish");
}

#[test]
fn dragging_paints_obstacles_and_undo_redo_restore() {
    let mut h = harness(TomstarApp::new(Settings::default()));
    h.run();
    let before = h.state().editor.map.clone();
    assert_eq!(before.get((20, 2)), Some(Cell::Free));
    let a = cell_pos(&h, (20, 2));
    let b = cell_pos(&h, (20, 6));
    h.hover_at(a);
    h.drag_at(a);
    h.run();
    for k in 1..=8 {
        h.hover_at(a + (b - a) * (k as f32 / 8.0));
        h.run();
    }
    h.drop_at(b);
    h.run();
    for c in 2..=6 {
        assert_eq!(
            h.state().editor.map.get((20, c)),
            Some(Cell::Obstacle),
            "col {c}"
        );
    }
    assert!(h.state().editor.dirty);
    assert!(h.state().title().starts_with("* "));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert_eq!(h.state().editor.map, before, "one stroke is one undo step");
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.run();
    assert_eq!(h.state().editor.map.get((20, 4)), Some(Cell::Obstacle));
}

#[test]
fn go_with_chosen_heuristics_shows_the_optimal_length() {
    let mut h = harness(TomstarApp::new(Settings::default()));
    h.run();
    h.get_by_label("Dijkstra").click();
    h.get_by_label("TopOpt").click();
    h.run();
    h.get_by_label("Go").click();
    h.step(); // the workers keep waking the UI: no settling while live
    wait_done(&mut h);
    h.run();
    assert_eq!(h.state().jobs.len(), 2);
    // ryu2_multipath: 61.2132 for both, in the table (length and optimal columns).
    assert!(h.get_all_by_label("61.2132").count() >= 4);
    assert!(h.query_by_label("A* Dijkstra").is_some());
}

#[test]
fn cancel_stops_a_long_run() {
    let mut app = TomstarApp::new(Settings::default());
    let big = tomstar::map::Map::random(400, 400, 0.2, 3);
    app.editor.replace(big, None, false);
    app.settings.astar = false;
    app.settings.topopt = true;
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.step(); // the workers keep waking the UI: no settling while live
    assert!(h.state().running());
    h.get_by_label("Cancel").click();
    let t = std::time::Instant::now();
    wait_done(&mut h);
    assert!(t.elapsed().as_secs_f64() < 5.0);
    h.run();
    assert_eq!(h.state().message.as_deref(), Some("cancelled"));
}

#[test]
fn a_bad_file_shows_an_error_and_keeps_the_map() {
    let dir = std::env::temp_dir().join(format!("tomstar-gui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.map");
    std::fs::write(&bad, "0,0\n0,x\n").unwrap();
    let mut app = TomstarApp::new(Settings::default());
    app.path_field = bad.display().to_string();
    let before = app.editor.map.clone();
    let mut h = harness(app);
    h.run();
    h.get_by_label("Open").click();
    h.run();
    assert!(
        h.query_by_label_contains("bad.map:2:3: 'x' is not an integer")
            .is_some()
    );
    assert_eq!(h.state().editor.map, before);
}

#[test]
fn unsaved_changes_are_guarded() {
    let mut app = TomstarApp::new(Settings::default());
    app.editor.paint((10, 10), 1, Cell::Obstacle);
    let painted = app.editor.map.clone();
    let mut h = harness(app);
    h.run();
    h.get_by_label("Examples").click();
    h.run();
    h.get_by_label("maze").click();
    h.run();
    assert!(
        h.query_by_label("The map has unsaved changes. Discard them?")
            .is_some()
    );
    h.get_by_label("Keep editing").click();
    h.run();
    assert_eq!(h.state().editor.map, painted);
    h.get_by_label("Examples").click();
    h.run();
    h.get_by_label("maze").click();
    h.run();
    h.get_by_label("Discard").click();
    h.run();
    assert_ne!(h.state().editor.map, painted);
    assert!(!h.state().editor.dirty);
}

#[test]
fn go_without_a_goal_is_a_message_not_a_crash() {
    let mut app = TomstarApp::new(Settings::default());
    let g = app.editor.map.find(Cell::Goal)[0];
    app.editor.paint(g, 1, Cell::Free);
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

#[test]
fn editing_after_a_run_marks_results_stale() {
    let mut app = TomstarApp::new(Settings::default());
    app.settings.topopt = false;
    let mut h = harness(app);
    h.run();
    h.get_by_label("Go").click();
    h.step(); // the workers keep waking the UI: no settling while live
    wait_done(&mut h);
    h.run();
    assert!(h.state().jobs.iter().all(|j| !j.stale));
    assert_eq!(h.state().editor.map.get((20, 2)), Some(Cell::Free));
    let p = cell_pos(&h, (20, 2));
    h.hover_at(p);
    h.drag_at(p);
    h.run();
    h.drop_at(p);
    h.run();
    assert!(h.state().jobs.iter().all(|j| j.stale));
    assert!(h.query_by_label_contains("(stale").is_some());
}
