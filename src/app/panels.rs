//! The panels of the editor window, one small `fn ..._ui` each.

use super::canvas::{self, Overlay};
use super::editor::Brush;
use super::{Dialog, EXAMPLES, Pending, TomstarApp};
use egui::{Color32, Rect, Sense, Vec2};
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoints};
use std::path::PathBuf;
use tomstar::compare::{TableFormat, format_table};
use tomstar::map::{Cell, Map};
use tomstar::planner::grid::Corners;
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::tom::MassMode;

impl TomstarApp {
    pub(super) fn menu_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New...").clicked() {
                    self.dialog = Dialog::NewMap {
                        rows: self.editor.map.rows(),
                        cols: self.editor.map.cols(),
                    };
                }
                if ui.button("Open... (Ctrl+O)").clicked() {
                    self.open_dialog(1);
                }
                if ui.button("Open with mesh refinement...").clicked() {
                    self.dialog = Dialog::Refine { factor: 2 };
                }
                if ui.button("Save (Ctrl+S)").clicked() {
                    self.save();
                }
                if ui.button("Save As...").clicked() {
                    self.save_dialog();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.editor.can_undo(), egui::Button::new("Undo (Ctrl+Z)"))
                    .clicked()
                {
                    self.edit_undo();
                }
                if ui
                    .add_enabled(
                        self.editor.can_redo(),
                        egui::Button::new("Redo (Ctrl+Shift+Z)"),
                    )
                    .clicked()
                {
                    self.edit_redo();
                }
            });
            ui.menu_button("Examples", |ui| {
                for (name, text) in EXAMPLES {
                    if ui.button(name).clicked()
                        && let Ok(m) = tomstar::io::study::parse(text.as_bytes())
                    {
                        self.settings.stopover = !m.find(Cell::Stopover).is_empty();
                        self.guarded(Pending::Replace(m));
                    }
                }
                ui.separator();
                if ui.button("Random obstacles...").clicked() {
                    self.dialog = Dialog::Random {
                        rows: 60,
                        cols: 60,
                        density: 0.25,
                        seed: 1,
                    };
                }
                if ui.button("Maze...").clicked() {
                    self.dialog = Dialog::Maze {
                        rows: 41,
                        cols: 41,
                        seed: 1,
                    };
                }
            });
            ui.separator();
            ui.label("Path:");
            ui.add(
                egui::TextEdit::singleline(&mut self.path_field)
                    .desired_width(260.0)
                    .hint_text("type a file path"),
            );
            if ui.button("Open").clicked() && !self.path_field.trim().is_empty() {
                let p = PathBuf::from(self.path_field.trim());
                self.guarded(Pending::Load(p, 1));
            }
            if ui.button("Save here").clicked() && !self.path_field.trim().is_empty() {
                let p = PathBuf::from(self.path_field.trim());
                self.save_to(p);
            }
        });
    }

    pub(super) fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Map");
        ui.horizontal_wrapped(|ui| {
            if ui.button("Reset").clicked() {
                let (r, c) = (self.editor.map.rows(), self.editor.map.cols());
                self.editor
                    .replace(Map::reset(r, c), self.editor.path.clone(), true);
                self.mark_stale();
            }
            if ui.button("New").clicked() {
                self.dialog = Dialog::NewMap {
                    rows: self.editor.map.rows(),
                    cols: self.editor.map.cols(),
                };
            }
            if ui.button("Load").clicked() {
                self.open_dialog(1);
            }
            if ui.button("Load Mesh").clicked() {
                self.dialog = Dialog::Refine { factor: 2 };
            }
            if ui.button("Save").clicked() {
                self.save();
            }
        });
        ui.separator();
        ui.label("Brush (left paints, right erases)");
        ui.horizontal_wrapped(|ui| {
            let mut brushes = vec![Brush::Obstacle, Brush::Free, Brush::Start, Brush::Goal];
            if self.settings.stopover {
                brushes.push(Brush::Stop);
            }
            for b in brushes {
                ui.selectable_value(&mut self.settings.brush, b, b.label());
            }
        });
        if !self.settings.stopover && self.settings.brush == Brush::Stop {
            self.settings.brush = Brush::Obstacle;
        }
        ui.add(egui::Slider::new(&mut self.settings.brush_size, 1..=15).text("brush size"));
        ui.checkbox(&mut self.settings.stopover, "Stop Over");
        ui.separator();
        ui.heading("Planners");
        ui.checkbox(&mut self.settings.astar, "A*");
        if self.settings.astar {
            ui.indent("heuristics", |ui| {
                for (i, h) in Heuristic::ALL.iter().enumerate() {
                    ui.checkbox(&mut self.settings.heuristics[i], h.label());
                }
                ui.horizontal(|ui| {
                    ui.label("corners:");
                    ui.selectable_value(&mut self.settings.corners, Corners::Cut, "cut");
                    ui.selectable_value(&mut self.settings.corners, Corners::NoCut, "no-cut");
                });
            });
        }
        ui.checkbox(&mut self.settings.topopt, "TopOpt");
        if self.settings.topopt {
            ui.indent("tom", |ui| {
                let t = &mut self.settings.tom;
                ui.horizontal(|ui| {
                    ui.label("mass:");
                    ui.selectable_value(&mut t.mass, MassMode::Auto, "auto");
                    ui.selectable_value(&mut t.mass, MassMode::Seed, "seed");
                    ui.selectable_value(&mut t.mass, MassMode::Euclidean, "euclid");
                });
                let mut manual = t.mmin.is_some();
                ui.checkbox(&mut manual, "set Mmin");
                if manual {
                    let mut v = t.mmin.unwrap_or(0.03);
                    ui.add(
                        egui::DragValue::new(&mut v)
                            .speed(0.0005)
                            .range(0.0001..=1.0)
                            .prefix("Mmin "),
                    );
                    t.mmin = Some(v);
                } else {
                    t.mmin = None;
                }
                ui.add(egui::Slider::new(&mut t.nc, 1..=40).text("nc"));
                ui.add(egui::Slider::new(&mut t.rmin, 1.0..=3.0).text("rmin"));
            });
        }
        ui.separator();
        ui.add(egui::Slider::new(&mut self.settings.iterations, 1..=50).text("Iterations"));
        ui.checkbox(&mut self.settings.quick, "Quick");
        ui.checkbox(&mut self.settings.subplot, "Subplot");
        ui.add(egui::Slider::new(&mut self.settings.speed, 1.0..=60.0).text("snapshots/s"));
        ui.separator();
        let ctx = ui.ctx().clone();
        ui.horizontal(|ui| {
            if ui
                .add_enabled(!self.running(), egui::Button::new("Go"))
                .clicked()
            {
                self.go(&ctx);
            }
            if ui
                .add_enabled(self.running(), egui::Button::new("Cancel"))
                .clicked()
            {
                self.cancel();
            }
        });
        if let Some(run) = &self.run {
            let paused = run.control.is_paused();
            ui.horizontal(|ui| {
                if ui.button(if paused { "Resume" } else { "Pause" }).clicked() {
                    run.control.set_paused(!paused);
                }
                if ui.add_enabled(paused, egui::Button::new("Step")).clicked() {
                    run.control.step();
                }
            });
        }
    }

    pub(super) fn status_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label(&self.status);
            ui.separator();
            if let Some(m) = &self.message {
                let colour = if m.contains(':')
                    && !m.starts_with("loaded")
                    && !m.starts_with("saved")
                    && !m.starts_with("done")
                {
                    Color32::from_rgb(200, 60, 40)
                } else {
                    ui.visuals().text_color()
                };
                ui.colored_label(colour, m);
            }
            if !self.frame_times.is_empty() {
                let worst = self.frame_times.iter().copied().fold(0.0, f32::max);
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    ui.label(format!(
                        "{}x{}  worst frame {:.0} ms",
                        self.editor.map.rows(),
                        self.editor.map.cols(),
                        worst * 1e3
                    ));
                });
            }
        });
    }

    pub(super) fn results_ui(&mut self, ui: &mut egui::Ui) {
        let rows: Vec<tomstar::compare::Row> =
            self.jobs.iter().filter_map(|j| j.row.clone()).collect();
        ui.horizontal(|ui| {
            ui.strong("Results");
            if ui
                .add_enabled(!rows.is_empty(), egui::Button::new("Copy CSV"))
                .clicked()
            {
                ui.ctx().copy_text(format_table(&rows, TableFormat::Csv));
            }
            if ui
                .add_enabled(!rows.is_empty(), egui::Button::new("Copy Markdown"))
                .clicked()
            {
                ui.ctx()
                    .copy_text(format_table(&rows, TableFormat::Markdown));
            }
        });
        ui.horizontal_top(|row| {
            let table_width = (row.available_width() * 0.62).max(560.0);
            row.allocate_ui(egui::vec2(table_width, row.available_height()), |ui| {
                egui::Grid::new("results").striped(true).show(ui, |ui| {
                    // The core's one definition of the results table.
                    let columns = &tomstar::compare::COLUMNS;
                    for h in tomstar::table::headers(columns) {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for j in &self.jobs {
                        match (&j.row, &j.error) {
                            (Some(r), _) => {
                                for (k, cell) in tomstar::table::text_cells(columns, r)
                                    .into_iter()
                                    .enumerate()
                                {
                                    let label = ui.label(cell);
                                    if k == 1 {
                                        label.on_hover_text(
                                            r.result.message.clone().unwrap_or_default(),
                                        );
                                    }
                                }
                            }
                            (None, Some(e)) => {
                                ui.label(j.spec.label());
                                ui.colored_label(Color32::from_rgb(200, 60, 40), e);
                            }
                            _ => {
                                ui.label(j.spec.label());
                                ui.label("running");
                            }
                        }
                        if j.stale {
                            ui.label("(stale)");
                        }
                        ui.end_row();
                    }
                });
            });
            let ui = row;
            let tom_jobs: Vec<&super::Job> =
                self.jobs.iter().filter(|j| !j.history.is_empty()).collect();
            ui.horizontal(|ui| {
                let h = ui.available_height().max(80.0);
                let w = ui.available_width() / 2.0 - 4.0;
                if !tom_jobs.is_empty() {
                    Plot::new("tom_convergence")
                        .legend(Legend::default())
                        .width(w)
                        .height(h)
                        .show(ui, |p| {
                            for j in &tom_jobs {
                                let max_obj = j
                                    .history
                                    .iter()
                                    .map(|h| h.1)
                                    .fold(0.0, f64::max)
                                    .max(1e-300);
                                let obj: PlotPoints =
                                    j.history.iter().map(|h| [h.0, h.1 / max_obj]).collect();
                                let vol: PlotPoints =
                                    j.history.iter().map(|h| [h.0, h.2]).collect();
                                p.line(Line::new("objective (scaled)", obj));
                                p.line(Line::new("volume", vol));
                            }
                        });
                }
                if !rows.is_empty() {
                    let bars: Vec<Bar> = rows
                        .iter()
                        .enumerate()
                        .map(|(i, r)| Bar::new(i as f64, r.mean_ms()).name(&r.method))
                        .collect();
                    Plot::new("times")
                        .legend(Legend::default())
                        .width(w)
                        .height(h)
                        .show(ui, |p| {
                            p.bar_chart(BarChart::new("mean time [ms]", bars));
                        });
                }
            });
        });
    }

    pub(super) fn canvas_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let map_changed = self.editor.generation != self.map_generation;
        if map_changed {
            self.map_texture
                .rebuild(&ctx, "map", &self.editor.map, &Overlay::default());
            self.map_generation = self.editor.generation;
            self.editor.changed.clear();
            for j in &mut self.jobs {
                j.overlay_dirty = true;
            }
        } else if !self.editor.changed.is_empty() {
            let cells = std::mem::take(&mut self.editor.changed);
            if !self
                .map_texture
                .update_cells(&self.editor.map, &Overlay::default(), &cells)
            {
                self.map_texture
                    .rebuild(&ctx, "map", &self.editor.map, &Overlay::default());
            }
            // Result panels show the edited map too: the same cells, their overlay.
            for j in &mut self.jobs {
                if !j.overlay_dirty && !j.texture.update_cells(&self.editor.map, &j.overlay, &cells)
                {
                    j.overlay_dirty = true;
                }
            }
        }
        for (i, j) in self.jobs.iter_mut().enumerate() {
            if j.overlay_dirty {
                j.texture
                    .rebuild(&ctx, &format!("job{i}"), &self.editor.map, &j.overlay);
                j.overlay_dirty = false;
            }
        }
        // Which panels: the map alone, one result, or all side by side.
        let panels: Vec<Option<usize>> = if self.jobs.is_empty() {
            vec![None]
        } else if self.settings.subplot {
            (0..self.jobs.len()).map(Some).collect()
        } else {
            ui.horizontal(|ui| {
                ui.label("show:");
                for (i, j) in self.jobs.iter().enumerate() {
                    ui.selectable_value(&mut self.selected, i, j.spec.label());
                }
            });
            vec![Some(self.selected.min(self.jobs.len() - 1))]
        };
        let area = ui.available_rect_before_wrap();
        let n = panels.len();
        let cols = if n <= 1 {
            1
        } else {
            n.div_ceil(2).max(2).min(n)
        };
        let grid_rows = n.div_ceil(cols);
        let cell = Vec2::new(area.width() / cols as f32, area.height() / grid_rows as f32);
        let response = ui.allocate_rect(area, Sense::click_and_drag());
        let (rows_m, cols_m) = (self.editor.map.rows(), self.editor.map.cols());
        let painter = ui.painter_at(area);
        // Each panel's rectangle, its map's rectangle and its title height, once:
        // drawn here, and painted on below where the user sees it.
        let rects: Vec<(Rect, Rect, f32)> = panels
            .iter()
            .enumerate()
            .map(|(k, panel)| {
                let (gr, gc) = (k / cols, k % cols);
                let title_h = if panel.is_some() { 18.0 } else { 0.0 };
                let prect = Rect::from_min_size(
                    area.min + Vec2::new(gc as f32 * cell.x, gr as f32 * cell.y + title_h),
                    cell - Vec2::new(4.0, title_h + 4.0),
                );
                (
                    prect,
                    canvas::map_rect(prect, rows_m, cols_m, &self.view),
                    title_h,
                )
            })
            .collect();
        let mut hovered = None;
        for (k, (panel, &(prect, mrect, title_h))) in panels.iter().zip(&rects).enumerate() {
            let tex = match panel {
                Some(i) => self.jobs[*i].texture.id(),
                None => self.map_texture.id(),
            };
            if k == 0 {
                self.last_map_rect = Some(mrect);
            }
            let clip = painter.with_clip_rect(prect);
            if let Some(id) = tex {
                clip.image(
                    id,
                    mrect,
                    Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                    Color32::WHITE,
                );
            }
            if let Some(i) = panel {
                let j = &self.jobs[*i];
                let state = match (&j.row, &j.error) {
                    (Some(r), _) if r.result.found => {
                        format!("length {:.2}", r.result.length.unwrap_or(0.0))
                    }
                    (Some(r), _) => format!(
                        "INCOMPLETE: {}",
                        r.result.message.clone().unwrap_or_default()
                    ),
                    (None, Some(e)) => e.clone(),
                    _ => "running...".into(),
                };
                let stale = if j.stale { " (stale: map edited)" } else { "" };
                painter.text(
                    prect.min - Vec2::new(0.0, title_h),
                    egui::Align2::LEFT_TOP,
                    format!("{}: {state}{stale}", j.spec.label()),
                    egui::FontId::proportional(13.0),
                    ui.visuals().text_color(),
                );
            }
            if let Some(p) = response.hover_pos()
                && prect.contains(p)
            {
                hovered = canvas::cell_at(mrect, rows_m, cols_m, p).map(|c| (c, mrect, prect));
            }
        }
        // Zoom with the wheel (about the pointer), pan with the middle button.
        if let Some((_, mrect, prect)) = hovered {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                let z0 = canvas::effective_zoom(prect, rows_m, cols_m, &self.view);
                let z1 = (z0 * (1.0 + scroll * 0.002)).clamp(0.05, 200.0);
                if let Some(p) = response.hover_pos() {
                    let cell_under = (p - mrect.min) / z0;
                    self.view.offset = self.view.offset + cell_under - cell_under * z0 / z1;
                }
                self.view.zoom = z1;
            }
        }
        if response.dragged_by(egui::PointerButton::Middle) {
            let z = if self.view.zoom > 0.0 {
                self.view.zoom
            } else {
                canvas::effective_zoom(area, rows_m, cols_m, &self.view)
            };
            if self.view.zoom == 0.0 {
                self.view.zoom = z;
            }
            self.view.offset -= response.drag_delta() / z;
        }
        if response.double_clicked_by(egui::PointerButton::Middle) {
            self.view = super::View::default();
        }
        // Painting: left with the brush, right erases to free.
        let primary = response.dragged_by(egui::PointerButton::Primary)
            || response.clicked_by(egui::PointerButton::Primary)
            || (response.is_pointer_button_down_on() && ui.input(|i| i.pointer.primary_down()));
        let secondary = response.dragged_by(egui::PointerButton::Secondary)
            || response.clicked_by(egui::PointerButton::Secondary)
            || (response.is_pointer_button_down_on() && ui.input(|i| i.pointer.secondary_down()));
        let pointer = response.interact_pointer_pos().or(response.hover_pos());
        if primary || secondary {
            if let Some(p) = pointer {
                let target = rects.iter().find_map(|&(prect, mrect, _)| {
                    prect
                        .contains(p)
                        .then(|| canvas::cell_at(mrect, rows_m, cols_m, p))
                        .flatten()
                });
                if let Some(at) = target {
                    if !self.painting {
                        self.editor.begin_stroke();
                        self.painting = true;
                    }
                    let cell_kind = if secondary {
                        Cell::Free
                    } else {
                        self.settings.brush.cell()
                    };
                    let size = self.settings.brush_size;
                    if self.editor.paint(at, size, cell_kind) {
                        self.mark_stale();
                    }
                }
            }
        } else if self.painting {
            self.editor.end_stroke();
            self.painting = false;
        }
        self.status = match hovered {
            Some(((r, c), _, _)) => {
                let v = self.editor.map.get((r, c)).map_or(0, |c| c.value());
                format!("cell ({r}, {c}) = {v}")
            }
            None => String::new(),
        };
    }

    pub(super) fn dialog_ui(&mut self, ctx: &egui::Context) {
        let mut close = false;
        let mut action: Option<Pending> = None;
        let mut open_refined: Option<usize> = None;
        match &mut self.dialog {
            Dialog::None => {}
            Dialog::NewMap { rows, cols } => {
                egui::Window::new("New map")
                    .collapsible(false)
                    .show(ctx, |ui| {
                        ui.add(egui::DragValue::new(rows).range(1..=4096).prefix("rows "));
                        ui.add(egui::DragValue::new(cols).range(1..=4096).prefix("cols "));
                        ui.horizontal(|ui| {
                            if ui.button("Create").clicked() {
                                action = Some(Pending::Replace(Map::reset(*rows, *cols)));
                                close = true;
                            }
                            if ui.button("Close").clicked() {
                                close = true;
                            }
                        });
                    });
            }
            Dialog::Refine { factor } => {
                egui::Window::new("Load with mesh refinement")
                    .collapsible(false)
                    .show(ctx, |ui| {
                        ui.label("Enter mesh refinement factor");
                        ui.add(egui::DragValue::new(factor).range(1..=64));
                        ui.horizontal(|ui| {
                            if ui.button("Choose file...").clicked() {
                                open_refined = Some(*factor);
                                close = true;
                            }
                            if ui.button("Refine current map").clicked() {
                                if let Ok(m) = self.editor.map.refine(*factor) {
                                    action = Some(Pending::Replace(m));
                                }
                                close = true;
                            }
                            if ui.button("Close").clicked() {
                                close = true;
                            }
                        });
                    });
            }
            Dialog::Random {
                rows,
                cols,
                density,
                seed,
            } => {
                egui::Window::new("Random obstacles")
                    .collapsible(false)
                    .show(ctx, |ui| {
                        ui.add(egui::DragValue::new(rows).range(2..=4096).prefix("rows "));
                        ui.add(egui::DragValue::new(cols).range(2..=4096).prefix("cols "));
                        ui.add(egui::Slider::new(density, 0.0..=0.6).text("density"));
                        ui.add(egui::DragValue::new(seed).prefix("seed "));
                        ui.horizontal(|ui| {
                            if ui.button("Create").clicked() {
                                action = Some(Pending::Replace(Map::random(
                                    *rows, *cols, *density, *seed,
                                )));
                                close = true;
                            }
                            if ui.button("Close").clicked() {
                                close = true;
                            }
                        });
                    });
            }
            Dialog::Maze { rows, cols, seed } => {
                egui::Window::new("Maze")
                    .collapsible(false)
                    .show(ctx, |ui| {
                        ui.add(egui::DragValue::new(rows).range(3..=4095).prefix("rows "));
                        ui.add(egui::DragValue::new(cols).range(3..=4095).prefix("cols "));
                        ui.add(egui::DragValue::new(seed).prefix("seed "));
                        ui.horizontal(|ui| {
                            if ui.button("Create").clicked() {
                                action = Some(Pending::Replace(Map::maze(*rows, *cols, *seed)));
                                close = true;
                            }
                            if ui.button("Close").clicked() {
                                close = true;
                            }
                        });
                    });
            }
            Dialog::Discard(pending) => {
                let pending = pending.clone();
                egui::Window::new("Unsaved changes")
                    .collapsible(false)
                    .show(ctx, |ui| {
                        ui.label("The map has unsaved changes. Discard them?");
                        ui.horizontal(|ui| {
                            if ui.button("Discard").clicked() {
                                self.editor.dirty = false;
                                action = Some(pending.clone());
                                close = true;
                            }
                            if ui.button("Keep editing").clicked() {
                                close = true;
                            }
                        });
                    });
            }
        }
        if close {
            self.dialog = Dialog::None;
        }
        if let Some(a) = action {
            self.guarded(a);
        }
        if let Some(f) = open_refined {
            self.open_dialog(f);
        }
    }
}
