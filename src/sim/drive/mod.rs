//! Simulated drives with known truth (issue 11): the rig driven through a
//! known world so that a reconstruction and its quality measures can be
//! tested against the truth.
//!
//! **Frames.** World: floor at `z = 0`, z up (REP-103). The positioning
//! lidar `P` rides level (roll = pitch = 0) 0.35 m above the floor and
//! moves in the plane (`path.rs`); the acquisition lidar `A` sits at
//! `positioning_from_acquisition` in `P`'s frame, so its scans placed by
//! `world_from_positioning(t) · positioning_from_acquisition` make a 3D cloud.
//!
//! **Motion.** The true trajectory is `P`'s pose every positioning frame
//! period (50 Hz) sampled from the path; between those poses the platform
//! moves exactly as `Trajectory::world_from_positioning_at` interpolates
//! (lerp + slerp), and every beam is cast with that pose.
//!
//! **Per-beam timing.** As real lidars do, beam `i` of a frame is measured
//! at `stamp + i·dt` (the frame's stamp is its beam 0), with
//! `dt = frame period / steps per turn` (URG: 0.1 s / 1024; LMS111:
//! 0.02 s / 720); frames carry `time_increment_s: Some(dt)`, so
//! `ScanFrame::beam_time_offset_s(i)` gives `i·dt`.
//!
//! **Clocks.** The trajectory and `P`'s stamps are on the true clock. `A`'s
//! stamps are `true time + acquisition_clock_offset_s`: a reconstruction
//! must look up the pose at `stamp + time_offset_s` with
//! `time_offset_s = −acquisition_clock_offset_s`. Truth times (passes) are
//! on the true clock.
//!
//! **Noise.** Ranges through `SensorModel::measure` (σ along the beam, 1 mm
//! rounding; `noise: false` gives exact ranges); thin rays. The written
//! trajectory may carry SLAM-like error (`TrajectoryNoise`); the truth is
//! kept apart.

mod path;
mod world;
mod write;

#[cfg(test)]
mod tests;

use nalgebra::{Isometry3, Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use path::{
    PlatformPath, TrajectoryNoise, CORRIDOR_MARGIN_M, LOOP_CORNER_RADIUS_M, LOOP_COUNT,
    LOOP_HALF_SIDES_M, WEAVE_AMPLITUDE_M, WEAVE_WAVELENGTH_M,
};
pub use world::{
    CorridorTruth, CubeTruth, DriveWorld, TruthPlane, CORRIDOR_HEIGHT_M, CORRIDOR_LENGTH_M,
    CORRIDOR_WIDTH_LIMITS_M, CUBE_CENTRE_XY_M, CUBE_ROOM_SIZE_M, CUBE_SIDE_M, CUBE_YAW_RAD,
    DEFAULT_CORRIDOR_WIDTH_M,
};
pub use write::{drive_truth_to_json, read_drive_truth, write_drive_dir};

use crate::scan::{Scan, ScanFrame, SensorRole};
use crate::sim::{intersect, paper_rough_error, paper_truth_pose, perturbed, Rect, SensorModel};
use crate::trajectory::Trajectory;
use crate::{Error, Result};
use world::World;

/// A gap between hits of a plane longer than this (s) starts a new pass.
pub const PASS_GAP_S: f64 = 1.0;

/// What to drive through and how.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveConfig {
    pub world: DriveWorld,
    /// Seed of the range noise and the trajectory error.
    pub seed: u64,
    /// Range noise and 1 mm rounding; `false` gives exact ranges.
    pub noise: bool,
    /// The positioning lidar's model (its frame period is the trajectory's).
    pub positioning: SensorModel,
    /// The acquisition lidar's model.
    pub acquisition: SensorModel,
    /// The true `positioning_from_acquisition` (default the paper's).
    pub positioning_from_acquisition: Isometry3<f64>,
    /// The rough pose a technician measured (default the paper's rough error on the truth).
    pub rough: Isometry3<f64>,
    /// Platform speed along its path (m/s).
    pub speed_mps: f64,
    /// `A`'s clock minus the true clock (s): `A`'s stamps are `true time +` this.
    pub acquisition_clock_offset_s: f64,
    /// SLAM-like error of the written trajectory; `None` writes the truth.
    pub trajectory_noise: Option<TrajectoryNoise>,
    /// Length of the drive (s); `None`: the world's whole drive
    /// (`PlatformPath::default_duration_s`: 1.85 loops, or end to end).
    pub duration_s: Option<f64>,
}

impl DriveConfig {
    /// The rig of the paper (LMS111 + URG-04LX-UG01, its truth and rough
    /// pose), noisy ranges, exact trajectory, no clock offset, seed 1.
    fn paper_rig(world: DriveWorld, speed_mps: f64) -> Self {
        let truth = paper_truth_pose().to_isometry();
        DriveConfig {
            world,
            seed: 1,
            noise: true,
            positioning: SensorModel::lms111(),
            acquisition: SensorModel::urg04lx_ug01(),
            positioning_from_acquisition: truth,
            rough: perturbed(&truth, &paper_rough_error()),
            speed_mps,
            acquisition_clock_offset_s: 0.0,
            trajectory_noise: None,
            duration_s: None,
        }
    }

    /// 1.85 loops around the cube at 0.5 m/s (60 s).
    pub fn cube_room() -> Self {
        DriveConfig::paper_rig(DriveWorld::CubeRoom, 0.5)
    }

    /// The 2.2 m corridor end to end at 0.8 m/s (about 34 s).
    pub fn corridor() -> Self {
        DriveConfig::paper_rig(DriveWorld::corridor(), 0.8)
    }
}

/// The truth of a drive.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveTruth {
    /// The true `positioning_from_acquisition`.
    pub positioning_from_acquisition: Isometry3<f64>,
    /// The rough pose given with the drive.
    pub rough: Isometry3<f64>,
    /// `A`'s clock minus the true clock (s); a reconstruction needs
    /// `time_offset_s = −acquisition_clock_offset_s`.
    pub acquisition_clock_offset_s: f64,
    pub world: DriveWorld,
    /// Every surface, with the acquisition lidar's hits on it.
    pub planes: Vec<TruthPlane>,
    /// The cube, in the cube room.
    pub cube: Option<CubeTruth>,
    /// The corridor's width and axis, in the corridor.
    pub corridor: Option<CorridorTruth>,
}

impl DriveTruth {
    /// Index in `planes` of the plane `p` lies on (within `tolerance_m` of
    /// it, inside its extent grown by `tolerance_m`); the nearest when several do.
    pub fn plane_of(&self, p: &Point3<f64>, tolerance_m: f64) -> Option<usize> {
        self.planes
            .iter()
            .enumerate()
            .filter_map(|(k, plane)| plane.distance_if_on(p, tolerance_m).map(|d| (d, k)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, k)| k)
    }

    /// Index of the plane named `name`.
    pub fn plane_named(&self, name: &str) -> Option<usize> {
        self.planes.iter().position(|p| p.name == name)
    }
}

/// A simulated drive.
#[derive(Debug, Clone, PartialEq)]
pub struct SimDrive {
    /// `P`'s frames (50 Hz), stamped on the true clock.
    pub positioning: Scan,
    /// `A`'s frames (10 Hz), stamped on `A`'s clock.
    pub acquisition: Scan,
    /// The trajectory as a SLAM tool would give it: `P`'s poses at 50 Hz,
    /// with `config.trajectory_noise` if any.
    pub trajectory: Trajectory,
    /// The true trajectory (what the beams were cast with).
    pub trajectory_truth: Trajectory,
    pub truth: DriveTruth,
}

/// Time between neighbouring beams (s): the frame period over the steps
/// of a full turn (`2π / angle_increment`).
pub fn beam_interval_s(model: &SensorModel) -> f64 {
    let steps = (2.0 * std::f64::consts::PI / model.angle_increment_rad).round();
    model.frame_period_s / steps
}

fn check_config(config: &DriveConfig) -> Result<()> {
    for model in [&config.positioning, &config.acquisition] {
        model.validate()?;
        let span = (model.n_beams.saturating_sub(1)) as f64 * beam_interval_s(model);
        if !(model.frame_period_s > 0.0 && span < model.frame_period_s) {
            return Err(Error::InvalidInput(format!(
                "{}: a drive needs a positive frame period longer than one sweep of the beams",
                model.model
            )));
        }
    }
    if !(config.speed_mps.is_finite() && config.speed_mps > 0.0) {
        return Err(Error::InvalidInput(format!(
            "speed {} m/s is not a positive number",
            config.speed_mps
        )));
    }
    if !config.acquisition_clock_offset_s.is_finite() {
        return Err(Error::InvalidInput("the clock offset is not finite".into()));
    }
    if let Some(d) = config.duration_s {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::InvalidInput(format!(
                "duration {d} s is not positive"
            )));
        }
    }
    for (pose, what) in [
        (
            &config.positioning_from_acquisition,
            "positioning_from_acquisition",
        ),
        (&config.rough, "rough pose"),
    ] {
        if !pose.to_homogeneous().iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidInput(format!("the {what} is not finite")));
        }
    }
    match &config.trajectory_noise {
        Some(n) => n.validate(),
        None => Ok(()),
    }
}

/// Both lidars stay inside the walls and out of every solid along the drive.
fn check_clear(
    world: &World,
    truth: &Trajectory,
    positioning_from_acquisition: &Isometry3<f64>,
) -> Result<()> {
    let (lo, hi) = world.bounds;
    for (t, pose) in truth.stamps_s().iter().zip(truth.poses()) {
        for (p, which) in [
            (pose * Point3::origin(), "positioning"),
            (
                pose * (positioning_from_acquisition * Point3::origin()),
                "acquisition",
            ),
        ] {
            let inside = (0..3).all(|k| p[k] > lo[k] && p[k] < hi[k]);
            if !inside || world.solids.iter().any(|s| s.contains(&p)) {
                return Err(Error::InvalidInput(format!(
                    "at t = {t:.2} s the {which} lidar at ({:.2}, {:.2}, {:.2}) m is outside \
                     the free space of the world",
                    p.x, p.y, p.z
                )));
            }
        }
    }
    Ok(())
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
struct HitLog {
    sum_sq_m2: Vec<f64>,
    times_s: Vec<Vec<f64>>,
}

/// One lidar's frames along the drive, each beam cast at its own time.
/// `sensor_from_lidar` places the lidar in `P`'s frame; frame `k` starts
/// at true time `first + k·period` and is stamped `+ clock_offset_s`.
#[allow(clippy::too_many_arguments)]
fn drive_scan(
    world: &World,
    truth: &Trajectory,
    model: &SensorModel,
    role: SensorRole,
    positioning_from_lidar: &Isometry3<f64>,
    clock_offset_s: f64,
    noise: bool,
    rng: &mut ChaCha8Rng,
    mut log: Option<&mut HitLog>,
) -> Result<Scan> {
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
            let world_from_lidar = pose * positioning_from_lidar;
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
            stamp_s: Some(t0 + clock_offset_s),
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
        sensor: Some(role),
        model: Some(model.model.clone()),
        frames,
    })
}

/// The truth planes with their hits, noise thickness and passes.
fn planes_with_hits(world: &World, log: &HitLog) -> Vec<TruthPlane> {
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

/// Drives the rig through `config.world`. Deterministic in `config.seed`;
/// the beams' exact ranges do not depend on `noise` or the trajectory noise.
pub fn simulate_drive(config: &DriveConfig) -> Result<SimDrive> {
    check_config(config)?;
    let world = World::build(&config.world)?;
    let path = PlatformPath::for_world(&config.world);
    let duration = config
        .duration_s
        .unwrap_or_else(|| path.default_duration_s(config.speed_mps));
    let period = config.positioning.frame_period_s;
    let truth = path::sample_truth(&path, config.speed_mps, duration, period)?;
    check_clear(&world, &truth, &config.positioning_from_acquisition)?;
    // Separate ChaCha streams of the seed: P's noise, A's noise, the trajectory's.
    let stream = |k: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        rng.set_stream(k);
        rng
    };
    let positioning = drive_scan(
        &world,
        &truth,
        &config.positioning,
        SensorRole::Positioning,
        &Isometry3::identity(),
        0.0,
        config.noise,
        &mut stream(1),
        None,
    )?;
    let mut log = HitLog {
        sum_sq_m2: vec![0.0; world.rects.len()],
        times_s: vec![Vec::new(); world.rects.len()],
    };
    let acquisition = drive_scan(
        &world,
        &truth,
        &config.acquisition,
        SensorRole::Acquisition,
        &config.positioning_from_acquisition,
        config.acquisition_clock_offset_s,
        config.noise,
        &mut stream(2),
        Some(&mut log),
    )?;
    let trajectory = match &config.trajectory_noise {
        Some(noise) => noise.apply(&truth, &mut stream(3))?,
        None => truth.clone(),
    };
    Ok(SimDrive {
        positioning,
        acquisition,
        trajectory,
        trajectory_truth: truth,
        truth: DriveTruth {
            positioning_from_acquisition: config.positioning_from_acquisition,
            rough: config.rough,
            acquisition_clock_offset_s: config.acquisition_clock_offset_s,
            world: config.world,
            planes: planes_with_hits(&world, &log),
            cube: world.cube,
            corridor: world.corridor,
        },
    })
}
