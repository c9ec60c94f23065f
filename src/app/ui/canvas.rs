//! The map panels: the map alone, or one panel per planner with its replay,
//! sharing zoom and pan. Textures follow edits and replays by the cells that
//! changed; start, goal, stops and paths are shapes over the texture with a
//! least on-screen size, so they show at any zoom. Pointer input becomes
//! actions (strokes, zoom, pan); the canvas changes nothing else itself.

use super::texture::{
    CLOSED_COLOUR, JUMP_POINT_OPEN_COLOUR, MapTexture, PATH_COLOUR, cell_colour, pool_for,
};
use super::view::View;
use crate::app::action::Action;
use crate::app::editor::{Brush, Editor};
use crate::app::figure::{Figure, FigurePanel, LEGEND_HEIGHT};
use crate::app::replay::{Change, Cursor, Layer};
use crate::app::session::{JobState, Phase, Session};
use crate::app::settings::Settings;
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use tomstar::map::{Cell, Map, Pos};
use tomstar::planner::PlannerSpec;
use tomstar::planner::astar::CLOSED;

/// The canvas's own state: view, textures, replay cursors, pointer.
#[derive(Default)]
pub struct Canvas {
    /// Zoom and pan, shared by every panel.
    pub view: View,
    map_texture: MapTexture,
    jobs: Vec<(MapTexture, Cursor)>,
    /// The run the job textures and cursors belong to.
    run_id: Option<u64>,
    generation: Option<u64>,
    /// The job shown when not tiling.
    pub selected: usize,
    /// Where the first panel drew the map last frame (tests aim with it).
    pub last_map_rect: Option<Rect>,
    /// The last panel's rectangle (for zooming from the toolbar).
    last_panel: Option<Rect>,
    /// The cell under the pointer.
    pub hovered: Option<Pos>,
    /// Start, goal and stops, kept in step with the map's changed cells
    /// (a scan of a 16-million-cell map per frame would be too slow).
    markers: Vec<(Pos, Cell)>,
    /// Cells per texel of the textures (1 unless zoomed out past a pixel a cell).
    pool: usize,
    /// Drawn over every panel: the live planner's path, its robot and sensor
    /// radius (set each frame by the app, see [`crate::app::live`]).
    pub live: Option<super::live::Overlay>,
    /// The cells the map's clearance blocks, drawn under every layer.
    cleared: Option<Vec<bool>>,
    /// What the last frame showed: the canvas's area and each panel with
    /// its title (File > Export figure draws the same).
    shown: Option<(Rect, Vec<(Panel, String)>)>,
}

/// What one panel shows.
#[derive(Clone, Copy)]
enum Panel {
    Map,
    Job(usize),
}

impl Canvas {
    /// Brings the textures up to date with the map and every replay position.
    fn sync(&mut self, ctx: &egui::Context, editor: &mut Editor, session: &Session) {
        let map = &editor.map;
        let cells = map.cells().len();
        if self.jobs.len() != session.jobs.len() || self.run_id != Some(session.run_id) {
            self.run_id = Some(session.run_id);
            self.jobs = (0..session.jobs.len())
                .map(|_| Default::default())
                .collect();
            self.generation = None;
        }
        // Zoomed out, a texel stands for a block of cells (see texture::pool_for).
        let pool = self.last_panel.map_or(1, |p| {
            pool_for(self.view.scale(p, map.rows(), map.cols()) * ctx.pixels_per_point())
        });
        let mut whole = self.generation != Some(editor.generation) || pool != self.pool;
        self.pool = pool;
        let changed = std::mem::take(&mut editor.changed);
        // The cleared zone follows every edit of the obstacles: recomputed
        // (a distance transform) and redrawn whole when the clearance is on.
        if whole || (!changed.is_empty() && map.terrain().clearance > 0.0) {
            let cleared = tomstar::palette::cleared_cells(map);
            whole |= cleared != self.cleared;
            self.cleared = cleared;
        }
        let cleared = self.cleared.as_deref();
        if whole {
            self.markers = [Cell::Stopover, Cell::Start, Cell::Goal]
                .into_iter()
                .flat_map(|k| map.find(k).into_iter().map(move |p| (p, k)))
                .collect();
        } else if !changed.is_empty() {
            self.markers.retain(|&(p, k)| map.get(p) == Some(k));
            for &i in &changed {
                let (p, k) = (map.pos(i), map.cells()[i]);
                if matches!(k, Cell::Stopover | Cell::Start | Cell::Goal)
                    && !self.markers.contains(&(p, k))
                {
                    self.markers.push((p, k));
                }
            }
        }
        if whole
            || !self
                .map_texture
                .update(map, &Layer::None, cleared, &changed, pool)
        {
            self.map_texture
                .rebuild(ctx, "map", map, &Layer::None, cleared, pool);
        }
        for (k, ((tex, cursor), job)) in self.jobs.iter_mut().zip(&session.jobs).enumerate() {
            cursor.set_corridor(job.corridor());
            let change = cursor.seek(&job.record, cells, job.position as usize);
            let name = format!("job{k}");
            let cells = match change {
                _ if whole => None,
                Change::All => None,
                Change::Cells(mut c) => {
                    c.extend_from_slice(&changed);
                    Some(c)
                }
                Change::None => Some(changed.clone()),
            };
            let updated = cells.is_some_and(|c| tex.update(map, &cursor.layer, cleared, &c, pool));
            if !updated {
                tex.rebuild(ctx, &name, map, &cursor.layer, cleared, pool);
            }
        }
        self.generation = Some(editor.generation);
    }

    /// The last panel's rectangle (tests check the layout stays put).
    #[cfg(test)]
    pub fn last_panel(&self) -> Option<Rect> {
        self.last_panel
    }

    /// The map generation the textures show (tests check a change was drawn).
    #[cfg(test)]
    pub fn drawn_generation(&self) -> Option<u64> {
        self.generation
    }

    /// The picture drawn for job `k` (tests compare it with the run's result).
    #[cfg(test)]
    pub fn job_layer(&self, k: usize) -> Option<&Layer> {
        self.jobs.get(k).map(|(_, c)| &c.layer)
    }

    /// The cells the clearance blocks, as last drawn (`None` without clearance).
    #[cfg(test)]
    pub fn cleared(&self) -> Option<&[bool]> {
        self.cleared.as_deref()
    }

    /// Zooms about the centre of the last panel (the toolbar's buttons).
    pub fn zoom_centre(&mut self, map: &Map, factor: f32) {
        if let Some(p) = self.last_panel {
            self.view
                .zoom_about(p, map.rows(), map.cols(), p.center(), factor);
        }
    }

    /// Draws the panels and turns pointer input into actions.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        editor: &mut Editor,
        session: &Session,
        settings: &Settings,
        actions: &mut Vec<Action>,
    ) {
        let (tile, brush, brush_size) = (settings.subplot, settings.brush, settings.brush_size);
        self.sync(ui.ctx(), editor, session);
        let map = &editor.map;
        let (rows, cols) = (map.rows(), map.cols());
        // The layout stays put from before a run to after it: tiled, the
        // map shows in one tile per planner ticked until Go fills them; one
        // panel, the selector row is there before a run too.
        let planned = settings.planners();
        let (panels, waiting): (Vec<Panel>, Vec<String>) = if !session.jobs.is_empty() && tile {
            (
                (0..session.jobs.len()).map(Panel::Job).collect(),
                Vec::new(),
            )
        } else if tile && planned.len() > 1 {
            let titles = planned
                .iter()
                .map(|s| format!("{}: press Go", s.label()))
                .collect();
            (vec![Panel::Map; planned.len()], titles)
        } else {
            // In a scroll area of its own: a row of eight planners is wider
            // than an 800-pixel window, and a plain row widened the panel
            // past the window (the last planners out of reach, the map off
            // centre); wrapped, it would move the map down when Go fills it.
            egui::ScrollArea::horizontal()
                .id_salt("planner selector")
                .show(ui, |ui| {
                    ui.horizontal(|ui| {
                        ui.label("show:");
                        if session.jobs.is_empty() {
                            ui.label("the map (Go runs the planners ticked)");
                        }
                        for (i, j) in session.jobs.iter().enumerate() {
                            ui.selectable_value(&mut self.selected, i, j.spec.label());
                        }
                    });
                });
            if session.jobs.is_empty() {
                (vec![Panel::Map], Vec::new())
            } else {
                self.selected = self.selected.min(session.jobs.len() - 1);
                (vec![Panel::Job(self.selected)], Vec::new())
            }
        };
        // A margin keeps the map off the panels' resize handles: a press
        // meant for a handle never lands on a cell.
        let area = ui.available_rect_before_wrap().shrink(6.0);
        // Not focusable: a focused canvas would turn Enter into a click (a stray
        // paint stroke) and keep the shortcuts' text-field test busy.
        let response = ui.allocate_rect(area, Sense::CLICK | Sense::DRAG);
        let rects = layout(area, panels.len(), rows, cols);
        let titles = panels.iter().enumerate().map(|(k, p)| match p {
            Panel::Job(i) => session.jobs.get(*i).map_or(String::new(), title_text),
            Panel::Map => waiting.get(k).cloned().unwrap_or_default(),
        });
        self.shown = Some((area, panels.iter().copied().zip(titles).collect()));
        let painter = ui.painter_at(area);
        let mut hovered: Option<(Rect, Pos)> = None;
        let pointer = response.hover_pos();
        for (k, (&panel, &(title, prect))) in panels.iter().zip(&rects).enumerate() {
            let mrect = self.view.map_rect(prect, rows, cols);
            if k == 0 {
                self.last_map_rect = Some(mrect);
            }
            self.last_panel = Some(prect);
            let clip = painter.with_clip_rect(prect);
            clip.rect_filled(prect, 0.0, ui.visuals().extreme_bg_color);
            let tex = match panel {
                Panel::Map => Some(&self.map_texture),
                Panel::Job(i) => self.jobs.get(i).map(|(t, _)| t),
            };
            if let Some(tex) = tex
                && let Some(id) = tex.id()
            {
                clip.image(id, mrect, tex.uv(map), Color32::WHITE);
            }
            let z = self.view.scale(prect, rows, cols);
            if let Panel::Job(i) = panel
                && let Some(job) = session.jobs.get(i)
            {
                if job.spec == PlannerSpec::Jps
                    && let Some((_, cursor)) = self.jobs.get(i)
                {
                    draw_jump_points(&clip, &self.view, prect, (rows, cols), cursor, job, z);
                }
                draw_path(&clip, &self.view, prect, rows, cols, job.shown_path(), z);
                let text = title_text(job);
                ui.put(
                    title,
                    egui::Label::new(egui::RichText::new(text).size(13.0)).truncate(),
                );
            }
            if let Some(text) = waiting.get(k) {
                ui.put(
                    title,
                    egui::Label::new(egui::RichText::new(text).size(13.0)).truncate(),
                );
            }
            draw_markers(&clip, &self.view, prect, rows, cols, &self.markers, z);
            if let Some(o) = &self.live {
                super::live::draw(&clip, &self.view, prect, rows, cols, o, z);
            }
            if let Some(p) = pointer
                && prect.contains(p)
                && let Some(cell) = self.view.cell_at(prect, rows, cols, p)
            {
                hovered = Some((prect, cell));
                let size = if brush.sized() { brush_size } else { 1 };
                draw_brush_outline(&clip, &self.view, prect, rows, cols, cell, size, z);
            }
        }
        self.hovered = hovered.map(|h| h.1);
        // Zoom with the wheel about the pointer; pan with the middle button.
        if let (Some((prect, _)), Some(p)) = (hovered, pointer) {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.view
                    .zoom_about(prect, rows, cols, p, (scroll * 0.0025).exp());
            }
        }
        if response.dragged_by(egui::PointerButton::Middle)
            && let Some(&(_, prect)) = rects.first()
        {
            self.view.pan(prect, rows, cols, response.drag_delta());
        }
        if response.double_clicked_by(egui::PointerButton::Middle) {
            self.view = View::FIT;
        }
        // Strokes: left paints with the brush, right erases to free. A stroke
        // begins with a press on the map (not beside it, on a title or a
        // handle) that the canvas owns (no dialog, menu or panel edge took it),
        // and follows every pointer event of the frame in order: a slow frame
        // (planners computing, software GL) merges several moves, and painting
        // from the frame's last position alone would cut the corners off.
        let owns = response.is_pointer_button_down_on()
            || response.clicked_by(egui::PointerButton::Primary)
            || response.clicked_by(egui::PointerButton::Secondary)
            || response.drag_stopped();
        let cell_under = |p: Pos2| {
            rects
                .iter()
                .find(|(_, prect)| prect.contains(p))
                .and_then(|(_, prect)| self.view.cell_at(*prect, rows, cols, p))
        };
        // A stroke goes on where the pointer leaves the map: to the edge
        // cell nearest to it, in the panel nearest to it.
        let cell_near = |p: Pos2| {
            rects
                .iter()
                .min_by(|(_, a), (_, b)| {
                    a.distance_sq_to_pos(p).total_cmp(&b.distance_sq_to_pos(p))
                })
                .and_then(|(_, prect)| {
                    // Clamped to the panel first: zoomed in, the map runs
                    // past it, and cells out of sight are not painted.
                    self.view.cell_clamped(*prect, rows, cols, prect.clamp(p))
                })
        };
        let begin = |at, erase: bool| {
            if brush == Brush::Terrain {
                Action::TerrainStrokeBegin {
                    at,
                    cost: if erase { 1.0 } else { settings.terrain_cost },
                    size: brush_size,
                }
            } else {
                Action::StrokeBegin {
                    at,
                    cell: if erase { Cell::Free } else { brush.cell() },
                    size: brush_size,
                }
            }
        };
        let events = ui.input(|i| i.events.clone());
        let mut stroking = editor.in_stroke();
        for e in &events {
            match *e {
                egui::Event::PointerButton {
                    pos,
                    button: button @ (egui::PointerButton::Primary | egui::PointerButton::Secondary),
                    pressed: true,
                    ..
                } if !stroking && owns => {
                    if let Some(at) = cell_under(pos) {
                        actions.push(begin(at, button == egui::PointerButton::Secondary));
                        stroking = true;
                    }
                }
                egui::Event::PointerMoved(pos) if stroking => {
                    if let Some(at) = cell_near(pos) {
                        actions.push(Action::StrokeTo(at));
                    }
                }
                egui::Event::PointerButton {
                    pos,
                    button: egui::PointerButton::Primary | egui::PointerButton::Secondary,
                    pressed: false,
                    ..
                } if stroking => {
                    if let Some(at) = cell_near(pos) {
                        actions.push(Action::StrokeTo(at));
                    }
                    actions.push(Action::StrokeEnd);
                    stroking = false;
                }
                _ => {}
            }
        }
        // Released where no event told (the pointer left the window).
        let (primary, secondary) =
            ui.input(|i| (i.pointer.primary_down(), i.pointer.secondary_down()));
        if stroking && !primary && !secondary {
            actions.push(Action::StrokeEnd);
        }
    }
}

impl Canvas {
    /// The figure of what the last frame showed (File > Export figure): the
    /// same panels and titles, each map whole (as Fit shows it), with its
    /// picture, paths, markers and the live planner's paths, and a legend of
    /// the colours used. `None` before the first frame.
    pub fn figure(&self, map: &Map, session: &Session) -> Option<Figure> {
        use tomstar::palette;
        let (area, shown) = self.shown.as_ref()?;
        let (rows, cols) = (map.rows(), map.cols());
        let rects = layout(*area, shown.len(), rows, cols);
        let cleared = self.cleared.as_deref();
        let mut panels = Vec::new();
        let (mut marks, mut density, mut path) = (Vec::new(), false, false);
        for ((panel, title), (trect, prect)) in shown.iter().zip(&rects) {
            let view = View::FIT;
            let mrect = view.map_rect(*prect, rows, cols);
            let z = view.scale(*prect, rows, cols);
            let layer = match panel {
                Panel::Map => &Layer::None,
                Panel::Job(i) => self.jobs.get(*i).map_or(&Layer::None, |(_, c)| &c.layer),
            };
            match layer {
                Layer::Marks(m) => marks.extend_from_slice(m),
                Layer::Density(_) => density = true,
                Layer::None => {}
            }
            let cells = (0..map.cells().len())
                .map(|i| super::texture::cell_rgb(map, layer, cleared, i))
                .collect();
            let width = f64::from((z * 0.4).clamp(2.5, 8.0));
            let mut paths = Vec::new();
            if let Panel::Job(i) = panel
                && let Some(job) = session.jobs.get(*i)
                && job.shown_path().len() > 1
            {
                paths.push((palette::PATH, width, job.shown_path().to_vec()));
                path = true;
            }
            if let Some(o) = &self.live {
                for (c, p) in [
                    (palette::LIVE_GHOST, &o.ghost),
                    (palette::LIVE_PATH, &o.path),
                    (palette::LIVE_TOM_PATH, &o.tom_path),
                ] {
                    if p.len() > 1 {
                        paths.push((c, width, p.clone()));
                    }
                }
            }
            let radius = f64::from((z * 0.6).clamp(5.0, 14.0));
            let markers = self
                .markers
                .iter()
                .map(|&(p, k)| (p, radius, palette::cell_rgb(k)))
                .collect();
            let rel = |p: Pos2| (f64::from(p.x - area.min.x), f64::from(p.y - area.min.y));
            panels.push(FigurePanel {
                title: title.clone(),
                title_at: rel(Pos2::new(trect.min.x, trect.max.y - 4.0)),
                origin: rel(mrect.min),
                cell: f64::from(z),
                size: (rows, cols),
                cells,
                paths,
                markers,
            });
        }
        let mut legend = vec![(palette::OBSTACLE, "obstacle".to_string())];
        let kinds = |k: Cell| self.markers.iter().any(|m| m.1 == k);
        for (k, name) in [
            (Cell::Start, "start"),
            (Cell::Goal, "goal"),
            (Cell::Stopover, "stopover"),
        ] {
            if kinds(k) {
                legend.push((palette::cell_rgb(k), name.into()));
            }
        }
        if path {
            legend.push((palette::PATH, "path".into()));
        }
        use tomstar::planner::{astar::OPEN, hybrid::CORRIDOR, jps::SCANNED};
        for (m, colour, name) in [
            (OPEN, palette::OPEN_SET, "A* open set"),
            (CLOSED, palette::CLOSED_SET, "A* closed set"),
            (SCANNED, palette::SCANNED_CELL, "JPS scanned"),
            (CORRIDOR, palette::CORRIDOR_CELL, "hybrid corridor"),
        ] {
            if marks.contains(&m) {
                legend.push((colour, name.into()));
            }
        }
        if density {
            legend.push((palette::DENSITY[1], "TOM density 1".into()));
        }
        if map.terrain().costs.is_some() {
            legend.push((
                palette::terrain_rgb(palette::TERRAIN_SHADE_COST),
                format!("terrain cost {}+", palette::TERRAIN_SHADE_COST),
            ));
        }
        if cleared.is_some() {
            legend.push((palette::CLEARED, "cleared (clearance)".into()));
        }
        if let Some(o) = &self.live {
            for (colour, name, p) in [
                (palette::LIVE_GHOST, "before the change", &o.ghost),
                (palette::LIVE_PATH, "D* Lite", &o.path),
                (palette::LIVE_TOM_PATH, "TOM (live)", &o.tom_path),
            ] {
                if p.len() > 1 {
                    legend.push((colour, name.into()));
                }
            }
        }
        Some(Figure {
            width: f64::from(area.width()),
            height: f64::from(area.height()) + LEGEND_HEIGHT,
            panels,
            legend,
        })
    }
}

/// The panels' (title, map area) rectangles: a grid with as many columns as
/// makes each map largest.
fn layout(area: Rect, n: usize, rows: usize, cols: usize) -> Vec<(Rect, Rect)> {
    let title_h = 18.0;
    let best = (1..=n.max(1))
        .map(|gc| {
            let gr = n.max(1).div_ceil(gc);
            let w = area.width() / gc as f32 - 4.0;
            let h = area.height() / gr as f32 - title_h - 4.0;
            let scale = (w / cols.max(1) as f32).min(h / rows.max(1) as f32);
            (gc, scale)
        })
        .fold((1, f32::MIN), |a, b| if b.1 > a.1 { b } else { a })
        .0;
    let gr = n.max(1).div_ceil(best);
    let cell = Vec2::new(area.width() / best as f32, area.height() / gr as f32);
    (0..n.max(1))
        .map(|k| {
            let (r, c) = (k / best, k % best);
            let min = area.min + Vec2::new(c as f32 * cell.x, r as f32 * cell.y);
            let title = Rect::from_min_size(min, Vec2::new(cell.x - 4.0, title_h));
            let panel = Rect::from_min_size(
                min + Vec2::new(0.0, title_h),
                cell - Vec2::new(4.0, title_h + 4.0),
            );
            (title, panel)
        })
        .collect()
}

/// A panel's title: the planner and where it is.
fn title_text(job: &JobState) -> String {
    let unit = match job.spec {
        tomstar::planner::PlannerSpec::Tom(_) => "iterations",
        _ => "expansions",
    };
    let state = match &job.phase {
        Phase::Waiting => "waiting".to_string(),
        Phase::Computing => format!("computing, {} {unit}", job.record.len()),
        Phase::Done(r) if !job.at_end() => format!(
            "replay {} / {} {unit}{}",
            job.position as usize,
            job.record.len(),
            if r.result.found { "" } else { " (no path)" }
        ),
        Phase::Done(r) if r.result.found => {
            format!("length {:.2}", r.result.length.unwrap_or(0.0))
        }
        Phase::Done(r) => format!(
            "INCOMPLETE: {}",
            r.result.message.clone().unwrap_or_else(|| "no path".into())
        ),
        Phase::Failed(e) => e.to_string(),
    };
    let stale = if job.stale {
        " (stale: map edited)"
    } else {
        ""
    };
    let truncated = if job.record.truncated() {
        " (replay shortened to the memory budget)"
    } else {
        ""
    };
    format!("{}: {state}{stale}{truncated}", job.spec.label())
}

fn draw_path(
    painter: &egui::Painter,
    view: &View,
    panel: Rect,
    rows: usize,
    cols: usize,
    path: &[Pos],
    zoom: f32,
) {
    if path.len() < 2 {
        return;
    }
    let points: Vec<Pos2> = path
        .iter()
        .map(|&p| view.cell_center(panel, rows, cols, p))
        .collect();
    let width = (zoom * 0.4).clamp(2.5, 8.0);
    painter.line(points, Stroke::new(width, PATH_COLOUR));
}

/// JPS's jump points as small discs (a few dozen on a whole map, too few
/// cells to see in the picture): closed ones filled, open ones ringed.
fn draw_jump_points(
    painter: &egui::Painter,
    view: &View,
    panel: Rect,
    (rows, cols): (usize, usize),
    cursor: &Cursor,
    job: &JobState,
    zoom: f32,
) {
    let points = cursor.generated(&job.record);
    // Beyond a few thousand, discs would hide the map: the picture shows them.
    if points.len() > 4000 {
        return;
    }
    let Layer::Marks(marks) = &cursor.layer else {
        return;
    };
    let radius = (zoom * 0.45).clamp(2.5, 8.0);
    for &c in points {
        let p = (c as usize / cols, c as usize % cols);
        let at = view.cell_center(panel, rows, cols, p);
        if marks.get(c as usize) == Some(&CLOSED) {
            painter.circle(at, radius, CLOSED_COLOUR, Stroke::new(1.0, Color32::BLACK));
        } else {
            painter.circle_stroke(at, radius, Stroke::new(1.5, JUMP_POINT_OPEN_COLOUR));
        }
    }
}

/// Start, goal and stops as discs of at least a few points.
fn draw_markers(
    painter: &egui::Painter,
    view: &View,
    panel: Rect,
    rows: usize,
    cols: usize,
    markers: &[(Pos, Cell)],
    zoom: f32,
) {
    let radius = (zoom * 0.6).clamp(5.0, 14.0);
    for &(p, kind) in markers {
        let c = view.cell_center(panel, rows, cols, p);
        painter.circle(
            c,
            radius,
            cell_colour(kind),
            Stroke::new(1.5, Color32::WHITE),
        );
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_brush_outline(
    painter: &egui::Painter,
    view: &View,
    panel: Rect,
    rows: usize,
    cols: usize,
    (r, c): Pos,
    size: usize,
    zoom: f32,
) {
    let half = (size.max(1) - 1) / 2;
    let (r0, c0) = (r.saturating_sub(half), c.saturating_sub(half));
    let min = view.cell_center(panel, rows, cols, (r0, c0)) - Vec2::splat(zoom / 2.0);
    let side = (size as f32 * zoom).max(6.0);
    let rect = Rect::from_min_size(min, Vec2::splat(side));
    painter.rect_stroke(
        rect,
        0.0,
        Stroke::new(1.0, Color32::from_rgb(255, 120, 0)),
        egui::StrokeKind::Outside,
    );
}
