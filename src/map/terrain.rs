//! A map's terrain settings: cell costs, the robot's clearance and Nav2-style
//! inflation, with their validation. The rules they stand for, and the field
//! of blocked cells and costs they give on a map, are in [`crate::terrain`],
//! which sits above the map; the map holds only these settings.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The extra cost of inflation at the edge of the cleared zone (see the
/// rules in [`crate::terrain`]).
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
}
