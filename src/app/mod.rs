//! The map editor (egui/eframe). This file wires the parts together:
//!
//! - [`files`]: the document (map + file), load, save, file dialogs;
//! - [`editor`]: strokes and undo (no egui); [`session`] and [`replay`]: a
//!   run's jobs, records and replay positions (no egui; tests drive them);
//! - [`action`]: everything a user can ask for, carried out in one place;
//! - [`ui`]: the panels, each drawing and returning actions;
//! - [`settings`], [`examples`], [`screenshot`].
//!
//! Data flows one way: brush -> map edit -> job snapshot -> planner (on the
//! worker of `tomstar::run`) -> events -> session -> drawn frame.

pub mod action;
pub mod command;
pub mod editor;
pub mod examples;
pub mod figure;
pub mod files;
pub mod live;
#[cfg(test)]
mod reliability;
pub mod replay;
pub mod screenshot;
pub mod session;
pub mod settings;
#[cfg(test)]
mod tests;
pub mod ui;

use action::Action;
use files::{Document, FileDialogs};
use live::LiveMode;
use replay::Playback;
use screenshot::{FrameStats, Shot};
use session::{Level, Message, Session};
use settings::Settings;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use tomstar::map::Map;
use tomstar::planner::PlannerKind;
use ui::canvas::Canvas;
use ui::dialogs::Dialogs;
use ui::results::Tab;

/// The least time between frames while planners compute: under software GL
/// (Xvfb, llvmpipe) ten frames a second took a third of the planners' CPU on
/// this 2-core machine (TOM at 240x240 1.3-2x slower than `tomstar compare`);
/// two frames a second keep the progress visible (1.2-1.5x at 1 to 4 fps).
const COMPUTING_FRAME: std::time::Duration = std::time::Duration::from_millis(500);

/// How long `--go` waits after the first frame.
const GO_AT_START_DELAY: std::time::Duration = std::time::Duration::from_millis(700);

/// Arguments of `tomstar gui`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct GuiArgs {
    /// A map to open.
    pub map: Option<PathBuf>,
    /// Press Go at start. A scripted run (--go, --screenshot, --results, --figure) starts from the default settings, not the window's saved ones, and saves none; a map that cannot be opened or planned ends it with the error and exit status 2.
    #[arg(long)]
    pub go: bool,
    /// Planners for --go: comma-separated (dijkstra, euclidean, manhattan, octile, jps, theta, hybrid, tom, tom-seed, tom-euclidean).
    #[arg(long)]
    pub planners: Option<String>,
    /// Show one panel per planner.
    #[arg(long)]
    pub subplot: bool,
    /// Show results at once (no replay).
    #[arg(long)]
    pub quick: bool,
    /// Runs of each planner for --go, their times averaged (the Iterations slider, 1 to 50; not saved).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=50))]
    pub repeat: Option<u32>,
    /// Save a screenshot of the results here once the run has ended (the replay is not watched: it is skipped to its end), then exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Write a figure of the results here once the run has ended (as File > Export figure: SVG for .svg, else PNG), then exit.
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// Pixels per screen point of a PNG --figure (1 to 4).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub figure_scale: u32,
    /// Write the results table here (CSV, as `tomstar compare --format csv`) when the run has ended, then exit.
    #[arg(long)]
    pub results: Option<PathBuf>,
}

/// The editor application.
pub struct TomstarApp {
    /// The edited map and its file.
    pub doc: Document,
    /// Persisted settings.
    pub settings: Settings,
    /// The current or last run.
    pub session: Session,
    /// Map panels, view, textures.
    pub canvas: Canvas,
    /// The typed-path field.
    pub path_field: String,
    /// The status bar's message.
    pub message: Option<Message>,
    /// The open dialog.
    pub dialogs: Dialogs,
    files: FileDialogs,
    /// What to do once a save has succeeded (the unsaved-changes dialog's Save).
    after_save: Option<Action>,
    tab: Tab,
    frames: FrameStats,
    shot: Option<Shot>,
    go_at_start: bool,
    /// A scripted run (`gui --go`, `--results`, `--screenshot`, `--figure`):
    /// where its map cannot be opened or Go cannot start, the reason goes
    /// here and the window closes, and `run` reports it with exit status 2
    /// (a script must not get the default map's results, or wait forever).
    scripted: Option<std::sync::Arc<std::sync::Mutex<Option<String>>>>,
    /// A scripted run's start is still pending: its map being opened, or
    /// its first Go. Only then does a failure end it; later the user is
    /// editing in the window, and a Go that cannot start is a message.
    script_pending: bool,
    /// Set when the window may close.
    allow_close: bool,
    shown_title: Option<String>,
    last_tick: Option<Instant>,
    /// When the first frame was drawn.
    opened: Option<Instant>,
    /// The context, for the worker's wake-ups (set on the first frame).
    repaint: Option<egui::Context>,
    /// Live re-planning (Live and Drive modes).
    pub live: live::Live,
    /// The map generation Live last saw (a replaced map is a change).
    live_generation: u64,
    /// Whether Live was given the context's repaint for TOM's worker.
    live_woken: bool,
    /// The settings as storage held them and as the command line changed
    /// them (`tomstar gui --quick ...`): what [`Settings::persisted`] needs so
    /// that command-line options are never saved.
    launched_from: Option<(Settings, Settings)>,
}

impl TomstarApp {
    /// A new editor on the embedded default map.
    pub fn new(settings: Settings) -> TomstarApp {
        let map = tomstar::io::study::parse(examples::DEFAULT_MAP.as_bytes())
            .unwrap_or_else(|_| Map::reset(40, 40));
        let playback = Playback {
            playing: false,
            astar_pace: settings.astar_pace,
            tom_pace: settings.tom_pace,
        };
        TomstarApp {
            doc: Document::new(map, None),
            settings,
            session: Session::new(playback),
            canvas: Canvas::default(),
            path_field: String::new(),
            message: None,
            dialogs: Dialogs::default(),
            files: FileDialogs::default(),
            after_save: None,
            tab: Tab::Table,
            frames: FrameStats::default(),
            shot: None,
            go_at_start: false,
            scripted: None,
            script_pending: false,
            allow_close: false,
            shown_title: None,
            last_tick: None,
            repaint: None,
            opened: None,
            live: live::Live::default(),
            live_generation: 0,
            live_woken: false,
            launched_from: None,
        }
    }

    /// Opens a file at start (`tomstar gui MAP`); on error the default map
    /// stays (a scripted run ends with the error instead).
    pub fn open_at_start(&mut self, path: PathBuf) {
        self.load(path, 1);
        if let Some(m) = &self.message
            && m.level == Level::Error
        {
            let text = m.text.clone();
            self.fail_script(text);
        }
    }

    /// In a scripted run: records why it cannot go on and closes the window
    /// (the next frame); otherwise nothing (the message is in the status bar).
    fn fail_script(&mut self, reason: String) {
        if !self.script_pending {
            return;
        }
        if let Some(failure) = &self.scripted {
            if let Ok(mut f) = failure.lock() {
                f.get_or_insert(reason);
            }
            self.go_at_start = false;
            self.shot = None;
            self.allow_close = true;
        }
    }

    /// Whether planners are computing.
    pub fn running(&self) -> bool {
        self.session.running()
    }

    /// Whether the window redraws continuously: computing or replaying.
    pub fn busy(&self) -> bool {
        self.running() || self.session.playback.playing
    }

    /// Go: validates the map and starts the selected planners on a snapshot.
    pub fn go(&mut self) {
        if self.running() {
            return;
        }
        self.start_run();
        // The scripted start (if any) is over: from now on a failed Go is
        // the user's, a message in the status bar.
        self.script_pending = false;
    }

    /// [`TomstarApp::go`]'s work.
    fn start_run(&mut self) {
        let specs = self.settings.planners();
        if specs.is_empty() {
            let text = "select at least one planner (A* with a heuristic, or TopOpt)";
            self.message = Some(Message::warning(text));
            self.fail_script(text.to_string());
            return;
        }
        let problem = match self.doc.editor.map.problem() {
            Ok(p) if self.settings.stopover => p,
            Ok(p) => p.without_stops(),
            Err(e) => {
                let text = format!("cannot plan: {e}");
                self.message = Some(Message::error(text.clone()));
                let file = self
                    .doc
                    .path
                    .as_ref()
                    .map_or_else(|| "the map".to_string(), |f| f.display().to_string());
                self.fail_script(format!(
                    "{file}: {text} (give a map with a start and a goal, or use tomstar plan --far-apart)"
                ));
                return;
            }
        };
        let wake: Arc<dyn Fn() + Send + Sync> = match &self.repaint {
            Some(ctx) => {
                let ctx = ctx.clone();
                // At most about ten frames a second while the planners compute:
                // under software GL a frame costs CPU the planner would lose.
                Arc::new(move || ctx.request_repaint_after(COMPUTING_FRAME))
            }
            None => Arc::new(|| {}),
        };
        self.session.start(
            problem,
            specs,
            self.settings.iterations,
            self.settings.quick,
            wake,
        );
        self.session.source = Some(self.doc.editor.map.clone());
        self.message = Some(Message::info("running..."));
    }

    /// The whole window; kittest tests drive this directly.
    pub fn root_ui(&mut self, ui: &mut egui::Ui) {
        let t0 = Instant::now();
        let ctx = ui.ctx().clone();
        self.repaint = Some(ctx.clone());
        // Panel edges grab from a few points away (egui's default is a thin
        // line a drag easily misses, and then it lands on the map).
        if self.opened.is_none() {
            ctx.all_styles_mut(|s| s.interaction.resize_grab_radius_side = 6.0);
        }
        if let Some(m) = self.session.poll() {
            self.message = Some(m);
            self.finish_shot();
        }
        self.tick();
        self.live_frame(t0);
        let mut actions = self.shortcuts(&ctx);
        self.poll_file_dialogs();
        // `--go` presses Go once the window has settled: its first frames
        // (fonts, shaders; heavy under software GL) would otherwise compete
        // with the planners for the CPU and inflate their times.
        let opened = *self.opened.get_or_insert(t0);
        if self.go_at_start && t0.duration_since(opened) >= GO_AT_START_DELAY {
            self.go_at_start = false;
            actions.push(Action::Go);
        } else if self.go_at_start {
            ctx.request_repaint_after(GO_AT_START_DELAY);
        }
        egui::Panel::top("menu").show(ui, |ui| {
            ui::menu::ui(
                ui,
                &self.doc.editor,
                &self.settings,
                &mut self.path_field,
                &mut actions,
            );
        });
        egui::Panel::top("toolbar").show(ui, |ui| {
            ui::toolbar::ui(ui, &self.session, &mut self.settings, &mut actions);
        });
        // Two rows whatever the mode: switching Live or Drive on never
        // pushes the map down.
        let row = ui.spacing().interact_size.y + ui.spacing().item_spacing.y;
        egui::Panel::top("live")
            .exact_size(2.0 * row + 8.0)
            .show(ui, |ui| {
                if let Some(mode) = ui::live::ui(ui, &mut self.live) {
                    actions.push(Action::SetLiveMode(mode));
                }
            });
        egui::Panel::bottom("status").show(ui, |ui| {
            ui::status::ui(
                ui,
                &self.doc.editor.map,
                self.canvas.hovered,
                self.message.as_ref(),
                self.frames
                    .last_build
                    .map(|s| (s * 1e3, self.frames.slowest_recent().unwrap_or(s) * 1e3)),
            );
        });
        egui::Panel::left("controls")
            .resizable(true)
            .default_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    ui::controls::ui(
                        ui,
                        &mut self.settings,
                        &self.doc.editor.map,
                        &self.path_field,
                        &mut actions,
                    );
                });
            });
        egui::Panel::bottom("results")
            .resizable(true)
            .default_size(240.0)
            .min_size(80.0)
            .show(ui, |ui| {
                if let Some(text) = ui::results::ui(ui, &self.session, &self.live, &mut self.tab) {
                    self.message = Some(Message::info(text));
                }
            });
        egui::CentralPanel::default().show(ui, |ui| {
            self.canvas.ui(
                ui,
                &mut self.doc.editor,
                &self.session,
                &self.settings,
                &mut actions,
            );
        });
        actions.extend(self.dialogs.ui(&ctx));
        if !actions.is_empty() {
            // This frame was drawn before the actions ran (an undo, a redo, a
            // stroke, a new map): the next one shows what they did, also when
            // no pointer moves.
            ctx.request_repaint();
        }
        for a in actions {
            self.handle(a);
        }
        if self.running() {
            ctx.request_repaint_after(COMPUTING_FRAME);
        } else if self.session.playback.playing {
            // A replay advances with time.
            ctx.request_repaint();
        }
        if self.live.busy() {
            // A robot drives, or a change waits for its repair.
            ctx.request_repaint_after(std::time::Duration::from_millis(30));
        }
        self.frames.record(t0, self.busy());
    }

    /// Tells the live planner about edits since the last frame (the cells the
    /// canvas has not taken yet, or a replaced map), lets it repair or drive,
    /// and hands its overlay to the canvas.
    fn live_frame(&mut self, now: Instant) {
        // Live and Drive switch off on a map too big for them (chosen there,
        // or a big map opened while on), saying why: left on, they showed
        // "no path" for a map with one and waited for a plan never to come.
        let map = &self.doc.editor.map;
        let mode = if self.live.config.mode != LiveMode::Off
            && map.rows() * map.cols() > live::MAX_CELLS
        {
            self.message = Some(Message::warning(format!(
                "Live and Drive are off: {}x{} is over the {} cells they plan on",
                map.rows(),
                map.cols(),
                live::MAX_CELLS
            )));
            LiveMode::Off
        } else {
            self.live.config.mode
        };
        // The rules follow the editor's settings (a change plans afresh).
        self.live
            .set_mode(mode, self.settings.corners, self.settings.stopover);
        self.live.config.tom_params = self.settings.tom.clone();
        if let Some(ctx) = &self.repaint
            && !self.live_woken
        {
            let ctx = ctx.clone();
            self.live.set_wake(Arc::new(move || ctx.request_repaint()));
            self.live_woken = true;
        }
        let editor = &self.doc.editor;
        if !editor.changed.is_empty() || editor.generation != self.live_generation {
            self.live_generation = editor.generation;
            self.live.map_changed(now);
        }
        self.live.update(&self.doc.editor.map, now);
        self.canvas.live = ui::live::Overlay::of(&self.live);
    }

    /// Moves the replay by the time since the last frame.
    fn tick(&mut self) {
        let now = Instant::now();
        let dt = self
            .last_tick
            .map_or(0.0, |t| now.duration_since(t).as_secs_f64())
            // A long gap (the window was idle or hidden) is not playing time.
            .min(0.1);
        self.last_tick = Some(now);
        self.session.playback.astar_pace = self.settings.astar_pace;
        self.session.playback.tom_pace = self.settings.tom_pace;
        self.session.advance(dt);
    }

    /// The keyboard shortcuts. Enter runs the planners and Ctrl+Z undoes map
    /// edits unless a text field has the focus (it gets them: Enter ends the
    /// edit, Ctrl+Z undoes typing); Esc, Ctrl+O and Ctrl+S work everywhere.
    fn shortcuts(&mut self, ctx: &egui::Context) -> Vec<Action> {
        use command::{Command, Scope};
        use egui::Key;
        // Asked before `input_mut`: calling the context inside its closure
        // would take egui's lock twice and freeze the window.
        let typing = ctx.text_edit_focused();
        if !typing && ctx.input(|i| i.key_pressed(Key::Enter)) {
            // Enter is Go, not a click of whichever button was clicked last
            // (egui presses the focused widget on Enter).
            ctx.memory_mut(|m| {
                if let Some(id) = m.focused() {
                    m.surrender_focus(id);
                }
            });
        }
        let fired: Vec<Command> = ctx.input_mut(|i| {
            Command::ALL
                .into_iter()
                .filter(|c| !(typing && c.scope() == Scope::NotTyping))
                .filter(|c| {
                    c.shortcuts().iter().any(|s| match s.logical_key {
                        // Looked at, not taken: a dialog's Esc closes it, and
                        // Enter also ends a text edit.
                        Key::Enter | Key::Escape => i.key_pressed(s.logical_key),
                        _ => i.consume_shortcut(s),
                    })
                })
                .collect()
        });
        if self.dialogs.is_open() {
            // A modal dialog owns the keys (Esc closes it).
            return Vec::new();
        }
        // Ctrl+Shift+Z is Redo only (it would match Ctrl+Z too).
        let redo = fired.contains(&Command::Redo);
        fired
            .into_iter()
            .filter(|c| !(*c == Command::Undo && redo))
            .filter(|c| *c != Command::Cancel || self.running())
            .map(Command::action)
            .collect()
    }
}

impl eframe::App for TomstarApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // Closing with unsaved changes asks first.
        if ctx.input(|i| i.viewport().close_requested())
            && self.doc.editor.dirty()
            && !self.allow_close
            && self.shot.is_none()
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.handle(Action::Close);
        }
        if self.allow_close {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        // Only on change: a viewport command also requests a repaint, and an
        // idle editor should not redraw 60 times a second.
        let title = self.doc.title();
        if self.shown_title.as_deref() != Some(title.as_str()) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.shown_title = Some(title);
        }
        self.root_ui(ui);
        self.shot_step(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.scripted.is_some() {
            return;
        }
        let settings = match &self.launched_from {
            Some((stored, launched)) => self.settings.persisted(stored, launched),
            None => self.settings.clone(),
        };
        eframe::set_value(storage, eframe::APP_KEY, &settings);
    }
}

/// Opens the editor; returns the exit status.
pub fn run(args: GuiArgs) -> anyhow::Result<u8> {
    // Checked before a window opens: a bad list is a usage error (exit 2).
    let mut planner_choice = None;
    if let Some(list) = &args.planners {
        let mut s = Settings::default();
        s.select_planners(list).map_err(|e| anyhow::anyhow!(e))?;
        planner_choice = Some(list.clone());
    }
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        // A map that cannot be opened is the first thing to fix: say that
        // rather than the display (opened as the window would, no window).
        if let Some(p) = &args.map {
            let mut probe = TomstarApp::new(Settings::default());
            probe.load(p.clone(), 1);
            if let Some(m) = probe.message.filter(|m| m.level == Level::Error) {
                anyhow::bail!("{}", m.text);
            }
        }
        anyhow::bail!(
            "the editor needs an X11 display (DISPLAY is not set); under no display, run it with xvfb-run -a tomstar gui"
        );
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([640.0, 480.0])
            .with_title("tomstar"),
        ..Default::default()
    };
    let scripted =
        (args.go || args.screenshot.is_some() || args.results.is_some() || args.figure.is_some())
            .then(|| std::sync::Arc::new(std::sync::Mutex::new(None::<String>)));
    let failure = scripted.clone();
    let result = eframe::run_native(
        "tomstar",
        options,
        Box::new(move |cc| {
            // A scripted run starts from the defaults, as `tomstar compare`
            // does, not from what the window last saved (a corner rule
            // chosen there would change its table), and saves nothing.
            let mut settings: Settings = if scripted.is_some() {
                Settings::default()
            } else {
                cc.storage
                    .and_then(|s| eframe::get_value::<Settings>(s, eframe::APP_KEY))
                    .map(Settings::migrated)
                    .unwrap_or_default()
            };
            let stored = settings.clone();
            if args.subplot {
                settings.subplot = true;
            }
            if args.quick {
                settings.quick = true;
            }
            if let Some(n) = args.repeat {
                settings.iterations = n as usize;
            }
            if let Some(list) = &planner_choice {
                // Checked above.
                let _ = settings.select_planners(list);
            } else if args.go {
                // The study's pair.
                settings.select(PlannerKind::AStar, true);
                settings.heuristics = [false, false, false, true];
                settings.select(PlannerKind::Tom, true);
            }
            let launched = settings.clone();
            let mut app = TomstarApp::new(settings);
            app.launched_from = Some((stored, launched));
            app.script_pending = scripted.is_some();
            app.scripted = scripted;
            // The pictures and the table are of a run: they imply --go. Set
            // before the map is opened, so that a failed open clears them.
            app.go_at_start = args.go || app.scripted.is_some();
            if args.screenshot.is_some() || args.results.is_some() || args.figure.is_some() {
                app.shot = Some(Shot {
                    image: args.screenshot.clone(),
                    results: args.results.clone(),
                    figure: args.figure.clone().map(|f| (f, args.figure_scale)),
                    frames_after: 0,
                });
            }
            if let Some(p) = &args.map {
                app.open_at_start(p.clone());
            }
            Ok(Box::new(app))
        }),
    );
    result.map_err(|e| {
        // winit's message carries a source path; the reason is its last part.
        let full = e.to_string();
        let reason = full.rsplit(": ").next().unwrap_or(&full).to_string();
        let display = std::env::var("DISPLAY").unwrap_or_default();
        anyhow::anyhow!(
            "could not open the editor window on display '{display}' (an X11 display with OpenGL is needed): {reason}"
        )
    })?;
    if let Some(reason) = failure.and_then(|f| f.lock().ok().and_then(|mut f| f.take())) {
        anyhow::bail!(reason);
    }
    Ok(0)
}
