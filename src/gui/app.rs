//! The app: its model, the command queue, the worker, and the frame loop
//! (poll replies → draw panels, which push commands → apply commands).

use std::path::PathBuf;

use super::command::{CaptureId, Command};
use super::config::ConfigStore;
use super::state::AppState;
use super::worker::Worker;
use super::{
    assignment_panel, captures_panel, export, joint_panel, judge_panel, result_panel, rough_panel,
    scan_view, segment_panel,
};
use crate::assign::Role;
use crate::io::session::CaptureSource;

/// How the app starts.
#[derive(Debug, Clone, Default)]
pub struct AppOptions {
    /// Capture directories to open.
    pub captures: Vec<PathBuf>,
    /// A rough pose file to read.
    pub rough: Option<PathBuf>,
    /// Solve each capture as soon as it is ready.
    pub solve: bool,
    /// Reopen the last session (when no captures are given).
    pub restore: bool,
    /// Where the GUI's own settings live; `None` reads and writes none.
    pub config_dir: Option<PathBuf>,
    /// Show the frame time in the status bar (off for image snapshots).
    pub show_frame_time: bool,
}

/// Which big view the centre shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CentralTab {
    Scans,
    Judge,
}

/// Before/after choice of the judge views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JudgeMode {
    Rough,
    Calibrated,
    SideBySide,
}

/// What only the widgets need: typed text, tabs, view toggles.
#[derive(Debug, Clone)]
pub struct UiState {
    pub capture_path: String,
    pub positioning_path: String,
    pub acquisition_path: String,
    pub rough_path: String,
    pub session_path: String,
    pub export_path: String,
    /// x, y, z (mm), roll, pitch, yaw (°) as typed.
    pub rough_fields: [String; 6],
    /// A rough field was typed in since the pose was last applied.
    pub rough_edited: bool,
    pub z_field: String,
    pub tab: CentralTab,
    pub judge_mode: JudgeMode,
    pub quit_dialog: bool,
    pub quit_confirmed: bool,
    /// A window edge being dragged in a scan view: role, which edge (0 min, 1 max).
    pub dragging: Option<(Role, usize)>,
    /// Scan views start zoomed on the assigned faces (else the whole scan).
    pub zoom_target: bool,
    /// Reset the scan views' bounds on the next frame.
    pub reset_scan_views: bool,
    /// CPU time of the last frames' `frame_ui` (ms, smoothed).
    pub frame_ms: f32,
}

impl Default for UiState {
    fn default() -> Self {
        UiState {
            capture_path: String::new(),
            positioning_path: String::new(),
            acquisition_path: String::new(),
            rough_path: String::new(),
            session_path: String::new(),
            export_path: "calibration.json".into(),
            rough_fields: Default::default(),
            rough_edited: false,
            z_field: String::new(),
            tab: CentralTab::Scans,
            judge_mode: JudgeMode::SideBySide,
            quit_dialog: false,
            quit_confirmed: false,
            dragging: None,
            zoom_target: true,
            reset_scan_views: false,
            frame_ms: 0.0,
        }
    }
}

/// The calibration GUI.
pub struct CalibApp {
    pub(super) state: AppState,
    pub(super) ui: UiState,
    pub(super) commands: Vec<Command>,
    pub(super) worker: Worker,
    pub(super) config: Option<ConfigStore>,
    pub(super) ctx: egui::Context,
    /// Solve captures as they become ready (`--solve`).
    pub(super) solve_on_load: bool,
    show_frame_time: bool,
}

impl CalibApp {
    pub fn new(ctx: &egui::Context, options: AppOptions) -> Self {
        let config = options.config_dir.as_deref().map(ConfigStore::open);
        let mut app = CalibApp {
            state: AppState::default(),
            ui: UiState::default(),
            commands: Vec::new(),
            worker: Worker::new(ctx),
            config,
            ctx: ctx.clone(),
            solve_on_load: options.solve,
            show_frame_time: options.show_frame_time,
        };
        if let Some(dark) = app.config.as_ref().and_then(|c| c.config.dark) {
            app.state.dark = dark;
        }
        app.apply_theme();
        if let Some(rough) = options.rough {
            app.ui.rough_path = rough.display().to_string();
            app.push(Command::LoadRoughFile(rough));
        }
        if !options.captures.is_empty() {
            for dir in options.captures {
                app.push(Command::LoadCapture(CaptureSource::Dir { dir }));
            }
        } else if options.restore {
            if let Some(path) = app.config.as_ref().and_then(|c| c.session_to_restore()) {
                app.push(Command::LoadSession(path));
            }
        }
        app.apply_commands();
        app
    }

    /// Queues a command (applied after the next frame's panels are drawn, or by `apply_commands`).
    pub fn push(&mut self, command: Command) {
        self.commands.push(command);
    }

    /// Applies the queued commands now.
    pub fn apply_commands(&mut self) {
        while !self.commands.is_empty() {
            let commands = std::mem::take(&mut self.commands);
            for command in commands {
                self.apply(command);
            }
        }
    }

    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// Background jobs still running.
    pub fn busy(&self) -> usize {
        self.worker.busy()
    }

    /// No job running and no command waiting.
    pub fn is_idle(&self) -> bool {
        self.worker.busy() == 0 && self.commands.is_empty()
    }

    /// Where a segment of the shown capture was drawn (screen points), for a
    /// click on it.
    pub fn segment_screen_pos(
        &self,
        sensor: crate::scan::SensorRole,
        id: usize,
    ) -> Option<egui::Pos2> {
        scan_view::segment_screen_pos(&self.ctx, self.state.shown()?, sensor, id)
    }

    /// The id of the capture shown.
    pub fn shown_id(&self) -> Option<CaptureId> {
        self.state.selected
    }

    pub(super) fn apply_theme(&self) {
        self.ctx.set_visuals(if self.state.dark {
            egui::Visuals::dark()
        } else {
            egui::Visuals::light()
        });
    }

    /// One frame: replies, panels, keys, commands, close request.
    pub fn frame_ui(&mut self, ui: &mut egui::Ui) {
        let start = std::time::Instant::now();
        for reply in self.worker.poll() {
            self.handle(reply);
        }
        self.apply_commands();
        let mut commands = Vec::new();
        self.panels_ui(ui, &mut commands);
        self.keys(ui.ctx(), &mut commands);
        self.dropped_files(ui.ctx(), &mut commands);
        self.commands.extend(commands);
        self.apply_commands();
        self.poll_joint();
        self.close_request(ui.ctx());
        if self.worker.busy() > 0 {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(50));
        }
        let ms = start.elapsed().as_secs_f32() * 1e3;
        self.ui.frame_ms = if self.ui.frame_ms == 0.0 {
            ms
        } else {
            0.9 * self.ui.frame_ms + 0.1 * ms
        };
    }

    /// Shows the scans or the before/after views.
    pub fn set_tab(&mut self, tab: CentralTab) {
        self.ui.tab = tab;
    }

    /// Smoothed CPU time of a frame (ms), as shown in the status bar.
    pub fn frame_ms(&self) -> f32 {
        self.ui.frame_ms
    }

    fn panels_ui(&mut self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        let recent = self
            .config
            .as_ref()
            .map(|c| c.config.recent_captures.clone())
            .unwrap_or_default();
        let busy = self.worker.busy();
        let frame_ms = self.show_frame_time.then_some(self.ui.frame_ms);
        let (state, ui_state) = (&self.state, &mut self.ui);
        egui::Panel::top("menu").show(ui, |ui| export::menu_bar_ui(ui, state, ui_state, commands));
        egui::Panel::bottom("status")
            .show(ui, |ui| export::status_bar_ui(ui, state, busy, frame_ms));
        egui::Panel::left("captures")
            .resizable(true)
            .default_size(260.0)
            .size_range(220.0..=360.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().id_salt("left").show(ui, |ui| {
                    captures_panel::captures_ui(ui, state, ui_state, &recent, commands);
                    ui.separator();
                    rough_panel::rough_ui(ui, state, ui_state, commands);
                    ui.separator();
                    export::session_ui(ui, ui_state, commands);
                });
            });
        egui::Panel::right("results")
            .resizable(true)
            .default_size(350.0)
            .size_range(300.0..=420.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .id_salt("right")
                    .show(ui, |ui| {
                        if joint_panel::has_joint(state) {
                            joint_panel::joint_ui(ui, state, commands);
                            ui.separator();
                        }
                        assignment_panel::assignment_ui(ui, state, commands);
                        ui.separator();
                        result_panel::result_ui(ui, state, ui_state, commands);
                        ui.separator();
                        export::export_ui(ui, state, ui_state, commands);
                    });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut ui_state.tab, CentralTab::Scans, "Scans");
                ui.selectable_value(&mut ui_state.tab, CentralTab::Judge, "Before / after");
            });
            ui.separator();
            match ui_state.tab {
                CentralTab::Scans => {
                    segment_panel::segment_ui(ui, state, commands);
                    scan_view::scans_ui(ui, state, ui_state, commands);
                }
                CentralTab::Judge => judge_panel::judge_ui(ui, state, ui_state),
            }
        });
        export::quit_dialog_ui(ui.ctx(), state, ui_state, commands);
    }

    /// Keys 1–5 give the selected segment a role, 0 / Delete clear its
    /// roles, Escape deselects, F5 or Ctrl+Enter solves.
    fn keys(&self, ctx: &egui::Context, commands: &mut Vec<Command>) {
        if ctx.text_edit_focused() {
            return;
        }
        let keys = [
            egui::Key::Num1,
            egui::Key::Num2,
            egui::Key::Num3,
            egui::Key::Num4,
            egui::Key::Num5,
        ];
        ctx.input(|i| {
            for (key, role) in keys.iter().zip(Role::ALL) {
                if i.key_pressed(*key) {
                    commands.push(Command::AssignRole(role));
                }
            }
            if i.key_pressed(egui::Key::Num0) || i.key_pressed(egui::Key::Delete) {
                commands.push(Command::ClearSelectedRoles);
            }
            if i.key_pressed(egui::Key::Escape) {
                commands.push(Command::SelectSegment(None));
            }
            if i.key_pressed(egui::Key::F5)
                || (i.modifiers.command && i.key_pressed(egui::Key::Enter))
            {
                commands.push(Command::Solve);
            }
        });
    }

    /// Dropped directories open as captures; dropped scan files open their
    /// directory; other files are read as a session or a rough pose.
    fn dropped_files(&self, ctx: &egui::Context, commands: &mut Vec<Command>) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for path in dropped {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().to_lowercase())
                .unwrap_or_default();
            if path.is_dir() {
                commands.push(Command::LoadCapture(CaptureSource::Dir { dir: path }));
            } else if stem == "positioning" || stem == "acquisition" {
                if let Some(dir) = path.parent() {
                    commands.push(Command::LoadCapture(CaptureSource::Dir {
                        dir: dir.to_path_buf(),
                    }));
                }
            } else if stem.contains("session") {
                commands.push(Command::LoadSession(path));
            } else {
                commands.push(Command::LoadRoughFile(path));
            }
        }
    }

    /// Refuses to close while a result is unsaved, until the operator decides.
    fn close_request(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && self.state.unsaved_result
            && !self.ui.quit_confirmed
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.ui.quit_dialog = true;
        }
    }
}

impl eframe::App for CalibApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame_ui(ui);
    }

    fn on_exit(&mut self) {
        self.autosave();
    }
}
