//! A* heuristics: estimates of the remaining distance from a cell to the goal.

use super::grid::{Connectivity, Grid, SQRT2};
use serde::{Deserialize, Serialize};

/// The study's four heuristics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Heuristic {
    /// Zero: A* becomes Dijkstra's algorithm.
    Dijkstra,
    /// Straight-line (Euclidean) distance.
    Euclidean,
    /// |dr| + |dc|: overestimates on an 8-connected grid.
    Manhattan,
    /// Octile ("Diagonal") distance: exact on an empty 8-connected grid.
    Octile,
}

impl Heuristic {
    /// All heuristics, in the study's checkbox order.
    pub const ALL: [Heuristic; 4] = [
        Heuristic::Dijkstra,
        Heuristic::Euclidean,
        Heuristic::Manhattan,
        Heuristic::Octile,
    ];

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Heuristic::Dijkstra => "dijkstra",
            Heuristic::Euclidean => "euclidean",
            Heuristic::Manhattan => "manhattan",
            Heuristic::Octile => "octile",
        }
    }

    /// The study's label for it (the editor's checkboxes).
    pub fn label(self) -> &'static str {
        match self {
            Heuristic::Dijkstra => "Dijkstra",
            Heuristic::Euclidean => "Straight line",
            Heuristic::Manhattan => "Manhattan",
            Heuristic::Octile => "Diagonal",
        }
    }

    /// Parses a command-line name (also the study's labels).
    pub fn parse(s: &str) -> Option<Heuristic> {
        Some(match s.to_ascii_lowercase().as_str() {
            "dijkstra" | "zero" => Heuristic::Dijkstra,
            "euclidean" | "straight" | "straight line" | "straight-line" => Heuristic::Euclidean,
            "manhattan" => Heuristic::Manhattan,
            "octile" | "diagonal" => Heuristic::Octile,
            _ => return None,
        })
    }

    /// Whether it never overestimates with the given moves, so A* is optimal.
    pub fn admissible(self, connectivity: Connectivity) -> bool {
        !(self == Heuristic::Manhattan && connectivity == Connectivity::Eight)
    }

    /// The estimate for a displacement of `dr` rows and `dc` columns.
    #[inline(always)]
    pub fn estimate(self, dr: usize, dc: usize) -> f64 {
        let (dr, dc) = (dr as f64, dc as f64);
        match self {
            Heuristic::Dijkstra => 0.0,
            Heuristic::Euclidean => (dr * dr + dc * dc).sqrt(),
            Heuristic::Manhattan => dr + dc,
            Heuristic::Octile => {
                let (lo, hi) = if dr < dc { (dr, dc) } else { (dc, dr) };
                hi - lo + SQRT2 * lo
            }
        }
    }
}

/// The grid's own heuristic, defined here so that the grid needs no heuristic.
impl Grid {
    /// A consistent heuristic for these moves (octile, or Manhattan when 4-connected).
    pub fn heuristic(&self) -> Heuristic {
        match self.connectivity() {
            Connectivity::Eight => Heuristic::Octile,
            Connectivity::Four => Heuristic::Manhattan,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates() {
        assert_eq!(Heuristic::Dijkstra.estimate(3, 4), 0.0);
        assert_eq!(Heuristic::Euclidean.estimate(3, 4), 5.0);
        assert_eq!(Heuristic::Manhattan.estimate(3, 4), 7.0);
        assert!((Heuristic::Octile.estimate(3, 4) - (1.0 + 3.0 * SQRT2)).abs() < 1e-12);
        for h in Heuristic::ALL {
            assert_eq!(Heuristic::parse(h.name()), Some(h));
            assert_eq!(Heuristic::parse(h.label()), Some(h));
        }
    }
}
