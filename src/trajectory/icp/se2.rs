//! Rigid motions of the plane: `world_from_sensor` as (x, y, θ), composed,
//! inverted, and turned into the 3D isometry a `Trajectory` holds (z = 0,
//! roll = pitch = 0).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2};

/// An SE(2) pose: a point `p` in the moving frame is `R(θ)·p + (x, y)` in the fixed one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Se2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// An angle wrapped into (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

impl Se2 {
    pub const IDENTITY: Se2 = Se2 {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    pub fn new(x: f64, y: f64, theta: f64) -> Se2 {
        Se2 { x, y, theta }
    }

    pub fn translation(&self) -> Vector2<f64> {
        Vector2::new(self.x, self.y)
    }

    /// `self · p`.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [c * p[0] - s * p[1] + self.x, s * p[0] + c * p[1] + self.y]
    }

    /// `self · other`.
    pub fn compose(&self, other: &Se2) -> Se2 {
        let [x, y] = self.apply([other.x, other.y]);
        Se2::new(x, y, wrap_angle(self.theta + other.theta))
    }

    pub fn inverse(&self) -> Se2 {
        let (s, c) = self.theta.sin_cos();
        Se2::new(
            -(c * self.x + s * self.y),
            s * self.x - c * self.y,
            wrap_angle(-self.theta),
        )
    }

    /// The twist (vx, vy, ω) that `exp` maps back to this motion.
    pub fn log(&self) -> [f64; 3] {
        let th = self.theta;
        // V⁻¹ for SE(2): [a b; -b a] with a = θ/2·cot(θ/2), b = θ/2.
        let a = if th.abs() < 1e-9 {
            1.0 - th * th / 12.0
        } else {
            0.5 * th * (0.5 * th).cos() / (0.5 * th).sin()
        };
        let b = 0.5 * th;
        [a * self.x + b * self.y, -b * self.x + a * self.y, th]
    }

    /// The motion of the constant twist `v` over unit time.
    pub fn exp(v: [f64; 3]) -> Se2 {
        let th = v[2];
        let (s, c) = if th.abs() < 1e-9 {
            (1.0 - th * th / 6.0, 0.5 * th)
        } else {
            (th.sin() / th, (1.0 - th.cos()) / th)
        };
        Se2::new(s * v[0] - c * v[1], c * v[0] + s * v[1], wrap_angle(th))
    }

    /// This pose as a 3D isometry in the plane z = 0.
    pub fn to_isometry3(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, self.theta),
        )
    }

    /// The planar part of a 3D isometry (its yaw and x, y).
    pub fn from_isometry3(iso: &Isometry3<f64>) -> Se2 {
        let (_, _, yaw) = iso.rotation.euler_angles();
        Se2::new(iso.translation.x, iso.translation.y, yaw)
    }
}

/// The pose at `t_s` by constant velocity in the world: the translation
/// and the turn from `(t_a, a)` to `(t_b, b)` carried on from `b` for
/// `t_s - t_b` at the same rates. Without a usable interval, `b` itself.
pub fn extrapolate(t_a: f64, a: &Se2, t_b: f64, b: &Se2, t_s: f64) -> Se2 {
    let dt = t_b - t_a;
    if !(dt > 0.0) || !(t_s >= t_b) {
        return *b;
    }
    let k = (t_s - t_b) / dt;
    Se2::new(
        b.x + k * (b.x - a.x),
        b.y + k * (b.y - a.y),
        wrap_angle(b.theta + k * wrap_angle(b.theta - a.theta)),
    )
}
