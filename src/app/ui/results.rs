//! The bottom panel: the results table (what `tomstar compare` prints, from
//! the snapshot the planners ran on) with Copy CSV / Markdown, and tabs with
//! the plots.

use super::plots;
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
}

/// Draws the bottom panel.
pub fn ui(ui: &mut egui::Ui, session: &Session, tab: &mut Tab) {
    let rows = session.rows();
    ui.horizontal(|ui| {
        ui.selectable_value(tab, Tab::Table, "Results");
        ui.selectable_value(tab, Tab::Times, "Time plot");
        ui.selectable_value(tab, Tab::Convergence, "TOM convergence");
        ui.separator();
        if ui
            .add_enabled(!rows.is_empty(), egui::Button::new("Copy CSV"))
            .on_hover_text("The table as `tomstar compare --format csv` prints it")
            .clicked()
        {
            ui.ctx().copy_text(format_table(&rows, TableFormat::Csv));
        }
        if ui
            .add_enabled(!rows.is_empty(), egui::Button::new("Copy Markdown"))
            .clicked()
        {
            ui.ctx()
                .copy_text(format_table(&rows, TableFormat::Markdown));
        }
    });
    match tab {
        Tab::Table => {
            egui::ScrollArea::both().show(ui, |ui| table(ui, session));
        }
        Tab::Times => plots::times(ui, &rows),
        Tab::Convergence => plots::convergence(ui, session),
    }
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
        for j in &session.jobs {
            match &j.phase {
                Phase::Done(r) => {
                    let row = tomstar::compare::Row::new(
                        &j.spec,
                        r.result.clone(),
                        r.times_ms.clone(),
                        session.optimal(&j.spec),
                    );
                    for (k, cell) in tomstar::table::text_cells(columns, &row)
                        .into_iter()
                        .enumerate()
                    {
                        let label = ui.label(cell);
                        if headers.get(k) == Some(&"found") {
                            label.on_hover_text(r.result.message.clone().unwrap_or_default());
                        }
                    }
                }
                Phase::Failed(e) => {
                    ui.label(j.spec.label());
                    ui.colored_label(Color32::from_rgb(200, 60, 40), e.to_string());
                }
                Phase::Waiting => {
                    ui.label(j.spec.label());
                    ui.label("waiting");
                }
                Phase::Computing => {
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
