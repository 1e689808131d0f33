//! Image snapshots of the GUI (software-rendered with wgpu; needs Mesa).
//! Not in the default test run: `cargo test --features snapshots --test gui_snapshots`
//! (`UPDATE_SNAPSHOTS=1` rewrites the images in `tests/snapshots/`).
#![cfg(feature = "snapshots")]

use std::path::PathBuf;

use dual_lidar_calib::gui::{AppOptions, CalibApp, CentralTab, UiCommand};
use egui_kittest::Harness;

type App = Option<CalibApp>;

fn sample() -> PathBuf {
    // Relative (tests run in the package root), so the path shown in the images does not depend on the checkout.
    PathBuf::from("sample_scans/paper")
}

fn solved(size: [f32; 2], dark: bool) -> Harness<'static, App> {
    let options = AppOptions {
        captures: vec![sample().join("placement_1")],
        rough: Some(sample().join("rough.json")),
        solve: true,
        restore: false,
        config_dir: None,
        show_frame_time: false,
        bag: None,
        live: None,
        drive: None,
    };
    let mut h = Harness::builder().with_size(size).wgpu().build_ui_state(
        move |ui, app: &mut App| {
            let app = app.get_or_insert_with(|| CalibApp::new(ui.ctx(), options.clone()));
            app.frame_ui(ui);
        },
        None,
    );
    h.step();
    h.state_mut()
        .as_mut()
        .unwrap()
        .push(UiCommand::SetDark(dark));
    for _ in 0..2000 {
        h.step();
        let app = h.state().as_ref().unwrap();
        if app.is_idle()
            && app
                .state()
                .captures
                .iter()
                .all(|c| app.state().solution(c).is_some())
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    h.run_steps(3);
    h
}

#[test]
fn solved_sample_scans_view() {
    let mut h = solved([1280.0, 800.0], true);
    h.snapshot("solved_scans_1280_dark");
}

#[test]
fn solved_sample_judge_view_light() {
    let mut h = solved([1280.0, 800.0], false);
    h.state_mut().as_mut().unwrap().set_tab(CentralTab::Judge);
    h.run_steps(3);
    h.snapshot("solved_judge_1280_light");
}
