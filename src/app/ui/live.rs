//! The Live / Drive row (mode, robot speed, sensor radius, what the last
//! repair cost) and the overlay the canvas draws: the live path, the robot and
//! its sensor window.

use super::view::View;
use crate::app::live::{Live, LiveMode};
use egui::{Color32, Rect, Stroke};
use tomstar::map::Pos;
use tomstar::palette;

const LIVE_PATH_COLOUR: Color32 = Color32::from_rgb(
    palette::LIVE_PATH[0],
    palette::LIVE_PATH[1],
    palette::LIVE_PATH[2],
);
const ROBOT_COLOUR: Color32 =
    Color32::from_rgb(palette::ROBOT[0], palette::ROBOT[1], palette::ROBOT[2]);

/// What the canvas draws for the live planner.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// The repaired path.
    pub path: Vec<Pos>,
    /// The robot's cell and its sensor radius (Drive).
    pub robot: Option<(Pos, usize)>,
}

impl Overlay {
    /// The overlay of a live planner (`None` when it is off).
    pub fn of(live: &Live) -> Option<Overlay> {
        (live.mode != LiveMode::Off).then(|| Overlay {
            path: live.path.clone(),
            robot: live.robot.map(|r| (r, live.sensor)),
        })
    }
}

/// The row: Off / Live / Drive, the robot's speed and sensor, the status.
/// Returns the mode chosen (the app switches it, with the corner rule).
pub fn ui(ui: &mut egui::Ui, live: &mut Live) -> Option<LiveMode> {
    let mut chosen = None;
    ui.horizontal_wrapped(|ui| {
        ui.label("Re-plan:");
        for (mode, label, tip) in [
            (LiveMode::Off, "Off", "Paths come from Go only"),
            (
                LiveMode::Live,
                "Live",
                "D* Lite repairs the path as you paint (start to goal, stopovers ignored)",
            ),
            (
                LiveMode::Drive,
                "Drive",
                "A robot drives along the path; it sees painted cells only within its sensor radius and re-plans from its cell",
            ),
        ] {
            if ui
                .selectable_label(live.mode == mode, label)
                .on_hover_text(tip)
                .clicked()
                && live.mode != mode
            {
                chosen = Some(mode);
            }
        }
        if live.mode == LiveMode::Drive {
            ui.add(
                egui::Slider::new(&mut live.speed, 0.5..=60.0)
                    .logarithmic(true)
                    .text("cells/s"),
            )
            .on_hover_text("The robot's speed");
            ui.add(egui::Slider::new(&mut live.sensor, 1..=30).text("sensor"))
                .on_hover_text("How far the robot sees, in cells (a square window)");
        }
        if live.mode != LiveMode::Off {
            ui.label(&live.status);
        }
    });
    chosen
}

/// Draws the overlay on one panel.
pub fn draw(
    painter: &egui::Painter,
    view: &View,
    panel: Rect,
    rows: usize,
    cols: usize,
    overlay: &Overlay,
    zoom: f32,
) {
    if overlay.path.len() >= 2 {
        let points: Vec<_> = overlay
            .path
            .iter()
            .map(|&p| view.cell_center(panel, rows, cols, p))
            .collect();
        painter.line(
            points,
            Stroke::new((zoom * 0.3).clamp(2.0, 6.0), LIVE_PATH_COLOUR),
        );
    }
    if let Some(((r, c), sensor)) = overlay.robot {
        let centre = view.cell_center(panel, rows, cols, (r, c));
        let half = (sensor as f32 + 0.5) * zoom;
        painter.rect_stroke(
            Rect::from_center_size(centre, egui::Vec2::splat(2.0 * half)),
            0.0,
            Stroke::new(1.5, ROBOT_COLOUR),
            egui::StrokeKind::Middle,
        );
        painter.circle(
            centre,
            (zoom * 0.7).clamp(5.0, 16.0),
            ROBOT_COLOUR,
            Stroke::new(1.5, Color32::WHITE),
        );
    }
}
