//! The open set of A* and Theta*: a priority queue of
//! [`Entry`]s, smallest first, in exactly the order a binary heap would give,
//! but cheaper where searches spend most of their time.
//!
//! Why buckets: A* with a consistent heuristic takes entries off in
//! non-decreasing f, and an expansion at f pushes its neighbours at most two
//! step costs higher (f' = g + c + h' <= g + c + h + c). So the entries waiting
//! at any moment fall in a short window of f. The queue cuts f into buckets of
//! a fixed width over a ring that covers that window: a push is an append to
//! its bucket, and only the current (lowest) bucket is kept as a heap, a small
//! one. On the study's 240x240 case half of A*'s heap pops were stale entries
//! of cells improved after they were pushed; each still costed a full
//! 12-level sift through a 3 400-entry heap.
//!
//! The order is exact for any key sequence (monotone or not, such as an
//! inconsistent heuristic's): the current bucket holds every entry at or
//! below its index, the ring's other buckets one index each above it, and
//! entries beyond the ring wait in an overflow heap until the ring reaches
//! them. So a search's expansions, ties included, are those of a binary heap.
//!
//! ```
//! use tomstar::planner::open::{Entry, OpenSet};
//!
//! let mut open = OpenSet::default();
//! // f starts at 10; buckets 1/16 wide; a push rises at most 3 above the last pop.
//! open.reset(10.0, 1.0 / 16.0, 3.0);
//! open.push(Entry::new(12.5, 1.0, 7));
//! open.push(Entry::new(10.0, 0.0, 3));
//! open.push(Entry::new(400.0, 2.0, 9)); // beyond the ring: the overflow heap
//! open.push(Entry::new(12.5, 2.0, 8)); // same f, larger g: first
//! let order: Vec<usize> = std::iter::from_fn(|| open.pop()).map(|e| e.cell()).collect();
//! assert_eq!(order, [3, 8, 7, 9]);
//! ```

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// An open-set entry packed into one integer, smallest first: the exact f (for
/// non-negative floats the IEEE bits order like the value), then the larger g
/// (deeper nodes finish ties sooner; `g` rounded to f32 is enough for a tie
/// preference), then the smaller cell index, for determinism. 16 bytes, one
/// comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Entry(u128);

impl Entry {
    /// The entry of `cell`, reached at cost `g`, with estimate `f` (g + h).
    #[inline(always)]
    pub fn new(f: f64, g: f64, cell: usize) -> Entry {
        let tie = !(g as f32).to_bits();
        Entry(((f.to_bits() as u128) << 64) | ((tie as u128) << 32) | cell as u128)
    }

    /// The IEEE bits of f (they order like f for f >= 0).
    #[inline(always)]
    pub fn f_bits(self) -> u64 {
        (self.0 >> 64) as u64
    }

    /// f, the cost so far plus the estimate to go.
    #[inline(always)]
    pub fn f(self) -> f64 {
        f64::from_bits(self.f_bits())
    }

    /// The cell.
    #[inline(always)]
    pub fn cell(self) -> usize {
        (self.0 as u32) as usize
    }
}

/// The most buckets the ring holds (pushes further ahead wait in the
/// overflow heap: long jumps, expensive terrain).
const MAX_RING: usize = 1 << 12;

/// A bucketed priority queue of [`Entry`]s; see the module documentation.
pub struct OpenSet {
    /// The current bucket (index `cur` and everything pushed below it),
    /// sorted largest first: a bucket is sorted once when it becomes current,
    /// then taken off its end (cheaper than a heap's sift per pop; pushes at
    /// or below the current bucket are rare and inserted in order).
    low: Vec<Entry>,
    /// Buckets `cur + 1 .. cur + ring.len()`, each at its index modulo the
    /// ring's length (a power of two), unordered.
    ring: Vec<Vec<Entry>>,
    /// Entries waiting in the ring (outside `low`).
    in_ring: usize,
    /// Entries at or beyond bucket `cur + ring.len()` when they were pushed.
    far: BinaryHeap<Reverse<Entry>>,
    /// The current bucket's index.
    cur: u64,
    /// f at the start of bucket 0, and buckets per unit of f.
    base: f64,
    per_unit: f64,
}

impl Default for OpenSet {
    fn default() -> OpenSet {
        OpenSet {
            low: Vec::new(),
            ring: vec![Vec::new()],
            in_ring: 0,
            far: BinaryHeap::new(),
            cur: 0,
            base: 0.0,
            per_unit: 1.0,
        }
    }
}

impl OpenSet {
    /// Empties the queue for a new search whose first entry has f = `base`:
    /// buckets `width` wide, a ring covering `span` of f above the current
    /// bucket (the most a push rises above the last pop: twice the largest
    /// step cost for A* with a consistent heuristic). Memory is kept.
    pub fn reset(&mut self, base: f64, width: f64, span: f64) {
        self.low.clear();
        for b in &mut self.ring {
            b.clear();
        }
        self.far.clear();
        self.in_ring = 0;
        self.cur = 0;
        self.base = if base.is_finite() { base } else { 0.0 };
        self.per_unit = if width > 0.0 && width.is_finite() {
            1.0 / width
        } else {
            1.0
        };
        let wanted = (span * self.per_unit).max(0.0).min(MAX_RING as f64) as usize + 2;
        let len = wanted.next_power_of_two().min(MAX_RING);
        if self.ring.len() != len {
            self.ring.resize_with(len, Vec::new);
        }
    }

    /// The bucket of an f (saturating: negative and NaN go to bucket 0,
    /// infinities to the last).
    #[inline(always)]
    fn bucket(&self, f: f64) -> u64 {
        ((f - self.base) * self.per_unit) as u64
    }

    /// Adds an entry (its f must be >= 0 and not NaN, as every g + h is).
    #[inline(always)]
    pub fn push(&mut self, e: Entry) {
        let b = self.bucket(e.f());
        if b <= self.cur {
            self.insert_low(e);
        } else if b - self.cur < self.ring.len() as u64 {
            let mask = self.ring.len() - 1;
            self.ring[b as usize & mask].push(e);
            self.in_ring += 1;
        } else {
            self.far.push(Reverse(e));
        }
    }

    /// Takes the smallest entry off.
    #[inline]
    pub fn pop(&mut self) -> Option<Entry> {
        self.pop_skipping(|_| false)
    }

    /// Takes the smallest entry off, dropping unseen the entries that `stale`
    /// says are out of date when their bucket comes up (lazy deletion: an
    /// entry superseded by a cheaper one of the same cell, already closed,
    /// need not be sorted). `stale` must stay true for an entry once true.
    #[inline]
    pub fn pop_skipping(&mut self, stale: impl FnMut(Entry) -> bool) -> Option<Entry> {
        if let Some(e) = self.low.pop() {
            return Some(e);
        }
        self.pop_slow(stale)
    }

    #[inline(never)]
    fn pop_slow(&mut self, mut stale: impl FnMut(Entry) -> bool) -> Option<Entry> {
        loop {
            if !self.advance() {
                return None;
            }
            self.low.retain(|&e| !stale(e));
            self.low.sort_unstable_by(|a, b| b.cmp(a));
            if let Some(e) = self.low.pop() {
                return Some(e);
            }
        }
    }

    /// Moves on to the next non-empty bucket (the current one is empty), its
    /// entries unsorted in `low`, with those waiting beyond the ring that now
    /// fall at or below it; false when the queue is empty.
    fn advance(&mut self) -> bool {
        let mask = self.ring.len() - 1;
        if self.in_ring == 0 {
            // Nothing in the ring: jump straight to the overflow's first bucket.
            let Some(&Reverse(e)) = self.far.peek() else {
                return false;
            };
            self.cur = self.bucket(e.f()).max(self.cur.saturating_add(1));
        } else {
            self.cur += 1;
            while self.ring[self.cur as usize & mask].is_empty() {
                self.cur += 1;
            }
        }
        let slot = self.cur as usize & mask;
        self.in_ring -= self.ring[slot].len();
        // The empty current bucket's memory becomes the slot's.
        let spare = std::mem::take(&mut self.low);
        self.low = std::mem::replace(&mut self.ring[slot], spare);
        // The ring now reaches one bucket further: take in what waited for it.
        let end = self.cur.saturating_add(self.ring.len() as u64);
        while let Some(&Reverse(e)) = self.far.peek() {
            let b = self.bucket(e.f());
            if b <= self.cur {
                self.low.push(e);
            } else if b < end {
                self.ring[b as usize & mask].push(e);
                self.in_ring += 1;
            } else {
                break;
            }
            self.far.pop();
        }
        true
    }

    /// Adds an entry to the current bucket, keeping it sorted.
    fn insert_low(&mut self, e: Entry) {
        let at = self.low.partition_point(|x| *x > e);
        self.low.insert(at, e);
    }

    /// How many entries wait (stale ones included).
    pub fn len(&self) -> usize {
        self.low.len() + self.in_ring + self.far.len()
    }

    /// Whether nothing waits.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any interleaving of pushes and pops gives a binary heap's order,
        /// whatever the bucket width and ring (including keys that fall
        /// below the last pop, as an inconsistent heuristic's do).
        #[test]
        fn same_order_as_a_binary_heap(
            ops in proptest::collection::vec((0.0f64..60.0, 0.0f64..50.0, 0usize..1000, any::<bool>()), 1..400),
            width in 0.01f64..4.0,
            span in 0.0f64..20.0,
        ) {
            let mut open = OpenSet::default();
            open.reset(ops[0].0, width, span);
            let mut heap = BinaryHeap::new();
            for &(f, g, cell, pop) in &ops {
                if pop {
                    prop_assert_eq!(open.pop(), heap.pop().map(|Reverse(e)| e));
                } else {
                    let e = Entry::new(f, g, cell);
                    open.push(e);
                    heap.push(Reverse(e));
                }
                prop_assert_eq!(open.len(), heap.len());
            }
            while let Some(Reverse(e)) = heap.pop() {
                prop_assert_eq!(open.pop(), Some(e));
            }
            prop_assert_eq!(open.pop(), None);
        }
    }

    #[test]
    fn reset_forgets_everything_and_infinite_keys_are_kept() {
        let mut open = OpenSet::default();
        open.reset(0.0, 0.5, 2.0);
        open.push(Entry::new(f64::INFINITY, 0.0, 1));
        open.push(Entry::new(3.0, 0.0, 2));
        assert_eq!(open.pop().map(Entry::cell), Some(2));
        open.reset(5.0, 0.5, 2.0);
        assert!(open.is_empty());
        open.push(Entry::new(f64::INFINITY, 0.0, 1));
        open.push(Entry::new(1e300, 0.0, 4));
        assert_eq!(open.pop().map(Entry::cell), Some(4));
        assert_eq!(open.pop().map(Entry::cell), Some(1));
        assert_eq!(open.pop(), None);
    }
}
