//! The map being edited: brush strokes, undo/redo, the unsaved-changes flag.
//! Pure logic (no egui), so it is tested directly.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use tomstar::map::{Cell, Map, Pos};

/// What the left mouse button paints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Brush {
    /// Obstacle (1).
    Obstacle,
    /// Free (0).
    Free,
    /// Start (3), unique.
    Start,
    /// Goal (4), unique.
    Goal,
    /// Stopover (2).
    Stop,
}

impl Brush {
    /// The cell it paints.
    pub fn cell(self) -> Cell {
        match self {
            Brush::Obstacle => Cell::Obstacle,
            Brush::Free => Cell::Free,
            Brush::Start => Cell::Start,
            Brush::Goal => Cell::Goal,
            Brush::Stop => Cell::Stopover,
        }
    }

    /// The button label, as in the study.
    pub fn label(self) -> &'static str {
        match self {
            Brush::Obstacle => "Obstacle",
            Brush::Free => "Free",
            Brush::Start => "Start",
            Brush::Goal => "Goal",
            Brush::Stop => "Stop",
        }
    }
}

/// The edited map with its history.
pub struct Editor {
    /// The map.
    pub map: Map,
    /// Where it was loaded from or last saved to.
    pub path: Option<PathBuf>,
    /// Changed since the last load or save.
    pub dirty: bool,
    undo: Vec<Map>,
    redo: Vec<Map>,
    stroke_open: bool,
    /// Cells changed since the view last looked (for partial texture updates).
    pub changed: Vec<usize>,
    /// Bumped on every change that replaces the whole map.
    pub generation: u64,
}

/// Undo steps kept (each a copy of the map: 1 MB at 1000x1000).
const HISTORY: usize = 100;

impl Editor {
    /// Starts on a map.
    pub fn new(map: Map, path: Option<PathBuf>) -> Editor {
        Editor {
            map,
            path,
            dirty: false,
            undo: Vec::new(),
            redo: Vec::new(),
            stroke_open: false,
            changed: Vec::new(),
            generation: 0,
        }
    }

    /// Begins a stroke: one undo step however many cells it paints.
    pub fn begin_stroke(&mut self) {
        if !self.stroke_open {
            self.push_undo();
            self.stroke_open = true;
        }
    }

    /// Ends a stroke (drops the undo step if nothing changed).
    pub fn end_stroke(&mut self) {
        if self.stroke_open {
            self.stroke_open = false;
            if self.undo.last() == Some(&self.map) {
                self.undo.pop();
            }
        }
    }

    fn push_undo(&mut self) {
        self.undo.push(self.map.clone());
        if self.undo.len() > HISTORY {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    /// Paints a square of `size` cells centred on `at`. Returns whether anything changed.
    pub fn paint(&mut self, at: Pos, size: usize, cell: Cell) -> bool {
        let size = size.max(1);
        // Start and goal are single cells whatever the brush size.
        let size = if matches!(cell, Cell::Start | Cell::Goal) {
            1
        } else {
            size
        };
        let half = (size - 1) / 2;
        let mut any = false;
        for r in at.0.saturating_sub(half)..(at.0.saturating_sub(half) + size).min(self.map.rows())
        {
            for c in
                at.1.saturating_sub(half)..(at.1.saturating_sub(half) + size).min(self.map.cols())
            {
                let ch = self.map.paint((r, c), cell);
                any |= !ch.is_empty();
                self.changed.extend(ch);
            }
        }
        if any {
            self.dirty = true;
        }
        any
    }

    /// Replaces the whole map (New, Reset, Load, generators) as one undo step.
    pub fn replace(&mut self, map: Map, path: Option<PathBuf>, dirty: bool) {
        self.push_undo();
        self.map = map;
        self.path = path;
        self.dirty = dirty;
        self.generation += 1;
    }

    /// Undo one step.
    pub fn undo(&mut self) -> bool {
        self.end_stroke();
        match self.undo.pop() {
            Some(m) => {
                self.redo.push(std::mem::replace(&mut self.map, m));
                self.dirty = true;
                self.generation += 1;
                true
            }
            None => false,
        }
    }

    /// Redo one step.
    pub fn redo(&mut self) -> bool {
        match self.redo.pop() {
            Some(m) => {
                self.undo.push(std::mem::replace(&mut self.map, m));
                self.dirty = true;
                self.generation += 1;
                true
            }
            None => false,
        }
    }

    /// Whether there is something to undo / redo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }
    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strokes_undo_as_one_step() {
        let mut e = Editor::new(Map::reset(10, 10), None);
        let before = e.map.clone();
        e.begin_stroke();
        e.paint((5, 5), 3, Cell::Obstacle);
        e.paint((5, 6), 3, Cell::Obstacle);
        e.end_stroke();
        assert_eq!(e.map.find(Cell::Obstacle).len(), 12);
        assert!(e.dirty);
        assert!(e.undo());
        assert_eq!(e.map, before);
        assert!(e.redo());
        assert_eq!(e.map.find(Cell::Obstacle).len(), 12);
    }

    #[test]
    fn start_moves_instead_of_duplicating() {
        let mut e = Editor::new(Map::reset(5, 5), None);
        e.paint((3, 3), 3, Cell::Start);
        assert_eq!(e.map.find(Cell::Start), vec![(3, 3)]);
    }
}
