//! The model's drive check: applying [`DriveCommand`]s and the drive jobs'
//! replies. Jobs call the core's `reconstruct::files::analyse_drive_files`
//! (the CLI's `reconstruct` does too) on a worker thread, report their stage
//! and progress, and stop when cancelled.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use super::reply::{DriveReply, ModelReply};
use super::Model;
use crate::gui::command::DriveCommand;
use crate::reconstruct::drive::{cut_section, DriveSettings, SectionRequest};
use crate::reconstruct::export::write_cloud;
use crate::reconstruct::files::{analyse_drive_files, DriveOutcome};

/// What a running drive job does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveJobKind {
    Run,
    Cut,
    Export,
}

/// A drive job under way.
#[derive(Debug, Clone)]
pub struct DriveJob {
    pub kind: DriveJobKind,
    pub generation: u64,
    pub stage: String,
    pub fraction: f64,
    pub cancel: Arc<AtomicBool>,
}

/// What the drive window shows.
#[derive(Debug, Clone, Default)]
pub struct DriveState {
    pub generation: u64,
    pub job: Option<DriveJob>,
    /// The last drive analysed (its data, both reconstructions, the report).
    pub outcome: Option<Arc<DriveOutcome>>,
    /// The settings it was analysed with.
    pub settings: Option<DriveSettings>,
    pub error: Option<String>,
    /// The last thing done, in words ("wrote cloud.ply").
    pub message: Option<String>,
}

impl DriveState {
    pub fn running(&self) -> bool {
        self.job.is_some()
    }
}

impl Model {
    fn start_drive_job(
        &mut self,
        kind: DriveJobKind,
        job: impl FnOnce(&(dyn Fn(&str, f64) + Sync), &AtomicBool) -> DriveReply + Send + 'static,
    ) {
        let drive = &mut self.state.drive;
        if let Some(old) = &drive.job {
            old.cancel.store(true, Ordering::Relaxed);
        }
        drive.generation += 1;
        let generation = drive.generation;
        let cancel = Arc::new(AtomicBool::new(false));
        drive.job = Some(DriveJob {
            kind,
            generation,
            stage: "starting".into(),
            fraction: 0.0,
            cancel: cancel.clone(),
        });
        drive.error = None;
        self.worker.run(
            "the drive check",
            move |progress| {
                let last = Mutex::new((String::new(), -1i64));
                let report = |stage: &str, f: f64| {
                    let pct = (f * 100.0) as i64;
                    if let Ok(mut last) = last.lock() {
                        if pct != last.1 || stage != last.0 {
                            *last = (stage.to_string(), pct);
                            progress.send(ModelReply::Drive {
                                generation,
                                reply: DriveReply::Progress(stage.to_string(), f),
                            });
                        }
                    }
                };
                ModelReply::Drive {
                    generation,
                    reply: job(&report, &cancel),
                }
            },
            move |error| ModelReply::Drive {
                generation,
                reply: DriveReply::Failed(error),
            },
        );
    }

    pub(super) fn apply_drive(&mut self, command: DriveCommand) {
        match command {
            DriveCommand::Run { files, settings } => {
                let (files, settings) = (*files, *settings);
                self.state.drive.settings = Some(settings.clone());
                self.state.drive.message = None;
                self.start_drive_job(DriveJobKind::Run, move |progress, cancel| {
                    DriveReply::Done(
                        analyse_drive_files(&files, &settings, Some(cancel), progress)
                            .map(Arc::new)
                            .map_err(|e| e.to_string()),
                    )
                });
            }
            DriveCommand::Cut {
                distance_m,
                half_width_m,
            } => {
                let Some(outcome) = self.state.drive.outcome.clone() else {
                    self.state.error("reconstruct a drive first");
                    return;
                };
                let mut settings = self
                    .state
                    .drive
                    .settings
                    .as_ref()
                    .map(|s| s.reconstruct)
                    .unwrap_or_default();
                settings.time_offset_s = outcome.report.time_offset_s;
                let req = SectionRequest {
                    distance_m,
                    half_width_m,
                };
                self.start_drive_job(DriveJobKind::Cut, move |progress, _| {
                    let n = outcome.report.candidates.len().max(1);
                    let cuts = outcome
                        .report
                        .candidates
                        .iter()
                        .enumerate()
                        .map(|(k, c)| {
                            progress("cutting the section", k as f64 / n as f64);
                            cut_section(&outcome.data, &c.candidate, &settings, &req)
                        })
                        .collect();
                    DriveReply::Cut(cuts)
                });
            }
            DriveCommand::ExportCloud { index, path } => {
                let Some(outcome) = self.state.drive.outcome.clone() else {
                    self.state.error("reconstruct a drive first");
                    return;
                };
                self.start_drive_job(DriveJobKind::Export, move |_, _| {
                    let Some(c) = outcome.report.candidates.get(index) else {
                        return DriveReply::Exported(Err("no such reconstruction".into()));
                    };
                    let comment = format!(
                        "dual-lidar-calib drive check, {} extrinsic",
                        c.candidate.label
                    );
                    DriveReply::Exported(
                        write_cloud(&path, &c.cloud, &comment)
                            .map(|()| {
                                format!("wrote {} ({} points)", path.display(), c.cloud.len())
                            })
                            .map_err(|e| e.to_string()),
                    )
                });
            }
            DriveCommand::Cancel => {
                if let Some(job) = &self.state.drive.job {
                    job.cancel.store(true, Ordering::Relaxed);
                }
            }
        }
    }

    pub(super) fn handle_drive(&mut self, generation: u64, reply: DriveReply) {
        let drive = &mut self.state.drive;
        if generation != drive.generation {
            return; // an older job's late reply
        }
        match reply {
            DriveReply::Progress(stage, f) => {
                if let Some(job) = &mut drive.job {
                    job.stage = stage;
                    job.fraction = f;
                }
            }
            DriveReply::Done(result) => {
                drive.job = None;
                match result {
                    Ok(outcome) => drive.outcome = Some(outcome),
                    Err(e) => drive.error = Some(e),
                }
            }
            DriveReply::Cut(cuts) => {
                drive.job = None;
                if let Some(outcome) = &mut drive.outcome {
                    let outcome = Arc::make_mut(outcome);
                    for (c, cut) in outcome.report.candidates.iter_mut().zip(cuts) {
                        c.section = cut;
                    }
                }
            }
            DriveReply::Exported(result) => {
                drive.job = None;
                match result {
                    Ok(text) => drive.message = Some(text),
                    Err(e) => drive.error = Some(e),
                }
            }
            DriveReply::Failed(e) => {
                drive.job = None;
                drive.error = Some(e);
            }
        }
    }
}
