//! Casting a lidar's frames along the drive: every beam at its own time,
//! with the pose the true trajectory gives then; and the acquisition
//! lidar's hits gathered into the truth planes.

use nalgebra::{Isometry3, Point3, Vector3};
use rand_chacha::ChaCha8Rng;

use super::truth::TruthPlane;
use super::world::World;
use super::PASS_GAP_S;
use crate::scan::{Scan, ScanFrame, SensorRole};
use crate::sim::{intersect, Rect, SensorModel};
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// Time between neighbouring beams (s): the frame period over the steps
/// of a full turn (`2π / angle_increment`).
pub fn beam_interval_s(model: &SensorModel) -> f64 {
    let steps = (2.0 * std::f64::consts::PI / model.angle_increment_rad).round();
    model.frame_period_s / steps
}

/// The nearest rectangle a ray hits: distance (m) and index.
fn nearest(rects: &[Rect], origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for (k, rect) in rects.iter().enumerate() {
        if let Some(t) = intersect(rect, origin, dir) {
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, k));
            }
        }
    }
    best
}

/// What the acquisition lidar's hits add up to, per plane.
pub(super) struct HitLog {
    /// Per plane, the sum of `(σ·cos incidence)²` over its hits (m²).
    sum_sq_m2: Vec<f64>,
    /// Per plane, the true time of each hit (s), in time order.
    times_s: Vec<Vec<f64>>,
}

impl HitLog {
    pub(super) fn new(planes: usize) -> Self {
        HitLog {
            sum_sq_m2: vec![0.0; planes],
            times_s: vec![Vec::new(); planes],
        }
    }
}

/// A lidar on the rig, as `drive_scan` casts it.
pub(super) struct Lidar<'a> {
    pub model: &'a SensorModel,
    pub role: SensorRole,
    /// Where the lidar sits in `P`'s frame.
    pub positioning_from_lidar: Isometry3<f64>,
    /// The lidar's clock minus the true clock (s).
    pub clock_offset_s: f64,
}

/// One lidar's frames along the drive, each beam cast at its own time:
/// frame `k` starts at true time `first + k·period` (the trajectory's first
/// stamp) and is stamped that plus `clock_offset_s`; frames run while the
/// whole sweep lies inside the trajectory. With `log`, each hit within the
/// range limits is counted for the plane it hit.
pub(super) fn drive_scan(
    world: &World,
    truth: &Trajectory,
    lidar: &Lidar,
    noise: bool,
    rng: &mut ChaCha8Rng,
    mut log: Option<&mut HitLog>,
) -> Result<Scan> {
    let model = lidar.model;
    let dt = beam_interval_s(model);
    let sweep = (model.n_beams - 1) as f64 * dt;
    let (first, last) = truth.span_s();
    let local_dirs: Vec<Vector3<f64>> = (0..model.n_beams)
        .map(|i| {
            let phi = model.bearing_rad(i);
            Vector3::new(phi.cos(), phi.sin(), 0.0)
        })
        .collect();
    let mut frames = Vec::new();
    let mut exact = vec![f64::NAN; model.n_beams];
    for k in 0.. {
        let t0 = first + k as f64 * model.frame_period_s;
        if t0 + sweep > last {
            break;
        }
        for (i, local) in local_dirs.iter().enumerate() {
            let t = t0 + i as f64 * dt;
            let pose = truth.world_from_positioning_at(t).ok_or_else(|| {
                Error::InvalidInput(format!("no true pose at t = {t} s (outside the drive)"))
            })?;
            let world_from_lidar = pose * lidar.positioning_from_lidar;
            let origin = world_from_lidar * Point3::origin();
            let dir = world_from_lidar.rotation * local;
            exact[i] = match nearest(&world.rects, &origin, &dir) {
                Some((r, plane)) if model.in_limits(r) => {
                    if let Some(log) = log.as_deref_mut() {
                        let cos = world.rects[plane].normal.dot(&dir).abs();
                        log.sum_sq_m2[plane] += (model.sigma_m * cos).powi(2);
                        log.times_s[plane].push(t);
                    }
                    r
                }
                _ => f64::NAN,
            };
        }
        frames.push(ScanFrame {
            stamp_s: Some(t0 + lidar.clock_offset_s),
            angle_min_rad: model.angle_min_rad,
            angle_increment_rad: model.angle_increment_rad,
            range_min_m: model.range_min_m,
            range_max_m: model.range_max_m,
            ranges_m: model.measure(&exact, noise, rng),
            intensities: None,
            time_increment_s: Some(dt),
        });
    }
    Ok(Scan {
        sensor: Some(lidar.role),
        model: Some(model.model.clone()),
        frames,
    })
}

/// The truth planes with their hits, noise thickness and passes.
pub(super) fn planes_with_hits(world: &World, log: &HitLog) -> Vec<TruthPlane> {
    let mut planes = world.planes.clone();
    for ((plane, sum_sq), times) in planes.iter_mut().zip(&log.sum_sq_m2).zip(&log.times_s) {
        plane.hits = times.len();
        plane.noise_rms_m = if times.is_empty() {
            0.0
        } else {
            (sum_sq / times.len() as f64).sqrt()
        };
        let mut start = 0;
        for k in 1..=times.len() {
            if k == times.len() || times[k] - times[k - 1] > PASS_GAP_S {
                plane.passes.push((times[start], times[k - 1]));
                plane.pass_hits.push(k - start);
                start = k;
            }
        }
    }
    planes
}
