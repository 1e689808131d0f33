//! Export (result file, clipboard), session save/open, the menu and status
//! bars, and the "unsaved result" question on quit.

use std::path::PathBuf;

use egui::RichText;
use nalgebra::Isometry3;

use super::app::UiState;
use super::captures_panel::path_field_ui;
use super::command::{Command, DialogPurpose};
use super::state::AppState;
use crate::geometry::Pose;
use crate::solve::{combine_placements, CombinedPose};

fn used_poses(state: &AppState) -> Vec<Isometry3<f64>> {
    state
        .used_captures()
        .filter_map(|c| {
            c.solution()
                .map(|s| s.solution.positioning_from_acquisition)
        })
        .collect()
}

/// The mean of the used placements (the core's combination), with its spread.
pub fn combined_pose(state: &AppState) -> Option<(Pose, CombinedPose, usize)> {
    let poses = used_poses(state);
    let combined = combine_placements(&poses)?;
    Some((
        Pose::from_isometry(&combined.positioning_from_acquisition),
        combined,
        poses.len(),
    ))
}

/// The pose to export or copy: the result of the core's `calibrate` on the
/// current inputs (the joint refinement), or nothing while it runs or when
/// it refused.
pub fn final_pose(state: &AppState) -> Option<Isometry3<f64>> {
    state
        .current_joint()
        .map(|j| j.refinement.positioning_from_acquisition)
}

/// The 4×4 `positioning_from_acquisition`, row by row.
pub fn clipboard_matrix(pose: &Isometry3<f64>) -> String {
    let m = pose.to_homogeneous();
    (0..4)
        .map(|r| {
            (0..4)
                .map(|c| format!("{:.9}", m[(r, c)]))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// xyz and rpy in SI units and in mm / degrees.
pub fn clipboard_pose(pose: &Isometry3<f64>) -> String {
    let p = Pose::from_isometry(pose);
    let [x, y, z] = p.xyz_m;
    let [r, pi, ya] = p.rpy_rad;
    format!(
        "xyz_m: {x:.6} {y:.6} {z:.6}\nrpy_rad: {r:.9} {pi:.9} {ya:.9}\nxyz_mm: {:.2} {:.2} {:.2}\nrpy_deg: {:.4} {:.4} {:.4}",
        x * 1e3,
        y * 1e3,
        z * 1e3,
        r.to_degrees(),
        pi.to_degrees(),
        ya.to_degrees()
    )
}

pub fn menu_bar_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    ui_state: &mut UiState,
    commands: &mut Vec<Command>,
) {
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
                    commands.push(Command::Dialog(purpose));
                }
            }
            ui.separator();
            if ui.button("Quit").clicked() {
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
        });
        ui.menu_button("Help", |ui| {
            ui.label("Keys: 1–5 give the selected segment a role (H_A, H_B, L_A, L_B, L_C),");
            ui.label("0 or Delete clears its roles, Esc deselects, F5 or Ctrl+Enter solves.");
            ui.label("Every file dialog has a typed-path field beside it.");
        });
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            let label = if state.dark {
                "Light theme"
            } else {
                "Dark theme"
            };
            if ui.button(label).clicked() {
                commands.push(Command::SetDark(!state.dark));
            }
            if state.unsaved_result {
                ui.label(RichText::new("result not exported").color(ui.visuals().warn_fg_color));
            }
        });
        let _ = ui_state;
    });
}

pub fn status_bar_ui(ui: &mut egui::Ui, state: &AppState, busy: usize, frame_ms: Option<f32>) {
    ui.horizontal(|ui| {
        if let Some(ms) = frame_ms {
            ui.weak(format!("frame {ms:.1} ms"))
                .on_hover_text("CPU time of the app's last frames (drawing excluded)");
            ui.separator();
        }
        if busy > 0 {
            ui.spinner();
            ui.weak(format!("{busy} job(s) running"));
            ui.separator();
        }
        if let Some(m) = state.last_message() {
            let color = if m.error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().text_color()
            };
            ui.label(RichText::new(&m.text).color(color));
        }
    });
}

pub fn session_ui(ui: &mut egui::Ui, ui_state: &mut UiState, commands: &mut Vec<Command>) {
    ui.heading("Session");
    path_field_ui(
        ui,
        "Session file",
        &mut ui_state.session_path,
        "session.json",
    );
    let path = ui_state.session_path.trim().to_string();
    ui.horizontal(|ui| {
        let has = !path.is_empty();
        if ui
            .add_enabled(has, egui::Button::new("Save session"))
            .clicked()
        {
            commands.push(Command::SaveSession(PathBuf::from(&path)));
        }
        if ui
            .add_enabled(has, egui::Button::new("Open session"))
            .clicked()
        {
            commands.push(Command::LoadSession(PathBuf::from(&path)));
        }
    });
    ui.horizontal(|ui| {
        if ui.small_button("Browse to save…").clicked() {
            commands.push(Command::Dialog(DialogPurpose::SaveSession));
        }
        if ui.small_button("Browse to open…").clicked() {
            commands.push(Command::Dialog(DialogPurpose::OpenSession));
        }
    });
}

pub fn export_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    ui_state: &mut UiState,
    commands: &mut Vec<Command>,
) {
    ui.heading("Export");
    let solved = final_pose(state).is_some();
    path_field_ui(
        ui,
        "Result file",
        &mut ui_state.export_path,
        "calibration.json",
    );
    let path = ui_state.export_path.trim().to_string();
    ui.horizontal(|ui| {
        if ui
            .add_enabled(
                solved && !path.is_empty(),
                egui::Button::new("Export result"),
            )
            .clicked()
        {
            commands.push(Command::ExportResult(PathBuf::from(&path)));
        }
        if ui
            .add_enabled(solved, egui::Button::new("Browse…"))
            .clicked()
        {
            commands.push(Command::Dialog(DialogPurpose::ExportResult));
        }
    });
    ui.horizontal(|ui| {
        if ui
            .add_enabled(solved, egui::Button::new("Copy 4×4 matrix"))
            .clicked()
        {
            commands.push(Command::CopyMatrix);
        }
        if ui
            .add_enabled(solved, egui::Button::new("Copy xyz / rpy"))
            .clicked()
        {
            commands.push(Command::CopyPose);
        }
    });
    if let Some(p) = &state.last_export {
        ui.weak(format!("last written: {}", p.display()));
    }
}

pub fn quit_dialog_ui(
    ctx: &egui::Context,
    state: &AppState,
    ui_state: &mut UiState,
    commands: &mut Vec<Command>,
) {
    if !ui_state.quit_dialog {
        return;
    }
    egui::Modal::new(egui::Id::unique("quit_dialog")).show(ctx, |ui| {
        ui.heading("Quit without exporting?");
        ui.label("The calibration result has not been written to a file.");
        if let Some(p) = &state.last_export {
            ui.weak(format!("(last export: {})", p.display()));
        }
        ui.horizontal(|ui| {
            let path = ui_state.export_path.trim().to_string();
            if ui
                .add_enabled(
                    !path.is_empty(),
                    egui::Button::new(format!("Export to {path}")),
                )
                .clicked()
            {
                commands.push(Command::ExportResult(PathBuf::from(&path)));
                commands.push(Command::CancelQuit);
            }
            if ui.button("Quit without exporting").clicked() {
                commands.push(Command::QuitAnyway);
            }
            if ui.button("Cancel").clicked() {
                commands.push(Command::CancelQuit);
            }
        });
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipboard_texts_carry_the_pose() {
        let pose = Pose::new([-0.33, 0.01, 0.95], [0.0, 30f64.to_radians(), 0.0]).to_isometry();
        let m = clipboard_matrix(&pose);
        assert_eq!(m.lines().count(), 4);
        assert!(m.lines().next().unwrap().ends_with("-0.330000000"), "{m}");
        assert_eq!(
            m.lines().last().unwrap(),
            "0.000000000 0.000000000 0.000000000 1.000000000"
        );
        let p = clipboard_pose(&pose);
        assert!(p.contains("xyz_m: -0.330000 0.010000 0.950000"), "{p}");
        assert!(p.contains("rpy_deg: 0.0000 30.0000 0.0000"), "{p}");
    }
}
