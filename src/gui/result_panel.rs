//! Solving and its result: the pose beside the rough pose and the change,
//! both closed-form roots (pick the other), the compensation matrix, the z
//! policy, the core's warnings or its reason for refusing.

use egui::RichText;

use super::app::UiState;
use super::command::Command;
use super::export::combined_pose;
use super::rough_panel::{number_field_ui, parse_number};
use super::state::AppState;
use crate::geometry::Pose;
use crate::io::session::{SessionZ, ZChoice};

/// The six pose values in display units: mm and degrees.
pub fn display_values(pose: &Pose) -> [f64; 6] {
    [
        pose.xyz_m[0] * 1e3,
        pose.xyz_m[1] * 1e3,
        pose.xyz_m[2] * 1e3,
        pose.rpy_rad[0].to_degrees(),
        pose.rpy_rad[1].to_degrees(),
        pose.rpy_rad[2].to_degrees(),
    ]
}

/// Row labels of the pose tables (display units).
pub const POSE_ROWS: [&str; 6] = [
    "x (mm)",
    "y (mm)",
    "z (mm)",
    "roll (°)",
    "pitch (°)",
    "yaw (°)",
];

/// Rough, calibrated and change, row by row.
pub fn pose_table_ui(ui: &mut egui::Ui, id: &str, rough: &Pose, result: &Pose) {
    let names = POSE_ROWS;
    let (r, m) = (display_values(rough), display_values(result));
    egui::Grid::new(id)
        .num_columns(4)
        .striped(true)
        .spacing([14.0, 3.0])
        .show(ui, |ui| {
            ui.label("");
            ui.strong("rough");
            ui.strong("calibrated");
            ui.strong("change");
            ui.end_row();
            for k in 0..6 {
                let decimals = if k < 3 { 1 } else { 3 };
                ui.label(names[k]);
                ui.monospace(format!("{:>9.decimals$}", r[k]));
                ui.monospace(RichText::new(format!("{:>9.decimals$}", m[k])).strong());
                ui.monospace(format!("{:>+8.decimals$}", m[k] - r[k]));
                ui.end_row();
            }
        });
}

pub fn result_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    ui_state: &mut UiState,
    commands: &mut Vec<Command>,
) {
    ui.heading("Result");
    let Some(c) = state.shown() else { return };
    ui.horizontal(|ui| {
        let ok = c.can_solve() && state.rough.is_some();
        let r = ui.add_enabled(
            ok && !c.solving,
            egui::Button::new(RichText::new("Solve").strong()),
        );
        if r.on_hover_text("solve this capture (F5 or Ctrl+Enter)")
            .clicked()
        {
            commands.push(Command::Solve);
        }
        if c.solving {
            ui.spinner();
            ui.label("solving…");
        }
        if c.stale && c.solved.is_some() {
            ui.label(
                RichText::new("inputs changed: solve again").color(ui.visuals().warn_fg_color),
            );
        }
    });
    z_policy_ui(ui, state, ui_state, commands);
    match &c.solved {
        None => {
            ui.weak("not solved yet");
        }
        Some(Err(e)) => {
            ui.label(RichText::new(format!("refused: {e}")).color(ui.visuals().error_fg_color));
            if c.forced_root.is_some() && ui.button("Let the solver choose the root").clicked() {
                commands.push(Command::ForceRoot(None));
            }
        }
        Some(Ok(s)) => {
            let sol = &s.solution;
            pose_table_ui(
                ui,
                "pose_table",
                &Pose::from_isometry(&sol.rough),
                &Pose::from_isometry(&sol.positioning_from_acquisition),
            );
            ui.label(format!(
                "z: {} ",
                match sol.z_policy {
                    crate::solve::ZPolicy::Rough =>
                        "kept from the rough pose (not observable from this target)",
                    crate::solve::ZPolicy::Measured(_) => "measured, as typed",
                }
            ));
            roots_ui(ui, c.forced_root, sol, commands);
            egui::CollapsingHeader::new("Compensation M_com")
                .id_salt("mcom")
                .show(ui, |ui| {
                    matrix_ui(ui, "mcom_grid", &sol.compensation.to_homogeneous());
                });
            for w in &sol.warnings {
                ui.label(RichText::new(format!("warning: {w}")).color(ui.visuals().warn_fg_color));
            }
        }
    }
    if let Some((pose, spread, n)) = combined_pose(state) {
        if n > 1 {
            ui.separator();
            ui.strong(format!("Combined: mean of {n} placements"));
            let rough = state.rough.map(|r| Pose::from_isometry(&r)).unwrap_or(pose);
            pose_table_ui(ui, "combined_table", &rough, &pose);
            ui.label(format!(
                "spread (1σ): x {:.1} y {:.1} z {:.1} mm, roll {:.3} pitch {:.3} yaw {:.3}°",
                spread.xyz_std_m[0] * 1e3,
                spread.xyz_std_m[1] * 1e3,
                spread.xyz_std_m[2] * 1e3,
                spread.rpy_std_rad[0].to_degrees(),
                spread.rpy_std_rad[1].to_degrees(),
                spread.rpy_std_rad[2].to_degrees()
            ));
        }
    }
}

fn roots_ui(
    ui: &mut egui::Ui,
    forced: Option<usize>,
    sol: &crate::solve::PlacementSolution,
    commands: &mut Vec<Command>,
) {
    ui.strong("Closed-form roots");
    for (i, r) in sol.roots.iter().enumerate() {
        let chosen = i == sol.chosen_root;
        ui.horizontal_wrapped(|ui| {
            let name = format!("root {}", i + 1);
            if chosen {
                ui.label(
                    RichText::new(format!(
                        "{name} (chosen{})",
                        if forced.is_some() { " by hand" } else { "" }
                    ))
                    .strong(),
                );
            } else {
                ui.label(name);
            }
            ui.monospace(format!("a = {:.2}°", r.root.a_rad.to_degrees()));
            if !chosen && ui.button(format!("Use root {}", i + 1)).clicked() {
                commands.push(Command::ForceRoot(Some(i)));
            }
        });
        ui.monospace(format!(
            "   n'·n  A {:.4}  B {:.4}  C {:.4}",
            r.agreement[0], r.agreement[1], r.agreement[2]
        ));
    }
    if forced.is_some() && ui.button("Let the solver choose the root").clicked() {
        commands.push(Command::ForceRoot(None));
    }
}

/// A 4×4 matrix in a monospace grid.
pub fn matrix_ui(ui: &mut egui::Ui, id: &str, m: &nalgebra::Matrix4<f64>) {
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

fn z_policy_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    ui_state: &mut UiState,
    commands: &mut Vec<Command>,
) {
    let z = state.settings.z;
    ui.horizontal_wrapped(|ui| {
        ui.label("z:");
        if ui.radio(z.policy == ZChoice::Rough, "rough").clicked() && z.policy != ZChoice::Rough {
            commands.push(Command::SetZ(SessionZ {
                policy: ZChoice::Rough,
                ..z
            }));
        }
        let typed = parse_number(&ui_state.z_field).map(|mm| mm * 1e-3);
        if ui
            .radio(z.policy == ZChoice::Measured, "measured")
            .clicked()
            && z.policy != ZChoice::Measured
        {
            match typed {
                Some(m) => commands.push(Command::SetZ(SessionZ {
                    policy: ZChoice::Measured,
                    measured_m: Some(m),
                })),
                None => {
                    ui_state.z_field = state
                        .rough
                        .map(|r| format!("{:.1}", r.translation.vector.z * 1e3))
                        .unwrap_or_default();
                }
            }
        }
        let r = number_field_ui(ui, "measured z (mm)", &mut ui_state.z_field, 70.0, true);
        if r.lost_focus() {
            if let Some(m) = typed {
                if z.measured_m != Some(m) || z.policy != ZChoice::Measured {
                    commands.push(Command::SetZ(SessionZ {
                        policy: ZChoice::Measured,
                        measured_m: Some(m),
                    }));
                }
            }
        }
    });
}
