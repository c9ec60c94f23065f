//! Replaying what a planner did: its record, a position on its timeline, and
//! the open/closed marks or the density field at that position. No egui: the
//! session moves positions, the canvas asks what changed and redraws that.
//!
//! A* is replayed expansion by expansion: after k expansions of a leg, the
//! closed set is the first k expanded cells and the open set the cells
//! generated so far that are not closed (closed cells never reopen with the
//! consistent heuristics; with Manhattan the replay shows first closings).
//! JPS is replayed the same way over its jump points, with the cells its
//! jumps scanned so far shown apart ([`SCANNED`]).
//! The hybrid is replayed as A* (each corridor attempt a leg of its own), over
//! its final corridor ([`CORRIDOR`]).
//! TOM is replayed iteration by iteration, one density picture each.

use tomstar::planner::PlannerKind;
use tomstar::planner::astar::{CLOSED, OPEN, UNSEEN};
use tomstar::planner::hybrid::CORRIDOR;
use tomstar::planner::jps::SCANNED;
use tomstar::run::{SearchLeg, TomFrame};

/// What a job recorded so far (records grow while the planner runs).
#[derive(Debug, Clone, Default)]
pub enum Record {
    /// Nothing recorded (Quick, or not started).
    #[default]
    Empty,
    /// A*'s or JPS's legs, in visiting order.
    Search(Vec<SearchLeg>),
    /// TOM's iterations, all legs in order.
    Tom(Vec<TomFrame>),
}

impl Record {
    /// The timeline's length in its own unit: expansions (A*, JPS) or
    /// iterations (TOM).
    pub fn len(&self) -> usize {
        match self {
            Record::Empty => 0,
            Record::Search(legs) => legs.iter().map(|l| l.expanded.len()).sum(),
            Record::Tom(frames) => frames.len(),
        }
    }

    /// Some leg expanded more than the memory budget let it record.
    pub fn truncated(&self) -> bool {
        matches!(self, Record::Search(legs) if legs.iter().any(|l| l.truncated))
    }
}

/// What a picture at a position shows over the map.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Layer {
    /// The bare map.
    #[default]
    None,
    /// Search marks per cell ([`UNSEEN`], [`OPEN`], [`CLOSED`], [`SCANNED`],
    /// [`CORRIDOR`]).
    Marks(Vec<u8>),
    /// A TOM density per cell, 0..=255.
    Density(Vec<u8>),
}

/// Which cells changed between two pictures.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// Nothing.
    None,
    /// These cells (row-major indices).
    Cells(Vec<usize>),
    /// Everything: redraw the whole picture.
    All,
}

/// A replay position and the picture there, kept incrementally: playing
/// forward applies the cells that changed, scrubbing back rebuilds.
#[derive(Debug, Clone, Default)]
pub struct Cursor {
    /// The position shown, in the record's unit.
    pub shown: usize,
    /// Which A* leg or TOM frame the picture belongs to.
    leg: usize,
    /// The picture.
    pub layer: Layer,
    /// Marks under the search's (the hybrid's corridor), empty for none.
    base: Vec<u8>,
    /// Which corridor `base` was made from (its address and length): the
    /// canvas hands it in every frame, and remaking a 16-million-cell base
    /// to compare would cost a frame's time.
    corridor_of: Option<(usize, usize)>,
}

/// How many cells were generated after `k` expansions of a leg (before any
/// expansion: the start alone).
fn generated_at(leg: &SearchLeg, k: usize) -> usize {
    match k {
        0 => leg.generated.len().min(1),
        _ => after(&leg.generated_after, leg.generated.len(), k),
    }
}

/// How many cells JPS's jumps had scanned after `k` expansions of a leg.
fn scanned_at(leg: &SearchLeg, k: usize) -> usize {
    match k {
        0 => 0,
        _ => after(&leg.scanned_after, leg.scanned.len(), k),
    }
}

/// The count recorded after expansion `k >= 1` (`all` past the record).
fn after(counts: &[u32], all: usize, k: usize) -> usize {
    counts.get(k - 1).map_or(all, |&n| n as usize)
}

impl Cursor {
    /// Draws these cells as [`CORRIDOR`] where the search has not marked them
    /// (the hybrid's corridor, known when its job has finished); `None`
    /// clears it. A change redraws the picture at the next seek.
    pub fn set_corridor(&mut self, corridor: Option<&[bool]>) {
        let of = corridor.map(|c| (c.as_ptr() as usize, c.len()));
        if of == self.corridor_of {
            return;
        }
        self.corridor_of = of;
        let base: Vec<u8> = corridor.map_or_else(Vec::new, |c| {
            c.iter()
                .map(|&x| if x { CORRIDOR } else { UNSEEN })
                .collect()
        });
        if base != self.base {
            self.base = base;
            if matches!(self.layer, Layer::Marks(_)) {
                self.layer = Layer::None;
            }
        }
    }

    /// Moves to `pos` (clamped to the record) and says what changed.
    pub fn seek(&mut self, record: &Record, cells: usize, pos: usize) -> Change {
        let pos = pos.min(record.len());
        match record {
            Record::Empty => {
                let was = std::mem::take(&mut self.layer);
                self.shown = 0;
                if was == Layer::None {
                    Change::None
                } else {
                    Change::All
                }
            }
            Record::Search(legs) => self.seek_search(legs, cells, pos),
            Record::Tom(frames) => self.seek_tom(frames, pos),
        }
    }

    fn seek_search(&mut self, legs: &[SearchLeg], cells: usize, pos: usize) -> Change {
        // The leg holding `pos`: positions run through each leg's expansions;
        // the end of one leg shows it complete.
        let (mut leg, mut k) = (0, pos);
        while leg + 1 < legs.len() && k > legs[leg].expanded.len() {
            k -= legs[leg].expanded.len();
            leg += 1;
        }
        let Some(rec) = legs.get(leg) else {
            return Change::None;
        };
        let k = k.min(rec.expanded.len());
        let local_shown = self.local(legs);
        let same_leg =
            matches!(self.layer, Layer::Marks(ref m) if m.len() == cells) && self.leg == leg;
        if same_leg && local_shown == Some(k) {
            self.shown = pos;
            return Change::None;
        }
        if let (true, Some(k0), Layer::Marks(marks)) = (same_leg, local_shown, &mut self.layer)
            && k0 <= k
        {
            // Forward within a leg: only what those expansions touched.
            let (g0, g1) = (generated_at(rec, k0), generated_at(rec, k));
            let (s0, s1) = (scanned_at(rec, k0), scanned_at(rec, k));
            let touched = s1 - s0 + g1 - g0 + k - k0;
            if touched > (cells / 8).max(1 << 16) {
                // A long jump (to the end of 7 million expansions): listing
                // every cell would cost more than redrawing the picture.
                for &c in &rec.scanned[s0..s1] {
                    if let Some(m) = marks.get_mut(c as usize)
                        && matches!(*m, UNSEEN | CORRIDOR)
                    {
                        *m = SCANNED;
                    }
                }
                for (range, mark) in [
                    (&rec.generated[g0..g1], OPEN),
                    (&rec.expanded[k0..k], CLOSED),
                ] {
                    for &c in range {
                        if let Some(m) = marks.get_mut(c as usize) {
                            *m = mark;
                        }
                    }
                }
                self.shown = pos;
                return Change::All;
            }
            let mut changed = Vec::with_capacity(touched);
            for &c in &rec.scanned[s0..s1] {
                if matches!(marks[c as usize], UNSEEN | CORRIDOR) {
                    marks[c as usize] = SCANNED;
                    changed.push(c as usize);
                }
            }
            for &c in &rec.generated[g0..g1] {
                marks[c as usize] = OPEN;
                changed.push(c as usize);
            }
            for &c in &rec.expanded[k0..k] {
                marks[c as usize] = CLOSED;
                changed.push(c as usize);
            }
            self.shown = pos;
            return Change::Cells(changed);
        }
        let mut marks = if self.base.len() == cells {
            self.base.clone()
        } else {
            vec![UNSEEN; cells]
        };
        for &c in &rec.scanned[..scanned_at(rec, k)] {
            if let Some(m) = marks.get_mut(c as usize) {
                *m = SCANNED;
            }
        }
        for &c in &rec.generated[..generated_at(rec, k)] {
            if let Some(m) = marks.get_mut(c as usize) {
                *m = OPEN;
            }
        }
        for &c in &rec.expanded[..k] {
            if let Some(m) = marks.get_mut(c as usize) {
                *m = CLOSED;
            }
        }
        self.layer = Layer::Marks(marks);
        self.leg = leg;
        self.shown = pos;
        Change::All
    }

    /// The cells the shown search leg has generated so far (JPS: its jump
    /// points, drawn as discs over the picture); empty for other records.
    pub fn generated<'r>(&self, record: &'r Record) -> &'r [u32] {
        let Record::Search(legs) = record else {
            return &[];
        };
        match (legs.get(self.leg), self.local(legs)) {
            (Some(rec), Some(k)) => &rec.generated[..generated_at(rec, k.min(rec.expanded.len()))],
            _ => &[],
        }
    }

    /// The position shown, within its leg.
    fn local(&self, legs: &[SearchLeg]) -> Option<usize> {
        let before: usize = legs.iter().take(self.leg).map(|l| l.expanded.len()).sum();
        self.shown.checked_sub(before)
    }

    fn seek_tom(&mut self, frames: &[TomFrame], pos: usize) -> Change {
        // The newest picture at or before the position (frames past the
        // memory budget carry none).
        let frame = frames[..pos].iter().rposition(|f| !f.density.is_empty());
        self.shown = pos;
        match frame {
            None => {
                if self.layer == Layer::None {
                    Change::None
                } else {
                    self.layer = Layer::None;
                    Change::All
                }
            }
            Some(i) if self.leg == i && matches!(self.layer, Layer::Density(_)) => Change::None,
            Some(i) => {
                self.leg = i;
                self.layer = Layer::Density(frames[i].density.clone());
                Change::All
            }
        }
    }
}

/// The replay clock: playing or paused, and the pace of each kind of planner.
#[derive(Debug, Clone, Copy)]
pub struct Playback {
    /// Positions advance while playing.
    pub playing: bool,
    /// A* expansions per second.
    pub astar_pace: f64,
    /// TOM iterations per second.
    pub tom_pace: f64,
}

impl Playback {
    /// Record steps per second for a planner's replay: TOM's iterations at
    /// its own pace, the searches' expansions at A*'s. A jump point stands
    /// for a whole scan: a tenth of A*'s pace keeps JPS's few expansions
    /// watchable.
    pub fn pace(&self, kind: PlannerKind) -> f64 {
        match kind {
            PlannerKind::Tom => self.tom_pace,
            PlannerKind::Jps => self.astar_pace / 10.0,
            PlannerKind::AStar | PlannerKind::Theta | PlannerKind::Hybrid => self.astar_pace,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1x5 corridor searched from cell 0 to cell 4: each expansion generates
    /// the next cell.
    fn corridor() -> Record {
        Record::Search(vec![SearchLeg {
            expanded: vec![0, 1, 2, 3, 4],
            generated: vec![0, 1, 2, 3, 4],
            generated_after: vec![2, 3, 4, 5, 5],
            ..SearchLeg::default()
        }])
    }

    fn marks(c: &Cursor) -> Vec<u8> {
        match &c.layer {
            Layer::Marks(m) => m.clone(),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn forward_and_back_give_the_same_picture_as_a_fresh_seek() {
        let rec = corridor();
        let mut c = Cursor::default();
        assert_eq!(c.seek(&rec, 5, 0), Change::All);
        assert_eq!(marks(&c), vec![OPEN, UNSEEN, UNSEEN, UNSEEN, UNSEEN]);
        assert_eq!(c.seek(&rec, 5, 2), Change::Cells(vec![1, 2, 0, 1]));
        assert_eq!(marks(&c), vec![CLOSED, CLOSED, OPEN, UNSEEN, UNSEEN]);
        let mut fresh = Cursor::default();
        fresh.seek(&rec, 5, 2);
        assert_eq!(marks(&fresh), marks(&c));
        // Back: rebuilt.
        assert_eq!(c.seek(&rec, 5, 1), Change::All);
        assert_eq!(marks(&c), vec![CLOSED, OPEN, UNSEEN, UNSEEN, UNSEEN]);
        assert_eq!(c.seek(&rec, 5, 1), Change::None);
        // Past the end: clamped.
        c.seek(&rec, 5, 99);
        assert_eq!(c.shown, 5);
        assert_eq!(marks(&c), vec![CLOSED; 5]);
    }

    /// A long jump forward (more cells than an eighth of the map and than
    /// 65 536: the end of a big search) redraws the whole picture, and that picture is the one
    /// a fresh seek gives, scanned cells (JPS) included.
    #[test]
    fn a_long_jump_forward_redraws_the_same_picture() {
        let n = 1u32 << 19;
        let rec = Record::Search(vec![SearchLeg {
            expanded: (0..n).collect(),
            generated: (0..n).collect(),
            generated_after: (0..n).map(|k| (k + 2).min(n)).collect(),
            scanned: (0..n).rev().collect(),
            scanned_after: (0..n).map(|k| (2 * k).min(n)).collect(),
            truncated: false,
        }]);
        let mut c = Cursor::default();
        c.seek(&rec, n as usize, 0);
        c.seek(&rec, n as usize, 2);
        // A short step lists its cells; a long one asks for a redraw.
        assert!(matches!(c.seek(&rec, n as usize, 4), Change::Cells(_)));
        let far = n as usize - 4;
        assert_eq!(c.seek(&rec, n as usize, far), Change::All);
        let mut fresh = Cursor::default();
        fresh.seek(&rec, n as usize, far);
        assert_eq!(marks(&c), marks(&fresh));
        assert!(marks(&c).contains(&SCANNED) && marks(&c).contains(&OPEN));
    }

    #[test]
    fn jps_shows_scanned_cells_apart_from_jump_points() {
        // 1x6: the start (0) jumps east over 1..=4 to the goal (5).
        let rec = Record::Search(vec![SearchLeg {
            expanded: vec![0, 5],
            generated: vec![0, 5],
            generated_after: vec![2, 2],
            scanned: vec![1, 2, 3, 4, 5],
            scanned_after: vec![5, 5],
            truncated: false,
        }]);
        let mut c = Cursor::default();
        c.seek(&rec, 6, 0);
        assert_eq!(
            marks(&c),
            vec![OPEN, UNSEEN, UNSEEN, UNSEEN, UNSEEN, UNSEEN]
        );
        c.seek(&rec, 6, 1);
        let after_one = vec![CLOSED, SCANNED, SCANNED, SCANNED, SCANNED, OPEN];
        assert_eq!(marks(&c), after_one);
        let mut fresh = Cursor::default();
        fresh.seek(&rec, 6, 1);
        assert_eq!(marks(&fresh), after_one, "forward and fresh agree");
        assert_eq!(c.generated(&rec), &[0, 5], "the jump points so far");
        c.seek(&rec, 6, 2);
        assert_eq!(marks(&c)[5], CLOSED);
    }

    #[test]
    fn tom_shows_the_newest_picture_so_far() {
        let frame = |i: usize, d: Vec<u8>| TomFrame {
            leg: 0,
            iteration: i,
            density: d,
            objective: 1.0,
            volume: 0.5,
        };
        let rec = Record::Tom(vec![
            frame(1, vec![10, 20]),
            frame(2, vec![]),
            frame(3, vec![30, 40]),
        ]);
        let mut c = Cursor::default();
        assert_eq!(c.seek(&rec, 2, 0), Change::None);
        assert_eq!(c.seek(&rec, 2, 2), Change::All);
        assert_eq!(c.layer, Layer::Density(vec![10, 20]));
        assert_eq!(c.seek(&rec, 2, 3), Change::All);
        assert_eq!(c.layer, Layer::Density(vec![30, 40]));
    }
}
