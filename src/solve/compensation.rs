//! The compensation `M_com` that takes the acquisition lidar's view of the
//! target onto the positioning lidar's: `M = M_com · M0`.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::geometry::nearest_rotation;

/// How the relative height is fixed (it is not observable from this target).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ZPolicy {
    /// Keep the rough pose's z.
    #[default]
    Rough,
    /// Use a measured z (m).
    Measured(f64),
}

impl ZPolicy {
    /// `"rough"` or `"measured"`, as written in the result file.
    pub fn source_name(&self) -> &'static str {
        match self {
            ZPolicy::Rough => "rough",
            ZPolicy::Measured(_) => "measured",
        }
    }
}

/// The rotation taking `from` normals onto `to` normals (nearest rotation
/// to `Σ to_i from_iᵀ`, which is `N · N'ᵀ` for exact frames).
pub fn rotation_between_frames(
    from: &[Unit<Vector3<f64>>; 3],
    to: &[Unit<Vector3<f64>>; 3],
) -> nalgebra::Rotation3<f64> {
    let mut m = Matrix3::zeros();
    for (f, t) in from.iter().zip(to.iter()) {
        m += t.into_inner() * f.transpose();
    }
    nearest_rotation(&m)
}

/// `M_com` from the acquisition frame `(normals', vertex')` (in the
/// positioning frame under `rough`) onto the positioning target: rotation
/// of the normals, then the translation putting the rotated vertex on the
/// vertical edge through `edge_xy`; z set by `z_policy`.
pub fn compensation(
    acquisition_normals: &[Unit<Vector3<f64>>; 3],
    acquisition_vertex: &Point3<f64>,
    positioning_normals: &[Unit<Vector3<f64>>; 3],
    edge_xy: &nalgebra::Point2<f64>,
    rough: &Isometry3<f64>,
    z_policy: ZPolicy,
) -> Isometry3<f64> {
    let r_com = rotation_between_frames(acquisition_normals, positioning_normals);
    let rotated_vertex = r_com * acquisition_vertex;
    let rotated_rough_t = r_com * rough.translation.vector;
    let z_target = match z_policy {
        ZPolicy::Rough => rough.translation.vector.z,
        ZPolicy::Measured(z) => z,
    };
    let t_com = Vector3::new(
        edge_xy.x - rotated_vertex.x,
        edge_xy.y - rotated_vertex.y,
        z_target - rotated_rough_t.z,
    );
    Isometry3::from_parts(
        Translation3::from(t_com),
        UnitQuaternion::from_rotation_matrix(&r_com),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    #[test]
    fn exact_frames_recover_the_true_pose() {
        let truth =
            crate::geometry::Pose::new([-0.33, 0.02, 0.95], [0.01, 0.52, -0.03]).to_isometry();
        let rough = crate::geometry::Pose::new([-0.30, 0.0, 0.96], [0.0, 0.50, 0.0]).to_isometry();
        // Target in P frame: vertex (2.5, 0.1, -0.3), normals rotated by 30° yaw.
        let yaw = nalgebra::Rotation3::from_euler_angles(0.0, 0.0, 0.5);
        let p_normals = [
            Unit::new_normalize(yaw * -Vector3::y()),
            Unit::new_normalize(yaw * -Vector3::x()),
            Vector3::z_axis(),
        ];
        let vertex = Point3::new(2.5, 0.1, -0.3);
        // What A sees (in its own frame), mapped through the rough pose.
        let rough_from_true = rough * truth.inverse();
        let a_normals =
            p_normals.map(|n| Unit::new_normalize(rough_from_true.rotation * n.into_inner()));
        let a_vertex = rough_from_true * vertex;
        let m_com = compensation(
            &a_normals,
            &a_vertex,
            &p_normals,
            &Point2::new(vertex.x, vertex.y),
            &rough,
            ZPolicy::Measured(0.95),
        );
        let m = m_com * rough;
        assert!((m.to_homogeneous() - truth.to_homogeneous()).norm() < 1e-9);
    }
}
