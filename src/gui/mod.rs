//! The desktop GUI (eframe/egui), behind the `gui` feature. It adds no
//! numerics: every number it shows comes from the core. Panels draw from
//! the model and push `Command`s; the app applies them after drawing, and
//! all file work, segmentation and solving run on worker threads.

mod app;
mod apply;
mod apply_files;
mod assignment_panel;
mod captures_panel;
pub mod command;
pub mod config;
mod dialogs;
mod export;
mod joint;
mod joint_panel;
mod judge_panel;
mod plot;
mod replies;
mod result_panel;
mod rough_panel;
mod scan_items;
mod scan_view;
mod segment_panel;
pub mod state;
pub mod worker;

pub use app::{AppOptions, CalibApp, CentralTab, JudgeMode};
pub use command::{CaptureId, Command};
pub use export::{clipboard_matrix, clipboard_pose, final_pose};

/// Opens the GUI window and runs until it is closed.
pub fn run(options: AppOptions) -> anyhow::Result<()> {
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("dual-lidar-calib")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([960.0, 600.0])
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
