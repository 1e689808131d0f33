//! Shared harness helpers for the GUI tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use dual_lidar_calib::gui::{AppOptions, CalibApp, Command};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

pub fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_scans/paper")
}

pub fn options(captures: Vec<PathBuf>) -> AppOptions {
    AppOptions {
        captures,
        rough: Some(sample().join("rough.json")),
        solve: false,
        restore: false,
        config_dir: None,
        show_frame_time: false,
        bag: None,
        live: None,
        drive: None,
    }
}

pub type App = Option<CalibApp>;

pub fn harness(options: AppOptions) -> Harness<'static, App> {
    harness_sized(options, [1280.0, 800.0])
}

/// The app in a window of `size` points, after its first frame.
pub fn harness_sized(options: AppOptions, size: [f32; 2]) -> Harness<'static, App> {
    let mut h = Harness::builder().with_size(size).build_ui_state(
        move |ui, app: &mut App| {
            let app = app.get_or_insert_with(|| CalibApp::new(ui.ctx(), options.clone()));
            app.frame_ui(ui);
        },
        None,
    );
    h.step();
    h
}

pub fn app<'a>(h: &'a Harness<'static, App>) -> &'a CalibApp {
    h.state().as_ref().expect("app created on the first frame")
}

pub fn push(h: &mut Harness<'static, App>, command: impl Into<Command>) {
    h.state_mut().as_mut().expect("app").push(command);
}

/// Steps until every background job has answered (bounded).
pub fn settle(h: &mut Harness<'static, App>) {
    for _ in 0..2000 {
        h.step();
        if app(h).is_idle() {
            h.step();
            if app(h).is_idle() {
                return;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("background jobs did not finish in time");
}

pub fn loaded_sample() -> Harness<'static, App> {
    let mut h = harness(options(vec![sample().join("placement_1")]));
    settle(&mut h);
    h
}

pub fn pose_diff(a: &nalgebra::Isometry3<f64>, b: &nalgebra::Isometry3<f64>) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).norm()
}

/// Presses a button by its label: a pointer click where it is on screen,
/// the accessibility "click" action where it is scrolled out of view.
pub fn click(h: &mut Harness<'static, App>, label: &str) {
    h.get_by_label(label).scroll_to_me();
    // Let the scroll animation finish before aiming at the widget.
    for _ in 0..30 {
        h.step();
    }
    let node = h.get_by_label(label);
    let visible = h.ctx.content_rect().contains_rect(node.rect());
    if visible {
        node.click();
    } else {
        node.click_accesskit();
    }
    h.step();
    h.step();
}

/// The core's one calibration entry point on capture directories, as the
/// CLI's `solve` calls it (each directory's `assignment.json` or the
/// automatic one): the refinement the GUI must show.
pub fn core_calibrate(
    dirs: &[PathBuf],
    rough_file: &Path,
    mode: dual_lidar_calib::refine::RefineMode,
    excluded: Vec<usize>,
) -> dual_lidar_calib::refine::Refinement {
    use dual_lidar_calib::calibrate::{calibrate, CalibrationInput, CalibrationSettings};
    let rough = dual_lidar_calib::io::read_rough_pose(rough_file).expect("rough pose");
    let loaded: Vec<_> = dirs
        .iter()
        .map(|d| dual_lidar_calib::io::load_capture_dir(d).expect("capture"))
        .collect();
    let inputs: Vec<CalibrationInput> = loaded
        .iter()
        .map(|c| CalibrationInput::new(Some(&c.dir), &c.capture, c.assignment))
        .collect();
    let settings = CalibrationSettings {
        mode,
        excluded,
        ..CalibrationSettings::default()
    };
    calibrate(&inputs, &rough, Some(rough_file), &settings)
        .expect("calibrate")
        .refinement
        .expect("refined")
}

/// The automatic assignment of the first capture.
pub fn first_auto(h: &Harness<'static, App>) -> dual_lidar_calib::assign::AutoAssignment {
    app(h).state().captures[0]
        .auto()
        .cloned()
        .expect("analysed")
        .expect("an automatic assignment")
}

/// Presses or releases the primary button at `pos`.
pub fn pointer_button(h: &mut Harness<'static, App>, pos: egui::Pos2, pressed: bool) {
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: Default::default(),
    });
}

/// A pointer click at `pos` (press and release in one frame).
pub fn click_at(h: &mut Harness<'static, App>, pos: egui::Pos2) {
    pointer_button(h, pos, true);
    pointer_button(h, pos, false);
}

/// The window manager asks the window to close.
pub fn request_close(h: &mut Harness<'static, App>) {
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
}

/// Replaces the text of the field labelled `label` (focus, select all, type).
#[allow(dead_code)]
pub fn replace_text(h: &mut Harness<'static, App>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.step();
    h.get_by_label(label).type_text(text);
    h.step();
}
