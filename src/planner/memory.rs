//! Per-cell search memory of the A* family (A*, JPS, Theta*): one definition
//! of the node each of them keeps per cell, and of the reset between runs
//! that visits only the cells the last run touched (a 1000x1000 map is not
//! swept for a search that saw a hundred cells).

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
