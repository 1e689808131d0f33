//! The effects of a real rig that the solver does not model (issue 7,
//! section 8): per-lidar range offset and scale, a beam footprint with mixed
//! pixels, noise growing with the incidence angle, a positioning lidar that
//! is not level, and a target whose faces are not square. Every effect is
//! off in `Realism::default()`, which reproduces the ideal simulator bit for
//! bit.
//!
//! Frames. With a tilt, the simulator's world is the room (z up along the
//! true vertical, floor at `z = -POSITIONING_HEIGHT_M`, origin at `P`'s
//! optical centre) and `P` stands in it at `world_from_positioning` (a pure
//! rotation, `Realism::world_from_positioning`); the acquisition lidar at
//! `world_from_positioning * positioning_from_acquisition`. The truth stays
//! `positioning_from_acquisition` in `P`'s real (tilted) frame; target
//! placements are drawn and stated in the world, and each capture also
//! carries `positioning_from_target = world_from_positioning⁻¹ *
//! world_from_target`, which is what a solve estimates. Without a tilt the
//! world is `P`'s frame, as before.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::refine::TargetShape;
use crate::{Error, Result};

/// What a lidar returns when its footprint covers more than one surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MixedPixel {
    /// The weighted mean of the ranges under the footprint, every frame:
    /// a beam straddling an edge returns a phantom range between the
    /// surfaces (amplitude-modulated phase-shift lidars such as the
    /// URG-04LX, which measure the phase of the summed return).
    #[default]
    Average,
    /// One surface per frame, drawn with the probability of its share of
    /// the returned power; the range is that surface's weighted mean range:
    /// a beam straddling an edge flips between the surfaces from frame to
    /// frame (pulsed time-of-flight lidars such as the LMS111, which lock on
    /// one echo).
    Flip,
}

/// The real-rig effects of a simulation; `Default` is all off.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Realism {
    /// Constant range offset per lidar `[positioning, acquisition]` (m):
    /// reported range = true range · (1 + scale) + offset, before noise
    /// and rounding.
    pub range_offset_m: [f64; 2],
    /// Range scale error per lidar `[positioning, acquisition]`
    /// (dimensionless, e.g. 0.003 = +3 mm per metre).
    pub range_scale: [f64; 2],
    /// Cast every beam as a cone of the sensor's `beam_divergence_rad`
    /// (sub-rays across it) and return per the sensor's `mixed_pixel`;
    /// `false`: an infinitely thin ray.
    pub footprint: bool,
    /// Range noise growing with the incidence angle θ on the surface hit:
    /// `σ(θ) = σ0 / max(cos θ, 1 / INCIDENCE_NOISE_MAX_FACTOR)` (see
    /// `incidence_noise_factor`); `false`: σ0 everywhere.
    pub incidence_noise: bool,
    /// Tilt of the positioning lidar against the room's vertical
    /// `[roll, pitch]` (rad, REP-103: `world_from_positioning =
    /// Ry(pitch) Rx(roll)`; positive pitch turns `P`'s x axis down).
    pub positioning_tilt_rad: [f64; 2],
    /// The target's departure from square `[ab, ac, bc]` (rad), in the
    /// convention of `refine::TargetShape`: `ab` tilts n_A toward n_B, `ac`
    /// tilts n_A toward n_C, `bc` tilts n_C toward n_B; the normals are
    /// `TargetShape::normals()` in the target frame.
    pub face_angle_error_rad: [f64; 3],
}

impl Default for Realism {
    fn default() -> Self {
        Realism {
            range_offset_m: [0.0; 2],
            range_scale: [0.0; 2],
            footprint: false,
            incidence_noise: false,
            positioning_tilt_rad: [0.0; 2],
            face_angle_error_rad: [0.0; 3],
        }
    }
}

/// Largest factor of the incidence noise over σ0 (reached at
/// θ = acos(1/4) ≈ 75.5° and held beyond).
pub const INCIDENCE_NOISE_MAX_FACTOR: f64 = 4.0;

/// Largest tilt of `P` and face-angle error `Realism::validate` accepts (rad, 10°).
const MAX_ANGLE_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// Largest range offset `Realism::validate` accepts (m).
const MAX_OFFSET_M: f64 = 0.5;
/// Largest range scale error `Realism::validate` accepts.
const MAX_SCALE: f64 = 0.1;

/// ChaCha stream of `Realism::for_seed` (distinct from the scene stream 0
/// and the noise streams 1, 2, ... of the captures).
pub const REALISM_STREAM: u64 = 0x0072_6561_6c69_736d;

/// Bounds of `Realism::draw`, as a skeptical tester would set them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealismLimits {
    /// Each lidar's range offset uniform within ± this (m).
    pub range_offset_m: f64,
    /// Each lidar's range scale uniform within ± this.
    pub range_scale: f64,
    /// `P`'s tilt: exactly this angle (rad) about a horizontal axis of uniformly random direction.
    pub positioning_tilt_rad: f64,
    /// Each face angle this far (rad) off square, with a random sign.
    pub face_angle_error_rad: f64,
    /// Beam footprint with mixed pixels.
    pub footprint: bool,
    /// Incidence-dependent noise.
    pub incidence_noise: bool,
}

impl Default for RealismLimits {
    /// Offsets ±10 mm, no scale error, `P` 0.1° off level, faces 0.1° off
    /// square, footprint and incidence noise on (the rig of issue 7).
    fn default() -> Self {
        RealismLimits {
            range_offset_m: 0.010,
            range_scale: 0.0,
            positioning_tilt_rad: 0.1_f64.to_radians(),
            face_angle_error_rad: 0.1_f64.to_radians(),
            footprint: true,
            incidence_noise: true,
        }
    }
}

impl Realism {
    /// Whether every effect is off (the ideal simulator).
    pub fn is_off(&self) -> bool {
        *self == Realism::default()
    }

    /// Draws the effects within `limits`: offsets and scales uniform, the
    /// tilt of the given size about a random horizontal axis, each face
    /// angle off square by the given amount with a random sign.
    pub fn draw<R: rand::Rng + ?Sized>(rng: &mut R, limits: &RealismLimits) -> Realism {
        let mut uniform = |bound: f64| {
            if bound > 0.0 {
                rng.random_range(-bound..=bound)
            } else {
                0.0
            }
        };
        let range_offset_m = [
            uniform(limits.range_offset_m),
            uniform(limits.range_offset_m),
        ];
        let range_scale = [uniform(limits.range_scale), uniform(limits.range_scale)];
        let axis = rng.random_range(0.0..std::f64::consts::TAU);
        let tilt = limits.positioning_tilt_rad;
        let mut signed = |m: f64| if rng.random_bool(0.5) { m } else { -m };
        let e = limits.face_angle_error_rad;
        Realism {
            range_offset_m,
            range_scale,
            footprint: limits.footprint,
            incidence_noise: limits.incidence_noise,
            positioning_tilt_rad: [tilt * axis.cos(), tilt * axis.sin()],
            face_angle_error_rad: [signed(e), signed(e), signed(e)],
        }
    }

    /// `draw` with the default limits (offsets ±10 mm, `P` 0.1° off level,
    /// faces 0.1° off square, footprint and incidence noise on).
    pub fn realistic<R: rand::Rng + ?Sized>(rng: &mut R) -> Realism {
        Realism::draw(rng, &RealismLimits::default())
    }

    /// `draw` from the ChaCha stream `REALISM_STREAM` of `seed`: the same
    /// seed gives the same effects, independent of the scene's draws.
    pub fn for_seed(seed: u64, limits: &RealismLimits) -> Realism {
        let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
        rng.set_stream(REALISM_STREAM);
        Realism::draw(&mut rng, limits)
    }

    /// `P`'s pose in the room: `Ry(pitch) Rx(roll)`; exactly the identity without a tilt.
    pub fn world_from_positioning(&self) -> Isometry3<f64> {
        let [roll, pitch] = self.positioning_tilt_rad;
        if roll == 0.0 && pitch == 0.0 {
            return Isometry3::identity();
        }
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_euler_angles(roll, pitch, 0.0),
        )
    }

    /// The target's true shape, in the refinement's convention.
    pub fn target_shape(&self) -> TargetShape {
        TargetShape::from_array(self.face_angle_error_rad)
    }

    /// Checks the numbers are finite and plausible (offsets within ±0.5 m,
    /// scales within ±10 %, tilt and face errors within ±10°).
    pub fn validate(&self) -> Result<()> {
        let ok = self
            .range_offset_m
            .iter()
            .all(|v| v.is_finite() && v.abs() <= MAX_OFFSET_M)
            && self
                .range_scale
                .iter()
                .all(|v| v.is_finite() && v.abs() <= MAX_SCALE)
            && self
                .positioning_tilt_rad
                .iter()
                .chain(&self.face_angle_error_rad)
                .all(|v| v.is_finite() && v.abs() <= MAX_ANGLE_RAD);
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidInput(format!(
                "realism {self:?} is out of bounds (offsets within ±{MAX_OFFSET_M} m, scales \
                 within ±{MAX_SCALE}, tilt and face-angle errors within ±10°)"
            )))
        }
    }

    /// The range a lidar reports for a true range (before noise and
    /// rounding): `range · (1 + scale) + offset`; `sensor` 0 = positioning,
    /// 1 = acquisition. Exactly `range_m` when both are zero.
    pub fn biased_range_m(&self, sensor: usize, range_m: f64) -> f64 {
        range_m * (1.0 + self.range_scale[sensor]) + self.range_offset_m[sensor]
    }

    /// One line per effect in force, for summaries; empty when all are off.
    pub fn describe(&self) -> Vec<String> {
        let mut lines = Vec::new();
        let mm = |v: f64| v * 1e3;
        if self.range_offset_m != [0.0; 2] {
            lines.push(format!(
                "range offset: positioning {:+.2} mm, acquisition {:+.2} mm",
                mm(self.range_offset_m[0]),
                mm(self.range_offset_m[1])
            ));
        }
        if self.range_scale != [0.0; 2] {
            lines.push(format!(
                "range scale: positioning {:+.1} ppm, acquisition {:+.1} ppm",
                self.range_scale[0] * 1e6,
                self.range_scale[1] * 1e6
            ));
        }
        if self.positioning_tilt_rad != [0.0; 2] {
            let [r, p] = self.positioning_tilt_rad.map(f64::to_degrees);
            lines.push(format!(
                "positioning lidar tilt: roll {r:+.3} deg, pitch {p:+.3} deg ({:.3} deg off level)",
                r.hypot(p)
            ));
        }
        if self.face_angle_error_rad != [0.0; 3] {
            let [ab, ac, bc] = self.face_angle_error_rad.map(f64::to_degrees);
            lines.push(format!(
                "target face-angle errors: ab {ab:+.3} deg, ac {ac:+.3} deg, bc {bc:+.3} deg"
            ));
        }
        if self.footprint {
            lines.push("beam footprint with mixed pixels: on".into());
        }
        if self.incidence_noise {
            lines.push(format!(
                "incidence-dependent noise: on (sigma / cos(incidence), at most {INCIDENCE_NOISE_MAX_FACTOR}x)"
            ));
        }
        lines
    }
}

/// Factor of the range noise at incidence `cos_incidence` (the cosine of
/// the angle between the beam and the surface normal):
/// `1 / max(cos θ, 1 / INCIDENCE_NOISE_MAX_FACTOR)`, 1 at normal incidence,
/// 2 at 60°, 2.9 at 70°, 4 from 75.5° on.
///
/// Chosen, not measured: the returned power falls as `cos θ` (Lambertian)
/// and the footprint's spread of ranges grows as `tan θ`; `1 / cos θ`
/// bounds both in one number, and the cap keeps grazing beams finite.
pub fn incidence_noise_factor(cos_incidence: f64) -> f64 {
    1.0 / cos_incidence
        .abs()
        .clamp(1.0 / INCIDENCE_NOISE_MAX_FACTOR, 1.0)
}

/// The minimal rotation turning `from` into `to` (both unit), identity when equal.
pub(crate) fn rotation_between(from: &Vector3<f64>, to: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(from, to).unwrap_or_else(UnitQuaternion::identity)
}
