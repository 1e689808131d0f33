//! The shown placement solved on its own: the Solve button, the z policy,
//! its closed-form pose beside the rough pose, both roots (pick the
//! other), the compensation matrix and the solver's warnings. Labelled as
//! what it is: a check of this placement, not the result.

use egui::RichText;

use super::context::ViewContext;
use crate::geometry::Pose;
use crate::gui::command::{CommandSink, ModelCommand};
use crate::gui::model::{AppState, CaptureStatus};
use crate::gui::widgets::{matrix_grid, number_field, parse_number, pose_table};
use crate::io::session::{SessionZ, ZChoice};

/// The heading of this section.
pub const PLACEMENT_HEADING: &str = "This placement on its own";

#[derive(Debug, Default)]
pub struct PlacementPanel {
    /// The measured z (mm) as typed.
    pub z_field: String,
    shown_z: Option<f64>,
}

impl PlacementPanel {
    /// Shows the model's measured z when it changed.
    pub fn sync(&mut self, state: &AppState) {
        let z = state.settings.z.measured_m;
        if z != self.shown_z {
            self.shown_z = z;
            self.z_field = z
                .map(|z| format!("{}", (z * 1e7).round() / 1e4))
                .unwrap_or_default();
        }
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        let state = cx.state;
        ui.heading(PLACEMENT_HEADING);
        let Some(c) = state.shown() else { return };
        ui.weak("closed form of the shown capture: a check of its assignment and the seed of the joint solve, not the result");
        ui.horizontal_wrapped(|ui| {
            let status = state.status(c);
            let r = ui.add_enabled(
                state.can_solve(c) && state.rough.is_some(),
                egui::Button::new(RichText::new("Solve").strong()),
            );
            if r.on_hover_text("solve this capture (F5 or Ctrl+Enter)")
                .clicked()
            {
                out.push(ModelCommand::Solve);
            }
            if status == CaptureStatus::Solving {
                ui.spinner();
                ui.label("solving…");
            }
        });
        self.z_ui(ui, state, out);
        if !c.wanted {
            ui.weak("not solved yet");
            return;
        }
        let Some(outcome) = state.current_outcome(c) else {
            return;
        };
        match &outcome.result {
            Err(e) => {
                ui.label(
                    RichText::new(format!("solve refused: {e}")).color(ui.visuals().error_fg_color),
                );
                if c.forced_root.is_some() && ui.button("Let the solver choose the root").clicked()
                {
                    out.push(ModelCommand::ForceRoot(None));
                }
            }
            Ok(s) => {
                let sol = &s.solution;
                pose_table(
                    ui,
                    "placement_pose",
                    "closed form",
                    &Pose::from_isometry(&sol.rough),
                    &Pose::from_isometry(&sol.positioning_from_acquisition),
                );
                ui.label(match sol.z_policy {
                    crate::solve::ZPolicy::Rough => {
                        "z: kept from the rough pose (not observable from a level target)"
                    }
                    crate::solve::ZPolicy::Measured(_) => "z: measured, as typed",
                });
                ui.label(format!(
                    "f_cop (this placement, its own faces): before {:.2} mm, after {:.2} mm",
                    sol.f_cop_before.all * 1e3,
                    sol.f_cop_after.all * 1e3
                ));
                roots_ui(ui, c.forced_root, sol, out);
                egui::CollapsingHeader::new("Compensation M_com")
                    .id_salt("mcom")
                    .show(ui, |ui| {
                        matrix_grid(ui, "mcom_grid", &sol.compensation.to_homogeneous());
                    });
                for w in &sol.warnings {
                    ui.label(
                        RichText::new(format!("warning: {w}")).color(ui.visuals().warn_fg_color),
                    );
                }
            }
        }
    }

    fn z_ui(&mut self, ui: &mut egui::Ui, state: &AppState, out: &mut CommandSink) {
        let z = state.settings.z;
        ui.horizontal_wrapped(|ui| {
            ui.label("z:");
            if ui.radio(z.policy == ZChoice::Rough, "rough").clicked() && z.policy != ZChoice::Rough
            {
                out.push(ModelCommand::SetZ(SessionZ {
                    policy: ZChoice::Rough,
                    ..z
                }));
            }
            let typed = parse_number(&self.z_field).map(|mm| mm * 1e-3);
            if ui
                .radio(z.policy == ZChoice::Measured, "measured")
                .clicked()
                && z.policy != ZChoice::Measured
            {
                match typed {
                    Some(m) => out.push(ModelCommand::SetZ(SessionZ {
                        policy: ZChoice::Measured,
                        measured_m: Some(m),
                    })),
                    None => {
                        self.z_field = state
                            .rough
                            .map(|r| format!("{:.1}", r.translation.vector.z * 1e3))
                            .unwrap_or_default();
                    }
                }
            }
            let r = number_field(ui, "measured z (mm)", &mut self.z_field, 70.0, true);
            if r.lost_focus() {
                if let Some(m) = typed {
                    if z.measured_m != Some(m) || z.policy != ZChoice::Measured {
                        out.push(ModelCommand::SetZ(SessionZ {
                            policy: ZChoice::Measured,
                            measured_m: Some(m),
                        }));
                    }
                }
            }
        });
    }
}

fn roots_ui(
    ui: &mut egui::Ui,
    forced: Option<usize>,
    sol: &crate::solve::PlacementSolution,
    out: &mut CommandSink,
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
                out.push(ModelCommand::ForceRoot(Some(i)));
            }
        });
        ui.monospace(format!(
            "   n'·n  A {:.4}  B {:.4}  C {:.4}",
            r.agreement[0], r.agreement[1], r.agreement[2]
        ));
    }
    if forced.is_some() && ui.button("Let the solver choose the root").clicked() {
        out.push(ModelCommand::ForceRoot(None));
    }
}
