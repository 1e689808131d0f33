//! The tests' own tiny world: line segments, an LMS111-like scanner
//! ray-cast against them with seeded Gaussian noise, and smooth drives.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::se2::Se2;
use crate::scan::ScanFrame;

pub type Segment = ([f64; 2], [f64; 2]);

/// The closed polygon through `corners`.
pub fn polygon(corners: &[[f64; 2]]) -> Vec<Segment> {
    (0..corners.len())
        .map(|i| (corners[i], corners[(i + 1) % corners.len()]))
        .collect()
}

/// An axis-aligned box from its lower-left corner and size.
pub fn rectangle(x: f64, y: f64, w: f64, h: f64) -> Vec<Segment> {
    polygon(&[[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
}

/// A round pillar as a 12-gon.
pub fn pillar(cx: f64, cy: f64, r: f64) -> Vec<Segment> {
    let corners: Vec<[f64; 2]> = (0..12)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 12.0;
            [cx + r * a.cos(), cy + r * a.sin()]
        })
        .collect();
    polygon(&corners)
}

/// An 8 × 6 m room with two boxes and two pillars away from the drive.
pub fn room() -> Vec<Segment> {
    let mut s = rectangle(0.0, 0.0, 8.0, 6.0);
    s.extend(rectangle(0.6, 0.5, 0.8, 0.5));
    s.extend(rectangle(6.8, 4.6, 0.6, 0.9));
    s.extend(pillar(4.0, 3.0, 0.2));
    s.extend(pillar(6.6, 0.9, 0.15));
    s
}

/// A straight corridor 2.2 m wide and 30 m long along x, closed at both ends.
pub fn corridor() -> Vec<Segment> {
    rectangle(0.0, -1.1, 30.0, 2.2)
}

/// Range from `o` along the unit direction `d` to the nearest segment.
fn cast(scene: &[Segment], o: [f64; 2], d: [f64; 2]) -> Option<f64> {
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let mut best: Option<f64> = None;
    for (a, b) in scene {
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = cross(d, e);
        if den.abs() < 1e-12 {
            continue;
        }
        let ao = [a[0] - o[0], a[1] - o[1]];
        let r = cross(ao, e) / den;
        let s = cross(ao, d) / den;
        if r > 0.0 && (0.0..=1.0).contains(&s) && best.is_none_or(|b| r < b) {
            best = Some(r);
        }
    }
    best
}

/// An LMS111-like scan (541 beams, ±135°, 0.5°, 0.5–20 m) from `pose` with
/// Gaussian range noise of `sigma_m`.
pub fn scan(
    scene: &[Segment],
    pose: &Se2,
    stamp_s: Option<f64>,
    sigma_m: f64,
    rng: &mut ChaCha8Rng,
) -> ScanFrame {
    let angle_min_rad = -135f64.to_radians();
    let angle_increment_rad = 0.5f64.to_radians();
    let noise = Normal::new(0.0, sigma_m.max(1e-300)).ok();
    let ranges_m = (0..541)
        .map(|i| {
            let b = pose.theta + angle_min_rad + i as f64 * angle_increment_rad;
            match cast(scene, [pose.x, pose.y], [b.cos(), b.sin()]) {
                Some(r) if (0.5..=20.0).contains(&r) => {
                    r + noise.as_ref().map_or(0.0, |n| n.sample(rng))
                }
                _ => f64::NAN,
            }
        })
        .collect();
    ScanFrame {
        stamp_s,
        angle_min_rad,
        angle_increment_rad,
        range_min_m: 0.5,
        range_max_m: 20.0,
        ranges_m,
        intensities: None,
        time_increment_s: None,
    }
}

/// The scans of a drive: `pose_at(t)` sampled at `rate_hz` for `duration_s`.
pub fn drive(
    scene: &[Segment],
    pose_at: impl Fn(f64) -> Se2,
    duration_s: f64,
    rate_hz: f64,
    seed: u64,
) -> (Vec<Se2>, Vec<ScanFrame>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = (duration_s * rate_hz).round() as usize + 1;
    (0..n)
        .map(|k| {
            let t = k as f64 / rate_hz;
            let pose = pose_at(t);
            (pose, scan(scene, &pose, Some(t), 0.012, &mut rng))
        })
        .unzip()
}

/// A pose moving along the curve `position(t)`, facing where it goes.
pub fn along(position: impl Fn(f64) -> [f64; 2], t: f64) -> Se2 {
    let h = 1e-4;
    let (a, b, p) = (position(t - h), position(t + h), position(t));
    Se2::new(p[0], p[1], (b[1] - a[1]).atan2(b[0] - a[0]))
}

/// A loop round the room's middle, 0.45–0.8 m/s, speeding up and slowing down.
pub fn room_loop(t: f64) -> Se2 {
    along(
        |t| {
            let phase =
                std::f64::consts::TAU * t / 20.0 + 0.15 * (std::f64::consts::TAU * t / 9.0).sin();
            [4.0 + 2.3 * phase.cos(), 3.0 + 1.5 * phase.sin()]
        },
        t,
    )
}

/// Down the corridor at 0.5 m/s from 0.5 m off its closed end, weaving ±0.3 m.
pub fn corridor_weave(t: f64) -> Se2 {
    along(
        |t| [0.5 + 0.5 * t, 0.3 * (std::f64::consts::TAU * t / 8.0).sin()],
        t,
    )
}
