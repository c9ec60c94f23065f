//! What the editor remembers between sessions (eframe storage), and the
//! planner choice it turns into jobs.

use super::editor::Brush;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::hybrid::HybridParams;
use tomstar::planner::tom::TomParams;
use tomstar::planner::{AStarParams, PlannerSpec};

/// Settings kept between sessions.
#[derive(Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// A* selected.
    pub astar: bool,
    /// Which heuristics are ticked, in [`Heuristic::ALL`] order (Dijkstra,
    /// Straight line, Manhattan, Diagonal).
    pub heuristics: [bool; 4],
    /// Jump Point Search selected (8-connected, no corner cutting).
    pub jps: bool,
    /// Lazy Theta* selected (any-angle, no corner cutting).
    pub theta: bool,
    /// The hybrid TOM -> A* planner selected.
    pub hybrid: bool,
    /// TopOpt selected.
    pub topopt: bool,
    /// TOM's parameters (mass mode, Mmin, nc, rmin, ...).
    pub tom: TomParams,
    /// A*'s diagonal rule (the study cuts corners).
    pub corners: Corners,
    /// Runs per planner; the table shows mean, min and max time.
    pub iterations: usize,
    /// Show results at once instead of replaying the run.
    pub quick: bool,
    /// One panel per planner instead of one panel with a selector.
    pub subplot: bool,
    /// Plan through stopovers (and offer the Stop brush).
    pub stopover: bool,
    /// Replay pace of A*: expansions per second.
    pub astar_pace: f64,
    /// Replay pace of TOM: iterations per second.
    pub tom_pace: f64,
    /// The brush of the left mouse button.
    pub brush: Brush,
    /// Brush size in cells (Obstacle, Free and Terrain).
    pub brush_size: usize,
    /// The cost the Terrain brush paints (>= 1).
    pub terrain_cost: f32,
    /// The folder of the last file dialog.
    pub last_dir: Option<PathBuf>,
    /// The refinement factor Load Mesh asked for last.
    pub refine_factor: usize,
}

/// Replay paces that make the study's 40x40 cases take 2 to 4 seconds
/// (A* Diagonal expands 773 cells on case 2, TOM iterates about 35 times).
pub const DEFAULT_ASTAR_PACE: f64 = 300.0;
/// See [`DEFAULT_ASTAR_PACE`].
pub const DEFAULT_TOM_PACE: f64 = 12.0;

impl Default for Settings {
    fn default() -> Self {
        Settings {
            astar: true,
            heuristics: [false, false, false, true],
            jps: false,
            theta: false,
            hybrid: false,
            topopt: true,
            tom: TomParams::default(),
            corners: Corners::Cut,
            iterations: 1,
            quick: false,
            subplot: true,
            stopover: false,
            astar_pace: DEFAULT_ASTAR_PACE,
            tom_pace: DEFAULT_TOM_PACE,
            brush: Brush::Obstacle,
            brush_size: 1,
            terrain_cost: 5.0,
            last_dir: None,
            refine_factor: 2,
        }
    }
}

impl Settings {
    /// The selected planners, in the study's order (A* heuristics, then TOM),
    /// JPS, Theta* and the hybrid between them.
    pub fn planners(&self) -> Vec<PlannerSpec> {
        let mut v = Vec::new();
        if self.astar {
            for (i, h) in Heuristic::ALL.iter().enumerate() {
                if self.heuristics[i] {
                    v.push(PlannerSpec::AStar(self.astar_params(*h)));
                }
            }
        }
        if self.jps {
            v.push(PlannerSpec::Jps);
        }
        if self.theta {
            v.push(PlannerSpec::Theta);
        }
        if self.hybrid {
            v.push(PlannerSpec::Hybrid(HybridParams {
                corners: self.corners,
                ..HybridParams::default()
            }));
        }
        if self.topopt {
            v.push(PlannerSpec::Tom(self.tom.clone()));
        }
        v
    }

    /// A*'s rules with a heuristic: 8-connected, the chosen corner rule.
    pub fn astar_params(&self, heuristic: Heuristic) -> AStarParams {
        AStarParams {
            heuristic,
            connectivity: Connectivity::Eight,
            corners: self.corners,
        }
    }

    /// What to store at the end of a session started with command-line
    /// options: `self` (the settings now), except that a setting the command
    /// line chose (`launched` differs from `stored`, what storage held) and the
    /// user left as launched keeps its stored value. Command-line options
    /// never change the saved settings; the user's own changes do.
    pub fn persisted(&self, stored: &Settings, launched: &Settings) -> Settings {
        let mut out = self.clone();
        macro_rules! keep {
            ($($f:ident).+) => {
                if launched.$($f).+ != stored.$($f).+ && self.$($f).+ == launched.$($f).+ {
                    out.$($f).+ = stored.$($f).+.clone();
                }
            };
        }
        keep!(subplot);
        keep!(quick);
        keep!(iterations);
        keep!(astar);
        keep!(heuristics);
        keep!(jps);
        keep!(theta);
        keep!(hybrid);
        keep!(topopt);
        keep!(tom.mass);
        out
    }

    /// Selects exactly the planners of a `--planners` list (as `compare` parses it).
    pub fn select_planners(&mut self, list: &str) -> Result<(), String> {
        let specs = tomstar::compare::parse_planners(list, AStarParams::default(), &self.tom)
            .map_err(|e| e.to_string())?;
        self.astar = false;
        self.jps = false;
        self.theta = false;
        self.hybrid = false;
        self.topopt = false;
        self.heuristics = [false; 4];
        for s in specs {
            match s {
                PlannerSpec::AStar(a) => {
                    self.astar = true;
                    if let Some(i) = Heuristic::ALL.iter().position(|h| *h == a.heuristic) {
                        self.heuristics[i] = true;
                    }
                }
                PlannerSpec::Tom(t) => {
                    self.topopt = true;
                    self.tom.mass = t.mass;
                }
                PlannerSpec::Jps => self.jps = true,
                PlannerSpec::Theta => self.theta = true,
                PlannerSpec::Hybrid(_) => self.hybrid = true,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_options_never_reach_the_saved_settings() {
        let stored = Settings::default();
        // `gui --go --quick --repeat 3 --planners jps,tom-seed`:
        let mut launched = stored.clone();
        launched.quick = true;
        launched.iterations = 3;
        launched
            .select_planners("jps,tom-seed")
            .unwrap_or_else(|e| panic!("{e}"));
        let saved = launched.persisted(&stored, &launched);
        assert!(!saved.quick);
        assert_eq!(saved.iterations, stored.iterations);
        assert!(saved.astar && !saved.jps && saved.topopt);
        assert_eq!(saved.heuristics, stored.heuristics);
        assert_eq!(saved.tom.mass, stored.tom.mass);
        // What the user changed during the session is kept, also a setting
        // the command line had chosen.
        let mut now = launched.clone();
        now.subplot = false;
        now.quick = false;
        now.theta = true;
        now.jps = false;
        let saved = now.persisted(&stored, &launched);
        assert!(!saved.subplot && !saved.quick && saved.theta && !saved.jps);
        // Without command-line options, everything is the user's.
        let saved = now.persisted(&now, &now);
        assert_eq!(saved.theta, now.theta);
    }
}
