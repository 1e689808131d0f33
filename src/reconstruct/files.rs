//! A drive from files, as the CLI and the GUI name it: the acquisition
//! scans, optionally the positioning scans, the trajectory's source and the
//! calibration's result file; loaded and analysed by one function.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use super::candidates::read_candidates;
use super::drive::{analyse_drive, DriveData, DriveReport, DriveSettings};
use crate::io::read_scan_file;
use crate::trajectory::spec::{load_trajectory, TrajectorySpec};
use crate::Result;

/// The files of a drive.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveFiles {
    pub acquisition: PathBuf,
    pub positioning: Option<PathBuf>,
    pub trajectory: TrajectorySpec,
    pub calibration: PathBuf,
}

/// A drive loaded and analysed.
#[derive(Debug, Clone)]
pub struct DriveOutcome {
    pub data: DriveData,
    /// Poses in the trajectory, and what its loader had to say.
    pub trajectory_warnings: Vec<String>,
    pub report: DriveReport,
}

/// Loads the drive's files and runs `analyse_drive` (rough, then calibrated).
/// `progress` gets a stage in words and its fraction done.
pub fn analyse_drive_files(
    files: &DriveFiles,
    settings: &DriveSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<DriveOutcome> {
    progress("reading the scans", 0.0);
    let acquisition = read_scan_file(&files.acquisition)?;
    let positioning = files
        .positioning
        .as_ref()
        .map(|p| read_scan_file(p))
        .transpose()?;
    let candidates = read_candidates(&files.calibration)?;
    let loaded = load_trajectory(&files.trajectory, positioning.as_ref(), cancel, &mut |f| {
        progress("loading the trajectory", f)
    })?;
    let data = DriveData {
        acquisition,
        trajectory: loaded.trajectory,
        trajectory_source: loaded.source,
    };
    let report = analyse_drive(&data, &candidates, settings, cancel, progress)?;
    Ok(DriveOutcome {
        data,
        trajectory_warnings: loaded.warnings,
        report,
    })
}
