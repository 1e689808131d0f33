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

mod cast;
mod path;
mod truth;
mod world;
mod write;

#[cfg(test)]
mod output_tests;
#[cfg(test)]
mod tests;

use nalgebra::{Isometry3, Point3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use cast::beam_interval_s;
pub use path::{
    PlatformPath, TrajectoryNoise, CORRIDOR_MARGIN_M, LOOP_CORNER_RADIUS_M, LOOP_COUNT,
    LOOP_HALF_SIDES_M, WEAVE_AMPLITUDE_M, WEAVE_WAVELENGTH_M,
};
pub use truth::{CorridorTruth, CubeTruth, DriveTruth, TruthPlane};
pub use world::{
    DriveWorld, CORRIDOR_HEIGHT_M, CORRIDOR_LENGTH_M, CORRIDOR_WIDTH_LIMITS_M, CUBE_CENTRE_XY_M,
    CUBE_ROOM_SIZE_M, CUBE_SIDE_M, CUBE_YAW_RAD, DEFAULT_CORRIDOR_WIDTH_M,
};
pub use write::{
    drive_truth_to_json, read_drive_truth, write_drive_dir, ACQUISITION_FILE, DRIVE_TRUTH_FILE,
    POSITIONING_FILE, ROUGH_FILE, TRAJECTORY_FILE, TRAJECTORY_TRUTH_FILE,
};

use crate::scan::{Scan, SensorRole};
use crate::sim::{paper_rough_error, paper_truth_pose, perturbed, SensorModel};
use crate::trajectory::Trajectory;
use crate::{Error, Result};
use cast::{drive_scan, planes_with_hits, HitLog, Lidar};
use world::World;

/// A gap between hits of a plane longer than this (s) starts a new pass.
pub const PASS_GAP_S: f64 = 1.0;

/// What to drive through and how.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveConfig {
    /// The world driven through; its path comes with it (`PlatformPath::for_world`).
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
        &Lidar {
            model: &config.positioning,
            role: SensorRole::Positioning,
            positioning_from_lidar: Isometry3::identity(),
            clock_offset_s: 0.0,
        },
        config.noise,
        &mut stream(1),
        None,
    )?;
    let mut log = HitLog::new(world.rects.len());
    let acquisition = drive_scan(
        &world,
        &truth,
        &Lidar {
            model: &config.acquisition,
            role: SensorRole::Acquisition,
            positioning_from_lidar: config.positioning_from_acquisition,
            clock_offset_s: config.acquisition_clock_offset_s,
        },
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
