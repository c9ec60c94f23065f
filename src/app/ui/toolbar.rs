//! The toolbar under the menu: Go and Cancel, the replay's controls (play,
//! pause, step, the timeline, the paces) and zoom. It wraps onto more rows in
//! a narrow window, so the run controls stay visible at every size.

use crate::app::action::Action;
use crate::app::command::Command;
use crate::app::session::Session;
use crate::app::settings::Settings;

/// Draws the toolbar.
pub fn ui(
    ui: &mut egui::Ui,
    session: &Session,
    settings: &mut Settings,
    actions: &mut Vec<Action>,
) {
    ui.horizontal_wrapped(|ui| {
        let running = session.running();
        if ui
            .add_enabled(
                !running,
                egui::Button::new(egui::RichText::new(Command::Go.text()).strong()),
            )
            .on_hover_text(Command::Go.hover_text())
            .clicked()
        {
            actions.push(Command::Go.action());
        }
        if ui
            .add_enabled(running, egui::Button::new(Command::Cancel.text()))
            .on_hover_text(Command::Cancel.hover_text())
            .clicked()
        {
            actions.push(Command::Cancel.action());
        }
        ui.separator();
        let has_replay = session.jobs.iter().any(|j| j.record.len() > 0);
        ui.add_enabled_ui(has_replay, |ui| {
            if ui
                .button("|<")
                .on_hover_text("Replay from the start")
                .clicked()
            {
                actions.push(Action::Seek(0.0));
            }
            for n in [1000, 100, 10, 1] {
                if ui
                    .small_button(format!("-{n}"))
                    .on_hover_text(format!("Back {n} A* expansions"))
                    .clicked()
                {
                    actions.push(Action::Step {
                        expansions: -n,
                        iterations: 0,
                    });
                }
            }
            let label = if session.playback.playing {
                "Pause"
            } else {
                "Play"
            };
            // As wide as the wider label: Play turning into Pause must not
            // move the buttons after it under the pointer.
            let wide = egui::WidgetText::from("Pause")
                .into_galley(ui, None, f32::INFINITY, egui::TextStyle::Button)
                .size()
                .x
                + 2.0 * ui.spacing().button_padding.x;
            if ui
                .add(egui::Button::new(label).min_size(egui::vec2(wide, 0.0)))
                .clicked()
            {
                actions.push(Action::PlayPause);
            }
            for n in [1, 10, 100, 1000] {
                if ui
                    .small_button(format!("+{n}"))
                    .on_hover_text(format!("Forward {n} A* expansions"))
                    .clicked()
                {
                    actions.push(Action::Step {
                        expansions: n,
                        iterations: 0,
                    });
                }
            }
            if ui
                .small_button("-it")
                .on_hover_text("Back one TOM iteration")
                .clicked()
            {
                actions.push(Action::Step {
                    expansions: 0,
                    iterations: -1,
                });
            }
            if ui
                .small_button("+it")
                .on_hover_text("Forward one TOM iteration")
                .clicked()
            {
                actions.push(Action::Step {
                    expansions: 0,
                    iterations: 1,
                });
            }
            if ui.button(">|").on_hover_text("Show the results").clicked() {
                actions.push(Action::ToEnd);
            }
        });
        let mut t = session.time();
        let end = session.duration().max(1e-3);
        wrap_before_slider(ui);
        if ui
            .add_enabled(
                has_replay,
                egui::Slider::new(&mut t, 0.0..=end)
                    .show_value(false)
                    .text("timeline"),
            )
            .on_hover_text("Drag to scrub through the run")
            .changed()
        {
            actions.push(Action::Seek(t));
        }
        ui.separator();
        wrap_before_slider(ui);
        ui.add(
            egui::Slider::new(&mut settings.astar_pace, 10.0..=1e6)
                .logarithmic(true)
                .max_decimals(0)
                .text("exp/s"),
        )
        .on_hover_text("Replay pace of A*: expansions per second");
        wrap_before_slider(ui);
        ui.add(
            egui::Slider::new(&mut settings.tom_pace, 0.5..=200.0)
                .logarithmic(true)
                .max_decimals(1)
                .text("it/s"),
        )
        .on_hover_text("Replay pace of TOM: iterations per second");
        ui.separator();
        if ui
            .button("Fit")
            .on_hover_text("Show the whole map (middle double-click)")
            .clicked()
        {
            actions.push(Action::Fit);
        }
        if ui
            .small_button("+")
            .on_hover_text("Zoom in (wheel)")
            .clicked()
        {
            actions.push(Action::Zoom(1.25));
        }
        if ui
            .small_button("-")
            .on_hover_text("Zoom out (wheel)")
            .clicked()
        {
            actions.push(Action::Zoom(0.8));
        }
    });
}

/// A slider with its label and value is one horizontal group, which a
/// wrapping row does not break: start a new row where it would be cut off
/// (at 800 px the timeline lost its label, the paces went off screen).
fn wrap_before_slider(ui: &mut egui::Ui) {
    if ui.available_size_before_wrap().x < ui.spacing().slider_width + 110.0 {
        ui.end_row();
    }
}
