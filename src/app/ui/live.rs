//! The Live / Drive row (mode, TOM on or off, robot speed, sensor radius,
//! what the last repair and TOM's last re-plan cost) and the overlay the
//! canvas draws: the ghost of the path a change blocked, D* Lite's and TOM's
//! paths (the detours), a small legend with their lengths, the robot and its
//! sensor window.

use super::view::View;
use crate::app::live::{Live, LiveMode};
use egui::{Color32, Rect, Stroke};
use tomstar::map::Pos;
use tomstar::palette;

const fn rgb([r, g, b]: palette::Rgb) -> Color32 {
    Color32::from_rgb(r, g, b)
}
const LIVE_PATH_COLOUR: Color32 = rgb(palette::LIVE_PATH);
const TOM_PATH_COLOUR: Color32 = rgb(palette::LIVE_TOM_PATH);
const GHOST_COLOUR: Color32 = rgb(palette::LIVE_GHOST);
const ROBOT_COLOUR: Color32 = rgb(palette::ROBOT);

/// One line of the legend: a path's colour and what it is.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendLine {
    /// The path's colour.
    pub colour: Color32,
    /// What it is, with its length.
    pub text: String,
}

/// What the canvas draws for the live planner.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// The path before the change that blocked it (empty: none).
    pub ghost: Vec<Pos>,
    /// D* Lite's path (the detour, when there is a ghost).
    pub path: Vec<Pos>,
    /// TOM's path on the map as it is now (empty while it re-plans).
    pub tom_path: Vec<Pos>,
    /// The robot's cell and its sensor radius (Drive).
    pub robot: Option<(Pos, usize)>,
    /// The legend, top left of each panel.
    pub legend: Vec<LegendLine>,
}

fn length(l: Option<f64>) -> String {
    l.map_or("no path".into(), |l| format!("{l:.3}"))
}

impl Overlay {
    /// The overlay of a live planner (`None` when it is off).
    pub fn of(live: &Live) -> Option<Overlay> {
        if live.config.mode == LiveMode::Off {
            return None;
        }
        let detour = !live.ghost.path.is_empty();
        let mut legend = Vec::new();
        if detour {
            legend.push(LegendLine {
                colour: GHOST_COLOUR,
                text: format!("before the change: {}", length(live.ghost.length)),
            });
        }
        let d_length = live.dstar.last.as_ref().and_then(|l| l.length);
        legend.push(LegendLine {
            colour: LIVE_PATH_COLOUR,
            text: format!(
                "D* Lite (= A*{}){}: {}",
                // TOM's path may cut corners: without that rule D* Lite's
                // optimum can be the longer one.
                if live.dstar.cuts_corners() {
                    ""
                } else {
                    ", no corner cutting"
                },
                if detour { " detour" } else { "" },
                length(d_length)
            ),
        });
        if live.config.tom {
            let text = if live.tom_running() && live.tom.path.is_empty() {
                "TOM: re-planning...".to_string()
            } else {
                let l = live.tom.last.as_ref().and_then(|t| t.length);
                let it = live
                    .tom
                    .last
                    .as_ref()
                    .map_or(String::new(), |t| format!(" ({} it)", t.iterations));
                format!(
                    "TOM{}{}: {}{it}",
                    if live.dstar.cuts_corners() {
                        ""
                    } else {
                        " (cuts corners)"
                    },
                    if detour { " detour" } else { "" },
                    length(l)
                )
            };
            legend.push(LegendLine {
                colour: TOM_PATH_COLOUR,
                text,
            });
        }
        // Drive: TOM planned from where the robot was when it last saw a
        // change; draw it from its cell nearest to where the robot is now.
        let mut tom_path = live.tom.path.clone();
        if let Some((r, c)) = live.robot.cell {
            let far = |&(a, b): &Pos| a.abs_diff(r).max(b.abs_diff(c));
            let nearest = tom_path
                .iter()
                .enumerate()
                .min_by_key(|(_, p)| far(p))
                .map(|(k, _)| k);
            if let Some(k) = nearest {
                tom_path.drain(..k);
            }
        }
        Some(Overlay {
            ghost: live.ghost.path.clone(),
            path: live.dstar.path.clone(),
            tom_path,
            robot: live.robot.cell.map(|r| (r, live.config.sensor)),
            legend,
        })
    }
}

/// The row: Off / Live / Drive, TOM, the robot's speed and sensor, the
/// status of D* Lite and of TOM. Returns the mode chosen (the app switches
/// it, with the corner rule).
pub fn ui(ui: &mut egui::Ui, live: &mut Live) -> Option<LiveMode> {
    let mut chosen = None;
    // One row that never wraps (a wrap would push the canvas down).
    ui.horizontal(|ui| {
        ui.label("Re-plan:");
        for (mode, label, tip) in [
            (LiveMode::Off, "Off", "Paths come from Go only"),
            (
                LiveMode::Live,
                "Live",
                "D* Lite repairs the path as you paint (through the stopovers when Stop Over is on); TOM re-plans on a worker, warm from its last field",
            ),
            (
                LiveMode::Drive,
                "Drive",
                "A robot drives along the path (visiting the stops in order); it sees painted cells only within its sensor radius and re-plans from its cell",
            ),
        ] {
            if ui
                .selectable_label(live.config.mode == mode, label)
                .on_hover_text(tip)
                .clicked()
                && live.config.mode != mode
            {
                chosen = Some(mode);
            }
        }
        ui.checkbox(&mut live.config.tom, "TOM too").on_hover_text(
            "TOM re-plans after every repair on a worker thread, warm-started from its last density field; a cold start on the same map is timed right after it, for comparison",
        );
        if live.config.mode == LiveMode::Drive {
            ui.add(
                egui::Slider::new(&mut live.config.speed, 0.5..=60.0)
                    .logarithmic(true)
                    .text("cells/s"),
            )
            .on_hover_text("The robot's speed");
            ui.add(egui::Slider::new(&mut live.config.sensor, 1..=30).text("sensor"))
                .on_hover_text("How far the robot sees, in cells (a square window)");
        }
        if live.config.mode != LiveMode::Off {
            ui.label(&live.status);
        }
    });
    // The second row is always there (the canvas below never moves when a
    // mode is switched or a first result arrives); the re-plans' history is
    // a tab of the results panel.
    let status = if live.config.mode == LiveMode::Off {
        String::new()
    } else if !live.config.tom {
        "TOM too is off: D* Lite alone re-plans".to_string()
    } else if live.tom.status.is_empty() {
        "TOM: waiting for the first plan".to_string()
    } else {
        live.tom.status.clone()
    };
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new(status).color(TOM_PATH_COLOUR));
    });
    chosen
}

/// The last re-plans: warm iterations, time and length against the cold
/// start's on the same map.
pub fn history(ui: &mut egui::Ui, live: &Live) {
    let cell = |s: Option<&crate::app::live::TomStat>| {
        s.map_or("-".to_string(), |s| {
            format!(
                "{} it, {:.1} ms, {}",
                s.iterations,
                s.time_ms,
                length(s.length)
            )
        })
    };
    egui::Grid::new("tom re-plans grid")
        .striped(true)
        .show(ui, |ui| {
            ui.label("#");
            ui.label("warm");
            ui.label("cold (same map, after it)");
            ui.end_row();
            for (k, (warm, cold)) in live.tom.history.iter().enumerate() {
                ui.label(format!("{}", k + 1));
                ui.label(cell(Some(warm)));
                ui.label(cell(cold.as_ref()));
                ui.end_row();
            }
        });
}

fn polyline(
    painter: &egui::Painter,
    view: &View,
    panel: Rect,
    (rows, cols): (usize, usize),
    path: &[Pos],
    stroke: Stroke,
) {
    if path.len() >= 2 {
        let points: Vec<_> = path
            .iter()
            .map(|&p| view.cell_center(panel, rows, cols, p))
            .collect();
        painter.line(points, stroke);
    }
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
    let size = (rows, cols);
    let width = (zoom * 0.3).clamp(2.0, 6.0);
    // The ghost widest and translucent underneath; D* Lite's path over it;
    // TOM's thinner on top, so that both show where they run together.
    polyline(
        painter,
        view,
        panel,
        size,
        &overlay.ghost,
        Stroke::new(width * 1.6, GHOST_COLOUR.gamma_multiply(0.45)),
    );
    polyline(
        painter,
        view,
        panel,
        size,
        &overlay.path,
        Stroke::new(width, LIVE_PATH_COLOUR),
    );
    polyline(
        painter,
        view,
        panel,
        size,
        &overlay.tom_path,
        Stroke::new((width * 0.5).max(1.5), TOM_PATH_COLOUR),
    );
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
    draw_legend(painter, panel, &overlay.legend);
}

/// The legend in the panel's top-left corner, on a translucent white box.
fn draw_legend(painter: &egui::Painter, panel: Rect, legend: &[LegendLine]) {
    if legend.is_empty() {
        return;
    }
    let font = egui::FontId::proportional(12.0);
    let line_h = 16.0;
    let galleys: Vec<_> = legend
        .iter()
        .map(|l| painter.layout_no_wrap(l.text.clone(), font.clone(), Color32::BLACK))
        .collect();
    let text_w = galleys.iter().map(|g| g.size().x).fold(0.0, f32::max);
    let origin = panel.left_top() + egui::vec2(8.0, 28.0);
    let bg = Rect::from_min_size(
        origin,
        egui::vec2(34.0 + text_w, 8.0 + line_h * legend.len() as f32),
    );
    painter.rect_filled(bg, 4.0, Color32::from_white_alpha(225));
    for (k, (line, galley)) in legend.iter().zip(galleys).enumerate() {
        let y = origin.y + 4.0 + line_h * k as f32 + line_h / 2.0;
        painter.line_segment(
            [
                egui::pos2(origin.x + 6.0, y),
                egui::pos2(origin.x + 26.0, y),
            ],
            Stroke::new(4.0, line.colour),
        );
        painter.galley(
            egui::pos2(origin.x + 30.0, y - galley.size().y / 2.0),
            galley,
            Color32::BLACK,
        );
    }
}
