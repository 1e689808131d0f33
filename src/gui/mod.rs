//! The desktop GUI (eframe/egui), behind the `gui` feature. It adds no
//! numerics: every number it shows comes from the core. Panels draw from
//! the model and push commands; the app applies them after drawing, and
//! all file work, segmentation and solving run on worker threads. See
//! ARCHITECTURE.md for the module table and the flow of a command.

mod app;
pub mod bag_jobs;
pub mod command;
pub mod config;
mod dialogs;
pub mod format;
pub mod jobs;
pub mod model;
mod panels;
mod plot;
mod widgets;
pub mod worker;

pub use app::{AppOptions, CalibApp, UiReply};
pub use command::{CaptureId, Command, ModelCommand, UiCommand};
pub use panels::{
    clipboard_matrix, clipboard_pose, default_out_dir, CentralTab, JudgeMode, BAG_WINDOW_TITLE,
    ESTIMATE_OFFSETS_LABEL, EXPORT_AS_LABEL, EXPORT_LABEL, H0_LABEL, IMPORT_LABEL, LEVEL_LABEL,
    PLAUSIBLE_TEXT, REPORT_LABEL, RESULT_HEADING, SIXDOF_LABEL,
};
pub use panels::{
    next_capture_dir, CAPTURE_LABEL, CONNECT_LABEL, DISCONNECT_LABEL, LIVE_WINDOW_TITLE,
};
pub use panels::{
    DrivePanel, DriveView, CUT_LABEL, DRIVE_BUTTON_LABEL, DRIVE_WINDOW_TITLE, EXPORT_CLOUD_LABEL,
    RECONSTRUCT_LABEL,
};
pub use widgets::TOTAL_SIGMA_LABEL;

/// Opens the GUI window and runs until it is closed.
pub fn run(options: AppOptions) -> anyhow::Result<()> {
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("dual-lidar-calib")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([1024.0, 700.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native(
        "dual-lidar-calib",
        native,
        Box::new(move |cc| Ok(Box::new(CalibApp::new(&cc.egui_ctx, options)))),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the GUI window: {e}"))
}
