//! Where Jump Point Search's jumps stop, read from the bit planes as it goes
//! ([`BitGrid`]) or looked up in a table made once per map ([`JumpTable`],
//! JPS+'s precomputation: Harabor & Grastien 2012, Rabin 2015).
//!
//! A search of one map asked many times (a MovingAI scenario: a thousand
//! problems on one map) pays for the table once and then finds every straight
//! jump in one read and every diagonal run's length in another, where the bit
//! planes take a scan of five 64-cell windows and three cell reads per
//! diagonal step. A single plan on a big map keeps the bit planes: the table
//! costs 16 bytes a cell and a pass over the map.
//!
//! ```
//! use tomstar::planner::bitgrid::BitGrid;
//! use tomstar::planner::jps::{JpsSearch, JpsState, Step};
//! use tomstar::planner::jumps::JumpTable;
//!
//! // A wall with a gap at the bottom; the table answers as the planes do.
//! let passable: Vec<bool> = (0..20).map(|i| i % 5 != 2 || i / 5 == 3).collect();
//! let table = JumpTable::new(BitGrid::new(4, 5, &passable)).map_err(|_| "too wide")?;
//! let mut state = JpsState::default();
//! let mut search = JpsSearch::new(&table, &mut state, 0, 4, false);
//! assert_eq!(search.finish(), Step::Found);
//! let (_, length) = search.path().unwrap();
//! // Round the wall's foot, no corner cut: six straight steps, two diagonals.
//! assert!((length - (6.0 + 2.0 * std::f64::consts::SQRT_2)).abs() < 1e-9);
//! # Ok::<(), &str>(())
//! ```

use super::bitgrid::{BitGrid, EAST, NORTH, SOUTH, WEST};

/// What JPS asks of the grid: single cells, straight jumps and diagonal runs.
pub trait Jumps {
    /// The grid itself (cells, size).
    fn bits(&self) -> &BitGrid;

    /// The straight jump from `(r, c)` in direction `dir` (east, west, south,
    /// north): where it stops (a blocked cell, possibly the border at -1 or
    /// `rows`/`cols`, or a jump point) as the row or column along the move,
    /// and whether it is a jump point.
    fn straight(&self, r: usize, c: usize, dir: usize) -> (isize, bool);

    /// How many diagonal steps `(dr, dc)` (each ±1) can be taken in a row from
    /// `(r, c)` without cutting a corner: each needs both side cells and the
    /// diagonal cell free.
    fn diagonal_run(&self, r: usize, c: usize, dr: isize, dc: isize) -> usize;
}

impl Jumps for BitGrid {
    #[inline(always)]
    fn bits(&self) -> &BitGrid {
        self
    }

    #[inline(always)]
    fn straight(&self, r: usize, c: usize, dir: usize) -> (isize, bool) {
        self.scan(r, c, dir)
    }

    #[inline(always)]
    fn diagonal_run(&self, r: usize, c: usize, dr: isize, dc: isize) -> usize {
        let (mut r, mut c) = (r as isize, c as isize);
        let mut n = 0;
        while self.open(r + dr, c) && self.open(r, c + dc) && self.open(r + dr, c + dc) {
            (r, c) = (r + dr, c + dc);
            n += 1;
        }
        n
    }
}

/// The straight jumps and diagonal runs of every cell of one map, made once.
/// Distances are kept in 15 bits: maps up to 32,766 cells on a side.
#[derive(Debug, Clone)]
pub struct JumpTable {
    bits: BitGrid,
    /// Per cell, east, west, south, north: the distance to where the jump
    /// stops, with the top bit set when it stops at a jump point.
    straight: Vec<[u16; 4]>,
    /// Per cell, the diagonal runs (south-east, south-west, north-east,
    /// north-west; see [`diagonal_slot`]).
    diagonal: Vec<[u16; 4]>,
}

const JUMP_POINT: u16 = 1 << 15;

/// The slot of a diagonal direction in [`JumpTable::diagonal`].
#[inline(always)]
fn diagonal_slot(dr: isize, dc: isize) -> usize {
    usize::from(dc < 0) + 2 * usize::from(dr < 0)
}

impl JumpTable {
    /// The table of `bits`'s map, O(cells); the bit planes back when a side
    /// is too long for its 15-bit distances (JPS then scans them).
    pub fn new(bits: BitGrid) -> Result<JumpTable, Box<BitGrid>> {
        let (rows, cols) = (bits.rows(), bits.cols());
        if rows.max(cols) >= usize::from(JUMP_POINT) - 1 {
            return Err(Box::new(bits));
        }
        let (free, w) = bits.padded();
        // Cell (r, c) of the table and its padded index.
        let at = |r: usize, c: usize| (r * cols + c, (r + 1) * w + c + 1);
        let mut straight = vec![[0u16; 4]; rows * cols];
        // A jump along `step` (a padded offset) stops at a blocked cell, or at
        // a free cell whose side cell (`side`, either way) is free while the
        // side cell just behind it is blocked (the pruning rule of `jps`).
        // Each line is swept against the move, so a cell's entry is the next
        // cell's, one further; every sweep runs along rows (cache order).
        let entry = |p: usize, step: usize, side: usize, next: Option<u16>| -> u16 {
            let back = p.wrapping_sub(step);
            if !free[p] {
                1
            } else if (free[p + side] && !free[back + side])
                || (free[p - side] && !free[back - side])
            {
                1 | JUMP_POINT
            } else {
                // A free next cell is inside the map: its entry is known.
                next.map_or(1, |n| n + 1)
            }
        };
        for r in 0..rows {
            for c in (0..cols).rev() {
                let (i, p) = at(r, c);
                let next = (c + 1 < cols).then(|| straight[i + 1][EAST]);
                straight[i][EAST] = entry(p + 1, 1, w, next);
            }
            for c in 0..cols {
                let (i, p) = at(r, c);
                let next = (c > 0).then(|| straight[i - 1][WEST]);
                straight[i][WEST] = entry(p - 1, 1usize.wrapping_neg(), w, next);
            }
        }
        for r in (0..rows).rev() {
            for c in 0..cols {
                let (i, p) = at(r, c);
                let next = (r + 1 < rows).then(|| straight[i + cols][SOUTH]);
                straight[i][SOUTH] = entry(p + w, w, 1, next);
            }
        }
        for r in 0..rows {
            for c in 0..cols {
                let (i, p) = at(r, c);
                let next = (r > 0).then(|| straight[i - cols][NORTH]);
                straight[i][NORTH] = entry(p - w, w.wrapping_neg(), 1, next);
            }
        }
        let mut diagonal = vec![[0u16; 4]; rows * cols];
        for (dr, dc) in [(1isize, 1isize), (1, -1), (-1, 1), (-1, -1)] {
            let slot = diagonal_slot(dr, dc);
            let (vertical, horizontal) = (dr * w as isize, dc);
            // Swept against the move's rows: the next cell's run is known.
            for k in 0..rows {
                let r = if dr > 0 { rows - 1 - k } else { k };
                for c in 0..cols {
                    let (i, p) = at(r, c);
                    let p = p as isize;
                    let legal = free[(p + vertical) as usize]
                        && free[(p + horizontal) as usize]
                        && free[(p + vertical + horizontal) as usize];
                    diagonal[i][slot] = if legal {
                        let n = (i as isize + dr * cols as isize + dc) as usize;
                        diagonal[n][slot] + 1
                    } else {
                        0
                    };
                }
            }
        }
        Ok(JumpTable {
            bits,
            straight,
            diagonal,
        })
    }
}

impl Jumps for JumpTable {
    #[inline(always)]
    fn bits(&self) -> &BitGrid {
        &self.bits
    }

    #[inline(always)]
    fn straight(&self, r: usize, c: usize, dir: usize) -> (isize, bool) {
        let e = self.straight[r * self.bits.cols() + c][dir];
        let k = isize::from((e & !JUMP_POINT) as i16);
        let (r, c) = (r as isize, c as isize);
        let along = match dir {
            EAST => c + k,
            WEST => c - k,
            SOUTH => r + k,
            _ => r - k,
        };
        (along, e & JUMP_POINT != 0)
    }

    #[inline(always)]
    fn diagonal_run(&self, r: usize, c: usize, dr: isize, dc: isize) -> usize {
        usize::from(self.diagonal[r * self.bits.cols() + c][diagonal_slot(dr, dc)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The table gives what the bit planes give, for every cell (free or
        /// not) and direction.
        #[test]
        fn the_table_answers_as_the_planes_do(
            rows in 1usize..40,
            cols in 1usize..140,
            seed in any::<u64>(),
            density in 0.0f64..0.6,
        ) {
            let passable = crate::planner::bitgrid::random_mask(rows * cols, &mut (seed | 1), density);
            let bits = BitGrid::new(rows, cols, &passable);
            let Ok(table) = JumpTable::new(bits.clone()) else {
                return Err(TestCaseError::fail("no table"));
            };
            for r in 0..rows {
                for c in 0..cols {
                    for dir in [EAST, WEST, SOUTH, NORTH] {
                        prop_assert_eq!(table.straight(r, c, dir), bits.straight(r, c, dir), "({}, {}) dir {}", r, c, dir);
                    }
                    for (dr, dc) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
                        prop_assert_eq!(table.diagonal_run(r, c, dr, dc), bits.diagonal_run(r, c, dr, dc));
                    }
                }
            }
        }
    }
}
