//! The modal dialogs (nothing behind them reacts while one is open): new map,
//! load with mesh refinement, random obstacles, maze, unsaved changes, and
//! replacing another file.

use crate::app::action::Action;
use egui::Id;
use std::path::PathBuf;
use tomstar::map::Map;

pub use crate::app::action::Dialog;

/// The open dialog, if any.
#[derive(Default)]
pub struct Dialogs {
    open: Option<Dialog>,
    /// The text of each number field of the open dialog, as typed.
    typed: Vec<(&'static str, String)>,
}

/// A number field: a label and a text box that takes what is typed (a drag
/// value turned a double-click and "1000" into 100). The value follows the
/// text whenever it reads as a number in `range`; otherwise the field says
/// so and `false` is returned (the dialog's OK button waits).
fn number<T>(
    ui: &mut egui::Ui,
    typed: &mut Vec<(&'static str, String)>,
    label: &'static str,
    value: &mut T,
    range: std::ops::RangeInclusive<T>,
) -> bool
where
    T: std::str::FromStr + std::fmt::Display + PartialOrd + Copy,
{
    let k = match typed.iter().position(|(l, _)| *l == label) {
        Some(k) => k,
        None => {
            typed.push((label, value.to_string()));
            typed.len() - 1
        }
    };
    let text = &mut typed[k].1;
    let parsed = text.trim().parse::<T>().ok().filter(|v| range.contains(v));
    ui.horizontal(|ui| {
        let l = ui.label(label);
        ui.add(egui::TextEdit::singleline(text).desired_width(90.0))
            .labelled_by(l.id);
        if parsed.is_none() {
            ui.colored_label(
                egui::Color32::from_rgb(200, 60, 40),
                format!("a number from {} to {}", range.start(), range.end()),
            );
        }
    });
    match text.trim().parse::<T>().ok().filter(|v| range.contains(v)) {
        Some(v) => {
            *value = v;
            true
        }
        None => false,
    }
}

impl Dialogs {
    /// Opens a dialog (replacing any open one).
    pub fn open(&mut self, d: Dialog) {
        self.open = Some(d);
        self.typed.clear();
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
        let typed = &mut self.typed;
        let mut close = false;
        let response = egui::Modal::new(Id::unique("tomstar-dialog")).show(ctx, |ui| {
            ui.set_max_width(420.0);
            match dialog {
                Dialog::NewMap { rows, cols } => {
                    ui.heading("New map");
                    ui.label("An empty map, start top-left, goal bottom-right.");
                    let ok = number(ui, typed, "rows", rows, 2..=4096)
                        & number(ui, typed, "cols", cols, 2..=4096);
                    buttons(ui, &mut close, ok, "Create", "Cancel", || {
                        actions.push(replace(Map::reset(*rows, *cols)));
                    });
                }
                Dialog::Refine { factor, path } => {
                    ui.heading("Load with mesh refinement");
                    ui.label("Each cell becomes factor x factor cells (the study's Load Mesh).");
                    let ok = number(ui, typed, "factor", factor, 1..=64);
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
                            .add_enabled(
                                ok && !path.trim().is_empty(),
                                egui::Button::new("Load file"),
                            )
                            .clicked()
                        {
                            actions.push(Action::Open {
                                path: PathBuf::from(path.trim()),
                                factor: f,
                            });
                            close = true;
                        }
                        if ui
                            .add_enabled(ok, egui::Button::new("Choose file..."))
                            .clicked()
                        {
                            actions.push(Action::OpenDialog { factor: f });
                            close = true;
                        }
                        if ui
                            .add_enabled(ok, egui::Button::new("Refine current map"))
                            .clicked()
                        {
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
                    let ok = number(ui, typed, "rows", rows, 2..=4096)
                        & number(ui, typed, "cols", cols, 2..=4096);
                    ui.add(egui::Slider::new(density, 0.0..=0.6).text("density"));
                    let ok = ok & number(ui, typed, "seed", seed, 0..=u64::MAX);
                    buttons(ui, &mut close, ok, "Create", "Cancel", || {
                        actions.push(replace(Map::random(*rows, *cols, *density, *seed)));
                    });
                }
                Dialog::Maze { rows, cols, seed } => {
                    ui.heading("Maze");
                    let ok = number(ui, typed, "rows", rows, 3..=4095)
                        & number(ui, typed, "cols", cols, 3..=4095)
                        & number(ui, typed, "seed", seed, 0..=u64::MAX);
                    buttons(ui, &mut close, ok, "Create", "Cancel", || {
                        actions.push(replace(Map::maze(*rows, *cols, *seed)));
                    });
                }
                Dialog::Unsaved { pending, titled } => {
                    ui.heading("Unsaved changes");
                    ui.label(format!(
                        "The map has changes that are not saved. {} throws them away.",
                        pending.what_discards()
                    ));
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
                Dialog::Figure { path, scale } => {
                    ui.heading("Export figure");
                    ui.label(
                        "The canvas as shown (its panels, titles and a legend): SVG when the \
                         file ends in .svg, else PNG at the scale. An existing file is replaced.",
                    );
                    ui.horizontal(|ui| {
                        let l = ui.label("file");
                        ui.add(
                            egui::TextEdit::singleline(path)
                                .desired_width(300.0)
                                .hint_text("figure.svg or figure.png"),
                        )
                        .labelled_by(l.id);
                    });
                    let ok =
                        number(ui, typed, "PNG scale", scale, 1..=4) && !path.trim().is_empty();
                    let (p, k) = (PathBuf::from(path.trim()), *scale);
                    buttons(ui, &mut close, ok, "Export", "Cancel", || {
                        actions.push(Action::ExportFigure { path: p, scale: k });
                    });
                }
                Dialog::Overwrite(path) => {
                    ui.heading("Replace file?");
                    ui.label(format!(
                        "{} exists and is not this map's file. Replace it with this map?",
                        path.display()
                    ));
                    let p = path.clone();
                    buttons(ui, &mut close, true, "Replace", "Keep the file", || {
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

/// A button that acts (when `enabled`) and one that only closes.
fn buttons(
    ui: &mut egui::Ui,
    close: &mut bool,
    enabled: bool,
    ok: &str,
    cancel: &str,
    on_ok: impl FnOnce(),
) {
    ui.horizontal(|ui| {
        if ui.add_enabled(enabled, egui::Button::new(ok)).clicked() {
            on_ok();
            *close = true;
        }
        if ui.button(cancel).clicked() {
            *close = true;
        }
    });
}
