//! A simulated drive as files: both scans, the written and the true
//! trajectory (TUM), the rough pose and `drive_truth.json`; and that truth
//! read back.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{CorridorTruth, CubeTruth, DriveTruth, DriveWorld, SimDrive, TruthPlane};
use crate::geometry::{isometry_from_matrix, matrix_from_isometry, Pose};
use crate::io::{write_atomic, write_rough_pose};
use crate::scan::json::write_scan_json;
use crate::trajectory::tum::write_tum;
use crate::{Error, Result};

/// The positioning lidar's scan file in a drive directory.
pub const POSITIONING_FILE: &str = "positioning.json";
/// The acquisition lidar's scan file.
pub const ACQUISITION_FILE: &str = "acquisition.json";
/// The trajectory as a SLAM tool would give it (TUM).
pub const TRAJECTORY_FILE: &str = "trajectory.tum";
/// The true trajectory (TUM).
pub const TRAJECTORY_TRUTH_FILE: &str = "trajectory_truth.tum";
/// The rough pose.
pub const ROUGH_FILE: &str = "rough.json";
/// The truth.
pub const DRIVE_TRUTH_FILE: &str = "drive_truth.json";

/// What the clock offset means, written beside it.
const CLOCK_CONVENTION: &str = "acquisition stamps = true time + acquisition_clock_offset_s; \
     look the pose up at stamp + time_offset_s with time_offset_s = -acquisition_clock_offset_s; \
     trajectory, positioning stamps and pass times are on the true clock";

#[derive(Serialize, Deserialize)]
struct DriveTruthFile {
    /// Rows of the 4×4 homogeneous matrix.
    positioning_from_acquisition: [[f64; 4]; 4],
    xyz: [f64; 3],
    rpy: [f64; 3],
    rough: [[f64; 4]; 4],
    acquisition_clock_offset_s: f64,
    #[serde(default)]
    clock_convention: String,
    world: DriveWorld,
    planes: Vec<TruthPlane>,
    cube: Option<CubeFile>,
    corridor: Option<CorridorTruth>,
}

#[derive(Serialize, Deserialize)]
struct CubeFile {
    world_from_cube: [[f64; 4]; 4],
    side_m: f64,
}

/// `drive_truth.json` text.
pub fn drive_truth_to_json(truth: &DriveTruth) -> String {
    let pose = Pose::from_isometry(&truth.positioning_from_acquisition);
    let file = DriveTruthFile {
        positioning_from_acquisition: matrix_from_isometry(&truth.positioning_from_acquisition),
        xyz: pose.xyz_m,
        rpy: pose.rpy_rad,
        rough: matrix_from_isometry(&truth.rough),
        acquisition_clock_offset_s: truth.acquisition_clock_offset_s,
        clock_convention: CLOCK_CONVENTION.into(),
        world: truth.world,
        planes: truth.planes.clone(),
        cube: truth.cube.map(|c| CubeFile {
            world_from_cube: matrix_from_isometry(&c.world_from_cube),
            side_m: c.side_m,
        }),
        corridor: truth.corridor,
    };
    // Numbers, strings and nulls only: serialising cannot fail.
    serde_json::to_string_pretty(&file).unwrap_or_default()
}

/// Writes the drive into `dir` (created as needed): `positioning.json`,
/// `acquisition.json`, `trajectory.tum`, `trajectory_truth.tum`,
/// `rough.json` and `drive_truth.json`, each atomically.
pub fn write_drive_dir(dir: &Path, drive: &SimDrive) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_scan_json(&dir.join(POSITIONING_FILE), &drive.positioning)?;
    write_scan_json(&dir.join(ACQUISITION_FILE), &drive.acquisition)?;
    write_tum(&dir.join(TRAJECTORY_FILE), &drive.trajectory)?;
    write_tum(&dir.join(TRAJECTORY_TRUTH_FILE), &drive.trajectory_truth)?;
    write_rough_pose(&dir.join(ROUGH_FILE), &drive.truth.rough)?;
    write_atomic(
        &dir.join(DRIVE_TRUTH_FILE),
        drive_truth_to_json(&drive.truth).as_bytes(),
    )
}

/// Reads `drive_truth.json`; errors name the file.
pub fn read_drive_truth(path: &Path) -> Result<DriveTruth> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file: DriveTruthFile = serde_json::from_str(&text)
        .map_err(|e| Error::format(path, format!("invalid drive truth JSON: {e}")))?;
    let matrix = |rows: &[[f64; 4]; 4], what: &str| {
        isometry_from_matrix(rows).map_err(|m| Error::format(path, format!("{what}: {m}")))
    };
    let cube = match &file.cube {
        Some(c) => Some(CubeTruth {
            world_from_cube: matrix(&c.world_from_cube, "cube.world_from_cube")?,
            side_m: c.side_m,
        }),
        None => None,
    };
    for plane in &file.planes {
        if plane.passes.len() != plane.pass_hits.len() {
            return Err(Error::format(
                path,
                format!(
                    "plane {:?}: passes and pass_hits differ in length",
                    plane.name
                ),
            ));
        }
    }
    Ok(DriveTruth {
        positioning_from_acquisition: matrix(
            &file.positioning_from_acquisition,
            "positioning_from_acquisition",
        )?,
        rough: matrix(&file.rough, "rough")?,
        acquisition_clock_offset_s: file.acquisition_clock_offset_s,
        world: file.world,
        planes: file.planes,
        cube,
        corridor: file.corridor,
    })
}
