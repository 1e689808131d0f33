//! The SICK driver end to end against the emulated LMS111 on loopback TCP,
//! in CoLa-A and CoLa-B: identity, scan configuration, a polled scan, the
//! stream, the login path; faults: garbage between telegrams, truncated and
//! corrupted telegrams, a connection dropped mid-telegram and restored, a
//! device that never answers.

mod device_common;

use std::time::{Duration, Instant};

use device_common::fast;
use dual_lidar_calib::device::cola::ColaProtocol;
use dual_lidar_calib::device::emulator::{sick, EmulatorConfig, Faults};
use dual_lidar_calib::device::live::{LinkState, LiveDevice, LiveOptions};
use dual_lidar_calib::device::url::DeviceUrl;
use dual_lidar_calib::device::{open_driver, DeviceError, LidarDriver};
use dual_lidar_calib::scan::{ScanFrame, SensorRole};

fn sample_frames() -> Vec<ScanFrame> {
    device_common::sample_frames(SensorRole::Positioning)
}

fn serve(
    protocol: ColaProtocol,
    faults: Faults,
    rate_hz: f64,
) -> dual_lidar_calib::device::emulator::EmulatorHandle {
    let mut config = EmulatorConfig::new(sample_frames(), rate_hz);
    config.serial = "18090362".into();
    config.faults = faults;
    sick::serve_tcp(config, protocol, "127.0.0.1:0").unwrap()
}

fn open(url: &str) -> Box<dyn LidarDriver> {
    open_driver(&DeviceUrl::parse(url).unwrap(), &fast()).unwrap()
}

#[test]
fn an_lms111_identifies_polls_and_streams_in_both_dialects() {
    let frames = sample_frames();
    for protocol in [ColaProtocol::A, ColaProtocol::B] {
        let emulator = serve(protocol, Faults::default(), 50.0);
        let mut driver = open(&emulator.url);
        let info = driver.info().clone();
        assert_eq!(info.serial.as_deref(), Some("18090362"), "{protocol:?}");
        assert_eq!(info.vendor.as_deref(), Some("SICK"));
        assert!(
            info.model.as_deref().unwrap().starts_with("LMS10x"),
            "{info:?}"
        );
        assert_eq!(info.firmware.as_deref(), Some("V1.80"));
        let s = driver.settings().clone();
        assert_eq!(s.beams, 541);
        assert!((s.frequency_hz - 50.0).abs() < 1e-9);
        assert!((s.angle_min_rad.to_degrees() + 135.0).abs() < 1e-9, "{s:?}");
        assert!((s.angle_increment_rad.to_degrees() - 0.5).abs() < 1e-9);
        assert_eq!((s.range_min_m, s.range_max_m), (0.5, 20.0));
        let mut got = vec![driver.poll_frame().unwrap()];
        driver.start_stream().unwrap();
        for _ in 0..5 {
            got.push(driver.next_frame().unwrap());
        }
        driver.stop_stream().unwrap();
        assert_eq!(driver.decode_errors(), 0);
        for (k, live) in got.iter().enumerate() {
            let f = &live.frame;
            let truth = &frames[k % frames.len()];
            assert_eq!(f.ranges_m.len(), 541);
            assert!((f.angle_min_rad - truth.angle_min_rad).abs() < 1e-9);
            for i in 0..541 {
                match (truth.valid_range_m(i), f.valid_range_m(i)) {
                    // The device reports whole millimetres.
                    (Some(a), Some(b)) => assert!(
                        (a - b).abs() <= 0.0005 + 1e-12,
                        "frame {k} beam {i}: {a} vs {b}"
                    ),
                    (None, None) => {}
                    other => panic!("{protocol:?} frame {k} beam {i}: {other:?}"),
                }
            }
        }
        let counters: Vec<u64> = got.iter().filter_map(|f| f.device_counter).collect();
        assert!(
            counters.windows(2).all(|w| w[1] == w[0] + 1),
            "{counters:?}"
        );
        assert!(got
            .iter()
            .all(|f| f.device_time_s.is_some() && f.host_time_s > 1e9));
        let commands = emulator.stats.commands();
        assert!(
            commands.iter().any(|c| c.starts_with("sRN DeviceIdent")),
            "{commands:?}"
        );
        assert!(
            commands.iter().any(|c| c.starts_with("sEN LMDscandata")),
            "{commands:?}"
        );
    }
}

#[test]
fn a_device_that_asks_for_a_login_gets_one() {
    let mut config = EmulatorConfig::new(sample_frames(), 50.0);
    config.login_required = true;
    let emulator = sick::serve_tcp(config, ColaProtocol::A, "127.0.0.1:0").unwrap();
    let mut driver = open(&emulator.url);
    driver.start_stream().unwrap();
    driver.next_frame().unwrap();
    let commands = emulator.stats.commands();
    let login = commands
        .iter()
        .position(|c| c == "sMN SetAccessMode 03 F4724744");
    assert!(login.is_some(), "{commands:?}");
}

#[test]
fn garbage_truncated_and_corrupted_telegrams_are_counted_and_skipped() {
    for protocol in [ColaProtocol::A, ColaProtocol::B] {
        let faults = Faults {
            garbage_every: 2,
            truncate_every: 5,
            corrupt_every: 7,
            ..Faults::default()
        };
        let emulator = serve(protocol, faults, 200.0);
        let mut driver = open(&emulator.url);
        driver.start_stream().unwrap();
        let start = Instant::now();
        let mut frames = 0;
        while frames < 60 && start.elapsed() < Duration::from_secs(10) {
            let f = driver.next_frame().unwrap();
            assert_eq!(f.frame.ranges_m.len(), 541);
            frames += 1;
        }
        assert_eq!(frames, 60);
        let sent = emulator.stats.scans_sent();
        // Every 5th truncated, every 7th corrupted: about a third of the telegrams rejected.
        let errors = driver.decode_errors();
        assert!(errors >= 10, "{protocol:?}: {errors} errors of {sent} sent");
        assert!(
            sent >= 60 + errors / 2,
            "{protocol:?}: {sent} sent, {errors} rejected"
        );
    }
}

#[test]
fn a_connection_dropped_mid_telegram_is_restored_with_back_off() {
    for protocol in [ColaProtocol::A, ColaProtocol::B] {
        let faults = Faults {
            drop_after: 15,
            ..Faults::default()
        };
        let emulator = serve(protocol, faults, 200.0);
        let options = LiveOptions {
            timeouts: fast(),
            backoff_min: Duration::from_millis(50),
            ..LiveOptions::default()
        };
        let live = LiveDevice::start(
            DeviceUrl::parse(&emulator.url).unwrap(),
            SensorRole::Positioning,
            options,
        )
        .unwrap();
        let start = Instant::now();
        let mut frames = 0;
        while frames < 40 && start.elapsed() < Duration::from_secs(15) {
            if live.recv_timeout(Duration::from_millis(100)).is_some() {
                frames += 1;
            }
        }
        let status = live.status();
        assert_eq!(frames, 40, "{status:?}");
        assert_eq!(emulator.stats.connections(), 2, "{status:?}");
        assert_eq!(status.reconnects, 1);
        assert_eq!(status.state, LinkState::Streaming);
        let error = status.last_error.clone().unwrap_or_default();
        assert!(
            error.contains("connection lost") && error.contains(&emulator.url),
            "{error}"
        );
        assert!(status.line().contains("1 reconnects"), "{}", status.line());
        live.stop();
    }
}

#[test]
fn a_slow_consumer_drops_frames_and_counts_them_without_stalling_the_driver() {
    let emulator = serve(ColaProtocol::B, Faults::default(), 400.0);
    let options = LiveOptions {
        timeouts: fast(),
        queue: 4,
        ..LiveOptions::default()
    };
    let live = LiveDevice::start(
        DeviceUrl::parse(&emulator.url).unwrap(),
        SensorRole::Positioning,
        options,
    )
    .unwrap();
    // Nobody reads for a while.
    let start = Instant::now();
    while live.status().frames < 40 && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = live.status();
    assert!(status.frames >= 40, "{status:?}");
    assert!(status.dropped >= status.frames - 4, "{status:?}");
    assert!(status.line().contains("dropped"), "{}", status.line());
    let mut queued = 0;
    while live.try_recv().is_some() {
        queued += 1;
    }
    assert!(queued <= 4 + 1, "bounded queue: {queued}");
    live.stop();
}

#[test]
fn a_device_that_never_answers_times_out_with_a_clear_message() {
    for protocol in [ColaProtocol::A, ColaProtocol::B] {
        let emulator = serve(
            protocol,
            Faults {
                mute: true,
                ..Faults::default()
            },
            50.0,
        );
        let started = Instant::now();
        let e = open_driver(&DeviceUrl::parse(&emulator.url).unwrap(), &fast())
            .err()
            .unwrap();
        assert!(started.elapsed() < Duration::from_secs(5));
        assert!(matches!(e, DeviceError::Timeout { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("no reply to sRN DeviceIdent within 0.7 s"),
            "{text}"
        );
        assert!(
            text.contains("2111") && text.contains("2112"),
            "the hint names the ports: {text}"
        );
    }
}
