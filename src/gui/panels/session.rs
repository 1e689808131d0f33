//! Saving and opening a session file.

use std::path::PathBuf;

use crate::gui::command::{CommandSink, DialogPurpose, ModelCommand, UiCommand};
use crate::gui::model::AppState;
use crate::gui::widgets::path_field;

#[derive(Debug, Default)]
pub struct SessionPanel {
    pub path: String,
    shown_file: Option<PathBuf>,
}

impl SessionPanel {
    /// Shows the session file the model last saved or opened.
    pub fn sync(&mut self, state: &AppState) {
        if state.session_file != self.shown_file {
            self.shown_file = state.session_file.clone();
            if let Some(p) = &self.shown_file {
                self.path = p.display().to_string();
            }
        }
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, out: &mut CommandSink) {
        ui.heading("Session");
        path_field(ui, "Session file", &mut self.path, "session.json");
        let path = self.path.trim().to_string();
        ui.horizontal_wrapped(|ui| {
            let has = !path.is_empty();
            if ui
                .add_enabled(has, egui::Button::new("Save session"))
                .clicked()
            {
                out.push(ModelCommand::SaveSession(PathBuf::from(&path)));
            }
            if ui
                .add_enabled(has, egui::Button::new("Open session"))
                .clicked()
            {
                out.push(ModelCommand::LoadSession(PathBuf::from(&path)));
            }
        });
        ui.horizontal_wrapped(|ui| {
            if ui.small_button("Browse to save…").clicked() {
                out.push(UiCommand::Dialog(DialogPurpose::SaveSession));
            }
            if ui.small_button("Browse to open…").clicked() {
                out.push(UiCommand::Dialog(DialogPurpose::OpenSession));
            }
        });
    }
}
