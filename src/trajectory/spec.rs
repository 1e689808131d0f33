//! Where a drive's trajectory comes from, as one spec the CLI and the GUI
//! share: a TUM file a SLAM tool wrote, a ROS bag's `/tf` chain or pose
//! topic, or the built-in scan matcher on the positioning lidar's scans
//! (good enough for a short indoor drive; a real SLAM trajectory is better).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use super::bag::{trajectory_from_bag, Control};
use super::icp::{trajectory_from_scans, IcpSettings};
use super::source::TrajectorySource;
use super::tum::read_tum;
use super::Trajectory;
use crate::scan::Scan;
use crate::{Error, Result};

/// A trajectory's source.
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectorySpec {
    /// A TUM file (`t x y z qx qy qz qw`).
    Tum(PathBuf),
    /// A ROS bag's pose topic or tf chain.
    Bag {
        path: PathBuf,
        source: TrajectorySource,
    },
    /// The built-in 2D scan matcher on the positioning scans.
    Icp,
}

/// Whether `path` looks like a ROS bag (a file by its extension, or a rosbag2 directory).
pub fn looks_like_bag(path: &Path) -> bool {
    path.is_dir()
        || path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "bag" | "mcap" | "db3"))
}

impl TrajectorySpec {
    /// From the command line: `icp`, a TUM file, or a bag with its pose source
    /// (`tf:WORLD:FRAME` or `topic:/NAME`).
    pub fn parse(
        text: &str,
        pose_source: Option<&str>,
    ) -> std::result::Result<TrajectorySpec, String> {
        if text.eq_ignore_ascii_case("icp") {
            return Ok(TrajectorySpec::Icp);
        }
        let path = PathBuf::from(text);
        match pose_source {
            Some(s) => Ok(TrajectorySpec::Bag {
                path,
                source: TrajectorySource::parse(s)?,
            }),
            None if looks_like_bag(&path) => Err(format!(
                "{text} is a ROS bag: say which poses to read with --pose-source \
                 tf:WORLD_FRAME:LIDAR_FRAME or topic:/odom"
            )),
            None => Ok(TrajectorySpec::Tum(path)),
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
    match spec {
        TrajectorySpec::Tum(path) => Ok(LoadedTrajectory {
            trajectory: read_tum(path)?,
            source: path.display().to_string(),
            warnings: Vec::new(),
        }),
        TrajectorySpec::Bag { path, source } => {
            let mut control = Control::new(progress, cancel);
            let read = trajectory_from_bag(path, source, &mut control)?;
            let chain = if read.frames_chain.is_empty() {
                String::new()
            } else {
                format!(", chain {}", read.frames_chain.join(" → "))
            };
            Ok(LoadedTrajectory {
                trajectory: read.trajectory,
                source: format!("{} {source}{chain}", path.display()),
                warnings: read.warnings,
            })
        }
        TrajectorySpec::Icp => {
            let Some(scan) = positioning else {
                return Err(Error::InvalidInput(
                    "the built-in scan matcher needs the positioning lidar's scans".into(),
                ));
            };
            let matched = trajectory_from_scans(
                &scan.frames,
                &IcpSettings::default(),
                &mut |done, total| {
                    progress(done as f64 / total.max(1) as f64);
                    !cancel.is_some_and(|c| c.load(Ordering::Relaxed))
                },
            )?;
            let mut warnings = matched.warnings;
            warnings.push(
                "the trajectory comes from the built-in scan matcher (world = the first scan's \
                 pose): good enough for a short indoor drive; a SLAM trajectory is better"
                    .into(),
            );
            Ok(LoadedTrajectory {
                trajectory: matched.trajectory,
                source: "the built-in scan matcher on the positioning scans".into(),
                warnings,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_from_the_command_line() {
        assert_eq!(TrajectorySpec::parse("ICP", None), Ok(TrajectorySpec::Icp));
        assert_eq!(
            TrajectorySpec::parse("run/trajectory.tum", None),
            Ok(TrajectorySpec::Tum("run/trajectory.tum".into()))
        );
        let e = TrajectorySpec::parse("drive.mcap", None).unwrap_err();
        assert!(e.contains("--pose-source"), "{e}");
        assert!(matches!(
            TrajectorySpec::parse("drive.bag", Some("tf:map:laser")),
            Ok(TrajectorySpec::Bag { .. })
        ));
        assert!(TrajectorySpec::parse("drive.bag", Some("nonsense")).is_err());
    }
}
