//! The rough pose: from a file (named, or found beside the captures) or
//! typed (x, y, z in mm; roll, pitch, yaw in degrees), each field checked
//! as it is typed.

use egui::RichText;
use nalgebra::Isometry3;

use super::context::ViewContext;
use crate::geometry::Pose;
use crate::gui::command::{CommandSink, DialogPurpose, ModelCommand, UiCommand};
use crate::gui::format;
use crate::gui::model::{AppState, RoughSource};
use crate::gui::widgets::{number_field, parse_number, path_field};

/// The pose the six fields describe (display units), if all are numbers.
pub fn typed_pose(fields: &[String; 6]) -> Option<Pose> {
    let v: Vec<f64> = fields
        .iter()
        .enumerate()
        .map(|(k, f)| parse_number(f).map(|v| format::from_display(k, v)))
        .collect::<Option<_>>()?;
    Some(Pose::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]))
}

#[derive(Debug, Default)]
pub struct RoughPanel {
    pub path: String,
    /// x, y, z (mm), roll, pitch, yaw (°) as typed.
    pub fields: [String; 6],
    /// A field was typed in since the pose was last applied.
    edited: bool,
    /// The model's pose and source the fields last showed.
    shown: Option<Isometry3<f64>>,
    shown_source: Option<RoughSource>,
}

impl RoughPanel {
    /// Shows the model's rough pose (and its file) when it changed.
    pub fn sync(&mut self, state: &AppState) {
        if state.rough != self.shown {
            self.shown = state.rough;
            if let Some(r) = state.rough {
                let v = format::pose_display(&Pose::from_isometry(&r));
                for (field, v) in self.fields.iter_mut().zip(v) {
                    *field = format!("{}", (v * 1e4).round() / 1e4);
                }
                self.edited = false;
            }
        }
        if state.rough_source != self.shown_source {
            self.shown_source = state.rough_source.clone();
            if let Some(p) = state.rough_file() {
                self.path = p.display().to_string();
            }
        }
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        ui.heading("Rough pose");
        ui.weak("positioning_from_acquisition, measured by hand");
        let r = path_field(ui, "Rough pose file", &mut self.path, "rough.json");
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        ui.horizontal_wrapped(|ui| {
            let path = self.path.trim().to_string();
            if (ui
                .add_enabled(!path.is_empty(), egui::Button::new("Read file"))
                .clicked()
                || enter)
                && !path.is_empty()
            {
                out.push(ModelCommand::LoadRoughFile(path.into()));
            }
            if ui.button("Browse…").clicked() {
                out.push(UiCommand::Dialog(DialogPurpose::RoughFile));
            }
        });
        let mut commit = false;
        let all_empty = self.fields.iter().all(|f| f.trim().is_empty());
        egui::Grid::new("rough_grid")
            .num_columns(6)
            .spacing([4.0, 4.0])
            .show(ui, |ui| {
                for row in 0..2 {
                    for col in 0..3 {
                        let k = row * 3 + col;
                        let r = number_field(
                            ui,
                            &format::axis_label(k),
                            &mut self.fields[k],
                            52.0,
                            all_empty,
                        );
                        if r.changed() {
                            self.edited = true;
                        }
                        commit |= r.lost_focus();
                    }
                    ui.end_row();
                }
            });
        let typed = typed_pose(&self.fields);
        let mut force = false;
        ui.horizontal_wrapped(|ui| {
            if ui
                .add_enabled(typed.is_some(), egui::Button::new("Use typed pose"))
                .clicked()
            {
                force = true;
            }
            source_ui(ui, cx.state);
        });
        if typed.is_none() && self.fields.iter().any(|f| !f.is_empty()) {
            ui.label(
                RichText::new("fields in red are not numbers").color(ui.visuals().error_fg_color),
            );
        }
        if let Some(pose) = typed {
            if force || (commit && self.edited) {
                self.edited = false;
                out.push(ModelCommand::SetRough(pose));
            }
        }
    }
}

/// Where the rough pose came from, in words.
fn source_ui(ui: &mut egui::Ui, state: &AppState) {
    match (&state.rough, &state.rough_source) {
        (None, _) if state.rough_pending => {
            ui.weak("reading…");
        }
        (None, _) => {
            ui.label(RichText::new("no rough pose yet").color(ui.visuals().warn_fg_color));
        }
        (Some(_), Some(RoughSource::File { path, found })) => {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let text = match found {
                Some(place) => format!("from {name} (found {place})"),
                None => format!("from {name}"),
            };
            ui.weak(text).on_hover_text(path.display().to_string());
        }
        (Some(_), Some(RoughSource::Session)) => {
            ui.weak("from the session");
        }
        (Some(_), _) => {
            ui.weak("typed");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_fields_are_converted_to_si() {
        let fields = ["-330", "0", "950", "0", "30", "0"].map(String::from);
        let pose = typed_pose(&fields).unwrap();
        assert!((pose.xyz_m[0] + 0.33).abs() < 1e-12);
        assert!((pose.rpy_rad[1] - 30f64.to_radians()).abs() < 1e-12);
        let mut bad = fields.clone();
        bad[4] = "30°".into();
        assert_eq!(typed_pose(&bad), None);
    }
}
