//! Giving segments their roles: the legend, the selected segment, role
//! buttons (keys 1–5), bearing windows in degrees, and the verdict: the
//! geometric checks and the solver's own (it solves in the background, so
//! a refusal is known, in its words, before Solve is pressed).

use egui::{DragValue, RichText};

use super::context::ViewContext;
use crate::assign::Role;
use crate::gui::command::{CommandSink, ModelCommand};
use crate::gui::model::{AppState, AssignmentOrigin, CaptureEntry};
use crate::gui::plot::role_color;
use crate::scan::SensorRole;

/// Shown when both the checks and the solver accept the assignment.
pub const PLAUSIBLE_TEXT: &str = "OK: the checks and the solver accept this assignment";
/// In 6-DoF mode, where the joint solve is the only solver.
pub const SIXDOF_CHECK_TEXT: &str =
    "OK for the checks; in 6-DoF mode the joint solve (Result) judges the assignment";

pub struct AssignmentPanel;

impl AssignmentPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        assignment_ui(ui, cx.state, out);
    }
}

pub fn role_description(role: Role) -> &'static str {
    match role {
        Role::HA => "P on face A (left wall)",
        Role::HB => "P on face B (right wall)",
        Role::LA => "A on face A",
        Role::LB => "A on face B",
        Role::LC => "A on face C (floor)",
    }
}

/// The role legend: colour swatch, name, meaning.
pub fn legend_ui(ui: &mut egui::Ui) {
    egui::Grid::new("role_legend")
        .num_columns(2)
        .spacing([6.0, 2.0])
        .show(ui, |ui| {
            for (k, role) in Role::ALL.into_iter().enumerate() {
                ui.horizontal(|ui| {
                    let (rect, _) =
                        ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                    ui.painter().rect_filled(rect, 2.0, role_color(role));
                    ui.label(RichText::new(role.name()).color(role_color(role)).strong());
                });
                ui.label(format!("{}  (key {})", role_description(role), k + 1));
                ui.end_row();
            }
        });
}

fn assignment_ui(ui: &mut egui::Ui, state: &AppState, commands: &mut CommandSink) {
    ui.heading("Assignment");
    let Some(c) = state.shown() else {
        ui.weak("no capture shown");
        return;
    };
    ui.label(format!("{}: {}", c.name, c.origin.words()));
    if let Some(Err(e)) = c.auto() {
        ui.label(
            RichText::new(format!("no automatic suggestion: {e}"))
                .color(ui.visuals().warn_fg_color),
        );
    }
    egui::CollapsingHeader::new("Role colours")
        .id_salt("legend")
        .default_open(true)
        .show(ui, legend_ui);
    selected_ui(ui, c, commands);
    windows_ui(ui, c, commands);
    issues_ui(ui, state, c);
    ui.horizontal_wrapped(|ui| {
        let auto_ok = matches!(c.auto(), Some(Ok(_)));
        if ui
            .add_enabled(
                auto_ok && c.origin != AssignmentOrigin::Auto,
                egui::Button::new("Use automatic suggestion"),
            )
            .clicked()
        {
            commands.push(ModelCommand::UseAutoAssignment);
        }
        let r = ui.add_enabled(
            state.can_solve(c),
            egui::Button::new("Save assignment.json"),
        );
        if r.on_hover_text("write this assignment as the capture's assignment.json")
            .clicked()
        {
            commands.push(ModelCommand::SaveAssignment);
        }
    });
    if let Some(p) = &c.saved_assignment {
        ui.weak(format!("saved to {}", p.display()));
    }
}

fn selected_ui(ui: &mut egui::Ui, c: &CaptureEntry, commands: &mut CommandSink) {
    let selected = c.selected_segment.and_then(|(sensor, id)| {
        let view = c.views()?.get(sensor).clone();
        let s = view.segments.iter().find(|s| s.id == id).copied()?;
        Some((
            sensor,
            s,
            c.draft.roles_of_segment(sensor, &s, &view.points),
        ))
    });
    match &selected {
        Some((sensor, s, roles)) => {
            let lidar = if *sensor == SensorRole::Positioning {
                "P"
            } else {
                "A"
            };
            let roles: Vec<&str> = roles.iter().map(|r| r.name()).collect();
            let roles = if roles.is_empty() {
                "no role".to_string()
            } else {
                roles.join(", ")
            };
            ui.label(
                RichText::new(format!(
                    "Selected: {lidar} #{} · {} pts · {:.2} m · {roles}",
                    s.id,
                    s.n_points(),
                    s.length_m
                ))
                .strong(),
            );
        }
        None => {
            ui.weak("Click a segment in a scan view to select it.");
        }
    }
    ui.horizontal_wrapped(|ui| {
        for role in Role::ALL {
            let b = egui::Button::new(RichText::new(format!("Set {role}")).color(role_color(role)));
            if ui
                .add_enabled(selected.is_some(), b)
                .on_hover_text(role_description(role))
                .clicked()
            {
                commands.push(ModelCommand::AssignRole(role));
            }
        }
        if ui
            .add_enabled(selected.is_some(), egui::Button::new("Clear role"))
            .clicked()
        {
            commands.push(ModelCommand::ClearSelectedRoles);
        }
    });
}

fn windows_ui(ui: &mut egui::Ui, c: &CaptureEntry, commands: &mut CommandSink) {
    egui::Grid::new("windows_grid")
        .num_columns(5)
        .striped(true)
        .spacing([8.0, 3.0])
        .show(ui, |ui| {
            ui.strong("role");
            ui.strong("from (°)");
            ui.strong("to (°)");
            ui.strong("points");
            ui.label("");
            ui.end_row();
            for role in Role::ALL {
                ui.label(RichText::new(role.name()).color(role_color(role)).strong());
                match c.draft.get(role) {
                    Some(rw) => {
                        let mut deg = [
                            rw.window.min_rad.to_degrees(),
                            rw.window.max_rad.to_degrees(),
                        ];
                        let mut changed = false;
                        for d in &mut deg {
                            changed |= ui
                                .add(DragValue::new(d).speed(0.05).fixed_decimals(2).suffix("°"))
                                .changed();
                        }
                        let points = c
                            .views()
                            .map(|v| rw.window.select(&v.get(rw.sensor).points).len())
                            .unwrap_or(0);
                        let lidar = if rw.sensor == role.sensor() {
                            ""
                        } else {
                            " (wrong lidar)"
                        };
                        ui.label(format!("{points}{lidar}"));
                        if ui
                            .small_button("clear")
                            .on_hover_text(format!("clear {role}"))
                            .clicked()
                        {
                            commands.push(ModelCommand::ClearRole(role));
                        }
                        if changed {
                            let mut new = rw;
                            new.window.min_rad = deg[0].to_radians();
                            new.window.max_rad = deg[1].to_radians();
                            commands.push(ModelCommand::SetWindow(role, new));
                        }
                    }
                    None => {
                        ui.weak("–");
                        ui.weak("–");
                        ui.weak("0");
                        ui.label("");
                    }
                }
                ui.end_row();
            }
        });
}

fn issues_ui(ui: &mut egui::Ui, state: &AppState, c: &CaptureEntry) {
    if c.views().is_none() {
        return;
    }
    for issue in &c.issues {
        let (mark, color) = if issue.is_blocking() {
            ("blocking:", ui.visuals().error_fg_color)
        } else {
            ("check:", ui.visuals().warn_fg_color)
        };
        ui.label(RichText::new(format!("{mark} {issue}")).color(color));
    }
    if c.blocking_issue().is_some() || c.draft.complete().is_none() {
        return;
    }
    if state.rough.is_none() {
        ui.weak("give a rough pose: the solver checks the assignment then");
        return;
    }
    if state.settings.mode == crate::refine::RefineMode::Full6Dof {
        // The level closed form is not used for tilted targets: its verdict
        // is a note, the joint solve judges the assignment.
        if let Some(Err(e)) = state.current_outcome(c).map(|o| &o.result) {
            ui.weak(format!(
                "the level closed form refuses this placement (not used in 6-DoF mode): {e}"
            ));
        }
        if c.issues.is_empty() {
            ui.label(RichText::new(SIXDOF_CHECK_TEXT).color(egui::Color32::from_rgb(60, 170, 80)));
        }
        return;
    }
    match state.current_outcome(c).map(|o| &o.result) {
        Some(Err(e)) => {
            ui.label(
                RichText::new(format!("blocking: solve refuses: {e}"))
                    .color(ui.visuals().error_fg_color),
            );
        }
        Some(Ok(_)) if c.issues.is_empty() => {
            ui.label(RichText::new(PLAUSIBLE_TEXT).color(egui::Color32::from_rgb(60, 170, 80)));
        }
        Some(Ok(_)) => {}
        None => {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.weak("checking with the solver…");
            });
        }
    }
}
