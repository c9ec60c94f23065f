//! The library's enums as clap reads them. Each enum is defined once, in the
//! library, which stays free of clap (the Python package links it without
//! the CLI); [`Lib`] is a thin wrapper that spells its variants with the
//! library's own names (`Corners::name`, `Heuristic::name`, ...), so the
//! command line, `--help` and the JSON never disagree.

use clap::ValueEnum;
use clap::builder::PossibleValue;
use tomstar::bench::ScenPlanner;
use tomstar::planner::grid::Corners;
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::tom::MassMode;
use tomstar::planner::{LinearSolver, PlannerKind};
use tomstar::table::Format;

/// A library value as a command-line value (`--corners no-cut` is
/// `Lib(Corners::NoCut)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Lib<T>(pub(super) T);

/// `ValueEnum` for `Lib<$t>`: every variant, with its name, aliases and help.
/// The `match` has no catch-all, so a variant added to the library does not
/// compile here until it has a spelling.
macro_rules! lib_value_enum {
    ($t:ty { $($v:path => $name:expr $(, alias $alias:literal)* ; $help:literal)* }) => {
        impl ValueEnum for Lib<$t> {
            fn value_variants<'a>() -> &'a [Self] {
                &[$(Lib($v)),*]
            }
            fn to_possible_value(&self) -> Option<PossibleValue> {
                Some(match self.0 {
                    $($v => PossibleValue::new($name).help($help)$(.alias($alias))*,)*
                })
            }
        }
    };
}

lib_value_enum!(Corners {
    Corners::Cut => Corners::Cut.name(); "a diagonal step needs only its target free (the study's rule)"
    Corners::NoCut => Corners::NoCut.name(); "a diagonal step needs both side cells free (MovingAI's rule)"
});

lib_value_enum!(Heuristic {
    Heuristic::Dijkstra => Heuristic::Dijkstra.name(), alias "zero"; "Zero: Dijkstra's algorithm"
    Heuristic::Euclidean => Heuristic::Euclidean.name(), alias "straight", alias "straight-line"; "Straight-line distance"
    Heuristic::Manhattan => Heuristic::Manhattan.name(); "|dr| + |dc| (not admissible 8-connected)"
    Heuristic::Octile => Heuristic::Octile.name(), alias "diagonal"; "Octile distance (the study's \"Diagonal\")"
});

lib_value_enum!(MassMode {
    MassMode::Auto => MassMode::Auto.name(); "geodesic distance, insulating obstacles, mass continuation"
    MassMode::Seed => MassMode::Seed.name(); "the study's code exactly (Euclidean distance, obstacles conduct at 0.001)"
    MassMode::Euclidean => MassMode::Euclidean.name(); "as seed, the distance between element centres"
});

lib_value_enum!(LinearSolver {
    LinearSolver::Auto => LinearSolver::Auto.name(); "multigrid CG, or direct where most of the map is walled off"
    LinearSolver::Direct => LinearSolver::Direct.name(); "a sparse Cholesky factorisation every iteration"
    LinearSolver::Recycled => LinearSolver::Recycled.name(); "CG preconditioned by the last Cholesky factor"
    LinearSolver::Mg => LinearSolver::Mg.name(); "multigrid-preconditioned CG"
});

lib_value_enum!(PlannerKind {
    PlannerKind::AStar => PlannerKind::AStar.name(); "A* (Dijkstra with --heuristic dijkstra)"
    PlannerKind::Tom => PlannerKind::Tom.name(), alias "topopt"; "The Topology Optimization Method (also: topopt, the study's name)"
    PlannerKind::Jps => PlannerKind::Jps.name(); "Jump Point Search (8-connected, no corner cutting; A*'s optimal lengths)"
    PlannerKind::Theta => PlannerKind::Theta.name(), alias "theta*"; "Lazy Theta*: any-angle waypoints (8-connected, no corner cutting; also: theta*)"
    PlannerKind::Hybrid => PlannerKind::Hybrid.name(); "TOM's corridor, then A* in it (complete; --connectivity and --corners apply)"
});

lib_value_enum!(ScenPlanner {
    ScenPlanner::AStar => ScenPlanner::AStar.name(); "A* with the octile heuristic"
    ScenPlanner::Jps => ScenPlanner::Jps.name(); "Jump Point Search"
});

lib_value_enum!(Format {
    Format::Table => "table"; "aligned text"
    Format::Csv => "csv"; "comma-separated values with a header"
    Format::Json => "json"; "JSON records"
    Format::Markdown => "markdown"; "a Markdown table"
});

#[cfg(test)]
mod tests {
    use super::*;

    /// Every variant reads back from its own name (clap's parser, as the
    /// command line does), and the names are the library's.
    #[test]
    fn names_round_trip() {
        fn check<T: Copy + PartialEq + std::fmt::Debug>()
        where
            Lib<T>: ValueEnum,
        {
            for v in Lib::<T>::value_variants() {
                let name = v.to_possible_value().map(|p| p.get_name().to_string());
                let name = name.unwrap_or_default();
                assert_eq!(Lib::<T>::from_str(&name, false).ok(), Some(*v), "{name}");
            }
        }
        check::<Corners>();
        check::<Heuristic>();
        check::<MassMode>();
        check::<LinearSolver>();
        check::<PlannerKind>();
        check::<Format>();
        check::<ScenPlanner>();
        assert_eq!(
            Lib::<Heuristic>::from_str("diagonal", false).ok(),
            Some(Lib(Heuristic::Octile))
        );
        assert_eq!(
            Lib::<Corners>::from_str("no-cut", false).ok(),
            Some(Lib(Corners::NoCut))
        );
    }
}
