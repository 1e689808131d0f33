//! The one entry point on the bundled sample (3 placements × 20 frames of
//! the paper rig): the whole `solve` without loading, and where the time
//! goes (closed form only; with the refinement and budget; with the
//! squareness check and the advice). `cargo bench --bench calibrate`
//! (issue 7's target: the whole process under 50 ms on one core).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use dual_lidar_calib::calibrate::{calibrate, CalibrationInput, CalibrationSettings};
use dual_lidar_calib::io::{load_capture_dir, read_rough_pose};

fn bench_calibrate(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_scans/paper");
    let rough = match read_rough_pose(&root.join("rough.json")) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let loaded: Vec<_> = (1..=3)
        .map(
            |n| match load_capture_dir(&root.join(format!("placement_{n}"))) {
                Ok(l) => l,
                Err(e) => panic!("{e}"),
            },
        )
        .collect();
    let inputs: Vec<CalibrationInput> = loaded
        .iter()
        .map(|l| CalibrationInput::new(Some(&l.dir), &l.capture, l.assignment))
        .collect();
    let mut group = c.benchmark_group("calibrate_sample_3x20");
    for (name, settings) in [
        (
            "closed_form_only",
            CalibrationSettings {
                refine: false,
                ..CalibrationSettings::default()
            },
        ),
        (
            "refinement_and_budget",
            CalibrationSettings {
                checks_and_advice: false,
                ..CalibrationSettings::default()
            },
        ),
        ("everything", CalibrationSettings::default()),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| black_box(calibrate(black_box(&inputs), &rough, None, &settings).is_ok()))
        });
    }
    group.finish();
    group = c.benchmark_group("load_sample_3x20");
    group.bench_function("load_capture_dirs", |b| {
        b.iter(|| (1..=3).all(|n| load_capture_dir(&root.join(format!("placement_{n}"))).is_ok()))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench_calibrate
}
criterion_main!(benches);
