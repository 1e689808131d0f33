//! What the app does when a background job answers, and the session
//! (save, restore, autosave on quit).

use std::path::Path;

use super::app::CalibApp;
use super::config::ConfigStore;
use super::state::AssignmentOrigin;
use super::worker::Reply;
use crate::geometry::Pose;
use crate::io::session::{write_session, Session, SessionCapture, SessionRough, SESSION_VERSION};

impl CalibApp {
    pub(super) fn handle(&mut self, reply: Reply) {
        match reply {
            Reply::Progress { id, text } => {
                if let Some(c) = self.state.capture_mut(id) {
                    c.progress = Some(text);
                }
            }
            Reply::Loaded { id, result } => {
                let Some(c) = self.state.capture_mut(id) else {
                    return;
                };
                match result {
                    Ok(loaded) => {
                        if let (Some(a), None) = (loaded.assignment, &c.pending_draft) {
                            c.draft = a.into();
                            c.origin = AssignmentOrigin::File;
                        }
                        c.loaded = Some(loaded);
                        c.progress = Some("segmenting".into());
                        self.start_analysis(id);
                    }
                    Err(e) => {
                        c.progress = None;
                        c.load_error = Some(e.clone());
                        c.solve_when_ready = false;
                        self.state.error(e);
                    }
                }
            }
            Reply::Analysed {
                id,
                generation,
                views,
                auto,
            } => self.analysed(id, generation, views, auto),
            Reply::Solved {
                id,
                generation,
                result,
            } => {
                let Some(c) = self.state.capture_mut(id) else {
                    return;
                };
                if generation != c.solve_generation {
                    return;
                }
                c.solving = false;
                c.stale = false;
                let name = c.name.clone();
                match &result {
                    Ok(s) => {
                        let warnings = s.solution.warnings.len();
                        self.state.unsaved_result = true;
                        self.state
                            .info(format!("{name}: solved ({warnings} warning(s))"));
                    }
                    Err(e) => self.state.error(format!("{name}: {e}")),
                }
                if let Some(c) = self.state.capture_mut(id) {
                    c.solved = Some(result);
                }
                self.refresh_joint();
            }
            Reply::Refined {
                generation,
                mode,
                inputs,
                excluded,
                settings,
                result,
            } => self.refined(generation, mode, inputs, excluded, settings, result),
            Reply::Rough { path, result } => match result {
                Ok(rough) => {
                    self.state.rough = Some(rough);
                    self.state.rough_file = Some(path.clone());
                    self.ui.rough_path = path.display().to_string();
                    self.state
                        .info(format!("rough pose read from {}", path.display()));
                    self.rough_changed();
                }
                Err(e) => self.state.error(e),
            },
            Reply::Session { path, result } => match result {
                Ok(session) => {
                    self.ui.session_path = path.display().to_string();
                    self.restore_session(session);
                    self.state
                        .info(format!("session restored from {}", path.display()));
                }
                Err(e) => self.state.error(e),
            },
            Reply::Wrote { what, path, result } => match result {
                Ok(()) => {
                    if what == "result" {
                        self.state.unsaved_result = false;
                        self.state.last_export = Some(path.clone());
                    }
                    if what == "assignment" {
                        if let Some(c) = self.state.shown_mut() {
                            c.saved_assignment = Some(path.clone());
                        }
                    }
                    if what != "settings" {
                        self.state
                            .info(format!("{what} written to {}", path.display()));
                    }
                }
                Err(e) => self.state.error(e),
            },
            Reply::Dialog { purpose, path } => match path {
                Some(path) => self.dialog_answered(purpose, path),
                None => self
                    .state
                    .info("no file chosen (you can type the path instead)"),
            },
        }
    }

    fn analysed(
        &mut self,
        id: crate::gui::command::CaptureId,
        generation: u64,
        views: std::sync::Arc<super::worker::Views>,
        auto: Result<crate::assign::AutoAssignment, String>,
    ) {
        let limits = self.state.check_limits();
        let has_rough = self.state.rough.is_some();
        let Some(c) = self.state.capture_mut(id) else {
            return;
        };
        if generation != c.analysis_generation {
            return;
        }
        c.analysing = false;
        c.progress = None;
        c.views = Some(views.clone());
        if let Some(draft) = c.pending_draft.take() {
            c.draft = draft;
            c.origin = AssignmentOrigin::Manual;
        } else if matches!(c.origin, AssignmentOrigin::None | AssignmentOrigin::Auto) {
            if let Ok(a) = &auto {
                let draft = a.assignment.into();
                if c.draft != draft && c.solved.is_some() {
                    c.stale = true;
                }
                c.draft = draft;
                c.origin = AssignmentOrigin::Auto;
            }
        }
        if let Some((sensor, seg)) = c.selected_segment {
            if !views.get(sensor).segments.iter().any(|s| s.id == seg) {
                c.selected_segment = None;
            }
        }
        c.auto = Some(auto);
        c.recheck(&limits);
        let again = std::mem::take(&mut c.analysis_dirty);
        let solve_now = c.solve_when_ready && has_rough && c.can_solve();
        if solve_now {
            c.solve_when_ready = false;
        }
        if again {
            self.start_analysis(id);
        }
        if solve_now {
            self.solve(id);
        }
    }

    /// The whole state as a session.
    pub fn to_session(&self) -> Session {
        let s = &self.state;
        Session {
            version: SESSION_VERSION,
            captures: s
                .captures
                .iter()
                .map(|c| SessionCapture {
                    source: c.source.clone(),
                    assignment: (c.origin == AssignmentOrigin::Manual).then_some(c.draft),
                    forced_root: c.forced_root,
                    excluded: !c.use_in_solve,
                })
                .collect(),
            rough: s.rough.map(|r| SessionRough {
                pose: Pose::from_isometry(&r),
            }),
            rough_file: s.rough_file.clone(),
            settings: s.settings,
            selected: s
                .selected
                .and_then(|id| s.captures.iter().position(|c| c.id == id)),
        }
    }

    /// Replaces the state with a session's.
    pub(super) fn restore_session(&mut self, session: Session) {
        self.state.captures.clear();
        self.state.selected = None;
        self.state.rough = session.rough.map(|r| r.pose.to_isometry());
        self.state.rough_file = session.rough_file;
        self.state.settings = session.settings;
        self.state.unsaved_result = false;
        self.sync_rough_fields();
        self.sync_z_field();
        self.state.joint = None;
        for c in session.captures {
            let source = c.source.clone();
            self.load_capture(c.source, c.assignment, c.forced_root);
            if let Some(entry) = self.state.captures.iter_mut().find(|e| e.source == source) {
                entry.use_in_solve = !c.excluded;
            }
        }
        if let Some(i) = session.selected {
            self.state.selected = self.state.captures.get(i).map(|c| c.id);
        }
    }

    /// Shows the model's rough pose in the typed fields.
    pub(super) fn sync_rough_fields(&mut self) {
        if let Some(r) = self.state.rough {
            let p = Pose::from_isometry(&r);
            let values = [
                p.xyz_m[0] * 1e3,
                p.xyz_m[1] * 1e3,
                p.xyz_m[2] * 1e3,
                p.rpy_rad[0].to_degrees(),
                p.rpy_rad[1].to_degrees(),
                p.rpy_rad[2].to_degrees(),
            ];
            for (field, v) in self.ui.rough_fields.iter_mut().zip(values) {
                *field = format!("{}", (v * 1e4).round() / 1e4);
            }
        }
    }

    pub(super) fn sync_z_field(&mut self) {
        self.ui.z_field = match self.state.settings.z.measured_m {
            Some(z) => format!("{}", (z * 1e7).round() / 1e4),
            None => String::new(),
        };
    }

    pub(super) fn remember_session(&mut self, path: &Path) {
        if let Some(c) = &mut self.config {
            c.config.last_session = Some(path.to_path_buf());
        }
        self.save_config();
    }

    /// Writes the GUI's config file in the background.
    pub(super) fn save_config(&mut self) {
        let Some((path, text)) = self.config.as_ref().map(|c| c.to_write()) else {
            return;
        };
        self.worker.run(move |_| Reply::Wrote {
            what: "settings",
            result: ConfigStore::write(&path, &text).map_err(|e| e.to_string()),
            path,
        });
    }

    /// On quit: the session goes to the autosave file, which is reopened next time.
    pub fn autosave(&mut self) {
        let session = self.to_session();
        let Some(store) = &mut self.config else {
            return;
        };
        let path = store.autosave_path();
        let _ = std::fs::create_dir_all(&store.dir);
        if write_session(&path, &session).is_ok() {
            store.config.last_session = Some(path);
            let (config_path, text) = store.to_write();
            let _ = ConfigStore::write(&config_path, &text);
        }
    }
}
