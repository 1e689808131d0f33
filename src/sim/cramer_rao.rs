//! The Cramér–Rao bound of the extrinsic for a simulated (or planned) set of
//! placements: the inverse Fisher information of the joint refinement's
//! measurement model (`refine::Problem`) at the true state, with the
//! noise-free range of every labelled beam and the per-beam standard
//! deviation of its mean over the frames.
//!
//! The simulator's target frame is the refinement's (`refine/model.rs`):
//! origin at the vertex on face C, face A the plane `y = 0` (normal `+e2`),
//! face B `x = 0` (`+e1`), face C `z = 0` (`+e3`), the normals toward the
//! lidars; `world_from_target` is `positioning_from_target`.

use nalgebra::{Isometry3, Matrix6};

use super::{SensorModel, SimCapture, Simulation, RANGE_RESOLUTION_M};
use crate::assign::Role;
use crate::refine::{
    free_slots, pose_vector, predicted_range, Face, Observation, Problem, RefineMode, Slot, State,
    TargetShape,
};
use crate::scan::SensorRole;
use crate::{Error, Result};

/// Smallest eigenvalue of the information, relative to the largest, that
/// still counts as determined.
const RELATIVE_RANK_LIMIT: f64 = 1e-12;

/// The labelled beams of one placement: where the target stood and, per
/// lidar, the bearing (rad, own frame) and face of every beam on the target.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamSet {
    /// The target pose (`world_from_target` in the simulator).
    pub positioning_from_target: Isometry3<f64>,
    pub positioning: Vec<(f64, Face)>,
    pub acquisition: Vec<(f64, Face)>,
}

impl BeamSet {
    /// From per-beam role labels of both lidars (`None`: not on the target).
    pub fn from_labels(
        positioning_from_target: Isometry3<f64>,
        positioning_model: &SensorModel,
        positioning: &[Option<Role>],
        acquisition_model: &SensorModel,
        acquisition: &[Option<Role>],
    ) -> BeamSet {
        let beams = |model: &SensorModel, labels: &[Option<Role>]| -> Vec<(f64, Face)> {
            labels
                .iter()
                .enumerate()
                .filter_map(|(i, l)| Some((model.bearing_rad(i), face_of(*l.as_ref()?))))
                .collect()
        };
        BeamSet {
            positioning_from_target,
            positioning: beams(positioning_model, positioning),
            acquisition: beams(acquisition_model, acquisition),
        }
    }

    /// Beams on the target, both lidars.
    pub fn len(&self) -> usize {
        self.positioning.len() + self.acquisition.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The bound on the extrinsic `[x, y, z, roll, pitch, yaw]` (m, rad).
#[derive(Debug, Clone, PartialEq)]
pub struct CramerRao {
    /// Bound covariance (6x6; zero rows and columns for held axes).
    pub covariance: Matrix6<f64>,
    /// Per-axis bound standard deviation; `None` for a held axis.
    pub sigma: [Option<f64>; 6],
    /// Which axes are estimated in this mode.
    pub estimated: [bool; 6],
    pub mode: RefineMode,
    /// Whether the target's three face angles were free.
    pub shape: bool,
    /// Observations (averaged beams) the bound is built from.
    pub observations: usize,
    /// Placements.
    pub placements: usize,
}

impl CramerRao {
    /// The largest per-axis bound `(axis, sigma)`, comparing metres and
    /// radians 1:1 (1 mm ↔ 1 mrad).
    pub fn largest(&self) -> Option<(usize, f64)> {
        self.sigma
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|s| (i, s)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

fn face_of(role: Role) -> Face {
    match role {
        Role::HA | Role::LA => Face::A,
        Role::HB | Role::LB => Face::B,
        Role::LC => Face::C,
    }
}

/// The per-frame range noise of a simulated sensor (m): its Gaussian sigma
/// and the variance of the 1 mm rounding, `sqrt(σ² + q²/12)` (0.03 % more
/// than σ for the paper's lidars).
pub fn effective_sigma_m(model: &SensorModel) -> f64 {
    (model.sigma_m.powi(2) + RANGE_RESOLUTION_M.powi(2) / 12.0).sqrt()
}

/// The labelled beams of a simulated capture (truth labels, true target pose).
pub fn labelled_beams(sim: &Simulation, capture: &SimCapture) -> BeamSet {
    BeamSet::from_labels(
        capture.world_from_target,
        &sim.positioning,
        &capture.positioning_faces,
        &sim.acquisition,
        &capture.acquisition_faces,
    )
}

/// The bound for placements `beams` around the extrinsic
/// `positioning_from_acquisition` (the truth), each beam's mean over
/// `frames` frames with per-frame noise `sigma_m = [positioning,
/// acquisition]` (m). The free parameters are those of the refinement in
/// `mode` (`refine::free_slots`), the target shape free when `shape`. The
/// Fisher information is `JᵀJ` of the normalised range residuals at the true
/// state with the noise-free ranges; its inverse's extrinsic block is the bound.
pub fn bound_from_beams(
    positioning_from_acquisition: &Isometry3<f64>,
    beams: &[BeamSet],
    sigma_m: [f64; 2],
    frames: usize,
    mode: RefineMode,
    shape: bool,
) -> Result<CramerRao> {
    if beams.is_empty() || frames == 0 {
        return Err(Error::InvalidInput(
            "the Cramér–Rao bound needs a placement and a frame".into(),
        ));
    }
    if !sigma_m.iter().all(|s| s.is_finite() && *s > 0.0) {
        return Err(Error::InvalidInput(format!(
            "the Cramér–Rao bound needs positive range noise, got {sigma_m:?}"
        )));
    }
    let normals = TargetShape::default().normals();
    let scale = 1.0 / (frames as f64).sqrt();
    let mut observations = Vec::new();
    for (j, set) in beams.iter().enumerate() {
        for (sensor, list, pose, sigma) in [
            (
                SensorRole::Positioning,
                &set.positioning,
                Isometry3::identity(),
                sigma_m[0],
            ),
            (
                SensorRole::Acquisition,
                &set.acquisition,
                *positioning_from_acquisition,
                sigma_m[1],
            ),
        ] {
            for &(bearing_rad, face) in list {
                let range = predicted_range(
                    &pose,
                    &set.positioning_from_target,
                    &normals,
                    face,
                    bearing_rad,
                );
                let Some(range_m) = range.filter(|r| r.is_finite() && *r > 0.0) else {
                    continue;
                };
                observations.push(Observation {
                    placement: j,
                    sensor,
                    face,
                    bearing_rad,
                    range_m,
                    sigma_m: sigma * scale,
                });
            }
        }
    }
    let state = State {
        extrinsic: pose_vector(positioning_from_acquisition),
        targets: beams
            .iter()
            .map(|b| pose_vector(&b.positioning_from_target))
            .collect(),
        shape: [0.0; 3],
    };
    let problem = Problem {
        observations,
        free: free_slots(mode, beams.len(), shape),
        loss_scale: 3.0,
    };
    let information = problem
        .normal_equations(&state, false, f64::INFINITY)
        .h;
    // A direction with (relatively) no information is not determined: its
    // finite-difference round-off would otherwise pass for a huge bound.
    let eigenvalues = information.clone().symmetric_eigenvalues();
    let max_eig = eigenvalues.iter().copied().fold(0.0, f64::max);
    let min_eig = eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    let inverse = (min_eig > RELATIVE_RANK_LIMIT * max_eig)
        .then(|| information.clone().try_inverse())
        .flatten()
        .filter(|m| m.iter().all(|v| v.is_finite()))
        .ok_or_else(|| {
            Error::Rejected(format!(
                "the Fisher information is singular: {} placement(s) do not determine every free parameter in {mode:?} mode{}",
                beams.len(),
                if shape { " with the target shape free" } else { "" }
            ))
        })?;
    let mut covariance = Matrix6::zeros();
    let mut estimated = [false; 6];
    let cols: Vec<(usize, usize)> = problem
        .free
        .iter()
        .enumerate()
        .filter_map(|(k, s)| match s {
            Slot::Extrinsic(i) => Some((k, *i)),
            _ => None,
        })
        .collect();
    for &(k, i) in &cols {
        estimated[i] = true;
        for &(l, m) in &cols {
            covariance[(i, m)] = inverse[(k, l)];
        }
    }
    let sigma = std::array::from_fn(|i| estimated[i].then(|| covariance[(i, i)].max(0.0).sqrt()));
    Ok(CramerRao {
        covariance,
        sigma,
        estimated,
        mode,
        shape,
        observations: problem.observations.len(),
        placements: beams.len(),
    })
}

/// The Cramér–Rao bound of a simulation's extrinsic: every labelled beam of
/// every capture (truth labels), noise-free ranges at the true poses, the
/// sensor models' noise (with the 1 mm rounding, `effective_sigma_m`) over
/// `frames` frames, the free parameters of the refinement in `mode` (shape
/// free when `shape`).
pub fn cramer_rao_bound(
    sim: &Simulation,
    frames: usize,
    mode: RefineMode,
    shape: bool,
) -> Result<CramerRao> {
    let beams: Vec<BeamSet> = sim
        .captures
        .iter()
        .map(|c| labelled_beams(sim, c))
        .collect();
    bound_from_beams(
        &sim.positioning_from_acquisition,
        &beams,
        [
            effective_sigma_m(&sim.positioning),
            effective_sigma_m(&sim.acquisition),
        ],
        frames,
        mode,
        shape,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{paper_placements, simulate, SimConfig};

    fn paper(frames: usize) -> Simulation {
        simulate(&SimConfig {
            frames,
            noise: false,
            target_placements: Some(paper_placements()),
            ..SimConfig::paper()
        })
        .unwrap()
    }

    #[test]
    fn noise_free_ranges_are_the_cast_ones() {
        // The model's predicted range at the truth is the ray-cast range.
        let sim = paper(1);
        let normals = TargetShape::default().normals();
        for cap in &sim.captures {
            let frame = &cap.capture.acquisition.frames[0];
            for (i, label) in cap.acquisition_faces.iter().enumerate() {
                let Some(role) = label else { continue };
                let r = predicted_range(
                    &sim.positioning_from_acquisition,
                    &cap.world_from_target,
                    &normals,
                    face_of(*role),
                    frame.bearing_rad(i),
                )
                .unwrap();
                assert!((r - frame.ranges_m[i]).abs() < 1e-9, "{r} vs {}", frame.ranges_m[i]);
            }
        }
    }

    #[test]
    fn bound_shrinks_with_frames_and_holds_z_in_level_mode() {
        let sim = paper(1);
        let one = cramer_rao_bound(&sim, 1, RefineMode::Level, false).unwrap();
        let hundred = cramer_rao_bound(&sim, 100, RefineMode::Level, false).unwrap();
        assert!(one.sigma[2].is_none() && !one.estimated[2]);
        for i in [0, 1, 3, 4, 5] {
            let ratio = one.sigma[i].unwrap() / hundred.sigma[i].unwrap();
            assert!((ratio - 10.0).abs() < 1e-6, "axis {i}: {ratio}");
        }
        // A free shape only widens the bound.
        let shaped = cramer_rao_bound(&sim, 1, RefineMode::Level, true).unwrap();
        for i in [0, 1, 3, 4, 5] {
            assert!(shaped.sigma[i].unwrap() >= one.sigma[i].unwrap() * (1.0 - 1e-9));
        }
        let (axis, largest) = one.largest().unwrap();
        assert!(one.sigma.iter().flatten().all(|s| *s <= largest));
        assert!(axis != 2);
    }

    #[test]
    fn level_target_cannot_pin_z_in_6dof_mode() {
        let sim = paper(1);
        assert!(cramer_rao_bound(&sim, 20, RefineMode::Full6Dof, false).is_err());
    }
}
