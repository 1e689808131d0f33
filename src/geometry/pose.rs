//! `Pose`: position (m) and REP-103 roll/pitch/yaw (rad), `R = Rz(yaw) Ry(pitch) Rx(roll)`.

use nalgebra::{Isometry3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid pose as a technician writes it down.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Translation in metres.
    pub xyz_m: [f64; 3],
    /// Roll, pitch, yaw in radians (REP-103, `R = Rz(yaw) Ry(pitch) Rx(roll)`).
    pub rpy_rad: [f64; 3],
}

impl Pose {
    pub fn new(xyz_m: [f64; 3], rpy_rad: [f64; 3]) -> Self {
        Pose { xyz_m, rpy_rad }
    }

    /// The rotation `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn rotation(&self) -> Rotation3<f64> {
        let [roll, pitch, yaw] = self.rpy_rad;
        Rotation3::from_euler_angles(roll, pitch, yaw)
    }

    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rotation = UnitQuaternion::from_rotation_matrix(&self.rotation());
        Isometry3::from_parts(Translation3::from(Vector3::from(self.xyz_m)), rotation)
    }

    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        let (roll, pitch, yaw) = iso.rotation.euler_angles();
        let t = iso.translation.vector;
        Pose {
            xyz_m: [t.x, t.y, t.z],
            rpy_rad: [roll, pitch, yaw],
        }
    }

    /// `[x, y, z, roll, pitch, yaw]` (m, rad).
    pub fn to_vector(&self) -> [f64; 6] {
        let ([x, y, z], [r, p, w]) = (self.xyz_m, self.rpy_rad);
        [x, y, z, r, p, w]
    }

    /// Quaternion as `[x, y, z, w]` (the ROS order).
    pub fn quaternion_xyzw(&self) -> [f64; 4] {
        let q = self.to_isometry().rotation;
        [q.i, q.j, q.k, q.w]
    }
}

/// Row-major 4x4 of an isometry.
pub fn matrix_from_isometry(iso: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let m = iso.to_homogeneous();
    let mut rows = [[0.0; 4]; 4];
    for (r, row) in rows.iter_mut().enumerate() {
        for (c, value) in row.iter_mut().enumerate() {
            *value = m[(r, c)];
        }
    }
    rows
}

/// A row-major 4x4 as an isometry. The rotation block is projected onto the
/// nearest rotation; fails when it is far from one (not a rigid transform).
pub fn isometry_from_matrix(rows: &[[f64; 4]; 4]) -> Result<Isometry3<f64>, String> {
    let m = Matrix4::from_fn(|r, c| rows[r][c]);
    if m.iter().any(|v| !v.is_finite()) {
        return Err("matrix has a non-finite entry".into());
    }
    let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if (bottom[0].abs() + bottom[1].abs() + bottom[2].abs()) > 1e-9
        || (bottom[3] - 1.0).abs() > 1e-9
    {
        return Err("matrix bottom row must be [0, 0, 0, 1]".into());
    }
    let block = m.fixed_view::<3, 3>(0, 0).into_owned();
    let rotation = super::nearest_rotation(&block);
    let deviation = (rotation.matrix() - block).norm();
    if deviation > 1e-3 {
        return Err(format!(
            "matrix rotation block is not a rotation (off by {deviation:.2e})"
        ));
    }
    let t = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_is_rz_ry_rx() {
        let pose = Pose::new([0.0; 3], [0.1, 0.2, 0.3]);
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), 0.2)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1);
        assert!((pose.rotation().matrix() - expected.matrix()).norm() < 1e-12);
    }

    #[test]
    fn positive_pitch_turns_x_down() {
        let pose = Pose::new([0.0; 3], [0.0, 0.5, 0.0]);
        let x = pose.rotation() * Vector3::x();
        assert!(x.z < 0.0);
    }

    #[test]
    fn pose_round_trips_through_isometry_and_matrix() {
        let pose = Pose::new([-0.33, 0.01, 0.95], [0.01, 0.52, -0.02]);
        let iso = pose.to_isometry();
        let back = Pose::from_isometry(&isometry_from_matrix(&matrix_from_isometry(&iso)).unwrap());
        for i in 0..3 {
            assert!((back.xyz_m[i] - pose.xyz_m[i]).abs() < 1e-12);
            assert!((back.rpy_rad[i] - pose.rpy_rad[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn non_rigid_matrix_is_refused() {
        let mut rows = matrix_from_isometry(&Isometry3::identity());
        rows[0][0] = 2.0;
        assert!(isometry_from_matrix(&rows).is_err());
    }
}
