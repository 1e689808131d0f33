//! Issue 8, finding 11: a GUI solve should cost what the CLI's does plus
//! drawing. On the bundled sample (3 placements × 20 frames):
//! - `cli_calibrate`: the core's `calibrate` as `dual-lidar-calib solve` runs it;
//! - `gui_model_solve_all`: the GUI's model from "Solve all" to the result
//!   (each placement's solve and the joint solve on worker threads, replies
//!   polled as the frame loop does), captures already loaded and segmented;
//! - `gui_frame`: one headless frame of the whole window with the result shown.
//!
//! `cargo bench --bench gui_solve`.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use dual_lidar_calib::calibrate::{calibrate, CalibrationInput, CalibrationSettings};
use dual_lidar_calib::gui::model::Model;
use dual_lidar_calib::gui::{AppOptions, CalibApp, ModelCommand};
use dual_lidar_calib::io::session::CaptureSource;
use dual_lidar_calib::io::{load_capture_dir, read_rough_pose};

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_scans/paper")
}

fn dirs() -> Vec<PathBuf> {
    (1..=3)
        .map(|n| sample().join(format!("placement_{n}")))
        .collect()
}

/// Polls until every job answered (the frame loop's `poll`, without drawing).
fn settle(model: &mut Model) {
    for _ in 0..100_000 {
        model.poll();
        if model.busy() == 0 {
            return;
        }
        std::thread::sleep(Duration::from_micros(50));
    }
    panic!("jobs did not finish");
}

fn loaded_model() -> Model {
    let mut model = Model::new(Arc::new(|| {}));
    let mut commands = vec![ModelCommand::LoadRoughFile(sample().join("rough.json"))];
    commands.extend(
        dirs()
            .into_iter()
            .map(|dir| ModelCommand::LoadCapture(CaptureSource::Dir { dir })),
    );
    model.apply_all(commands);
    settle(&mut model);
    settle(&mut model);
    model
}

fn bench(c: &mut Criterion) {
    let rough = match read_rough_pose(&sample().join("rough.json")) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let loaded: Vec<_> = dirs()
        .iter()
        .map(|d| match load_capture_dir(d) {
            Ok(l) => l,
            Err(e) => panic!("{e}"),
        })
        .collect();
    let inputs: Vec<CalibrationInput> = loaded
        .iter()
        .map(|l| CalibrationInput::new(Some(&l.dir), &l.capture, l.assignment))
        .collect();
    let mut group = c.benchmark_group("solve_sample_3x20");
    group.bench_function("cli_calibrate", |b| {
        b.iter(|| {
            black_box(calibrate(
                &inputs,
                &rough,
                None,
                &CalibrationSettings::default(),
            ))
        })
    });
    group.bench_function("gui_model_solve_all", |b| {
        b.iter_batched(
            loaded_model,
            |mut model| {
                model.apply_all([ModelCommand::SolveAll]);
                settle(&mut model);
                assert!(model.state.final_pose().is_some(), "a result");
                model
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();

    let options = AppOptions {
        captures: dirs(),
        rough: Some(sample().join("rough.json")),
        solve: true,
        ..AppOptions::default()
    };
    let mut h = egui_kittest::Harness::builder()
        .with_size([1280.0, 800.0])
        .build_ui_state(
            move |ui, app: &mut Option<CalibApp>| {
                let app = app.get_or_insert_with(|| CalibApp::new(ui.ctx(), options.clone()));
                app.frame_ui(ui);
            },
            None,
        );
    for _ in 0..2000 {
        h.step();
        let done = h
            .state()
            .as_ref()
            .is_some_and(|a| a.is_idle() && a.state().final_pose().is_some());
        if done {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    c.bench_function("gui_frame_1280x800_with_result", |b| b.iter(|| h.step()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
