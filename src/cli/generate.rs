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
    /// Office: the smallest room side in cells, at least 12 (rooms are up to about twice it) [default: 60].
    #[arg(long)]
    room: Option<usize>,
    /// Random: the share of obstacle cells, in [0, 1) [default: 0.2].
    #[arg(long)]
    density: Option<f64>,
}

pub(super) fn exec(a: &GenerateArgs) -> Result<u8, Failure> {
    let (rows, cols) = a.size;
    Map::validate_size(rows, cols).map_err(|e| anyhow!("--size: {e}"))?;
    super::options::refuse_other_pictures(&a.output)?;
    // An option this kind does not read is refused, not ignored.
    let name = match a.kind {
        Kind::Office => "an office",
        Kind::Random => "a random map",
        Kind::Maze => "a maze",
    };
    let unread = match a.kind {
        Kind::Office => a.density.map(|_| "--density"),
        Kind::Random => a.room.map(|_| "--room"),
        Kind::Maze => a.room.map(|_| "--room").or(a.density.map(|_| "--density")),
    };
    if let Some(flag) = unread {
        return Err(anyhow!("{flag} does not apply to {name}").into());
    }
    let map = match a.kind {
        Kind::Office => {
            let room = a.room.unwrap_or(60);
            if room < Map::OFFICE_MIN_ROOM {
                return Err(anyhow!(
                    "--room {room}: a room needs at least {} cells a side (its desks keep an aisle from the walls)",
                    Map::OFFICE_MIN_ROOM
                )
                .into());
            }
            if Map::office_is_one_room(rows, cols, room) {
                statusln!(
                    "tomstar: note: --room {room} on {rows}x{cols} leaves one room (a split needs both halves at least {room} cells): give a smaller --room for more"
                );
            }
            Map::office(rows, cols, room, a.seed)
        }
        Kind::Random => {
            let density = a.density.unwrap_or(0.2);
            if !(0.0..1.0).contains(&density) {
                return Err(anyhow!("--density {density}: give a share in [0, 1)").into());
            }
            Map::random(rows, cols, density, a.seed)
        }
        Kind::Maze => Map::maze(rows, cols, a.seed),
    };
    // The help promises a start and a goal: a size too small for both is refused.
    if let Err(e) = map.problem() {
        return Err(anyhow!(
            "--size {rows}x{cols} is too small for {name} with a start and a goal ({e}): give a bigger size"
        )
        .into());
    }
    io::save_map(&a.output, &map)?;
    statusln!("wrote {} ({rows}x{cols})", a.output.display());
    Ok(0)
}
