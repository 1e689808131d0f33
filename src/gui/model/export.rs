//! Writing the current result: the result file, and the robot-stack
//! exports (the CLI's `export`), each on a worker.

use std::path::PathBuf;

use super::reply::ModelReply;
use super::Model;
use crate::io::result_file::write_result;

impl Model {
    /// Writes the result file of the current joint solve: exactly the file
    /// the core's `calibrate` built (the CLI's `solve` writes the same).
    pub(super) fn export(&mut self, path: PathBuf) {
        let s = &mut self.state;
        let Some(joint) = s.current_joint().cloned() else {
            let why = match s.joint.as_ref().map(|j| &j.result) {
                _ if s.joint_job.running => {
                    "the joint solve is still running; export when it is done".to_string()
                }
                Some(Err(e)) if s.joint.as_ref().is_some_and(|j| j.current) => {
                    format!("not exported: {e}")
                }
                _ => "nothing to export: solve the captures first".to_string(),
            };
            s.error(why);
            return;
        };
        let generation = s.joint_job.generation;
        let p = path.clone();
        self.worker.run(
            "writing the result",
            move |_| ModelReply::ResultWritten {
                generation,
                result: write_result(&path, &joint.result).map_err(|e| e.to_string()),
                path,
            },
            move |error| ModelReply::ResultWritten {
                generation,
                path: p.clone(),
                result: Err(error),
            },
        );
    }

    /// Writes the current result as `format` through the core's export (the
    /// CLI's `export`): point clouds and the report read the captures the
    /// result names.
    pub(super) fn export_as(&mut self, format: crate::export::ExportFormat, path: PathBuf) {
        let s = &mut self.state;
        let Some(joint) = s.current_joint().cloned() else {
            s.error("nothing to export: solve the captures first");
            return;
        };
        let frames = s.export_frames.clone();
        let p = path.clone();
        self.worker.run(
            "exporting",
            move |_| {
                let result = &joint.result;
                let placements = format
                    .uses_captures()
                    .then(|| crate::export::ExportPlacements::load(result, None));
                let written = crate::export::write_export(
                    result,
                    format,
                    &frames,
                    placements.as_ref(),
                    &path,
                )
                .map(|()| placements.map(|p| p.missing).unwrap_or_default())
                .map_err(|e| e.to_string());
                ModelReply::Exported {
                    format,
                    path,
                    result: written,
                }
            },
            move |error| ModelReply::Exported {
                format,
                path: p.clone(),
                result: Err(error),
            },
        );
    }
}
