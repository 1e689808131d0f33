//! The Cramér–Rao bound with the effects of a real rig: a constant range
//! offset per lidar as extra unknowns (measured range = predicted range +
//! offset of that lidar), the per-beam noise of the simulation (incidence
//! noise) and the target's true shape. The Fisher information is built
//! here from the refinement's range model (`refine::predicted_range`) with
//! its own central-difference Jacobian (the refinement's step), so it needs
//! neither offset slots in `refine::Problem` nor its state type;
//! `bound_from_beams` and `efficient_error` are built on it too.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix6, SMatrix};

use super::cramer_rao::{effective_sigma_from_m, invert, labelled_beams, BeamSet, CramerRao};
use super::Simulation;
use crate::refine::{
    free_slots, isometry, pose_vector, predicted_range, RefineMode, Slot, TargetShape,
};
use crate::scan::SensorRole;
use crate::{Error, Result};

/// Central-difference step of the Jacobian (m or rad), as the refinement's.
const STEP: f64 = 1e-6;

/// What the bound assumes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundOptions {
    /// Frames averaged per beam.
    pub frames: usize,
    /// Free parameters of the refinement in this mode (`refine::free_slots`).
    pub mode: RefineMode,
    /// The target's three face angles free.
    pub shape: bool,
    /// A constant range offset per lidar (positioning, acquisition) free.
    pub range_offsets: bool,
    /// Each beam's own per-frame noise from the simulation
    /// (`SimCapture::positioning_sigma_m`, incidence noise included) rather
    /// than the sensor model's sigma (only `cramer_rao_bound_with` uses it).
    pub per_beam_sigma: bool,
}

impl BoundOptions {
    /// `frames` frames in `mode`, shape held, offsets free, per-beam noise.
    pub fn new(frames: usize, mode: RefineMode) -> Self {
        BoundOptions {
            frames,
            mode,
            shape: false,
            range_offsets: true,
            per_beam_sigma: true,
        }
    }
}

/// The bound on the extrinsic and on the range offsets.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetBound {
    /// The extrinsic's bound (as `bound_from_beams` gives it).
    pub extrinsic: CramerRao,
    /// 1-sigma bound of the range offsets `[positioning, acquisition]` (m);
    /// `None` when they were not free.
    pub range_offset_sigma_m: Option<[f64; 2]>,
    /// Bound covariance over `[x, y, z, roll, pitch, yaw, offset_P,
    /// offset_A]`; zero rows and columns for held parameters.
    pub covariance: SMatrix<f64, 8, 8>,
}

/// A free parameter of this bound.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Param {
    Extrinsic(usize),
    Target(usize, usize),
    Shape(usize),
    /// 0 positioning, 1 acquisition.
    Offset(usize),
}

/// The state at which the information is evaluated.
#[derive(Debug, Clone)]
struct TrueState {
    extrinsic: [f64; 6],
    targets: Vec<[f64; 6]>,
    shape: [f64; 3],
}

impl TrueState {
    fn nudged(&self, param: Param, delta: f64) -> TrueState {
        let mut s = self.clone();
        match param {
            Param::Extrinsic(i) => s.extrinsic[i] += delta,
            Param::Target(j, i) => s.targets[j][i] += delta,
            Param::Shape(i) => s.shape[i] += delta,
            Param::Offset(_) => {}
        }
        s
    }

    fn predicted(
        &self,
        placement: usize,
        sensor: SensorRole,
        face: crate::refine::Face,
        bearing: f64,
    ) -> Option<f64> {
        let sensor_pose = match sensor {
            SensorRole::Positioning => Isometry3::identity(),
            SensorRole::Acquisition => isometry(&self.extrinsic),
        };
        let normals = TargetShape::from_array(self.shape).normals();
        predicted_range(
            &sensor_pose,
            &isometry(&self.targets[placement]),
            &normals,
            face,
            bearing,
        )
        .filter(|r| r.is_finite() && *r > 0.0)
    }
}

/// Per-frame noise of beam `index` of `sensor` in placement `j` (m).
pub type BeamSigma<'a> = &'a dyn Fn(usize, SensorRole, usize) -> f64;

/// Measured mean range and frame count of beam `index` of `sensor` in
/// placement `j`, if it is to be used.
pub(super) type Measured<'a> = &'a dyn Fn(usize, SensorRole, usize) -> Option<(f64, u32)>;

/// The Fisher information of the ranges at the true state, and the
/// Gauss–Newton gradient `Σ jᵢ rᵢ` of measured ranges when given.
pub(super) struct Fisher {
    params: Vec<Param>,
    pub(super) information: DMatrix<f64>,
    pub(super) gradient: DVector<f64>,
    pub(super) observations: usize,
}

impl Fisher {
    /// `(column, axis)` of the free extrinsic axes.
    pub(super) fn extrinsic_columns(&self) -> Vec<(usize, usize)> {
        self.params
            .iter()
            .enumerate()
            .filter_map(|(k, p)| match p {
                Param::Extrinsic(i) => Some((k, *i)),
                _ => None,
            })
            .collect()
    }
}

/// What the information is built for.
pub(super) struct FisherInput<'a> {
    pub(super) positioning_from_acquisition: &'a Isometry3<f64>,
    pub(super) beams: &'a [BeamSet],
    /// Per-frame noise of each beam (m), used as given.
    pub(super) sigma_m: BeamSigma<'a>,
    pub(super) measured: Option<Measured<'a>>,
    pub(super) face_angle_error_rad: [f64; 3],
    pub(super) frames: usize,
    pub(super) mode: RefineMode,
    pub(super) shape: bool,
    pub(super) range_offsets: bool,
}

/// The information (and, with `measured`, the gradient) over the free
/// parameters of the refinement in `mode` (`refine::free_slots`) plus the
/// offsets: each beam's row is the central difference of its predicted
/// range divided by its sigma (`σ / √frames`, or `/ √samples` of the
/// measured mean); beams the model cannot predict (parallel, behind) and,
/// with `measured`, beams without a measurement are left out.
pub(super) fn fisher(input: &FisherInput) -> Result<Fisher> {
    if input.beams.is_empty() || input.frames == 0 {
        return Err(Error::InvalidInput(
            "the Cramér–Rao bound needs a placement and a frame".into(),
        ));
    }
    let state = TrueState {
        extrinsic: pose_vector(input.positioning_from_acquisition),
        targets: input
            .beams
            .iter()
            .map(|b| pose_vector(&b.positioning_from_target))
            .collect(),
        shape: input.face_angle_error_rad,
    };
    let mut params: Vec<Param> = free_slots(input.mode, input.beams.len(), input.shape)
        .into_iter()
        .filter_map(|slot| match slot {
            Slot::Extrinsic(i) => Some(Param::Extrinsic(i)),
            Slot::Target(j, i) => Some(Param::Target(j, i)),
            Slot::Shape(i) => Some(Param::Shape(i)),
            #[allow(unreachable_patterns)]
            _ => None,
        })
        .collect();
    if input.range_offsets {
        params.extend([Param::Offset(0), Param::Offset(1)]);
    }
    let n = params.len();
    let mut information = DMatrix::<f64>::zeros(n, n);
    let mut gradient = DVector::<f64>::zeros(n);
    let mut row = DVector::<f64>::zeros(n);
    let mut observations = 0usize;
    for (j, set) in input.beams.iter().enumerate() {
        for (sensor, list) in [
            (SensorRole::Positioning, &set.positioning),
            (SensorRole::Acquisition, &set.acquisition),
        ] {
            let s_index = usize::from(sensor == SensorRole::Acquisition);
            for beam in list {
                let Some(predicted) = state.predicted(j, sensor, beam.face, beam.bearing_rad)
                else {
                    continue;
                };
                let (measured, samples) = match input.measured {
                    None => (predicted, input.frames as u32),
                    Some(f) => match f(j, sensor, beam.index) {
                        Some(m) => m,
                        None => continue,
                    },
                };
                let per_frame = (input.sigma_m)(j, sensor, beam.index);
                let sigma = per_frame / f64::from(samples.max(1)).sqrt();
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(Error::InvalidInput(format!(
                        "the Cramér–Rao bound needs positive range noise, got {per_frame} m for beam {} of placement {}",
                        beam.index,
                        j + 1
                    )));
                }
                for (k, param) in params.iter().enumerate() {
                    let relevant = match param {
                        Param::Extrinsic(_) => sensor == SensorRole::Acquisition,
                        Param::Target(pj, _) => *pj == j,
                        Param::Shape(_) => true,
                        Param::Offset(s) => *s == s_index,
                    };
                    row[k] = if !relevant {
                        0.0
                    } else if let Param::Offset(_) = param {
                        1.0 / sigma
                    } else {
                        let at = |d: f64| {
                            state.nudged(*param, d).predicted(
                                j,
                                sensor,
                                beam.face,
                                beam.bearing_rad,
                            )
                        };
                        match (at(STEP), at(-STEP)) {
                            (Some(p), Some(m)) => (p - m) / (2.0 * STEP) / sigma,
                            _ => 0.0,
                        }
                    };
                }
                information += &row * row.transpose();
                gradient += &row * ((measured - predicted) / sigma);
                observations += 1;
            }
        }
    }
    Ok(Fisher {
        params,
        information,
        gradient,
        observations,
    })
}

/// The bound for placements `beams` around the true extrinsic
/// `positioning_from_acquisition` and target shape `face_angle_error_rad`
/// (`refine::TargetShape` convention), each beam's mean over
/// `options.frames` frames with per-frame noise `sigma_m(j, sensor, index)`
/// (m; the 1 mm rounding is added here, as `effective_sigma_m` does), the
/// free parameters of the refinement in `options.mode` plus, with
/// `options.range_offsets`, a constant range offset per lidar.
pub fn bound_from_beams_with(
    positioning_from_acquisition: &Isometry3<f64>,
    beams: &[BeamSet],
    sigma_m: BeamSigma,
    face_angle_error_rad: [f64; 3],
    options: &BoundOptions,
) -> Result<OffsetBound> {
    let rounded = |j: usize, sensor: SensorRole, index: usize| {
        effective_sigma_from_m(sigma_m(j, sensor, index))
    };
    let f = fisher(&FisherInput {
        positioning_from_acquisition,
        beams,
        sigma_m: &rounded,
        measured: None,
        face_angle_error_rad,
        frames: options.frames,
        mode: options.mode,
        shape: options.shape,
        range_offsets: options.range_offsets,
    })?;
    offset_bound_from(&f, beams.len(), options)
}

/// The bound from the information.
pub(super) fn offset_bound_from(
    f: &Fisher,
    placements: usize,
    options: &BoundOptions,
) -> Result<OffsetBound> {
    let inverse = invert(&f.information, placements, options.mode, options.shape)?;
    let mut covariance = SMatrix::<f64, 8, 8>::zeros();
    let slot8 = |p: &Param| match p {
        Param::Extrinsic(i) => Some(*i),
        Param::Offset(s) => Some(6 + s),
        _ => None,
    };
    for (k, pk) in f.params.iter().enumerate() {
        let Some(a) = slot8(pk) else { continue };
        for (l, pl) in f.params.iter().enumerate() {
            if let Some(b) = slot8(pl) {
                covariance[(a, b)] = inverse[(k, l)];
            }
        }
    }
    let mut estimated = [false; 6];
    for (_, i) in f.extrinsic_columns() {
        estimated[i] = true;
    }
    let extrinsic_cov: Matrix6<f64> = covariance.fixed_view::<6, 6>(0, 0).into_owned();
    let sd = |i: usize| covariance[(i, i)].max(0.0).sqrt();
    Ok(OffsetBound {
        extrinsic: CramerRao {
            covariance: extrinsic_cov,
            sigma: std::array::from_fn(|i| estimated[i].then(|| sd(i))),
            estimated,
            mode: options.mode,
            shape: options.shape,
            observations: f.observations,
            placements,
        },
        range_offset_sigma_m: options.range_offsets.then(|| [sd(6), sd(7)]),
        covariance,
    })
}

/// The bound of a simulation (truth labels, true poses in `P`'s frame, the
/// target's true shape) with the options: per-beam noise from the
/// simulation when `options.per_beam_sigma`, else the sensor models' sigma.
pub fn cramer_rao_bound_with(sim: &Simulation, options: &BoundOptions) -> Result<OffsetBound> {
    let beams: Vec<BeamSet> = sim
        .captures
        .iter()
        .map(|c| labelled_beams(sim, c))
        .collect();
    let model = [sim.positioning.sigma_m, sim.acquisition.sigma_m];
    let sigma = |j: usize, sensor: SensorRole, index: usize| -> f64 {
        let s = usize::from(sensor == SensorRole::Acquisition);
        if !options.per_beam_sigma {
            return model[s];
        }
        let per_beam = sim.captures.get(j).and_then(|c| match sensor {
            SensorRole::Positioning => c.positioning_sigma_m.get(index),
            SensorRole::Acquisition => c.acquisition_sigma_m.get(index),
        });
        match per_beam {
            Some(v) if v.is_finite() && *v > 0.0 => *v,
            _ => model[s],
        }
    };
    bound_from_beams_with(
        &sim.positioning_from_acquisition,
        &beams,
        &sigma,
        sim.realism.face_angle_error_rad,
        options,
    )
}
