//! The menu bar: File, Edit, Map, Examples, and the typed-path field (for
//! desktops where no file dialog can open).

use crate::app::action::Action;
use crate::app::command::Command;
use crate::app::editor::Editor;
use crate::app::examples::EXAMPLES;
use crate::app::settings::Settings;
use crate::app::ui::dialogs::Dialog;
use std::path::PathBuf;
use tomstar::map::Map;

/// Draws the menu bar.
pub fn ui(
    ui: &mut egui::Ui,
    editor: &Editor,
    settings: &Settings,
    path_field: &mut String,
    actions: &mut Vec<Action>,
) {
    let (rows, cols) = (editor.map.rows(), editor.map.cols());
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            if ui.button("New...").clicked() {
                actions.push(Action::Show(Dialog::NewMap { rows, cols }));
            }
            if ui.button(Command::Open.menu_text()).clicked() {
                actions.push(Command::Open.action());
            }
            if ui.button("Open with mesh refinement...").clicked() {
                actions.push(Action::Show(refine_dialog(settings, path_field)));
            }
            if ui.button(Command::Save.menu_text()).clicked() {
                actions.push(Action::Save);
            }
            if ui.button("Save As...").clicked() {
                actions.push(Action::SaveAs);
            }
            if ui
                .button("Export figure...")
                .on_hover_text("The canvas as shown, with titles and a legend, as SVG or PNG")
                .clicked()
            {
                actions.push(Action::Show(Dialog::Figure {
                    path: "figure.svg".into(),
                    scale: 2,
                }));
            }
            ui.separator();
            if ui.button("Quit").clicked() {
                actions.push(Action::Close);
            }
        });
        ui.menu_button("Edit", |ui| {
            if ui
                .add_enabled(
                    editor.can_undo(),
                    egui::Button::new(Command::Undo.menu_text()),
                )
                .clicked()
            {
                actions.push(Action::Undo);
            }
            if ui
                .add_enabled(
                    editor.can_redo(),
                    egui::Button::new(Command::Redo.menu_text()),
                )
                .clicked()
            {
                actions.push(Action::Redo);
            }
        });
        ui.menu_button("Map", |ui| {
            if ui
                .button("Place start and goal far apart")
                .on_hover_text(
                    "Start and goal at the two ends of the longest free route of the largest \
                     free region (for ROS and other maps loaded without them)",
                )
                .clicked()
            {
                actions.push(Action::PlaceFarApart);
            }
            if ui.button("Refine current map...").clicked() {
                actions.push(Action::Show(refine_dialog(settings, path_field)));
            }
            if ui.button("Fit to window").clicked() {
                actions.push(Action::Fit);
            }
        });
        ui.menu_button("Examples", |ui| {
            for (name, text) in EXAMPLES {
                if ui.button(name).clicked()
                    && let Ok(map) = tomstar::io::study::parse(text.as_bytes())
                {
                    actions.push(Action::Replace {
                        map,
                        path: None,
                        saved: true,
                    });
                }
            }
            ui.separator();
            if ui.button("Random obstacles...").clicked() {
                actions.push(Action::Show(Dialog::Random {
                    rows: 60,
                    cols: 60,
                    density: 0.25,
                    seed: 1,
                }));
            }
            if ui.button("Maze...").clicked() {
                actions.push(Action::Show(Dialog::Maze {
                    rows: 41,
                    cols: 41,
                    seed: 1,
                }));
            }
            if ui.button("Empty 40x40 (Reset)").clicked() {
                actions.push(Action::Replace {
                    map: Map::reset(40, 40),
                    path: None,
                    saved: true,
                });
            }
        });
        ui.separator();
        ui.label("Path:");
        let field = ui
            .add(
                egui::TextEdit::singleline(path_field)
                    .desired_width(220.0)
                    .hint_text("type a file path"),
            )
            .on_hover_text(
                "Open or save a file by its path (where no file dialog can open); Enter opens it",
            );
        // Enter in the field opens the file typed, as its Open button does.
        let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let typed = path_field.trim();
        if ui
            .add_enabled(!typed.is_empty(), egui::Button::new("Open"))
            .clicked()
            || (entered && !typed.is_empty())
        {
            actions.push(Action::Open {
                path: PathBuf::from(typed),
                factor: 1,
            });
        }
        if ui
            .add_enabled(!typed.is_empty(), egui::Button::new("Save as"))
            .on_hover_text("Save the map to this path (asks before replacing another file)")
            .clicked()
        {
            actions.push(Action::SaveTo {
                path: PathBuf::from(typed),
                confirmed: false,
            });
        }
    });
}

/// The Load Mesh dialog with the remembered factor and the typed path.
pub fn refine_dialog(settings: &Settings, path_field: &str) -> Dialog {
    Dialog::Refine {
        factor: settings.refine_factor.max(1),
        path: path_field.trim().to_string(),
    }
}
