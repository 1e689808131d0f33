//! Judging the result on the shown placement: f_cop per face under the
//! rough pose and under the result (numbers and bars), per-face residual
//! histograms, and the acquisition points in the positioning frame (top,
//! side, front) against the faces the joint solve found (paper Fig. 5).
//! "After" is always the pose the export writes.

use egui::{Color32, RichText};
use egui_plot::{Bar, BarChart, Plot, Points};

use super::context::ViewContext;
use crate::gui::format;
use crate::gui::jobs::{JudgeView, Projection};
use crate::gui::plot::{decimate, face_color, outline};
use crate::solve::{histogram, residual_range_m};

const FACES: [&str; 3] = ["A", "B", "C"];
const BEFORE: Color32 = Color32::from_rgb(200, 80, 80);
const AFTER: Color32 = Color32::from_rgb(60, 170, 80);
/// The name of the "after" pose in every judging view.
pub const AFTER_NAME: &str = "result";

/// Before/after choice of the point views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JudgeMode {
    Rough,
    Calibrated,
    SideBySide,
}

#[derive(Debug)]
pub struct JudgePanel {
    pub mode: JudgeMode,
    reset: bool,
}

impl Default for JudgePanel {
    fn default() -> Self {
        JudgePanel {
            mode: JudgeMode::SideBySide,
            reset: false,
        }
    }
}

impl JudgePanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext) {
        let state = cx.state;
        let Some(c) = state.shown() else {
            ui.weak("no capture shown");
            return;
        };
        let Some(j) = state.current_joint() else {
            ui.weak("No result yet: before/after compares the rough pose with the result once the joint solve has one.");
            return;
        };
        let Some(view) = state.joint_index(c.id).and_then(|k| j.views.get(k)) else {
            ui.weak(format!(
                "{} is not in the result (left out or not solved): choose a used capture to judge it.",
                c.name
            ));
            return;
        };
        let reset = std::mem::take(&mut self.reset);
        egui::ScrollArea::vertical()
            .id_salt("judge")
            .show(ui, |ui| {
                ui.horizontal_wrapped(|ui| {
                    ui.strong(format!("{}: rough pose", c.name));
                    ui.label(RichText::new("rough (red)").color(BEFORE));
                    ui.strong("against the result");
                    ui.label(RichText::new("result (green)").color(AFTER));
                    if ui
                        .button("Reset views")
                        .on_hover_text("drag: pan, Ctrl+wheel: zoom, double-click: reset")
                        .clicked()
                    {
                        self.reset = true;
                    }
                });
                ui.weak("distances to the faces the joint solve found for this placement");
                ui.columns(2, |cols| {
                    cols[0].strong("Coplanarity f_cop (mean distance to the faces)");
                    fcop_table(&mut cols[0], view);
                    fcop_bars(&mut cols[1], view, reset);
                });
                ui.strong("Signed residuals per face (mm)");
                histograms(ui, view, reset);
                ui.horizontal_wrapped(|ui| {
                    ui.strong("Acquisition points in the positioning frame:");
                    ui.selectable_value(&mut self.mode, JudgeMode::Rough, "rough pose");
                    ui.selectable_value(&mut self.mode, JudgeMode::Calibrated, AFTER_NAME);
                    ui.selectable_value(&mut self.mode, JudgeMode::SideBySide, "both");
                });
                match self.mode {
                    JudgeMode::Rough => projections(ui, "rough pose", &view.before, reset),
                    JudgeMode::Calibrated => projections(ui, AFTER_NAME, &view.after, reset),
                    JudgeMode::SideBySide => {
                        projections(ui, "rough pose", &view.before, reset);
                        projections(ui, AFTER_NAME, &view.after, reset);
                    }
                }
            });
    }
}

fn fcop_table(ui: &mut egui::Ui, v: &JudgeView) {
    let (b, a) = (v.before.f_cop_m(), v.after.f_cop_m());
    egui::Grid::new("fcop")
        .num_columns(3)
        .striped(true)
        .spacing([16.0, 3.0])
        .show(ui, |ui| {
            ui.label("face");
            ui.strong("rough");
            ui.strong(AFTER_NAME);
            ui.end_row();
            for (i, name) in ["A", "B", "C", "all"].iter().enumerate() {
                ui.label(*name);
                ui.monospace(format::mm(b[i], 2));
                ui.monospace(RichText::new(format::mm(a[i], 2)).strong());
                ui.end_row();
            }
        });
}

fn fcop_bars(ui: &mut egui::Ui, v: &JudgeView, reset: bool) {
    let (b, a) = (v.before.f_cop_m(), v.after.f_cop_m());
    let bars = |after: bool| -> Vec<Bar> {
        (0..4)
            .map(|i| {
                let value = if after { a[i] } else { b[i] };
                let x = i as f64 + if after { 0.18 } else { -0.18 };
                Bar::new(x, if value.is_finite() { value * 1e3 } else { 0.0 }).width(0.34)
            })
            .collect()
    };
    let names = ["A", "B", "C", "all"];
    let mut plot = Plot::new("fcop_bars")
        .height(140.0)
        .y_axis_label("f_cop (mm)")
        .custom_x_axes(vec![egui_plot::AxisHints::new_x()
            .label_spacing(14.0..=18.0)
            .formatter(move |m, _| {
                let i = m.value.round();
                if (m.value - i).abs() < 1e-6 && (0.0..4.0).contains(&i) {
                    names[i as usize].to_string()
                } else {
                    String::new()
                }
            })])
        .x_grid_spacer(egui_plot::uniform_grid_spacer(|_| [0.5, 1.0, 1.0]))
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_y(0.0);
    if reset {
        plot = plot.reset();
    }
    plot.show(ui, |plot_ui| {
        plot_ui.bar_chart(BarChart::new("rough", bars(false)).color(BEFORE));
        plot_ui.bar_chart(BarChart::new(AFTER_NAME, bars(true)).color(AFTER));
    });
}

fn histograms(ui: &mut egui::Ui, v: &JudgeView, reset: bool) {
    let (before, after) = (v.before.residuals.faces(), v.after.residuals.faces());
    let range = residual_range_m(&[
        before[0], before[1], before[2], after[0], after[1], after[2],
    ]);
    let bins = 40;
    ui.columns(3, |cols| {
        for (face, col) in cols.iter_mut().enumerate() {
            let chart = |values: &[f64], name: &str, color: Color32| {
                let h = histogram(values, -range, range, bins);
                let bars: Vec<Bar> = (0..h.counts.len())
                    .map(|i| {
                        Bar::new(h.center(i) * 1e3, h.counts[i] as f64).width(h.bin_width * 1e3)
                    })
                    .collect();
                BarChart::new(name, bars).color(color)
            };
            col.label(
                RichText::new(format!("face {}", FACES[face]))
                    .color(face_color(face))
                    .strong(),
            );
            let mut plot = Plot::new(("residual_hist", face))
                .height(150.0)
                .custom_x_axes(vec![egui_plot::AxisHints::new_x()
                    .label("distance (mm)")
                    .label_spacing(22.0..=28.0)])
                .y_axis_label("points")
                .include_y(0.0)
                .include_x(-range * 1e3)
                .include_x(range * 1e3)
                .x_grid_spacer(egui_plot::uniform_grid_spacer(labelled_steps))
                .allow_scroll(false);
            if reset {
                plot = plot.reset();
            }
            plot.show(col, |plot_ui| {
                plot_ui.bar_chart(chart(before[face], "rough", BEFORE.gamma_multiply(0.8)));
                plot_ui.bar_chart(chart(after[face], AFTER_NAME, AFTER.gamma_multiply(0.8)));
            });
        }
    });
}

/// Grid steps with about three labelled marks over the visible span
/// (1, 2 or 5 times a power of ten), so a narrow histogram labels more than 0.
fn labelled_steps(input: egui_plot::GridInput) -> [f64; 3] {
    let span = (input.bounds.1 - input.bounds.0).abs().max(1e-9);
    let rough = span / 3.0;
    let power = 10f64.powf(rough.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|s| *s >= rough)
        .unwrap_or(10.0 * power);
    [step / 10.0, step / 2.0, step]
}

/// Top (x–y), side (x–z) and front (y–z) projections of one pose's view.
fn projections(ui: &mut egui::Ui, title: &str, p: &Projection, reset: bool) {
    ui.label(RichText::new(title).strong());
    let views: [(&str, usize, usize, &str, &str); 3] = [
        ("top", 0, 1, "x (m)", "y (m)"),
        ("side", 0, 2, "x (m)", "z (m)"),
        ("front", 1, 2, "y (m)", "z (m)"),
    ];
    ui.columns(3, |cols| {
        for ((name, i, j, xl, yl), col) in views.into_iter().zip(cols.iter_mut()) {
            col.weak(format!("{name} view"));
            let width = col.available_width();
            let mut plot = Plot::new(("projection", title, name))
                .width(width)
                .height(width.clamp(140.0, 260.0))
                .data_aspect(1.0)
                .x_axis_label(xl)
                .y_axis_label(yl)
                .allow_scroll(false)
                .allow_double_click_reset(true);
            if reset {
                plot = plot.reset();
            }
            plot.show(col, |plot_ui| {
                for (face, fname) in FACES.iter().enumerate() {
                    let corners = p.ideal.outline(face, p.sizes[face]);
                    let poly: Vec<[f64; 2]> = corners.iter().map(|q| [q[i], q[j]]).collect();
                    let color = face_color(face);
                    plot_ui
                        .polygon(outline(format!("face {fname}"), poly, color).allow_hover(false));
                    let pts: Vec<[f64; 2]> = p.points[face].iter().map(|q| [q[i], q[j]]).collect();
                    plot_ui.points(
                        Points::new(format!("L_{fname} points"), decimate(&pts, 3000))
                            .radius(1.8)
                            .color(color),
                    );
                }
            });
        }
    });
}
