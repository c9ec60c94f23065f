//! Cells and metres: a map's world frame, as ROS map_server defines it.
//!
//! A map_server map has a resolution (metres per cell) and an origin
//! `[x, y, yaw]`: the pose of the lower-left corner of the lower-left pixel
//! in the world. The image's first row is the top of the map, so grid row
//! `r` (0 at the top, as everywhere in tomstar) is map_server's map row
//! `rows - 1 - r`. A cell's world point is its centre:
//! `origin * ((c + 0.5) res, (rows - 1 - r + 0.5) res)`, with `origin` the
//! rigid transform (nalgebra's [`Isometry2`]) of the rotation `yaw`, then
//! the translation `(x, y)`.
//!
//! ```
//! use tomstar::world::WorldFrame;
//! // 3 rows of 0.5 m cells, the lower-left corner at (1, 2).
//! let f = WorldFrame::new(0.5, [1.0, 2.0, 0.0], 3);
//! assert_eq!(f.cell_to_world((2, 0)), [1.25, 2.25]); // the bottom row
//! assert_eq!(f.cell_to_world((0, 0)), [1.25, 3.25]); // the top row
//! assert_eq!(f.world_to_cell([1.4, 3.4]), Some((0, 0)));
//! ```

use crate::map::Pos;
use nalgebra::{Isometry2, Point2, Translation2};

/// The transform between a map's cells and world metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldFrame {
    /// Metres per cell.
    pub resolution: f64,
    /// The pose of the map's lower-left corner in the world.
    pub origin: Isometry2<f64>,
    /// The map's rows (to flip them: row 0 is the top).
    pub rows: usize,
}

impl WorldFrame {
    /// The frame of a map of `rows` rows with map_server's `resolution` and
    /// `origin` `[x, y, yaw]`.
    pub fn new(resolution: f64, origin: [f64; 3], rows: usize) -> WorldFrame {
        WorldFrame {
            resolution,
            origin: Isometry2::new([origin[0], origin[1]].into(), origin[2]),
            rows,
        }
    }

    /// The world point `[x, y]` of a cell's centre, in metres.
    pub fn cell_to_world(&self, (r, c): Pos) -> [f64; 2] {
        let p = self.origin
            * Point2::new(
                (c as f64 + 0.5) * self.resolution,
                (self.rows as f64 - 1.0 - r as f64 + 0.5) * self.resolution,
            );
        [p.x, p.y]
    }

    /// The cell holding a world point (`None` left of or below the map;
    /// the caller checks the far sides against the map).
    pub fn world_to_cell(&self, [x, y]: [f64; 2]) -> Option<Pos> {
        let local = self.origin.inverse_transform_point(&Point2::new(x, y));
        let (i, j) = (
            (local.x / self.resolution).floor(),
            (local.y / self.resolution).floor(),
        );
        if !(i.is_finite() && j.is_finite()) || i < 0.0 || j < 0.0 || j >= self.rows as f64 {
            return None;
        }
        Some((self.rows - 1 - j as usize, i as usize))
    }

    /// The frame of the map coarsened by `k` ([`crate::map::Map::coarsen`]:
    /// blocks from the top-left, a partial block at the bottom reaching
    /// below the old lower-left corner).
    pub fn coarsened(&self, k: usize) -> WorldFrame {
        let rows = self.rows.div_ceil(k.max(1));
        let below = (rows * k.max(1) - self.rows) as f64 * self.resolution;
        WorldFrame {
            resolution: self.resolution * k.max(1) as f64,
            // The new lower-left corner, `below` under the old one in the map's own frame.
            origin: self.origin * Translation2::new(0.0, -below),
            rows,
        }
    }

    /// A length in cells, in metres (a rigid transform keeps lengths).
    pub fn metres(&self, cells: f64) -> f64 {
        cells * self.resolution
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// map_server's convention: image row j is map row height - 1 - j, and
    /// map cell (i, j)'s centre is origin * ((i + 0.5) res, (j + 0.5) res).
    #[test]
    fn agrees_with_map_server() {
        let (rows, cols, res) = (4usize, 5usize, 0.05);
        let origin = [-10.0, -10.0, 0.0];
        let f = WorldFrame::new(res, origin, rows);
        for r in 0..rows {
            for c in 0..cols {
                // map_server's map cell of image row r, column c.
                let (i, j) = (c, rows - 1 - r);
                let expect = [
                    origin[0] + (i as f64 + 0.5) * res,
                    origin[1] + (j as f64 + 0.5) * res,
                ];
                let got = f.cell_to_world((r, c));
                assert!((got[0] - expect[0]).abs() < 1e-12 && (got[1] - expect[1]).abs() < 1e-12);
                assert_eq!(f.world_to_cell(got), Some((r, c)));
            }
        }
        // The lower-left pixel's corner is the origin itself.
        assert_eq!(
            f.world_to_cell([-10.0 + 1e-9, -10.0 + 1e-9]),
            Some((rows - 1, 0))
        );
        assert_eq!(f.world_to_cell([-10.0 - 1e-9, -10.0]), None);
    }

    /// map_server with a yaw: map cell (i, j)'s centre is the origin's
    /// translation plus the rotation by yaw of ((i + 0.5) res, (j + 0.5) res),
    /// written out here by hand (cos, sin), independent of nalgebra; image
    /// row r is map row rows - 1 - r. Every cell comes back to itself.
    #[test]
    fn agrees_with_map_server_under_a_yaw() {
        let (rows, cols, res) = (6usize, 7usize, 0.25);
        for yaw in [0.3, -1.2, 2.5, std::f64::consts::PI] {
            let origin = [3.5, -2.0, yaw];
            let f = WorldFrame::new(res, origin, rows);
            let (s, c) = yaw.sin_cos();
            for r in 0..rows {
                for col in 0..cols {
                    let (lx, ly) = (
                        (col as f64 + 0.5) * res,
                        ((rows - 1 - r) as f64 + 0.5) * res,
                    );
                    let expect = [origin[0] + c * lx - s * ly, origin[1] + s * lx + c * ly];
                    let got = f.cell_to_world((r, col));
                    assert!(
                        (got[0] - expect[0]).abs() < 1e-12 && (got[1] - expect[1]).abs() < 1e-12,
                        "yaw {yaw} cell ({r}, {col}): {got:?} against {expect:?}"
                    );
                    assert_eq!(f.world_to_cell(got), Some((r, col)), "yaw {yaw}");
                }
            }
            // Just inside the lower-left corner (the origin) is the
            // bottom-left cell; just outside, along the map's -x, nothing.
            let inside = [origin[0] + 1e-9 * (c - s), origin[1] + 1e-9 * (s + c)];
            assert_eq!(f.world_to_cell(inside), Some((rows - 1, 0)), "yaw {yaw}");
            let outside = [origin[0] - 1e-6 * c, origin[1] - 1e-6 * s];
            assert_eq!(f.world_to_cell(outside), None, "yaw {yaw}");
        }
    }

    /// A coarse cell's centre is the centre of its block of fine cells.
    #[test]
    fn coarsening_keeps_the_world() {
        let f = WorldFrame::new(0.05, [-1.0, 2.0, 0.3], 10);
        let c = f.coarsened(3); // 4 rows, the last of one fine row
        assert_eq!(c.rows, 4);
        // Coarse (0, 0) holds fine rows 0..3, columns 0..3: centre fine (1, 1).
        let (a, b) = (c.cell_to_world((0, 0)), f.cell_to_world((1, 1)));
        assert!(
            (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
            "{a:?} {b:?}"
        );
    }

    /// With a yaw the map turns about its origin: a quarter turn sends the
    /// map's x axis to the world's y.
    #[test]
    fn yaw_turns_about_the_origin() {
        let f = WorldFrame::new(1.0, [2.0, 3.0, std::f64::consts::FRAC_PI_2], 2);
        // Bottom-left cell (row 1, col 0): local (0.5, 0.5) -> world (2 - 0.5, 3 + 0.5).
        let w = f.cell_to_world((1, 0));
        assert!(
            (w[0] - 1.5).abs() < 1e-12 && (w[1] - 3.5).abs() < 1e-12,
            "{w:?}"
        );
        assert_eq!(f.world_to_cell(w), Some((1, 0)));
        assert_eq!(f.metres(3.0), 3.0);
    }
}
