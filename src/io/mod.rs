//! File formats: reading any supported map (detected by content), and saving
//! atomically (a temporary file in the same folder, fsync, rename).
//!
//! | format | read | write |
//! |---|---|---|
//! | the study's `.map` (CSV of 0..4) | yes | yes |
//! | MovingAI `.map` / `.scen` | yes | no |
//! | ROS map_server YAML + PGM (P5, P2), or a bare PGM | yes | no |
//! | PNG | yes (dark = obstacle) | yes (with a result overlay) |
//! | tomstar terrain map (map, costs, clearance, inflation) | yes | yes |

pub mod edits;
pub mod image;
pub mod movingai;
pub mod ros;
pub mod study;
pub mod terrain;

use crate::map::Map;
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A parse error inside a file, with its 1-based line and column where they apply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError {
    /// `(line, column)`, 1-based, or `None` when it concerns the whole file.
    pub at: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

impl ParseError {
    /// An error at a line and column.
    pub fn at(line: usize, col: usize, message: impl Into<String>) -> ParseError {
        ParseError {
            at: Some((line, col)),
            message: message.into(),
        }
    }

    /// An error about the whole file.
    pub fn whole(message: impl Into<String>) -> ParseError {
        ParseError {
            at: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((l, c)) => write!(f, "{l}:{c}: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for ParseError {}

/// Why a file could not be read or written. Its message names the file.
#[derive(Debug, Error)]
pub enum FileError {
    /// The operating system refused.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The content is not a valid map: "file:line:col: msg", or "file: msg"
    /// when it concerns the whole file.
    #[error("{}:{}{error}", path.display(), if error.at.is_some() { "" } else { " " })]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where and what.
        error: ParseError,
    },
}

impl FileError {
    pub(crate) fn parse(path: &Path, error: ParseError) -> FileError {
        FileError::Parse {
            path: path.to_path_buf(),
            error,
        }
    }
}

/// The formats this tool reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The study's CSV `.map`.
    Study,
    /// A MovingAI map.
    MovingAi,
    /// A ROS map_server YAML (with its image).
    RosYaml,
    /// A bare PGM.
    Pgm,
    /// A PNG picture.
    Png,
    /// A tomstar terrain map ([`terrain`]).
    Terrain,
}

/// Options for reading occupancy images.
#[derive(Debug, Clone, Copy)]
pub struct ReadOptions {
    /// Treat unknown cells of ROS maps as free (default: obstacles).
    pub unknown_free: bool,
    /// PNG luminance below which a pixel is an obstacle.
    pub png_threshold: u8,
    /// ROS maps: grey levels between the free and occupied thresholds become
    /// free cells with costs rising linearly from 1 to this (see [`ros::to_map_with`]).
    pub grey_costs: Option<f32>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            unknown_free: false,
            png_threshold: 128,
            grey_costs: None,
        }
    }
}

/// Detects the format from content (falling back on nothing: unknown text is
/// read as the study's format, whose errors then say what is wrong).
pub fn detect(bytes: &[u8]) -> Format {
    if image::looks_like_png(bytes) {
        Format::Png
    } else if terrain::looks_like_terrain(bytes) {
        Format::Terrain
    } else if ros::looks_like_pgm(bytes) {
        Format::Pgm
    } else if movingai::looks_like_map(bytes) {
        Format::MovingAi
    } else if ros::looks_like_yaml(bytes) {
        Format::RosYaml
    } else {
        Format::Study
    }
}

/// [`detect`] for the file `path`: text that is no other format but sits in
/// a `.yaml` or `.yml` file is a ROS map YAML (whose errors then say which
/// key is missing), not the study's format.
pub fn detect_for(path: &Path, bytes: &[u8]) -> Format {
    match detect(bytes) {
        Format::Study
            if path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml")
            }) =>
        {
            Format::RosYaml
        }
        f => f,
    }
}

/// Reads a map file of any supported format.
pub fn read_map(path: &Path, opts: ReadOptions) -> Result<Map, FileError> {
    parse_map(path, &read_bytes(path)?, opts)
}

/// A file's bytes; the error names the file.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    std::fs::read(path).map_err(|source| FileError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses the bytes of the map file `path` (any supported format, by
/// [`detect`]); a ROS YAML's image is read beside `path`. For callers that
/// look at the bytes first, as the CLI does to refuse options a format
/// does not take.
pub fn parse_map(path: &Path, bytes: &[u8], opts: ReadOptions) -> Result<Map, FileError> {
    // A UTF-8 byte order mark (as some Windows editors write) starts a text
    // file, not its first line.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match detect_for(path, bytes) {
        Format::Study => study::parse(bytes).map_err(|e| FileError::parse(path, e)),
        Format::Terrain => terrain::parse(bytes).map_err(|e| FileError::parse(path, e)),
        Format::MovingAi => movingai::parse_map(bytes).map_err(|e| FileError::parse(path, e)),
        Format::Png => {
            image::parse_png(bytes, opts.png_threshold).map_err(|e| FileError::parse(path, e))
        }
        Format::Pgm => {
            let img = ros::parse_pgm(bytes).map_err(|e| FileError::parse(path, e))?;
            let meta = ros::RosMeta {
                image: String::new(),
                resolution: 0.05,
                origin: [0.0; 3],
                negate: false,
                occupied_thresh: 0.65,
                free_thresh: 0.196,
            };
            Ok(ros::to_map_with(
                &img,
                &meta,
                opts.unknown_free,
                opts.grey_costs,
            ))
        }
        Format::RosYaml => {
            let meta = ros::parse_yaml(bytes).map_err(|e| FileError::parse(path, e))?;
            let image = path.parent().unwrap_or(Path::new(".")).join(&meta.image);
            // The error names the YAML that names the image.
            let img_bytes = std::fs::read(&image).map_err(|e| FileError::Io {
                path: path.to_path_buf(),
                source: std::io::Error::new(
                    e.kind(),
                    // The path as resolved beside the YAML, when it differs
                    // from the name the YAML gives.
                    if image.as_os_str() == std::ffi::OsStr::new(&meta.image) {
                        format!("its image '{}': {e}", meta.image)
                    } else {
                        format!("its image '{}' ({}): {e}", meta.image, image.display())
                    },
                ),
            })?;
            let img = ros::parse_pgm(&img_bytes).map_err(|e| FileError::parse(&image, e))?;
            Ok(ros::to_map_with(
                &img,
                &meta,
                opts.unknown_free,
                opts.grey_costs,
            ))
        }
    }
}

/// The world frame of a map file's bytes, where the format has one: a ROS
/// YAML's resolution and origin (map_server's convention, see
/// [`crate::world`]). `rows` is the map's.
pub fn world_frame(bytes: &[u8], rows: usize) -> Option<crate::world::WorldFrame> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match detect(bytes) {
        Format::RosYaml => ros::parse_yaml(bytes)
            .ok()
            .map(|m| crate::world::WorldFrame::new(m.resolution, m.origin, rows)),
        _ => None,
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder,
/// fsync, then rename over the target. A failure never damages an old file.
///
/// A symbolic link is followed: the file it points to is replaced and the link
/// stays. A target that is not a regular file (a pipe, `/dev/stdout`, a
/// terminal) is written straight into, as a stream: renaming over it would
/// put a file where the device or pipe was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let err = |source| FileError::Io {
        path: path.to_path_buf(),
        source,
    };
    let resolved;
    let path = match std::fs::metadata(path) {
        Ok(meta) if !meta.is_file() && !meta.is_dir() => {
            let write = || -> std::io::Result<()> {
                let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
                f.write_all(bytes)?;
                f.flush()
            };
            return write().map_err(err);
        }
        Ok(meta) if meta.is_file() => {
            // Through any chain of links to the real file (and its folder,
            // where the temporary file must live for the rename to be atomic).
            resolved = std::fs::canonicalize(path).map_err(err)?;
            resolved.as_path()
        }
        _ => path,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "map".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        if let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all(); // best effort: not every platform syncs folders
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// Reads a costs CSV for `map` ([`terrain::parse_costs`]); errors name the file.
pub fn read_costs(path: &Path, map: &Map) -> Result<Vec<f32>, FileError> {
    let bytes = std::fs::read(path).map_err(|source| FileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    terrain::parse_costs(&bytes, map, 1).map_err(|e| FileError::parse(path, e))
}

/// Saves a map: PNG when the name ends in `.png`; otherwise the study's
/// format, or the terrain map format when the map has costs, clearance or
/// inflation (which the study's format cannot hold).
pub fn save_map(path: &Path, map: &Map) -> Result<(), FileError> {
    let is = |ext: &str| {
        path.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case(ext))
    };
    let bytes = if is("png") {
        image::write_map_png(map).map_err(|e| FileError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        })?
    } else if map.terrain().is_plain() && !is("tmap") {
        study::write(map)
    } else {
        // A `.tmap` name asks for the terrain format even on plain ground.
        terrain::write(map)
    };
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Cell;

    #[test]
    fn errors_name_the_file() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let p = dir.join("bad.map");
        std::fs::write(&p, "0,0\n0,9\n").unwrap();
        let e = read_map(&p, ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("bad.map:2:3: value 9 is outside 0..4"), "{e}");
        let e = read_map(&dir.join("missing.map"), ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.map"), "{e}");
    }

    #[test]
    fn atomic_save_replaces_and_keeps_on_failure() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let p = dir.join("m.map");
        let mut m = Map::reset(3, 4);
        m.set((1, 1), Cell::Obstacle);
        save_map(&p, &m).unwrap();
        assert_eq!(read_map(&p, ReadOptions::default()).unwrap(), m);
        // Saving into a folder that does not exist fails and leaves nothing behind.
        assert!(save_map(&dir.join("nope/x.map"), &m).is_err());
        let leftovers: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty());
        assert_eq!(read_map(&p, ReadOptions::default()).unwrap(), m);
    }

    /// A link is followed (the file it names is replaced, the link stays), and
    /// a device is written into, not replaced by a file.
    #[cfg(unix)]
    #[test]
    fn saving_through_a_link_or_into_a_device_keeps_them() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let real = dir.join("real.map");
        std::fs::write(&real, "old\n").unwrap();
        let link = dir.join("link.map");
        std::os::unix::fs::symlink("real.map", &link).unwrap();
        let m = Map::reset(3, 4);
        save_map(&link, &m).unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(read_map(&real, ReadOptions::default()).unwrap(), m);
        save_map(Path::new("/dev/null"), &m).unwrap();
        let null = std::fs::metadata("/dev/null").unwrap();
        assert!(!null.is_file(), "/dev/null was replaced by a file");
    }
}
