//! The commands that have a keyboard shortcut, in one table: each one's
//! menu text, tooltip, shortcuts and the action it asks for. The menu and
//! the toolbar take their labels from here and the shortcut decoder its keys,
//! so a menu can never name a shortcut that does something else.

use super::action::Action;
use egui::{Key, KeyboardShortcut, Modifiers};

const CTRL: Modifiers = Modifiers::COMMAND;
const CTRL_SHIFT: Modifiers = Modifiers {
    shift: true,
    ..Modifiers::COMMAND
};
const OPEN: &[KeyboardShortcut] = &[KeyboardShortcut::new(CTRL, Key::O)];
const SAVE: &[KeyboardShortcut] = &[KeyboardShortcut::new(CTRL, Key::S)];
const UNDO: &[KeyboardShortcut] = &[KeyboardShortcut::new(CTRL, Key::Z)];
const REDO: &[KeyboardShortcut] = &[
    KeyboardShortcut::new(CTRL_SHIFT, Key::Z),
    KeyboardShortcut::new(CTRL, Key::Y),
];
const GO: &[KeyboardShortcut] = &[KeyboardShortcut::new(Modifiers::NONE, Key::Enter)];
const CANCEL: &[KeyboardShortcut] = &[KeyboardShortcut::new(Modifiers::NONE, Key::Escape)];

/// A command with a shortcut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Open a file through the desktop's dialog.
    Open,
    /// Save to the document's file (or ask where).
    Save,
    /// Undo the last map edit.
    Undo,
    /// Redo.
    Redo,
    /// Run the selected planners.
    Go,
    /// Stop the run.
    Cancel,
}

/// When a command's shortcut works.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Everywhere, a text field focused or not.
    Everywhere,
    /// Unless a text field has the focus (it takes the keys: Enter ends the
    /// edit, Ctrl+Z undoes typing).
    NotTyping,
}

impl Command {
    /// Every command, in the order their shortcuts are decoded (Redo's
    /// Ctrl+Shift+Z before Undo's Ctrl+Z, which it would match too).
    pub const ALL: [Command; 6] = [
        Command::Redo,
        Command::Undo,
        Command::Open,
        Command::Save,
        Command::Go,
        Command::Cancel,
    ];

    /// The menu's or the button's text.
    pub fn text(self) -> &'static str {
        match self {
            Command::Open => "Open...",
            Command::Save => "Save",
            Command::Undo => "Undo",
            Command::Redo => "Redo",
            Command::Go => "Go",
            Command::Cancel => "Cancel",
        }
    }

    /// What it does, for a tooltip.
    pub fn tooltip(self) -> &'static str {
        match self {
            Command::Open => "Open a map file",
            Command::Save => "Save the map to its file (an untitled map asks where)",
            Command::Undo => "Undo the last map edit (a whole stroke)",
            Command::Redo => "Redo the edit undone last",
            Command::Go => "Run the selected planners on a snapshot of the map",
            Command::Cancel => "Stop the run",
        }
    }

    /// Its shortcuts, the first one named in menus.
    pub fn shortcuts(self) -> &'static [KeyboardShortcut] {
        match self {
            Command::Open => OPEN,
            Command::Save => SAVE,
            Command::Undo => UNDO,
            Command::Redo => REDO,
            Command::Go => GO,
            Command::Cancel => CANCEL,
        }
    }

    /// Where its shortcuts work.
    pub fn scope(self) -> Scope {
        match self {
            Command::Open | Command::Save | Command::Cancel => Scope::Everywhere,
            Command::Undo | Command::Redo | Command::Go => Scope::NotTyping,
        }
    }

    /// Its shortcuts in words ("Ctrl+Shift+Z, Ctrl+Y").
    pub fn shortcut_text(self) -> String {
        self.shortcuts()
            .iter()
            .map(|s| {
                let mut t = String::new();
                if s.modifiers.command || s.modifiers.ctrl {
                    t.push_str("Ctrl+");
                }
                if s.modifiers.shift {
                    t.push_str("Shift+");
                }
                t.push_str(match s.logical_key {
                    Key::Enter => "Enter",
                    Key::Escape => "Esc",
                    other => other.name(),
                });
                t
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The menu entry: its text and its shortcuts.
    pub fn menu_text(self) -> String {
        format!("{}  ({})", self.text(), self.shortcut_text())
    }

    /// The tooltip with the shortcuts.
    pub fn hover_text(self) -> String {
        format!("{} ({})", self.tooltip(), self.shortcut_text())
    }

    /// The action it asks for.
    pub fn action(self) -> Action {
        match self {
            Command::Open => Action::OpenDialog { factor: 1 },
            Command::Save => Action::Save,
            Command::Undo => Action::Undo,
            Command::Redo => Action::Redo,
            Command::Go => Action::Go,
            Command::Cancel => Action::Cancel,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn menu_texts_name_the_shortcuts_that_are_decoded() {
        assert_eq!(Command::Redo.menu_text(), "Redo  (Ctrl+Shift+Z, Ctrl+Y)");
        assert_eq!(Command::Open.menu_text(), "Open...  (Ctrl+O)");
        assert_eq!(Command::Go.shortcut_text(), "Enter");
        // No two commands share a shortcut.
        let all: Vec<_> = Command::ALL.iter().flat_map(|c| c.shortcuts()).collect();
        for (i, a) in all.iter().enumerate() {
            assert!(!all[i + 1..].contains(a), "{a:?} twice");
        }
    }
}
