//! The plots: mean time per planner (named bars on a log axis), and TOM's
//! objective and volume per iteration. Keys sit above the plots, not on the data.

use crate::app::session::Session;
use egui::Color32;
use egui_plot::{Bar, BarChart, GridMark, Line, Plot, PlotPoints, VLine};
use tomstar::compare::Row;

/// Line colours per TOM job.
const COLOURS: [Color32; 4] = [
    Color32::from_rgb(30, 90, 200),
    Color32::from_rgb(200, 60, 40),
    Color32::from_rgb(20, 150, 60),
    Color32::from_rgb(150, 60, 180),
];

/// Mean compute time per planner: one named horizontal bar each, log scale.
pub fn times(ui: &mut egui::Ui, rows: &[Row]) {
    if rows.is_empty() {
        ui.label("No results yet: press Go.");
        return;
    }
    let names: Vec<String> = rows.iter().map(|r| r.method.clone()).collect();
    // Bars start at 1 us (1e-3 ms) so that every time is a positive length.
    let floor = -3.0;
    let bars: Vec<Bar> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let v = r.mean_ms().max(1e-3).log10();
            Bar::new(i as f64, v - floor)
                .base_offset(floor)
                .name(format!("{}: {:.3} ms", r.method, r.mean_ms()))
                .width(0.6)
        })
        .collect();
    let n = names.len();
    let names_for_axis = names;
    Plot::new("times")
        .x_axis_label("mean compute time [ms], log scale")
        .x_axis_formatter(|m, _| format_ms(10f64.powf(m.value)))
        .y_axis_formatter(move |m, _| {
            let i = m.value.round();
            if (m.value - i).abs() < 1e-6 && i >= 0.0 {
                names_for_axis.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_axis_min_width(110.0)
        // One mark per bar, so every bar has its name.
        .y_grid_spacer(move |_| {
            (0..n)
                .map(|i| GridMark {
                    value: i as f64,
                    step_size: 1.0,
                })
                .collect()
        })
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show_grid([true, false])
        .include_x(floor)
        .show(ui, |p| {
            p.bar_chart(BarChart::new("mean time", bars).horizontal());
        });
}

fn format_ms(ms: f64) -> String {
    if ms >= 1.0 {
        format!("{ms:.0}")
    } else {
        format!("{ms:.3}")
    }
}

/// TOM's compliance and volume fraction per iteration, up to the replay position.
pub fn convergence(ui: &mut egui::Ui, session: &Session) {
    let toms: Vec<_> = session
        .jobs
        .iter()
        .filter(|j| !j.history.is_empty())
        .collect();
    if toms.is_empty() {
        ui.label("No TOM run yet: tick TopOpt and press Go.");
        return;
    }
    ui.horizontal_wrapped(|ui| {
        for (k, j) in toms.iter().enumerate() {
            ui.colored_label(COLOURS[k % COLOURS.len()], format!("-- {}", j.spec.label()));
        }
        ui.label("(the vertical line marks the replay position)");
    });
    let w = (ui.available_width() / 2.0 - 6.0).max(120.0);
    let h = ui.available_height().max(80.0);
    ui.horizontal(|ui| {
        Plot::new("tom_objective")
            .width(w)
            .height(h)
            .x_axis_label("iteration")
            .y_axis_label("log10 compliance")
            .show(ui, |p| {
                for (k, j) in toms.iter().enumerate() {
                    let pts: PlotPoints = j
                        .history
                        .iter()
                        .map(|h| [h.0, h.1.max(1e-300).log10()])
                        .collect();
                    p.line(Line::new(j.spec.label(), pts).color(COLOURS[k % COLOURS.len()]));
                    p.vline(VLine::new("position", j.position).color(Color32::GRAY));
                }
            });
        Plot::new("tom_volume")
            .width(w)
            .height(h)
            .x_axis_label("iteration")
            .y_axis_label("volume")
            .show(ui, |p| {
                for (k, j) in toms.iter().enumerate() {
                    let pts: PlotPoints = j.history.iter().map(|h| [h.0, h.2]).collect();
                    p.line(Line::new(j.spec.label(), pts).color(COLOURS[k % COLOURS.len()]));
                    p.vline(VLine::new("position", j.position).color(Color32::GRAY));
                }
            });
    });
}
