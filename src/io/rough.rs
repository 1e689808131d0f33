//! The rough pose file: `{"xyz": [x, y, z], "rpy": [roll, pitch, yaw]}` (m,
//! rad, REP-103) or `{"matrix": [[4 rows of 4]]}` (row-major).

use std::path::Path;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::geometry::{isometry_from_matrix, Pose};
use crate::{Error, Result};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RoughFile {
    xyz: Option<[f64; 3]>,
    rpy: Option<[f64; 3]>,
    matrix: Option<[[f64; 4]; 4]>,
}

#[derive(Serialize)]
struct RoughFileOut {
    xyz: [f64; 3],
    rpy: [f64; 3],
}

/// Parses a rough pose file's text into `positioning_from_acquisition`.
pub fn parse_rough_pose(text: &str) -> std::result::Result<Isometry3<f64>, String> {
    let file: RoughFile =
        serde_json::from_str(text).map_err(|e| format!("invalid rough pose JSON: {e}"))?;
    match (file.xyz, file.rpy, file.matrix) {
        (Some(xyz), Some(rpy), None) => {
            if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
                return Err("xyz and rpy must be finite numbers".into());
            }
            Ok(Pose::new(xyz, rpy).to_isometry())
        }
        (None, None, Some(matrix)) => isometry_from_matrix(&matrix),
        (None, None, None) => {
            Err("expected {\"xyz\": [..], \"rpy\": [..]} or {\"matrix\": [[..]]}".into())
        }
        (Some(_), None, None) | (None, Some(_), None) => {
            Err("xyz and rpy must be given together".into())
        }
        _ => Err("give either xyz and rpy, or matrix, not both".into()),
    }
}

/// Reads a rough pose file; errors name the file.
pub fn read_rough_pose(path: &Path) -> Result<Isometry3<f64>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_rough_pose(&text).map_err(|m| Error::format(path, m))
}

/// The pose as rough pose file text (`xyz`/`rpy` form).
pub fn rough_pose_to_json(pose: &Isometry3<f64>) -> String {
    let pose = Pose::from_isometry(pose);
    let out = RoughFileOut {
        xyz: pose.xyz_m,
        rpy: pose.rpy_rad,
    };
    serde_json::to_string_pretty(&out).unwrap_or_default()
}

/// Writes a rough pose file atomically.
pub fn write_rough_pose(path: &Path, pose: &Isometry3<f64>) -> Result<()> {
    crate::io::write_atomic(path, rough_pose_to_json(pose).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::matrix_from_isometry;

    #[test]
    fn both_forms_parse_to_the_same_pose() {
        let a =
            parse_rough_pose(r#"{"xyz": [-0.33, 0.0, 0.95], "rpy": [0.0, 0.5236, 0.0]}"#).unwrap();
        let m = serde_json::to_string(&serde_json::json!({ "matrix": matrix_from_isometry(&a) }))
            .unwrap();
        let b = parse_rough_pose(&m).unwrap();
        assert!((a.to_homogeneous() - b.to_homogeneous()).norm() < 1e-9);
        let c = parse_rough_pose(&rough_pose_to_json(&a)).unwrap();
        assert!((a.to_homogeneous() - c.to_homogeneous()).norm() < 1e-12);
    }

    #[test]
    fn incomplete_or_mixed_files_are_refused() {
        assert!(parse_rough_pose(r#"{"xyz": [0, 0, 0]}"#).is_err());
        assert!(parse_rough_pose(r#"{"xyz": [0, 0], "rpy": [0, 0, 0]}"#).is_err());
        assert!(parse_rough_pose(r#"{"pose": 1}"#).is_err());
        assert!(parse_rough_pose("{").is_err());
    }
}
