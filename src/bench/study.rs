//! The study's published figures (Tables 4.1-4.9), as named data, and its six
//! case maps, compiled in so that `tomstar bench` runs from anywhere.

/// What the study reported for one planner on one case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyFigure {
    /// Path length in cells; `None` where the study found no complete path.
    pub length: Option<f64>,
    /// Time in seconds (MATLAB, 2012).
    pub seconds: f64,
}

/// One of the study's Tables 4.1-4.6: the case and the study's own numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyCase {
    /// The table number, e.g. "4.1".
    pub table: &'static str,
    /// The map's file name under `maps/`.
    pub file: &'static str,
    /// The map itself (the study's `.map` format), compiled in.
    pub map: &'static str,
    /// The study's A* (Diagonal heuristic).
    pub astar: StudyFigure,
    /// The study's TOM.
    pub tom: StudyFigure,
    /// The mass bound `Mmin` the study used.
    pub mmin: f64,
}

/// Tables 4.1-4.6.
pub const CASES: [StudyCase; 6] = [
    StudyCase {
        table: "4.1",
        file: "ryu1_symmetric.map",
        map: include_str!("../../maps/ryu1_symmetric.map"),
        astar: StudyFigure {
            length: Some(55.11),
            seconds: 0.61,
        },
        tom: StudyFigure {
            length: Some(55.94),
            seconds: 0.57,
        },
        mmin: 0.0235,
    },
    StudyCase {
        table: "4.2",
        file: "ryu2_multipath.map",
        map: include_str!("../../maps/ryu2_multipath.map"),
        astar: StudyFigure {
            length: Some(64.53),
            seconds: 0.15,
        },
        tom: StudyFigure {
            length: Some(65.11),
            seconds: 0.65,
        },
        mmin: 0.0291,
    },
    StudyCase {
        table: "4.3",
        file: "astar_challenge.map",
        map: include_str!("../../maps/astar_challenge.map"),
        astar: StudyFigure {
            length: Some(76.24),
            seconds: 1.04,
        },
        tom: StudyFigure {
            length: Some(76.24),
            seconds: 0.54,
        },
        mmin: 0.044,
    },
    StudyCase {
        table: "4.4",
        file: "maze.map",
        map: include_str!("../../maps/maze.map"),
        astar: StudyFigure {
            length: Some(287.56),
            seconds: 0.408,
        },
        tom: StudyFigure {
            length: None,
            seconds: 0.44,
        },
        mmin: 0.3,
    },
    StudyCase {
        table: "4.5",
        file: "ryu1_stopover.map",
        map: include_str!("../../maps/ryu1_stopover.map"),
        astar: StudyFigure {
            length: Some(76.08),
            seconds: 0.33,
        },
        tom: StudyFigure {
            length: Some(76.08),
            seconds: 0.72,
        },
        mmin: 0.0345,
    },
    StudyCase {
        table: "4.6",
        file: "ryu2_stopover.map",
        map: include_str!("../../maps/ryu2_stopover.map"),
        astar: StudyFigure {
            length: Some(83.84),
            seconds: 0.25,
        },
        tom: StudyFigure {
            length: Some(85.84),
            seconds: 0.70,
        },
        mmin: 0.0349,
    },
];

/// The case the refinement series (Table 4.7) refines: case 2.
pub const REFINED_CASE: &StudyCase = &CASES[1];

/// One row of Table 4.7: the study's times at one side length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyRefinement {
    /// Side length in cells (case 2 refined by side / 40).
    pub side: usize,
    /// The study's A* time in seconds.
    pub astar_s: f64,
    /// The study's TOM time in seconds.
    pub tom_s: f64,
}

/// Table 4.7.
pub const REFINEMENT: [StudyRefinement; 6] = [
    StudyRefinement {
        side: 40,
        astar_s: 0.15,
        tom_s: 0.65,
    },
    StudyRefinement {
        side: 80,
        astar_s: 1.43,
        tom_s: 2.92,
    },
    StudyRefinement {
        side: 120,
        astar_s: 6.53,
        tom_s: 7.10,
    },
    StudyRefinement {
        side: 160,
        astar_s: 18.59,
        tom_s: 12.50,
    },
    StudyRefinement {
        side: 200,
        astar_s: 45.52,
        tom_s: 20.62,
    },
    StudyRefinement {
        side: 240,
        astar_s: 93.94,
        tom_s: 36.97,
    },
];

/// Tables 4.8 and 4.9 (the @Home arena at 0.075 m): A* and TOM, as scanned
/// and with an obstacle across the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyRealMap {
    /// The table number.
    pub table: &'static str,
    /// A*.
    pub astar: StudyFigure,
    /// TOM.
    pub tom: StudyFigure,
    /// TOM's `Mmin`.
    pub mmin: f64,
}

/// Table 4.8 (as scanned) and Table 4.9 (blocked).
pub const REAL_MAP: [StudyRealMap; 2] = [
    StudyRealMap {
        table: "4.8",
        astar: StudyFigure {
            length: Some(184.84),
            seconds: 15.27,
        },
        tom: StudyFigure {
            length: Some(184.84),
            seconds: 35.28,
        },
        mmin: 0.0028,
    },
    StudyRealMap {
        table: "4.9",
        astar: StudyFigure {
            length: Some(265.85),
            seconds: 87.07,
        },
        tom: StudyFigure {
            length: Some(265.85),
            seconds: 30.45,
        },
        mmin: 0.016,
    },
];

/// The study's figure as text: "length 55.94 in 0.57 s" or "no complete path in 0.44 s".
pub fn describe(f: &StudyFigure) -> String {
    match f.length {
        Some(l) => format!("length {l} in {} s", f.seconds),
        None => format!("no complete path in {} s", f.seconds),
    }
}
