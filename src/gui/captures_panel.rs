//! Opening captures (typed path, dialog, recent list, scan-file pairs) and
//! the list of open captures with their status.

use std::path::PathBuf;

use egui::{Color32, RichText};

use super::app::UiState;
use super::command::{Command, DialogPurpose};
use super::state::{AppState, CaptureStatus};
use crate::io::session::CaptureSource;

fn status_color(status: CaptureStatus, ui: &egui::Ui) -> Color32 {
    match status {
        CaptureStatus::Loading => ui.visuals().weak_text_color(),
        CaptureStatus::Error => ui.visuals().error_fg_color,
        CaptureStatus::Ready => ui.visuals().text_color(),
        CaptureStatus::Assigned => Color32::from_rgb(200, 160, 40),
        CaptureStatus::Solved => Color32::from_rgb(60, 170, 80),
    }
}

/// A typed path field with its label (for screen readers and tests).
pub fn path_field_ui(
    ui: &mut egui::Ui,
    label: &str,
    text: &mut String,
    hint: &str,
) -> egui::Response {
    let l = ui.label(label);
    ui.add(
        egui::TextEdit::singleline(text)
            .hint_text(hint)
            .desired_width(f32::INFINITY),
    )
    .labelled_by(l.id)
}

pub fn captures_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    ui_state: &mut UiState,
    recent: &[PathBuf],
    commands: &mut Vec<Command>,
) {
    ui.heading("Captures");
    let r = path_field_ui(
        ui,
        "Capture directory",
        &mut ui_state.capture_path,
        "path/to/placement_1",
    );
    let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    ui.horizontal(|ui| {
        let path = ui_state.capture_path.trim();
        if (ui
            .add_enabled(!path.is_empty(), egui::Button::new("Open capture"))
            .clicked()
            || enter)
            && !path.is_empty()
        {
            commands.push(Command::LoadCapture(CaptureSource::Dir {
                dir: PathBuf::from(path),
            }));
        }
        if ui.button("Browse…").clicked() {
            commands.push(Command::Dialog(DialogPurpose::CaptureDir));
        }
    });
    egui::CollapsingHeader::new("Two scan files")
        .id_salt("scan_pair")
        .show(ui, |ui| {
            path_field_ui(
                ui,
                "Positioning scan",
                &mut ui_state.positioning_path,
                "positioning.json or .csv",
            );
            if ui.small_button("Browse… (P)").clicked() {
                commands.push(Command::Dialog(DialogPurpose::PositioningFile));
            }
            path_field_ui(
                ui,
                "Acquisition scan",
                &mut ui_state.acquisition_path,
                "acquisition.json or .csv",
            );
            if ui.small_button("Browse… (A)").clicked() {
                commands.push(Command::Dialog(DialogPurpose::AcquisitionFile));
            }
            let (p, a) = (
                ui_state.positioning_path.trim(),
                ui_state.acquisition_path.trim(),
            );
            if ui
                .add_enabled(
                    !p.is_empty() && !a.is_empty(),
                    egui::Button::new("Open scan pair"),
                )
                .clicked()
            {
                commands.push(Command::LoadCapture(CaptureSource::Files {
                    positioning: PathBuf::from(p),
                    acquisition: PathBuf::from(a),
                }));
            }
        });
    if !recent.is_empty() {
        egui::CollapsingHeader::new("Recent captures")
            .id_salt("recent")
            .show(ui, |ui| {
                for path in recent {
                    let name = path
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    if ui
                        .link(name)
                        .on_hover_text(path.display().to_string())
                        .clicked()
                    {
                        commands.push(Command::LoadCapture(CaptureSource::Dir {
                            dir: path.clone(),
                        }));
                    }
                }
            });
    }
    ui.add_space(4.0);
    if state.captures.is_empty() {
        ui.weak("No capture open. Drop a capture directory on the window, or type its path above.");
        return;
    }
    for c in &state.captures {
        let status = c.status();
        ui.horizontal(|ui| {
            let shown = state.selected == Some(c.id);
            if ui
                .selectable_label(shown, RichText::new(&c.name).strong())
                .clicked()
            {
                commands.push(Command::SelectCapture(c.id));
            }
            if status == CaptureStatus::Loading {
                ui.spinner();
            }
            let text = if c.stale && c.solved.is_some() {
                "out of date".to_string()
            } else {
                status.label().to_string()
            };
            ui.label(RichText::new(text).color(status_color(status, ui)));
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if ui
                    .small_button("close")
                    .on_hover_text("close this capture")
                    .clicked()
                {
                    commands.push(Command::RemoveCapture(c.id));
                }
            });
        });
        if let Some(p) = &c.progress {
            ui.weak(p);
        }
        if let Some(e) = &c.load_error {
            ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
        }
        if let Some(Err(e)) = &c.solved {
            if !c.stale {
                ui.label(RichText::new(format!("solve: {e}")).color(ui.visuals().error_fg_color));
            }
        }
    }
    let solvable = state.captures.iter().filter(|c| c.can_solve()).count();
    if solvable > 1 && ui.button(format!("Solve all ({solvable})")).clicked() {
        commands.push(Command::SolveAll);
    }
}
