//! The Cramér–Rao bound of the extrinsic for a simulated (or planned) set of
//! placements: the inverse Fisher information of the joint refinement's
//! measurement model (`refine::Problem`) at the true state, with the
//! noise-free range of every labelled beam and the per-beam standard
//! deviation of its mean over the frames.
//!
//! The simulator's target frame is the refinement's (`refine/model.rs`):
//! origin at the vertex on face C, face A the plane `y = 0` (normal `+e2`),
//! face B `x = 0` (`+e1`), face C `z = 0` (`+e3`), the normals toward the
//! lidars; a capture's `positioning_from_target` is the target pose (its
//! `world_from_target` too, unless `Realism` tilts `P`).

use nalgebra::{DMatrix, Isometry3, Matrix6};

use super::cramer_rao_offsets::{fisher, offset_bound_from, BoundOptions, FisherInput};
use super::{SensorModel, SimCapture, Simulation, RANGE_RESOLUTION_M};
use crate::assign::Role;
use crate::refine::{Face, RefineMode};
use crate::scan::{AveragedScan, SensorRole};
use crate::{Error, Result};

/// Smallest eigenvalue of the information, relative to the largest, that
/// still counts as determined.
const RELATIVE_RANK_LIMIT: f64 = 1e-12;

/// One beam on the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    /// Index in the scan.
    pub index: usize,
    /// Bearing in the lidar's own frame (rad).
    pub bearing_rad: f64,
    pub face: Face,
}

/// The labelled beams of one placement: where the target stood and, per
/// lidar, every beam on the target.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamSet {
    /// The target pose (`world_from_target` in the simulator).
    pub positioning_from_target: Isometry3<f64>,
    pub positioning: Vec<Beam>,
    pub acquisition: Vec<Beam>,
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
        let beams = |model: &SensorModel, labels: &[Option<Role>]| -> Vec<Beam> {
            labels
                .iter()
                .enumerate()
                .filter_map(|(index, l)| {
                    Some(Beam {
                        index,
                        bearing_rad: model.bearing_rad(index),
                        face: face_of(*l.as_ref()?),
                    })
                })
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
    effective_sigma_from_m(model.sigma_m)
}

/// A per-frame Gaussian range noise `sigma_m` (m) with the variance of the
/// 1 mm rounding added: `sqrt(σ² + q²/12)`.
pub fn effective_sigma_from_m(sigma_m: f64) -> f64 {
    (sigma_m.powi(2) + RANGE_RESOLUTION_M.powi(2) / 12.0).sqrt()
}

/// The labelled beams of a simulated capture (truth labels, true target pose).
pub fn labelled_beams(sim: &Simulation, capture: &SimCapture) -> BeamSet {
    BeamSet::from_labels(
        capture.positioning_from_target,
        &sim.positioning,
        &capture.positioning_faces,
        &sim.acquisition,
        &capture.acquisition_faces,
    )
}

/// The inverse of the information, refused when some direction is not determined.
pub(super) fn invert(
    information: &DMatrix<f64>,
    placements: usize,
    mode: RefineMode,
    shape: bool,
) -> Result<DMatrix<f64>> {
    // A direction with (relatively) no information is not determined: its
    // finite-difference round-off would otherwise pass for a huge bound.
    let eigenvalues = information.clone().symmetric_eigenvalues();
    let max_eig = eigenvalues.iter().copied().fold(0.0, f64::max);
    let min_eig = eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    (min_eig > RELATIVE_RANK_LIMIT * max_eig)
        .then(|| information.clone().try_inverse())
        .flatten()
        .filter(|m| m.iter().all(|v| v.is_finite()))
        .ok_or_else(|| {
            Error::Rejected(format!(
                "the Fisher information is singular: {placements} placement(s) do not determine every free parameter in {mode:?} mode{}",
                if shape { " with the target shape free" } else { "" }
            ))
        })
}

/// The bound for placements `beams` around the extrinsic
/// `positioning_from_acquisition` (the truth), each beam's mean over
/// `frames` frames with per-frame noise `sigma_m = [positioning,
/// acquisition]` (m). The free parameters are those of the refinement in
/// `mode` (`refine::free_slots`), the target shape free when `shape`. The
/// Fisher information is `JᵀJ` of the normalised range residuals at the true
/// state with the noise-free ranges (`cramer_rao_offsets::fisher`, square
/// target); its inverse's extrinsic block is the bound.
pub fn bound_from_beams(
    positioning_from_acquisition: &Isometry3<f64>,
    beams: &[BeamSet],
    sigma_m: [f64; 2],
    frames: usize,
    mode: RefineMode,
    shape: bool,
) -> Result<CramerRao> {
    check_sigmas(sigma_m)?;
    let sigma = |_: usize, sensor: SensorRole, _: usize| sigma_m[sensor_index(sensor)];
    let f = fisher(&FisherInput {
        positioning_from_acquisition,
        beams,
        sigma_m: &sigma,
        measured: None,
        face_angle_error_rad: [0.0; 3],
        frames,
        mode,
        shape,
        range_offsets: false,
    })?;
    let options = BoundOptions {
        shape,
        range_offsets: false,
        per_beam_sigma: false,
        ..BoundOptions::new(frames, mode)
    };
    Ok(offset_bound_from(&f, beams.len(), &options)?.extrinsic)
}

fn sensor_index(sensor: SensorRole) -> usize {
    usize::from(sensor == SensorRole::Acquisition)
}

fn check_sigmas(sigma_m: [f64; 2]) -> Result<()> {
    if sigma_m.iter().all(|s| s.is_finite() && *s > 0.0) {
        Ok(())
    } else {
        Err(Error::InvalidInput(format!(
            "the Cramér–Rao bound needs positive range noise, got {sigma_m:?}"
        )))
    }
}

/// The error of the efficient estimator on a noisy simulation: one
/// Gauss–Newton step from the true state over the truth-labelled beams'
/// measured means (each beam's mean over its valid frames), with the known
/// noise. It is linear in the noise, so its covariance is the bound itself
/// (`cramer_rao_bound`): paired with an estimator's error on the same run it
/// is a control variate that takes most of the sampling noise out of a
/// Monte-Carlo RMSE / bound ratio. `[x, y, z, roll, pitch, yaw]`, zero for
/// held axes. The model is the refinement's (square target, no offsets).
pub fn efficient_error(sim: &Simulation, mode: RefineMode, shape: bool) -> Result<[f64; 6]> {
    let beams: Vec<BeamSet> = sim
        .captures
        .iter()
        .map(|c| labelled_beams(sim, c))
        .collect();
    let averaged: Vec<[AveragedScan; 2]> = sim
        .captures
        .iter()
        .map(|c| {
            [
                AveragedScan::from_scan(&c.capture.positioning),
                AveragedScan::from_scan(&c.capture.acquisition),
            ]
        })
        .collect();
    let measured = |j: usize, sensor: SensorRole, beam: usize| -> Option<(f64, u32)> {
        let scan = &averaged.get(j)?[sensor_index(sensor)];
        let r = *scan.mean_ranges_m.get(beam)?;
        r.is_finite().then(|| (r, scan.samples[beam]))
    };
    let frames = sim
        .captures
        .first()
        .map_or(1, |c| c.capture.positioning.frames.len());
    let sigma_m = model_sigmas_m(sim);
    check_sigmas(sigma_m)?;
    let sigma = |_: usize, sensor: SensorRole, _: usize| sigma_m[sensor_index(sensor)];
    let f = fisher(&FisherInput {
        positioning_from_acquisition: &sim.positioning_from_acquisition,
        beams: &beams,
        sigma_m: &sigma,
        measured: Some(&measured),
        face_angle_error_rad: [0.0; 3],
        frames,
        mode,
        shape,
        range_offsets: false,
    })?;
    let inverse = invert(&f.information, beams.len(), mode, shape)?;
    let step = inverse * &f.gradient;
    let mut error = [0.0; 6];
    for (k, i) in f.extrinsic_columns() {
        error[i] = step[k];
    }
    Ok(error)
}

/// The sensor models' per-frame noise `[positioning, acquisition]` (m).
fn model_sigmas_m(sim: &Simulation) -> [f64; 2] {
    [
        effective_sigma_m(&sim.positioning),
        effective_sigma_m(&sim.acquisition),
    ]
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
        model_sigmas_m(sim),
        frames,
        mode,
        shape,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::refine::{predicted_range, TargetShape};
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
                assert!(
                    (r - frame.ranges_m[i]).abs() < 1e-9,
                    "{r} vs {}",
                    frame.ranges_m[i]
                );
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
