//! The crispness as one unknown is moved: each axis of the extrinsic
//! perturbed around a value, or the acquisition clock's offset. A good
//! calibration sits at the minimum of every curve; the curvature there says
//! how well the drive alone determines that axis (σ = √(2·W₀ / (N·W''))
//! for a mean squared residual W over N points, as for any least-squares
//! cost), an independent check of the calibration's reported sigma.
//! Every point of a curve is a whole reconstruction; they run in parallel.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

use nalgebra::Isometry3;

use super::quality::{MIN_VOXEL_POINTS, PATCH_EXTENT};
use super::{reconstruct, ReconstructSettings, Reconstruction, VoxelKey};
use crate::geometry::Pose;
use crate::scan::ScanFrame;
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// What a curve moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SweepAxis {
    X,
    Y,
    Z,
    Roll,
    Pitch,
    Yaw,
    /// The acquisition clock's offset (s).
    TimeOffset,
}

impl SweepAxis {
    pub const EXTRINSIC: [SweepAxis; 6] = [
        SweepAxis::X,
        SweepAxis::Y,
        SweepAxis::Z,
        SweepAxis::Roll,
        SweepAxis::Pitch,
        SweepAxis::Yaw,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SweepAxis::X => "x",
            SweepAxis::Y => "y",
            SweepAxis::Z => "z",
            SweepAxis::Roll => "roll",
            SweepAxis::Pitch => "pitch",
            SweepAxis::Yaw => "yaw",
            SweepAxis::TimeOffset => "time offset",
        }
    }

    /// Metres, radians or seconds.
    pub fn is_rotation(self) -> bool {
        matches!(self, SweepAxis::Roll | SweepAxis::Pitch | SweepAxis::Yaw)
    }

    /// The extrinsic with `delta` added to this axis (xyz / roll-pitch-yaw,
    /// as the calibration reports them); the time offset leaves it alone.
    pub fn perturbed(self, extrinsic: &Isometry3<f64>, delta: f64) -> Isometry3<f64> {
        let mut pose = Pose::from_isometry(extrinsic);
        match self {
            SweepAxis::X => pose.xyz_m[0] += delta,
            SweepAxis::Y => pose.xyz_m[1] += delta,
            SweepAxis::Z => pose.xyz_m[2] += delta,
            SweepAxis::Roll => pose.rpy_rad[0] += delta,
            SweepAxis::Pitch => pose.rpy_rad[1] += delta,
            SweepAxis::Yaw => pose.rpy_rad[2] += delta,
            SweepAxis::TimeOffset => {}
        }
        pose.to_isometry()
    }
}

/// One reconstruction of a curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// The perturbation (m, rad or s) from the curve's centre.
    pub delta: f64,
    /// Mean squared distance of a point to its voxel's plane (m²).
    pub residual_m2: f64,
    /// Mean plane variance (m²).
    pub mean_plane_variance_m2: f64,
    pub points: u64,
}

/// A parabola fitted to a curve's points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveFit {
    /// Where the minimum lies, from the curve's centre (m, rad or s).
    pub minimum_at: f64,
    /// Second derivative of the residual there (m² per unit²).
    pub curvature: f64,
    /// 1σ of the axis from the drive alone (m, rad or s).
    pub sigma: f64,
}

/// The crispness along one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub axis: SweepAxis,
    pub points: Vec<CurvePoint>,
    /// `None` when the curve has no clear minimum inside its range: the
    /// drive does not determine this axis.
    pub fit: Option<CurveFit>,
}

/// Sweep ranges: ±`translation_m`, ±`rotation_rad`, in `steps` points per curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepSteps {
    pub translation_m: f64,
    pub rotation_rad: f64,
    pub steps: usize,
}

impl Default for SweepSteps {
    fn default() -> Self {
        SweepSteps {
            translation_m: 0.02,
            rotation_rad: 1f64.to_radians(),
            steps: 9,
        }
    }
}

/// Offsets from −half to +half in `steps` points (at least 3).
pub fn symmetric(half: f64, steps: usize) -> Vec<f64> {
    let steps = steps.max(3);
    (0..steps)
        .map(|k| -half + 2.0 * half * k as f64 / (steps - 1) as f64)
        .collect()
}

/// What every reconstruction of a sweep shares.
pub struct SweepInput<'a> {
    pub frames: &'a [ScanFrame],
    pub trajectory: &'a Trajectory,
    pub positioning_from_acquisition: Isometry3<f64>,
    pub settings: ReconstructSettings,
}

/// The voxels a sweep measures: thin patches of surface in the reconstruction
/// at the sweep's centre (edges, corners and single scan lines left out).
/// The grid is fixed in the world, so every perturbation is measured over
/// the same places, and voxels passing in and out of a test cannot move the minimum.
pub fn reference_voxels(r: &Reconstruction) -> std::collections::HashSet<VoxelKey> {
    let extent = PATCH_EXTENT * r.settings().voxel_m;
    r.voxels()
        .filter(|(_, m)| m.n >= MIN_VOXEL_POINTS)
        .filter_map(|(k, m)| {
            let s = m.spread()?;
            (s.is_patch(extent) && s.lambda_m2[0] <= 0.1 * s.lambda_m2[1]).then_some(*k)
        })
        .collect()
}

/// The mean squared distance of a point to its voxel's plane over the voxels
/// `keys` (m²), the mean of their plane variances, and their points.
fn masked(
    r: &Reconstruction,
    keys: &std::collections::HashSet<VoxelKey>,
) -> Option<(f64, f64, u64)> {
    let (mut weighted, mut sum, mut count, mut points) = (0.0, 0.0, 0usize, 0u64);
    for key in keys {
        let Some(cell) = r.quality_cell(key) else {
            continue;
        };
        let Some(s) = cell.all.spread() else { continue };
        weighted += s.lambda_m2[0] * cell.all.n as f64;
        sum += s.lambda_m2[0];
        count += 1;
        points += cell.all.n;
    }
    (points > 0).then(|| (weighted / points as f64, sum / count as f64, points))
}

/// Evaluates every `(axis, delta)` job, in parallel; `progress` gets the fraction done.
pub fn evaluate(
    input: &SweepInput<'_>,
    jobs: &[(SweepAxis, f64)],
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Vec<CurvePoint>> {
    let mut settings = input.settings;
    settings.display_voxel_m = None;
    settings.validate()?;
    let centre = reconstruct(
        input.frames,
        input.trajectory,
        &input.positioning_from_acquisition,
        &settings,
        cancel,
        &mut |_| {},
    )?;
    let keys = reference_voxels(&centre);
    if keys.is_empty() {
        return Err(Error::InvalidInput(
            "no voxel of the reconstruction holds a thin patch of surface to measure \
             (does the trajectory cover the acquisition scans?)"
                .into(),
        ));
    }
    let keys = &keys;
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<CurvePoint>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(jobs.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(axis, delta)) = jobs.get(k) else {
                    break;
                };
                let mut s = settings;
                let extrinsic = if axis == SweepAxis::TimeOffset {
                    s.time_offset_s += delta;
                    input.positioning_from_acquisition
                } else {
                    axis.perturbed(&input.positioning_from_acquisition, delta)
                };
                let point = reconstruct(
                    input.frames,
                    input.trajectory,
                    &extrinsic,
                    &s,
                    cancel,
                    &mut |_| {},
                )
                .and_then(|r| {
                    masked(&r, keys)
                        .map(|(residual_m2, mean_plane_variance_m2, points)| CurvePoint {
                            delta,
                            residual_m2,
                            mean_plane_variance_m2,
                            points,
                        })
                        .ok_or_else(|| {
                            Error::InvalidInput(
                                "the perturbed reconstruction left every measured voxel".into(),
                            )
                        })
                });
                if let Ok(mut r) = results.lock() {
                    r[k] = Some(point);
                }
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(d as f64 / jobs.len() as f64);
            });
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| Error::InvalidInput("a sweep thread panicked".into()))?;
    results
        .into_iter()
        .map(|r| r.unwrap_or(Err(Error::Cancelled)))
        .collect()
}

/// The parabola through a curve's points (least squares), if it opens
/// upwards with its vertex inside the swept range.
pub fn fit_parabola(points: &[CurvePoint]) -> Option<CurveFit> {
    if points.len() < 3 {
        return None;
    }
    // residual = a δ² + b δ + c, solved by the normal equations.
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut v = nalgebra::Vector3::<f64>::zeros();
    let scale = points.iter().map(|p| p.delta.abs()).fold(0.0, f64::max);
    if scale <= 0.0 {
        return None;
    }
    for p in points {
        let x = p.delta / scale;
        let row = nalgebra::Vector3::new(x * x, x, 1.0);
        m += row * row.transpose();
        v += row * p.residual_m2;
    }
    let abc = m.lu().solve(&v)?;
    let (a, b) = (abc[0] / (scale * scale), abc[1] / scale);
    if !(a > 0.0) {
        return None;
    }
    let minimum_at = -b / (2.0 * a);
    let lo = points.iter().map(|p| p.delta).fold(f64::INFINITY, f64::min);
    let hi = points
        .iter()
        .map(|p| p.delta)
        .fold(f64::NEG_INFINITY, f64::max);
    if !(minimum_at >= lo && minimum_at <= hi) {
        return None;
    }
    let curvature = 2.0 * a;
    let best = points
        .iter()
        .min_by(|p, q| p.residual_m2.total_cmp(&q.residual_m2))?;
    let w0 = best.residual_m2.max(0.0);
    let n = best.points.max(1) as f64;
    Some(CurveFit {
        minimum_at,
        curvature,
        sigma: (2.0 * w0 / (n * curvature)).sqrt(),
    })
}

/// One axis swept by ±`half` in `steps` points around `centre` (from the
/// input's extrinsic and offset), measured over the voxels thin at that
/// centre; then re-centred on the fitted minimum and swept again, up to
/// `rounds` times, until the minimum stays within 5 % of `half` (a sweep
/// measured at a wrong centre is drawn towards it). Deltas are from the input.
#[allow(clippy::too_many_arguments)]
pub fn sweep_axis(
    input: &SweepInput<'_>,
    axis: SweepAxis,
    mut centre: f64,
    half: f64,
    steps: usize,
    rounds: usize,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Curve> {
    let mut curve = Curve {
        axis,
        points: Vec::new(),
        fit: None,
    };
    let rounds = rounds.max(1);
    for round in 0..rounds {
        let shifted = match axis {
            SweepAxis::TimeOffset => SweepInput {
                settings: ReconstructSettings {
                    time_offset_s: input.settings.time_offset_s + centre,
                    ..input.settings
                },
                ..*input
            },
            _ => SweepInput {
                positioning_from_acquisition: axis
                    .perturbed(&input.positioning_from_acquisition, centre),
                ..*input
            },
        };
        let jobs: Vec<(SweepAxis, f64)> = symmetric(half, steps)
            .into_iter()
            .map(|d| (axis, d))
            .collect();
        let from = round as f64 / rounds as f64;
        let mut points = evaluate(&shifted, &jobs, cancel, &|f| {
            progress(from + f / rounds as f64)
        })?;
        for p in &mut points {
            p.delta += centre;
        }
        let fit = fit_parabola(&points);
        curve = Curve { axis, points, fit };
        let Some(fit) = fit else { break };
        let moved = fit.minimum_at - centre;
        centre = fit.minimum_at;
        if moved.abs() < 0.05 * half {
            break;
        }
    }
    progress(1.0);
    Ok(curve)
}

/// The six perturbation curves around `input.positioning_from_acquisition`
/// (each re-centred up to twice on its own minimum).
pub fn perturbation_curves(
    input: &SweepInput<'_>,
    steps: &SweepSteps,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Vec<Curve>> {
    let axes = SweepAxis::EXTRINSIC;
    axes.iter()
        .enumerate()
        .map(|(k, &axis)| {
            let half = if axis.is_rotation() {
                steps.rotation_rad
            } else {
                steps.translation_m
            };
            sweep_axis(input, axis, 0.0, half, steps.steps, 1, cancel, &|f| {
                progress((k as f64 + f) / axes.len() as f64)
            })
        })
        .collect()
}

/// The acquisition clock's offset against the trajectory (added to
/// `input.settings.time_offset_s`): a coarse sweep over ±`range_s`, then
/// fine sweeps of ± one coarse step, each measured over the voxels that are
/// thin at its own centre and re-centred on its minimum until it stays put
/// (a sweep measured at a wrong centre is drawn towards it). The curve
/// returned is the last fine one, its deltas from the settings' offset.
pub fn estimate_time_offset(
    input: &SweepInput<'_>,
    range_s: f64,
    steps: usize,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Curve> {
    if !(range_s.is_finite() && range_s > 0.0) {
        return Err(Error::InvalidInput(
            "the time-offset range must be a positive number of seconds".into(),
        ));
    }
    let jobs: Vec<(SweepAxis, f64)> = symmetric(range_s, steps)
        .into_iter()
        .map(|d| (SweepAxis::TimeOffset, d))
        .collect();
    let coarse = evaluate(input, &jobs, cancel, &|f| progress(0.3 * f))?;
    let centre = coarse
        .iter()
        .min_by(|p, q| p.residual_m2.total_cmp(&q.residual_m2))
        .map_or(0.0, |p| p.delta);
    let step = 2.0 * range_s / (steps.max(3) - 1) as f64;
    let curve = sweep_axis(
        input,
        SweepAxis::TimeOffset,
        centre,
        step,
        9,
        8,
        cancel,
        &|f| progress(0.3 + 0.7 * f),
    )?;
    progress(1.0);
    Ok(curve)
}
