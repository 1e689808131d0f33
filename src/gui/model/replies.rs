//! The replies of the model's background jobs and what the model does with
//! each. Every reply names what it is about (a capture id, a job
//! generation, the inputs it was made from), so a reply about a capture
//! that is no longer shown, or about inputs that changed since, lands
//! where it belongs or is dropped.

use std::sync::Arc;

use super::capture::{Analysis, AnalysisKey, AssignmentOrigin, LoadState, SolveOutcome};
use super::reply::ModelReply;
use super::{Model, RoughSource};
use crate::assign::AutoAssignment;
use crate::gui::command::CaptureId;
use crate::gui::jobs::Views;

impl Model {
    pub(super) fn handle(&mut self, reply: ModelReply) {
        let s = &mut self.state;
        match reply {
            ModelReply::Bag { generation, reply } => self.handle_bag(generation, reply),
            ModelReply::Drive { generation, reply } => self.handle_drive(generation, reply),
            ModelReply::Progress { id, text } => {
                if let Some(c) = s.capture_mut(id) {
                    if matches!(c.load, LoadState::Loading(_)) {
                        c.load = LoadState::Loading(text);
                    }
                }
            }
            ModelReply::Loaded {
                id,
                result,
                rough_found,
            } => {
                let Some(c) = s.capture_mut(id) else { return };
                match result {
                    Ok(loaded) => {
                        if let (Some(a), None) = (loaded.assignment, &c.pending_draft) {
                            c.draft = a.into();
                            c.origin = AssignmentOrigin::File;
                        }
                        c.load = LoadState::Loaded(loaded);
                        if let Some((path, found)) = rough_found {
                            if s.rough.is_none() && !s.rough_pending {
                                self.read_rough(path, Some(found));
                            }
                        }
                    }
                    Err(e) => {
                        c.load = LoadState::Failed(e.clone());
                        c.wanted = false;
                        s.error(e);
                    }
                }
            }
            ModelReply::Analysed {
                id,
                generation,
                key,
                views,
                auto,
            } => self.analysed(id, generation, key, views, auto),
            ModelReply::Solved {
                id,
                generation,
                key,
                result,
            } => {
                let current = s.capture(id).and_then(|c| s.solve_key(c));
                let Some(c) = s.capture_mut(id) else { return };
                if !c.solve_job.finish(generation) {
                    return;
                }
                let (name, wanted) = (c.name.clone(), c.wanted);
                c.outcome = Some(SolveOutcome {
                    key,
                    generation,
                    result: result.clone(),
                });
                if wanted && current == Some(key) {
                    match &result {
                        Ok(solved) => s.info(format!(
                            "{name}: solved ({} warning(s))",
                            solved.solution.warnings.len()
                        )),
                        Err(e) => s.error(format!("{name}: solve refused: {e}")),
                    }
                }
            }
            ModelReply::Refined {
                generation,
                key,
                result,
            } => self.refined(generation, key, result),
            ModelReply::Rough {
                path,
                found,
                result,
            } => {
                s.rough_pending = false;
                match result {
                    Ok(rough) => {
                        let place = found
                            .as_deref()
                            .map(|f| format!(" (found {f})"))
                            .unwrap_or_default();
                        s.info(format!("rough pose read from {}{place}", path.display()));
                        s.rough = Some(rough);
                        s.rough_source = Some(RoughSource::File { path, found });
                    }
                    Err(e) => s.error(e),
                }
            }
            ModelReply::Session { path, result } => match result {
                Ok(session) => {
                    self.restore_session(session);
                    self.state.session_file = Some(path.clone());
                    self.state
                        .info(format!("session restored from {}", path.display()));
                }
                Err(e) => s.error(e),
            },
            ModelReply::AssignmentWritten { id, path, result } => match result {
                Ok(()) => {
                    if let Some(c) = s.capture_mut(id) {
                        c.saved_assignment = Some(path.clone());
                        let name = c.name.clone();
                        s.info(format!("{name}: assignment written to {}", path.display()));
                    }
                }
                Err(e) => s.error(e),
            },
            ModelReply::ResultWritten {
                generation,
                path,
                result,
            } => match result {
                Ok(()) => {
                    if generation == s.joint_job.generation {
                        s.unsaved_result = false;
                    }
                    s.info(format!("result written to {}", path.display()));
                    s.last_export = Some(path);
                }
                Err(e) => s.error(e),
            },
            ModelReply::SessionWritten { path, result } => match result {
                Ok(()) => {
                    s.info(format!("session written to {}", path.display()));
                    s.session_file = Some(path);
                }
                Err(e) => s.error(e),
            },
            ModelReply::Failed { error } => s.error(error),
            ModelReply::Exported {
                format,
                path,
                result,
            } => match result {
                Ok(missing) => {
                    s.info(format!("{format} written to {}", path.display()));
                    for m in missing {
                        s.error(format!("{}: {m}", path.display()));
                    }
                    s.last_exports.push((format, path));
                }
                Err(e) => s.error(format!("{format} not written: {e}")),
            },
        }
    }

    fn analysed(
        &mut self,
        id: CaptureId,
        generation: u64,
        key: AnalysisKey,
        views: Option<Arc<Views>>,
        auto: Result<AutoAssignment, String>,
    ) {
        let limits = self.state.check_limits();
        let Some(c) = self.state.capture_mut(id) else {
            return;
        };
        if !c.analysis_job.finish(generation) {
            return;
        }
        let Some(views) = views else {
            // The job failed: keep the old views, say why.
            if let Err(e) = auto {
                let name = c.name.clone();
                self.state.error(format!("{name}: {e}"));
            }
            return;
        };
        if let Some(draft) = c.pending_draft.take() {
            c.draft = draft;
            c.origin = AssignmentOrigin::Manual;
        } else if matches!(c.origin, AssignmentOrigin::None | AssignmentOrigin::Auto) {
            if let Ok(a) = &auto {
                c.draft = a.assignment.into();
                c.origin = AssignmentOrigin::Auto;
            }
        }
        if let Some((sensor, seg)) = c.selected_segment {
            if !views.get(sensor).segments.iter().any(|s| s.id == seg) {
                c.selected_segment = None;
            }
        }
        c.analysis = Some(Analysis { key, views, auto });
        c.recheck(&limits);
    }
}
