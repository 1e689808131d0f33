//! The app: the model, the panels, the GUI's own settings, and the frame
//! loop: take replies → draw panels (they push commands) → keys and dropped
//! files → apply the commands → ask for another frame if anything changed,
//! so an applied command is seen at once, not at the next input event.

use std::path::PathBuf;
use std::sync::Arc;

use super::command::{CaptureId, Command, CommandSink, DialogPurpose, ModelCommand, UiCommand};
use super::config::ConfigStore;
use super::model::{AppState, Model};
use super::panels::{CentralTab, Panels, ViewContext};
use super::worker::Worker;
use crate::assign::Role;
use crate::io::session::{write_session, CaptureSource};

/// How the app starts.
#[derive(Debug, Clone, Default)]
pub struct AppOptions {
    /// Capture directories to open.
    pub captures: Vec<PathBuf>,
    /// A rough pose file to read (else `rough.json` is looked for beside the captures).
    pub rough: Option<PathBuf>,
    /// Solve each capture as soon as it is ready.
    pub solve: bool,
    /// Reopen the last session (when no captures are given).
    pub restore: bool,
    /// Where the GUI's own settings live; `None` reads and writes none.
    pub config_dir: Option<PathBuf>,
    /// Show the frame time in the status bar (off for image snapshots).
    pub show_frame_time: bool,
    /// A ROS bag to open in the bag window.
    pub bag: Option<PathBuf>,
    /// Device URLs (positioning, acquisition) to connect to in the live window.
    pub live: Option<(Option<String>, Option<String>)>,
    /// A drive to open in the drive check window and reconstruct at once.
    pub drive: Option<crate::reconstruct::files::DriveFiles>,
}

/// Replies of the app's own jobs (dialogs, its settings file).
#[derive(Debug)]
pub enum UiReply {
    Dialog {
        purpose: DialogPurpose,
        path: Option<PathBuf>,
    },
    ConfigWritten {
        path: PathBuf,
        result: Result<(), String>,
    },
}

/// The calibration GUI.
pub struct CalibApp {
    model: Model,
    panels: Panels,
    jobs: Worker<UiReply>,
    config: Option<ConfigStore>,
    ctx: egui::Context,
    dark: bool,
    show_frame_time: bool,
    frame_ms: f32,
    /// Commands pushed from outside the frame (start-up, tests).
    queued: Vec<Command>,
    /// Errors of the app's own jobs (shown with the model's messages).
    ui_errors: Vec<String>,
}

impl CalibApp {
    pub fn new(ctx: &egui::Context, options: AppOptions) -> Self {
        let config = options.config_dir.as_deref().map(ConfigStore::open);
        let waker_ctx = ctx.clone();
        let waker: super::worker::Waker = Arc::new(move || waker_ctx.request_repaint());
        let mut app = CalibApp {
            model: Model::new(waker.clone()),
            panels: Panels::default(),
            jobs: Worker::new(waker),
            dark: config.as_ref().and_then(|c| c.config.dark).unwrap_or(true),
            config,
            ctx: ctx.clone(),
            show_frame_time: options.show_frame_time,
            frame_ms: 0.0,
            queued: Vec::new(),
            ui_errors: Vec::new(),
        };
        app.model.state.solve_on_load = options.solve;
        app.apply_theme();
        // Labels are not selectable: a drag on a panel border resizes it
        // instead of selecting text (values are copied with the buttons).
        ctx.all_styles_mut(|s| s.interaction.selectable_labels = false);
        if let Some(rough) = options.rough {
            app.push(ModelCommand::LoadRoughFile(rough));
        }
        if !options.captures.is_empty() {
            for dir in options.captures {
                app.push(ModelCommand::LoadCapture(CaptureSource::Dir { dir }));
            }
        } else if options.restore {
            if let Some(path) = app.config.as_ref().and_then(|c| c.session_to_restore()) {
                app.push(ModelCommand::LoadSession(path));
            }
        }
        if let Some(bag) = options.bag {
            app.panels.bag.open = true;
            app.push(ModelCommand::Bag(crate::gui::command::BagCommand::Open(
                bag,
            )));
        }
        if let Some((positioning, acquisition)) = options.live {
            app.panels.live.open = true;
            app.push(ModelCommand::Live(
                crate::gui::command::LiveCommand::Connect {
                    positioning,
                    acquisition,
                },
            ));
        }
        if let Some(files) = options.drive {
            app.panels.drive.open_with(&files);
            if let Ok((files, settings)) = app.panels.drive.request() {
                app.push(ModelCommand::Drive(
                    crate::gui::command::DriveCommand::Run {
                        files: Box::new(files),
                        settings: Box::new(settings),
                    },
                ));
            }
        }
        app.apply_queued();
        app
    }

    /// Queues a command (applied after the next frame's panels are drawn, or by `apply_queued`).
    pub fn push(&mut self, command: impl Into<Command>) {
        self.queued.push(command.into());
    }

    /// Applies the queued commands now.
    pub fn apply_queued(&mut self) {
        let commands = std::mem::take(&mut self.queued);
        self.apply(commands);
    }

    pub fn state(&self) -> &AppState {
        &self.model.state
    }

    /// Whether the ROS bag window is shown.
    pub fn panels_bag_open(&self) -> bool {
        self.panels.bag.open
    }

    /// The whole state as a session.
    pub fn to_session(&self) -> crate::io::session::Session {
        self.model.to_session()
    }

    /// Background jobs still running.
    pub fn busy(&self) -> usize {
        self.model.busy() + self.jobs.busy()
    }

    /// No job running and no command waiting.
    pub fn is_idle(&self) -> bool {
        self.busy() == 0 && self.queued.is_empty()
    }

    /// Errors of the app's own jobs (its settings file, dialogs).
    pub fn ui_errors(&self) -> &[String] {
        &self.ui_errors
    }

    /// Where a segment of the shown capture was drawn (screen points), for a
    /// click on it.
    pub fn segment_screen_pos(
        &self,
        sensor: crate::scan::SensorRole,
        id: usize,
    ) -> Option<egui::Pos2> {
        super::panels::segment_screen_pos(&self.ctx, self.model.state.shown()?, sensor, id)
    }

    /// The id of the capture shown.
    pub fn shown_id(&self) -> Option<CaptureId> {
        self.model.state.selected
    }

    /// Shows the scans or the before/after views.
    pub fn set_tab(&mut self, tab: CentralTab) {
        self.panels.tab = tab;
    }

    /// Smoothed CPU time of a frame (ms), as shown in the status bar.
    pub fn frame_ms(&self) -> f32 {
        self.frame_ms
    }

    /// The quit question is open.
    pub fn quit_dialog_open(&self) -> bool {
        self.panels.quit_open()
    }

    /// Runs a job that panics (tests of the failure path).
    #[doc(hidden)]
    pub fn run_panicking_job(&mut self) {
        self.model.run_panicking_job();
    }

    fn apply_theme(&self) {
        self.ctx.set_visuals(if self.dark {
            egui::Visuals::dark()
        } else {
            egui::Visuals::light()
        });
    }

    /// One frame: replies, panels, keys, commands, close request.
    pub fn frame_ui(&mut self, ui: &mut egui::Ui) {
        let start = std::time::Instant::now();
        let mut changed = self.model.poll();
        for reply in self.jobs.poll() {
            changed = true;
            self.handle(reply);
        }
        self.apply_queued();
        let mut sink = CommandSink::default();
        let recent: &[PathBuf] = self
            .config
            .as_ref()
            .map_or(&[], |c| &c.config.recent_captures);
        let cx = ViewContext {
            state: &self.model.state,
            busy: self.model.busy() + self.jobs.busy(),
            recent,
            dark: self.dark,
            frame_ms: self.show_frame_time.then_some(self.frame_ms),
        };
        self.panels.ui(ui, &cx, &mut sink);
        keys(ui.ctx(), &mut sink);
        dropped_files(ui.ctx(), &mut sink);
        let commands = sink.take();
        changed |= !commands.is_empty();
        self.apply(commands);
        self.close_request(ui.ctx());
        if changed {
            // What the commands and replies changed is drawn in the next frame.
            ui.ctx().request_repaint();
        }
        if self.model.state.live.is_connected() {
            // Live scans: about 20 frames a second, whatever the devices' rates.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(50));
        }
        let ms = start.elapsed().as_secs_f32() * 1e3;
        self.frame_ms = if self.frame_ms == 0.0 {
            ms
        } else {
            0.9 * self.frame_ms + 0.1 * ms
        };
    }

    fn apply(&mut self, commands: Vec<Command>) {
        if commands.is_empty() {
            return;
        }
        let mut model = Vec::new();
        for command in commands {
            match command {
                Command::Model(c) => {
                    if let ModelCommand::LoadCapture(CaptureSource::Dir { dir }) = &c {
                        if let Some(store) = &mut self.config {
                            store.add_recent(dir);
                        }
                        self.save_config();
                    }
                    if let ModelCommand::SaveSession(path) | ModelCommand::LoadSession(path) = &c {
                        self.remember_session(path.clone());
                    }
                    model.push(c);
                }
                Command::Ui(c) => self.apply_ui(c),
            }
        }
        self.model.apply_all(model);
    }

    fn apply_ui(&mut self, command: UiCommand) {
        match command {
            UiCommand::Dialog(purpose) => self.jobs.run(
                "a file dialog",
                move |_| UiReply::Dialog {
                    purpose,
                    path: super::dialogs::pick(purpose),
                },
                move |_| UiReply::Dialog {
                    purpose,
                    path: None,
                },
            ),
            UiCommand::Copy { text, what } => {
                self.ctx.copy_text(text);
                self.model
                    .state
                    .info(format!("{what} copied to the clipboard"));
            }
            UiCommand::SetDark(dark) => {
                self.dark = dark;
                self.apply_theme();
                if let Some(c) = &mut self.config {
                    c.config.dark = Some(dark);
                }
                self.save_config();
            }
            UiCommand::QuitAnyway => {
                self.panels.quit.confirmed = true;
                self.panels.quit.open = false;
                self.ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            UiCommand::CancelQuit => self.panels.quit.open = false,
            UiCommand::ShowBagWindow => self.panels.bag.open = true,
            UiCommand::ShowLiveWindow => self.panels.live.open = true,
            UiCommand::ShowDriveWindow => self.panels.drive.open = true,
        }
    }

    fn handle(&mut self, reply: UiReply) {
        match reply {
            UiReply::Dialog { purpose, path } => match path {
                Some(path) => {
                    if let Some(c) = self.panels.dialog_answered(purpose, path) {
                        self.push(c);
                    }
                }
                None => self
                    .model
                    .state
                    .info("no file chosen (you can type the path instead)"),
            },
            UiReply::ConfigWritten { path, result } => {
                if let Err(e) = result {
                    let text = format!(
                        "the GUI's settings were not saved to {}: {e}",
                        path.display()
                    );
                    self.model.state.error(text.clone());
                    self.ui_errors.push(text);
                }
            }
        }
    }

    fn remember_session(&mut self, path: PathBuf) {
        if let Some(c) = &mut self.config {
            c.config.last_session = Some(path);
        }
        self.save_config();
    }

    /// Writes the GUI's settings file in the background (writes of the
    /// same file are serialised by the core's atomic write).
    fn save_config(&mut self) {
        let Some((path, text)) = self.config.as_ref().map(|c| c.to_write()) else {
            return;
        };
        let p = path.clone();
        self.jobs.run(
            "saving the GUI's settings",
            move |_| UiReply::ConfigWritten {
                result: ConfigStore::write(&path, &text).map_err(|e| e.to_string()),
                path,
            },
            move |error| UiReply::ConfigWritten {
                path: p.clone(),
                result: Err(error),
            },
        );
    }

    /// On quit: the session goes to the autosave file, which is reopened
    /// next time. The window is closing, so failures go to stderr.
    pub fn autosave(&mut self) {
        let session = self.model.to_session();
        let Some(store) = &mut self.config else {
            return;
        };
        let path = store.autosave_path();
        let written = std::fs::create_dir_all(&store.dir)
            .map_err(|e| format!("{}: {e}", store.dir.display()))
            .and_then(|()| write_session(&path, &session).map_err(|e| e.to_string()));
        match written {
            Ok(()) => {
                store.config.last_session = Some(path);
                let (config_path, text) = store.to_write();
                if let Err(e) = ConfigStore::write(&config_path, &text) {
                    eprintln!("dual-lidar-calib: settings not saved: {e}");
                }
            }
            Err(e) => eprintln!("dual-lidar-calib: session not autosaved: {e}"),
        }
    }

    /// Refuses to close while a result is unexported, until the operator decides.
    fn close_request(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && self.model.state.unsaved_result
            && !self.panels.quit.confirmed
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.panels.quit.open = true;
            ctx.request_repaint();
        }
    }
}

/// Keys 1–5 give the selected segment a role, 0 / Delete clear its roles,
/// Escape deselects, F5 or Ctrl+Enter solves, F6 or Ctrl+Shift+Enter solves all.
fn keys(ctx: &egui::Context, out: &mut CommandSink) {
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
                out.push(ModelCommand::AssignRole(role));
            }
        }
        if i.key_pressed(egui::Key::Num0) || i.key_pressed(egui::Key::Delete) {
            out.push(ModelCommand::ClearSelectedRoles);
        }
        if i.key_pressed(egui::Key::Escape) {
            out.push(ModelCommand::SelectSegment(None));
        }
        let enter = i.modifiers.command && i.key_pressed(egui::Key::Enter);
        if i.key_pressed(egui::Key::F6) || (enter && i.modifiers.shift) {
            out.push(ModelCommand::SolveAll);
        } else if i.key_pressed(egui::Key::F5) || enter {
            out.push(ModelCommand::Solve);
        }
    });
}

/// Dropped directories open as captures; dropped scan files open their
/// directory; other files are read as a session or a rough pose.
fn dropped_files(ctx: &egui::Context, out: &mut CommandSink) {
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
            out.push(ModelCommand::LoadCapture(CaptureSource::Dir { dir: path }));
        } else if stem == "positioning" || stem == "acquisition" {
            if let Some(dir) = path.parent() {
                out.push(ModelCommand::LoadCapture(CaptureSource::Dir {
                    dir: dir.to_path_buf(),
                }));
            }
        } else if stem.contains("session") {
            out.push(ModelCommand::LoadSession(path));
        } else {
            out.push(ModelCommand::LoadRoughFile(path));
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
