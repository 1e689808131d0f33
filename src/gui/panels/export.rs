//! Exports for the robot stack, under the result: URDF, xacro, static TF
//! (ROS 2 / ROS 1), Autoware YAML, point clouds and the HTML report, with
//! the TF frame names (kept in the session). The files are what the CLI's
//! `export` writes: the same core function.

use std::path::{Path, PathBuf};

use egui::RichText;

use super::context::ViewContext;
use crate::export::{ExportFormat, Frames};
use crate::gui::command::{CommandSink, DialogPurpose, ModelCommand, UiCommand};
use crate::gui::widgets::path_field;

/// The button that writes the chosen format.
pub const EXPORT_AS_LABEL: &str = "Export for ROS";
/// The one-click report button.
pub const REPORT_LABEL: &str = "Save HTML report";

/// What the export panel keeps between frames.
#[derive(Debug)]
pub struct ExportPanel {
    pub format: ExportFormat,
    pub path: String,
    pub parent: String,
    pub child: String,
    /// The frames last synced from the model (edits are sent when they differ).
    synced: Option<Frames>,
}

impl Default for ExportPanel {
    fn default() -> Self {
        let frames = Frames::default();
        ExportPanel {
            format: ExportFormat::Urdf,
            path: default_path(Path::new("calibration.json"), ExportFormat::Urdf),
            parent: frames.parent,
            child: frames.child,
            synced: None,
        }
    }
}

/// `<result file's stem>.<format's extension>` beside the result file
/// (`_report.html` for the report).
pub fn default_path(result: &Path, format: ExportFormat) -> String {
    let stem = result
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("calibration");
    let name = match format {
        ExportFormat::Report => format!("{stem}_report.html"),
        ExportFormat::Tf2Ros2 => format!("{stem}_tf2_ros2.sh"),
        ExportFormat::TfRos1 => format!("{stem}_tf_ros1.sh"),
        f => format!("{stem}.{}", f.extension()),
    };
    result.with_file_name(name).display().to_string()
}

fn describe(format: ExportFormat) -> &'static str {
    match format {
        ExportFormat::Urdf => "URDF (fixed joint)",
        ExportFormat::Xacro => "xacro (properties + joint)",
        ExportFormat::Tf2Ros2 => "ROS 2 static TF (command + launch)",
        ExportFormat::TfRos1 => "ROS 1 static TF (yaw pitch roll!)",
        ExportFormat::AutowareYaml => "Autoware calibration YAML",
        ExportFormat::Ply => "PLY target points, before/after",
        ExportFormat::Pcd => "PCD target points, before/after",
        ExportFormat::Report => "HTML report",
    }
}

impl ExportPanel {
    /// Takes the model's frame names when they changed there (a session opened).
    pub fn sync(&mut self, frames: &Frames) {
        if self.synced.as_ref() != Some(frames) {
            self.parent = frames.parent.clone();
            self.child = frames.child.clone();
            self.synced = Some(frames.clone());
        }
    }

    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        cx: &ViewContext,
        result_path: &str,
        out: &mut CommandSink,
    ) {
        let state = cx.state;
        self.sync(&state.export_frames);
        let ok = state.final_pose().is_some();
        ui.label(RichText::new("For the robot").strong());
        ui.horizontal_wrapped(|ui| {
            let l = ui.label("parent frame");
            ui.add(egui::TextEdit::singleline(&mut self.parent).desired_width(140.0))
                .labelled_by(l.id);
            let l = ui.label("child frame");
            ui.add(egui::TextEdit::singleline(&mut self.child).desired_width(140.0))
                .labelled_by(l.id);
        });
        let frames = Frames {
            parent: self.parent.trim().to_string(),
            child: self.child.trim().to_string(),
        };
        let valid = frames.validate();
        if let Err(e) = &valid {
            ui.colored_label(ui.visuals().error_fg_color, e.to_string());
        } else if frames != state.export_frames {
            out.push(ModelCommand::SetExportFrames(frames.clone()));
            self.synced = Some(frames.clone());
        }
        let before = self.format;
        egui::ComboBox::from_label("format")
            .selected_text(describe(self.format))
            .show_ui(ui, |ui| {
                for f in ExportFormat::ALL {
                    ui.selectable_value(&mut self.format, f, describe(f));
                }
            });
        if self.format != before {
            self.path = default_path(Path::new(result_path), self.format);
        }
        path_field(ui, "Export file", &mut self.path, "rig.urdf");
        let path = self.path.trim().to_string();
        let can = ok && valid.is_ok();
        ui.horizontal_wrapped(|ui| {
            if ui
                .add_enabled(can && !path.is_empty(), egui::Button::new(EXPORT_AS_LABEL))
                .on_disabled_hover_text("no result to export yet (or a frame name is invalid)")
                .clicked()
            {
                out.push(ModelCommand::ExportAs {
                    format: self.format,
                    path: PathBuf::from(&path),
                });
            }
            if ui.add_enabled(ok, egui::Button::new("Browse…")).clicked() {
                out.push(UiCommand::Dialog(DialogPurpose::ExportAs));
            }
            if ui
                .add_enabled(can, egui::Button::new(REPORT_LABEL))
                .on_hover_text(
                    "inputs, pictures, pose with its uncertainty, f_cop, residuals, warnings",
                )
                .clicked()
            {
                out.push(ModelCommand::ExportAs {
                    format: ExportFormat::Report,
                    path: PathBuf::from(default_path(Path::new(result_path), ExportFormat::Report)),
                });
            }
        });
        if self.format == ExportFormat::TfRos1 {
            ui.weak("ROS 1's static_transform_publisher takes yaw pitch roll, in that order: the file does.");
        }
        for (format, path) in state.last_exports.iter().rev().take(3) {
            ui.weak(format!("{format}: {}", path.display()));
        }
    }
}
