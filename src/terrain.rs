//! Terrain costs and the robot's clearance: what a map's ground costs to cross
//! and how close to an obstacle the robot's centre may come.
//!
//! The rules, the one definition every planner, the checker and the editor use:
//!
//! - **Cost.** Each traversable cell has a cost `c >= 1` (1 = plain floor).
//!   A step from `a` to `b` costs its length (1 or sqrt 2) times
//!   `(c(a) + c(b)) / 2`. With every cost 1 a path's cost is its length.
//! - **Clearance** (hard): with the robot's radius `R` in cells (a real `>= 0`),
//!   a free cell whose centre lies within Euclidean distance `<= R` of the
//!   centre of an obstacle cell is blocked (the map's border is not an
//!   obstacle). `R = 0` blocks nothing.
//! - **Inflation** (soft, after Nav2's inflation layer, `inflation_radius` and
//!   `cost_scaling_factor`): a passable cell at distance `d` from the nearest
//!   obstacle centre, with `R < d <= radius`, costs
//!   `c + INFLATION_PEAK * exp(-scale * (d - R))` instead of `c`.
//!   [`INFLATION_PEAK`] = 4 puts the cell at the edge of the cleared zone at
//!   five times plain floor, as NavFn's `50 + 0.8 * 252` against its neutral
//!   cost 50.
//!
//! ```
//! use tomstar::map::{Cell, Map};
//! use tomstar::terrain::Terrain;
//!
//! let mut map = Map::new(1, 5);
//! map.set((0, 0), Cell::Obstacle);
//! map.set_terrain(Terrain { clearance: 1.5, ..Terrain::default() })?;
//! let field = map.terrain().field(&map);
//! // (0, 1) is 1 from the obstacle: cleared; (0, 2) is 2 away: free.
//! assert_eq!(field.blocked, vec![true, true, false, false, false]);
//! assert!(field.costs.is_none()); // no costs: uniform
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::map::{Cell, Map};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The extra cost of inflation at the edge of the cleared zone (see the module docs).
pub const INFLATION_PEAK: f64 = 4.0;

/// The largest cell cost: a million times plain floor. Dearer cells are as
/// good as walls for every planner, and TOM's conductivities (their
/// inverses) would span more orders of magnitude than its factorisation
/// holds (`1,3e38` made the Cholesky fail).
pub const MAX_COST: f32 = 1e6;

/// Whether `c` is a cell cost: finite, from 1 to [`MAX_COST`].
pub fn valid_cost(c: f32) -> bool {
    c.is_finite() && (1.0..=MAX_COST).contains(&c)
}

/// Nav2-style inflation: cells within `radius` of an obstacle cost more,
/// falling off as `exp(-scale * (d - clearance))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Inflation {
    /// How far from an obstacle centre inflation reaches, in cells (Nav2's `inflation_radius`).
    pub radius: f64,
    /// How fast the extra cost falls off, per cell (Nav2's `cost_scaling_factor`).
    pub scale: f64,
}

impl Inflation {
    /// The extra cost of a cell at distance `d` from the nearest obstacle
    /// centre, for a robot of clearance `clearance` (0 outside the radius).
    pub fn extra(&self, d: f64, clearance: f64) -> f64 {
        if d > self.radius {
            0.0
        } else {
            INFLATION_PEAK * (-self.scale * (d - clearance).max(0.0)).exp()
        }
    }
}

/// Why a terrain setting is rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TerrainError {
    /// The cost array does not have one value per cell.
    #[error("the costs have {got} values, the {rows}x{cols} map needs {}", rows * cols)]
    Shape {
        /// Values given.
        got: usize,
        /// Map rows.
        rows: usize,
        /// Map columns.
        cols: usize,
    },
    /// A cost below 1, above [`MAX_COST`], NaN or infinite.
    #[error("the cost {value} at {pos:?} is not a number from 1 to {MAX_COST}")]
    BadCost {
        /// The value.
        value: f64,
        /// Its cell.
        pos: (usize, usize),
    },
    /// A negative, NaN or infinite clearance.
    #[error("the clearance {0} is not a finite number >= 0")]
    BadClearance(f64),
    /// A negative, NaN or infinite inflation radius or scale.
    #[error("the inflation {radius},{scale} needs a finite radius >= 0 and a finite scale >= 0")]
    BadInflation {
        /// The radius.
        radius: f64,
        /// The scale.
        scale: f64,
    },
}

/// A map's terrain: per-cell costs (none = every cost 1), the robot's
/// clearance and inflation. The default changes nothing.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Terrain {
    /// Cost per cell, row-major, every value finite and `>= 1` (values on
    /// obstacle cells are kept but never used); `None`: uniform cost 1.
    pub costs: Option<Vec<f32>>,
    /// The robot's radius in cells (0: a point robot).
    pub clearance: f64,
    /// Soft costs near obstacles.
    pub inflation: Option<Inflation>,
}

// Costs are validated finite, so comparing their bits is an equivalence.
impl PartialEq for Terrain {
    fn eq(&self, o: &Terrain) -> bool {
        let bits = |c: &Option<Vec<f32>>| {
            c.as_ref()
                .map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        };
        bits(&self.costs) == bits(&o.costs)
            && self.clearance.to_bits() == o.clearance.to_bits()
            && self
                .inflation
                .map(|i| (i.radius.to_bits(), i.scale.to_bits()))
                == o.inflation.map(|i| (i.radius.to_bits(), i.scale.to_bits()))
    }
}
impl Eq for Terrain {}

/// What the planners see of a terrain on one map: the cells the clearance
/// blocks and the cost of every cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Passable cells the clearance blocks, row-major (obstacles are `true` too).
    pub blocked: Vec<bool>,
    /// Cost per cell (terrain plus inflation), `None` when every passable cell costs 1.
    pub costs: Option<Vec<f32>>,
    /// The least cost of a passable, unblocked cell (1 when there is none).
    pub least: f64,
}

impl Terrain {
    /// Whether this terrain changes nothing (every cost 1, no clearance, no inflation).
    pub fn is_plain(&self) -> bool {
        self.costs.is_none() && self.clearance == 0.0 && self.inflation.is_none()
    }

    /// The clearance and the inflation for a mesh `factor` times finer (radii
    /// in cells grow by it, the fall-off per cell shrinks by it), with `costs`.
    pub fn scaled(&self, factor: f64, costs: Option<Vec<f32>>) -> Terrain {
        Terrain {
            costs,
            clearance: self.clearance * factor,
            inflation: self.inflation.map(|i| Inflation {
                radius: i.radius * factor,
                scale: i.scale / factor,
            }),
        }
    }

    /// Checks the values against a map of `rows x cols`.
    pub fn validate(&self, rows: usize, cols: usize) -> Result<(), TerrainError> {
        if let Some(c) = &self.costs {
            if c.len() != rows * cols {
                return Err(TerrainError::Shape {
                    got: c.len(),
                    rows,
                    cols,
                });
            }
            if let Some(i) = c.iter().position(|&x| !valid_cost(x)) {
                return Err(TerrainError::BadCost {
                    value: f64::from(c[i]),
                    pos: (i / cols.max(1), i % cols.max(1)),
                });
            }
        }
        if !(self.clearance.is_finite() && self.clearance >= 0.0) {
            return Err(TerrainError::BadClearance(self.clearance));
        }
        if let Some(i) = self.inflation {
            let ok = |x: f64| x.is_finite() && x >= 0.0;
            if !(ok(i.radius) && ok(i.scale)) {
                return Err(TerrainError::BadInflation {
                    radius: i.radius,
                    scale: i.scale,
                });
            }
        }
        Ok(())
    }

    /// The cost of cell `i` before inflation (1 without costs).
    pub fn cost(&self, i: usize) -> f64 {
        self.costs
            .as_ref()
            .and_then(|c| c.get(i))
            .map_or(1.0, |&c| f64::from(c))
    }

    /// The blocked cells and the cost of every cell on `map` (whose terrain
    /// this is, validated).
    pub fn field(&self, map: &Map) -> Field {
        let cells = map.cells();
        let n = cells.len();
        let mut blocked: Vec<bool> = cells.iter().map(|&c| c == Cell::Obstacle).collect();
        let reach = self
            .inflation
            .map_or(self.clearance, |i| i.radius.max(self.clearance));
        let dist2 = (reach > 0.0).then(|| obstacle_distance2(map));
        if let Some(d2) = &dist2 {
            let r2 = self.clearance * self.clearance;
            for (b, &d) in blocked.iter_mut().zip(d2) {
                if d <= r2 {
                    *b = true;
                }
            }
        }
        let mut costs: Option<Vec<f32>> = self.costs.clone();
        if let (Some(inf), Some(d2)) = (self.inflation, &dist2) {
            let c = costs.get_or_insert_with(|| vec![1.0; n]);
            for i in 0..n {
                if !blocked[i] && d2[i].is_finite() {
                    let extra = inf.extra(d2[i].sqrt(), self.clearance);
                    if extra > 0.0 {
                        c[i] = (f64::from(c[i]) + extra) as f32;
                    }
                }
            }
        }
        let mut least = f64::INFINITY;
        if let Some(c) = &costs {
            for i in 0..n {
                if !blocked[i] {
                    least = least.min(f64::from(c[i]));
                }
            }
            // Every cost 1 on the passable cells: the uniform fast path.
            if (0..n).all(|i| blocked[i] || c[i] == 1.0) {
                costs = None;
            }
        }
        Field {
            blocked,
            costs,
            least: if least.is_finite() { least } else { 1.0 },
        }
    }
}

/// Squared Euclidean distance from every cell centre to the nearest obstacle
/// cell centre (infinite on a map without obstacles): Felzenszwalb and
/// Huttenlocher's exact transform, one pass down the columns, one along the rows.
pub fn obstacle_distance2(map: &Map) -> Vec<f64> {
    let (rows, cols) = (map.rows(), map.cols());
    // A large finite stand-in for "no obstacle" keeps the parabola arithmetic finite.
    const FAR: f64 = 1e30;
    let mut d: Vec<f64> = map
        .cells()
        .iter()
        .map(|&c| if c == Cell::Obstacle { 0.0 } else { FAR })
        .collect();
    let mut f = Vec::new();
    let mut out = Vec::new();
    let mut v = Vec::new();
    let mut z = Vec::new();
    for c in 0..cols {
        f.clear();
        f.extend((0..rows).map(|r| d[r * cols + c]));
        transform_1d(&f, &mut out, &mut v, &mut z);
        for r in 0..rows {
            d[r * cols + c] = out[r];
        }
    }
    for r in 0..rows {
        f.clear();
        f.extend_from_slice(&d[r * cols..(r + 1) * cols]);
        transform_1d(&f, &mut out, &mut v, &mut z);
        d[r * cols..(r + 1) * cols].copy_from_slice(&out);
    }
    for x in d.iter_mut() {
        if *x >= FAR * 0.5 {
            *x = f64::INFINITY;
        }
    }
    d
}

/// The 1D squared distance transform of `f` (the lower envelope of parabolas).
fn transform_1d(f: &[f64], out: &mut Vec<f64>, v: &mut Vec<usize>, z: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, 0.0);
    if n == 0 {
        return;
    }
    v.clear();
    v.resize(n, 0);
    z.clear();
    z.resize(n + 1, 0.0);
    let mut k = 0usize;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let meet = |q: usize, p: usize| {
        ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64)
    };
    for q in 1..n {
        let mut s = meet(q, v[k]);
        // z[0] is minus infinity, so k never goes below 0.
        while s <= z[k] {
            k -= 1;
            s = meet(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    let mut k = 0usize;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *o = dq * dq + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the nearest obstacle centre by trying every obstacle.
    fn brute(map: &Map) -> Vec<f64> {
        let obstacles = map.find(Cell::Obstacle);
        (0..map.cells().len())
            .map(|i| {
                let (r, c) = map.pos(i);
                obstacles
                    .iter()
                    .map(|&(a, b)| {
                        let (dr, dc) = (r as f64 - a as f64, c as f64 - b as f64);
                        dr * dr + dc * dc
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    #[test]
    fn the_distance_transform_is_exact() {
        for seed in 0..40 {
            let (r, c) = (1 + (seed % 9) as usize, 1 + (seed % 13) as usize);
            let m = Map::random(r, c, 0.15 * (seed % 4) as f64, seed);
            assert_eq!(obstacle_distance2(&m), brute(&m), "seed {seed}");
        }
    }

    #[test]
    fn clearance_blocks_within_r_and_inflation_falls_off() {
        let mut m = Map::new(1, 6);
        m.set((0, 0), Cell::Obstacle);
        let t = Terrain {
            costs: None,
            clearance: 1.0,
            inflation: Some(Inflation {
                radius: 3.0,
                scale: 1.0,
            }),
        };
        let f = t.field(&m);
        assert_eq!(f.blocked, vec![true, true, false, false, false, false]);
        let c = f.costs.unwrap();
        // d = 2: 1 + 4 e^-1; d = 3: 1 + 4 e^-2; d = 4: beyond the radius.
        assert!((f64::from(c[2]) - (1.0 + 4.0 * (-1.0f64).exp())).abs() < 1e-6);
        assert!((f64::from(c[3]) - (1.0 + 4.0 * (-2.0f64).exp())).abs() < 1e-6);
        assert_eq!(c[4], 1.0);
        assert_eq!(f.least, 1.0);
    }

    #[test]
    fn validation_names_the_bad_value() {
        let t = Terrain {
            costs: Some(vec![1.0, 0.5, 1.0, 1.0]),
            ..Terrain::default()
        };
        assert_eq!(
            t.validate(2, 2),
            Err(TerrainError::BadCost {
                value: 0.5,
                pos: (0, 1)
            })
        );
        assert!(matches!(t.validate(1, 3), Err(TerrainError::Shape { .. })));
        let t = Terrain {
            clearance: f64::NAN,
            ..Terrain::default()
        };
        assert!(t.validate(1, 1).is_err());
    }
}
