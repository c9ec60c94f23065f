//! Zoom and pan shared by every panel: which cell sits at a panel's centre and
//! how many screen points a cell takes. Zooming keeps the cell under the
//! pointer under it.

use egui::{Pos2, Rect, Vec2};
use tomstar::map::Pos;

/// The view of the map in a panel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Screen points per cell; `None` fits the map to the panel.
    pub zoom: Option<f32>,
    /// The map point (in cells, x = column) at the panel's centre; `None`
    /// centres the map.
    pub center: Option<Vec2>,
}

impl Default for View {
    fn default() -> Self {
        View::FIT
    }
}

/// Closest and farthest zoom, in points per cell.
const ZOOM_RANGE: (f32, f32) = (0.02, 200.0);

impl View {
    /// The whole map, centred.
    pub const FIT: View = View {
        zoom: None,
        center: None,
    };

    /// Points per cell in a panel.
    pub fn scale(&self, panel: Rect, rows: usize, cols: usize) -> f32 {
        self.zoom.unwrap_or_else(|| {
            (panel.width() / cols.max(1) as f32)
                .min(panel.height() / rows.max(1) as f32)
                .max(ZOOM_RANGE.0)
        })
    }

    fn center_or_middle(&self, rows: usize, cols: usize) -> Vec2 {
        self.center
            .unwrap_or(Vec2::new(cols as f32 / 2.0, rows as f32 / 2.0))
    }

    /// Where the map is drawn in a panel (it may extend past the panel).
    pub fn map_rect(&self, panel: Rect, rows: usize, cols: usize) -> Rect {
        let z = self.scale(panel, rows, cols);
        let origin = panel.center() - self.center_or_middle(rows, cols) * z;
        Rect::from_min_size(origin, Vec2::new(cols as f32 * z, rows as f32 * z))
    }

    /// The map point (in cells, fractional) under a screen position.
    pub fn map_point(&self, panel: Rect, rows: usize, cols: usize, p: Pos2) -> Vec2 {
        let z = self.scale(panel, rows, cols);
        self.center_or_middle(rows, cols) + (p - panel.center()) / z
    }

    /// The cell under a screen position, if it is on the map.
    pub fn cell_at(&self, panel: Rect, rows: usize, cols: usize, p: Pos2) -> Option<Pos> {
        let m = self.map_point(panel, rows, cols, p);
        (m.x >= 0.0 && m.y >= 0.0 && (m.x as usize) < cols && (m.y as usize) < rows)
            .then_some((m.y as usize, m.x as usize))
    }

    /// The cell under `p`, or where `p` lies off the map the cell of the
    /// map's edge nearest to it (a stroke that runs off the map is painted
    /// up to the edge).
    pub fn cell_clamped(&self, panel: Rect, rows: usize, cols: usize, p: Pos2) -> Option<Pos> {
        if rows == 0 || cols == 0 {
            return None;
        }
        let m = self.map_point(panel, rows, cols, p);
        let clamp = |v: f32, n: usize| (v.max(0.0) as usize).min(n - 1);
        Some((clamp(m.y, rows), clamp(m.x, cols)))
    }

    /// The screen position of a cell's centre.
    pub fn cell_center(&self, panel: Rect, rows: usize, cols: usize, (r, c): Pos) -> Pos2 {
        let rect = self.map_rect(panel, rows, cols);
        let z = self.scale(panel, rows, cols);
        rect.min + Vec2::new((c as f32 + 0.5) * z, (r as f32 + 0.5) * z)
    }

    /// Zooms by `factor` about the screen point `p`: the map point under `p`
    /// stays under it.
    pub fn zoom_about(&mut self, panel: Rect, rows: usize, cols: usize, p: Pos2, factor: f32) {
        let z0 = self.scale(panel, rows, cols);
        let under = self.map_point(panel, rows, cols, p);
        let z1 = (z0 * factor).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
        self.zoom = Some(z1);
        self.center = Some(under - (p - panel.center()) / z1);
    }

    /// Pans by a screen-space drag.
    pub fn pan(&mut self, panel: Rect, rows: usize, cols: usize, drag: Vec2) {
        let z = self.scale(panel, rows, cols);
        self.zoom = Some(z);
        self.center = Some(self.center_or_middle(rows, cols) - drag / z);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zooming_keeps_the_cell_under_the_pointer() {
        let panel = Rect::from_min_size(Pos2::new(230.0, 40.0), Vec2::new(800.0, 600.0));
        let (rows, cols) = (384, 384);
        let mut v = View::FIT;
        let p = Pos2::new(700.0, 360.0);
        let before = v.cell_at(panel, rows, cols, p);
        let point = v.map_point(panel, rows, cols, p);
        for _ in 0..4 {
            v.zoom_about(panel, rows, cols, p, 1.25);
        }
        assert_eq!(v.cell_at(panel, rows, cols, p), before);
        let after = v.map_point(panel, rows, cols, p);
        assert!((after - point).length() < 1e-3, "{point:?} -> {after:?}");
        for _ in 0..4 {
            v.zoom_about(panel, rows, cols, p, 0.8);
        }
        assert_eq!(v.cell_at(panel, rows, cols, p), before);
    }

    #[test]
    fn fit_centres_the_whole_map() {
        let panel = Rect::from_min_size(Pos2::ZERO, Vec2::new(400.0, 200.0));
        let r = View::FIT.map_rect(panel, 10, 10);
        assert_eq!(
            r,
            Rect::from_min_size(Pos2::new(100.0, 0.0), Vec2::splat(200.0))
        );
        assert_eq!(
            View::FIT.cell_at(panel, 10, 10, Pos2::new(101.0, 1.0)),
            Some((0, 0))
        );
        assert_eq!(View::FIT.cell_at(panel, 10, 10, Pos2::new(99.0, 1.0)), None);
    }
}
