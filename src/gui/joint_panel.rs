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
                        if state.settings.mode == RefineMode::Level {
                            ui.weak("(export and copy use the closed form)");
                        }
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
        notes_ui(ui, j);
    }
}

fn pose_sigma_ui(ui: &mut egui::Ui, state: &AppState, j: &JointResult) {
    let r = &j.refinement;
    let refined = display_values(&Pose::from_isometry(&r.positioning_from_acquisition));
    let rough = state
        .rough
        .map(|p| display_values(&Pose::from_isometry(&p)));
    let names = super::result_panel::POSE_ROWS;
    egui::Grid::new("joint_pose")
        .num_columns(4)
        .striped(true)
        .spacing([14.0, 3.0])
        .show(ui, |ui| {
            ui.label("");
            ui.strong("refined");
            ui.strong("1-sigma");
            ui.strong("change");
            ui.end_row();
            for k in 0..6 {
                let decimals = if k < 3 { 1 } else { 3 };
                ui.label(names[k]);
                ui.monospace(RichText::new(format!("{:>9.decimals$}", refined[k])).strong());
                match r.sigma[k] {
                    // mm for x, y, z; mrad for the angles.
                    Some(s) if k < 3 => ui.monospace(format!("±{:.2} mm", s * 1e3)),
                    Some(s) => ui.monospace(format!("±{:.2} mrad", s * 1e3)),
                    None => ui.monospace("held"),
                };
                match rough {
                    Some(rough) => ui.monospace(format!("{:>+8.decimals$}", refined[k] - rough[k])),
                    None => ui.label(""),
                };
                ui.end_row();
            }
        });
    if r.mode == RefineMode::Full6Dof {
        ui.label("z estimated from tilted placements");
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
