//! One leg as a planner sees it: the leg ([`Leg`]), what the planner found
//! ([`LegOutcome`]), the one trait every planner implements ([`LegPlanner`])
//! and the one wording of a failure ([`Failure`]). The driver that runs the
//! legs is [`super::legs`], above the searches; this file sits below them.

use super::grid::Grid;
use super::heuristic::Heuristic;
use super::{Observer, PlanError, PlanResult, PlannerKind};
use crate::map::{Pos, Problem};

/// One leg handed to a planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Leg {
    /// Which leg, from 0, in visiting order.
    pub index: usize,
    /// Where it starts.
    pub from: Pos,
    /// Where it ends.
    pub to: Pos,
}

/// What a planner found on one leg.
#[derive(Debug, Clone, PartialEq)]
pub struct LegOutcome {
    /// The leg's cells, `from` first and `to` last; `None` when the planner
    /// found no path.
    pub path: Option<Vec<Pos>>,
    /// The path's length (ignored when there is no path).
    pub length: f64,
    /// The planner's work on the leg: nodes expanded (A*), iterations (TOM).
    pub work: u64,
    /// For a planner that may fail where a path exists: what it reached.
    pub detail: Option<String>,
}

/// A planner as the driver sees it: something that plans one leg at a time
/// and then adds its own numbers to the result.
pub trait LegPlanner {
    /// Which planner this is (the result's `planner`).
    fn kind(&self) -> PlannerKind;

    /// The heuristic, for planners that have one.
    fn heuristic(&self) -> Option<Heuristic> {
        None
    }

    /// Whether the lengths are guaranteed optimal on the grid.
    fn admissible(&self) -> bool {
        false
    }

    /// Whether the planner finds a path whenever one exists (A*, Dijkstra,
    /// JPS). For an incomplete planner (TOM) the driver first checks every leg
    /// for a free path, so that "no path exists" and "the planner failed" are
    /// told apart.
    fn complete(&self) -> bool;

    /// Plans one leg on `grid`.
    fn plan_leg<O: Observer + ?Sized>(
        &mut self,
        problem: &Problem,
        grid: &Grid,
        leg: Leg,
        observer: &mut O,
    ) -> Result<LegOutcome, PlanError>;

    /// Adds the planner's own fields to the finished result (counters, reports).
    fn finish(self, result: &mut PlanResult);
}

/// Why a plan found no path: one wording per failure, whatever the planner.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// No free path connects two points of the problem: no planner can succeed.
    Unreachable {
        /// Where the unreachable leg starts.
        from: Pos,
        /// The point that cannot be reached.
        to: Pos,
    },
    /// A point of the problem lies where the robot's clearance does not let
    /// it stand (within its radius of an obstacle): no planner can succeed.
    Cleared {
        /// The point.
        at: Pos,
    },
    /// A free path exists, but the planner did not find it.
    PlannerFailed {
        /// Where the leg starts.
        from: Pos,
        /// Where it ends.
        to: Pos,
        /// The planner's account of it.
        detail: String,
    },
}

impl Failure {
    /// The sentence for the result's `message`.
    pub fn message(&self, problem: &Problem) -> String {
        let name = |p: Pos| {
            if p == problem.start {
                format!("start {p:?}")
            } else if p == problem.goal {
                format!("goal {p:?}")
            } else {
                format!("stopover {p:?}")
            }
        };
        match self {
            Failure::Unreachable { from, to } => {
                if problem.stops.is_empty() {
                    "no free path connects start and goal".into()
                } else {
                    format!("no free path connects {} and {}", name(*from), name(*to))
                }
            }
            Failure::Cleared { at } => {
                // As given, but a huge one in a few digits, not 300.
                let r = problem.map.terrain().clearance;
                let r = if r < 1e6 {
                    format!("{r}")
                } else {
                    format!("{r:.3e}")
                };
                format!(
                    "the {} lies within the clearance {r} of an obstacle: the robot cannot stand there",
                    name(*at),
                )
            }
            Failure::PlannerFailed { from, to, detail } => format!(
                "the planner found no path from {} to {} although a free path exists ({detail})",
                name(*from),
                name(*to)
            ),
        }
    }
}
