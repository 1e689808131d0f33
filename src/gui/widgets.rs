//! Small widgets every panel uses: labelled path and number fields, a
//! pose table, a matrix grid.

use egui::RichText;

use super::format;

/// The label of the total-uncertainty columns (statistical plus systematic, GUM).
pub const TOTAL_SIGMA_LABEL: &str = "total 1σ";
use crate::geometry::Pose;

/// A typed number, if it is one (finite; a decimal comma is accepted).
pub fn parse_number(text: &str) -> Option<f64> {
    text.trim()
        .replace(',', ".")
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
}

/// A typed path field with its label (for screen readers and tests).
pub fn path_field(ui: &mut egui::Ui, label: &str, text: &mut String, hint: &str) -> egui::Response {
    let l = ui.label(label);
    ui.add(
        egui::TextEdit::singleline(text)
            .hint_text(hint)
            .desired_width(f32::INFINITY),
    )
    .labelled_by(l.id)
}

/// A text field that turns red while its text is not a number (with
/// `optional`, an empty field is not marked).
pub fn number_field(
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

/// Rough, a pose (named `name`) and the change, row by row, units in the labels.
pub fn pose_table(ui: &mut egui::Ui, id: &str, name: &str, rough: &Pose, pose: &Pose) {
    let (r, m) = (format::pose_display(rough), format::pose_display(pose));
    egui::Grid::new(id)
        .num_columns(4)
        .striped(true)
        .spacing([14.0, 3.0])
        .show(ui, |ui| {
            ui.label("");
            ui.strong("rough");
            ui.strong(name);
            ui.strong("change");
            ui.end_row();
            for k in 0..6 {
                let si = |v: f64| format::from_display(k, v);
                ui.label(format::axis_label(k));
                ui.monospace(format::value(k, si(r[k])));
                ui.monospace(RichText::new(format::value(k, si(m[k]))));
                ui.monospace(format::change(k, si(m[k] - r[k])));
                ui.end_row();
            }
        });
}

/// A 4×4 matrix in a monospace grid.
pub fn matrix_grid(ui: &mut egui::Ui, id: &str, m: &nalgebra::Matrix4<f64>) {
    egui::Grid::new(id)
        .num_columns(4)
        .spacing([8.0, 2.0])
        .show(ui, |ui| {
            for r in 0..4 {
                for c in 0..4 {
                    ui.monospace(format!("{:>9.5}", m[(r, c)]));
                }
                ui.end_row();
            }
        });
}

/// Content wider than the panel scrolls sideways instead of widening it.
pub fn wide<R>(ui: &mut egui::Ui, id: &str, add: impl FnOnce(&mut egui::Ui) -> R) -> R {
    egui::ScrollArea::horizontal()
        .id_salt(id)
        .show(ui, add)
        .inner
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_numbers_are_checked() {
        assert_eq!(parse_number(" -330.5 "), Some(-330.5));
        assert_eq!(parse_number("1,5"), Some(1.5));
        assert_eq!(parse_number("abc"), None);
        assert_eq!(parse_number("inf"), None);
        assert_eq!(parse_number(""), None);
    }
}
