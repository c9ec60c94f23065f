//! An office floor plan generator: rooms split off one another by two-cell
//! walls (binary space partitioning), each wall with a door two to four cells
//! wide (a second door on some walls, so that there is more than one way
//! round), and rows of desks inside the rooms. The hybrid planner's benchmark
//! uses it: on such maps coarsening "a block with any obstacle is an obstacle"
//! closes every door.

use super::{Cell, Map, SplitMix};

/// Wall thickness in cells.
const WALL: usize = 2;
/// Desks keep this many free cells from a room's walls, so that every door
/// opens onto free floor and a room stays connected round its desks.
const AISLE: usize = 4;

/// One wall of the partition: rows `r0..r1`, columns `c0..c1`.
struct Wall {
    r0: usize,
    r1: usize,
    c0: usize,
    c1: usize,
}

impl Map {
    /// The least room side [`Map::office`] builds (a smaller `room` is
    /// raised to it): a room's desks keep their aisle from its walls.
    pub const OFFICE_MIN_ROOM: usize = 2 * AISLE + 4;

    /// Whether [`Map::office`] of this size makes a single room for `room`:
    /// a split needs both halves of the longer side to be rooms.
    pub fn office_is_one_room(rows: usize, cols: usize, room: usize) -> bool {
        rows.max(cols) < 3 * WALL + 2 * room.max(Self::OFFICE_MIN_ROOM)
    }

    /// An office floor plan of `rows x cols`: rooms of side `room` to about
    /// twice that (see the module), start in the top-left room and goal in
    /// the bottom-right one. Every free cell connects to every other.
    /// Deterministic for a seed.
    ///
    /// ```
    /// use tomstar::map::{Cell, Map};
    /// let m = Map::office(300, 400, 40, 7);
    /// assert_eq!(m.find(Cell::Start), vec![(6, 6)]);
    /// let p = m.problem()?;
    /// let r = tomstar::planner::plan(
    ///     &p,
    ///     &tomstar::planner::PlannerSpec::AStar(Default::default()),
    ///     &mut tomstar::planner::NoObserver,
    /// )?;
    /// assert!(r.found);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn office(rows: usize, cols: usize, room: usize, seed: u64) -> Map {
        let mut m = Map::new(rows, cols);
        if rows < 2 * WALL + 2 * AISLE + 2 || cols < 2 * WALL + 2 * AISLE + 2 {
            return m;
        }
        let room = room.max(Self::OFFICE_MIN_ROOM);
        let mut rng = SplitMix(seed);
        for r in 0..rows {
            for c in 0..cols {
                if r < WALL || c < WALL || r >= rows - WALL || c >= cols - WALL {
                    m.cells[r * cols + c] = Cell::Obstacle;
                }
            }
        }
        let mut walls = Vec::new();
        let mut leaves = Vec::new();
        let mut regions = vec![(WALL, rows - WALL, WALL, cols - WALL)];
        while let Some((r0, r1, c0, c1)) = regions.pop() {
            let (h, w) = (r1 - r0, c1 - c0);
            // Split the longer side while both halves can stay a room.
            let across_rows = h >= w;
            let side = if across_rows { h } else { w };
            if side < 2 * room + WALL {
                leaves.push((r0, r1, c0, c1));
                continue;
            }
            let lo = room;
            let hi = side - room - WALL;
            let at = lo + (rng.next() % (hi - lo + 1) as u64) as usize;
            if across_rows {
                let y = r0 + at;
                walls.push(Wall {
                    r0: y,
                    r1: y + WALL,
                    c0,
                    c1,
                });
                regions.push((r0, y, c0, c1));
                regions.push((y + WALL, r1, c0, c1));
            } else {
                let x = c0 + at;
                walls.push(Wall {
                    r0,
                    r1,
                    c0: x,
                    c1: x + WALL,
                });
                regions.push((r0, r1, c0, x));
                regions.push((r0, r1, x + WALL, c1));
            }
        }
        for w in &walls {
            for r in w.r0..w.r1 {
                m.cells[r * cols + w.c0..r * cols + w.c1].fill(Cell::Obstacle);
            }
        }
        for (r0, r1, c0, c1) in leaves {
            desks(&mut m, (r0, r1, c0, c1), &mut rng);
        }
        // Doors last, so that no wall built after a door closes it.
        for w in &walls {
            let doors = if rng.unit() < 0.3 { 2 } else { 1 };
            for _ in 0..doors {
                let width = 2 + (rng.next() % 3) as usize;
                let vertical = w.c1 - w.c0 == WALL;
                let span = if vertical { w.r1 - w.r0 } else { w.c1 - w.c0 };
                // Away from the wall's ends, where it meets other walls.
                if span < width + 2 * AISLE {
                    continue;
                }
                let at = AISLE + (rng.next() % (span - width - 2 * AISLE + 1) as u64) as usize;
                for i in at..at + width {
                    for t in 0..WALL {
                        let (r, c) = if vertical {
                            (w.r0 + i, w.c0 + t)
                        } else {
                            (w.r0 + t, w.c0 + i)
                        };
                        m.cells[r * cols + c] = Cell::Free;
                    }
                }
            }
        }
        let (s, g) = (
            (WALL + AISLE, WALL + AISLE),
            (rows - WALL - AISLE - 1, cols - WALL - AISLE - 1),
        );
        m.set(s, Cell::Start);
        m.set(g, Cell::Goal);
        m
    }
}

/// Rows of desks (3 cells deep, 6 to 12 wide) inside a room, an aisle from
/// its walls and three free cells between desks.
fn desks(m: &mut Map, (r0, r1, c0, c1): (usize, usize, usize, usize), rng: &mut SplitMix) {
    let cols = m.cols;
    let (top, bottom) = (r0 + AISLE, r1.saturating_sub(AISLE));
    let (left, right) = (c0 + AISLE, c1.saturating_sub(AISLE));
    let mut r = top;
    while r + 3 <= bottom {
        let mut c = left;
        while c < right {
            let width = 6 + (rng.next() % 7) as usize;
            if c + width > right {
                break;
            }
            if rng.unit() < 0.7 {
                for y in r..r + 3 {
                    m.cells[y * cols + c..y * cols + c + width].fill(Cell::Obstacle);
                }
            }
            c += width + 3;
        }
        r += 3 + 4;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every free cell is reachable from the start (4-connected, so no move
    /// squeezes between two obstacles), for several sizes and seeds.
    #[test]
    fn every_room_is_reachable() {
        for (rows, cols, room, seed) in [(300, 400, 40, 7), (200, 200, 12, 1), (97, 151, 30, 3)] {
            let m = Map::office(rows, cols, room, seed);
            let start = m.find(Cell::Start)[0];
            let mut seen = vec![false; rows * cols];
            let mut stack = vec![start];
            seen[m.index(start)] = true;
            while let Some((r, c)) = stack.pop() {
                for (dr, dc) in [(0isize, 1isize), (1, 0), (0, -1), (-1, 0)] {
                    let (Some(nr), Some(nc)) = (r.checked_add_signed(dr), c.checked_add_signed(dc))
                    else {
                        continue;
                    };
                    if m.get((nr, nc)).is_some_and(Cell::passable) && !seen[m.index((nr, nc))] {
                        seen[m.index((nr, nc))] = true;
                        stack.push((nr, nc));
                    }
                }
            }
            let free = m.cells().iter().filter(|c| c.passable()).count();
            let reached = seen.iter().filter(|&&s| s).count();
            assert_eq!(reached, free, "{rows}x{cols} room {room} seed {seed}");
            // Walls and desks: an office, not an empty hall.
            assert!(free < rows * cols * 9 / 10);
        }
    }
}
