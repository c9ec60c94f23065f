//! `tomstar generate`: the map generators (an office floor plan, random
//! obstacles, a maze), written in any format `convert` writes.

use super::Failure;
use super::options::parse_size;
use anyhow::anyhow;
use std::path::PathBuf;
use tomstar::io;
use tomstar::map::Map;

/// What to generate.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(super) enum Kind {
    /// Rooms behind two-cell walls, doors 2-4 cells wide, rows of desks;
    /// start top-left, goal bottom-right.
    Office,
    /// Random obstacles of `--density`; start and goal in the corners.
    Random,
    /// A perfect maze with one-cell corridors.
    Maze,
}

/// Arguments of `tomstar generate`.
#[derive(clap::Args)]
pub(super) struct GenerateArgs {
    /// What to generate.
    kind: Kind,
    /// Output map (its extension picks the format, as in `convert`).
    output: PathBuf,
    /// Size as ROWSxCOLS (up to 8192x8192).
    #[arg(long, value_parser = parse_size)]
    size: (usize, usize),
    /// Seed of the generator (the same seed gives the same map).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Office: the smallest room side in cells (rooms are up to about twice it).
    #[arg(long, default_value_t = 60)]
    room: usize,
    /// Random: the share of obstacle cells, in [0, 1).
    #[arg(long, default_value_t = 0.2)]
    density: f64,
}

pub(super) fn exec(a: &GenerateArgs) -> Result<u8, Failure> {
    let (rows, cols) = a.size;
    Map::validate_size(rows, cols).map_err(|e| anyhow!("--size: {e}"))?;
    let map = match a.kind {
        Kind::Office => Map::office(rows, cols, a.room, a.seed),
        Kind::Random => {
            if !(0.0..1.0).contains(&a.density) {
                return Err(anyhow!("--density {}: give a share in [0, 1)", a.density).into());
            }
            Map::random(rows, cols, a.density, a.seed)
        }
        Kind::Maze => Map::maze(rows, cols, a.seed),
    };
    io::save_map(&a.output, &map)?;
    statusln!("wrote {} ({rows}x{cols})", a.output.display());
    Ok(0)
}
