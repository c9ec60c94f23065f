//! The document (the edited map and the file it belongs to), loading and
//! saving, and the desktop's file dialogs, which run off the UI thread.
//!
//! Saving never writes over a file silently: an untitled map asks where, and a
//! typed path that names another existing file asks first. Saves are atomic
//! (a temporary file renamed over the target), so a failed save leaves the old
//! file whole.

use super::TomstarApp;
use super::action::Action;
use super::editor::Editor;
use super::session::Message;
use super::settings::Settings;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};
use tomstar::map::Map;

/// The edited map and its file.
pub struct Document {
    /// The map with its history.
    pub editor: Editor,
    /// The file it was loaded from or last saved to (`None`: untitled).
    pub path: Option<PathBuf>,
}

impl Document {
    /// A document on a map.
    pub fn new(map: Map, path: Option<PathBuf>) -> Document {
        Document {
            editor: Editor::new(map, true),
            path,
        }
    }

    /// The window title: file name (or "untitled") and the unsaved marker.
    pub fn title(&self) -> String {
        let name = self
            .path
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or("untitled".to_string(), |n| n.to_string_lossy().into_owned());
        format!(
            "{}{name} - tomstar",
            if self.editor.dirty() { "* " } else { "" }
        )
    }
}

/// What a file dialog returned.
enum Picked {
    Open(Option<PathBuf>, usize),
    Save(Option<PathBuf>),
}

/// The desktop's file dialogs (rfd blocks, so each runs on its own thread).
#[derive(Default)]
pub struct FileDialogs {
    pending: Option<(Receiver<Picked>, Instant)>,
}

impl FileDialogs {
    /// Asks for a file to open, refined by `factor`.
    pub fn pick_open(&mut self, settings: &Settings, factor: usize) {
        let dir = settings.last_dir.clone();
        self.spawn(move || {
            let mut d = rfd::FileDialog::new()
                .add_filter("maps", &["map", "yaml", "yml", "pgm", "png"])
                .add_filter("all", &["*"]);
            if let Some(dir) = dir {
                d = d.set_directory(dir);
            }
            Picked::Open(d.pick_file(), factor)
        });
    }

    /// Asks where to save.
    pub fn pick_save(&mut self, settings: &Settings) {
        let dir = settings.last_dir.clone();
        self.spawn(move || {
            let mut d = rfd::FileDialog::new()
                .add_filter("study map", &["map"])
                .set_file_name("map.map");
            if let Some(dir) = dir {
                d = d.set_directory(dir);
            }
            Picked::Save(d.save_file())
        });
    }

    /// Whether a dialog is open (its answer has not come yet).
    #[cfg(test)]
    pub fn is_pending(&self) -> bool {
        self.pending.is_some()
    }

    fn spawn(&mut self, f: impl FnOnce() -> Picked + Send + 'static) {
        let (tx, rx) = channel();
        let _ = std::thread::Builder::new()
            .name("tomstar-file-dialog".into())
            .spawn(move || {
                let _ = tx.send(f());
            });
        self.pending = Some((rx, Instant::now()));
    }

    /// What a finished dialog asks for, or a message when it could not open.
    fn poll(&mut self) -> Option<Result<Action, Message>> {
        let (rx, since) = self.pending.as_ref()?;
        let picked = rx.try_recv().ok()?;
        // rfd returns at once where no desktop portal runs (Xvfb, bare X).
        let at_once = since.elapsed() < Duration::from_millis(500);
        self.pending = None;
        let none = || {
            Err(if at_once {
                Message::warning(
                    "no file dialog could open here (no desktop portal?): type a path in the Path field and press Open or Save as",
                )
            } else {
                Message::info("cancelled")
            })
        };
        Some(match picked {
            Picked::Open(Some(path), factor) => Ok(Action::Open { path, factor }),
            Picked::Save(Some(path)) => Ok(Action::SaveTo {
                path,
                confirmed: true,
            }),
            Picked::Open(None, _) | Picked::Save(None) => none(),
        })
    }
}

impl TomstarApp {
    /// Loads a file (any format), refined by `factor`; on error the map stays.
    pub fn load(&mut self, path: PathBuf, factor: usize) {
        let loaded = tomstar::io::read_map(&path, Default::default())
            .map_err(|e| e.to_string())
            .and_then(|m| {
                if factor > 1 {
                    m.refine(factor)
                        .map_err(|e| format!("{}: {e}", path.display()))
                } else {
                    Ok(m)
                }
            });
        match loaded {
            Ok(m) => {
                self.settings.last_dir = path.parent().map(|p| p.to_path_buf());
                let refined = factor > 1;
                let no_endpoints = m.problem().is_err();
                // A refined map is a new, untitled map that no file holds yet.
                let file = (!refined).then(|| path.clone());
                self.perform_replace(m, file, !refined);
                self.message = Some(if refined {
                    Message::info(format!(
                        "loaded {} refined by {factor} (untitled until saved)",
                        path.display()
                    ))
                } else if no_endpoints {
                    Message::warning(format!(
                        "loaded {}: paint a start and a goal, or use Map > Place start and goal far apart",
                        path.display()
                    ))
                } else {
                    Message::info(format!("loaded {}", path.display()))
                });
            }
            Err(e) => self.message = Some(Message::error(e)),
        }
    }

    fn perform_replace(&mut self, map: Map, path: Option<PathBuf>, saved: bool) {
        self.handle(Action::Discarding(Box::new(Action::Replace {
            map,
            path,
            saved,
        })));
    }

    /// Saves to a path (atomically); on error the old file is untouched.
    pub fn save_to(&mut self, path: PathBuf) {
        match tomstar::io::save_map(&path, &self.doc.editor.map) {
            Ok(()) => {
                self.doc.path = Some(path.clone());
                self.doc.editor.mark_saved();
                self.path_field = path.display().to_string();
                self.settings.last_dir = path.parent().map(|p| p.to_path_buf());
                self.message = Some(Message::info(format!("saved {}", path.display())));
                if let Some(a) = self.after_save.take() {
                    self.handle(a);
                }
            }
            Err(e) => {
                self.after_save = None;
                self.message = Some(Message::error(format!("not saved: {e}")));
            }
        }
    }

    /// Runs what a closed file dialog asked for.
    pub(super) fn poll_file_dialogs(&mut self) {
        match self.files.poll() {
            Some(Ok(a)) => self.handle(a),
            Some(Err(m)) => {
                self.after_save = None;
                self.message = Some(m);
            }
            None => {}
        }
    }
}
