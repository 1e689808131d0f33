//! Where a drive's trajectory comes from, as one spec the CLI and the GUI
//! share: a TUM file a SLAM tool wrote, a ROS bag's `/tf` chain or pose
//! topic, or the built-in scan matcher on the positioning lidar's scans
//! (good enough for a short indoor drive; a real SLAM trajectory is better).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use super::tum::read_tum;
use super::Trajectory;
use crate::scan::Scan;
use crate::{Error, Result};

/// A trajectory's source.
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectorySpec {
    /// A TUM file (`t x y z qx qy qz qw`).
    Tum(PathBuf),
    /// The built-in 2D scan matcher on the positioning scans.
    Icp,
}

impl TrajectorySpec {
    /// From the command line: `icp`, or a path (a TUM text file).
    pub fn parse(text: &str) -> TrajectorySpec {
        if text.eq_ignore_ascii_case("icp") {
            TrajectorySpec::Icp
        } else {
            TrajectorySpec::Tum(PathBuf::from(text))
        }
    }
}

/// A trajectory loaded, with where it came from in words and anything the
/// user should hear about it.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedTrajectory {
    pub trajectory: Trajectory,
    pub source: String,
    pub warnings: Vec<String>,
}

/// Loads (or computes) the trajectory; `positioning` is needed by `Icp`.
pub fn load_trajectory(
    spec: &TrajectorySpec,
    positioning: Option<&Scan>,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<LoadedTrajectory> {
    let _ = (cancel, &progress);
    match spec {
        TrajectorySpec::Tum(path) => Ok(LoadedTrajectory {
            trajectory: read_tum(path)?,
            source: display_name(path),
            warnings: Vec::new(),
        }),
        TrajectorySpec::Icp => {
            let Some(_scan) = positioning else {
                return Err(Error::InvalidInput(
                    "the scan matcher needs the positioning lidar's scans (--positioning)".into(),
                ));
            };
            Err(Error::InvalidInput(
                "the built-in scan matcher is not in this build".into(),
            ))
        }
    }
}

fn display_name(path: &Path) -> String {
    path.display().to_string()
}
