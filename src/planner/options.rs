//! Which planner reads which option: the one table the CLI's `plan` and
//! `compare`, and the editor's `--planners`, decide with. An option that no
//! chosen planner reads is refused ([`refuse_unread`]), never ignored.
//!
//! ```
//! use tomstar::planner::options::{PlanOption, Reading, reading};
//! use tomstar::planner::{PlannerSpec, TomParams, MassMode};
//!
//! let seed = PlannerSpec::Tom(TomParams { mass: MassMode::Seed, ..TomParams::default() });
//! // The seed mode's Mmin comes from its own formula: --mass-factor is not read.
//! assert!(matches!(reading(&seed, &[], PlanOption::MassFactor), Reading::Ignores(_)));
//! assert_eq!(reading(&seed, &[], PlanOption::MaxIter), Reading::Reads);
//! ```

use super::PlannerSpec;
use super::grid::{Connectivity, Corners};
use super::tom::MassMode;

/// A planner setting given on a command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlanOption {
    /// `--heuristic`: A*'s heuristic.
    Heuristic,
    /// `--connectivity`: 8- or 4-connected moves.
    Connectivity,
    /// `--corners`: the diagonal rule of 8-connected moves.
    Corners,
    /// `--mmin`: TOM's mass bound.
    Mmin,
    /// `--mass`: how TOM chooses its mass bound.
    Mass,
    /// `--mass-factor`: TOM auto's first mass bound over the geodesic distance.
    MassFactor,
    /// `--max-iter`: TOM's iteration cap.
    MaxIter,
    /// `--solver`: TOM's linear solver.
    Solver,
}

impl PlanOption {
    /// Every option, in the order the CLI's help lists them.
    pub const ALL: [PlanOption; 8] = [
        PlanOption::Heuristic,
        PlanOption::Connectivity,
        PlanOption::Corners,
        PlanOption::Mmin,
        PlanOption::Mass,
        PlanOption::MassFactor,
        PlanOption::MaxIter,
        PlanOption::Solver,
    ];

    /// The command-line flag.
    pub fn flag(self) -> &'static str {
        match self {
            PlanOption::Heuristic => "--heuristic",
            PlanOption::Connectivity => "--connectivity",
            PlanOption::Corners => "--corners",
            PlanOption::Mmin => "--mmin",
            PlanOption::Mass => "--mass",
            PlanOption::MassFactor => "--mass-factor",
            PlanOption::MaxIter => "--max-iter",
            PlanOption::Solver => "--solver",
        }
    }
}

/// Whether a planner reads an option.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// It plans with the value given.
    Reads,
    /// It always plans with this value (the option's command-line spelling),
    /// for this reason: giving that value is accepted, another is refused.
    Fixed(&'static str, &'static str),
    /// It does not read the option; why, as the end of a sentence.
    Ignores(&'static str),
}

/// Whether the planner `spec` reads `option`. `named` lists the settings the
/// planner's name already fixes (in `compare`, `tom-seed` fixes `--mass`,
/// `dijkstra` the heuristic); `spec` holds the settings after every option
/// was applied, so that a setting other options switch off is not read
/// (`--corners` on 4-connected moves, `--mass-factor` outside auto mass or
/// beside `--mmin`).
pub fn reading(spec: &PlannerSpec, named: &[PlanOption], option: PlanOption) -> Reading {
    use PlanOption as O;
    if named.contains(&option) {
        return Reading::Ignores("the planner's name fixes it");
    }
    const TOM_ONLY: &str = "it applies to TOM only";
    const TOM_MOVES: &str = "TOM plans 8-connected with corner cutting (the study's rule)";
    const NO_CUT: &str = "JPS and Theta* plan 8-connected without corner cutting (MovingAI's rule, the only one their pruning and line of sight are correct under)";
    const NO_DIAGONALS: &str = "4-connected moves have no diagonals to cut";
    const OWN_HEURISTIC: &str = "it uses its own (JPS octile, Theta* Euclidean, the hybrid octile 8-connected or Manhattan 4-connected)";
    let corners = |connectivity: Connectivity| {
        if connectivity == Connectivity::Four {
            Reading::Ignores(NO_DIAGONALS)
        } else {
            Reading::Reads
        }
    };
    match (spec, option) {
        (PlannerSpec::AStar(_), O::Heuristic | O::Connectivity) => Reading::Reads,
        (PlannerSpec::AStar(p), O::Corners) => corners(p.connectivity),
        (PlannerSpec::AStar(_), _) => Reading::Ignores(TOM_ONLY),
        (PlannerSpec::Hybrid(_), O::Connectivity) => Reading::Reads,
        (PlannerSpec::Hybrid(p), O::Corners) => corners(p.connectivity),
        (PlannerSpec::Hybrid(_), O::Heuristic) => Reading::Ignores(OWN_HEURISTIC),
        (PlannerSpec::Hybrid(_), _) => Reading::Ignores(
            "the hybrid runs TOM with its own settings (a few iterations, a generous mass)",
        ),
        (PlannerSpec::Jps | PlannerSpec::Theta, O::Connectivity) => Reading::Fixed("8", NO_CUT),
        (PlannerSpec::Jps | PlannerSpec::Theta, O::Corners) => Reading::Fixed("no-cut", NO_CUT),
        (PlannerSpec::Jps | PlannerSpec::Theta, O::Heuristic) => Reading::Ignores(OWN_HEURISTIC),
        (PlannerSpec::Jps | PlannerSpec::Theta, _) => Reading::Ignores(TOM_ONLY),
        (PlannerSpec::Tom(_), O::Connectivity) => Reading::Fixed("8", TOM_MOVES),
        (PlannerSpec::Tom(_), O::Corners) => Reading::Fixed("cut", TOM_MOVES),
        (PlannerSpec::Tom(_), O::Heuristic) => {
            Reading::Ignores("TOM searches no graph: its path is its material field's")
        }
        (PlannerSpec::Tom(p), O::MassFactor) => {
            if p.mass != MassMode::Auto {
                Reading::Ignores(
                    "only auto mass starts from the geodesic distance (seed and euclidean have their own formula)",
                )
            } else if p.mmin.is_some() {
                Reading::Ignores("--mmin gives the mass bound itself")
            } else {
                Reading::Reads
            }
        }
        (PlannerSpec::Tom(_), O::Mmin | O::Mass | O::MaxIter | O::Solver) => Reading::Reads,
    }
}

/// A planner as chosen (by name in a list, or by `--planner`): its settings
/// and the options its name fixes.
#[derive(Debug, Clone, PartialEq)]
pub struct Chosen {
    /// The planner and its settings.
    pub spec: PlannerSpec,
    /// The settings its name fixes (see [`reading`]).
    pub named: &'static [PlanOption],
}

impl Chosen {
    /// A planner whose name fixes nothing.
    pub fn new(spec: PlannerSpec) -> Chosen {
        Chosen { spec, named: &[] }
    }
}

/// Refuses the first option in `given` (each with its value as written)
/// that no planner in `chosen` reads: a one-line reason naming the flag.
/// A planner that always plans with the given value counts as reading it
/// (`--corners no-cut` with JPS).
pub fn refuse_unread(chosen: &[Chosen], given: &[(PlanOption, String)]) -> Result<(), String> {
    for (option, value) in given {
        let readings: Vec<(Reading, &Chosen)> = chosen
            .iter()
            .map(|c| (reading(&c.spec, c.named, *option), c))
            .collect();
        let read = readings.iter().any(|(r, _)| match r {
            Reading::Reads => true,
            Reading::Fixed(v, _) => v == value,
            Reading::Ignores(_) => false,
        });
        if read {
            continue;
        }
        let flag = option.flag();
        // The first planner's reason speaks for the sentence.
        let why = match readings.first() {
            Some((Reading::Fixed(v, why), c)) => {
                format!("{} always plans with {flag} {v}: {why}", c.spec.label())
            }
            Some((Reading::Ignores(why), c)) => {
                format!("{} does not read it: {why}", c.spec.label())
            }
            _ => "no planner runs".to_string(),
        };
        return Err(format!(
            "{flag} {value} is read by none of the planners that run ({}): {why}",
            chosen
                .iter()
                .map(|c| c.spec.label())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(())
}

/// The rules a spec's JSON reports: the corner rule only where there are
/// diagonals (`None` 4-connected).
pub fn reported_rules(spec: &PlannerSpec) -> (Connectivity, Option<Corners>) {
    let (c, k) = spec.rules();
    (c, (c == Connectivity::Eight).then_some(k))
}
