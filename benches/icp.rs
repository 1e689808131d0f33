//! The built-in scan matcher's speed: 20 s of an LMS111-like lidar
//! (541 beams, ±135°, 0.5°, σ = 12 mm) at 50 Hz driving a loop in an
//! 8 × 6 m room with boxes and pillars; throughput in scans per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::TAU;
use std::hint::black_box;

use dual_lidar_calib::scan::ScanFrame;
use dual_lidar_calib::trajectory::icp::{trajectory_from_scans, IcpSettings};

type Segment = ([f64; 2], [f64; 2]);

fn rectangle(x: f64, y: f64, w: f64, h: f64) -> Vec<Segment> {
    let c = [[x, y], [x + w, y], [x + w, y + h], [x, y + h]];
    (0..4).map(|i| (c[i], c[(i + 1) % 4])).collect()
}

fn room() -> Vec<Segment> {
    let mut s = rectangle(0.0, 0.0, 8.0, 6.0);
    s.extend(rectangle(0.6, 0.5, 0.8, 0.5));
    s.extend(rectangle(6.8, 4.6, 0.6, 0.9));
    s.extend(rectangle(3.8, 2.8, 0.4, 0.4));
    s
}

fn cast(scene: &[Segment], o: [f64; 2], d: [f64; 2]) -> Option<f64> {
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    scene
        .iter()
        .filter_map(|(a, b)| {
            let e = [b[0] - a[0], b[1] - a[1]];
            let den = cross(d, e);
            let ao = [a[0] - o[0], a[1] - o[1]];
            let (r, s) = (cross(ao, e) / den, cross(ao, d) / den);
            (den.abs() > 1e-12 && r > 0.0 && (0.0..=1.0).contains(&s)).then_some(r)
        })
        .min_by(f64::total_cmp)
}

fn frames(duration_s: f64, rate_hz: f64) -> Vec<ScanFrame> {
    let scene = room();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, 0.012).unwrap();
    let position = |t: f64| {
        let phase = TAU * t / 20.0 + 0.15 * (TAU * t / 9.0).sin();
        [4.0 + 2.3 * phase.cos(), 3.0 + 1.5 * phase.sin()]
    };
    (0..(duration_s * rate_hz) as usize)
        .map(|k| {
            let t = k as f64 / rate_hz;
            let (a, b, p) = (position(t - 1e-4), position(t + 1e-4), position(t));
            let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
            let ranges_m = (0..541)
                .map(|i| {
                    let bearing = heading + (-135.0 + 0.5 * i as f64).to_radians();
                    cast(&scene, p, [bearing.cos(), bearing.sin()])
                        .filter(|r| (0.5..=20.0).contains(r))
                        .map_or(f64::NAN, |r| r + noise.sample(&mut rng))
                })
                .collect();
            ScanFrame {
                stamp_s: Some(t),
                angle_min_rad: -135f64.to_radians(),
                angle_increment_rad: 0.5f64.to_radians(),
                range_min_m: 0.5,
                range_max_m: 20.0,
                ranges_m,
                intensities: None,
                time_increment_s: None,
            }
        })
        .collect()
}

fn bench_icp(c: &mut Criterion) {
    let frames = frames(20.0, 50.0);
    let settings = IcpSettings::default();
    let mut group = c.benchmark_group("icp");
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames.len() as u64));
    group.bench_function("room_loop_50hz_1000_scans", |b| {
        b.iter(|| {
            let result = trajectory_from_scans(black_box(&frames), &settings, &mut |_, _| true)
                .expect("the benchmark's scans match");
            black_box(result.trajectory.len())
        })
    });
    group.finish();
}

criterion_group!(benches, bench_icp);
criterion_main!(benches);
