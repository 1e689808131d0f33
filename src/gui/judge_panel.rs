//! Judging a result: f_cop per face before and after (numbers and bars),
//! per-face residual histograms, and the acquisition points in the
//! positioning frame (top, side, front) against the ideal faces, under the
//! rough pose and the calibrated one (paper Fig. 5).

use egui::{Color32, RichText};
use egui_plot::{Bar, BarChart, Legend, Plot, Points};

use super::app::{JudgeMode, UiState};
use super::plot::{decimate, face_color, fmt, outline};
use super::state::AppState;
use super::worker::{Projection, Solved};
use crate::solve::{histogram, residual_range_m};

const FACES: [&str; 3] = ["A", "B", "C"];
const BEFORE: Color32 = Color32::from_rgb(200, 80, 80);
const AFTER: Color32 = Color32::from_rgb(60, 170, 80);

pub fn judge_ui(ui: &mut egui::Ui, state: &AppState, ui_state: &mut UiState) {
    let Some(c) = state.shown() else {
        ui.weak("no capture shown");
        return;
    };
    let Some(s) = c.solution() else {
        ui.weak("Solve the capture to compare before and after.");
        return;
    };
    egui::ScrollArea::vertical()
        .id_salt("judge")
        .show(ui, |ui| {
            ui.columns(2, |cols| {
                cols[0].strong("Coplanarity f_cop (mean distance to the ideal faces)");
                fcop_table_ui(&mut cols[0], s);
                fcop_bars_ui(&mut cols[1], s);
            });
            ui.strong("Signed residuals per face (mm): rough pose vs calibrated");
            histograms_ui(ui, s);
            ui.horizontal(|ui| {
                ui.strong("Acquisition points in the positioning frame:");
                ui.selectable_value(&mut ui_state.judge_mode, JudgeMode::Rough, "rough pose");
                ui.selectable_value(
                    &mut ui_state.judge_mode,
                    JudgeMode::Calibrated,
                    "calibrated",
                );
                ui.selectable_value(&mut ui_state.judge_mode, JudgeMode::SideBySide, "both");
            });
            match ui_state.judge_mode {
                JudgeMode::Rough => projections_ui(ui, "rough pose", &s.before),
                JudgeMode::Calibrated => projections_ui(ui, "calibrated", &s.after),
                JudgeMode::SideBySide => {
                    projections_ui(ui, "rough pose", &s.before);
                    projections_ui(ui, "calibrated", &s.after);
                }
            }
        });
}

fn fcop_table_ui(ui: &mut egui::Ui, s: &Solved) {
    let (b, a) = (&s.solution.f_cop_before, &s.solution.f_cop_after);
    egui::Grid::new("fcop")
        .num_columns(3)
        .striped(true)
        .spacing([16.0, 3.0])
        .show(ui, |ui| {
            ui.label("face");
            ui.strong("before");
            ui.strong("after");
            ui.end_row();
            for (name, before, after) in [
                ("A", b.a, a.a),
                ("B", b.b, a.b),
                ("C", b.c, a.c),
                ("all", b.all, a.all),
            ] {
                ui.label(name);
                ui.monospace(fmt(before * 1e3, 2, "mm"));
                ui.monospace(RichText::new(fmt(after * 1e3, 2, "mm")).strong());
                ui.end_row();
            }
        });
}

fn fcop_bars_ui(ui: &mut egui::Ui, s: &Solved) {
    let (b, a) = (&s.solution.f_cop_before, &s.solution.f_cop_after);
    let values = [(b.a, a.a), (b.b, a.b), (b.c, a.c), (b.all, a.all)];
    let bars = |after: bool| -> Vec<Bar> {
        values
            .iter()
            .enumerate()
            .map(|(i, (bv, av))| {
                let v = if after { *av } else { *bv };
                let x = i as f64 + if after { 0.18 } else { -0.18 };
                Bar::new(x, if v.is_finite() { v * 1e3 } else { 0.0 }).width(0.34)
            })
            .collect()
    };
    let names = ["A", "B", "C", "all"];
    Plot::new("fcop_bars")
        .height(130.0)
        .legend(Legend::default())
        .y_axis_label("f_cop (mm)")
        .x_axis_formatter(move |m, _| {
            let i = m.value.round();
            if (m.value - i).abs() < 1e-6 && (0.0..4.0).contains(&i) {
                names[i as usize].to_string()
            } else {
                String::new()
            }
        })
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_y(0.0)
        .show(ui, |plot_ui| {
            plot_ui.bar_chart(BarChart::new("before (rough)", bars(false)).color(BEFORE));
            plot_ui.bar_chart(BarChart::new("after (calibrated)", bars(true)).color(AFTER));
        });
}

fn histograms_ui(ui: &mut egui::Ui, s: &Solved) {
    let (before, after) = (s.before.residuals.faces(), s.after.residuals.faces());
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
            Plot::new(("residual_hist", face))
                .height(120.0)
                .legend(Legend::default())
                .x_axis_label("distance (mm)")
                .y_axis_label("points")
                .include_y(0.0)
                .allow_scroll(false)
                .show(col, |plot_ui| {
                    plot_ui.bar_chart(chart(before[face], "rough", BEFORE.gamma_multiply(0.8)));
                    plot_ui.bar_chart(chart(after[face], "calibrated", AFTER.gamma_multiply(0.8)));
                });
        }
    });
}

/// Top (x–y), side (x–z) and front (y–z) projections of one pose's view.
fn projections_ui(ui: &mut egui::Ui, title: &str, p: &Projection) {
    ui.label(RichText::new(title).strong());
    let views: [(&str, usize, usize, &str, &str); 3] = [
        ("top", 0, 1, "x (m)", "y (m)"),
        ("side", 0, 2, "x (m)", "z (m)"),
        ("front", 1, 2, "y (m)", "z (m)"),
    ];
    let height = 200.0;
    ui.columns(3, |cols| {
        for ((name, i, j, xl, yl), col) in views.into_iter().zip(cols.iter_mut()) {
            col.weak(format!("{name} view"));
            Plot::new(("projection", title, name))
                .height(height)
                .data_aspect(1.0)
                .x_axis_label(xl)
                .y_axis_label(yl)
                .show(col, |plot_ui| {
                    for (face, name) in FACES.iter().enumerate() {
                        let corners = p.ideal.outline(face, p.sizes[face]);
                        let poly: Vec<[f64; 2]> = corners.iter().map(|q| [q[i], q[j]]).collect();
                        let color = face_color(face);
                        plot_ui.polygon(
                            outline(format!("ideal face {name}"), poly, color).allow_hover(false),
                        );
                        let pts: Vec<[f64; 2]> =
                            p.points[face].iter().map(|q| [q[i], q[j]]).collect();
                        plot_ui.points(
                            Points::new(format!("L_{name} points"), decimate(&pts, 3000))
                                .radius(1.8)
                                .color(color),
                        );
                    }
                });
        }
    });
}
