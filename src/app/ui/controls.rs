//! The side panel: map buttons, brushes, planners and their settings, with a
//! tooltip on every setting and a colour legend. It scrolls when the window is
//! small; the run controls live in the toolbar, always visible.

use super::texture::{
    CLEARED_COLOUR, CLOSED_COLOUR, CORRIDOR_COLOUR, OPEN_COLOUR, PATH_COLOUR, SCANNED_COLOUR,
    cell_colour, density_colour, terrain_colour,
};
use crate::app::action::Action;
use crate::app::editor::Brush;
use crate::app::settings::Settings;
use crate::app::ui::dialogs::Dialog;
use crate::app::ui::menu::refine_dialog;
use egui::Color32;
use tomstar::map::{Cell, Map};
use tomstar::planner::PlannerKind;
use tomstar::planner::grid::Corners;
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::tom::MassMode;
use tomstar::terrain::Inflation;

/// Draws the side panel's contents.
pub fn ui(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    map: &Map,
    path_field: &str,
    actions: &mut Vec<Action>,
) {
    ui.heading("Map");
    ui.horizontal_wrapped(|ui| {
        if ui
            .button("Reset")
            .on_hover_text("An empty map of this size, start top-left, goal bottom-right")
            .clicked()
        {
            actions.push(Action::Replace {
                map: Map::reset(map.rows(), map.cols()),
                path: None,
                saved: true,
            });
        }
        if ui.button("New").clicked() {
            actions.push(Action::Show(Dialog::NewMap {
                rows: map.rows(),
                cols: map.cols(),
            }));
        }
        if ui.button("Load").clicked() {
            actions.push(Action::OpenDialog { factor: 1 });
        }
        if ui
            .button("Load Mesh")
            .on_hover_text("Load (or refine the current map) with mesh refinement")
            .clicked()
        {
            actions.push(Action::Show(refine_dialog(settings, path_field)));
        }
        if ui.button("Save").clicked() {
            actions.push(Action::Save);
        }
    });
    ui.separator();
    ui.label("Brush (left paints, right erases)");
    ui.horizontal_wrapped(|ui| {
        let mut brushes = vec![Brush::Obstacle, Brush::Free, Brush::Start, Brush::Goal];
        if settings.stopover {
            brushes.push(Brush::Stop);
        }
        brushes.push(Brush::Terrain);
        for b in brushes {
            ui.selectable_value(&mut settings.brush, b, b.label());
        }
    });
    if !settings.stopover && settings.brush == Brush::Stop {
        settings.brush = Brush::Obstacle;
    }
    ui.add_enabled(
        settings.brush.sized(),
        egui::Slider::new(&mut settings.brush_size, 1..=15).text("brush size"),
    )
    .on_hover_text("Obstacle, Free and Terrain paint squares of this many cells; start, goal and stops are single cells");
    ui.add_enabled_ui(settings.brush == Brush::Terrain, |ui| {
        ui.horizontal(|ui| {
            let l = ui.label("Terrain cost");
            ui.add(
                egui::DragValue::new(&mut settings.terrain_cost)
                    .speed(0.1)
                    .range(1.0..=1000.0),
            )
            .labelled_by(l.id)
            .on_hover_text(
                "The cost the Terrain brush paints (1 = plain floor; a step costs its length \
                 times the mean of its two cells' costs); the right button paints 1",
            );
        });
    });
    robot(ui, map, actions);
    ui.checkbox(&mut settings.stopover, "Stop Over")
        .on_hover_text("Plan through the stopovers (the Stop brush places them)");
    ui.separator();
    ui.heading("Planners");
    // Every planner, in the order they run; A* and TOM with their settings.
    for kind in PlannerKind::ALL {
        let (label, tip) = planner_text(kind);
        planner(ui, settings, kind, label, tip);
        match kind {
            PlannerKind::AStar => astar_options(ui, settings),
            PlannerKind::Tom => tom_options(ui, settings),
            PlannerKind::Jps | PlannerKind::Theta | PlannerKind::Hybrid => {}
        }
    }
    ui.separator();
    ui.add(egui::Slider::new(&mut settings.iterations, 1..=50).text("Iterations"))
        .on_hover_text("Runs per planner: the table shows mean, min and max time, as the study averaged ten runs");
    ui.checkbox(&mut settings.quick, "Quick")
        .on_hover_text("Show results at once; off: replay how each planner worked");
    ui.checkbox(&mut settings.subplot, "Subplot")
        .on_hover_text("One panel per planner, side by side; off: one panel and a selector");
    ui.separator();
    legend(ui);
}

/// A planner's checkbox label (the study's names: TopOpt) and tooltip.
fn planner_text(kind: PlannerKind) -> (&'static str, &'static str) {
    match kind {
        PlannerKind::AStar => ("A*", "A* on the grid: one run per ticked heuristic"),
        PlannerKind::Jps => (
            "JPS",
            "Jump Point Search: A*'s optimal length, jumping over straight runs; \
             8-connected without corner cutting whatever the corners setting",
        ),
        PlannerKind::Theta => (
            "Theta*",
            "Lazy Theta*: any-angle paths of straight segments between cell centres, \
             never longer than the no-cut 8-connected optimum",
        ),
        PlannerKind::Hybrid => (
            "Hybrid",
            "Hybrid TOM->A*: a short TOM run marks a corridor (drawn light green), A* searches it, \
             widening it and finally the whole map when it holds no path; complete, not always optimal; \
             A*'s corner rule",
        ),
        PlannerKind::Tom => (
            "TopOpt",
            "The Topology Optimization Method: a heat-conduction layout whose material forms the path",
        ),
    }
}

/// A planner's checkbox: ticks `kind` in the settings' planner set.
fn planner(ui: &mut egui::Ui, settings: &mut Settings, kind: PlannerKind, label: &str, tip: &str) {
    let mut on = settings.selected(kind);
    if ui.checkbox(&mut on, label).on_hover_text(tip).changed() {
        settings.select(kind, on);
    }
}

/// A*'s heuristics and corner rule, under its checkbox.
fn astar_options(ui: &mut egui::Ui, settings: &mut Settings) {
    ui.add_enabled_ui(settings.selected(PlannerKind::AStar), |ui| {
        ui.indent("heuristics", |ui| {
            let tips = [
                "No heuristic: Dijkstra's algorithm, optimal",
                "Euclidean distance: admissible, optimal",
                "Manhattan distance: not admissible with diagonal moves, may be longer",
                "Octile distance: the exact free-space distance, optimal",
            ];
            for (i, h) in Heuristic::ALL.iter().enumerate() {
                ui.checkbox(&mut settings.heuristics[i], h.label())
                    .on_hover_text(tips[i]);
            }
            ui.horizontal(|ui| {
                ui.label("corners:");
                ui.selectable_value(&mut settings.corners, Corners::Cut, "cut")
                    .on_hover_text(
                        "Diagonal steps may pass an obstacle's corner (the study's rule)",
                    );
                ui.selectable_value(&mut settings.corners, Corners::NoCut, "no-cut")
                    .on_hover_text("No diagonal step past an obstacle's corner (MovingAI's rule)");
            });
        });
    });
}

/// TOM's mass mode and parameters, under its checkbox.
fn tom_options(ui: &mut egui::Ui, settings: &mut Settings) {
    ui.add_enabled_ui(settings.selected(PlannerKind::Tom), |ui| {
        ui.indent("tom", |ui| {
            let t = &mut settings.tom;
            ui.horizontal(|ui| {
                ui.label("mass:");
                ui.selectable_value(&mut t.mass, MassMode::Auto, "auto").on_hover_text(
                    "Mmin from the geodesic start-goal distance, raised and restarted until the field connects",
                );
                ui.selectable_value(&mut t.mass, MassMode::Seed, "seed")
                    .on_hover_text("The study's algorithm and Mmin, as it ran (may not connect)");
                ui.selectable_value(&mut t.mass, MassMode::Euclidean, "euclid")
                    .on_hover_text("Mmin from the straight-line start-goal distance");
            });
            let mut manual = t.mmin.is_some();
            ui.checkbox(&mut manual, "set Mmin")
                .on_hover_text("Fix the least material fraction instead of the mode's choice");
            if manual {
                let mut v = t.mmin.unwrap_or(0.03);
                ui.add(
                    egui::DragValue::new(&mut v)
                        .speed(0.0005)
                        .range(0.0001..=1.0)
                        .prefix("Mmin "),
                )
                .on_hover_text("Least mean density (material share of the map), 0..1");
                t.mmin = Some(v);
            } else {
                t.mmin = None;
            }
            ui.add(egui::Slider::new(&mut t.nc, 1..=40).text("nc"))
                .on_hover_text("Continuation steps: iterations between raises of the SIMP penalty");
            ui.add(egui::Slider::new(&mut t.rmin, 1.0..=3.0).text("rmin"))
                .on_hover_text("Filter radius in cells: smooths the sensitivities");
        });
    });
}

/// The robot: clearance (hard) and inflation (soft), the map's own settings
/// (kept by Save; each change is one undo step).
fn robot(ui: &mut egui::Ui, map: &Map, actions: &mut Vec<Action>) {
    let t = map.terrain();
    let mut clearance = t.clearance;
    let mut inflate = t.inflation.is_some();
    let mut inf = t.inflation.unwrap_or(Inflation {
        radius: (t.clearance + 4.0).ceil(),
        scale: 0.8,
    });
    ui.horizontal(|ui| {
        let l = ui.label("Clearance");
        ui.add(
            egui::DragValue::new(&mut clearance)
                .speed(0.05)
                .range(0.0..=50.0)
                .suffix(" cells"),
        )
        .labelled_by(l.id)
        .on_hover_text(
            "The robot's radius: free cells whose centre is within it of an obstacle cell's \
             centre are blocked (drawn grey-blue); a start, goal or stop there has no path",
        );
    });
    ui.checkbox(&mut inflate, "Inflation").on_hover_text(
        "Soft costs near obstacles, as Nav2's inflation layer: a cell at distance d <= radius \
         costs 4 exp(-scale (d - clearance)) more",
    );
    ui.add_enabled_ui(inflate, |ui| {
        ui.horizontal(|ui| {
            let l = ui.label("radius");
            ui.add(
                egui::DragValue::new(&mut inf.radius)
                    .speed(0.1)
                    .range(0.0..=100.0),
            )
            .labelled_by(l.id);
            let l = ui.label("scale");
            ui.add(
                egui::DragValue::new(&mut inf.scale)
                    .speed(0.05)
                    .range(0.0..=20.0),
            )
            .labelled_by(l.id);
        });
    });
    let inflation = inflate.then_some(inf);
    if clearance != t.clearance || inflation != t.inflation {
        actions.push(Action::SetRobot {
            clearance,
            inflation,
        });
    }
}

/// Swatches for every colour on the canvas.
fn legend(ui: &mut egui::Ui) {
    ui.label("Colours");
    let swatch = |ui: &mut egui::Ui, c: Color32, text: &str| {
        ui.horizontal(|ui| {
            let (r, _) = ui.allocate_exact_size(egui::vec2(14.0, 14.0), egui::Sense::hover());
            ui.painter().rect_filled(r, 2.0, c);
            ui.label(text);
        });
    };
    egui::Grid::new("legend").num_columns(2).show(ui, |ui| {
        swatch(ui, cell_colour(Cell::Obstacle), "obstacle");
        swatch(ui, cell_colour(Cell::Start), "start");
        ui.end_row();
        swatch(ui, cell_colour(Cell::Goal), "goal");
        swatch(ui, cell_colour(Cell::Stopover), "stopover");
        ui.end_row();
        swatch(ui, OPEN_COLOUR, "A* open set");
        swatch(ui, CLOSED_COLOUR, "A* closed set");
        ui.end_row();
        swatch(ui, SCANNED_COLOUR, "JPS scanned");
        swatch(ui, PATH_COLOUR, "path");
        ui.end_row();
        swatch(ui, density_colour(255), "TOM density 1");
        swatch(ui, CORRIDOR_COLOUR, "hybrid corridor");
        ui.end_row();
        swatch(ui, terrain_colour(3.0), "terrain cost 3");
        swatch(ui, terrain_colour(20.0), "terrain cost 20+");
        ui.end_row();
        swatch(ui, CLEARED_COLOUR, "cleared (clearance)");
        ui.end_row();
    });
}
