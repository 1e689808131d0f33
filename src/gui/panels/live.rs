//! The live lidars window: per role a device (SICK over TCP with host,
//! port and CoLa dialect; a Hokuyo on a serial port from the machine's
//! list or over TCP), Connect / Disconnect, each lidar's status in words
//! (state, rate in Hz, frames, drops, bad telegrams, the last error), both
//! scans live with their segments, and "Capture": N frames of both into a
//! new capture directory (progress bar, Cancel), then loaded as a capture.

use std::path::{Path, PathBuf};

use egui::{Color32, RichText};
use egui_plot::{Plot, Points};

use super::context::ViewContext;
use super::scan_items::{fov_items, points_items};
use crate::device::live::{LinkState, LiveStatus};
use crate::device::url::{HOKUYO_TCP_PORT, SICK_BINARY_PORT, SICK_PORT};
use crate::gui::command::{CommandSink, DialogPurpose, LiveCommand, ModelCommand};
use crate::gui::plot::{decimate, polyline, segment_color};
use crate::gui::widgets::path_field;
use crate::scan::SensorRole;

/// Title of the window.
pub const LIVE_WINDOW_TITLE: &str = "Live lidars";
pub const CONNECT_LABEL: &str = "Connect";
pub const DISCONNECT_LABEL: &str = "Disconnect";
pub const CAPTURE_LABEL: &str = "Capture";

/// What kind of device a role is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceChoice {
    None,
    Sick,
    HokuyoSerial,
    HokuyoTcp,
}

impl DeviceChoice {
    fn words(self) -> &'static str {
        match self {
            DeviceChoice::None => "not used",
            DeviceChoice::Sick => "SICK LMS1xx / TiM (Ethernet)",
            DeviceChoice::HokuyoSerial => "Hokuyo URG (USB serial)",
            DeviceChoice::HokuyoTcp => "Hokuyo URG (Ethernet)",
        }
    }
}

/// One role's typed device.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceForm {
    pub choice: DeviceChoice,
    pub host: String,
    pub port: String,
    pub cola_b: bool,
    pub serial: String,
}

impl DeviceForm {
    /// The device URL the form describes (`None` when unused or incomplete).
    pub fn url(&self) -> Option<String> {
        let host = self.host.trim();
        let port = self.port.trim();
        let with_port = |default: u16| {
            if port.is_empty() {
                format!("{host}:{default}")
            } else {
                format!("{host}:{port}")
            }
        };
        match self.choice {
            DeviceChoice::None => None,
            DeviceChoice::Sick if !host.is_empty() => Some(format!(
                "sick://{}?protocol={}",
                with_port(if self.cola_b {
                    SICK_BINARY_PORT
                } else {
                    SICK_PORT
                }),
                if self.cola_b { "cola-b" } else { "cola-a" }
            )),
            DeviceChoice::HokuyoSerial if !self.serial.trim().is_empty() => {
                Some(format!("hokuyo://{}", self.serial.trim()))
            }
            DeviceChoice::HokuyoTcp if !host.is_empty() => {
                Some(format!("hokuyo+tcp://{}", with_port(HOKUYO_TCP_PORT)))
            }
            _ => None,
        }
    }
}

/// The window's own state.
#[derive(Debug)]
pub struct LivePanel {
    pub open: bool,
    pub forms: [DeviceForm; 2],
    pub frames: usize,
    /// Where new capture directories go.
    pub out_parent: String,
    listed: bool,
}

impl Default for LivePanel {
    fn default() -> Self {
        LivePanel {
            open: false,
            forms: [
                DeviceForm {
                    choice: DeviceChoice::Sick,
                    host: "192.168.0.1".into(),
                    port: String::new(),
                    cola_b: false,
                    serial: String::new(),
                },
                DeviceForm {
                    choice: DeviceChoice::HokuyoSerial,
                    host: "192.168.0.10".into(),
                    port: String::new(),
                    cola_b: false,
                    serial: "/dev/ttyACM0".into(),
                },
            ],
            frames: 100,
            out_parent: "live_captures".into(),
            listed: false,
        }
    }
}

/// `parent/capture_N` for the first N not yet taken.
pub fn next_capture_dir(parent: &Path) -> PathBuf {
    (1..)
        .map(|n| parent.join(format!("capture_{n}")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| parent.join("capture"))
}

fn state_color(status: &LiveStatus, ui: &egui::Ui) -> Color32 {
    match status.state {
        LinkState::Streaming => Color32::from_rgb(60, 170, 80),
        LinkState::Connecting => Color32::from_rgb(200, 160, 40),
        LinkState::Retrying { .. } | LinkState::Stopped => ui.visuals().error_fg_color,
    }
}

impl LivePanel {
    pub fn ui(&mut self, ctx: &egui::Context, cx: &ViewContext, out: &mut CommandSink) {
        if !self.open {
            return;
        }
        if !self.listed {
            self.listed = true;
            out.push(ModelCommand::Live(LiveCommand::ListSerialPorts));
        }
        let mut open = self.open;
        egui::Window::new(LIVE_WINDOW_TITLE)
            .open(&mut open)
            .default_size([900.0, 620.0])
            .resizable(true)
            .show(ctx, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.contents(ui, cx, out));
            });
        self.open = open;
    }

    fn contents(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        let live = &cx.state.live;
        let connected = live.is_connected();
        ui.columns(2, |cols| {
            for (k, role) in [SensorRole::Positioning, SensorRole::Acquisition]
                .into_iter()
                .enumerate()
            {
                let ui = &mut cols[k];
                ui.strong(match role {
                    SensorRole::Positioning => "Positioning lidar (level)",
                    SensorRole::Acquisition => "Acquisition lidar (pitched)",
                });
                if connected {
                    // The device the rig runs, whatever the form says.
                    let url = live.snapshot.status(role).map(|s| s.url.clone());
                    ui.monospace(url.unwrap_or_else(|| "not used".into()));
                } else {
                    form_ui(ui, role, &mut self.forms[k], &live.serial_ports, out);
                }
                match live.snapshot.status(role) {
                    Some(status) => status_ui(ui, status),
                    None => {
                        ui.weak("not connected");
                    }
                }
            }
        });
        ui.horizontal(|ui| {
            if connected {
                if ui.button(DISCONNECT_LABEL).clicked() {
                    out.push(ModelCommand::Live(LiveCommand::Disconnect));
                }
            } else if ui
                .add_enabled(
                    self.forms.iter().any(|f| f.url().is_some()),
                    egui::Button::new(CONNECT_LABEL),
                )
                .clicked()
            {
                out.push(ModelCommand::Live(LiveCommand::Connect {
                    positioning: self.forms[0].url(),
                    acquisition: self.forms[1].url(),
                }));
            }
            if let Some(e) = &live.error {
                ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
            }
        });
        ui.separator();
        self.capture_ui(ui, cx, out);
        ui.separator();
        let width = (ui.available_width() - 12.0) / 2.0;
        let height = (ui.available_height() - 30.0).clamp(200.0, 420.0);
        ui.horizontal(|ui| {
            for role in [SensorRole::Positioning, SensorRole::Acquisition] {
                ui.vertical(|ui| live_plot(ui, cx, role, [width.max(150.0), height]));
            }
        });
    }

    fn capture_ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        let live = &cx.state.live;
        path_field(
            ui,
            "New captures go into",
            &mut self.out_parent,
            "live_captures",
        );
        ui.horizontal(|ui| {
            if ui.button("Folder…").clicked() {
                out.push(crate::gui::command::UiCommand::Dialog(
                    DialogPurpose::LiveOutDir,
                ));
            }
            let l = ui.label("Frames per lidar");
            ui.add(egui::DragValue::new(&mut self.frames).range(1..=100_000))
                .labelled_by(l.id);
            let both = [SensorRole::Positioning, SensorRole::Acquisition].iter().all(|r| {
                live.snapshot
                    .status(*r)
                    .is_some_and(|s| s.state == LinkState::Streaming)
            });
            match &live.snapshot.capture {
                Some(progress) => {
                    ui.add(
                        egui::ProgressBar::new(progress.fraction() as f32)
                            .desired_width(330.0)
                            .text(format!(
                                "positioning {}/{}, acquisition {}/{}",
                                progress.counts.0,
                                progress.frames_wanted,
                                progress.counts.1,
                                progress.frames_wanted
                            )),
                    );
                    if ui.button("Cancel").clicked() {
                        out.push(ModelCommand::Live(LiveCommand::CancelCapture));
                    }
                }
                None => {
                    let button = ui
                        .add_enabled(both, egui::Button::new(CAPTURE_LABEL))
                        .on_hover_text("record N frames of both lidars into a new capture directory, then open it")
                        .on_disabled_hover_text("both lidars must be streaming");
                    if button.clicked() {
                        let dir = next_capture_dir(Path::new(self.out_parent.trim()));
                        out.push(ModelCommand::Live(LiveCommand::Capture {
                            frames: self.frames.max(1),
                            dir,
                        }));
                    }
                }
            }
        });
        if let Some(last) = &live.last_capture {
            ui.weak(format!(
                "last capture: {} (opened in Captures)",
                last.display()
            ));
        }
    }
}

fn form_ui(
    ui: &mut egui::Ui,
    role: SensorRole,
    form: &mut DeviceForm,
    ports: &[String],
    out: &mut CommandSink,
) {
    let id = role.index();
    let l = ui.label("Device");
    egui::ComboBox::from_id_salt(("live_kind", id))
        .selected_text(form.choice.words())
        .show_ui(ui, |ui| {
            for c in [
                DeviceChoice::Sick,
                DeviceChoice::HokuyoSerial,
                DeviceChoice::HokuyoTcp,
                DeviceChoice::None,
            ] {
                ui.selectable_value(&mut form.choice, c, c.words());
            }
        })
        .response
        .labelled_by(l.id);
    match form.choice {
        DeviceChoice::Sick | DeviceChoice::HokuyoTcp => {
            ui.horizontal(|ui| {
                let l = ui.label("Host");
                ui.add(egui::TextEdit::singleline(&mut form.host).desired_width(130.0))
                    .labelled_by(l.id);
                let l = ui.label("Port");
                ui.add(
                    egui::TextEdit::singleline(&mut form.port)
                        .hint_text("default")
                        .desired_width(60.0),
                )
                .labelled_by(l.id);
            });
            if form.choice == DeviceChoice::Sick {
                ui.checkbox(&mut form.cola_b, "CoLa-B (binary, port 2112)");
            }
        }
        DeviceChoice::HokuyoSerial => {
            ui.horizontal(|ui| {
                let l = ui.label("Serial port");
                ui.add(egui::TextEdit::singleline(&mut form.serial).desired_width(150.0))
                    .labelled_by(l.id);
                egui::ComboBox::from_id_salt(("live_ports", id))
                    .selected_text(if ports.is_empty() {
                        "none found"
                    } else {
                        "pick"
                    })
                    .show_ui(ui, |ui| {
                        for p in ports {
                            ui.selectable_value(&mut form.serial, p.clone(), p);
                        }
                    });
                if ui
                    .button("Rescan")
                    .on_hover_text("look for serial ports again")
                    .clicked()
                {
                    out.push(ModelCommand::Live(LiveCommand::ListSerialPorts));
                }
            });
        }
        DeviceChoice::None => {}
    }
    if let Some(url) = form.url() {
        ui.weak(url);
    }
}

fn status_ui(ui: &mut egui::Ui, status: &LiveStatus) {
    ui.horizontal_wrapped(|ui| {
        let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
        ui.painter()
            .circle_filled(rect.center(), 5.0, state_color(status, ui));
        ui.label(status.line());
    });
    if let Some(info) = &status.info {
        ui.weak(info.summary());
    }
    if let Some(e) = &status.last_error {
        let text = if status.state == LinkState::Streaming {
            format!("earlier: {e}")
        } else {
            e.clone()
        };
        ui.label(
            RichText::new(text)
                .color(ui.visuals().error_fg_color)
                .small(),
        );
    }
}

fn live_plot(ui: &mut egui::Ui, cx: &ViewContext, role: SensorRole, [width, height]: [f32; 2]) {
    let Some(live) = cx.state.live.snapshot.view(role) else {
        ui.weak(format!("{role}: no scan yet"));
        return;
    };
    let view = &live.view;
    ui.weak(format!(
        "{role}: {} returns, {} segments",
        view.points.len(),
        view.segments.len()
    ));
    let reach = view.points.iter().map(|p| p.range_m).fold(1.0, f64::max) * 1.05;
    Plot::new(("live_plot", role.index()))
        .data_aspect(1.0)
        .width(width)
        .height(height)
        .x_axis_label("x (m)")
        .y_axis_label("y (m)")
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            fov_items(plot_ui, view, reach, cx.dark);
            points_items(plot_ui, view, cx.dark);
            for s in &view.segments {
                let pts: Vec<[f64; 2]> = s
                    .points(&view.points)
                    .iter()
                    .map(|p| [p.xy.x, p.xy.y])
                    .collect();
                let color = segment_color(s.id, cx.dark);
                plot_ui.points(
                    Points::new("", decimate(&pts, 400))
                        .radius(2.0)
                        .color(color),
                );
                if let (Some(a), Some(b)) = (pts.first(), pts.last()) {
                    plot_ui.line(polyline("", vec![*a, *b], color, 2.0).allow_hover(false));
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_give_the_device_urls() {
        let mut f = LivePanel::default().forms[0].clone();
        assert_eq!(
            f.url().as_deref(),
            Some("sick://192.168.0.1:2111?protocol=cola-a")
        );
        f.cola_b = true;
        assert_eq!(
            f.url().as_deref(),
            Some("sick://192.168.0.1:2112?protocol=cola-b")
        );
        f.port = "9000".into();
        assert_eq!(
            f.url().as_deref(),
            Some("sick://192.168.0.1:9000?protocol=cola-b")
        );
        f.choice = DeviceChoice::HokuyoTcp;
        assert_eq!(f.url().as_deref(), Some("hokuyo+tcp://192.168.0.1:9000"));
        f.choice = DeviceChoice::None;
        assert_eq!(f.url(), None);
        let h = LivePanel::default().forms[1].clone();
        assert_eq!(h.url().as_deref(), Some("hokuyo:///dev/ttyACM0"));
        for f in LivePanel::default().forms {
            let url = f.url().unwrap();
            assert!(crate::device::url::DeviceUrl::parse(&url).is_ok(), "{url}");
        }
    }

    #[test]
    fn capture_directories_are_numbered_from_the_first_free() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(next_capture_dir(dir.path()), dir.path().join("capture_1"));
        std::fs::create_dir(dir.path().join("capture_1")).unwrap();
        assert_eq!(next_capture_dir(dir.path()), dir.path().join("capture_2"));
    }
}
