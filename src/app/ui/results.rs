//! The bottom panel: the results table (what `tomstar compare` prints, from
//! the snapshot the planners ran on) with Copy CSV / Markdown, and tabs with
//! the plots.

use super::plots;
use crate::app::live::Live;
use crate::app::session::{Phase, Session};
use egui::Color32;
use tomstar::compare::{TableFormat, format_table};

/// Which tab of the bottom panel is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tab {
    /// The table.
    #[default]
    Table,
    /// Mean time per planner.
    Times,
    /// TOM's objective and volume per iteration.
    Convergence,
    /// Live mode's TOM re-plans, warm against cold.
    Replans,
}

/// Draws the bottom panel. Every tab fills the same area, whatever it
/// holds: switching tabs never changes the panel's height (the map above
/// would move under the pointer).
///
/// Returns what a copy put on the clipboard, for the status bar.
pub fn ui(ui: &mut egui::Ui, session: &Session, live: &Live, tab: &mut Tab) -> Option<String> {
    let rows = session.row_refs();
    let mut copied = None;
    // Wrapped, not one row: a row wider than the window would widen the
    // panel past the window's edge, and the table's scroll area with it, so
    // its right columns were cut off with nothing to scroll (800x600).
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(tab, Tab::Table, "Results");
        ui.selectable_value(tab, Tab::Times, "Time plot");
        ui.selectable_value(tab, Tab::Convergence, "TOM convergence");
        ui.selectable_value(tab, Tab::Replans, "TOM re-plans")
            .on_hover_text(
                "Live and Drive: TOM's warm re-plans against a cold start on the same map",
            );
        ui.separator();
        if ui
            .add_enabled(!rows.is_empty(), egui::Button::new("Copy CSV"))
            .on_hover_text("The table as `tomstar compare --format csv` prints it")
            .clicked()
        {
            ui.ctx()
                .copy_text(format_table(&session.rows(), TableFormat::Csv));
            copied = Some(format!("copied the table ({} rows) as CSV", rows.len()));
        }
        if ui
            .add_enabled(!rows.is_empty(), egui::Button::new("Copy Markdown"))
            .clicked()
        {
            ui.ctx()
                .copy_text(format_table(&session.rows(), TableFormat::Markdown));
            copied = Some(format!(
                "copied the table ({} rows) as Markdown",
                rows.len()
            ));
        }
    });
    let area = ui.available_rect_before_wrap().intersect(ui.clip_rect());
    ui.allocate_rect(area, egui::Sense::hover());
    let mut inner = ui.new_child(egui::UiBuilder::new().max_rect(area));
    inner.set_clip_rect(area.intersect(ui.clip_rect()));
    let ui = &mut inner;
    match tab {
        Tab::Table => {
            // Bars always shown: in a narrow window the right columns are off
            // screen, and a bar that appears only on hover does not say so.
            let out = egui::ScrollArea::both()
                .auto_shrink([false, false])
                .scroll_bar_visibility(egui::scroll_area::ScrollBarVisibility::AlwaysVisible)
                .show(ui, |ui| table(ui, session));
            // A scroll area sizes its bars from the content of the frame
            // before: when a run's rows arrive in an idle window, one more
            // frame draws the bars they need (otherwise they appear only
            // once the pointer moves).
            let id = egui::Id::unique("results table content size");
            let size = out.content_size;
            if ui.data(|d| d.get_temp::<egui::Vec2>(id)) != Some(size) {
                ui.data_mut(|d| d.insert_temp(id, size));
                ui.ctx().request_repaint();
            }
        }
        Tab::Times => plots::times(ui, &rows),
        Tab::Convergence => plots::convergence(ui, session),
        Tab::Replans => {
            if live.tom.history.is_empty() {
                ui.label(
                    "No TOM re-plan yet: switch Live or Drive on with TOM too ticked, and paint.",
                );
            } else {
                egui::ScrollArea::both()
                    .auto_shrink([false, false])
                    .show(ui, |ui| crate::app::ui::live::history(ui, live));
            }
        }
    }
    copied
}

/// The table, columns from the core's one definition (`compare::COLUMNS`),
/// a row per job; jobs without a result say where they are.
fn table(ui: &mut egui::Ui, session: &Session) {
    let columns = &tomstar::compare::COLUMNS;
    let headers = tomstar::table::headers(columns);
    egui::Grid::new("results").striped(true).show(ui, |ui| {
        for (h, c) in headers
            .iter()
            .zip(columns.iter().filter(|c| headers.contains(&c.key)))
        {
            let head = ui.strong(*h);
            if !c.unit.is_empty() {
                head.on_hover_text(format!("unit: {}", c.unit));
            }
        }
        ui.end_row();
        for (n, j) in session.jobs.iter().enumerate() {
            match (&j.phase, session.row(n)) {
                (Phase::Done(r), Some(row)) => {
                    for (k, cell) in tomstar::table::text_cells(columns, row)
                        .into_iter()
                        .enumerate()
                    {
                        let gap = headers.get(k) == Some(&"gap_pct");
                        if gap && row.any_angle() && cell != "-" {
                            ui.label(format!("{cell} vs 8-conn."))
                                .on_hover_text(tomstar::compare::ANY_ANGLE_GAP);
                            continue;
                        }
                        let label = ui.label(cell);
                        if headers.get(k) == Some(&"found") {
                            label.on_hover_text(r.result.message.clone().unwrap_or_default());
                        }
                    }
                }
                (Phase::Done(_), None) => {
                    ui.label(j.spec.label());
                    ui.label("finished");
                }
                (Phase::Failed(e), _) => {
                    ui.label(j.spec.label());
                    // One word in the column, the reason on hover (and in
                    // the status bar): a sentence there widened the column
                    // and pushed every number of the table off screen.
                    ui.colored_label(Color32::from_rgb(200, 60, 40), "failed")
                        .on_hover_text(e.to_string());
                }
                (Phase::Waiting, _) => {
                    ui.label(j.spec.label());
                    ui.label("waiting");
                }
                (Phase::Computing, _) => {
                    ui.label(j.spec.label());
                    ui.label("computing");
                }
            }
            if j.stale {
                ui.label("(stale: map edited since)");
            }
            ui.end_row();
        }
    });
}
