//! The menu bar, the status bar and the "quit without exporting?" question.

use std::path::PathBuf;

use egui::RichText;

use super::context::ViewContext;
use crate::gui::command::{CommandSink, DialogPurpose, ModelCommand, UiCommand};

/// The menu bar.
pub struct MenuBar;

impl MenuBar {
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                let items = [
                    ("Open capture directory…", DialogPurpose::CaptureDir),
                    ("Read rough pose file…", DialogPurpose::RoughFile),
                    ("Open session…", DialogPurpose::OpenSession),
                    ("Save session as…", DialogPurpose::SaveSession),
                    ("Export result as…", DialogPurpose::ExportResult),
                ];
                for (label, purpose) in items {
                    if ui.button(label).clicked() {
                        out.push(UiCommand::Dialog(purpose));
                    }
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Help", |ui| {
                ui.label("Keys: 1–5 give the selected segment a role (H_A, H_B, L_A, L_B, L_C),");
                ui.label("0 or Delete clears its roles, Esc deselects,");
                ui.label("F5 or Ctrl+Enter solves the shown capture, F6 or Ctrl+Shift+Enter solves all.");
                ui.label("Plots: drag to pan, Ctrl+wheel to zoom, double-click or \"Reset views\" to reset;");
                ui.label("the wheel alone scrolls the page.");
                ui.label("Every file dialog has a typed-path field beside it.");
            });
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                let label = if cx.dark { "Light theme" } else { "Dark theme" };
                if ui.button(label).clicked() {
                    out.push(UiCommand::SetDark(!cx.dark));
                }
                if cx.state.unsaved_result {
                    ui.label(
                        RichText::new("result not exported").color(ui.visuals().warn_fg_color),
                    );
                }
            });
        });
    }
}

/// The status bar: jobs running and the latest message.
pub fn status_bar(ui: &mut egui::Ui, cx: &ViewContext) {
    ui.horizontal(|ui| {
        if let Some(ms) = cx.frame_ms {
            ui.weak(format!("frame {ms:.1} ms"))
                .on_hover_text("CPU time of the app's last frames (drawing excluded)");
            ui.separator();
        }
        if cx.busy > 0 {
            ui.spinner();
            ui.weak(format!("{} job(s) running", cx.busy));
            ui.separator();
        }
        if let Some(m) = cx.state.last_message() {
            let color = if m.error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().text_color()
            };
            ui.label(RichText::new(&m.text).color(color));
        }
    });
}

/// The question asked when the window closes with an unexported result.
#[derive(Debug, Default)]
pub struct QuitDialog {
    pub open: bool,
    /// The operator chose to quit anyway.
    pub confirmed: bool,
}

impl QuitDialog {
    pub fn ui(
        &mut self,
        ctx: &egui::Context,
        cx: &ViewContext,
        export_path: &str,
        out: &mut CommandSink,
    ) {
        if !self.open {
            return;
        }
        egui::Modal::new(egui::Id::unique("quit_dialog")).show(ctx, |ui| {
            ui.heading("Quit without exporting?");
            ui.label("The calibration result has not been written to a file.");
            if let Some(p) = &cx.state.last_export {
                ui.weak(format!("(last export: {})", p.display()));
            }
            ui.horizontal(|ui| {
                let path = export_path.trim().to_string();
                if ui
                    .add_enabled(
                        !path.is_empty() && cx.state.final_pose().is_some(),
                        egui::Button::new(format!("Export to {path}")),
                    )
                    .clicked()
                {
                    out.push(ModelCommand::ExportResult(PathBuf::from(&path)));
                    out.push(UiCommand::CancelQuit);
                }
                if ui.button("Quit without exporting").clicked() {
                    out.push(UiCommand::QuitAnyway);
                }
                if ui.button("Cancel").clicked() {
                    out.push(UiCommand::CancelQuit);
                }
            });
        });
    }
}
