//! The map editor (egui/eframe): the app struct owns the state; each panel is a
//! small `fn ..._ui(&mut self, ui)`. Data flows one way: brush -> map edit ->
//! job snapshot -> planners on worker threads -> progress events -> drawn frame.

mod canvas;
mod editor;
mod panels;
#[cfg(test)]
mod tests;

use canvas::{MapTexture, Overlay, View};
use editor::{Brush, Editor};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tomstar::compare::Row;
use tomstar::map::Map;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::tom::TomParams;
use tomstar::planner::{AStarParams, PlannerSpec};
use tomstar::run::{self, Animation, Event, Run};

/// The embedded default map: the study's case 2.
pub const DEFAULT_MAP: &str = include_str!("../../maps/ryu2_multipath.map");

/// The study's cases, compiled in for the Examples menu.
pub const EXAMPLES: [(&str, &str); 12] = [
    (
        "ryu1_symmetric",
        include_str!("../../maps/ryu1_symmetric.map"),
    ),
    (
        "ryu2_multipath",
        include_str!("../../maps/ryu2_multipath.map"),
    ),
    (
        "astar_challenge",
        include_str!("../../maps/astar_challenge.map"),
    ),
    ("maze", include_str!("../../maps/maze.map")),
    (
        "ryu1_stopover",
        include_str!("../../maps/ryu1_stopover.map"),
    ),
    (
        "ryu2_stopover",
        include_str!("../../maps/ryu2_stopover.map"),
    ),
    ("unreachable", include_str!("../../maps/unreachable.map")),
    (
        "ryu2_refined_80",
        include_str!("../../maps/ryu2_refined_80.map"),
    ),
    (
        "ryu2_refined_120",
        include_str!("../../maps/ryu2_refined_120.map"),
    ),
    (
        "ryu2_refined_160",
        include_str!("../../maps/ryu2_refined_160.map"),
    ),
    (
        "ryu2_refined_200",
        include_str!("../../maps/ryu2_refined_200.map"),
    ),
    (
        "ryu2_refined_240",
        include_str!("../../maps/ryu2_refined_240.map"),
    ),
];

/// Arguments of `tomstar gui`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct GuiArgs {
    /// A map to open.
    pub map: Option<PathBuf>,
    /// Press Go at start.
    #[arg(long)]
    pub go: bool,
    /// Planners for --go: comma-separated (dijkstra, euclidean, manhattan, octile, tom, tom-seed).
    #[arg(long)]
    pub planners: Option<String>,
    /// Show one panel per planner.
    #[arg(long)]
    pub subplot: bool,
    /// Save a screenshot of the window here when the run has finished, then exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
}

/// Settings kept between sessions (eframe storage).
#[derive(Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// A* selected.
    pub astar: bool,
    /// Which heuristics (Dijkstra, Straight line, Manhattan, Diagonal).
    pub heuristics: [bool; 4],
    /// TopOpt selected.
    pub topopt: bool,
    /// TOM parameters.
    pub tom: TomParams,
    /// The diagonal rule.
    pub corners: Corners,
    /// Runs per planner.
    pub iterations: usize,
    /// Only show results (no animation).
    pub quick: bool,
    /// One panel per planner.
    pub subplot: bool,
    /// Plan through stopovers (and show the Stop brush).
    pub stopover: bool,
    /// Snapshots per second while animating.
    pub speed: f64,
    /// The brush.
    pub brush: Brush,
    /// Brush size in cells.
    pub brush_size: usize,
    /// The last folder used.
    pub last_dir: Option<PathBuf>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            astar: true,
            heuristics: [false, false, false, true],
            topopt: true,
            tom: TomParams::default(),
            corners: Corners::Cut,
            iterations: 1,
            quick: false,
            subplot: true,
            stopover: false,
            speed: 30.0,
            brush: Brush::Obstacle,
            brush_size: 1,
            last_dir: None,
        }
    }
}

impl Settings {
    /// The selected planners, in the study's order.
    pub fn planners(&self) -> Vec<PlannerSpec> {
        let mut v = Vec::new();
        if self.astar {
            for (i, h) in Heuristic::ALL.iter().enumerate() {
                if self.heuristics[i] {
                    v.push(PlannerSpec::AStar(AStarParams {
                        heuristic: *h,
                        connectivity: Connectivity::Eight,
                        corners: self.corners,
                    }));
                }
            }
        }
        if self.topopt {
            v.push(PlannerSpec::Tom(self.tom.clone()));
        }
        v
    }
}

/// One planner's panel: its live overlay and, at the end, its result.
pub struct Job {
    /// The planner.
    pub spec: PlannerSpec,
    /// What is drawn over the map.
    pub overlay: Overlay,
    /// Redraw the texture.
    pub overlay_dirty: bool,
    /// The texture.
    pub texture: MapTexture,
    /// The result row, once finished.
    pub row: Option<Row>,
    /// An error, if the job failed.
    pub error: Option<String>,
    /// TOM: (iteration, objective, volume) so far.
    pub history: Vec<(f64, f64, f64)>,
    /// The map has been edited since the job started.
    pub stale: bool,
}

/// What a file dialog returned: the path (if any), whether it was a save, the
/// refinement factor for a load.
type FileChoice = (Option<PathBuf>, bool, usize);

/// An action waiting for "discard unsaved changes?".
#[derive(Clone)]
enum Pending {
    Load(PathBuf, usize),
    Replace(Map),
    Close,
}

/// An open dialog.
enum Dialog {
    None,
    NewMap {
        rows: usize,
        cols: usize,
    },
    Refine {
        factor: usize,
    },
    Random {
        rows: usize,
        cols: usize,
        density: f64,
        seed: u64,
    },
    Maze {
        rows: usize,
        cols: usize,
        seed: u64,
    },
    Discard(Pending),
}

/// The editor application.
pub struct TomstarApp {
    /// The edited map.
    pub editor: Editor,
    /// Persisted settings.
    pub settings: Settings,
    view: View,
    map_texture: MapTexture,
    map_generation: u64,
    /// Jobs of the current or last run.
    pub jobs: Vec<Job>,
    run: Option<Run>,
    run_started: Option<Instant>,
    /// The message line (errors, notes).
    pub message: Option<String>,
    /// The typed-path field.
    pub path_field: String,
    dialog: Dialog,
    selected: usize,
    status: String,
    file_rx: Option<(std::sync::mpsc::Receiver<FileChoice>, Instant)>,
    painting: bool,
    frame_times: Vec<f32>,
    screenshot: Option<(PathBuf, u32)>,
    go_at_start: bool,
    /// Set when the window may close.
    allow_close: bool,
    /// Frame time statistics for the status bar.
    last_frame: Option<Instant>,
    /// Where the first panel's map was drawn (tests aim at cells with it).
    pub last_map_rect: Option<egui::Rect>,
    /// While a run streams: (time spent building the frame, interval since the last frame), in s.
    pub run_frames: Vec<(f32, f32)>,
    shown_title: Option<String>,
}

impl TomstarApp {
    /// A new editor on the embedded default map.
    pub fn new(settings: Settings) -> TomstarApp {
        let map = tomstar::io::study::parse(DEFAULT_MAP.as_bytes())
            .unwrap_or_else(|_| Map::reset(10, 10));
        TomstarApp {
            editor: Editor::new(map, None),
            settings,
            view: View::default(),
            map_texture: MapTexture::new(),
            map_generation: u64::MAX,
            jobs: Vec::new(),
            run: None,
            run_started: None,
            message: None,
            path_field: String::new(),
            dialog: Dialog::None,
            selected: 0,
            status: String::new(),
            file_rx: None,
            painting: false,
            frame_times: Vec::new(),
            screenshot: None,
            go_at_start: false,
            allow_close: false,
            last_frame: None,
            last_map_rect: None,
            run_frames: Vec::new(),
            shown_title: None,
        }
    }

    /// Whether planners are running.
    pub fn running(&self) -> bool {
        self.run.is_some()
    }

    /// The window title (with the unsaved marker).
    pub fn title(&self) -> String {
        let name = self
            .editor
            .path
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or("untitled".to_string(), |n| n.to_string_lossy().into_owned());
        format!(
            "{}{} - tomstar",
            if self.editor.dirty { "* " } else { "" },
            name
        )
    }

    /// Loads a file (any format), refined by `factor`; on error the map stays.
    pub fn load_path(&mut self, path: PathBuf, factor: usize) {
        match tomstar::io::read_map(&path, Default::default()) {
            Ok(m) => {
                let m = if factor > 1 {
                    match m.refine(factor) {
                        Ok(r) => r,
                        Err(e) => {
                            self.message = Some(format!("{}: {e}", path.display()));
                            return;
                        }
                    }
                } else {
                    m
                };
                self.settings.last_dir = path.parent().map(|p| p.to_path_buf());
                self.editor.replace(m, Some(path.clone()), factor > 1);
                self.view = View::default();
                self.jobs.clear();
                self.message = Some(format!("loaded {}", path.display()));
            }
            Err(e) => self.message = Some(e.to_string()),
        }
    }

    /// Saves to a path (atomically); on error the old file is untouched.
    pub fn save_to(&mut self, path: PathBuf) {
        match tomstar::io::save_map(&path, &self.editor.map) {
            Ok(()) => {
                self.editor.path = Some(path.clone());
                self.editor.dirty = false;
                self.settings.last_dir = path.parent().map(|p| p.to_path_buf());
                self.message = Some(format!("saved {}", path.display()));
            }
            Err(e) => self.message = Some(format!("not saved: {e}")),
        }
    }

    /// Runs `action` now, or asks first if there are unsaved changes.
    fn guarded(&mut self, action: Pending) {
        if self.editor.dirty {
            self.dialog = Dialog::Discard(action);
        } else {
            self.perform(action);
        }
    }

    fn perform(&mut self, action: Pending) {
        match action {
            Pending::Load(p, f) => self.load_path(p, f),
            Pending::Replace(m) => {
                self.editor.replace(m, None, false);
                self.view = View::default();
                self.jobs.clear();
            }
            Pending::Close => self.allow_close = true,
        }
    }

    /// Go: validates the map and starts one job per selected planner.
    pub fn go(&mut self, ctx: &egui::Context) {
        if self.running() {
            return;
        }
        let specs = self.settings.planners();
        if specs.is_empty() {
            self.message =
                Some("select at least one planner (A* with a heuristic, or TopOpt)".into());
            return;
        }
        let map = self.editor.map.clone();
        let problem = match map.problem() {
            Ok(p) if self.settings.stopover => p,
            Ok(p) => p.without_stops(),
            Err(e) => {
                self.message = Some(format!("cannot plan: {e}"));
                return;
            }
        };
        let ctx2 = ctx.clone();
        let run = run::start(
            problem,
            specs.clone(),
            self.settings.iterations,
            Animation {
                animate: !self.settings.quick,
                snapshots_per_second: self.settings.speed,
            },
            Arc::new(move || ctx2.request_repaint()),
        );
        self.jobs = specs
            .into_iter()
            .map(|spec| Job {
                spec,
                overlay: Overlay::default(),
                overlay_dirty: true,
                texture: MapTexture::new(),
                row: None,
                error: None,
                history: Vec::new(),
                stale: false,
            })
            .collect();
        self.selected = self.selected.min(self.jobs.len().saturating_sub(1));
        self.run = Some(run);
        self.run_started = Some(Instant::now());
        self.message = Some("running...".into());
    }

    /// Cancels every job.
    pub fn cancel(&mut self) {
        if let Some(r) = &self.run {
            r.control.cancel();
            r.control.set_paused(false);
        }
    }

    /// Drains worker events within a small time budget (never blocks).
    fn drain(&mut self) {
        let Some(run) = &self.run else { return };
        let budget = Instant::now() + Duration::from_millis(4);
        while Instant::now() < budget {
            let Ok(ev) = run.events.try_recv() else { break };
            match ev {
                Event::AStar { job, marks } => {
                    if let Some(j) = self.jobs.get_mut(job) {
                        j.overlay.marks = Some(marks);
                        j.overlay_dirty = true;
                    }
                }
                Event::Tom {
                    job,
                    density,
                    objective,
                    volume,
                    ..
                } => {
                    if let Some(j) = self.jobs.get_mut(job) {
                        if !density.is_empty() {
                            j.overlay.density = Some(density);
                            j.overlay_dirty = true;
                        }
                        // Numbered across legs, so a stopover run plots as one curve.
                        let x = j.history.len() as f64 + 1.0;
                        j.history.push((x, objective, volume));
                    }
                }
                Event::Finished { job, outcome } => {
                    if let Some(j) = self.jobs.get_mut(job) {
                        match outcome {
                            Ok(done) => {
                                let (result, times_ms) = *done;
                                j.overlay.path = result.path.clone();
                                if let Some(t) = &result.tom
                                    && !t.density.is_empty()
                                {
                                    j.overlay.density = Some(t.density.clone());
                                }
                                j.overlay_dirty = true;
                                j.row = Some(Row::new(&j.spec, result, times_ms, None));
                            }
                            Err(e) => j.error = Some(e),
                        }
                    }
                }
            }
        }
        if self
            .jobs
            .iter()
            .all(|j| j.row.is_some() || j.error.is_some())
        {
            let cancelled = self
                .jobs
                .iter()
                .any(|j| j.error.as_deref() == Some("cancelled"));
            self.run = None;
            self.fill_optimal();
            let secs = self.run_started.map_or(0.0, |t| t.elapsed().as_secs_f64());
            self.message = Some(if cancelled {
                "cancelled".into()
            } else if let Some(e) = self.jobs.iter().find_map(|j| j.error.clone()) {
                format!("a planner failed: {e}")
            } else {
                format!("done in {secs:.2} s")
            });
        }
    }

    /// The optimal length for the gap column, from Dijkstra (computed once per run).
    fn fill_optimal(&mut self) {
        let Ok(problem) = self.editor.map.problem() else {
            return;
        };
        let problem = if self.settings.stopover {
            problem
        } else {
            problem.without_stops()
        };
        let opt =
            tomstar::compare::optimal_length(&problem, Connectivity::Eight, self.settings.corners);
        for j in &mut self.jobs {
            if let Some(r) = &mut j.row {
                r.optimal = opt;
            }
        }
    }

    /// The whole window; kittest tests drive this directly.
    pub fn root_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        if let Some(t) = self.last_frame.replace(now) {
            self.frame_times.push(now.duration_since(t).as_secs_f32());
            if self.frame_times.len() > 120 {
                self.frame_times.remove(0);
            }
        }
        self.drain();
        self.shortcuts(&ctx);
        self.dropped_files(&ctx);
        self.poll_file_dialog();
        if self.go_at_start {
            self.go_at_start = false;
            self.go(&ctx);
        }
        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::left("controls")
            .resizable(false)
            .exact_size(230.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls_ui(ui));
            });
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        egui::Panel::bottom("results")
            .resizable(true)
            .default_size(190.0)
            .show(ui, |ui| self.results_ui(ui));
        egui::CentralPanel::default().show(ui, |ui| self.canvas_ui(ui));
        self.dialog_ui(&ctx);
        if self.running() {
            ctx.request_repaint_after(Duration::from_millis(16));
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let (redo, undo, redo_y, open, save, enter, esc) = ctx.input_mut(|i| {
            (
                // Shift first: Ctrl+Z also matches Ctrl+Shift+Z logically.
                i.consume_shortcut(&KeyboardShortcut::new(
                    Modifiers::COMMAND | Modifiers::SHIFT,
                    Key::Z,
                )),
                i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Z)),
                i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Y)),
                i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::O)),
                i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::S)),
                i.key_pressed(Key::Enter) && !ctx.egui_wants_keyboard_input(),
                i.key_pressed(Key::Escape),
            )
        });
        if redo || redo_y {
            self.edit_redo();
        } else if undo {
            self.edit_undo();
        }
        if open {
            self.open_dialog(1);
        }
        if save {
            self.save();
        }
        if enter && matches!(self.dialog, Dialog::None) {
            self.go(ctx);
        }
        if esc {
            if self.running() {
                self.cancel();
            } else {
                self.dialog = Dialog::None;
            }
        }
    }

    /// Undo, marking results stale.
    pub fn edit_undo(&mut self) {
        if self.editor.undo() {
            self.mark_stale();
        }
    }

    /// Redo.
    pub fn edit_redo(&mut self) {
        if self.editor.redo() {
            self.mark_stale();
        }
    }

    fn mark_stale(&mut self) {
        // Textures follow the edit by themselves (partially for strokes).
        for j in &mut self.jobs {
            j.stale = true;
        }
    }

    fn dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if let Some(p) = dropped.into_iter().next() {
            self.guarded(Pending::Load(p, 1));
        }
    }

    /// Save (to the current file, or ask).
    pub fn save(&mut self) {
        match self.editor.path.clone() {
            Some(p) => self.save_to(p),
            None => self.save_dialog(),
        }
    }

    fn open_dialog(&mut self, factor: usize) {
        self.file_dialog(false, factor);
    }

    fn save_dialog(&mut self) {
        self.file_dialog(true, 1);
    }

    /// rfd blocks, so the dialog runs off the UI thread and reports on a channel.
    fn file_dialog(&mut self, save: bool, factor: usize) {
        let dir = self.settings.last_dir.clone();
        let (tx, rx) = std::sync::mpsc::channel();
        let _ = std::thread::Builder::new()
            .name("tomstar-file-dialog".into())
            .spawn(move || {
                let mut d = rfd::FileDialog::new();
                if let Some(dir) = dir {
                    d = d.set_directory(dir);
                }
                let picked = if save {
                    d.add_filter("study map", &["map"])
                        .add_filter("PNG", &["png"])
                        .set_file_name("map.map")
                        .save_file()
                } else {
                    d.add_filter("maps", &["map", "yaml", "yml", "pgm", "png"])
                        .add_filter("all", &["*"])
                        .pick_file()
                };
                let _ = tx.send((picked, save, factor));
            });
        self.file_rx = Some((rx, Instant::now()));
    }

    fn poll_file_dialog(&mut self) {
        let Some((rx, since)) = &self.file_rx else {
            return;
        };
        match rx.try_recv() {
            Ok((Some(p), true, _)) => {
                self.file_rx = None;
                self.save_to(p);
            }
            Ok((Some(p), false, f)) => {
                self.file_rx = None;
                self.guarded(Pending::Load(p, f));
            }
            Ok((None, _, _)) => {
                let quick = since.elapsed() < Duration::from_millis(500);
                self.file_rx = None;
                self.message = Some(if quick {
                    "no file dialog could open here (no desktop portal?): type a path in the field and press Open or Save".into()
                } else {
                    "cancelled".into()
                });
            }
            Err(_) => {}
        }
    }
}

impl eframe::App for TomstarApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // Closing with unsaved changes asks first.
        if ctx.input(|i| i.viewport().close_requested())
            && self.editor.dirty
            && !self.allow_close
            && self.screenshot.is_none()
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.dialog = Dialog::Discard(Pending::Close);
        }
        if self.allow_close {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        // Only on change: a viewport command also requests a repaint, and an
        // idle editor should not redraw 60 times a second.
        let title = self.title();
        if self.shown_title.as_deref() != Some(title.as_str()) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.shown_title = Some(title);
        }
        let t0 = Instant::now();
        let interval = self
            .last_frame
            .map_or(0.0, |t| t0.duration_since(t).as_secs_f32());
        let was_running = self.running();
        self.root_ui(ui);
        if was_running {
            self.run_frames.push((t0.elapsed().as_secs_f32(), interval));
        }
        self.screenshot_step(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.settings);
    }
}

impl TomstarApp {
    fn screenshot_step(&mut self, ctx: &egui::Context) {
        let busy = self.running()
            || !self
                .jobs
                .iter()
                .all(|j| j.row.is_some() || j.error.is_some());
        let Some((path, frames)) = &mut self.screenshot else {
            return;
        };
        if busy {
            ctx.request_repaint();
            return;
        }
        *frames += 1;
        ctx.request_repaint();
        if *frames == 5 {
            let path = path.clone();
            let stats = frame_stats(&self.run_frames);
            let ctx2 = ctx.clone();
            ctx.request_screenshot(move |image| {
                let [w, h] = image.size;
                let mut rgba = Vec::with_capacity(w * h * 4);
                for p in &image.pixels {
                    rgba.extend_from_slice(&p.to_srgba_unmultiplied());
                }
                let mut out = Vec::new();
                let ok = {
                    let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
                    enc.set_color(png::ColorType::Rgba);
                    enc.set_depth(png::BitDepth::Eight);
                    enc.write_header()
                        .and_then(|mut wr| wr.write_image_data(&rgba))
                        .is_ok()
                };
                if ok && let Err(e) = tomstar::io::write_atomic(&path, &out) {
                    eprintln!("tomstar: {e}");
                }
                eprintln!("{stats}");
                ctx2.send_viewport_cmd(egui::ViewportCommand::Close);
            });
        }
    }
}

/// A one-line summary of frame times while a run streamed.
pub fn frame_stats(frames: &[(f32, f32)]) -> String {
    if frames.is_empty() {
        return "frames while running: none".into();
    }
    let pct = |mut v: Vec<f32>, q: f64| {
        v.sort_by(f32::total_cmp);
        v[((v.len() - 1) as f64 * q) as usize] * 1e3
    };
    let build: Vec<f32> = frames.iter().map(|f| f.0).collect();
    let interval: Vec<f32> = frames.iter().skip(1).map(|f| f.1).collect();
    let mean = build.iter().sum::<f32>() / build.len() as f32 * 1e3;
    format!(
        "frames while running: {}; UI build time per frame mean {:.2} ms, p95 {:.2} ms, max {:.2} ms; frame interval median {:.1} ms, p95 {:.1} ms",
        frames.len(),
        mean,
        pct(build.clone(), 0.95),
        pct(build, 1.0),
        if interval.is_empty() {
            0.0
        } else {
            pct(interval.clone(), 0.5)
        },
        if interval.is_empty() {
            0.0
        } else {
            pct(interval, 0.95)
        },
    )
}

/// Opens the editor; returns the exit status.
pub fn run(args: GuiArgs) -> anyhow::Result<u8> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("tomstar"),
        ..Default::default()
    };
    let result = eframe::run_native(
        "tomstar",
        options,
        Box::new(move |cc| {
            let mut settings: Settings = cc
                .storage
                .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
                .unwrap_or_default();
            if args.subplot {
                settings.subplot = true;
            }
            if let Some(list) = &args.planners {
                apply_planner_list(&mut settings, list)?;
            } else if args.go {
                // The study's pair.
                settings.astar = true;
                settings.heuristics = [false, false, false, true];
                settings.topopt = true;
            }
            let mut app = TomstarApp::new(settings);
            if let Some(p) = &args.map {
                match tomstar::io::read_map(p, Default::default()) {
                    Ok(m) => {
                        app.editor = Editor::new(m, Some(p.clone()));
                        app.settings.stopover =
                            !app.editor.map.find(tomstar::map::Cell::Stopover).is_empty()
                                || app.settings.stopover;
                    }
                    Err(e) => app.message = Some(e.to_string()),
                }
            }
            app.go_at_start = args.go;
            app.screenshot = args.screenshot.clone().map(|p| (p, 0));
            Ok(Box::new(app))
        }),
    );
    result.map_err(|e| anyhow::anyhow!("could not open the editor window: {e}"))?;
    Ok(0)
}

fn apply_planner_list(
    settings: &mut Settings,
    list: &str,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let specs = tomstar::compare::parse_planners(list, AStarParams::default(), &settings.tom)?;
    settings.astar = false;
    settings.topopt = false;
    settings.heuristics = [false; 4];
    for s in specs {
        match s {
            PlannerSpec::AStar(a) => {
                settings.astar = true;
                if let Some(i) = Heuristic::ALL.iter().position(|h| *h == a.heuristic) {
                    settings.heuristics[i] = true;
                }
            }
            PlannerSpec::Tom(t) => {
                settings.topopt = true;
                settings.tom.mass = t.mass;
            }
        }
    }
    Ok(())
}
