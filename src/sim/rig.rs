//! The rig's true and rough `positioning_from_acquisition`: the paper's values
//! or random ones.

use nalgebra::Isometry3;
use rand::RngExt;

use crate::geometry::Pose;

/// The paper's simulated rig (method.md, REP-103): x −0.33 m, y 0, z 0.95 m,
/// pitch exactly 30° (π/6; the paper prints 0.5236 rad; the scan plane turned
/// down), roll = yaw = 0.
pub fn paper_truth_pose() -> Pose {
    Pose::new([-0.33, 0.0, 0.95], [0.0, std::f64::consts::FRAC_PI_6, 0.0])
}

/// The fixed error of the paper mode's rough pose, added per axis to the
/// truth: dx +20 mm, dy −15 mm, dz +10 mm, droll +1°, dpitch −1.5°, dyaw +1°.
pub fn paper_rough_error() -> Pose {
    Pose::new(
        [0.020, -0.015, 0.010],
        [
            1.0_f64.to_radians(),
            (-1.5_f64).to_radians(),
            1.0_f64.to_radians(),
        ],
    )
}

/// Bound of the random rough pose's error per translation axis (m).
pub const ROUGH_TRANSLATION_ERROR_M: f64 = 0.030;
/// Bound of the random rough pose's error per rotation axis (rad, 2°).
pub const ROUGH_ROTATION_ERROR_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// `base` with `error` added per axis (xyz and roll/pitch/yaw).
pub fn perturbed(base: &Isometry3<f64>, error: &Pose) -> Isometry3<f64> {
    let p = Pose::from_isometry(base);
    let add = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    Pose::new(add(p.xyz_m, error.xyz_m), add(p.rpy_rad, error.rpy_rad)).to_isometry()
}

/// A random rig: x in [−0.5, −0.15] m, y in [−0.1, 0.1] m, z in [0.7, 1.1] m,
/// pitch in [20°, 40°], roll and yaw within ±3°.
pub fn random_truth<R: rand::Rng + ?Sized>(rng: &mut R) -> Isometry3<f64> {
    let deg = std::f64::consts::PI / 180.0;
    let x = rng.random_range(-0.5..=-0.15);
    let y = rng.random_range(-0.1..=0.1);
    let z = rng.random_range(0.7..=1.1);
    let roll = rng.random_range(-3.0 * deg..=3.0 * deg);
    let pitch = rng.random_range(20.0 * deg..=40.0 * deg);
    let yaw = rng.random_range(-3.0 * deg..=3.0 * deg);
    Pose::new([x, y, z], [roll, pitch, yaw]).to_isometry()
}

/// A random rough error: uniform within ±30 mm and ±2° per axis.
pub fn random_rough_error<R: rand::Rng + ?Sized>(rng: &mut R) -> Pose {
    let t = ROUGH_TRANSLATION_ERROR_M;
    let r = ROUGH_ROTATION_ERROR_RAD;
    let mut xyz = [0.0; 3];
    let mut rpy = [0.0; 3];
    for v in &mut xyz {
        *v = rng.random_range(-t..=t);
    }
    for v in &mut rpy {
        *v = rng.random_range(-r..=r);
    }
    Pose::new(xyz, rpy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_rough_pose_is_off_by_the_documented_error() {
        let truth = paper_truth_pose().to_isometry();
        let rough = Pose::from_isometry(&perturbed(&truth, &paper_rough_error()));
        assert!((rough.xyz_m[0] - (-0.31)).abs() < 1e-12);
        assert!((rough.xyz_m[1] - (-0.015)).abs() < 1e-12);
        assert!((rough.xyz_m[2] - 0.96).abs() < 1e-12);
        assert!((rough.rpy_rad[1] - (30.0_f64.to_radians() - 1.5_f64.to_radians())).abs() < 1e-12);
    }
}
