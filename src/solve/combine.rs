//! Several placements: a plain mean of the per-placement poses with their
//! spread: the paper's combination, and the seed of the joint refinement
//! (`refine`).

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::geometry::{nearest_rotation, Pose};

/// The mean pose of several placements and the spread around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CombinedPose {
    pub positioning_from_acquisition: Isometry3<f64>,
    /// Sample standard deviation of x, y, z (m); zero for one placement.
    pub xyz_std_m: [f64; 3],
    /// Sample standard deviation of roll, pitch, yaw (rad) about the mean.
    pub rpy_std_rad: [f64; 3],
    pub n: usize,
}

/// Mean translation and chordal mean rotation (nearest rotation to the sum).
/// `None` for no poses.
pub fn combine_placements(poses: &[Isometry3<f64>]) -> Option<CombinedPose> {
    if poses.is_empty() {
        return None;
    }
    let n = poses.len() as f64;
    let t = poses
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.translation.vector)
        / n;
    let sum = poses.iter().fold(Matrix3::zeros(), |acc, p| {
        acc + p.rotation.to_rotation_matrix().into_inner()
    });
    let r = nearest_rotation(&sum);
    let mean = Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&r),
    );
    let mut xyz_var = [0.0; 3];
    let mut rpy_var = [0.0; 3];
    let mean_pose = Pose::from_isometry(&mean);
    for p in poses {
        let pose = Pose::from_isometry(p);
        for i in 0..3 {
            xyz_var[i] += (pose.xyz_m[i] - mean_pose.xyz_m[i]).powi(2);
            let d = wrap_angle(pose.rpy_rad[i] - mean_pose.rpy_rad[i]);
            rpy_var[i] += d * d;
        }
    }
    let denom = (poses.len().max(2) - 1) as f64;
    let std = |v: [f64; 3]| {
        if poses.len() < 2 {
            [0.0; 3]
        } else {
            v.map(|x| (x / denom).sqrt())
        }
    };
    Some(CombinedPose {
        positioning_from_acquisition: mean,
        xyz_std_m: std(xyz_var),
        rpy_std_rad: std(rpy_var),
        n: poses.len(),
    })
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_of_symmetric_poses_is_the_middle() {
        let a = Pose::new([0.0, 0.0, 1.0], [0.0, 0.50, 0.0]).to_isometry();
        let b = Pose::new([0.2, 0.0, 1.0], [0.0, 0.54, 0.0]).to_isometry();
        let c = combine_placements(&[a, b]).unwrap();
        let m = Pose::from_isometry(&c.positioning_from_acquisition);
        assert!((m.xyz_m[0] - 0.1).abs() < 1e-12);
        assert!((m.rpy_rad[1] - 0.52).abs() < 1e-9);
        assert!((c.xyz_std_m[0] - 0.2 / 2f64.sqrt()).abs() < 1e-9);
        assert!(combine_placements(&[]).is_none());
    }
}
