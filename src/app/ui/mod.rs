//! The editor's panels, each a small `ui` function that draws and returns
//! actions: the menu bar, the toolbar (run and replay), the side panel, the
//! canvas, the results and plots, the dialogs, the status bar.

pub mod canvas;
pub mod controls;
pub mod dialogs;
pub mod live;
pub mod menu;
pub mod plots;
pub mod results;
pub mod status;
pub mod texture;
pub mod toolbar;
pub mod view;
