//! The GUI's live lidars window, driven headlessly against the emulated
//! SICK LMS111 (TCP) and URG-04LX (pseudo-terminal): type the addresses,
//! Connect, see both lidars streaming with their rate and their live
//! segments, Capture N frames into a new directory, which opens as a
//! capture and is segmented like any other; Disconnect.
#![cfg(all(feature = "gui", unix))]

mod gui_common;

use std::time::{Duration, Instant};

use dual_lidar_calib::device::cola::ColaProtocol;
use dual_lidar_calib::device::emulator::{serve_capture, UrgPort};
use dual_lidar_calib::device::live::LinkState;
use dual_lidar_calib::gui::{CAPTURE_LABEL, CONNECT_LABEL, DISCONNECT_LABEL};
use dual_lidar_calib::io::load_capture_dir;
use dual_lidar_calib::scan::SensorRole;
use egui_kittest::kittest::{NodeT, Queryable};
use gui_common::*;

/// Steps the app until `done` holds (live frames arrive on their own threads).
fn step_until(
    h: &mut egui_kittest::Harness<'static, App>,
    what: &str,
    done: impl Fn(&dual_lidar_calib::gui::CalibApp) -> bool,
) {
    let start = Instant::now();
    while !done(app(h)) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "timed out waiting for {what}"
        );
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn connect_see_both_lidars_live_capture_and_open_the_capture() {
    let capture = load_capture_dir(&sample().join("placement_1"))
        .unwrap()
        .capture;
    let (sick, urg) =
        serve_capture(&capture, ColaProtocol::A, "127.0.0.1:0", &UrgPort::Pty, 2.0).unwrap();
    let port = sick
        .url
        .rsplit(':')
        .next()
        .unwrap()
        .split('?')
        .next()
        .unwrap()
        .to_string();
    let serial = urg.url.trim_start_matches("hokuyo://").to_string();
    let out = tempfile::tempdir().unwrap();

    let mut h = harness(options(vec![]));
    settle(&mut h);
    click(&mut h, "From live lidars…");
    h.step();
    replace_text(&mut h, "Host", "127.0.0.1");
    replace_text(&mut h, "Port", &port);
    replace_text(&mut h, "Serial port", &serial);
    replace_text(
        &mut h,
        "New captures go into",
        &out.path().display().to_string(),
    );
    // The URLs the forms make are shown under them.
    h.get_by_label(&format!("sick://127.0.0.1:{port}?protocol=cola-a"));
    h.get_by_label(&urg.url);
    click(&mut h, CONNECT_LABEL);
    step_until(&mut h, "both lidars streaming with live views", |a| {
        let s = &a.state().live.snapshot;
        [SensorRole::Positioning, SensorRole::Acquisition]
            .iter()
            .all(|r| {
                s.status(*r)
                    .is_some_and(|st| st.state == LinkState::Streaming && st.rate_hz > 0.0)
                    && s.view(*r).is_some()
            })
    });
    {
        let live = &app(&h).state().live;
        let p = live.snapshot.status(SensorRole::Positioning).unwrap();
        assert_eq!(p.info.as_ref().unwrap().serial.as_deref(), Some("18090362"));
        let view = live.snapshot.view(SensorRole::Acquisition).unwrap();
        assert_eq!(view.frame.frame.ranges_m.len(), 682);
        assert!(
            view.view.segments.len() >= 3,
            "the target's faces are segmented live"
        );
    }
    // The status lines say what each lidar does, in words and Hz.
    h.step();
    let streaming = h.query_all_by_label_contains("streaming at").count();
    assert_eq!(streaming, 2, "one status line per lidar");
    h.get_by_label_contains("serial 18090362");
    h.get_by_label_contains("serial H1510998");

    // Capture 15 frames of each into a new directory: it opens as a capture.
    replace_text(&mut h, "Frames per lidar", "15");
    click(&mut h, CAPTURE_LABEL);
    step_until(&mut h, "the capture to be recorded and opened", |a| {
        a.state().captures.iter().any(|c| c.analysis.is_some())
    });
    let dir = out.path().join("capture_1");
    {
        let state = app(&h).state();
        assert_eq!(state.live.last_capture.as_deref(), Some(dir.as_path()));
        assert!(
            state
                .messages
                .iter()
                .any(|m| m.text.contains("recorded") && m.text.contains("15 + 15 frames, static")),
            "{:?}",
            state.messages
        );
        let entry = &state.captures[0];
        assert!(
            entry
                .analysis
                .as_ref()
                .unwrap()
                .views
                .positioning
                .segments
                .len()
                >= 2
        );
    }
    let loaded = load_capture_dir(&dir).unwrap();
    assert_eq!(loaded.capture.positioning.frames.len(), 15);
    assert_eq!(loaded.capture.acquisition.frames.len(), 15);
    assert!(dir.join("recording.json").exists());

    click(&mut h, DISCONNECT_LABEL);
    assert!(!app(&h).state().live.is_connected());
    h.get_by_label(CONNECT_LABEL);
}

#[test]
fn an_address_nobody_answers_shows_the_error_in_words() {
    let mut h = harness(options(vec![]));
    settle(&mut h);
    click(&mut h, "From live lidars…");
    h.step();
    replace_text(&mut h, "Host", "127.0.0.1");
    replace_text(&mut h, "Port", "1");
    replace_text(&mut h, "Serial port", "/dev/ttyNOPE7");
    click(&mut h, CONNECT_LABEL);
    step_until(&mut h, "both errors", |a| {
        let s = &a.state().live.snapshot;
        [SensorRole::Positioning, SensorRole::Acquisition]
            .iter()
            .all(|r| s.status(*r).is_some_and(|st| st.last_error.is_some()))
    });
    h.step();
    assert_eq!(
        h.query_all_by_label_contains("cannot connect").count(),
        2,
        "both lidars say why"
    );
    h.get_by_label_contains("hokuyo:///dev/ttyNOPE7?baud=115200: cannot connect");
    // Capture needs both lidars streaming.
    assert!(h.get_by_label(CAPTURE_LABEL).accesskit_node().is_disabled());
}
