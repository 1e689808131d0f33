//! Property test: noise-free polylines of 2–4 long walls, concave or convex
//! corners of 30°–150°, seen without occlusion, come out as one exact
//! segment per wall.

use nalgebra::{Point2, Vector2};
use proptest::prelude::*;

use super::tests::assert_exact;
use super::testscan::{label_runs, scan, Scene};
use super::{segment_scan, SegmentParams};

/// Polyline parameters: first vertex (range, bearing), first wall's heading
/// relative to the perpendicular of the ray, wall lengths, signed turns.
#[derive(Debug, Clone)]
struct Polyline {
    range0: f64,
    bearing0_deg: f64,
    heading_deg: f64,
    lengths: Vec<f64>,
    turns_deg: Vec<f64>,
}

fn polyline() -> impl Strategy<Value = Polyline> {
    // more weight on 3 and 4 walls, which are more often rejected
    prop::sample::select(vec![2usize, 3, 3, 4, 4, 4]).prop_flat_map(|n| {
        (
            1.0..3.0f64,
            -80.0..-20.0f64,
            -50.0..50.0f64,
            prop::collection::vec(0.8..2.0f64, n),
            prop::collection::vec((30.0..150.0f64, any::<bool>()), n - 1),
        )
            .prop_map(
                |(range0, bearing0_deg, heading_deg, lengths, turns)| Polyline {
                    range0,
                    bearing0_deg,
                    heading_deg,
                    lengths,
                    turns_deg: turns
                        .into_iter()
                        .map(|(t, left)| if left { t } else { -t })
                        .collect(),
                },
            )
    })
}

fn rotate(v: Vector2<f64>, deg: f64) -> Vector2<f64> {
    let (s, c) = deg.to_radians().sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The walls, if every wall is seen whole (bearing increasing along the
/// polyline, so nothing occludes anything), not too obliquely (incidence
/// below 70°), within 0.5–8 m and inside the ±120° field of view.
fn walls(p: &Polyline) -> Option<Vec<(Point2<f64>, Point2<f64>)>> {
    let b0 = p.bearing0_deg.to_radians();
    let mut a = Point2::new(p.range0 * b0.cos(), p.range0 * b0.sin());
    let mut dir = rotate(a.coords.normalize(), 90.0 + p.heading_deg);
    let mut bearing = b0;
    let mut out = Vec::new();
    for (k, &len) in p.lengths.iter().enumerate() {
        if k > 0 {
            dir = rotate(dir, p.turns_deg[k - 1]);
        }
        let b = a + dir * len;
        let (ua, ub) = (a.coords.normalize(), b.coords.normalize());
        if !(0.5..8.0).contains(&b.coords.norm()) || cross(ua, ub) <= 0.0 {
            return None;
        }
        if cross(ua, dir).abs() < 0.34 || cross(ub, dir).abs() < 0.34 {
            return None;
        }
        bearing += cross(ua, ub).atan2(ua.dot(&ub));
        if bearing > 118f64.to_radians() {
            return None;
        }
        out.push((a, b));
        a = b;
    }
    Some(out)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        max_global_rejects: 100_000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn noise_free_polylines_give_one_exact_segment_per_wall(
        p in polyline(),
        spacing in prop::sample::select(vec![0.25, 0.35, 0.5]),
    ) {
        let Some(w) = walls(&p) else { return Err(TestCaseError::reject("occluded or oblique")) };
        let n_walls = w.len();
        let scene = Scene::new(w);
        let (pts, labels) = scan(&scene, spacing, 0.0, 0);
        let runs = label_runs(&labels);
        prop_assume!(runs.len() == n_walls);
        prop_assume!(runs.iter().all(|r| r.2 + 1 - r.1 >= 20));
        let segs = segment_scan(&pts, &SegmentParams::default());
        assert_exact(&scene, &pts, &labels, &segs);
    }
}
