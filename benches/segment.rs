//! Segmentation throughput on a synthetic scan: a room, the three-plane
//! target's corner 2 m ahead, a few pieces of clutter, ±120° at 0.35°
//! (~690 beams), 1 cm Gaussian range noise.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::hint::black_box;

use dual_lidar_calib::scan::ScanPoint;
use dual_lidar_calib::segment::{segment_scan, SegmentMethod, SegmentParams};

type Wall = (Point2<f64>, Point2<f64>);

/// Range at which the ray from the origin at `bearing` hits `wall`.
fn cast(wall: &Wall, bearing: f64) -> Option<f64> {
    let u = Vector2::new(bearing.cos(), bearing.sin());
    let d = wall.1 - wall.0;
    let a = wall.0.coords;
    let cross = |p: Vector2<f64>, q: Vector2<f64>| p.x * q.y - p.y * q.x;
    let den = cross(u, d);
    if den.abs() < 1e-12 {
        return None;
    }
    let r = cross(a, d) / den;
    let t = cross(a, u) / den;
    (r > 0.0 && (0.0..=1.0).contains(&t)).then_some(r)
}

/// The closed polygon through `corners` as walls.
fn polygon(corners: &[(f64, f64)]) -> Vec<Wall> {
    (0..corners.len())
        .map(|i| {
            let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
            (Point2::new(a.0, a.1), Point2::new(b.0, b.1))
        })
        .collect()
}

fn scene() -> Vec<Wall> {
    let mut walls = polygon(&[(-3.0, -3.5), (5.0, -3.5), (5.0, 4.0), (-3.0, 4.0)]);
    // the target's corner: vertex 2 m ahead, faces 0.8 m, opening to the sensor
    let vertex = Point2::new(2.0, 0.1);
    let s = std::f64::consts::FRAC_1_SQRT_2 * 0.8;
    walls.push((vertex, vertex + Vector2::new(-s, s)));
    walls.push((vertex, vertex + Vector2::new(-s, -s)));
    // clutter: a post, a box, a cabinet against the wall
    walls.extend(polygon(&[
        (1.0, -1.6),
        (1.1, -1.6),
        (1.1, -1.5),
        (1.0, -1.5),
    ]));
    walls.extend(polygon(&[
        (-1.2, 2.0),
        (-0.9, 2.0),
        (-0.9, 2.2),
        (-1.2, 2.2),
    ]));
    walls.extend(polygon(&[(3.0, 3.6), (4.0, 3.6), (4.0, 4.0), (3.0, 4.0)]));
    walls
}

fn scan_points() -> Vec<ScanPoint> {
    let walls = scene();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let noise = Normal::new(0.0, 0.01).unwrap();
    let (min, inc) = (-120f64.to_radians(), 0.35f64.to_radians());
    let n_beams = (240.0 / 0.35) as usize + 1;
    (0..n_beams)
        .filter_map(|beam| {
            let bearing_rad = min + beam as f64 * inc;
            let r = walls
                .iter()
                .filter_map(|w| cast(w, bearing_rad))
                .min_by(f64::total_cmp)?;
            let range_m = r + noise.sample(&mut rng);
            Some(ScanPoint {
                beam,
                bearing_rad,
                range_m,
                xy: Point2::new(range_m * bearing_rad.cos(), range_m * bearing_rad.sin()),
                samples: 1,
            })
        })
        .collect()
}

fn bench_segment(c: &mut Criterion) {
    let points = scan_points();
    // the scene is realistic: walls, the target's two faces, clutter
    assert!(segment_scan(&points, &SegmentParams::default()).len() >= 10);
    let mut group = c.benchmark_group("segment");
    group.throughput(Throughput::Elements(points.len() as u64));
    for (name, method) in [
        ("robust", SegmentMethod::Robust),
        ("paper", SegmentMethod::Paper),
    ] {
        let params = SegmentParams {
            method,
            ..SegmentParams::default()
        };
        group.bench_function(name, |b| {
            b.iter(|| segment_scan(black_box(&points), black_box(&params)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_segment);
criterion_main!(benches);
