//! The plots: mean time per planner (named bars on a log axis), and TOM's
//! objective and volume per iteration. Keys sit above the plots, not on the data.

use crate::app::session::Session;
use egui::Color32;
use egui::{Pos2, Rect};
use egui_plot::{GridInput, GridMark, Line, Plot, PlotPoints, VLine};
use tomstar::compare::Row;

/// Line colours per TOM job.
const COLOURS: [Color32; 4] = [
    Color32::from_rgb(30, 90, 200),
    Color32::from_rgb(200, 60, 40),
    Color32::from_rgb(20, 150, 60),
    Color32::from_rgb(150, 60, 180),
];

/// Mean compute time per planner: one named horizontal bar each on a log
/// axis with a tick per decade (at least three), the value at the bar's end.
/// Painted directly, so that bars keep their names and a readable height at
/// any panel size.
pub fn times(ui: &mut egui::Ui, rows: &[&Row]) {
    if rows.is_empty() {
        ui.label("No results yet: press Go.");
        return;
    }
    let font = egui::FontId::proportional(13.0);
    let text = ui.visuals().text_color();
    let rect = ui.available_rect_before_wrap();
    ui.allocate_rect(rect, egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let ms: Vec<f64> = rows.iter().map(|r| r.mean_ms().max(1e-3)).collect();
    let (lo, hi) = decades(&ms);
    let name_w = rows
        .iter()
        .map(|r| {
            painter
                .layout_no_wrap(r.method.clone(), font.clone(), text)
                .size()
                .x
        })
        .fold(60.0f32, f32::max)
        + 12.0;
    let axis_h = 34.0;
    let plot = Rect::from_min_max(
        rect.min + egui::vec2(name_w, 4.0),
        rect.max - egui::vec2(70.0, axis_h),
    );
    if plot.width() < 40.0 || plot.height() < 10.0 {
        return;
    }
    let x_of = |v: f64| {
        let t = ((v.log10() - lo) / (hi - lo)) as f32;
        plot.min.x + t.clamp(0.0, 1.0) * plot.width()
    };
    // Decade ticks and grid lines.
    let grid = ui.visuals().widgets.noninteractive.bg_stroke;
    for d in (lo as i32)..=(hi as i32) {
        let x = x_of(10f64.powi(d));
        painter.line_segment([Pos2::new(x, plot.min.y), Pos2::new(x, plot.max.y)], grid);
        painter.text(
            Pos2::new(x, plot.max.y + 3.0),
            egui::Align2::CENTER_TOP,
            format_ms(10f64.powi(d)),
            font.clone(),
            text,
        );
    }
    painter.text(
        Pos2::new(plot.center().x, plot.max.y + 18.0),
        egui::Align2::CENTER_TOP,
        "mean compute time [ms], log scale",
        font.clone(),
        text,
    );
    let n = rows.len() as f32;
    let slot = plot.height() / n;
    let bar_h = (slot * 0.7).clamp(4.0, 28.0);
    for (i, (r, &v)) in rows.iter().zip(&ms).enumerate() {
        let y = plot.min.y + (i as f32 + 0.5) * slot;
        painter.text(
            Pos2::new(plot.min.x - 6.0, y),
            egui::Align2::RIGHT_CENTER,
            &r.method,
            font.clone(),
            text,
        );
        let bar = Rect::from_min_max(
            Pos2::new(plot.min.x, y - bar_h / 2.0),
            Pos2::new(x_of(v).max(plot.min.x + 2.0), y + bar_h / 2.0),
        );
        painter.rect_filled(bar, 2.0, COLOURS[i % COLOURS.len()]);
        painter.text(
            Pos2::new(bar.max.x + 4.0, y),
            egui::Align2::LEFT_CENTER,
            format!("{} ms", format_ms(r.mean_ms())),
            font.clone(),
            text,
        );
    }
}

/// The axis's decades: from the one at or below the least time to the one
/// at or above the greatest, at least two apart (three ticks).
fn decades(ms: &[f64]) -> (f64, f64) {
    let lo = ms.iter().copied().fold(f64::MAX, f64::min).log10().floor();
    let hi = ms.iter().copied().fold(f64::MIN, f64::max).log10().ceil();
    let hi = hi.max(lo + 2.0);
    (lo, hi)
}

fn format_ms(ms: f64) -> String {
    if ms >= 10.0 {
        format!("{ms:.0}")
    } else if ms >= 1.0 {
        format!("{ms:.1}")
    } else if ms >= 0.01 {
        format!("{ms:.3}")
    } else {
        format!("{ms:.4}")
    }
}

/// Why the convergence tab has no curve for the current run.
pub fn no_curves(session: &Session) -> String {
    use tomstar::planner::PlannerSpec;
    let toms: Vec<_> = session
        .jobs
        .iter()
        .filter(|j| matches!(j.spec, PlannerSpec::Tom(_)))
        .collect();
    if session.jobs.is_empty() {
        return "No run yet: press Go with TopOpt ticked.".into();
    }
    if toms.is_empty() {
        return "This run had no TOM: tick TopOpt and press Go.".into();
    }
    if session.quick {
        let finals: Vec<String> = toms
            .iter()
            .filter_map(|j| {
                let r = j.result()?;
                let t = r.result.tom.as_ref()?;
                Some(format!(
                    "{}: {} iterations, final compliance {:.4e}, volume {:.4}",
                    j.spec.label(),
                    r.result.iterations.unwrap_or(0),
                    t.objective,
                    t.volume
                ))
            })
            .collect();
        let finals = if finals.is_empty() {
            String::new()
        } else {
            format!(" ({})", finals.join("; "))
        };
        return format!(
            "This run was Quick: it kept no per-iteration TOM curves{finals}. Untick Quick and press Go to record them."
        );
    }
    "TOM has not reported an iteration yet.".into()
}

/// TOM's compliance and volume fraction per iteration, up to the replay position.
pub fn convergence(ui: &mut egui::Ui, session: &Session) {
    let toms: Vec<_> = session
        .jobs
        .iter()
        .filter(|j| !j.history.is_empty())
        .collect();
    if toms.is_empty() {
        ui.label(no_curves(session));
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
            .y_grid_spacer(nice_marks)
            .y_axis_formatter(mark_text)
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
            .y_axis_label("volume fraction")
            .y_grid_spacer(nice_marks)
            .y_axis_formatter(mark_text)
            .show(ui, |p| {
                for (k, j) in toms.iter().enumerate() {
                    let pts: PlotPoints = j.history.iter().map(|h| [h.0, h.2]).collect();
                    p.line(Line::new(j.spec.label(), pts).color(COLOURS[k % COLOURS.len()]));
                    p.vline(VLine::new("position", j.position).color(Color32::GRAY));
                }
            });
    });
}

/// Grid marks 1, 2 or 5 times a power of ten apart and at least ~32 px
/// apart (egui_plot labels a y mark only from 20 px, fully from 30):
/// egui_plot's own marks are powers of ten apart, so a plot ~150 px high over
/// less than a decade (TOM's log compliance spans 3.5-4.8 on case 2) showed a
/// single labelled tick, and the volume fraction none.
fn nice_marks(input: GridInput) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    let range = hi - lo;
    // `base_step_size` is the value of the grid's minimum spacing (8 px).
    let raw = 4.0 * input.base_step_size;
    if !range.is_finite() || range <= 0.0 || !raw.is_finite() || raw <= 0.0 {
        return Vec::new();
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|k| GridMark {
            value: k as f64 * step,
            step_size: step,
        })
        .collect()
}

/// A mark's value with as many decimals as its step needs (egui_plot's own
/// formatter wrote 3.5, 4.0 and 4.5 all as "4").
fn mark_text(mark: GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    let decimals = (-mark.step_size.log10().floor()).clamp(0.0, 6.0) as usize;
    format!("{:.*}", decimals, mark.value)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The marks of a plot 150 px high (the convergence plots at 1280x800).
    fn marks(lo: f64, hi: f64) -> Vec<f64> {
        nice_marks(GridInput {
            bounds: (lo, hi),
            base_step_size: (hi - lo) / 150.0 * 8.0,
        })
        .into_iter()
        .map(|m| m.value)
        .collect()
    }

    #[test]
    fn every_convergence_axis_gets_at_least_three_round_ticks() {
        for (lo, hi) in [
            (3.7, 4.5),
            (0.0, 1.0),
            (0.001, 0.06),
            (6.0, 9.0),
            (-2.0, 250.0),
        ] {
            let m = marks(lo, hi);
            assert!((3..=5).contains(&m.len()), "{lo}..{hi}: {m:?}");
            assert!(m.iter().all(|v| (lo..=hi).contains(v)), "{lo}..{hi}: {m:?}");
            // Round numbers: a multiple of 1, 2 or 5 times a power of ten.
            let step = m[1] - m[0];
            let mantissa = step / 10f64.powf(step.log10().floor());
            assert!(
                [1.0, 2.0, 5.0].iter().any(|x| (mantissa - x).abs() < 1e-6),
                "{step}"
            );
        }
        assert!(marks(1.0, 1.0).is_empty());
        let text = |value, step_size| mark_text(GridMark { value, step_size }, &(0.0..=1.0));
        assert_eq!(
            [text(3.5, 0.5), text(4.0, 0.5), text(0.2, 0.2)],
            ["3.5", "4.0", "0.2"]
        );
        assert_eq!(text(20.0, 10.0), "20");
    }
}
