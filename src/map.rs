//! The occupancy map: a rectangular grid of cells, its validation into a
//! [`Problem`] a planner can be given, mesh refinement and coarsening, and
//! generators for new maps.
//!
//! Coordinates are `(row, col)`, 0-based, everywhere. Storage is row-major:
//! cell `(r, c)` lives at index `r * cols + c`.

mod office;
pub(crate) mod terrain;

use terrain::{Terrain, TerrainError};
use thiserror::Error;

/// A cell position `(row, col)`, 0-based.
pub type Pos = (usize, usize);

/// Largest accepted side length (rows or columns) of a map.
pub const MAX_SIDE: usize = 8192;

/// What one cell of the map holds. The discriminants are the study's file values.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[repr(u8)]
pub enum Cell {
    /// Free space (file value 0).
    #[default]
    Free = 0,
    /// An obstacle (file value 1).
    Obstacle = 1,
    /// A stopover the path must visit (file value 2).
    Stopover = 2,
    /// The start (file value 3), exactly one per valid map.
    Start = 3,
    /// The goal (file value 4), exactly one per valid map.
    Goal = 4,
}

impl Cell {
    /// The cell for a study file value 0..=4.
    pub fn from_value(v: u8) -> Option<Cell> {
        Some(match v {
            0 => Cell::Free,
            1 => Cell::Obstacle,
            2 => Cell::Stopover,
            3 => Cell::Start,
            4 => Cell::Goal,
            _ => return None,
        })
    }

    /// The study's file value of this cell.
    pub fn value(self) -> u8 {
        self as u8
    }

    /// Whether a robot may stand on this cell.
    pub fn passable(self) -> bool {
        self != Cell::Obstacle
    }
}

/// Why a map cannot be planned on.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum MapError {
    /// The map has no rows or no columns.
    #[error("the map is empty (size 0)")]
    Empty,
    /// The map is larger than [`MAX_SIDE`] on one side.
    #[error("the map is {rows}x{cols}, over the limit of {MAX_SIDE}x{MAX_SIDE}")]
    TooLarge {
        /// Rows of the rejected map.
        rows: usize,
        /// Columns of the rejected map.
        cols: usize,
    },
    /// No start cell.
    #[error("the map has no start")]
    NoStart,
    /// More than one start cell.
    #[error("the map has {count} starts, first at {first:?} and {second:?}; it needs exactly one")]
    SeveralStarts {
        /// How many starts.
        count: usize,
        /// The first start.
        first: Pos,
        /// The second start.
        second: Pos,
    },
    /// No goal cell.
    #[error("the map has no goal")]
    NoGoal,
    /// More than one goal cell.
    #[error("the map has {count} goals, first at {first:?} and {second:?}; it needs exactly one")]
    SeveralGoals {
        /// How many goals.
        count: usize,
        /// The first goal.
        first: Pos,
        /// The second goal.
        second: Pos,
    },
    /// A position given from outside (flag, UI) is not on the map.
    #[error(
        "the {what} {pos:?} is outside the {rows}x{cols} map (rows 0 to {}, columns 0 to {})",
        rows.saturating_sub(1),
        cols.saturating_sub(1)
    )]
    OutOfBounds {
        /// "start" or "goal".
        what: &'static str,
        /// The position.
        pos: Pos,
        /// Map rows.
        rows: usize,
        /// Map columns.
        cols: usize,
    },
    /// A start or goal given from outside lies on an obstacle.
    #[error("the {what} {pos:?} is on an obstacle")]
    OnObstacle {
        /// "start" or "goal".
        what: &'static str,
        /// The position.
        pos: Pos,
    },
    /// Start and goal given from outside are the same cell.
    #[error("the start and the goal are the same cell {0:?}: give two different cells")]
    SameStartGoal(Pos),
    /// A refinement or coarsening factor of 0.
    #[error("the factor must be at least 1")]
    BadFactor,
    /// Coarsening would put two of the start, the goal and the stops into
    /// one block, losing one of them.
    #[error(
        "coarsening by {k} would lose the {lost} {lost_at:?}: it falls into the block of the {kept} {kept_at:?} (block {block:?}); use a smaller factor or move one of them"
    )]
    CoarsenLoses {
        /// The factor.
        k: usize,
        /// What would be lost ("goal", "stopover", "start").
        lost: &'static str,
        /// Where it is.
        lost_at: Pos,
        /// What the block keeps.
        kept: &'static str,
        /// Where that is.
        kept_at: Pos,
        /// The block, on the coarse map.
        block: Pos,
    },
}

/// A rectangular occupancy grid and its terrain (costs, clearance, inflation;
/// see [`crate::terrain`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Map {
    rows: usize,
    cols: usize,
    cells: Vec<Cell>,
    terrain: Terrain,
}

impl Map {
    /// A map of free cells. Sizes are checked by [`Map::validate_size`], not here,
    /// so an editor can hold any map; a size of 0 gives an empty map.
    pub fn new(rows: usize, cols: usize) -> Map {
        Map {
            rows,
            cols,
            cells: vec![Cell::Free; rows * cols],
            terrain: Terrain::default(),
        }
    }

    /// The study's "Reset": an empty map with the start top-left and the goal bottom-right.
    pub fn reset(rows: usize, cols: usize) -> Map {
        let mut m = Map::new(rows, cols);
        if rows * cols >= 2 {
            m.set((0, 0), Cell::Start);
            m.set((rows - 1, cols - 1), Cell::Goal);
        }
        m
    }

    /// Builds a map from row-major cells. Returns `None` when the length does not match.
    pub fn from_cells(rows: usize, cols: usize, cells: Vec<Cell>) -> Option<Map> {
        (cells.len() == rows * cols).then_some(Map {
            rows,
            cols,
            cells,
            terrain: Terrain::default(),
        })
    }

    /// The terrain: costs, clearance, inflation (the default changes nothing).
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Replaces the terrain, after checking it against the map's size.
    pub fn set_terrain(&mut self, terrain: Terrain) -> Result<(), TerrainError> {
        terrain.validate(self.rows, self.cols)?;
        self.terrain = terrain;
        Ok(())
    }

    /// The cost of one cell before inflation (1 without costs, or outside).
    pub fn cost(&self, p: Pos) -> f64 {
        if self.contains(p) {
            self.terrain.cost(self.index(p))
        } else {
            1.0
        }
    }

    /// Sets the cost of one cell (the editor's Terrain brush); a cost that is
    /// not a number from 1 to [`crate::terrain::MAX_COST`], or a position outside, changes nothing.
    /// Returns whether it changed. Setting every cost back to 1 keeps the
    /// cost layer (the planners see it as uniform all the same).
    pub fn set_cost(&mut self, p: Pos, cost: f64) -> bool {
        let c = cost as f32;
        if !(self.contains(p) && terrain::valid_cost(c)) {
            return false;
        }
        let i = self.index(p);
        let n = self.cells.len();
        let costs = self.terrain.costs.get_or_insert_with(|| vec![1.0; n]);
        let changed = costs[i] != c;
        costs[i] = c;
        changed
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// All cells, row-major.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// Flat index of a position (no bounds check beyond debug).
    pub fn index(&self, (r, c): Pos) -> usize {
        r * self.cols + c
    }

    /// Position of a flat index.
    pub fn pos(&self, i: usize) -> Pos {
        (i / self.cols, i % self.cols)
    }

    /// Whether a position lies on the map.
    pub fn contains(&self, (r, c): Pos) -> bool {
        r < self.rows && c < self.cols
    }

    /// The cell at a position, or `None` outside the map.
    pub fn get(&self, p: Pos) -> Option<Cell> {
        self.contains(p).then(|| self.cells[self.index(p)])
    }

    /// Sets one cell; positions outside the map are ignored. Returns whether it changed.
    pub fn set(&mut self, p: Pos, cell: Cell) -> bool {
        if !self.contains(p) {
            return false;
        }
        let i = self.index(p);
        let changed = self.cells[i] != cell;
        self.cells[i] = cell;
        changed
    }

    /// Paints a cell the way the editor does: a new start or goal replaces the old one
    /// (they are unique). Returns the indices that changed.
    pub fn paint(&mut self, p: Pos, cell: Cell) -> Vec<usize> {
        let mut changed = Vec::new();
        if !self.contains(p) {
            return changed;
        }
        if matches!(cell, Cell::Start | Cell::Goal) {
            for i in 0..self.cells.len() {
                if self.cells[i] == cell && i != self.index(p) {
                    self.cells[i] = Cell::Free;
                    changed.push(i);
                }
            }
        }
        if self.set(p, cell) {
            changed.push(self.index(p));
        }
        changed
    }

    /// Positions holding the given kind of cell, in row-major order.
    pub fn find(&self, kind: Cell) -> Vec<Pos> {
        self.cells
            .iter()
            .enumerate()
            .filter(|(_, c)| **c == kind)
            .map(|(i, _)| self.pos(i))
            .collect()
    }

    /// Turns every start, goal and stopover into free space (before placing new ones).
    pub fn clear_special(&mut self) {
        for c in self.cells.iter_mut() {
            if matches!(c, Cell::Start | Cell::Goal | Cell::Stopover) {
                *c = Cell::Free;
            }
        }
    }

    /// Checks the size limits: not empty, at most [`MAX_SIDE`] per side.
    pub fn validate_size(rows: usize, cols: usize) -> Result<(), MapError> {
        if rows == 0 || cols == 0 {
            return Err(MapError::Empty);
        }
        if rows > MAX_SIDE || cols > MAX_SIDE {
            return Err(MapError::TooLarge { rows, cols });
        }
        Ok(())
    }

    /// Validates the map into a [`Problem`]: one start, one goal, any number of stopovers.
    pub fn problem(&self) -> Result<Problem, MapError> {
        Map::validate_size(self.rows, self.cols)?;
        let starts = self.find(Cell::Start);
        let goals = self.find(Cell::Goal);
        let start = match starts.as_slice() {
            [] => return Err(MapError::NoStart),
            [s] => *s,
            [a, b, ..] => {
                return Err(MapError::SeveralStarts {
                    count: starts.len(),
                    first: *a,
                    second: *b,
                });
            }
        };
        let goal = match goals.as_slice() {
            [] => return Err(MapError::NoGoal),
            [g] => *g,
            [a, b, ..] => {
                return Err(MapError::SeveralGoals {
                    count: goals.len(),
                    first: *a,
                    second: *b,
                });
            }
        };
        Ok(Problem {
            map: self.clone(),
            start,
            goal,
            stops: self.find(Cell::Stopover),
        })
    }

    /// Places a start and a goal given from outside (CLI flags, ROS maps), removing
    /// any start and goal the map had.
    pub fn with_endpoints(mut self, start: Pos, goal: Pos) -> Result<Map, MapError> {
        if start == goal {
            return Err(MapError::SameStartGoal(start));
        }
        for (what, p) in [("start", start), ("goal", goal)] {
            match self.get(p) {
                None => {
                    return Err(MapError::OutOfBounds {
                        what,
                        pos: p,
                        rows: self.rows,
                        cols: self.cols,
                    });
                }
                Some(Cell::Obstacle) => return Err(MapError::OnObstacle { what, pos: p }),
                Some(_) => {}
            }
        }
        self.paint(start, Cell::Start);
        self.paint(goal, Cell::Goal);
        Ok(self)
    }

    /// Mesh refinement by `k`, as the study's editor: each obstacle cell becomes a
    /// `k x k` block; start, goal and stopover land on the top-left cell of their block.
    /// Each cell's cost covers its block; the clearance and the inflation
    /// radius, in cells, grow by `k` (the same robot on a finer mesh).
    pub fn refine(&self, k: usize) -> Result<Map, MapError> {
        if k == 0 {
            return Err(MapError::BadFactor);
        }
        let (rows, cols) = (self.rows * k, self.cols * k);
        Map::validate_size(rows, cols)?;
        let mut out = Map::new(rows, cols);
        out.terrain = self.terrain.scaled(k as f64, None);
        if let Some(costs) = &self.terrain.costs {
            let fine: Vec<f32> = (0..rows * cols)
                .map(|i| costs[(i / cols / k) * self.cols + (i % cols) / k])
                .collect();
            out.terrain.costs = Some(fine);
        }
        for r in 0..self.rows {
            for c in 0..self.cols {
                match self.cells[r * self.cols + c] {
                    Cell::Free => {}
                    Cell::Obstacle => {
                        for dr in 0..k {
                            let row = (r * k + dr) * cols;
                            out.cells[row + c * k..row + c * k + k].fill(Cell::Obstacle);
                        }
                    }
                    special => out.cells[r * k * cols + c * k] = special,
                }
            }
        }
        Ok(out)
    }

    /// Coarsening by `k` (for large real maps): a block is an obstacle if any of its
    /// cells is; a block holding a start, goal or stopover keeps it (those win over
    /// obstacles). Partial blocks at the right and bottom edges count as blocks
    /// (40 by 3 gives 14). Two of the start, goal and stops in one block keep
    /// one of them (the planners' coarse copies clear them anyway); where a
    /// user's map is coarsened, [`Map::coarsen_checked`] refuses instead.
    /// A block costs the mean of its passable cells' costs; the clearance and
    /// the inflation radius, in cells, shrink by `k`.
    pub fn coarsen(&self, k: usize) -> Result<Map, MapError> {
        if k == 0 {
            return Err(MapError::BadFactor);
        }
        let (rows, cols) = (self.rows.div_ceil(k), self.cols.div_ceil(k));
        let mut out = Map::new(rows, cols);
        out.terrain = self.terrain.scaled(1.0 / k as f64, None);
        if let Some(costs) = &self.terrain.costs {
            let mut sum = vec![0.0f64; rows * cols];
            let mut count = vec![0u32; rows * cols];
            for (i, (&c, &cell)) in costs.iter().zip(&self.cells).enumerate() {
                let b = (i / self.cols / k) * cols + (i % self.cols) / k;
                if cell.passable() {
                    sum[b] += f64::from(c);
                    count[b] += 1;
                }
            }
            let coarse = sum
                .iter()
                .zip(&count)
                .map(|(&s, &n)| {
                    if n == 0 {
                        1.0
                    } else {
                        ((s / f64::from(n)) as f32).max(1.0)
                    }
                })
                .collect();
            out.terrain.costs = Some(coarse);
        }
        for r in 0..self.rows {
            for c in 0..self.cols {
                let cell = self.cells[r * self.cols + c];
                let o = &mut out.cells[(r / k) * cols + c / k];
                // Priority: special cells > obstacle > free.
                let rank = |x: Cell| match x {
                    Cell::Free => 0,
                    Cell::Obstacle => 1,
                    _ => 2,
                };
                if rank(cell) > rank(*o) {
                    *o = cell;
                }
            }
        }
        Ok(out)
    }

    /// [`Map::coarsen`], refusing ([`MapError::CoarsenLoses`]) when two of the
    /// start, the goal and the stops would share a block and one be lost.
    pub fn coarsen_checked(&self, k: usize) -> Result<Map, MapError> {
        if k == 0 {
            return Err(MapError::BadFactor);
        }
        let name = |x: Cell| match x {
            Cell::Start => "start",
            Cell::Goal => "goal",
            _ => "stopover",
        };
        let cols = self.cols.div_ceil(k);
        let mut seen: std::collections::HashMap<usize, Pos> = std::collections::HashMap::new();
        for (i, &cell) in self.cells.iter().enumerate() {
            if matches!(cell, Cell::Free | Cell::Obstacle) {
                continue;
            }
            let (r, c) = self.pos(i);
            let block = (r / k, c / k);
            if let Some(&kept_at) = seen.get(&(block.0 * cols + block.1)) {
                return Err(MapError::CoarsenLoses {
                    k,
                    lost: name(cell),
                    lost_at: (r, c),
                    kept: name(self.cells[kept_at.0 * self.cols + kept_at.1]),
                    kept_at,
                    block,
                });
            }
            seen.insert(block.0 * cols + block.1, (r, c));
        }
        self.coarsen(k)
    }

    /// A map of random obstacles with the given density (0..1), start top-left and
    /// goal bottom-right kept free. Deterministic for a seed.
    pub fn random(rows: usize, cols: usize, density: f64, seed: u64) -> Map {
        let mut rng = SplitMix(seed);
        let mut m = Map::new(rows, cols);
        for c in m.cells.iter_mut() {
            if rng.unit() < density {
                *c = Cell::Obstacle;
            }
        }
        if rows * cols >= 2 {
            m.set((0, 0), Cell::Start);
            m.set((rows - 1, cols - 1), Cell::Goal);
        }
        m
    }

    /// A perfect maze (recursive backtracker) with one-cell corridors and walls,
    /// start top-left and goal bottom-right. Deterministic for a seed.
    pub fn maze(rows: usize, cols: usize, seed: u64) -> Map {
        let mut m = Map::new(rows, cols);
        m.cells.fill(Cell::Obstacle);
        if rows == 0 || cols == 0 {
            return m;
        }
        let mut rng = SplitMix(seed);
        // Corridor cells sit on even (row, col); walls between them are carved.
        let (cr, cc) = (rows.div_ceil(2), cols.div_ceil(2));
        let mut visited = vec![false; cr * cc];
        let mut stack = vec![(0usize, 0usize)];
        visited[0] = true;
        m.set((0, 0), Cell::Free);
        while let Some(&(r, c)) = stack.last() {
            let mut next = [(0usize, 0usize); 4];
            let mut n = 0;
            let cand = [
                (r.wrapping_sub(1), c),
                (r + 1, c),
                (r, c.wrapping_sub(1)),
                (r, c + 1),
            ];
            for (nr, nc) in cand {
                if nr < cr && nc < cc && !visited[nr * cc + nc] {
                    next[n] = (nr, nc);
                    n += 1;
                }
            }
            if n == 0 {
                stack.pop();
                continue;
            }
            let (nr, nc) = next[(rng.next() % n as u64) as usize];
            visited[nr * cc + nc] = true;
            m.set((r + nr, c + nc), Cell::Free); // the wall between
            m.set((2 * nr, 2 * nc), Cell::Free);
            stack.push((nr, nc));
        }
        // The goal: the last corridor cell, bottom-right.
        let goal = (2 * (cr - 1), 2 * (cc - 1));
        m.set((0, 0), Cell::Start);
        if goal != (0, 0) {
            m.set(goal, Cell::Goal);
        }
        m
    }
}

/// A validated map: exactly one start and one goal, stops listed. Planners take only this.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The map itself.
    pub map: Map,
    /// The start cell.
    pub start: Pos,
    /// The goal cell.
    pub goal: Pos,
    /// Stopovers, in row-major order (the planner chooses the visiting order).
    pub stops: Vec<Pos>,
}

impl Problem {
    /// Rows of the map.
    pub fn rows(&self) -> usize {
        self.map.rows
    }

    /// Columns of the map.
    pub fn cols(&self) -> usize {
        self.map.cols
    }

    /// Passability of every cell, row-major.
    pub fn passable(&self) -> Vec<bool> {
        self.map.cells.iter().map(|c| c.passable()).collect()
    }

    /// The same problem without its stopovers (start to goal only).
    pub fn without_stops(&self) -> Problem {
        let mut map = self.map.clone();
        for &s in &self.stops {
            map.set(s, Cell::Free);
        }
        Problem {
            map,
            start: self.start,
            goal: self.goal,
            stops: Vec::new(),
        }
    }
}

/// A tiny deterministic generator (SplitMix64): generators need no `rand` dependency.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_errors_are_typed() {
        assert_eq!(Map::new(0, 3).problem(), Err(MapError::Empty));
        assert_eq!(Map::new(3, 3).problem(), Err(MapError::NoStart));
        let mut m = Map::new(3, 3);
        m.set((0, 0), Cell::Start);
        assert_eq!(m.problem(), Err(MapError::NoGoal));
        m.set((0, 1), Cell::Start);
        assert!(matches!(
            m.problem(),
            Err(MapError::SeveralStarts { count: 2, .. })
        ));
        m.set((0, 1), Cell::Goal);
        m.set((2, 2), Cell::Goal);
        assert!(matches!(m.problem(), Err(MapError::SeveralGoals { .. })));
        m.set((2, 2), Cell::Stopover);
        let p = m.problem().unwrap();
        assert_eq!((p.start, p.goal, p.stops), ((0, 0), (0, 1), vec![(2, 2)]));
        assert!(matches!(
            Map::new(MAX_SIDE + 1, 1).problem(),
            Err(MapError::TooLarge { .. })
        ));
    }

    #[test]
    fn paint_keeps_start_and_goal_unique() {
        let mut m = Map::reset(4, 4);
        m.paint((2, 2), Cell::Start);
        assert_eq!(m.find(Cell::Start), vec![(2, 2)]);
        assert_eq!(m.get((0, 0)), Some(Cell::Free));
    }

    #[test]
    fn refine_follows_the_study() {
        let mut m = Map::new(2, 2);
        m.set((0, 1), Cell::Obstacle);
        m.set((1, 0), Cell::Start);
        m.set((1, 1), Cell::Goal);
        let r = m.refine(3).unwrap();
        assert_eq!((r.rows(), r.cols()), (6, 6));
        for row in 0..3 {
            for col in 3..6 {
                assert_eq!(r.get((row, col)), Some(Cell::Obstacle));
            }
        }
        assert_eq!(r.find(Cell::Start), vec![(3, 0)]);
        assert_eq!(r.find(Cell::Goal), vec![(3, 3)]);
        assert_eq!(r.find(Cell::Obstacle).len(), 9);
        // Coarsening undoes refinement.
        assert_eq!(r.coarsen(3).unwrap(), m);
    }

    #[test]
    fn generators_are_valid_and_deterministic() {
        let a = Map::maze(21, 31, 7);
        assert_eq!(a, Map::maze(21, 31, 7));
        assert!(a.problem().is_ok());
        let r = Map::random(30, 30, 0.25, 1);
        assert!(r.problem().is_ok());
        let obstacles = r.find(Cell::Obstacle).len();
        assert!((150..300).contains(&obstacles), "{obstacles}");
    }
}
