//! The rough pose: from a file or typed (x, y, z in mm; roll, pitch, yaw
//! in degrees), each field checked as it is typed.

use egui::RichText;

use super::app::UiState;
use super::captures_panel::path_field_ui;
use super::command::{Command, DialogPurpose};
use super::state::AppState;
use crate::geometry::Pose;

pub const ROUGH_LABELS: [(&str, &str); 6] = [
    ("x", "mm"),
    ("y", "mm"),
    ("z", "mm"),
    ("roll", "°"),
    ("pitch", "°"),
    ("yaw", "°"),
];

/// A typed number, if it is one (finite).
pub fn parse_number(text: &str) -> Option<f64> {
    text.trim()
        .replace(',', ".")
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
}

/// The pose the six fields describe, if all are numbers.
pub fn typed_pose(fields: &[String; 6]) -> Option<Pose> {
    let v: Vec<f64> = fields
        .iter()
        .map(|f| parse_number(f))
        .collect::<Option<_>>()?;
    Some(Pose::new(
        [v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3],
        [v[3].to_radians(), v[4].to_radians(), v[5].to_radians()],
    ))
}

/// A text field that turns red while its text is not a number (with
/// `optional`, an empty field is not marked).
pub fn number_field_ui(
    ui: &mut egui::Ui,
    label: &str,
    text: &mut String,
    width: f32,
    optional: bool,
) -> egui::Response {
    let valid = parse_number(text).is_some() || (optional && text.trim().is_empty());
    let l = ui.label(label);
    let mut edit = egui::TextEdit::singleline(text).desired_width(width);
    if !valid {
        edit = edit.text_color(ui.visuals().error_fg_color);
    }
    let r = ui.add(edit).labelled_by(l.id);
    if !valid {
        ui.painter().rect_stroke(
            r.rect,
            2.0,
            egui::Stroke::new(1.5, ui.visuals().error_fg_color),
            egui::StrokeKind::Outside,
        );
        r.on_hover_text("not a number")
    } else {
        r
    }
}

pub fn rough_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    ui_state: &mut UiState,
    commands: &mut Vec<Command>,
) {
    ui.heading("Rough pose");
    ui.weak("positioning_from_acquisition, measured by hand");
    let r = path_field_ui(
        ui,
        "Rough pose file",
        &mut ui_state.rough_path,
        "rough.json",
    );
    let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    ui.horizontal(|ui| {
        let path = ui_state.rough_path.trim().to_string();
        if (ui
            .add_enabled(!path.is_empty(), egui::Button::new("Read file"))
            .clicked()
            || enter)
            && !path.is_empty()
        {
            commands.push(Command::LoadRoughFile(path.into()));
        }
        if ui.button("Browse…").clicked() {
            commands.push(Command::Dialog(DialogPurpose::RoughFile));
        }
    });
    let mut commit = false;
    let mut force = false;
    let all_empty = ui_state.rough_fields.iter().all(|f| f.trim().is_empty());
    egui::Grid::new("rough_grid")
        .num_columns(6)
        .spacing([4.0, 4.0])
        .show(ui, |ui| {
            for row in 0..2 {
                for col in 0..3 {
                    let i = row * 3 + col;
                    let (name, unit) = ROUGH_LABELS[i];
                    let r = number_field_ui(
                        ui,
                        &format!("{name} ({unit})"),
                        &mut ui_state.rough_fields[i],
                        56.0,
                        all_empty,
                    );
                    if r.changed() {
                        ui_state.rough_edited = true;
                    }
                    commit |= r.lost_focus();
                }
                ui.end_row();
            }
        });
    let typed = typed_pose(&ui_state.rough_fields);
    ui.horizontal(|ui| {
        if ui
            .add_enabled(typed.is_some(), egui::Button::new("Use typed pose"))
            .clicked()
        {
            force = true;
        }
        match (&state.rough, &state.rough_file) {
            (None, _) => {
                ui.label(RichText::new("no rough pose yet").color(ui.visuals().warn_fg_color))
            }
            (Some(_), Some(f)) => ui.weak(format!(
                "from {}",
                f.file_name()
                    .map(|n| n.to_string_lossy())
                    .unwrap_or_default()
            )),
            (Some(_), None) => ui.weak("typed"),
        };
    });
    if typed.is_none() && ui_state.rough_fields.iter().any(|f| !f.is_empty()) {
        ui.label(RichText::new("fields in red are not numbers").color(ui.visuals().error_fg_color));
    }
    if let Some(pose) = typed {
        if force || (commit && ui_state.rough_edited) {
            ui_state.rough_edited = false;
            commands.push(Command::SetRough(pose));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_fields_are_checked_and_converted() {
        assert_eq!(parse_number(" -330.5 "), Some(-330.5));
        assert_eq!(parse_number("1,5"), Some(1.5));
        assert_eq!(parse_number("abc"), None);
        assert_eq!(parse_number("inf"), None);
        assert_eq!(parse_number(""), None);
        let fields = ["-330", "0", "950", "0", "30", "0"].map(String::from);
        let pose = typed_pose(&fields).unwrap();
        assert!((pose.xyz_m[0] + 0.33).abs() < 1e-12);
        assert!((pose.rpy_rad[1] - 30f64.to_radians()).abs() < 1e-12);
        let mut bad = fields.clone();
        bad[4] = "30°".into();
        assert_eq!(typed_pose(&bad), None);
    }
}
