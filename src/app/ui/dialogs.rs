//! The modal dialogs (nothing behind them reacts while one is open): new map,
//! load with mesh refinement, random obstacles, maze, unsaved changes, and
//! replacing another file.

use crate::app::action::Action;
use egui::Id;
use std::path::PathBuf;
use tomstar::map::Map;

/// A dialog and the values typed into it.
#[derive(Debug, Clone)]
pub enum Dialog {
    /// New empty map of a size.
    NewMap {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// Load Mesh: a file (dialog or typed path) or the current map, refined.
    Refine {
        /// The refinement factor.
        factor: usize,
        /// A typed path.
        path: String,
    },
    /// A random obstacle map.
    Random {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Obstacle share, 0..0.6.
        density: f64,
        /// Generator seed.
        seed: u64,
    },
    /// A maze.
    Maze {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Generator seed.
        seed: u64,
    },
    /// The map has unsaved changes; this action would discard them.
    Unsaved {
        /// What waits.
        pending: Box<Action>,
        /// The document has a file to save to.
        titled: bool,
    },
    /// Saving would replace a file that is not the document's own.
    Overwrite(PathBuf),
}

/// The open dialog, if any.
#[derive(Default)]
pub struct Dialogs {
    open: Option<Dialog>,
}

impl Dialogs {
    /// Opens a dialog (replacing any open one).
    pub fn open(&mut self, d: Dialog) {
        self.open = Some(d);
    }

    /// Whether a dialog is open (shortcuts other than Esc wait).
    pub fn is_open(&self) -> bool {
        self.open.is_some()
    }

    /// Draws the open dialog; returns what its buttons asked for.
    pub fn ui(&mut self, ctx: &egui::Context) -> Vec<Action> {
        let mut actions = Vec::new();
        let Some(dialog) = &mut self.open else {
            return actions;
        };
        let mut close = false;
        let response = egui::Modal::new(Id::unique("tomstar-dialog")).show(ctx, |ui| {
            ui.set_max_width(420.0);
            match dialog {
                Dialog::NewMap { rows, cols } => {
                    ui.heading("New map");
                    ui.label("An empty map, start top-left, goal bottom-right.");
                    ui.add(egui::DragValue::new(rows).range(2..=4096).prefix("rows "));
                    ui.add(egui::DragValue::new(cols).range(2..=4096).prefix("cols "));
                    buttons(ui, &mut close, "Create", "Cancel", || {
                        actions.push(replace(Map::reset(*rows, *cols)));
                    });
                }
                Dialog::Refine { factor, path } => {
                    ui.heading("Load with mesh refinement");
                    ui.label("Each cell becomes factor x factor cells (the study's Load Mesh).");
                    ui.add(egui::DragValue::new(factor).range(1..=64).prefix("factor "));
                    ui.horizontal(|ui| {
                        ui.label("file:");
                        ui.add(
                            egui::TextEdit::singleline(path)
                                .desired_width(260.0)
                                .hint_text("a path, or choose a file"),
                        );
                    });
                    ui.horizontal_wrapped(|ui| {
                        let f = *factor;
                        if ui
                            .add_enabled(!path.trim().is_empty(), egui::Button::new("Load file"))
                            .clicked()
                        {
                            actions.push(Action::Open {
                                path: PathBuf::from(path.trim()),
                                factor: f,
                            });
                            close = true;
                        }
                        if ui.button("Choose file...").clicked() {
                            actions.push(Action::OpenDialog { factor: f });
                            close = true;
                        }
                        if ui.button("Refine current map").clicked() {
                            actions.push(Action::RefineCurrent(f));
                            close = true;
                        }
                        if ui.button("Cancel").clicked() {
                            close = true;
                        }
                    });
                }
                Dialog::Random {
                    rows,
                    cols,
                    density,
                    seed,
                } => {
                    ui.heading("Random obstacles");
                    ui.add(egui::DragValue::new(rows).range(2..=4096).prefix("rows "));
                    ui.add(egui::DragValue::new(cols).range(2..=4096).prefix("cols "));
                    ui.add(egui::Slider::new(density, 0.0..=0.6).text("density"));
                    ui.add(egui::DragValue::new(seed).prefix("seed "));
                    buttons(ui, &mut close, "Create", "Cancel", || {
                        actions.push(replace(Map::random(*rows, *cols, *density, *seed)));
                    });
                }
                Dialog::Maze { rows, cols, seed } => {
                    ui.heading("Maze");
                    ui.add(egui::DragValue::new(rows).range(3..=4095).prefix("rows "));
                    ui.add(egui::DragValue::new(cols).range(3..=4095).prefix("cols "));
                    ui.add(egui::DragValue::new(seed).prefix("seed "));
                    buttons(ui, &mut close, "Create", "Cancel", || {
                        actions.push(replace(Map::maze(*rows, *cols, *seed)));
                    });
                }
                Dialog::Unsaved { pending, titled } => {
                    ui.heading("Unsaved changes");
                    ui.label("The map has changes that are not saved.");
                    ui.horizontal(|ui| {
                        let save = if *titled { "Save" } else { "Save as..." };
                        if ui.button(save).clicked() {
                            actions.push(Action::SaveThen(pending.clone()));
                            close = true;
                        }
                        if ui.button("Discard").clicked() {
                            actions.push(Action::Discarding(pending.clone()));
                            close = true;
                        }
                        if ui.button("Keep editing").clicked() {
                            close = true;
                        }
                    });
                }
                Dialog::Overwrite(path) => {
                    ui.heading("Replace file?");
                    ui.label(format!(
                        "{} exists and is not this map's file. Replace it with this map?",
                        path.display()
                    ));
                    let p = path.clone();
                    buttons(ui, &mut close, "Replace", "Keep the file", || {
                        actions.push(Action::SaveTo {
                            path: p,
                            confirmed: true,
                        });
                    });
                }
            }
        });
        if close || response.should_close() {
            self.open = None;
        }
        actions
    }
}

/// An untitled map that needs no saving (a fresh one).
fn replace(map: Map) -> Action {
    Action::Replace {
        map,
        path: None,
        saved: true,
    }
}

/// A button that acts and one that only closes.
fn buttons(ui: &mut egui::Ui, close: &mut bool, ok: &str, cancel: &str, on_ok: impl FnOnce()) {
    ui.horizontal(|ui| {
        if ui.button(ok).clicked() {
            on_ok();
            *close = true;
        }
        if ui.button(cancel).clicked() {
            *close = true;
        }
    });
}
