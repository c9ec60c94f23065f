//! The map being edited: brush strokes (interpolated between pointer events),
//! undo/redo, and whether the map differs from its file. Pure logic (no egui),
//! so it is tested directly.

use serde::{Deserialize, Serialize};
use tomstar::map::{Cell, Map, Pos};
use tomstar::terrain::{Inflation, Terrain};

/// What the left mouse button paints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Brush {
    /// Obstacle (1), a square of the brush size.
    Obstacle,
    /// Free (0), a square of the brush size.
    Free,
    /// Start (3): one cell, unique (painting it moves it).
    Start,
    /// Goal (4): one cell, unique.
    Goal,
    /// Stopover (2): one cell per click.
    Stop,
    /// Terrain: sets the cost of the cells under it (a square of the brush
    /// size) to the brush's cost; the right button sets them back to 1.
    Terrain,
}

impl Brush {
    /// The cell it paints.
    pub fn cell(self) -> Cell {
        match self {
            Brush::Obstacle => Cell::Obstacle,
            Brush::Free => Cell::Free,
            Brush::Start => Cell::Start,
            Brush::Goal => Cell::Goal,
            Brush::Stop => Cell::Stopover,
            // The terrain brush changes costs, not cells.
            Brush::Terrain => Cell::Free,
        }
    }

    /// The button label, as in the study.
    pub fn label(self) -> &'static str {
        match self {
            Brush::Obstacle => "Obstacle",
            Brush::Free => "Free",
            Brush::Start => "Start",
            Brush::Goal => "Goal",
            Brush::Stop => "Stop",
            Brush::Terrain => "Terrain",
        }
    }

    /// Whether the brush size applies (start, goal and stops are single cells).
    pub fn sized(self) -> bool {
        matches!(self, Brush::Obstacle | Brush::Free | Brush::Terrain)
    }
}

/// The cells a straight pointer move from `a` to `b` passes (Bresenham, both
/// ends included), so that a fast drag paints a wall, not dots.
pub fn segment(a: Pos, b: Pos) -> Vec<Pos> {
    let (mut r, mut c) = (a.0 as i64, a.1 as i64);
    let (r1, c1) = (b.0 as i64, b.1 as i64);
    let (dr, dc) = ((r1 - r).abs(), (c1 - c).abs());
    let (sr, sc) = ((r1 - r).signum(), (c1 - c).signum());
    let mut err = dc - dr;
    let mut out = Vec::with_capacity((dr.max(dc) + 1) as usize);
    loop {
        out.push((r as usize, c as usize));
        if r == r1 && c == c1 {
            return out;
        }
        let e2 = 2 * err;
        if e2 > -dr {
            err -= dr;
            c += sc;
        }
        if e2 < dc {
            err += dc;
            r += sr;
        }
    }
}

/// The edited map with its history. Each state of the map has a version
/// number; one version needs no saving (what the file holds, or a fresh map:
/// New, an example, a generated map), so undoing back to it clears the unsaved
/// marker.
pub struct Editor {
    /// The map.
    pub map: Map,
    version: u64,
    next_version: u64,
    /// The version that needs no saving (`None`: every version does).
    saved: Option<u64>,
    undo: Vec<(Map, u64)>,
    redo: Vec<(Map, u64)>,
    stroke: Option<Stroke>,
    /// Cells changed since the view last looked (for partial texture updates).
    pub changed: Vec<usize>,
    /// Bumped on every change that replaces the whole map.
    pub generation: u64,
    /// The last change was [`Editor::set_robot`]: a drag of its value
    /// continues the same undo step.
    robot_step: bool,
}

/// A stroke in progress: where the pointer was, what it paints.
#[derive(Clone, Copy)]
struct Stroke {
    last: Pos,
    cell: Cell,
    /// The terrain brush: the cost it paints (then `cell` is not painted).
    cost: Option<f32>,
    size: usize,
    changed_any: bool,
    /// Start or goal painted over by an obstacle or free brush (bits 1 and
    /// 2), for the status bar: without a word, a user found out at Go.
    erased: u8,
}

/// Undo steps kept (each a copy of the map: 1 MB at 1000x1000).
const HISTORY: usize = 100;

impl Editor {
    /// Starts on a map; `saved`: it needs no saving (a file holds it, or it is fresh).
    pub fn new(map: Map, saved: bool) -> Editor {
        Editor {
            map,
            version: 0,
            next_version: 1,
            saved: saved.then_some(0),
            undo: Vec::new(),
            redo: Vec::new(),
            stroke: None,
            changed: Vec::new(),
            generation: 0,
            robot_step: false,
        }
    }

    /// The map has changes worth saving (it differs from its file, or it is a
    /// derived map no file holds, such as a refined one).
    pub fn dirty(&self) -> bool {
        self.saved != Some(self.version)
    }

    /// The file now holds the current map (after a save).
    pub fn mark_saved(&mut self) {
        self.saved = Some(self.version);
    }

    fn bump(&mut self) {
        self.version = self.next_version;
        self.next_version += 1;
    }

    /// Begins a stroke at `at`: one undo step however many cells it paints.
    /// Start and goal follow the pointer; a stop is placed once, here.
    pub fn begin_stroke(&mut self, at: Pos, brush_cell: Cell, size: usize) {
        self.begin(at, brush_cell, None, size);
    }

    /// Begins a terrain stroke at `at`: the cells under the brush get `cost`
    /// (a finite number >= 1; anything else paints nothing).
    pub fn begin_terrain_stroke(&mut self, at: Pos, cost: f32, size: usize) {
        self.begin(at, Cell::Free, Some(cost), size);
    }

    fn begin(&mut self, at: Pos, brush_cell: Cell, cost: Option<f32>, size: usize) {
        self.end_stroke();
        self.robot_step = false;
        self.undo.push((self.map.clone(), self.version));
        if self.undo.len() > HISTORY {
            self.undo.remove(0);
        }
        self.stroke = Some(Stroke {
            last: at,
            cell: brush_cell,
            cost,
            size: if matches!(brush_cell, Cell::Obstacle | Cell::Free) {
                size.max(1)
            } else {
                1
            },
            changed_any: false,
            erased: 0,
        });
        self.paint_footprint(at);
    }

    /// Continues the stroke to `to`, painting every cell of the segment from the
    /// last pointer cell (with the brush's footprint).
    pub fn stroke_to(&mut self, to: Pos) {
        let Some(s) = self.stroke else { return };
        if s.last == to {
            return;
        }
        match s.cell {
            // One stop per click: dragging does not sow a row of them.
            Cell::Stopover => {}
            // Unique cells follow the pointer.
            Cell::Start | Cell::Goal => self.paint_footprint(to),
            _ => {
                for p in segment(s.last, to).into_iter().skip(1) {
                    self.paint_footprint(p);
                }
            }
        }
        if let Some(s) = &mut self.stroke {
            s.last = to;
        }
    }

    /// Whether a stroke is in progress.
    pub fn in_stroke(&self) -> bool {
        self.stroke.is_some()
    }

    /// Ends the stroke (drops its undo step if it changed nothing).
    ///
    /// Returns the ends (start, goal) the stroke painted over.
    pub fn end_stroke(&mut self) -> Vec<Cell> {
        let Some(s) = self.stroke.take() else {
            return Vec::new();
        };
        if !s.changed_any {
            self.undo.pop();
        }
        [(1, Cell::Start), (2, Cell::Goal)]
            .into_iter()
            .filter(|&(bit, _)| s.erased & bit != 0)
            .map(|(_, cell)| cell)
            .collect()
    }

    fn paint_footprint(&mut self, at: Pos) {
        let Some(s) = self.stroke else { return };
        let half = (s.size - 1) / 2;
        let (r0, c0) = (at.0.saturating_sub(half), at.1.saturating_sub(half));
        let mut any = false;
        for r in r0..(r0 + s.size).min(self.map.rows()) {
            for c in c0..(c0 + s.size).min(self.map.cols()) {
                if let Some(cost) = s.cost {
                    // Cost 1 on a map without costs changes nothing; painting
                    // it would add a cost layer (a different map, saved in
                    // another format) with no version: no `*` for a change.
                    if cost == 1.0 && self.map.terrain().costs.is_none() {
                        continue;
                    }
                    if self.map.set_cost((r, c), f64::from(cost)) {
                        any = true;
                        self.changed.push(self.map.index((r, c)));
                    }
                    continue;
                }
                let before = self.map.get((r, c));
                let ch = self.map.paint((r, c), s.cell);
                if !ch.is_empty() && matches!(s.cell, Cell::Obstacle | Cell::Free) {
                    let lost = match before {
                        Some(Cell::Start) => 1,
                        Some(Cell::Goal) => 2,
                        _ => 0,
                    };
                    if let Some(st) = &mut self.stroke {
                        st.erased |= lost;
                    }
                }
                any |= !ch.is_empty();
                self.changed.extend(ch);
            }
        }
        if any {
            if !s.changed_any {
                // The first change of a stroke makes a new version; redo is gone.
                self.bump();
                self.redo.clear();
            }
            if let Some(st) = &mut self.stroke {
                st.changed_any = true;
            }
        }
    }

    /// Replaces the whole map (New, Reset, Load, generators) as one undo step;
    /// `saved`: the new map needs no saving.
    pub fn replace(&mut self, map: Map, saved: bool) {
        self.end_stroke();
        self.robot_step = false;
        self.undo
            .push((std::mem::replace(&mut self.map, map), self.version));
        if self.undo.len() > HISTORY {
            self.undo.remove(0);
        }
        self.redo.clear();
        self.bump();
        self.saved = saved.then_some(self.version);
        self.generation += 1;
    }

    /// Sets the robot's clearance and inflation (one undo step; the whole
    /// map is redrawn, since the cleared zone moves). `false` when the values
    /// are invalid or unchanged.
    pub fn set_robot(&mut self, clearance: f64, inflation: Option<Inflation>) -> bool {
        let t = Terrain {
            clearance,
            inflation,
            ..self.map.terrain().clone()
        };
        if &t == self.map.terrain() || t.validate(self.map.rows(), self.map.cols()).is_err() {
            return false;
        }
        let mut map = self.map.clone();
        if map.set_terrain(t).is_err() {
            return false;
        }
        // As an edit, not a replaced map: the saved version stays the saved one.
        self.end_stroke();
        let old = std::mem::replace(&mut self.map, map);
        if !self.robot_step {
            self.undo.push((old, self.version));
            if self.undo.len() > HISTORY {
                self.undo.remove(0);
            }
        }
        self.redo.clear();
        self.bump();
        self.generation += 1;
        self.robot_step = true;
        true
    }

    /// Undo one step; `false` when there is none.
    pub fn undo(&mut self) -> bool {
        self.end_stroke();
        self.robot_step = false;
        match self.undo.pop() {
            Some((m, v)) => {
                let old = std::mem::replace(&mut self.map, m);
                self.redo.push((old, self.version));
                self.version = v;
                self.generation += 1;
                true
            }
            None => false,
        }
    }

    /// Redo one step; `false` when there is none.
    pub fn redo(&mut self) -> bool {
        self.end_stroke();
        self.robot_step = false;
        match self.redo.pop() {
            Some((m, v)) => {
                let old = std::mem::replace(&mut self.map, m);
                self.undo.push((old, self.version));
                self.version = v;
                self.generation += 1;
                true
            }
            None => false,
        }
    }

    /// Undo and redo steps kept (each a copy of the map), at most 100 each way.
    #[cfg(test)]
    pub fn history_len(&self) -> usize {
        self.undo.len().max(self.redo.len())
    }

    /// Whether there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }
    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stroke says which ends it painted over; one that only passed by
    /// them, or placed them, says nothing.
    #[test]
    fn a_stroke_over_the_start_or_goal_says_so() {
        let mut e = Editor::new(Map::reset(6, 6), true);
        e.begin_stroke((2, 2), Cell::Obstacle, 1);
        e.stroke_to((2, 4));
        assert!(e.end_stroke().is_empty());
        e.begin_stroke((0, 0), Cell::Obstacle, 1);
        assert_eq!(e.end_stroke(), vec![Cell::Start]);
        e.begin_stroke((5, 5), Cell::Free, 3);
        assert_eq!(e.end_stroke(), vec![Cell::Goal]);
        e.begin_stroke((3, 3), Cell::Start, 1);
        assert!(e.end_stroke().is_empty());
    }

    #[test]
    fn the_terrain_brush_paints_costs_and_robot_settings_undo() {
        let mut e = Editor::new(Map::reset(6, 6), true);
        e.begin_terrain_stroke((2, 2), 4.0, 3);
        e.end_stroke();
        assert_eq!(e.map.cost((1, 1)), 4.0);
        assert_eq!(e.map.cost((3, 3)), 4.0);
        assert_eq!(e.map.cost((4, 4)), 1.0);
        assert!(e.dirty());
        assert!(e.set_robot(1.0, None));
        assert!(e.set_robot(1.5, None), "a drag goes on: the same undo step");
        assert_eq!(e.map.terrain().clearance, 1.5);
        assert!(!e.set_robot(-1.0, None), "invalid values change nothing");
        assert!(e.undo());
        assert_eq!(e.map.terrain().clearance, 0.0);
        assert!(e.undo());
        assert_eq!(e.map.cost((1, 1)), 1.0);
        assert!(!e.dirty());
    }

    #[test]
    fn strokes_undo_as_one_step() {
        let mut e = Editor::new(Map::reset(10, 10), true);
        let before = e.map.clone();
        e.begin_stroke((5, 5), Cell::Obstacle, 3);
        e.stroke_to((5, 6));
        e.end_stroke();
        assert_eq!(e.map.find(Cell::Obstacle).len(), 12);
        assert!(e.dirty());
        assert!(e.undo());
        assert_eq!(e.map, before);
        assert!(
            !e.dirty(),
            "undoing back to the saved map clears the marker"
        );
        assert!(e.redo());
        assert_eq!(e.map.find(Cell::Obstacle).len(), 12);
        assert!(e.dirty());
    }

    #[test]
    fn a_fast_drag_paints_every_cell_between_events() {
        let mut e = Editor::new(Map::reset(30, 30), true);
        // Two pointer events 20 columns and 7 rows apart.
        e.begin_stroke((5, 3), Cell::Obstacle, 1);
        e.stroke_to((12, 23));
        e.end_stroke();
        let cells = e.map.find(Cell::Obstacle);
        assert_eq!(cells.len(), 21, "one cell per column of the segment");
        // 8-connected without gaps: each cell touches the next.
        let line = segment((5, 3), (12, 23));
        for w in line.windows(2) {
            assert!(w[0].0.abs_diff(w[1].0) <= 1 && w[0].1.abs_diff(w[1].1) <= 1);
        }
        // With size 3 the wall is 3 cells thick along its whole length.
        let mut e = Editor::new(Map::new(30, 30), true);
        e.begin_stroke((10, 2), Cell::Obstacle, 3);
        e.stroke_to((10, 25));
        e.end_stroke();
        for c in 2..=25 {
            for r in 9..=11 {
                assert_eq!(e.map.get((r, c)), Some(Cell::Obstacle), "({r}, {c})");
            }
        }
    }

    #[test]
    fn start_moves_and_stops_are_single_cells() {
        let mut e = Editor::new(Map::reset(20, 20), true);
        e.begin_stroke((3, 3), Cell::Start, 5);
        e.stroke_to((6, 9));
        e.end_stroke();
        assert_eq!(e.map.find(Cell::Start), vec![(6, 9)]);
        e.begin_stroke((10, 10), Cell::Stopover, 4);
        e.stroke_to((10, 15));
        e.end_stroke();
        assert_eq!(e.map.find(Cell::Stopover), vec![(10, 10)]);
    }

    #[test]
    fn an_empty_stroke_leaves_no_undo_step() {
        let mut e = Editor::new(Map::reset(5, 5), true);
        e.begin_stroke((2, 2), Cell::Free, 1);
        e.end_stroke();
        assert!(!e.can_undo());
        assert!(!e.dirty());
    }

    #[test]
    fn a_replaced_map_is_dirty_unless_a_file_holds_it() {
        let mut e = Editor::new(Map::reset(5, 5), true);
        e.replace(Map::reset(8, 8), false);
        assert!(e.dirty());
        e.replace(Map::reset(9, 9), true);
        assert!(!e.dirty());
        assert!(e.undo());
        assert!(e.dirty());
    }
}
