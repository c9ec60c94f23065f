//! Freeing a big leg's memory off the planning thread. Unmapping the pages
//! of a 4080x4080 leg (its hierarchy and design, ~3.5 GB touched) takes
//! ~0.3 s; a cancel, or the next leg, would otherwise wait for it. A
//! hierarchy whose set-up is cancelled half-way is freed aside too.

use std::ops::{Deref, DerefMut};

/// Cells from which a leg's memory is freed on a thread of its own.
const ASIDE_CELLS: usize = 1 << 20;

/// Owns a value and, when the leg has [`ASIDE_CELLS`] cells or more, drops
/// it on a short-lived thread (inline if no thread can be started).
pub(in crate::planner::tom) struct FreedAside<T: Send + 'static> {
    value: Option<T>,
    aside: bool,
}

impl<T: Send + 'static> FreedAside<T> {
    /// Wraps the memory of a leg of `cells` cells.
    pub(in crate::planner::tom) fn new(value: T, cells: usize) -> FreedAside<T> {
        FreedAside {
            value: Some(value),
            aside: cells >= ASIDE_CELLS,
        }
    }
}

impl<T: Send + 'static> FreedAside<T> {
    /// The value, to be kept (it is no longer freed aside).
    pub(in crate::planner::tom) fn into_inner(mut self) -> T {
        match self.value.take() {
            Some(v) => v,
            None => unreachable!("a FreedAside holds its value until dropped"),
        }
    }
}

impl<T: Send + 'static> Deref for FreedAside<T> {
    type Target = T;
    fn deref(&self) -> &T {
        // `value` is `Some` until the drop.
        match &self.value {
            Some(v) => v,
            None => unreachable!("a FreedAside holds its value until dropped"),
        }
    }
}

impl<T: Send + 'static> DerefMut for FreedAside<T> {
    fn deref_mut(&mut self) -> &mut T {
        match &mut self.value {
            Some(v) => v,
            None => unreachable!("a FreedAside holds its value until dropped"),
        }
    }
}

impl<T: Send + 'static> Drop for FreedAside<T> {
    fn drop(&mut self) {
        if let Some(v) = self.value.take()
            && self.aside
        {
            // When the thread cannot start, the closure and `v` with it are
            // dropped here.
            let _ = std::thread::Builder::new()
                .name("tom-free".into())
                .spawn(move || drop(v));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    /// Says on a channel which thread dropped it.
    struct Tell(mpsc::Sender<std::thread::ThreadId>);
    impl Drop for Tell {
        fn drop(&mut self) {
            let _ = self.0.send(std::thread::current().id());
        }
    }

    #[test]
    fn small_legs_free_inline_and_big_ones_aside() {
        let here = std::thread::current().id();
        for (cells, inline) in [(1000, true), (ASIDE_CELLS, false)] {
            let (tx, rx) = mpsc::channel();
            drop(FreedAside::new(Tell(tx), cells));
            let by = rx.recv().unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(by == here, inline, "{cells} cells");
        }
    }
}
