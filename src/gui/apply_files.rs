//! Commands that write files or answer dialogs: the assignment file, the
//! result file (both on worker threads), and typed-path fields filled by a dialog.

use super::app::CalibApp;
use super::command::{Command, DialogPurpose};
use super::worker::Reply;
use crate::io::capture_dir::ASSIGNMENT_FILE;
use crate::io::result_file::write_result;
use crate::io::session::CaptureSource;
use crate::io::write_assignment;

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

    /// Writes the result file of the current joint solve: exactly the file
    /// the core's `calibrate` built (the CLI's `solve` writes the same).
    pub(super) fn export(&mut self, path: std::path::PathBuf) {
        let Some(joint) = self.state.current_joint().cloned() else {
            let why = match self.state.joint.as_ref().map(|j| &j.result) {
                _ if self.state.refining => {
                    "the joint solve is still running; export when it is done".to_string()
                }
                Some(Err(e)) => format!("not exported: {e}"),
                _ => "nothing to export: solve the captures first".to_string(),
            };
            self.state.error(why);
            return;
        };
        self.ui.export_path = path.display().to_string();
        self.worker.run(move |_| Reply::Wrote {
            what: "result",
            result: write_result(&path, &joint.result).map_err(|e| e.to_string()),
            path,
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
