//! The platform's paths through the drive worlds, the true trajectory
//! sampled from them, and the SLAM-like error of the written trajectory.
//!
//! The positioning lidar `P` rides level (roll = pitch = 0) at
//! `POSITIONING_HEIGHT_M` above the floor, heading along its path at a
//! constant speed.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand_distr::StandardNormal;

use super::world::{DriveWorld, CORRIDOR_LENGTH_M, CUBE_CENTRE_XY_M};
use crate::sim::POSITIONING_HEIGHT_M;
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// Half sides of the loop around the cube (m, along world x and y): its
/// legs pass 2.4 and 2.0 m from the cube's centre, its corners 2.8 m.
///
/// Why straight legs and not a circle: the acquisition lidar's scan plane
/// (1.3 m up, pitched 30°) meets the floor 1.92 m ahead of `P` and the
/// cube's top (1 m) 0.19 m ahead, while its sideways beams are level at
/// 1.3 m, over the cube. On a circle the cube stays abeam and is never
/// swept; on a leg it starts ahead-left, so the plane sweeps through it:
/// each leg sees the face towards the oncoming platform, the face towards
/// the path and the top (some 900–2000 hits per vertical face and pass),
/// and each vertical face is seen on two legs per loop from headings 90° apart.
pub const LOOP_HALF_SIDES_M: [f64; 2] = [2.4, 2.0];
/// Corner radius of the loop (m).
pub const LOOP_CORNER_RADIUS_M: f64 = 0.8;
/// Loops the default cube-room drive makes.
pub const LOOP_COUNT: f64 = 1.85;
/// Where on the loop the drive starts: the fraction of the first (bottom,
/// heading +x) leg already behind it, past the cube's first sweep.
const LOOP_START_FRACTION: f64 = 0.75;
/// Where the corridor drive starts and ends: this far from the end walls (m).
pub const CORRIDOR_MARGIN_M: f64 = 1.2;
/// Sideways amplitude of the corridor weave (m).
pub const WEAVE_AMPLITUDE_M: f64 = 0.15;
/// Wavelength of the corridor weave along the axis (m): the heading swings
/// by ±atan(2π·0.15/10) = ±5.4°.
pub const WEAVE_WAVELENGTH_M: f64 = 10.0;

/// The path the platform drives, in the floor plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlatformPath {
    /// A counter-clockwise rounded rectangle (the cube on the left): four
    /// straight legs (headings 0, 90°, 180°, 270°) joined by quarter circles.
    Loop {
        centre_m: [f64; 2],
        half_sides_m: [f64; 2],
        corner_radius_m: f64,
        /// Arc length (m) from the start of the bottom leg where the drive begins.
        start_m: f64,
    },
    /// Along world +x from `x0_m`, `y = amplitude·sin(2π·s/wavelength)`
    /// after `s` metres along x; heading along the curve.
    Weave {
        x0_m: f64,
        length_m: f64,
        amplitude_m: f64,
        wavelength_m: f64,
    },
}

impl PlatformPath {
    /// The path of a world.
    pub fn for_world(world: &DriveWorld) -> Self {
        match world {
            DriveWorld::CubeRoom => {
                let lx = 2.0 * (LOOP_HALF_SIDES_M[0] - LOOP_CORNER_RADIUS_M);
                PlatformPath::Loop {
                    centre_m: CUBE_CENTRE_XY_M,
                    half_sides_m: LOOP_HALF_SIDES_M,
                    corner_radius_m: LOOP_CORNER_RADIUS_M,
                    start_m: LOOP_START_FRACTION * lx,
                }
            }
            DriveWorld::Corridor { .. } => PlatformPath::Weave {
                x0_m: CORRIDOR_MARGIN_M,
                length_m: CORRIDOR_LENGTH_M - 2.0 * CORRIDOR_MARGIN_M,
                amplitude_m: WEAVE_AMPLITUDE_M,
                wavelength_m: WEAVE_WAVELENGTH_M,
            },
        }
    }

    /// Length of one loop, or of the whole corridor drive (m).
    pub fn length_m(&self) -> f64 {
        match *self {
            PlatformPath::Loop {
                half_sides_m: [hx, hy],
                corner_radius_m: r,
                ..
            } => 4.0 * (hx - r) + 4.0 * (hy - r) + 2.0 * std::f64::consts::PI * r,
            PlatformPath::Weave { length_m, .. } => length_m,
        }
    }

    /// The drive's default duration (s) at `speed_mps`: `LOOP_COUNT` loops,
    /// or the corridor from one end to the other.
    pub fn default_duration_s(&self, speed_mps: f64) -> f64 {
        match self {
            PlatformPath::Loop { .. } => LOOP_COUNT * self.length_m() / speed_mps,
            PlatformPath::Weave { .. } => self.length_m() / speed_mps,
        }
    }

    /// `(x, y, yaw)` of `P` after `s_m` metres of driving (m, m, rad). A
    /// loop repeats; the weave goes on past its length.
    pub fn planar_pose(&self, s_m: f64) -> (f64, f64, f64) {
        match *self {
            PlatformPath::Loop {
                centre_m: [cx, cy],
                half_sides_m: [hx, hy],
                corner_radius_m: r,
                start_m,
            } => {
                let length = self.length_m();
                let turns = ((s_m + start_m) / length).floor();
                let mut s = s_m + start_m - turns * length;
                let quarter = 0.5 * std::f64::consts::PI;
                let mut start = (cx - hx + r, cy - hy);
                for j in 0..4 {
                    let psi = j as f64 * quarter;
                    let (h, left) = ((psi.cos(), psi.sin()), (-psi.sin(), psi.cos()));
                    let leg = if j % 2 == 0 {
                        2.0 * (hx - r)
                    } else {
                        2.0 * (hy - r)
                    };
                    let yaw_base = psi + turns * 2.0 * std::f64::consts::PI;
                    if s <= leg {
                        return (start.0 + s * h.0, start.1 + s * h.1, yaw_base);
                    }
                    s -= leg;
                    let arc_centre = (
                        start.0 + leg * h.0 + r * left.0,
                        start.1 + leg * h.1 + r * left.1,
                    );
                    let arc = quarter * r;
                    if s <= arc || j == 3 {
                        let a = (s / r).min(quarter);
                        let yaw = psi + a;
                        return (
                            arc_centre.0 + r * yaw.sin(),
                            arc_centre.1 - r * yaw.cos(),
                            yaw_base + a,
                        );
                    }
                    s -= arc;
                    start = (arc_centre.0 + r * h.0, arc_centre.1 + r * h.1);
                }
                (start.0, start.1, 0.0) // not reached: the last arc returns
            }
            PlatformPath::Weave {
                x0_m,
                amplitude_m,
                wavelength_m,
                ..
            } => {
                let k = 2.0 * std::f64::consts::PI / wavelength_m;
                let y = amplitude_m * (k * s_m).sin();
                let slope = amplitude_m * k * (k * s_m).cos();
                (x0_m + s_m, y, slope.atan())
            }
        }
    }

    /// `world_from_positioning` after `s_m` metres: level, at `POSITIONING_HEIGHT_M`.
    pub fn world_from_positioning(&self, s_m: f64) -> Isometry3<f64> {
        let (x, y, yaw) = self.planar_pose(s_m);
        Isometry3::from_parts(
            Translation3::new(x, y, POSITIONING_HEIGHT_M),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        )
    }
}

/// The true trajectory: `P`'s pose every `period_s` from 0 to `duration_s`
/// (both included), `speed_mps · t` metres along `path`. Between these
/// poses the platform moves as `Trajectory::world_from_positioning_at`
/// interpolates (the simulator casts every beam with that pose).
pub fn sample_truth(
    path: &PlatformPath,
    speed_mps: f64,
    duration_s: f64,
    period_s: f64,
) -> Result<Trajectory> {
    let n = (duration_s / period_s + 1e-9).floor() as usize;
    let stamps: Vec<f64> = (0..=n).map(|k| k as f64 * period_s).collect();
    let poses = stamps
        .iter()
        .map(|t| path.world_from_positioning(speed_mps * t))
        .collect();
    Trajectory::new(stamps, poses).map_err(Error::InvalidInput)
}

/// SLAM-like error of the written trajectory: the position in the floor
/// plane and the yaw drift as random walks from zero at the first pose,
/// and each pose has white jitter on top. Height, roll and pitch stay exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryNoise {
    /// Random-walk drift per horizontal axis: its standard deviation after
    /// `t` seconds is this times `√t` (m/√s).
    pub drift_m_per_sqrt_s: f64,
    /// Random-walk drift of the yaw (about `P`'s own vertical), likewise (rad/√s).
    pub yaw_drift_rad_per_sqrt_s: f64,
    /// White jitter per horizontal axis on each pose (m, 1σ).
    pub jitter_m: f64,
    /// White jitter of each pose's yaw (rad, 1σ).
    pub jitter_yaw_rad: f64,
}

impl TrajectoryNoise {
    /// A good 2D SLAM: 2 mm/√s and 0.3 mrad/√s of drift (1.5 cm and 2.3 mrad
    /// after a minute), 3 mm and 0.5 mrad of jitter.
    pub fn typical() -> Self {
        TrajectoryNoise {
            drift_m_per_sqrt_s: 0.002,
            yaw_drift_rad_per_sqrt_s: 0.0003,
            jitter_m: 0.003,
            jitter_yaw_rad: 0.0005,
        }
    }

    /// Checks that every term is finite and not negative.
    pub fn validate(&self) -> Result<()> {
        let terms = [
            self.drift_m_per_sqrt_s,
            self.yaw_drift_rad_per_sqrt_s,
            self.jitter_m,
            self.jitter_yaw_rad,
        ];
        if terms.iter().all(|v| v.is_finite() && *v >= 0.0) {
            Ok(())
        } else {
            Err(Error::InvalidInput(format!(
                "trajectory noise {self:?} needs finite, non-negative terms"
            )))
        }
    }

    /// `truth` as a SLAM tool would report it: at pose `k` the position is
    /// moved by the drift plus jitter (x, y) and the orientation turned about
    /// the vertical through `P` by the yaw drift plus jitter.
    pub fn apply<R: rand::Rng + ?Sized>(
        &self,
        truth: &Trajectory,
        rng: &mut R,
    ) -> Result<Trajectory> {
        let mut drift = [0.0_f64; 3]; // x, y, yaw
        let mut previous: Option<f64> = None;
        let mut poses = Vec::with_capacity(truth.len());
        for (t, pose) in truth.stamps_s().iter().zip(truth.poses()) {
            if let Some(t0) = previous {
                let root = (t - t0).sqrt();
                for (k, d) in drift.iter_mut().enumerate() {
                    let scale = if k < 2 {
                        self.drift_m_per_sqrt_s
                    } else {
                        self.yaw_drift_rad_per_sqrt_s
                    };
                    let e: f64 = rng.sample(StandardNormal);
                    *d += scale * root * e;
                }
            }
            previous = Some(*t);
            let j: [f64; 3] = [
                rng.sample::<f64, _>(StandardNormal) * self.jitter_m,
                rng.sample::<f64, _>(StandardNormal) * self.jitter_m,
                rng.sample::<f64, _>(StandardNormal) * self.jitter_yaw_rad,
            ];
            let translation =
                pose.translation.vector + Vector3::new(drift[0] + j[0], drift[1] + j[1], 0.0);
            let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), drift[2] + j[2]);
            poses.push(Isometry3::from_parts(
                Translation3::from(translation),
                turn * pose.rotation,
            ));
        }
        Trajectory::new(truth.stamps_s().to_vec(), poses).map_err(Error::InvalidInput)
    }
}
