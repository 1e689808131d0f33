//! Commands that write files or answer dialogs: the assignment file, the
//! result file (both on worker threads), and typed-path fields filled by a dialog.

use super::app::CalibApp;
use super::command::{Command, DialogPurpose};
use super::export::solved_outcomes;
use super::worker::Reply;
use crate::io::capture_dir::ASSIGNMENT_FILE;
use crate::io::result_file::{result_file, result_file_full, with_refinement, write_result};
use crate::io::session::CaptureSource;
use crate::io::write_assignment;
use crate::pipeline::combine;
use crate::refine::RefineMode;

impl CalibApp {
    pub(super) fn save_assignment(&mut self) {
        let Some(c) = self.state.shown() else { return };
        let (Some(loaded), Some(assignment)) = (c.loaded.clone(), c.draft.complete()) else {
            self.state
                .error("assign all five roles before saving the assignment");
            return;
        };
        if let Some(issue) = c.issues.iter().find(|i| i.is_blocking()) {
            let text = format!("not saved: {issue}");
            self.state.error(text);
            return;
        }
        let path = loaded.dir.join(ASSIGNMENT_FILE);
        self.worker.run(move |_| Reply::Wrote {
            what: "assignment",
            result: write_assignment(&path, &assignment).map_err(|e| e.to_string()),
            path,
        });
    }

    pub(super) fn export(&mut self, path: std::path::PathBuf) {
        let Some(rough) = self.state.rough else {
            self.state.error("nothing to export: no rough pose");
            return;
        };
        let outcomes = solved_outcomes(&self.state);
        let joint = self.state.current_joint().cloned();
        let full = self.state.settings.mode == RefineMode::Full6Dof;
        if full && joint.is_none() {
            self.state
                .error("nothing to export: the 6-DoF refinement has not succeeded");
            return;
        }
        if !full && outcomes.is_empty() {
            self.state.error("nothing to export: solve a capture first");
            return;
        }
        let settings = self.state.pipeline_settings(None);
        let rough_file = self.state.rough_file.clone();
        let excluded = self.state.excluded_numbers();
        self.ui.export_path = path.display().to_string();
        self.worker.run(move |_| {
            let result = match joint {
                // The refined result: the calibration holds the used
                // placements only, so `used` is all of them.
                Some(j) => {
                    let file = match &j.calibration {
                        Some(calibration) => {
                            let file =
                                result_file(calibration, &rough, rough_file.as_deref(), &settings);
                            let used: Vec<usize> = (0..calibration.placements.len()).collect();
                            with_refinement(file, calibration, &j.refinement, &used, &excluded)
                        }
                        None => {
                            let pairs: Vec<_> =
                                j.analyses.iter().map(|(d, a)| (d.as_path(), a)).collect();
                            result_file_full(
                                &pairs,
                                &j.refinement,
                                &rough,
                                rough_file.as_deref(),
                                &settings,
                                &excluded,
                            )
                        }
                    };
                    write_result(&path, &file)
                }
                None => combine(outcomes).and_then(|calibration| {
                    let file = result_file(&calibration, &rough, rough_file.as_deref(), &settings);
                    write_result(&path, &file)
                }),
            };
            Reply::Wrote {
                what: "result",
                result: result.map_err(|e| e.to_string()),
                path,
            }
        });
    }

    /// Fills the typed path field a dialog answered for, and acts on it.
    pub(super) fn dialog_answered(&mut self, purpose: DialogPurpose, path: std::path::PathBuf) {
        let text = path.display().to_string();
        let command = match purpose {
            DialogPurpose::CaptureDir => {
                self.ui.capture_path = text;
                Some(Command::LoadCapture(CaptureSource::Dir { dir: path }))
            }
            DialogPurpose::PositioningFile => {
                self.ui.positioning_path = text;
                None
            }
            DialogPurpose::AcquisitionFile => {
                self.ui.acquisition_path = text;
                None
            }
            DialogPurpose::RoughFile => {
                self.ui.rough_path = text;
                Some(Command::LoadRoughFile(path))
            }
            DialogPurpose::OpenSession => {
                self.ui.session_path = text;
                Some(Command::LoadSession(path))
            }
            DialogPurpose::SaveSession => {
                self.ui.session_path = text;
                Some(Command::SaveSession(path))
            }
            DialogPurpose::ExportResult => {
                self.ui.export_path = text;
                Some(Command::ExportResult(path))
            }
        };
        if let Some(command) = command {
            self.push(command);
        }
    }
}
