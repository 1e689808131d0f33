//! The panels: each a small type that owns its own UI state (typed text,
//! toggles), draws from a read-only [`ViewContext`] and pushes commands
//! into a [`CommandSink`]. `Panels::ui` lays them out: menu and status bar,
//! inputs on the left, the result and the assignment on the right, scans or
//! before/after in the centre. Every side panel is resizable and scrolls
//! vertically (text wraps); wide tables scroll sideways on their own.

mod assignment;
mod bag;
mod captures;
mod context;
mod drive;
mod drive_views;
mod export;
mod joint;
mod judge;
mod live;
mod menu;
mod placement;
mod result;
mod rough;
mod scan_items;
mod scans;
mod segment;
mod session;

use std::path::PathBuf;

pub use assignment::PLAUSIBLE_TEXT;
pub use bag::{default_out_dir, BAG_WINDOW_TITLE, IMPORT_LABEL};
pub use captures::DRIVE_BUTTON_LABEL;
pub use context::ViewContext;
pub use drive::{
    DrivePanel, DriveView, CUT_LABEL, DRIVE_WINDOW_TITLE, EXPORT_CLOUD_LABEL, RECONSTRUCT_LABEL,
};
pub use export::{EXPORT_AS_LABEL, REPORT_LABEL};
pub use judge::JudgeMode;
pub use live::{
    next_capture_dir, CAPTURE_LABEL, CONNECT_LABEL, DISCONNECT_LABEL, LIVE_WINDOW_TITLE,
};
pub use result::{
    clipboard_matrix, clipboard_pose, ESTIMATE_OFFSETS_LABEL, EXPORT_LABEL, LEVEL_LABEL,
    RESULT_HEADING, SIXDOF_LABEL,
};
pub use scans::segment_screen_pos;
pub use segment::H0_LABEL;

use super::command::{CommandSink, DialogPurpose, ModelCommand};

/// Which big view the centre shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CentralTab {
    Scans,
    Judge,
}

/// Every panel with its own state.
pub struct Panels {
    pub tab: CentralTab,
    pub menu: menu::MenuBar,
    pub quit: menu::QuitDialog,
    pub captures: captures::CapturesPanel,
    pub rough: rough::RoughPanel,
    pub session: session::SessionPanel,
    pub segment: segment::SegmentPanel,
    pub scans: scans::ScansPanel,
    pub assignment: assignment::AssignmentPanel,
    pub placement: placement::PlacementPanel,
    pub joint: joint::JointPanel,
    pub result: result::ResultPanel,
    pub judge: judge::JudgePanel,
    pub bag: bag::BagPanel,
    pub live: live::LivePanel,
    pub drive: drive::DrivePanel,
    pub export: export::ExportPanel,
}

impl Default for Panels {
    fn default() -> Self {
        Panels {
            tab: CentralTab::Scans,
            menu: menu::MenuBar,
            quit: menu::QuitDialog::default(),
            captures: captures::CapturesPanel::default(),
            rough: rough::RoughPanel::default(),
            session: session::SessionPanel::default(),
            segment: segment::SegmentPanel,
            scans: scans::ScansPanel::default(),
            assignment: assignment::AssignmentPanel,
            placement: placement::PlacementPanel::default(),
            joint: joint::JointPanel,
            result: result::ResultPanel::default(),
            judge: judge::JudgePanel::default(),
            bag: bag::BagPanel::default(),
            live: live::LivePanel::default(),
            drive: drive::DrivePanel::default(),
            export: export::ExportPanel::default(),
        }
    }
}

impl Panels {
    /// Draws every panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        self.rough.sync(cx.state);
        self.placement.sync(cx.state);
        self.result.sync(cx.state, ui.ctx());
        self.session.sync(cx.state);
        egui::Panel::top("menu").show(ui, |ui| self.menu.ui(ui, cx, out));
        egui::Panel::bottom("status").show(ui, |ui| menu::status_bar(ui, cx));
        egui::Panel::left("inputs")
            .resizable(true)
            .default_size(240.0)
            .size_range(180.0..=480.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().id_salt("left").show(ui, |ui| {
                    self.captures.ui(ui, cx, out);
                    ui.separator();
                    self.rough.ui(ui, cx, out);
                    ui.separator();
                    self.session.ui(ui, out);
                });
            });
        egui::Panel::right("results")
            .resizable(true)
            .default_size(340.0)
            .size_range(240.0..=700.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .id_salt("right")
                    .show(ui, |ui| {
                        self.result.ui(ui, cx, out);
                        self.export.ui(ui, cx, &self.result.export_path, out);
                        ui.separator();
                        self.assignment.ui(ui, cx, out);
                        ui.separator();
                        self.placement.ui(ui, cx, out);
                        ui.separator();
                        self.joint.ui(ui, cx, out);
                    });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut self.tab, CentralTab::Scans, "Scans");
                ui.selectable_value(&mut self.tab, CentralTab::Judge, "Before / after");
            });
            ui.separator();
            match self.tab {
                CentralTab::Scans => {
                    self.segment.ui(ui, cx, out);
                    self.scans.ui(ui, cx, out);
                }
                CentralTab::Judge => self.judge.ui(ui, cx),
            }
        });
        self.bag.ui(ui.ctx(), cx, out);
        self.live.ui(ui.ctx(), cx, out);
        self.drive.ui(ui.ctx(), cx, out);
        self.quit.ui(ui.ctx(), cx, &self.result.export_path, out);
    }

    /// Fills the typed field a file dialog answered for; the command to run.
    pub fn dialog_answered(
        &mut self,
        purpose: DialogPurpose,
        path: PathBuf,
    ) -> Option<ModelCommand> {
        use crate::io::session::CaptureSource;
        let text = path.display().to_string();
        match purpose {
            DialogPurpose::CaptureDir => {
                self.captures.capture_path = text;
                Some(ModelCommand::LoadCapture(CaptureSource::Dir { dir: path }))
            }
            DialogPurpose::PositioningFile => {
                self.captures.positioning_path = text;
                None
            }
            DialogPurpose::AcquisitionFile => {
                self.captures.acquisition_path = text;
                None
            }
            DialogPurpose::RoughFile => {
                self.rough.path = text;
                Some(ModelCommand::LoadRoughFile(path))
            }
            DialogPurpose::OpenSession => {
                self.session.path = text;
                Some(ModelCommand::LoadSession(path))
            }
            DialogPurpose::SaveSession => {
                self.session.path = text;
                Some(ModelCommand::SaveSession(path))
            }
            DialogPurpose::BagFile | DialogPurpose::BagFolder => {
                self.bag.path = text;
                self.bag.open = true;
                Some(ModelCommand::Bag(crate::gui::command::BagCommand::Open(
                    path,
                )))
            }
            DialogPurpose::ExportAs => {
                self.export.format =
                    crate::export::ExportFormat::from_path(&path).unwrap_or(self.export.format);
                self.export.path = text;
                Some(ModelCommand::ExportAs {
                    format: self.export.format,
                    path,
                })
            }
            DialogPurpose::DriveAcquisition => {
                self.drive.acquisition = text;
                None
            }
            DialogPurpose::DrivePositioning => {
                self.drive.positioning = text;
                None
            }
            DialogPurpose::DriveTrajectory => {
                self.drive.trajectory = text;
                None
            }
            DialogPurpose::DriveCalibration => {
                self.drive.calibration = text;
                None
            }
            DialogPurpose::DriveCloud => {
                self.drive.cloud_path = text;
                None
            }
            DialogPurpose::LiveOutDir => {
                self.live.out_parent = text;
                None
            }
            DialogPurpose::BagOutDir => {
                self.bag.out_dir = text;
                None
            }
            DialogPurpose::ExportResult => {
                self.result.export_path = text;
                Some(ModelCommand::ExportResult(path))
            }
        }
    }

    /// The quit question is open.
    pub fn quit_open(&self) -> bool {
        self.quit.open
    }
}
