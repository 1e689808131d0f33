//! Reconstruction throughput (issue 11): 10 minutes of URG-04LX data
//! (6000 scans of 682 beams at 10 Hz) looping round the cube room, placed
//! beam by beam by the 50 Hz trajectory into the quality and display
//! voxel grids. The target: under 2 s. Also the drive check as the GUI runs
//! it (rough + calibrated, planes, clouds) without sweeps.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use dual_lidar_calib::reconstruct::drive::{analyse_drive, Candidate, DriveData, DriveSettings};
use dual_lidar_calib::reconstruct::{reconstruct, ReconstructSettings};
use dual_lidar_calib::sim::drive::{simulate_drive, DriveConfig};

fn bench(c: &mut Criterion) {
    let drive = simulate_drive(&DriveConfig {
        duration_s: Some(600.0),
        ..DriveConfig::cube_room()
    })
    .expect("the cube room drive simulates");
    let frames = &drive.acquisition.frames;
    assert!(frames.len() >= 6000, "{} scans", frames.len());
    let frames = &frames[..6000];
    let extrinsic = drive.truth.positioning_from_acquisition;
    let mut group = c.benchmark_group("reconstruct");
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames.len() as u64));
    group.bench_function("6000 URG scans", |b| {
        b.iter(|| {
            let r = reconstruct(
                frames,
                &drive.trajectory,
                &extrinsic,
                &ReconstructSettings::default(),
                None,
                &mut |_| {},
            )
            .expect("reconstructs");
            black_box(r.points)
        })
    });
    let data = DriveData {
        acquisition: dual_lidar_calib::scan::Scan {
            frames: frames.to_vec(),
            ..drive.acquisition.clone()
        },
        trajectory: drive.trajectory.clone(),
        trajectory_source: "simulated".into(),
    };
    let candidates = [
        Candidate::new("rough", drive.truth.rough),
        Candidate::new("calibrated", extrinsic),
    ];
    group.bench_function("drive check, 6000 scans, rough + calibrated", |b| {
        b.iter(|| {
            let report = analyse_drive(
                &data,
                &candidates,
                &DriveSettings::default(),
                None,
                &|_, _| {},
            )
            .expect("analyses");
            black_box(report.candidates.len())
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
