//! Applying commands to the model and starting the background jobs they need.

use std::sync::Arc;

use super::app::CalibApp;
use super::command::{CaptureId, Command};
use super::export::{clipboard_matrix, clipboard_pose, final_pose};
use super::state::{AssignmentOrigin, CaptureEntry};
use super::worker::{self, Reply};
use crate::assign::{window_for_segment, RoleWindow};
use crate::io::read_rough_pose;
use crate::io::session::{read_session, write_session, CaptureSource};
use crate::pipeline::AssignmentSource;

impl CalibApp {
    pub(super) fn apply(&mut self, command: Command) {
        match command {
            Command::Dialog(purpose) => {
                self.worker.run(move |_| Reply::Dialog {
                    purpose,
                    path: super::dialogs::pick(purpose),
                });
            }
            Command::LoadCapture(source) => self.load_capture(source, None, None),
            Command::RemoveCapture(id) => {
                self.state.captures.retain(|c| c.id != id);
                if self.state.selected == Some(id) {
                    self.state.selected = self.state.captures.first().map(|c| c.id);
                }
                self.refresh_joint();
            }
            Command::SelectCapture(id) => self.state.selected = Some(id),
            Command::LoadRoughFile(path) => {
                self.worker.run(move |_| Reply::Rough {
                    result: read_rough_pose(&path).map_err(|e| e.to_string()),
                    path,
                });
            }
            Command::SetRough(pose) => {
                self.state.rough = Some(pose.to_isometry());
                self.state.rough_file = None;
                self.state.info("rough pose set from the typed values");
                self.rough_changed();
            }
            Command::SetSegmentParams(params) => {
                self.state.settings.segment = params;
                let ids: Vec<CaptureId> = self.state.captures.iter().map(|c| c.id).collect();
                for id in ids {
                    self.start_analysis(id);
                }
            }
            Command::SetMinPoints(n) => {
                self.state.settings.min_points_per_face = n.max(2);
                self.recheck_all();
                self.state.mark_all_stale();
            }
            Command::SelectSegment(selection) => {
                if let Some(c) = self.state.shown_mut() {
                    c.selected_segment = selection;
                }
            }
            Command::AssignRole(role) => {
                let Some(c) = self.state.shown() else { return };
                let Some((sensor, id)) = c.selected_segment else {
                    self.state.error(format!(
                        "select a segment first, then give it the role {role}"
                    ));
                    return;
                };
                let Some(views) = c.views.clone() else { return };
                let view = views.get(sensor);
                let Some(segment) = view.segments.iter().find(|s| s.id == id) else {
                    return;
                };
                let window = window_for_segment(segment, &view.points);
                self.edit_draft(|d| d.set(role, Some(RoleWindow { window, sensor })));
            }
            Command::ClearRole(role) => self.edit_draft(|d| d.set(role, None)),
            Command::ClearSelectedRoles => {
                let Some(c) = self.state.shown() else { return };
                let (Some((sensor, id)), Some(views)) = (c.selected_segment, c.views.clone())
                else {
                    return;
                };
                let view = views.get(sensor);
                let Some(segment) = view.segments.iter().find(|s| s.id == id) else {
                    return;
                };
                let roles = c.draft.roles_of_segment(sensor, segment, &view.points);
                self.edit_draft(|d| roles.iter().for_each(|r| d.set(*r, None)));
            }
            Command::SetWindow(role, rw) => {
                if let Err(e) =
                    crate::assign::BearingWindow::new(rw.window.min_rad, rw.window.max_rad)
                {
                    self.state.error(format!("{role}: {e}"));
                    return;
                }
                self.edit_draft(|d| d.set(role, Some(rw)));
            }
            Command::UseAutoAssignment => {
                let limits = self.state.check_limits();
                if let Some(c) = self.state.shown_mut() {
                    if let Some(Ok(auto)) = &c.auto {
                        c.draft = auto.assignment.into();
                        c.origin = AssignmentOrigin::Auto;
                        c.recheck(&limits);
                        c.stale |= c.solved.is_some();
                    }
                }
            }
            Command::SaveAssignment => self.save_assignment(),
            Command::Solve => {
                if let Some(id) = self.state.selected {
                    self.solve(id);
                }
            }
            Command::SolveAll => {
                let ids: Vec<CaptureId> = self.state.captures.iter().map(|c| c.id).collect();
                for id in ids {
                    self.solve(id);
                }
            }
            Command::ForceRoot(root) => {
                if let Some(c) = self.state.shown_mut() {
                    c.forced_root = root;
                    let id = c.id;
                    self.solve(id);
                }
            }
            Command::SetZ(z) => {
                self.state.settings.z = z;
                let solved: Vec<CaptureId> = self
                    .state
                    .captures
                    .iter()
                    .filter(|c| c.solved.is_some())
                    .map(|c| c.id)
                    .collect();
                for id in solved {
                    self.solve(id);
                }
            }
            Command::SetRefineMode(mode) => {
                let changed = self.state.settings.mode != mode;
                self.state.settings.mode = mode;
                if changed {
                    // The automatic assignment differs for tilted targets.
                    let ids: Vec<CaptureId> = self.state.captures.iter().map(|c| c.id).collect();
                    for id in ids {
                        self.start_analysis(id);
                    }
                }
                self.refresh_joint();
            }
            Command::SetEstimateRangeOffsets(on) => {
                self.state.settings.estimate_range_offsets = on;
                self.refresh_joint();
            }
            Command::SetUseInSolve(id, used) => {
                if let Some(c) = self.state.capture_mut(id) {
                    c.use_in_solve = used;
                    let name = c.name.clone();
                    self.state.info(if used {
                        format!("{name}: used in the joint solve")
                    } else {
                        format!("{name}: left out of the joint solve and the export")
                    });
                }
                self.refresh_joint();
            }
            Command::ExportResult(path) => self.export(path),
            Command::CopyMatrix | Command::CopyPose => match final_pose(&self.state) {
                Some(pose) => {
                    let matrix = matches!(command, Command::CopyMatrix);
                    let text = if matrix {
                        clipboard_matrix(&pose)
                    } else {
                        clipboard_pose(&pose)
                    };
                    self.ctx.copy_text(text);
                    self.state.info(if matrix {
                        "4×4 matrix copied"
                    } else {
                        "xyz / rpy copied"
                    });
                }
                None => self.state.error("nothing solved yet: nothing to copy"),
            },
            Command::SaveSession(path) => {
                let session = self.to_session();
                self.remember_session(&path);
                self.worker.run(move |_| Reply::Wrote {
                    what: "session",
                    result: write_session(&path, &session).map_err(|e| e.to_string()),
                    path,
                });
            }
            Command::LoadSession(path) => {
                self.worker.run(move |_| Reply::Session {
                    result: read_session(&path).map_err(|e| e.to_string()),
                    path,
                });
            }
            Command::SetDark(dark) => {
                self.state.dark = dark;
                self.apply_theme();
                if let Some(c) = &mut self.config {
                    c.config.dark = Some(dark);
                }
                self.save_config();
            }
            Command::QuitAnyway => {
                self.ui.quit_confirmed = true;
                self.ui.quit_dialog = false;
                self.ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            Command::CancelQuit => self.ui.quit_dialog = false,
        }
    }

    /// Adds a capture and starts loading it.
    pub(super) fn load_capture(
        &mut self,
        source: CaptureSource,
        draft: Option<crate::assign::DraftAssignment>,
        forced_root: Option<usize>,
    ) {
        if let Some(existing) = self.state.captures.iter().find(|c| c.source == source) {
            let id = existing.id;
            self.state.selected = Some(id);
            self.state
                .info(format!("{} is already open", source.describe()));
            return;
        }
        let id = self.state.next_id;
        self.state.next_id += 1;
        let mut entry = CaptureEntry::new(id, source.clone());
        entry.pending_draft = draft;
        entry.forced_root = forced_root;
        entry.solve_when_ready = self.solve_on_load;
        self.state.captures.push(entry);
        if self.state.selected.is_none() {
            self.state.selected = Some(id);
        }
        if let (CaptureSource::Dir { dir }, Some(c)) = (&source, &mut self.config) {
            c.add_recent(dir);
        }
        self.save_config();
        self.worker
            .run(move |progress| worker::load(id, &source, progress));
    }

    fn edit_draft(&mut self, edit: impl FnOnce(&mut crate::assign::DraftAssignment)) {
        let limits = self.state.check_limits();
        if let Some(c) = self.state.shown_mut() {
            edit(&mut c.draft);
            c.origin = AssignmentOrigin::Manual;
            c.recheck(&limits);
            c.stale |= c.solved.is_some();
        }
    }

    pub(super) fn recheck_all(&mut self) {
        let limits = self.state.check_limits();
        for c in &mut self.state.captures {
            c.recheck(&limits);
        }
    }

    pub(super) fn rough_changed(&mut self) {
        self.state.mark_all_stale();
        let ids: Vec<CaptureId> = self.state.captures.iter().map(|c| c.id).collect();
        for id in ids {
            self.start_analysis(id);
        }
        self.sync_rough_fields();
    }

    /// Segments (again) and asks for the automatic assignment, one job per
    /// capture at a time; a change during a job runs it once more after.
    pub(super) fn start_analysis(&mut self, id: CaptureId) {
        let params = self.state.settings.segment;
        let rough = self.state.rough;
        let assign = self.state.assign_params();
        let Some(c) = self.state.capture_mut(id) else {
            return;
        };
        let Some(loaded) = c.loaded.clone() else {
            return;
        };
        if c.analysing {
            c.analysis_dirty = true;
            return;
        }
        c.analysing = true;
        c.analysis_generation += 1;
        let generation = c.analysis_generation;
        let previous = c.views.clone();
        self.worker.run(move |_| {
            let (views, auto) = worker::analyse(
                &loaded.capture,
                previous.as_deref(),
                &params,
                rough.as_ref(),
                &assign,
            );
            Reply::Analysed {
                id,
                generation,
                views: Arc::new(views),
                auto,
            }
        });
    }

    /// Starts solving a capture, or says why it cannot be solved.
    pub(super) fn solve(&mut self, id: CaptureId) {
        let Some(rough) = self.state.rough else {
            self.state.error("give a rough pose before solving");
            return;
        };
        let Some(c) = self.state.capture(id) else {
            return;
        };
        let settings = self.state.pipeline_settings(c.forced_root);
        let (Some(loaded), Some(assignment)) = (c.loaded.clone(), c.draft.complete()) else {
            let name = c.name.clone();
            self.state
                .error(format!("{name}: assign all five roles before solving"));
            return;
        };
        if let Some(issue) = c.issues.iter().find(|i| i.is_blocking()) {
            let text = format!("{}: cannot solve: {issue}", c.name);
            self.state.error(text);
            return;
        }
        let auto = c.origin == AssignmentOrigin::Auto;
        let auto_result = c.auto.clone().and_then(|a| a.ok());
        let Some(c) = self.state.capture_mut(id) else {
            return;
        };
        c.solving = true;
        c.solve_generation += 1;
        let generation = c.solve_generation;
        self.worker.run(move |_| {
            let result =
                worker::solve(&loaded.capture, &assignment, &rough, &settings).map(|mut s| {
                    if auto {
                        s.analysis.assignment_source = AssignmentSource::Auto;
                        s.analysis.auto = auto_result;
                    }
                    Arc::new(s)
                });
            Reply::Solved {
                id,
                generation,
                result,
            }
        });
    }
}
