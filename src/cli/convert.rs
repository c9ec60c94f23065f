//! `tomstar convert`: any readable map to another format (by the output's name).

use super::Failure;
use super::options::*;
use anyhow::anyhow;
use std::path::PathBuf;
use tomstar::io;
use tomstar::map::Cell;
use tomstar::planner::grid::{Connectivity, Corners};

/// Arguments of `tomstar convert`.
#[derive(clap::Args)]
pub(super) struct ConvertArgs {
    /// Input map.
    input: PathBuf,
    /// Output file (.png for a picture, anything else: the study's format,
    /// or the terrain map format when the map has costs, clearance or inflation).
    output: PathBuf,
    #[command(flatten)]
    map_input: MapInput,
    /// Coarsen by this factor first (start and goal are then placed on the result).
    #[arg(long)]
    coarsen: Option<usize>,
    /// The output format [default: by OUT's name: .png a map PNG, .tmap or a
    /// map with terrain the terrain format, else the study's].
    #[arg(long, value_enum)]
    to: Option<ToFormat>,
}

/// What `convert` writes.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ToFormat {
    /// The study's comma-separated cells (0 free, 1 obstacle, 2 stop, 3 start, 4 goal).
    Study,
    /// MovingAI's octile map (`.` `@` `S`), for `scen` and other tools; no start, goal or stops.
    Movingai,
    /// tomstar's terrain map (cells, costs, clearance, inflation).
    Tmap,
    /// A PNG of one pixel a cell that reads back as the same map.
    Png,
}

pub(super) fn exec(a: &ConvertArgs) -> Result<u8, Failure> {
    let (input, output) = (&a.input, &a.output);
    refuse_other_pictures(output)?;
    let (mut m, mut frame) = a.map_input.read(input)?;
    if let Some(k) = a.coarsen {
        frame = frame.map(|f| f.coarsened(k));
        m = m
            .coarsen_checked(k)
            .map_err(|e| anyhow!("{}: {e}", input.display()))?;
    }
    // No planner runs: the study's rule.
    m = a.map_input.place(
        m,
        input,
        (Connectivity::Eight, Corners::Cut),
        frame.as_ref(),
    )?;
    let bytes = match a.to {
        None => {
            io::save_map(output, &m)?;
            None
        }
        Some(ToFormat::Study) if !m.terrain().is_plain() => {
            return Err(anyhow!(
                "{}: the study's format holds no costs, clearance or inflation, and this map has them: use --to tmap",
                output.display()
            )
            .into());
        }
        Some(ToFormat::Study) => Some(io::study::write(&m)),
        Some(ToFormat::Tmap) => Some(io::terrain::write(&m)),
        Some(ToFormat::Png) => {
            Some(io::image::write_map_png(&m).map_err(|e| anyhow!("{}: {e}", output.display()))?)
        }
        Some(ToFormat::Movingai) => {
            let lost = m
                .cells()
                .iter()
                .filter(|c| !matches!(c, Cell::Free | Cell::Obstacle))
                .count();
            if lost > 0 {
                statusln!(
                    "tomstar: note: a MovingAI map holds no start, goal or stops: their {lost} cells are written passable ('.'); a .scen names the problems"
                );
            }
            Some(io::movingai::write(&m).map_err(|e| anyhow!("{}: {e}", output.display()))?)
        }
    };
    if let Some(bytes) = bytes {
        io::write_atomic(output, &bytes)?;
    }
    statusln!("wrote {} ({}x{})", output.display(), m.rows(), m.cols());
    Ok(0)
}
