//! What the user asked for, from any panel, menu or shortcut: panels return
//! actions and [`TomstarApp::handle`] carries every one out, in one place.

use super::TomstarApp;
use super::session::Message;
use std::path::PathBuf;
use tomstar::map::{Cell, Map, Pos};

/// A dialog and the values typed into it.
#[derive(Debug, Clone)]
pub enum Dialog {
    /// New empty map of a size.
    NewMap {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// Load Mesh: a file (dialog or typed path) or the current map, refined.
    Refine {
        /// The refinement factor.
        factor: usize,
        /// A typed path.
        path: String,
    },
    /// A random obstacle map.
    Random {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Obstacle share, 0..0.6.
        density: f64,
        /// Generator seed.
        seed: u64,
    },
    /// A maze.
    Maze {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Generator seed.
        seed: u64,
    },
    /// The map has unsaved changes; this action would discard them.
    Unsaved {
        /// What waits.
        pending: Box<Action>,
        /// The document has a file to save to.
        titled: bool,
    },
    /// Saving would replace a file that is not the document's own.
    Overwrite(PathBuf),
    /// File > Export figure: where, and the PNG scale.
    Figure {
        /// A typed path.
        path: String,
        /// PNG pixels per screen point.
        scale: u32,
    },
}

/// One thing to do.
#[derive(Debug, Clone)]
pub enum Action {
    /// Start the selected planners on a snapshot of the map.
    Go,
    /// Stop the run.
    Cancel,
    /// Undo the last edit.
    Undo,
    /// Redo.
    Redo,
    /// A stroke begins at a cell: `cell` is what it paints.
    StrokeBegin {
        /// Where.
        at: Pos,
        /// What (Free for the eraser).
        cell: Cell,
        /// The brush size (used by Obstacle and Free).
        size: usize,
    },
    /// A terrain stroke begins at a cell: the cells under the brush get `cost`.
    TerrainStrokeBegin {
        /// Where.
        at: Pos,
        /// The cost painted (1 for the eraser).
        cost: f32,
        /// The brush size.
        size: usize,
    },
    /// Set the robot's clearance and inflation (one undo step).
    SetRobot {
        /// Radius in cells.
        clearance: f64,
        /// Soft costs near obstacles.
        inflation: Option<tomstar::terrain::Inflation>,
    },
    /// The stroke continues to a cell.
    StrokeTo(Pos),
    /// The stroke ends (one undo step).
    StrokeEnd,
    /// Open a file through the desktop's dialog, refined by a factor.
    OpenDialog {
        /// 1: as it is.
        factor: usize,
    },
    /// Open a file (asks first if there are unsaved changes).
    Open {
        /// The file.
        path: PathBuf,
        /// Mesh refinement factor (1: none).
        factor: usize,
    },
    /// Save to the document's file, or ask where when it has none.
    Save,
    /// Ask where to save.
    SaveAs,
    /// Save to a path; unless `confirmed`, asks before replacing a file that
    /// is not the document's own.
    SaveTo {
        /// The file.
        path: PathBuf,
        /// The user already chose to replace it (a save dialog asked).
        confirmed: bool,
    },
    /// Replace the map (New, Reset, examples, generators, refinement).
    Replace {
        /// The new map.
        map: Map,
        /// The file it belongs to (`None`: untitled).
        path: Option<PathBuf>,
        /// It needs no saving (fresh, or what its file holds).
        saved: bool,
    },
    /// Refine the current map by a factor (an untitled, unsaved map).
    RefineCurrent(usize),
    /// Save, then carry out an action (the unsaved-changes dialog's Save).
    SaveThen(Box<Action>),
    /// Put start and goal at the ends of the longest free route (for maps
    /// loaded without them, such as ROS maps).
    PlaceFarApart,
    /// Open a dialog.
    Show(Dialog),
    /// Carry out an action without asking about unsaved changes.
    Discarding(Box<Action>),
    /// Close the window.
    Close,
    /// Replay: play or pause.
    PlayPause,
    /// Replay: move A* by `expansions` and TOM by `iterations` (negative: back).
    Step {
        /// A* expansions.
        expansions: i64,
        /// TOM iterations.
        iterations: i64,
    },
    /// Replay: to `t` seconds of playing time.
    Seek(f64),
    /// Replay: every job to its end.
    ToEnd,
    /// Fit the map to the panels.
    Fit,
    /// Switch re-planning: Off, Live or Drive.
    SetLiveMode(super::live::LiveMode),
    /// Write the canvas as shown to a file: SVG for `.svg`, else PNG.
    ExportFigure {
        /// The file.
        path: PathBuf,
        /// PNG pixels per screen point, 1 to 4.
        scale: u32,
    },
    /// Zoom about the panel's centre.
    Zoom(f32),
}

impl Action {
    /// What a map-discarding action is about to do, for the unsaved-changes
    /// dialog ("Opening maps/x.map throws them away").
    pub fn what_discards(&self) -> String {
        match self {
            Action::Open { path, factor } if *factor > 1 => {
                format!("Opening {} refined by {factor}", path.display())
            }
            Action::Open { path, .. } => format!("Opening {}", path.display()),
            Action::Replace { path: Some(p), .. } => format!("Opening {}", p.display()),
            Action::Replace { .. } => "Replacing the map".to_string(),
            Action::Close => "Closing the window".to_string(),
            _ => "This".to_string(),
        }
    }

    /// Whether the action throws the current map away.
    fn discards_map(&self) -> bool {
        matches!(
            self,
            Action::Open { .. } | Action::Replace { .. } | Action::Close
        )
    }
}

impl TomstarApp {
    /// Writes the canvas as the last frame showed it (see [`super::figure`]).
    pub fn export_figure(&self, path: &std::path::Path, scale: u32) -> Result<(), String> {
        let figure = self
            .canvas
            .figure(&self.doc.editor.map, &self.session)
            .ok_or("nothing is drawn yet")?;
        super::figure::write(&figure, path, scale)
    }

    /// Carries out one action.
    pub fn handle(&mut self, action: Action) {
        if action.discards_map() && self.doc.editor.dirty() && !self.allow_close {
            let titled = self.doc.path.is_some();
            self.dialogs.open(Dialog::Unsaved {
                pending: Box::new(action),
                titled,
            });
            return;
        }
        match action {
            Action::Discarding(a) => self.perform(*a),
            other => self.perform(other),
        }
    }

    fn perform(&mut self, action: Action) {
        match action {
            Action::Go => self.go(),
            Action::Cancel => self.session.cancel(),
            Action::Undo => {
                if self.doc.editor.undo() {
                    self.session.restale(&self.doc.editor.map);
                }
            }
            Action::Redo => {
                if self.doc.editor.redo() {
                    self.session.restale(&self.doc.editor.map);
                }
            }
            Action::StrokeBegin { at, cell, size } => {
                self.doc.editor.begin_stroke(at, cell, size);
                if !self.doc.editor.changed.is_empty() {
                    self.session.mark_stale();
                }
            }
            Action::TerrainStrokeBegin { at, cost, size } => {
                self.doc.editor.begin_terrain_stroke(at, cost, size);
                if !self.doc.editor.changed.is_empty() {
                    self.session.mark_stale();
                }
            }
            Action::SetRobot {
                clearance,
                inflation,
            } => {
                if self.doc.editor.set_robot(clearance, inflation) {
                    self.session.mark_stale();
                }
            }
            Action::StrokeTo(at) => {
                self.doc.editor.stroke_to(at);
                if !self.doc.editor.changed.is_empty() {
                    self.session.mark_stale();
                }
            }
            Action::StrokeEnd => {
                let lost = self.doc.editor.end_stroke();
                if !lost.is_empty() {
                    let names: Vec<&str> = lost
                        .iter()
                        .map(|c| if *c == Cell::Start { "start" } else { "goal" })
                        .collect();
                    self.message = Some(Message::warning(format!(
                        "painted over the {}: place it again with its brush (Ctrl+Z takes the stroke back)",
                        names.join(" and the ")
                    )));
                }
            }
            Action::OpenDialog { factor } => self.files.pick_open(&self.settings, factor),
            Action::Open { path, factor } => {
                if factor > 1 {
                    self.settings.refine_factor = factor;
                }
                self.load(path, factor);
            }
            Action::RefineCurrent(factor) => match self.doc.editor.map.refine(factor) {
                Ok(map) => {
                    self.settings.refine_factor = factor;
                    // The old map stays one undo step away: nothing to ask.
                    self.perform(Action::Replace {
                        map,
                        path: None,
                        saved: false,
                    });
                }
                Err(e) => self.message = Some(Message::error(e.to_string())),
            },
            Action::SaveThen(next) => {
                self.after_save = Some(Action::Discarding(next));
                self.perform(Action::Save);
            }
            Action::Save => match self.doc.path.clone() {
                Some(p) => self.save_to(p),
                None => self.files.pick_save(&self.settings),
            },
            Action::SaveAs => self.files.pick_save(&self.settings),
            Action::SaveTo { path, confirmed } => {
                let own = self.doc.path.as_deref() == Some(path.as_path());
                if !own && !confirmed && path.exists() {
                    self.dialogs.open(Dialog::Overwrite(path));
                } else {
                    self.save_to(path);
                }
            }
            Action::Replace { map, path, saved } => {
                self.settings.stopover |= !map.find(Cell::Stopover).is_empty();
                self.path_field = path
                    .as_ref()
                    .map_or(String::new(), |p| p.display().to_string());
                self.doc.path = path;
                self.doc.editor.replace(map, saved);
                // What the bar said was about the map just replaced.
                self.message = None;
                self.canvas.view = Default::default();
                self.session.clear();
            }
            Action::PlaceFarApart => {
                // Under the strictest rule of the planners ticked, so that a
                // no-cut or 4-connected planner is not left at an end it
                // cannot leave (cells meeting only at a corner).
                let rules = tomstar::bench::realmap::strictest_rules(
                    self.settings
                        .planners()
                        .iter()
                        .map(tomstar::planner::PlannerSpec::rules),
                );
                let stops = self.doc.editor.map.find(Cell::Stopover);
                match tomstar::bench::realmap::place_far_apart_under(&self.doc.editor.map, rules) {
                    Some(mut m) => {
                        // The placement clears every special cell; the stops
                        // go back where they were, unless start or goal now
                        // stands there.
                        let lost = stops
                            .iter()
                            .filter(|&&p| {
                                let free = m.get(p) == Some(Cell::Free);
                                if free {
                                    m.set(p, Cell::Stopover);
                                }
                                !free
                            })
                            .count();
                        self.doc.editor.replace(m, false);
                        self.session.mark_stale();
                        let kept = stops.len() - lost;
                        let text = match (kept, lost) {
                            (0, 0) => String::new(),
                            (k, 0) => format!("; the {k} stop(s) kept"),
                            (k, l) => format!(
                                "; {k} stop(s) kept, {l} removed: the start or the goal took its cell"
                            ),
                        };
                        self.message = Some(Message::info(format!(
                            "start and goal placed at the ends of the longest free route{text}"
                        )));
                    }
                    None => {
                        self.message = Some(Message::error(
                            "no free region large enough for a start and a goal",
                        ))
                    }
                }
            }
            Action::Show(d) => self.dialogs.open(d),
            Action::Discarding(a) => self.perform(*a),
            Action::Close => self.allow_close = true,
            Action::PlayPause => {
                let at_end = self.session.time() >= self.session.duration();
                if !self.session.playback.playing && at_end {
                    self.session.seek_time(0.0);
                }
                self.session.playback.playing = !self.session.playback.playing;
            }
            Action::Step {
                expansions,
                iterations,
            } => self.session.step(expansions, iterations),
            Action::Seek(t) => {
                self.session.playback.playing = false;
                self.session.seek_time(t);
            }
            Action::ToEnd => {
                self.session.playback.playing = false;
                self.session.skip_to_end();
            }
            Action::Fit => self.canvas.view = Default::default(),
            Action::SetLiveMode(mode) => {
                self.live
                    .set_mode(mode, self.settings.corners, self.settings.stopover)
            }
            Action::ExportFigure { path, scale } => {
                self.message = Some(match self.export_figure(&path, scale) {
                    Ok(()) => Message::info(format!("figure written to {}", path.display())),
                    Err(e) => Message::error(format!("no figure written: {e}")),
                });
            }
            Action::Zoom(f) => self.canvas.zoom_centre(&self.doc.editor.map, f),
        }
    }
}
