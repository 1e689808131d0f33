//! The joint refinement's result: the refined pose with its 1-sigma per
//! axis, the strongest correlation, the residual scale, each placement's
//! residuals with a "use in solve" toggle, and the core's notes.

use egui::RichText;

use super::command::Command;
use super::result_panel::display_values;
use super::state::{AppState, JointResult};
use crate::geometry::Pose;
use crate::refine::{direction_words, RefineMode, AXES};

/// The mode choice's labels.
pub const LEVEL_LABEL: &str = "level (paper)";
pub const SIXDOF_LABEL: &str = "6-DoF (tilted target)";
/// The range-offset checkbox's label.
pub const ESTIMATE_OFFSETS_LABEL: &str = "estimate range offsets";

/// Whether the section has anything to show.
pub fn has_joint(state: &AppState) -> bool {
    state.joint.is_some()
        || state.settings.mode == RefineMode::Full6Dof
        || state.captures.iter().any(|c| c.loaded.is_some())
}

pub fn joint_ui(ui: &mut egui::Ui, state: &AppState, commands: &mut Vec<Command>) {
    ui.heading("Joint refinement");
    ui.horizontal(|ui| {
        ui.label("mode:");
        let mode = state.settings.mode;
        for (m, label, hover) in [
            (
                RefineMode::Level,
                LEVEL_LABEL,
                "level positioning lidar, horizontal face C: z held, closed form first",
            ),
            (
                RefineMode::Full6Dof,
                SIXDOF_LABEL,
                "tilted target placements: all six axes from the rough pose, no closed form",
            ),
        ] {
            if ui.radio(mode == m, label).on_hover_text(hover).clicked() && mode != m {
                commands.push(Command::SetRefineMode(m));
            }
        }
    });
    let mut estimate = state.settings.estimate_range_offsets;
    if ui
        .checkbox(&mut estimate, ESTIMATE_OFFSETS_LABEL)
        .on_hover_text("a constant range offset per lidar as unknowns: well observed with tilted placements (6-DoF), weakly with level ones; otherwise the datasheet's ±30 mm enters the budget")
        .changed()
    {
        commands.push(Command::SetEstimateRangeOffsets(estimate));
    }
    let current = state.current_joint();
    ui.horizontal_wrapped(|ui| {
        if state.refining {
            ui.spinner();
            ui.label("refining…");
        } else if current.is_none() {
            match &state.joint {
                Some(j) => {
                    if let Err(e) = &j.result {
                        ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
                        ui.weak("(nothing is exported)");
                    }
                }
                None if state.settings.mode == RefineMode::Full6Dof => {
                    ui.weak("use at least one loaded and assigned capture");
                }
                None => {
                    ui.weak("use at least one solved capture");
                }
            }
        }
    });
    if let Some(j) = current {
        pose_sigma_ui(ui, state, j);
    }
    placements_ui(ui, state, current.map(|j| j.as_ref()), commands);
    if let Some(j) = current {
        budget_ui(ui, j);
        notes_ui(ui, j);
    }
}

/// A sigma in the unit of its axis's value: mm, or degrees.
fn sigma_text(k: usize, s: Option<f64>) -> String {
    match s {
        Some(s) if k < 3 => format!("±{:.2} mm", s * 1e3),
        Some(s) => format!("±{:.3}°", s.to_degrees()),
        None => "held".into(),
    }
}

fn pose_sigma_ui(ui: &mut egui::Ui, state: &AppState, j: &JointResult) {
    let r = &j.refinement;
    let refined = display_values(&Pose::from_isometry(&r.positioning_from_acquisition));
    let rough = state
        .rough
        .map(|p| display_values(&Pose::from_isometry(&p)));
    let total = j
        .result
        .sigma_total
        .map(|t| [t.x, t.y, t.z, t.roll, t.pitch, t.yaw]);
    // Wide tables scroll sideways instead of widening the panel over the scans.
    egui::ScrollArea::horizontal()
        .id_salt("joint_pose_scroll")
        .show(ui, |ui| pose_grid_ui(ui, r, &refined, rough, total));
    if r.mode == RefineMode::Full6Dof {
        ui.label("z estimated from tilted placements");
    }
    if let Some(frame) = &j.result.parent_frame {
        ui.label(format!("parent frame: {frame}"));
    }
    if let Some(o) = &j.result.range_offset_m {
        ui.label(format!(
            "range offsets (total 1σ): positioning {:+.1} ± {:.1} mm ({}), acquisition {:+.1} ± {:.1} mm ({})",
            o.positioning.value * 1e3,
            o.positioning.sigma_total.max(o.positioning.sigma) * 1e3,
            o.positioning.source,
            o.acquisition.value * 1e3,
            o.acquisition.sigma_total.max(o.acquisition.sigma) * 1e3,
            o.acquisition.source
        ));
    }
    if let Some(n) = &j.result.measured_noise_m {
        let mm = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.1}", v * 1e3));
        ui.label(format!(
            "measured noise (mm at 1 m / 3 m): positioning {} / {}, acquisition {} / {}",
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

type Axes6 = [f64; 6];

fn pose_grid_ui(
    ui: &mut egui::Ui,
    r: &crate::refine::Refinement,
    refined: &Axes6,
    rough: Option<Axes6>,
    total: Option<[Option<f64>; 6]>,
) {
    let names = super::result_panel::POSE_ROWS;
    egui::Grid::new("joint_pose")
        .num_columns(5)
        .striped(true)
        .spacing([14.0, 3.0])
        .show(ui, |ui| {
            ui.label("");
            ui.strong("refined");
            ui.strong("statistical 1σ")
                .on_hover_text("type A: what the range noise of these captures gives");
            ui.strong(TOTAL_SIGMA_LABEL).on_hover_text(
                "statistical plus every systematic source (range offsets, level, target angles, held z), GUM",
            );
            ui.strong("change").on_hover_text("refined minus rough");
            ui.end_row();
            for k in 0..6 {
                let decimals = if k < 3 { 1 } else { 3 };
                let unit = if k < 3 { " mm" } else { "°" };
                ui.label(names[k]);
                ui.monospace(RichText::new(format!("{:>9.decimals$}", refined[k])).strong());
                ui.monospace(sigma_text(k, r.sigma[k]));
                ui.monospace(
                    RichText::new(sigma_text(k, total.and_then(|t| t[k]))).strong(),
                );
                match rough {
                    Some(rough) => {
                        ui.monospace(format!("{:>+8.decimals$}{unit}", refined[k] - rough[k]))
                    }
                    None => ui.label(""),
                };
                ui.end_row();
            }
        });
}

/// The label of the total-uncertainty column.
pub const TOTAL_SIGMA_LABEL: &str = "total 1σ";
/// The heading of the budget table.
pub const BUDGET_HEADING: &str = "Uncertainty budget";

/// Each source's 1-sigma contribution per axis (mm, degrees).
fn budget_ui(ui: &mut egui::Ui, j: &JointResult) {
    let Some(b) = &j.result.uncertainty_budget else {
        return;
    };
    egui::CollapsingHeader::new(BUDGET_HEADING)
        .default_open(true)
        .show(ui, |ui| {
            egui::ScrollArea::horizontal()
                .id_salt("joint_budget_scroll")
                .show(ui, |ui| budget_grid_ui(ui, b));
        });
}

fn budget_grid_ui(ui: &mut egui::Ui, b: &crate::io::result_budget::BudgetRecord) {
    egui::Grid::new("joint_budget")
        .num_columns(8)
        .striped(true)
        .spacing([10.0, 2.0])
        .show(ui, |ui| {
            ui.strong("source");
            ui.strong("prior");
            for h in ["x mm", "y mm", "z mm", "roll °", "pitch °", "yaw °"] {
                ui.strong(h);
            }
            ui.end_row();
            let row = |ui: &mut egui::Ui, v: [f64; 6]| {
                for (k, value) in v.iter().enumerate() {
                    if k < 3 {
                        ui.monospace(format!("{:.2}", value * 1e3));
                    } else {
                        ui.monospace(format!("{:.3}", value.to_degrees()));
                    }
                }
            };
            for line in &b.sources {
                ui.label(format!("{} ({})", line.source, line.gum_type));
                ui.monospace(match line.prior_sigma {
                    None => "-".to_string(),
                    Some(p) if line.source.contains("angle") || line.source.contains("level") => {
                        format!("{:.2}°", p.to_degrees())
                    }
                    Some(p) => format!("{:.1} mm", p * 1e3),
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

/// One row per solved capture: its toggle, and its residuals when used.
fn placements_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    joint: Option<&JointResult>,
    commands: &mut Vec<Command>,
) {
    let solved: Vec<_> = state
        .captures
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.use_in_solve || state.joint_candidate(c))
        .collect();
    if solved.is_empty() {
        return;
    }
    ui.label("per placement: residual RMS of the P / A beams and f_cop (mm)");
    let inputs: Vec<_> = state
        .joint
        .as_ref()
        .map(|j| j.inputs.iter().map(|(id, _)| *id).collect())
        .unwrap_or_default();
    egui::Grid::new("joint_placements")
        .num_columns(5)
        .striped(true)
        .spacing([10.0, 3.0])
        .show(ui, |ui| {
            for (i, c) in solved {
                let mut used = c.use_in_solve;
                if ui
                    .checkbox(&mut used, format!("use {}", c.name))
                    .on_hover_text(format!(
                        "placement {} in the joint solve and the export",
                        i + 1
                    ))
                    .changed()
                {
                    commands.push(Command::SetUseInSolve(c.id, used));
                }
                let diagnostics = joint.and_then(|j| {
                    let k = inputs.iter().position(|id| *id == c.id)?;
                    j.refinement.placements.get(k)
                });
                if !c.use_in_solve {
                    ui.label(RichText::new("excluded").color(ui.visuals().warn_fg_color));
                } else if let Some(d) = diagnostics {
                    ui.monospace(format!("{:.2}", d.residual_rms_m[0] * 1e3));
                    ui.monospace(format!("{:.2}", d.residual_rms_m[1] * 1e3));
                    ui.monospace(format!("f_cop {:.2}", d.f_cop_m[3] * 1e3));
                    if d.outlier {
                        ui.label(
                            RichText::new("OUTLIER")
                                .strong()
                                .color(ui.visuals().error_fg_color),
                        );
                    }
                }
                ui.end_row();
            }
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
