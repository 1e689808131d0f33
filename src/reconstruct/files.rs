//! A drive from files, as the CLI and the GUI name it: the acquisition
//! scans, optionally the positioning scans, the trajectory's source and the
//! calibration's result file; loaded and analysed by one function.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use super::candidates::read_candidates;
use super::drive::{analyse_drive, DriveData, DriveReport, DriveSettings};
use crate::bag::import::{read_window, Control, TopicPair};
use crate::bag::open_bag;
use crate::io::read_scan_file;
use crate::scan::Scan;
use crate::trajectory::spec::{load_trajectory, TrajectorySpec};
use crate::Result;

/// The files of a drive.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveFiles {
    /// The acquisition scans (a scan file), or with `bag_topics` a ROS bag.
    pub acquisition: PathBuf,
    /// The positioning scans (a scan file), read only for the scan matcher
    /// (`TrajectorySpec::Icp`); unused with `bag_topics`.
    pub positioning: Option<PathBuf>,
    pub trajectory: TrajectorySpec,
    pub calibration: PathBuf,
    /// Read both lidars' scans from these LaserScan topics of the bag at `acquisition`.
    pub bag_topics: Option<TopicPair>,
}

/// Every frame of both topics of a bag (the whole drive).
fn scans_from_bag(
    path: &std::path::Path,
    topics: &TopicPair,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<(Scan, Scan)> {
    let mut bag = open_bag(path)?;
    let mut control = Control::new(|f| progress("reading the bag's scans", f), cancel);
    let read = read_window(
        bag.as_mut(),
        topics,
        (0, u64::MAX),
        usize::MAX,
        &mut control,
    )?;
    Ok((read.capture.positioning, read.capture.acquisition))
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
    let (acquisition, positioning) = match &files.bag_topics {
        Some(topics) => {
            let (p, a) = scans_from_bag(&files.acquisition, topics, cancel, progress)?;
            (a, Some(p))
        }
        // The positioning scans only feed the scan matcher: an hour of
        // LMS111 at 50 Hz is some 800 MB, not read when a trajectory is given.
        None => (
            read_scan_file(&files.acquisition)?,
            match files.trajectory {
                TrajectorySpec::Icp => files
                    .positioning
                    .as_ref()
                    .map(|p| read_scan_file(p))
                    .transpose()?,
                _ => None,
            },
        ),
    };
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
