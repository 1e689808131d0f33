//! Applying model commands, and starting the jobs the state needs:
//! loading, segmentation, each placement's solve (the check that tells
//! before Solve whether the solve will accept the assignment), file writes
//! (the result and its exports: `export.rs`).

use std::path::PathBuf;
use std::sync::Arc;

use super::capture::{AnalysisKey, AssignmentOrigin, CaptureEntry};
use super::reply::ModelReply;
use super::{Model, RoughSource};
use crate::assign::{window_for_segment, DraftAssignment, RoleWindow};
use crate::gui::command::{CaptureId, ModelCommand};
use crate::gui::jobs;
use crate::io::capture_dir::ASSIGNMENT_FILE;
use crate::io::session::{read_session, write_session, CaptureSource};
use crate::io::{read_rough_pose, write_assignment};
use crate::pipeline::AssignmentSource;

impl Model {
    pub(super) fn apply(&mut self, command: ModelCommand) {
        let s = &mut self.state;
        match command {
            ModelCommand::LoadCapture(source) => {
                self.load_capture(source, None, None);
            }
            ModelCommand::Bag(command) => self.apply_bag(command),
            ModelCommand::Live(command) => self.apply_live(command),
            ModelCommand::Drive(command) => self.apply_drive(command),
            ModelCommand::RemoveCapture(id) => {
                s.captures.retain(|c| c.id != id);
                if s.selected == Some(id) {
                    s.selected = s.captures.first().map(|c| c.id);
                }
            }
            ModelCommand::SelectCapture(id) => {
                if s.capture(id).is_some() {
                    s.selected = Some(id);
                }
            }
            ModelCommand::LoadRoughFile(path) => self.read_rough(path, None),
            ModelCommand::SetRough(pose) => {
                s.rough = Some(pose.to_isometry());
                s.rough_source = Some(RoughSource::Typed);
                s.info("rough pose set from the typed values");
            }
            ModelCommand::SetSegmentParams(params) => s.settings.segment = params,
            ModelCommand::SetMinPoints(n) => {
                s.settings.min_points_per_face = n.max(2);
                self.recheck_all();
            }
            ModelCommand::SelectSegment(selection) => {
                if let Some(c) = s.shown_mut() {
                    c.selected_segment = selection;
                }
            }
            ModelCommand::AssignRole(role) => {
                let Some(c) = s.shown() else { return };
                let Some((sensor, id)) = c.selected_segment else {
                    s.error(format!(
                        "select a segment first, then give it the role {role}"
                    ));
                    return;
                };
                let Some(views) = c.views().cloned() else {
                    return;
                };
                let view = views.get(sensor);
                let Some(segment) = view.segments.iter().find(|s| s.id == id) else {
                    return;
                };
                let window = window_for_segment(segment, &view.points);
                self.edit_draft(|d| d.set(role, Some(RoleWindow { window, sensor })));
            }
            ModelCommand::ClearRole(role) => self.edit_draft(|d| d.set(role, None)),
            ModelCommand::ClearSelectedRoles => {
                let Some(c) = s.shown() else { return };
                let (Some((sensor, id)), Some(views)) = (c.selected_segment, c.views().cloned())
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
            ModelCommand::SetWindow(role, rw) => {
                if let Err(e) =
                    crate::assign::BearingWindow::new(rw.window.min_rad, rw.window.max_rad)
                {
                    s.error(format!("{role}: {e}"));
                    return;
                }
                self.edit_draft(|d| d.set(role, Some(rw)));
            }
            ModelCommand::UseAutoAssignment => {
                let limits = s.check_limits();
                if let Some(c) = s.shown_mut() {
                    if let Some(Ok(auto)) = c.auto() {
                        c.draft = auto.assignment.into();
                        c.origin = AssignmentOrigin::Auto;
                        c.recheck(&limits);
                    }
                }
            }
            ModelCommand::SaveAssignment => self.save_assignment(),
            ModelCommand::Solve => {
                if let Some(id) = s.selected {
                    self.want_solved(id);
                }
            }
            ModelCommand::SolveAll => {
                let ids: Vec<CaptureId> = s.captures.iter().map(|c| c.id).collect();
                let mut asked = 0;
                for id in ids {
                    let ok = self
                        .state
                        .capture(id)
                        .is_some_and(|c| self.state.can_solve(c));
                    if ok {
                        self.want_solved(id);
                        asked += 1;
                    }
                }
                if asked == 0 {
                    self.state
                        .error("no capture can be solved yet: assign all five roles first");
                }
            }
            ModelCommand::ForceRoot(root) => {
                if let Some(c) = s.shown_mut() {
                    c.forced_root = root;
                    c.wanted = true;
                }
            }
            ModelCommand::SetZ(z) => s.settings.z = z,
            ModelCommand::SetRefineMode(mode) => s.settings.mode = mode,
            ModelCommand::SetEstimateRangeOffsets(on) => s.settings.estimate_range_offsets = on,
            ModelCommand::SetUseInSolve(id, used) => {
                if let Some(c) = s.capture_mut(id) {
                    c.use_in_solve = used;
                    let name = c.name.clone();
                    s.info(if used {
                        format!("{name}: used in the joint solve")
                    } else {
                        format!("{name}: left out of the joint solve and the export")
                    });
                }
            }
            ModelCommand::ExportResult(path) => self.export(path),
            ModelCommand::ExportAs { format, path } => self.export_as(format, path),
            ModelCommand::SetExportFrames(frames) => s.export_frames = frames,
            ModelCommand::SaveSession(path) => {
                let session = self.to_session();
                self.worker.run(
                    "writing the session",
                    move |_| ModelReply::SessionWritten {
                        result: write_session(&path, &session).map_err(|e| e.to_string()),
                        path,
                    },
                    |error| ModelReply::Failed { error },
                );
            }
            ModelCommand::LoadSession(path) => {
                let p = path.clone();
                self.worker.run(
                    "reading the session",
                    move |_| ModelReply::Session {
                        result: read_session(&path).map_err(|e| e.to_string()),
                        path,
                    },
                    move |error| ModelReply::Session {
                        path: p.clone(),
                        result: Err(error),
                    },
                );
            }
        }
    }

    /// Adds a capture and starts loading it (with `draft` and `forced_root`
    /// from a session).
    pub(super) fn load_capture(
        &mut self,
        source: CaptureSource,
        draft: Option<DraftAssignment>,
        forced_root: Option<usize>,
    ) -> Option<CaptureId> {
        let s = &mut self.state;
        if let Some(existing) = s.captures.iter().find(|c| c.source == source) {
            let id = existing.id;
            s.selected = Some(id);
            s.info(format!("{} is already open", source.describe()));
            return None;
        }
        let id = s.next_id;
        s.next_id += 1;
        let mut entry = CaptureEntry::new(id, source.clone());
        entry.pending_draft = draft;
        entry.forced_root = forced_root;
        entry.wanted = s.solve_on_load;
        s.captures.push(entry);
        if s.selected.is_none() {
            s.selected = Some(id);
        }
        let look_for_rough = s.rough.is_none();
        self.worker.run(
            "loading a capture",
            move |progress| {
                let result = jobs::load(&source, &mut |text| {
                    progress.send(ModelReply::Progress { id, text })
                });
                let rough_found = match (&source, look_for_rough, &result) {
                    (CaptureSource::Dir { dir }, true, Ok(_)) => {
                        crate::io::find_rough_pose(&[dir.as_path()])
                            .map(|f| (f.path, f.place.to_string()))
                    }
                    _ => None,
                };
                ModelReply::Loaded {
                    id,
                    result,
                    rough_found,
                }
            },
            move |error| ModelReply::Loaded {
                id,
                result: Err(error),
                rough_found: None,
            },
        );
        Some(id)
    }

    /// Reads a rough pose file; `found` says where it was found when the
    /// operator did not name it.
    pub(super) fn read_rough(&mut self, path: PathBuf, found: Option<String>) {
        self.state.rough_pending = true;
        let p = path.clone();
        self.worker.run(
            "reading the rough pose",
            move |_| ModelReply::Rough {
                result: read_rough_pose(&path).map_err(|e| e.to_string()),
                path,
                found,
            },
            move |error| ModelReply::Rough {
                path: p.clone(),
                found: None,
                result: Err(error),
            },
        );
    }

    fn edit_draft(&mut self, edit: impl FnOnce(&mut DraftAssignment)) {
        let limits = self.state.check_limits();
        if let Some(c) = self.state.shown_mut() {
            edit(&mut c.draft);
            c.origin = AssignmentOrigin::Manual;
            c.recheck(&limits);
        }
    }

    fn recheck_all(&mut self) {
        let limits = self.state.check_limits();
        for c in &mut self.state.captures {
            c.recheck(&limits);
        }
    }

    /// The operator wants this capture solved: shown at once when its
    /// check already solved the current inputs, else when that finishes.
    fn want_solved(&mut self, id: CaptureId) {
        let s = &mut self.state;
        let Some(c) = s.capture(id) else { return };
        if s.rough.is_none() {
            s.error("give a rough pose before solving");
            return;
        }
        if c.draft.complete().is_none() || c.loaded().is_none() {
            let name = c.name.clone();
            s.error(format!("{name}: assign all five roles before solving"));
            return;
        }
        if let Some(issue) = c.blocking_issue() {
            let text = format!("{}: cannot solve: {issue}", c.name);
            s.error(text);
            return;
        }
        let refusal = s
            .refusal(c)
            .map(|e| format!("{}: solve refused: {e}", c.name));
        if let Some(c) = s.capture_mut(id) {
            c.wanted = true;
        }
        s.solve_pressed = Some(std::time::Instant::now());
        if let Some(text) = refusal {
            s.error(text);
        }
    }

    /// Segments again where the settings or the rough pose changed.
    pub(super) fn refresh_analyses(&mut self) {
        let key = AnalysisKey {
            segment: self.state.settings.segment,
            rough: self.state.rough,
            assign: self.state.assign_params(),
        };
        let ids: Vec<CaptureId> = self.state.captures.iter().map(|c| c.id).collect();
        for id in ids {
            let Some(c) = self.state.capture_mut(id) else {
                continue;
            };
            let Some(loaded) = c.loaded().cloned() else {
                continue;
            };
            if c.analysis.as_ref().is_some_and(|a| a.key == key) {
                continue;
            }
            let Some(generation) = c.analysis_job.start() else {
                continue;
            };
            let previous = c.views().cloned();
            self.worker.run(
                "segmenting",
                move |_| {
                    let (views, auto) = jobs::analyse(
                        &loaded.capture,
                        previous.as_deref(),
                        &key.segment,
                        key.rough.as_ref(),
                        &key.assign,
                    );
                    ModelReply::Analysed {
                        id,
                        generation,
                        key,
                        views: Some(Arc::new(views)),
                        auto,
                    }
                },
                move |error| ModelReply::Analysed {
                    id,
                    generation,
                    key,
                    views: None,
                    auto: Err(error),
                },
            );
        }
    }

    /// Solves each placement whose assignment is complete and whose inputs
    /// changed: the verdict of the solve is known before Solve is pressed.
    pub(super) fn refresh_solves(&mut self) {
        let ids: Vec<CaptureId> = self.state.captures.iter().map(|c| c.id).collect();
        for id in ids {
            let Some(c) = self.state.capture(id) else {
                continue;
            };
            let Some(key) = self.state.solve_key(c) else {
                continue;
            };
            if c.blocking_issue().is_some()
                || c.analysis.is_none()
                || c.outcome.as_ref().is_some_and(|o| o.key == key)
            {
                continue;
            }
            let Some(loaded) = c.loaded().cloned() else {
                continue;
            };
            let auto = (c.origin == AssignmentOrigin::Auto)
                .then(|| c.auto().and_then(|a| a.clone().ok()))
                .flatten();
            let Some(c) = self.state.capture_mut(id) else {
                continue;
            };
            let Some(generation) = c.solve_job.start() else {
                continue;
            };
            self.worker.run(
                "solving a placement",
                move |_| {
                    let result =
                        jobs::solve(&loaded.capture, &key.assignment, &key.rough, &key.settings)
                            .map(|mut s| {
                                if let Some(auto) = auto {
                                    s.analysis.assignment_source = AssignmentSource::Auto;
                                    s.analysis.auto = Some(auto);
                                }
                                Arc::new(s)
                            });
                    ModelReply::Solved {
                        id,
                        generation,
                        key,
                        result,
                    }
                },
                move |error| ModelReply::Solved {
                    id,
                    generation,
                    key,
                    result: Err(error),
                },
            );
        }
    }

    fn save_assignment(&mut self) {
        let s = &mut self.state;
        let Some(c) = s.shown() else { return };
        let (Some(loaded), Some(assignment)) = (c.loaded().cloned(), c.draft.complete()) else {
            s.error("assign all five roles before saving the assignment");
            return;
        };
        if let Some(issue) = c.blocking_issue() {
            let text = format!("not saved: {issue}");
            s.error(text);
            return;
        }
        let id = c.id;
        let path = loaded.dir.join(ASSIGNMENT_FILE);
        let p = path.clone();
        self.worker.run(
            "writing the assignment",
            move |_| ModelReply::AssignmentWritten {
                id,
                result: write_assignment(&path, &assignment).map_err(|e| e.to_string()),
                path,
            },
            move |error| ModelReply::AssignmentWritten {
                id,
                path: p.clone(),
                result: Err(error),
            },
        );
    }
}
