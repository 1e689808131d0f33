//! The error of an estimated pose against the truth, component by component.

use nalgebra::Isometry3;

use super::Pose;

/// Pose error of an estimate: `[x, y, z, roll, pitch, yaw]` (m, rad), as the
/// difference of the components of the estimate and the truth (angles
/// wrapped into [-π, π)).
pub fn pose_error(estimate: &Isometry3<f64>, truth: &Isometry3<f64>) -> [f64; 6] {
    let e = Pose::from_isometry(estimate);
    let t = Pose::from_isometry(truth);
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    [
        e.xyz_m[0] - t.xyz_m[0],
        e.xyz_m[1] - t.xyz_m[1],
        e.xyz_m[2] - t.xyz_m[2],
        wrap(e.rpy_rad[0] - t.rpy_rad[0]),
        wrap(e.rpy_rad[1] - t.rpy_rad[1]),
        wrap(e.rpy_rad[2] - t.rpy_rad[2]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_of_components_with_wrapped_angles() {
        let truth = Pose::new([1.0, 2.0, 0.5], [0.0, 0.0, 3.1]).to_isometry();
        let estimate = Pose::new([1.01, 1.98, 0.5], [0.0, 0.0, -3.1]).to_isometry();
        let err = pose_error(&estimate, &truth);
        assert!((err[0] - 0.01).abs() < 1e-12, "{err:?}");
        assert!((err[1] + 0.02).abs() < 1e-12, "{err:?}");
        assert!(err[2].abs() < 1e-12, "{err:?}");
        // -3.1 - 3.1 = -6.2 wraps to 2π - 6.2 ≈ 0.083.
        let yaw = std::f64::consts::TAU - 6.2;
        assert!((err[5] - yaw).abs() < 1e-9, "{err:?}");
        assert_eq!(pose_error(&truth, &truth), [0.0; 6]);
    }
}
