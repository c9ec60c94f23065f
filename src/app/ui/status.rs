//! The status bar: the cell under the pointer in words, the last message in
//! its level's colour, the map size and the frame build time.

use crate::app::session::{Level, Message};
use egui::Color32;
use tomstar::map::{Cell, Map, Pos};

/// A cell kind in words.
pub fn cell_name(c: Cell) -> &'static str {
    match c {
        Cell::Free => "free",
        Cell::Obstacle => "obstacle",
        Cell::Stopover => "stopover",
        Cell::Start => "start",
        Cell::Goal => "goal",
    }
}

/// Draws the status bar.
pub fn ui(
    ui: &mut egui::Ui,
    map: &Map,
    hovered: Option<Pos>,
    message: Option<&Message>,
    frame_ms: Option<(f32, f32)>,
) {
    ui.horizontal(|ui| {
        if let Some((r, c)) = hovered
            && let Some(cell) = map.get((r, c))
        {
            ui.label(format!("cell (row {r}, col {c}): {}", cell_name(cell)));
            ui.separator();
        }
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            let frame = frame_ms.map_or(String::new(), |(ms, slowest)| {
                format!("  frame {ms:.1} ms (slowest in 2 s: {slowest:.1})")
            });
            ui.label(format!("{} x {}{frame}", map.rows(), map.cols()))
                .on_hover_text(
                    "map size (rows x columns); time to build the last frame drawn, and the \
                     longest of the last two seconds",
                );
            ui.with_layout(egui::Layout::left_to_right(egui::Align::Center), |ui| {
                if let Some(m) = message {
                    let colour = match m.level {
                        Level::Info => ui.visuals().text_color(),
                        Level::Warning => Color32::from_rgb(190, 130, 0),
                        Level::Error => Color32::from_rgb(200, 60, 40),
                    };
                    // Long messages are cut with an ellipsis; hovering shows them whole.
                    ui.add(egui::Label::new(egui::RichText::new(&m.text).color(colour)).truncate());
                }
            });
        });
    });
}
