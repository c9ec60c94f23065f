//! Per-cell search memory of the A* family (A*, JPS, Theta*): one definition
//! of the node each of them keeps per cell, of the [`Memory`] around it (the
//! nodes, the cells a run touched, its counters and its expansion log), and
//! of the reset between runs that visits only the cells the last run touched
//! (a 1000x1000 map is not swept for a search that saw a hundred cells).
//! Each search's state is a `Memory` and its own open set.

use super::record::{ExpansionLog, SearchRecord};

/// A cell not yet seen by the search.
pub const UNSEEN: u8 = 0;
/// A cell on the open set.
pub const OPEN: u8 = 1;
/// A cell on the closed set (expanded).
pub const CLOSED: u8 = 2;

/// No parent: the start, or a cell not reached.
pub(crate) const NO_PARENT: u32 = u32::MAX;

/// Cost so far, parent and open/closed mark of one cell, kept together so that
/// one cache line serves a neighbour's whole update.
#[derive(Clone, Copy)]
pub(crate) struct Node {
    /// Cost from the start (infinite: not reached).
    pub g: f64,
    /// The cell it was reached from ([`NO_PARENT`]: none).
    pub parent: u32,
    /// [`UNSEEN`], [`OPEN`], [`CLOSED`] (JPS adds `SCANNED`).
    pub mark: u8,
}

/// A cell no run has reached.
pub(crate) const FRESH: Node = Node {
    g: f64::INFINITY,
    parent: NO_PARENT,
    mark: UNSEEN,
};

/// Readies `nodes` for a run on a grid of `cells` cells: rebuilt when the
/// size changed (grown in place, in blocks of a million nodes with
/// `cancelled` asked between them: 16 million fresh nodes take 0.2 s),
/// otherwise only the `touched` cells are reset; `touched` is emptied for
/// the run to refill. `false` when `cancelled` said stop (the next reset
/// then starts over).
pub(crate) fn reset_cancellable(
    nodes: &mut Vec<Node>,
    touched: &mut Vec<u32>,
    cells: usize,
    cancelled: &dyn Fn() -> bool,
) -> bool {
    const BLOCK: usize = 1 << 20;
    if nodes.len() > cells {
        // A smaller grid gives the big one's memory back (266 MB after a
        // 4080x4080 map).
        *nodes = Vec::new();
    } else {
        for &i in touched.iter() {
            nodes[i as usize] = FRESH;
        }
    }
    touched.clear();
    nodes.reserve_exact(cells - nodes.len());
    while nodes.len() < cells {
        if cancelled() {
            return false;
        }
        let n = (cells - nodes.len()).min(BLOCK);
        nodes.extend(std::iter::repeat_n(FRESH, n));
    }
    true
}

/// [`reset_cancellable`], never cancelled.
pub(crate) fn reset(nodes: &mut Vec<Node>, touched: &mut Vec<u32>, cells: usize) {
    reset_cancellable(nodes, touched, cells, &|| false);
}

/// What every search of the family keeps per run: a node per cell, the cells
/// the run touched (in the order first touched), its counters and the log of
/// its expansions for a replay. A search's state holds one and derefs to it.
#[derive(Default)]
pub struct Memory {
    pub(crate) nodes: Vec<Node>,
    pub(crate) touched: Vec<u32>,
    /// Nodes expanded (moved to the closed set) in the current run.
    pub expanded: u64,
    /// Nodes put on the open set in the current run (a node again each time
    /// its cost went down).
    pub generated: u64,
    pub(crate) log: ExpansionLog,
}

impl Memory {
    /// Readies the memory for a run on a grid of `cells` cells: the nodes the
    /// last run touched reset, the counters zeroed, nothing recorded (the
    /// observer asks for recording per search); `scans`: the log keeps
    /// scanned-cell counts (JPS).
    pub(crate) fn prepare(&mut self, cells: usize, scans: bool) {
        reset(&mut self.nodes, &mut self.touched, cells);
        self.expanded = 0;
        self.generated = 0;
        self.log.start(0, scans);
    }

    /// Readies this memory for runs on a grid of `cells` cells, its node
    /// array resized in blocks with `cancelled` asked between them (16
    /// million cells: 266 MB, 0.2 s); `false` when it said stop.
    pub fn ready(&mut self, cells: usize, cancelled: &dyn Fn() -> bool) -> bool {
        reset_cancellable(&mut self.nodes, &mut self.touched, cells, cancelled)
    }

    /// The mark of one cell: [`UNSEEN`], [`OPEN`] or [`CLOSED`] (JPS: also
    /// its `SCANNED`).
    pub fn mark(&self, cell: usize) -> u8 {
        self.nodes.get(cell).map_or(UNSEEN, |n| n.mark)
    }

    /// Writes the mark of every cell into `out` (for drawing).
    pub fn marks_into(&self, out: &mut Vec<u8>) {
        out.clear();
        out.extend(self.nodes.iter().map(|n| n.mark));
    }

    /// The marks of every cell, as a new vector.
    pub fn marks(&self) -> Vec<u8> {
        let mut v = Vec::new();
        self.marks_into(&mut v);
        v
    }

    /// The cells the current run closed (expanded), in no particular order.
    pub fn closed(&self) -> impl Iterator<Item = usize> + '_ {
        self.touched
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| self.nodes[i].mark == CLOSED)
    }

    /// Cost from the start to a cell found so far (infinite if unseen).
    pub fn g(&self, cell: usize) -> f64 {
        self.nodes.get(cell).map_or(f64::INFINITY, |n| n.g)
    }

    /// What the run did, in order, for a search whose generated cells are
    /// its touched cells in the order first touched (A*, Theta*; empty unless
    /// recorded). JPS, which also touches cells it only scans, keeps its own.
    pub fn record(&self) -> SearchRecord<'_> {
        self.log.record(&self.touched, &[], self.expanded)
    }

    /// Logs the expansion of `cell` with the touched count ([`Memory::record`]'s
    /// searches).
    #[inline(always)]
    pub(crate) fn note_expansion(&mut self, cell: usize) {
        self.log.expansion(cell, self.touched.len(), 0);
    }

    /// Marks `cell` as touched if no run touched it yet (its node is fresh).
    #[inline(always)]
    pub(crate) fn touch(&mut self, cell: usize) {
        if self.nodes[cell].mark == UNSEEN {
            self.touched.push(cell as u32);
        }
    }
}

/// A search state that is a [`Memory`] and an open set of its own derefs to
/// the memory: `state.expanded`, `state.marks()`.
macro_rules! derefs_to_memory {
    ($state:ty) => {
        impl std::ops::Deref for $state {
            type Target = $crate::planner::memory::Memory;
            fn deref(&self) -> &Self::Target {
                &self.memory
            }
        }
        impl std::ops::DerefMut for $state {
            fn deref_mut(&mut self) -> &mut Self::Target {
                &mut self.memory
            }
        }
    };
}
pub(crate) use derefs_to_memory;
