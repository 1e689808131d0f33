//! Opening captures (typed path, dialog, recent list, scan-file pairs) and
//! the list of open captures with their status.

/// The button that opens the drive check.
pub const DRIVE_BUTTON_LABEL: &str = "Check on a drive…";

use std::path::PathBuf;

use egui::{Color32, RichText};

use super::context::ViewContext;
use crate::gui::command::{CommandSink, DialogPurpose, ModelCommand, UiCommand};
use crate::gui::model::CaptureStatus;
use crate::gui::widgets::path_field;
use crate::io::session::CaptureSource;

/// The label of the button that solves every assigned capture.
pub const SOLVE_ALL_LABEL: &str = "Solve all";

fn status_color(status: CaptureStatus, ui: &egui::Ui) -> Color32 {
    match status {
        CaptureStatus::Loading | CaptureStatus::Solving => ui.visuals().weak_text_color(),
        CaptureStatus::Error | CaptureStatus::Refused => ui.visuals().error_fg_color,
        CaptureStatus::Ready => ui.visuals().text_color(),
        CaptureStatus::Assigned => Color32::from_rgb(200, 160, 40),
        CaptureStatus::Solved => Color32::from_rgb(60, 170, 80),
    }
}

#[derive(Debug, Default)]
pub struct CapturesPanel {
    pub capture_path: String,
    pub positioning_path: String,
    pub acquisition_path: String,
}

impl CapturesPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        ui.heading("Captures");
        let r = path_field(
            ui,
            "Capture directory",
            &mut self.capture_path,
            "path/to/placement_1",
        );
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        ui.horizontal_wrapped(|ui| {
            let path = self.capture_path.trim();
            if (ui
                .add_enabled(!path.is_empty(), egui::Button::new("Open capture"))
                .clicked()
                || enter)
                && !path.is_empty()
            {
                out.push(ModelCommand::LoadCapture(CaptureSource::Dir {
                    dir: PathBuf::from(path),
                }));
            }
            if ui.button("Browse…").clicked() {
                out.push(UiCommand::Dialog(DialogPurpose::CaptureDir));
            }
        });
        if ui
            .button("From a ROS bag…")
            .on_hover_text("ROS 1 .bag, ROS 2 MCAP or SQLite3: find the still windows, import them as placements")
            .clicked()
        {
            out.push(UiCommand::ShowBagWindow);
        }
        if ui
            .button("From live lidars…")
            .on_hover_text("SICK LMS1xx/TiM over Ethernet, Hokuyo URG over USB serial: see both scans live, capture N frames")
            .clicked()
        {
            out.push(UiCommand::ShowLiveWindow);
        }
        if ui
            .button(DRIVE_BUTTON_LABEL)
            .on_hover_text("Reconstruct a drive in 3D with the rough and the calibrated extrinsic: how crisp, a section's width, the clock offset")
            .clicked()
        {
            out.push(UiCommand::ShowDriveWindow);
        }
        self.pair_ui(ui, out);
        if !cx.recent.is_empty() {
            egui::CollapsingHeader::new("Recent captures")
                .id_salt("recent")
                .show(ui, |ui| {
                    for path in cx.recent {
                        let name = path
                            .file_name()
                            .map(|n| n.to_string_lossy().into_owned())
                            .unwrap_or_default();
                        if ui
                            .link(name)
                            .on_hover_text(path.display().to_string())
                            .clicked()
                        {
                            out.push(ModelCommand::LoadCapture(CaptureSource::Dir {
                                dir: path.clone(),
                            }));
                        }
                    }
                });
        }
        ui.add_space(4.0);
        list_ui(ui, cx, out);
    }

    fn pair_ui(&mut self, ui: &mut egui::Ui, out: &mut CommandSink) {
        egui::CollapsingHeader::new("Two scan files")
            .id_salt("scan_pair")
            .show(ui, |ui| {
                path_field(
                    ui,
                    "Positioning scan",
                    &mut self.positioning_path,
                    "positioning.json or .csv",
                );
                if ui.small_button("Browse… (P)").clicked() {
                    out.push(UiCommand::Dialog(DialogPurpose::PositioningFile));
                }
                path_field(
                    ui,
                    "Acquisition scan",
                    &mut self.acquisition_path,
                    "acquisition.json or .csv",
                );
                if ui.small_button("Browse… (A)").clicked() {
                    out.push(UiCommand::Dialog(DialogPurpose::AcquisitionFile));
                }
                let (p, a) = (self.positioning_path.trim(), self.acquisition_path.trim());
                if ui
                    .add_enabled(
                        !p.is_empty() && !a.is_empty(),
                        egui::Button::new("Open scan pair"),
                    )
                    .clicked()
                {
                    out.push(ModelCommand::LoadCapture(CaptureSource::Files {
                        positioning: PathBuf::from(p),
                        acquisition: PathBuf::from(a),
                    }));
                }
            });
    }
}

/// The open captures. "Solve all" sits above the list, so lines that
/// appear under a capture never move it.
fn list_ui(ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
    let state = cx.state;
    if state.captures.is_empty() {
        ui.weak("No capture open. Drop a capture directory on the window, or type its path above.");
        return;
    }
    let solvable = state.captures.iter().filter(|c| state.can_solve(c)).count();
    if ui
        .add_enabled(
            solvable > 0,
            egui::Button::new(format!("{SOLVE_ALL_LABEL} ({solvable})")),
        )
        .on_hover_text("solve every capture whose assignment the checks accept (F6)")
        .clicked()
    {
        out.push(ModelCommand::SolveAll);
    }
    for c in &state.captures {
        let status = state.status(c);
        ui.horizontal(|ui| {
            let shown = state.selected == Some(c.id);
            if ui
                .selectable_label(shown, RichText::new(&c.name).strong())
                .clicked()
            {
                out.push(ModelCommand::SelectCapture(c.id));
            }
            if matches!(status, CaptureStatus::Loading | CaptureStatus::Solving) {
                ui.spinner();
            }
            ui.label(RichText::new(status.label()).color(status_color(status, ui)));
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if ui
                    .small_button("close")
                    .on_hover_text("close this capture")
                    .clicked()
                {
                    out.push(ModelCommand::RemoveCapture(c.id));
                }
            });
        });
        let line = match &c.load {
            crate::gui::model::LoadState::Loading(p) => Some((p.clone(), false)),
            crate::gui::model::LoadState::Failed(e) => Some((e.clone(), true)),
            crate::gui::model::LoadState::Loaded(_) => state
                .refusal(c)
                .filter(|_| c.wanted)
                .map(|e| (format!("solve refused: {e}"), true)),
        };
        if let Some((text, error)) = line {
            let color = if error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().weak_text_color()
            };
            ui.label(RichText::new(text).color(color));
        }
    }
}
