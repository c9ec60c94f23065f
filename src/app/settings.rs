//! What the editor remembers between sessions (eframe storage), and the
//! planner choice it turns into jobs.

use super::editor::Brush;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::PathBuf;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::tom::TomParams;
use tomstar::planner::{AStarParams, PlannerKind, PlannerSpec};

/// Settings kept between sessions.
#[derive(Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The planners ticked (A* runs once per ticked heuristic), stored by
    /// their JSON names; a name this build does not know (a newer build's
    /// planner) is dropped, not a reason to lose every other setting.
    #[serde(deserialize_with = "known_planners")]
    pub planners: BTreeSet<PlannerKind>,
    /// Settings stored before the planner set kept a bool per planner
    /// (these names): read once by [`Settings::migrated`], never written.
    #[serde(skip_serializing, deserialize_with = "old_bool")]
    pub(crate) astar: Option<bool>,
    #[serde(skip_serializing, deserialize_with = "old_bool")]
    pub(crate) jps: Option<bool>,
    #[serde(skip_serializing, deserialize_with = "old_bool")]
    pub(crate) theta: Option<bool>,
    #[serde(skip_serializing, deserialize_with = "old_bool")]
    pub(crate) hybrid: Option<bool>,
    #[serde(skip_serializing, deserialize_with = "old_bool")]
    pub(crate) topopt: Option<bool>,
    /// Which heuristics are ticked, in [`Heuristic::ALL`] order (Dijkstra,
    /// Straight line, Manhattan, Diagonal).
    pub heuristics: [bool; 4],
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

/// An old planner bool, stored plainly (`false`, not RON's `Some(false)`).
fn known_planners<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<BTreeSet<PlannerKind>, D::Error> {
    /// One stored name: a planner, or one this build does not know.
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Stored {
        Known(PlannerKind),
        Unknown(serde::de::IgnoredAny),
    }
    let names = Vec::<Stored>::deserialize(d)?;
    Ok(names
        .into_iter()
        .filter_map(|n| match n {
            Stored::Known(k) => Some(k),
            Stored::Unknown(_) => None,
        })
        .collect())
}

fn old_bool<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<bool>, D::Error> {
    bool::deserialize(d).map(Some)
}

/// The study's planners, ticked by default: A* (with Diagonal) and TOM.
pub const STUDY_PAIR: [PlannerKind; 2] = [PlannerKind::AStar, PlannerKind::Tom];

/// Replay paces that make the study's 40x40 cases take 2 to 4 seconds
/// (A* Diagonal expands 773 cells on case 2, TOM iterates about 35 times).
pub const DEFAULT_ASTAR_PACE: f64 = 300.0;
/// See [`DEFAULT_ASTAR_PACE`].
pub const DEFAULT_TOM_PACE: f64 = 12.0;

impl Default for Settings {
    fn default() -> Self {
        Settings {
            planners: STUDY_PAIR.into(),
            astar: None,
            jps: None,
            theta: None,
            hybrid: None,
            topopt: None,
            heuristics: [false, false, false, true],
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
    /// The selected planners in [`PlannerKind::ALL`]'s order, A* once per
    /// ticked heuristic, under the chosen corner rule.
    pub fn planners(&self) -> Vec<PlannerSpec> {
        let mut v = Vec::new();
        for kind in PlannerKind::ALL
            .into_iter()
            .filter(|k| self.planners.contains(k))
        {
            if kind == PlannerKind::AStar {
                for (h, _) in Heuristic::ALL
                    .iter()
                    .zip(self.heuristics)
                    .filter(|(_, on)| *on)
                {
                    v.push(PlannerSpec::AStar(self.astar_params(*h)));
                }
            } else {
                let rules = self.astar_params(Heuristic::Octile);
                v.push(PlannerSpec::of(kind, rules, &self.tom));
            }
        }
        v
    }

    /// The settings as stored, with a planner choice stored before the
    /// planner set (a bool per planner) turned into the set.
    pub fn migrated(mut self) -> Settings {
        let old = [
            (PlannerKind::AStar, self.astar.take(), true),
            (PlannerKind::Jps, self.jps.take(), false),
            (PlannerKind::Theta, self.theta.take(), false),
            (PlannerKind::Hybrid, self.hybrid.take(), false),
            (PlannerKind::Tom, self.topopt.take(), true),
        ];
        if old.iter().any(|(_, on, _)| on.is_some()) {
            // A bool missing from the old file had its default.
            self.planners = old
                .into_iter()
                .filter(|&(_, on, default)| on.unwrap_or(default))
                .map(|(kind, _, _)| kind)
                .collect();
        }
        self
    }

    /// Whether `kind` is ticked.
    pub fn selected(&self, kind: PlannerKind) -> bool {
        self.planners.contains(&kind)
    }

    /// Ticks or unticks `kind`.
    pub fn select(&mut self, kind: PlannerKind, on: bool) {
        if on {
            self.planners.insert(kind);
        } else {
            self.planners.remove(&kind);
        }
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
        // Per planner: ticking one planner keeps the others' stored choice.
        for kind in PlannerKind::ALL {
            let (was, set) = (stored.selected(kind), launched.selected(kind));
            if set != was && self.selected(kind) == set {
                out.select(kind, was);
            }
        }
        keep!(heuristics);
        keep!(tom.mass);
        out
    }

    /// Selects exactly the planners of a `--planners` list (as `compare` parses it).
    pub fn select_planners(&mut self, list: &str) -> Result<(), String> {
        let specs = tomstar::compare::parse_planners(list, AStarParams::default(), &self.tom)
            .map_err(|e| e.to_string())?;
        self.planners.clear();
        self.heuristics = [false; 4];
        for s in specs {
            self.planners.insert(s.kind());
            match s {
                PlannerSpec::AStar(a) => {
                    if let Some(i) = Heuristic::ALL.iter().position(|h| *h == a.heuristic) {
                        self.heuristics[i] = true;
                    }
                }
                PlannerSpec::Tom(t) => self.tom.mass = t.mass,
                PlannerSpec::Jps | PlannerSpec::Theta | PlannerSpec::Hybrid(_) => {}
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
        assert_eq!(saved.planners, STUDY_PAIR.into());
        assert_eq!(saved.heuristics, stored.heuristics);
        assert_eq!(saved.tom.mass, stored.tom.mass);
        // What the user changed during the session is kept, also a setting
        // the command line had chosen.
        let mut now = launched.clone();
        now.subplot = false;
        now.quick = false;
        now.select(PlannerKind::Theta, true);
        now.select(PlannerKind::Jps, false);
        let saved = now.persisted(&stored, &launched);
        assert!(!saved.subplot && !saved.quick);
        assert!(saved.selected(PlannerKind::Theta) && !saved.selected(PlannerKind::Jps));
        // The planners the user never touched keep their stored choice: A*
        // (the command line left it out) and TOM.
        assert!(saved.selected(PlannerKind::AStar) && saved.selected(PlannerKind::Tom));
        // Without command-line options, everything is the user's.
        let saved = now.persisted(&now, &now);
        assert_eq!(saved.planners, now.planners);
    }

    #[test]
    fn planners_run_in_the_study_order_and_are_stored_by_name() {
        let mut s = Settings::default();
        s.select(PlannerKind::Hybrid, true);
        s.select(PlannerKind::Jps, true);
        s.heuristics = [true, false, false, true];
        let kinds: Vec<PlannerKind> = s.planners().iter().map(|p| p.kind()).collect();
        use PlannerKind::*;
        assert_eq!(kinds, [AStar, AStar, Jps, Hybrid, Tom]);
        let json = serde_json::to_string(&s).unwrap_or_default();
        assert!(
            json.contains(r#""planners":["astar","tom","jps","hybrid"]"#),
            "{json}"
        );
        let back: Settings = serde_json::from_str(&json).unwrap_or_default();
        assert_eq!(back.planners, s.planners);
        // Settings stored before the planner set (a bool per planner) keep
        // their choice, a missing bool its default (TopOpt on here).
        let old: Settings = serde_json::from_str(r#"{"astar":false,"jps":true,"iterations":3}"#)
            .unwrap_or_default();
        let old = old.migrated();
        let want: BTreeSet<PlannerKind> = [PlannerKind::Jps, PlannerKind::Tom].into();
        assert_eq!(old.planners, want);
        assert_eq!(old.iterations, 3);
        assert!(
            !serde_json::to_string(&old)
                .unwrap_or_default()
                .contains("\"jps\":")
        );
        // In RON, eframe's storage format: the set round-trips, and the old
        // bools are read.
        let ron_text = ron::to_string(&s).unwrap_or_default();
        let back: Settings = ron::from_str(&ron_text).unwrap_or_default();
        assert_eq!(back.planners, s.planners, "{ron_text}");
        let old: Settings =
            ron::from_str("(astar: false, theta: true, topopt: false, iterations: 5)")
                .unwrap_or_default();
        assert_eq!(old.iterations, 5);
        assert_eq!(old.migrated().planners, [PlannerKind::Theta].into());
        // A planner name this build does not know (a newer build's) is
        // dropped; the other settings stay (they fell back to defaults).
        for (text, parse) in [
            (
                r#"{"planners":["astar","warp-drive","jps"],"iterations":7}"#,
                (|t: &str| serde_json::from_str::<Settings>(t).ok())
                    as fn(&str) -> Option<Settings>,
            ),
            (
                r#"(planners: ["astar", "warp-drive", "jps"], iterations: 7)"#,
                |t: &str| ron::from_str::<Settings>(t).ok(),
            ),
        ] {
            let s = parse(text).unwrap_or_else(|| panic!("{text}: not read"));
            assert_eq!(s.iterations, 7, "{text}");
            assert_eq!(
                s.planners,
                [PlannerKind::AStar, PlannerKind::Jps].into(),
                "{text}"
            );
        }
    }
}
