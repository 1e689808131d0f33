//! What every panel reads while drawing: the model, read-only, and a few
//! facts about the window.

use std::path::PathBuf;

use crate::gui::model::AppState;

/// What panels read while drawing.
pub struct ViewContext<'a> {
    pub state: &'a AppState,
    /// Background jobs running.
    pub busy: usize,
    pub recent: &'a [PathBuf],
    pub dark: bool,
    /// Shown in the status bar when set.
    pub frame_ms: Option<f32>,
}
