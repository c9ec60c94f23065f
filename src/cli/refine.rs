//! `tomstar refine`: the study's mesh refinement, or its reverse.

use super::Failure;
use anyhow::anyhow;
use std::path::PathBuf;
use tomstar::io::{self, ReadOptions};

/// Arguments of `tomstar refine`.
#[derive(clap::Args)]
#[command(group = clap::ArgGroup::new("how").required(true).multiple(false))]
pub(super) struct RefineArgs {
    /// Input map.
    input: PathBuf,
    /// Output map.
    output: PathBuf,
    /// Refinement factor k: obstacles become k x k blocks.
    #[arg(long, group = "how")]
    factor: Option<usize>,
    /// Coarsening factor k: a block is an obstacle if any cell is; a side
    /// that k does not divide keeps its last partial block as a block (40 by
    /// 3 gives 14); start, goal and stops keep their block, and two of them
    /// in one block are refused (exit 2) rather than one lost.
    #[arg(long, group = "how")]
    coarsen: Option<usize>,
}

pub(super) fn exec(a: &RefineArgs) -> Result<u8, Failure> {
    // A bad factor is the option's fault, not the map's: said before reading it.
    for (flag, k) in [("--factor", a.factor), ("--coarsen", a.coarsen)] {
        if k == Some(0) {
            return Err(anyhow!("{flag} 0: the factor must be at least 1").into());
        }
    }
    let m = io::read_map(&a.input, ReadOptions::default())?;
    let out = match (a.factor, a.coarsen) {
        (Some(k), _) => m.refine(k),
        (None, Some(k)) => m.coarsen_checked(k),
        (None, None) => return Err(anyhow!("give --factor K or --coarsen K").into()),
    }
    .map_err(|e| anyhow!("{}: {e}", a.input.display()))?;
    io::save_map(&a.output, &out)?;
    statusln!(
        "wrote {} ({}x{})",
        a.output.display(),
        out.rows(),
        out.cols()
    );
    Ok(0)
}
