//! Command-line interface over the core library (clap at the edge, anyhow for
//! errors). As cargo's commands: one file per command, whose `exec` reads its
//! arguments and calls the library; the option groups several commands share
//! live in [`options`].

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;
use tomstar::io;

/// Prints to stdout: a closed pipe (`tomstar ... | head`) is not a panic and
/// not an error; any other failed write (a full disk, a file size limit) is
/// kept for [`main`], which reports it and exits 2 rather than leave a cut-off
/// result behind a status of success.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        $crate::cli::stdout_wrote(writeln!(std::io::stdout(), $($t)*));
    }};
}
/// Status lines (what was written where), notes and errors go to stderr, so
/// that a map written to `/dev/stdout` stays clean for the next program in a
/// pipe; a closed stderr (`2>&1 | head -n 1`) is not a panic, as it would be
/// with `eprintln!`.
macro_rules! statusln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}
/// As [`outln`], without the line's end.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        $crate::cli::stdout_wrote(write!(std::io::stdout(), $($t)*));
    }};
}

/// The first failed write to stdout other than a closed pipe.
static STDOUT_FAILURE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Keeps the first failure of a write to stdout that is not a closed pipe.
fn stdout_wrote(result: std::io::Result<()>) {
    if let Err(e) = result
        && e.kind() != std::io::ErrorKind::BrokenPipe
        && let Ok(mut first) = STDOUT_FAILURE.lock()
    {
        first.get_or_insert_with(|| e.to_string());
    }
}

/// The first failed write to stdout, once what is buffered has been flushed.
fn stdout_failure() -> Option<String> {
    use std::io::Write as _;
    stdout_wrote(std::io::stdout().flush());
    STDOUT_FAILURE.lock().ok().and_then(|f| f.clone())
}

/// The exit statuses of the commands that plan (`plan`, `compare`).
const EXIT_PLAN: &str = "Exit status:
  0  a path was found (compare: by at least one planner)
  1  no path exists (valid input: no free path connects start, stops and goal)
  2  bad input or usage, or stdout could not be written, with a one-line reason on stderr
  3  the planner failed although a path exists (TOM's field did not connect, or its numerics failed; compare: every row that ran failed)";
/// The exit statuses of the commands that write or run without a verdict.
const EXIT_DONE: &str = "Exit status:
  0  done
  2  bad input or usage, or stdout could not be written, with a one-line reason on stderr";
/// `scen`'s exit statuses.
const EXIT_SCEN: &str = "Exit status:
  0  every problem's length matched the scenario's optimum
  1  at least one did not (listed)
  2  bad input or usage (a bad scenario line names its file and line), or stdout could not be written";
/// The top-level summary.
const EXIT_ALL: &str = "Exit status: 0 found (or done), 1 no path exists, 2 bad input or usage (or stdout could not be written), 3 the planner failed although a path exists; each command's --help says which it uses.";

mod bench;
mod compare;
mod convert;
mod generate;
mod options;
mod plan;
mod refine;
mod replan;
mod scen;
mod values;

#[derive(Parser)]
#[command(
    name = "tomstar",
    version,
    about = "A lab for 2D robot path planning: A* versus the Topology Optimization Method.\nWithout a subcommand, opens the map editor.",
    after_help = EXIT_ALL
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Plan one path and print a summary (or one JSON object).
    #[command(after_help = EXIT_PLAN)]
    Plan(plan::PlanArgs),
    /// The study's results table for several planners.
    #[command(after_help = EXIT_PLAN)]
    Compare(compare::CompareArgs),
    /// Convert any readable map to the study's .map or to PNG (by OUT's extension).
    #[command(after_help = EXIT_DONE)]
    Convert(convert::ConvertArgs),
    /// Generate a map: an office floor plan, random obstacles or a maze.
    #[command(after_help = EXIT_DONE)]
    Generate(generate::GenerateArgs),
    /// Mesh refinement by an integer factor (as the study's editor), or coarsening.
    #[command(after_help = EXIT_DONE)]
    Refine(refine::RefineArgs),
    /// Run a MovingAI scenario file and check every optimal length.
    #[command(after_help = EXIT_SCEN)]
    Scen(scen::ScenArgs),
    /// Plan, then repair the path after each step of cell edits (D* Lite),
    /// beside A* from scratch on the same map.
    #[command(after_help = EXIT_DONE)]
    Replan(replan::ReplanArgs),
    /// Reproduce the study's tables (writes report.md, CSVs and plots).
    #[command(after_help = EXIT_DONE)]
    Bench(bench::BenchArgs),
    /// Open the map editor, optionally on a file.
    #[cfg(feature = "gui")]
    Gui(crate::app::GuiArgs),
    /// Open the map editor (not in this build: it was built without the
    /// cargo feature `gui`).
    #[cfg(not(feature = "gui"))]
    Gui {
        /// Whatever the editor would have read.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
        args: Vec<String>,
    },
}

/// An error that maps to an exit status.
struct Failure {
    status: u8,
    error: anyhow::Error,
}

impl From<io::FileError> for Failure {
    fn from(error: io::FileError) -> Self {
        Failure {
            status: 2,
            error: error.into(),
        }
    }
}

impl From<anyhow::Error> for Failure {
    fn from(error: anyhow::Error) -> Self {
        Failure { status: 2, error }
    }
}

/// Runs the CLI; never panics on user input.
pub fn main() -> ExitCode {
    // A value that looks like a negative number is a value (`--repeat -3`
    // is then told it is not a whole number of at least 1, not that `-3`
    // is an unknown flag).
    let command = Cli::command().mut_subcommands(|sub| {
        sub.mut_args(|a| {
            if a.get_action().takes_values() {
                a.allow_negative_numbers(true)
            } else {
                a
            }
        })
    });
    let parsed = command
        .clone()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                // --help, --version.
                stdout_wrote(e.print());
                if let Some(failure) = stdout_failure() {
                    statusln!("tomstar: stdout: {failure}");
                    return ExitCode::from(2);
                }
                return ExitCode::from(0);
            }
            // The subcommand given, for where to read more.
            let sub = std::env::args().nth(1).filter(|a| {
                command
                    .get_subcommands()
                    .any(|c| c.get_name() == a.as_str())
            });
            statusln!(
                "tomstar: {}",
                usage_line(&e.render().to_string(), sub.as_deref())
            );
            return ExitCode::from(2);
        }
    };
    let code = match run(cli) {
        Ok(code) => code,
        Err(f) => {
            statusln!("tomstar: {}", one_line(&f.error));
            f.status
        }
    };
    match stdout_failure() {
        Some(failure) => {
            statusln!("tomstar: stdout: {failure}");
            ExitCode::from(2)
        }
        None => ExitCode::from(code),
    }
}

/// A command-line error as one line: clap's message with its list of
/// possible values (or the missing arguments), without its usage block, and
/// where to read more.
fn usage_line(rendered: &str, sub: Option<&str>) -> String {
    let mut parts: Vec<&str> = Vec::new();
    let named = sub.map(|s| format!("tomstar {s}"));
    let more = named.as_deref().unwrap_or("tomstar");
    for line in rendered.lines().map(str::trim) {
        // Left out: clap's tips but one ("a similar argument exists:
        // '--factor'"), and its usage block and pointer to --help (`more`
        // comes from the arguments: the binary may go by another name).
        let tip = line.starts_with("tip:") && !line.contains("similar");
        if line.is_empty()
            || tip
            || line.starts_with("Usage: ")
            || line.starts_with("For more information")
        {
            continue;
        }
        parts.push(line.strip_prefix("error: ").unwrap_or(line));
    }
    let mut text = parts.join(" ");
    if text.ends_with(':') {
        text.pop();
    }
    // The standard library's words for a number that did not parse (clap
    // passes them on), as the options' own parsers say it.
    for (raw, plain) in [
        (
            "invalid digit found in string",
            "not a whole number of at least 0",
        ),
        (
            "cannot parse integer from empty string",
            "empty: give a whole number",
        ),
        ("number too large to fit in target type", "too large"),
        ("invalid float literal", "not a number"),
        (
            "cannot parse float from empty string",
            "empty: give a number",
        ),
    ] {
        text = text.replace(raw, plain);
    }
    format!("{text} (see {more} --help)")
}

/// The error and its causes on one line, each cause once (a file error's
/// message already ends with the OS error it wraps).
fn one_line(error: &anyhow::Error) -> String {
    let mut msg = error.to_string();
    for cause in error.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg += ": ";
            msg += &c;
        }
    }
    msg.replace('\n', " ")
}

fn run(cli: Cli) -> Result<u8, Failure> {
    match cli.command {
        #[cfg(feature = "gui")]
        None => crate::app::run(crate::app::GuiArgs::default()).map_err(Failure::from),
        #[cfg(feature = "gui")]
        Some(Command::Gui(args)) => crate::app::run(args).map_err(Failure::from),
        #[cfg(not(feature = "gui"))]
        None | Some(Command::Gui { .. }) => Err(Failure::from(anyhow::anyhow!(
            "this tomstar was built without the map editor (cargo feature `gui`); the other commands work, see tomstar --help"
        ))),
        Some(Command::Plan(args)) => plan::exec(&args),
        Some(Command::Compare(args)) => compare::exec(&args),
        Some(Command::Convert(args)) => convert::exec(&args),
        Some(Command::Refine(args)) => refine::exec(&args),
        Some(Command::Generate(args)) => generate::exec(&args),
        Some(Command::Scen(args)) => scen::exec(&args),
        Some(Command::Replan(args)) => replan::exec(&args),
        Some(Command::Bench(args)) => bench::exec(&args),
    }
}
