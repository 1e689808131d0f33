//! The whole solve per capture: a 20-frame capture of the paper rig parsed
//! from JSON text, averaged, segmented, auto-assigned and solved.
//! `cargo bench --bench pipeline`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dual_lidar_calib::pipeline::{solve_capture, PipelineSettings};
use dual_lidar_calib::scan::json::{parse_scan_json, to_json_string};
use dual_lidar_calib::scan::Capture;
use dual_lidar_calib::sim::{simulate, SimConfig};

fn bench_pipeline(c: &mut Criterion) {
    let sim = match simulate(&SimConfig::paper()) {
        Ok(sim) => sim,
        Err(e) => panic!("simulation failed: {e}"),
    };
    let capture = &sim.captures[0].capture;
    let positioning_text = to_json_string(&capture.positioning);
    let acquisition_text = to_json_string(&capture.acquisition);
    let settings = PipelineSettings::default();
    let rough = sim.rough;
    let bytes = (positioning_text.len() + acquisition_text.len()) as u64;

    let mut group = c.benchmark_group("capture_20_frames");
    group.throughput(Throughput::Bytes(bytes));
    group.bench_function("parse_json", |b| {
        b.iter(|| {
            let p = parse_scan_json(black_box(&positioning_text));
            let a = parse_scan_json(black_box(&acquisition_text));
            black_box((p.is_ok(), a.is_ok()))
        })
    });
    group.bench_function("average_segment_assign_solve", |b| {
        b.iter(|| black_box(solve_capture(black_box(capture), None, &rough, &settings).is_ok()))
    });
    group.bench_function("parse_average_segment_assign_solve", |b| {
        b.iter(|| {
            let (Ok(positioning), Ok(acquisition)) = (
                parse_scan_json(black_box(&positioning_text)),
                parse_scan_json(black_box(&acquisition_text)),
            ) else {
                return false;
            };
            let capture = Capture {
                positioning,
                acquisition,
            };
            solve_capture(&capture, None, &rough, &settings).is_ok()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_pipeline);
criterion_main!(benches);
