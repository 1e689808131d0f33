//! How the result was reached: each axis's statistical and total 1-sigma,
//! the measured noise, the strongest correlation, the residual scale, each
//! placement's residuals with its "use in solve" toggle, the uncertainty
//! budget, and the core's notes.

use egui::RichText;

use super::context::ViewContext;
use crate::gui::command::{CommandSink, ModelCommand};
use crate::gui::format;
use crate::gui::jobs::JointResult;
use crate::gui::model::{AppState, CaptureStatus};
use crate::gui::widgets::{wide, TOTAL_SIGMA_LABEL};
use crate::refine::{direction_words, RefineMode, AXES};

/// The heading of the budget table.
pub const BUDGET_HEADING: &str = "Uncertainty budget";

pub struct JointPanel;

impl JointPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        let state = cx.state;
        if state.captures.is_empty() {
            return;
        }
        ui.heading("How the result was reached");
        let joint = state.current_joint();
        if let Some(j) = joint {
            sigma_ui(ui, j);
        }
        placements_ui(ui, state, joint.map(|j| j.as_ref()), out);
        if let Some(j) = joint {
            budget_ui(ui, j);
            notes_ui(ui, j);
        }
    }
}

fn sigma_ui(ui: &mut egui::Ui, j: &JointResult) {
    let r = &j.refinement;
    let total = j.result.sigma_total.map(|t| t.to_array());
    egui::Grid::new("joint_sigma")
        .num_columns(3)
        .striped(true)
        .spacing([12.0, 2.0])
        .show(ui, |ui| {
            ui.label("");
            ui.strong("statistical 1σ")
                .on_hover_text("type A: what the range noise of these captures gives");
            ui.strong(TOTAL_SIGMA_LABEL);
            ui.end_row();
            for k in 0..6 {
                ui.label(format::axis_label(k));
                ui.monospace(format::sigma(k, r.sigma[k]));
                ui.monospace(format::sigma(k, total.and_then(|t| t[k])));
                ui.end_row();
            }
        });
    if let Some(n) = &j.result.measured_noise_m {
        let mm = |v: Option<f64>| v.map_or("–".to_string(), |v| format::mm(v, 1));
        ui.label(format!(
            "measured noise at 1 m / 3 m: positioning {} / {}, acquisition {} / {}",
            mm(n.positioning.at_1m),
            mm(n.positioning.at_3m),
            mm(n.acquisition.at_1m),
            mm(n.acquisition.at_3m)
        ));
    }
    if let Some((a, b, rho)) = r.strongest_correlation {
        ui.label(format!(
            "strongest correlation: {} with {}, ρ = {rho:+.2}",
            AXES[a], AXES[b]
        ));
    }
    ui.label(format!(
        "residual scale {:.2} (1 when the noise model fits), {} iteration(s){}",
        r.residual_scale,
        r.report.iterations,
        if r.report.converged {
            ""
        } else {
            ", not converged"
        }
    ));
}

/// Each source's 1-sigma contribution per axis (mm, degrees).
fn budget_ui(ui: &mut egui::Ui, j: &JointResult) {
    let Some(b) = &j.result.uncertainty_budget else {
        return;
    };
    egui::CollapsingHeader::new(BUDGET_HEADING)
        .default_open(true)
        .show(ui, |ui| {
            wide(ui, "joint_budget_scroll", |ui| budget_grid(ui, b));
        });
}

fn budget_grid(ui: &mut egui::Ui, b: &crate::io::result_budget::BudgetRecord) {
    egui::Grid::new("joint_budget")
        .num_columns(8)
        .striped(true)
        .spacing([10.0, 2.0])
        .show(ui, |ui| {
            ui.strong("source");
            ui.strong("prior");
            for k in 0..6 {
                ui.strong(format::axis_label(k));
            }
            ui.end_row();
            let row = |ui: &mut egui::Ui, v: [f64; 6]| {
                for (k, value) in v.iter().enumerate() {
                    ui.monospace(format::value(k, *value));
                }
            };
            for line in &b.sources {
                ui.label(format!("{} ({})", line.source, line.gum_type));
                ui.monospace(match line.prior_sigma {
                    None => "–".to_string(),
                    Some(p) if line.source.contains("angle") || line.source.contains("level") => {
                        format::deg(p, 2)
                    }
                    Some(p) => format::mm(p, 1),
                });
                row(ui, line.contribution.to_array());
                ui.end_row();
            }
            ui.strong("total");
            ui.label("");
            row(ui, b.total.to_array());
            ui.end_row();
        });
}

/// One row per capture that can take part: its toggle, and its residuals when used.
fn placements_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    joint: Option<&JointResult>,
    out: &mut CommandSink,
) {
    let rows: Vec<_> = state
        .captures
        .iter()
        .enumerate()
        .filter(|(_, c)| state.status(c) != CaptureStatus::Loading)
        .collect();
    if rows.is_empty() {
        return;
    }
    ui.label("per placement: residual RMS of the P / A beams and f_cop against the refined faces");
    wide(ui, "joint_placements_scroll", |ui| {
        egui::Grid::new("joint_placements")
            .num_columns(5)
            .striped(true)
            .spacing([10.0, 3.0])
            .show(ui, |ui| {
                for (i, c) in rows {
                    let mut used = c.use_in_solve;
                    if ui
                        .checkbox(&mut used, format!("use {}", c.name))
                        .on_hover_text(format!(
                            "placement {} in the joint solve and the export",
                            i + 1
                        ))
                        .changed()
                    {
                        out.push(ModelCommand::SetUseInSolve(c.id, used));
                    }
                    let diagnostics = joint.and_then(|j| {
                        let k = state.joint_index(c.id)?;
                        j.refinement.placements.get(k)
                    });
                    if !c.use_in_solve {
                        ui.label(RichText::new("excluded").color(ui.visuals().warn_fg_color));
                    } else if let Some(d) = diagnostics {
                        ui.monospace(format::mm(d.residual_rms_m[0], 2));
                        ui.monospace(format::mm(d.residual_rms_m[1], 2));
                        ui.monospace(format!("f_cop {}", format::mm(d.f_cop_m[3], 2)));
                        if d.outlier {
                            ui.label(
                                RichText::new("OUTLIER")
                                    .strong()
                                    .color(ui.visuals().error_fg_color),
                            );
                        }
                    } else if state.settings.mode == RefineMode::Level || joint.is_some() {
                        ui.label(RichText::new("left out").color(ui.visuals().warn_fg_color));
                    }
                    ui.end_row();
                }
            });
    });
}

fn notes_ui(ui: &mut egui::Ui, j: &JointResult) {
    let o = &j.refinement.observability;
    ui.label(format!(
        "observability: condition number {:.1e}, weakest direction {}{}",
        o.condition_number,
        direction_words(&o.weakest_direction),
        if o.rank_deficient {
            " (not determined)"
        } else {
            ""
        }
    ));
    for note in &j.refinement.notes {
        ui.label(RichText::new(format!("note: {note}")).color(ui.visuals().warn_fg_color));
    }
}
