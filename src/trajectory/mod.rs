//! The positioning lidar's poses over time (issue 11, begun): a
//! `Trajectory` of stamped `world_from_positioning` poses, interpolated at
//! any stamp inside it (linear in translation, spherical in rotation) and
//! never extrapolated; `tum.rs` reads and writes the TUM format SLAM tools
//! export (`t x y z qx qy qz qw`); `bag.rs` reads one from a ROS bag's
//! pose topic or tf tree (`tf_chain.rs`), named by a `source.rs` spec;
//! `spec.rs` names any of them (TUM, bag, the scan matcher) for the front ends.

pub mod bag;
pub mod icp;
pub mod source;
pub mod spec;
pub mod tf_chain;
pub mod tum;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// Stamped poses of the positioning lidar in the world, stamps increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    stamps_s: Vec<f64>,
    world_from_positioning: Vec<Isometry3<f64>>,
}

impl Trajectory {
    /// A trajectory from poses with strictly increasing, finite stamps.
    pub fn new(
        stamps_s: Vec<f64>,
        world_from_positioning: Vec<Isometry3<f64>>,
    ) -> Result<Trajectory, String> {
        if stamps_s.len() != world_from_positioning.len() {
            return Err(format!(
                "{} stamps for {} poses",
                stamps_s.len(),
                world_from_positioning.len()
            ));
        }
        if stamps_s.is_empty() {
            return Err("a trajectory needs at least one pose".into());
        }
        if let Some(k) = stamps_s.iter().position(|t| !t.is_finite()) {
            return Err(format!("pose {k}: stamp is not a finite number"));
        }
        if let Some(k) = stamps_s.windows(2).position(|w| w[1] <= w[0]) {
            return Err(format!(
                "pose {}: stamp {} is not after the one before ({}); stamps must increase",
                k + 1,
                stamps_s[k + 1],
                stamps_s[k]
            ));
        }
        Ok(Trajectory {
            stamps_s,
            world_from_positioning,
        })
    }

    pub fn len(&self) -> usize {
        self.stamps_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.stamps_s.is_empty()
    }

    pub fn stamps_s(&self) -> &[f64] {
        &self.stamps_s
    }

    pub fn poses(&self) -> &[Isometry3<f64>] {
        &self.world_from_positioning
    }

    /// First and last stamp (s).
    pub fn span_s(&self) -> (f64, f64) {
        (
            self.stamps_s.first().copied().unwrap_or(f64::NAN),
            self.stamps_s.last().copied().unwrap_or(f64::NAN),
        )
    }

    /// `world_from_positioning` at `t_s`, interpolated between the poses
    /// around it; `None` outside the trajectory (no extrapolation).
    pub fn world_from_positioning_at(&self, t_s: f64) -> Option<Isometry3<f64>> {
        let (first, last) = self.span_s();
        if !(t_s >= first && t_s <= last) {
            return None;
        }
        // The first pose after t (or the last one).
        let k = self.stamps_s.partition_point(|&s| s <= t_s);
        if k == 0 {
            return self.world_from_positioning.first().copied();
        }
        if k >= self.stamps_s.len() {
            return self.world_from_positioning.last().copied();
        }
        let (t0, t1) = (self.stamps_s[k - 1], self.stamps_s[k]);
        let (a, b) = (
            &self.world_from_positioning[k - 1],
            &self.world_from_positioning[k],
        );
        if t_s == t0 {
            return Some(*a); // a pose's own stamp gives that pose exactly
        }
        Some(interpolate(a, b, (t_s - t0) / (t1 - t0)))
    }
}

/// The pose a fraction `s` (0..=1) of the way from `a` to `b`.
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let translation = a.translation.vector.lerp(&b.translation.vector, s);
    let rotation: UnitQuaternion<f64> = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-12)
        // Opposite rotations have no unique path: take the nearer end.
        .unwrap_or(if s < 0.5 { a.rotation } else { b.rotation });
    Isometry3::from_parts(Translation3::from(translation), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn pose(x: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::new(Vector3::new(x, 0.0, 0.0), Vector3::new(0.0, 0.0, yaw))
    }

    #[test]
    fn poses_between_stamps_are_interpolated_and_none_outside() {
        let t = Trajectory::new(
            vec![0.0, 1.0, 3.0],
            vec![pose(0.0, 0.0), pose(1.0, 0.4), pose(5.0, 0.4)],
        )
        .unwrap();
        let mid = t.world_from_positioning_at(0.5).unwrap();
        assert!((mid.translation.x - 0.5).abs() < 1e-12);
        assert!((mid.rotation.angle() - 0.2).abs() < 1e-12, "half the turn");
        let later = t.world_from_positioning_at(2.0).unwrap();
        assert!((later.translation.x - 3.0).abs() < 1e-12);
        assert_eq!(t.world_from_positioning_at(3.0), Some(pose(5.0, 0.4)));
        assert_eq!(t.world_from_positioning_at(0.0), Some(pose(0.0, 0.0)));
        assert_eq!(t.world_from_positioning_at(-0.01), None);
        assert_eq!(t.world_from_positioning_at(3.01), None);
        assert_eq!(t.world_from_positioning_at(f64::NAN), None);
    }

    #[test]
    fn bad_trajectories_are_refused_in_words() {
        assert!(Trajectory::new(vec![], vec![])
            .unwrap_err()
            .contains("at least one"));
        let e = Trajectory::new(vec![0.0, 0.0], vec![pose(0.0, 0.0); 2]).unwrap_err();
        assert!(e.contains("pose 1") && e.contains("increase"), "{e}");
        assert!(Trajectory::new(vec![0.0], vec![])
            .unwrap_err()
            .contains("stamps for"));
        assert!(Trajectory::new(vec![f64::NAN], vec![pose(0.0, 0.0)])
            .unwrap_err()
            .contains("finite"));
    }
}
