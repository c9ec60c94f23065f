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
/// one cache line serves a neighbour's whole update. Stored so that all-zero
/// bytes are [`FRESH`]: the cost and the parent are kept XOR the values a
/// cell no run has reached holds (infinite cost, [`NO_PARENT`]), so a fresh
/// array is zeroed memory, which the kernel maps page by page as a search
/// first touches it, instead of 16 bytes a cell written before the first
/// expansion (4080x4080: 266 MB, of which the hybrid's corridor search
/// touches a sixteenth).
#[derive(Clone, Copy, bytemuck::Zeroable)]
pub(crate) struct Node {
    /// The bits of the cost from the start, XOR infinity's.
    g_bits: u64,
    /// The cell it was reached from, XOR [`NO_PARENT`].
    parent_bits: u32,
    /// [`UNSEEN`], [`OPEN`], [`CLOSED`] (JPS adds `SCANNED`).
    pub mark: u8,
}

const INFINITY_BITS: u64 = f64::INFINITY.to_bits();

impl Node {
    /// The node of a cell reached at cost `g` from `parent`.
    #[inline(always)]
    pub(crate) const fn new(g: f64, parent: u32, mark: u8) -> Node {
        Node {
            g_bits: g.to_bits() ^ INFINITY_BITS,
            parent_bits: parent ^ NO_PARENT,
            mark,
        }
    }

    /// Cost from the start (infinite: not reached).
    #[inline(always)]
    pub(crate) fn g(&self) -> f64 {
        f64::from_bits(self.g_bits ^ INFINITY_BITS)
    }

    /// The cell it was reached from ([`NO_PARENT`]: none).
    #[inline(always)]
    pub(crate) fn parent(&self) -> u32 {
        self.parent_bits ^ NO_PARENT
    }

    #[inline(always)]
    pub(crate) fn set_g(&mut self, g: f64) {
        self.g_bits = g.to_bits() ^ INFINITY_BITS;
    }

    #[inline(always)]
    pub(crate) fn set_parent(&mut self, parent: u32) {
        self.parent_bits = parent ^ NO_PARENT;
    }
}

/// A cell no run has reached: all zero bytes.
pub(crate) const FRESH: Node = Node::new(f64::INFINITY, NO_PARENT, UNSEEN);

/// Readies `nodes` for a run on a grid of `cells` cells: made anew, zeroed
/// (fresh, and no page of it touched yet), when the size changed, otherwise
/// only the `touched` cells are reset; `touched` is emptied for the run to
/// refill.
pub(crate) fn reset(nodes: &mut Vec<Node>, touched: &mut Vec<u32>, cells: usize) {
    if nodes.len() == cells {
        for &i in touched.iter() {
            nodes[i as usize] = FRESH;
        }
    } else {
        // The old array goes first: a smaller grid gives the big one's
        // memory back (266 MB after a 4080x4080 map).
        *nodes = Vec::new();
        *nodes = match bytemuck::allocation::try_zeroed_vec(cells) {
            Ok(fresh) => fresh,
            // As a `Vec` that cannot grow: the process stops, saying why.
            Err(()) => match std::alloc::Layout::array::<Node>(cells) {
                Ok(layout) => std::alloc::handle_alloc_error(layout),
                Err(_) => panic!("{cells} search nodes overflow the address space"),
            },
        };
    }
    touched.clear();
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

    /// Readies this memory for runs on a grid of `cells` cells (a new size
    /// costs no time: its zeroed pages are mapped as the search touches
    /// them); `false`, and nothing readied, when `cancelled` says stop first.
    pub fn ready(&mut self, cells: usize, cancelled: &dyn Fn() -> bool) -> bool {
        if cancelled() {
            return false;
        }
        reset(&mut self.nodes, &mut self.touched, cells);
        true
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
        self.nodes.get(cell).map_or(f64::INFINITY, |n| n.g())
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
