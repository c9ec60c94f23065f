//! The `tomstar` binary: the map editor (no arguments, or `gui`) and the CLI.
//!
//! Exit status: 0 a path was found (or the command succeeded), 1 no path exists
//! (valid input), 2 bad input or usage, with a one-line reason on stderr, 3 the
//! planner failed although a path exists (TOM's field did not connect, or it
//! stopped before its field formed).

#[cfg(feature = "gui")]
mod app;
mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
