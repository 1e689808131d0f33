//! The target points as point clouds (PLY, PCD): every placement's face
//! points in the positioning frame, under the rough pose and under the result.

use nalgebra::{Isometry3, Point3};

use super::{convention_lines, num, ExportFormat, ExportPlacement, Frames};
use crate::assign::Role;
use crate::geometry::isometry_from_matrix;
use crate::io::result_file::ResultFile;
use crate::scan::SensorRole;
use crate::{Error, Result};

/// Which pose a point was mapped with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloudState {
    /// Under the rough pose (`result.rough`): state 0.
    Before,
    /// Under the result (`positioning_from_acquisition`): state 1.
    After,
}

impl CloudState {
    /// The `state` field's value.
    pub fn id(self) -> u8 {
        match self {
            CloudState::Before => 0,
            CloudState::After => 1,
        }
    }
}

/// One point of the exported cloud.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudPoint {
    /// In the positioning (parent) frame (m).
    pub xyz: [f64; 3],
    pub face: Role,
    /// 1-based placement number.
    pub placement: usize,
    pub state: CloudState,
}

/// The `face` field's value: H_A 0, H_B 1, L_A 2, L_B 3, L_C 4.
pub fn face_id(role: Role) -> u8 {
    match role {
        Role::HA => 0,
        Role::HB => 1,
        Role::LA => 2,
        Role::LB => 3,
        Role::LC => 4,
    }
}

/// The cloud: for each state (before, then after), each placement and each
/// face, its points in the positioning frame. Acquisition points `(x, y)`
/// are `(x, y, 0)` in the acquisition frame mapped by the state's pose;
/// positioning points (H_A, H_B) are `(x, y, 0)` in both states.
pub fn build_cloud(result: &ResultFile, placements: &[ExportPlacement]) -> Result<Vec<CloudPoint>> {
    let pose = |rows: &[[f64; 4]; 4], what: &str| -> Result<Isometry3<f64>> {
        isometry_from_matrix(rows).map_err(|e| {
            Error::InvalidInput(format!("the result's {what} is not a rigid transform: {e}"))
        })
    };
    let states = [
        (
            CloudState::Before,
            pose(&result.rough.matrix, "rough pose")?,
        ),
        (
            CloudState::After,
            pose(
                &result.positioning_from_acquisition,
                "positioning_from_acquisition",
            )?,
        ),
    ];
    let mut points = Vec::new();
    for (state, m) in &states {
        for p in placements {
            for role in Role::ALL {
                for q in p.faces.get(role) {
                    let local = Point3::new(q.x, q.y, 0.0);
                    let v = match role.sensor() {
                        SensorRole::Positioning => local,
                        SensorRole::Acquisition => m * local,
                    };
                    points.push(CloudPoint {
                        xyz: [v.x, v.y, v.z],
                        face: role,
                        placement: p.number,
                        state: *state,
                    });
                }
            }
        }
    }
    Ok(points)
}

/// The lines describing the cloud's fields (after the convention).
fn cloud_lines(result: &ResultFile, format: ExportFormat, frames: &Frames) -> Vec<String> {
    let mut lines = convention_lines(result, format, frames);
    lines.extend([
        format!(
            "Points: the target's face points in the parent frame {} (m).",
            frames.parent
        ),
        "Acquisition points (x, y) are (x, y, 0) in the child frame, mapped by the pose of their state.".into(),
        "state: 0 = before (the rough pose), 1 = after (the calibration result).".into(),
        "face: 0 = H_A, 1 = H_B (positioning lidar, the same in both states), 2 = L_A, 3 = L_B, 4 = L_C (acquisition lidar).".into(),
        "placement: 1-based number in the result's inputs.captures order.".into(),
    ]);
    lines
}

fn data_line(p: &CloudPoint) -> String {
    format!(
        "{} {} {} {} {} {}\n",
        num(p.xyz[0]),
        num(p.xyz[1]),
        num(p.xyz[2]),
        face_id(p.face),
        p.placement,
        p.state.id()
    )
}

/// ASCII PLY: `x y z` (double), `face` (uchar), `placement` (uint), `state` (uchar).
pub fn ply(result: &ResultFile, frames: &Frames, points: &[CloudPoint]) -> String {
    let mut out = String::from("ply\nformat ascii 1.0\n");
    for line in cloud_lines(result, ExportFormat::Ply, frames) {
        out.push_str(&format!("comment {line}\n"));
    }
    out.push_str(&format!(
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
property uchar face\nproperty uint placement\nproperty uchar state\nend_header\n",
        points.len()
    ));
    for p in points {
        out.push_str(&data_line(p));
    }
    out
}

/// ASCII PCD v0.7 with the same fields.
pub fn pcd(result: &ResultFile, frames: &Frames, points: &[CloudPoint]) -> String {
    let mut out = String::from("# .PCD v0.7 - Point Cloud Data file format\n");
    for line in cloud_lines(result, ExportFormat::Pcd, frames) {
        out.push_str(&format!("# {line}\n"));
    }
    let n = points.len();
    out.push_str(&format!(
        "VERSION 0.7\nFIELDS x y z face placement state\nSIZE 8 8 8 1 4 1\nTYPE F F F U U U\n\
COUNT 1 1 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA ascii\n"
    ));
    for p in points {
        out.push_str(&data_line(p));
    }
    out
}
