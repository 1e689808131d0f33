//! LMDscandata: encode → parse with every block in both encodings, every
//! truncation an error (never a panic), trailing bytes rejected, the
//! bearing mapping, `to_frame` / `from_frame`.

use std::f64::consts::PI;

use super::lmd::{Channel, Encoder, LmdEvent, LmdPosition, LmdScan, LmdTime};
use super::lmd_frame::{device_rad_from_ros_bearing, ros_bearing_rad_from_device, LmdCounters};
use super::{ColaError, ColaProtocol};
use crate::scan::ScanFrame;

const BOTH: [ColaProtocol; 2] = [ColaProtocol::A, ColaProtocol::B];

fn channel(name: &str, values: Vec<u16>) -> Channel {
    Channel {
        name: name.into(),
        scale: 1.0,
        offset: 0.0,
        start_angle_raw: -450_000,
        step_raw: 5000,
        values,
    }
}

/// A scan with every optional block, 2 16-bit channels and an 8-bit one.
pub(super) fn full_scan() -> LmdScan {
    LmdScan {
        version: 1,
        device_number: 1,
        serial_number: 18_090_362,
        device_status: [0, 0],
        telegram_counter: 0xF768,
        scan_counter: 4,
        time_since_startup_us: 0x7428_7D59,
        time_of_transmission_us: 0x7428_8993,
        inputs: [0, 1],
        outputs: [1, 0],
        reserved: 0,
        scan_frequency_hz: 50.0,
        measurement_frequency_hz: 36_000.0,
        encoders: vec![Encoder {
            position: 123_456,
            speed: 7,
        }],
        channels16: vec![
            Channel {
                scale: 2.0,
                offset: -1.5,
                ..channel("DIST1", (0..541).map(|i| (i * 37 % 4000) as u16).collect())
            },
            channel("RSSI1", (0..541).map(|i| (i % 256) as u16).collect()),
        ],
        channels8: vec![channel("RSSI2", vec![0, 1, 254, 255])],
        position: Some(LmdPosition {
            x: 1.0,
            y: -2.0,
            z: 0.5,
            rot_x: 0.0,
            rot_y: 0.1,
            rot_z: -3.0,
            rotation_type: 3,
            transmit_name: 1,
        }),
        name: Some("front lidar".into()),
        comment: Some("".into()),
        time: Some(LmdTime {
            year: 2021,
            month: 3,
            day: 2,
            hour: 13,
            minute: 55,
            second: 34,
            microsecond: 889_000,
        }),
        event: Some(LmdEvent {
            kind: "FDIN".into(),
            encoder_position: 9,
            time_us: 1234,
            angle_raw: -10_000,
        }),
    }
}

/// The body after `sSN LMDscandata `.
fn body(scan: &LmdScan, p: ColaProtocol) -> Vec<u8> {
    let bytes = scan.encode(p);
    assert!(bytes.starts_with(b"sSN LMDscandata "));
    bytes[16..].to_vec()
}

#[test]
fn a_full_scan_round_trips_in_both_encodings() {
    for p in BOTH {
        let scan = full_scan();
        let back = LmdScan::parse(p, &body(&scan, p)).unwrap();
        assert_eq!(back, scan, "{p:?}");
        let bare = LmdScan {
            encoders: vec![],
            channels8: vec![],
            position: None,
            name: None,
            comment: None,
            time: None,
            event: None,
            ..full_scan()
        };
        assert_eq!(LmdScan::parse(p, &body(&bare, p)).unwrap(), bare);
    }
}

#[test]
fn cola_a_scan_starts_with_the_documented_tokens() {
    let text = String::from_utf8(full_scan().encode(ColaProtocol::A)).unwrap();
    assert!(
        text.starts_with(
            "sSN LMDscandata 1 1 114097A 0 0 F768 4 74287D59 74288993 0 1 1 0 0 1388 168 1 1E240 7 2 DIST1 40000000 BFC00000 FFF92230 1388 21D 0 "
        ),
        "{text}"
    );
    assert!(
        text.ends_with(" 1 7E5 3 2 D 37 22 D90A8 1 FDIN 9 4D2 FFFFD8F0"),
        "{text}"
    );
}

/// Every cut is an error, except (CoLa-A only) a cut inside the last
/// token, which is a shorter number: a different scan, which the framing's
/// missing ETX keeps from ever being parsed.
#[test]
fn every_truncation_is_an_error_never_a_panic() {
    for p in BOTH {
        let full = body(&full_scan(), p);
        let last_token = match p {
            ColaProtocol::A => full.iter().rev().position(|&b| b == b' ').unwrap(),
            ColaProtocol::B => 0,
        };
        for cut in 0..full.len() {
            match LmdScan::parse(p, &full[..cut]) {
                Err(_) => {}
                Ok(scan) if cut > full.len() - last_token => assert_ne!(scan, full_scan()),
                Ok(_) => panic!("{p:?}: cut at {cut} of {} parsed", full.len()),
            }
        }
    }
}

#[test]
fn trailing_bytes_and_bad_flags_are_errors() {
    let mut b = body(&full_scan(), ColaProtocol::B);
    b.push(0);
    assert!(matches!(
        LmdScan::parse(ColaProtocol::B, &b),
        Err(ColaError::Trailing { count: 1, .. })
    ));
    let mut a = body(&full_scan(), ColaProtocol::A);
    a.extend(b" 0");
    assert!(LmdScan::parse(ColaProtocol::A, &a).is_err());
    // Event flag 2.
    let bare = LmdScan {
        event: None,
        ..full_scan()
    };
    let mut b = body(&bare, ColaProtocol::B);
    let n = b.len();
    b[n - 1] = 2;
    let e = LmdScan::parse(ColaProtocol::B, &b).unwrap_err();
    assert_eq!(
        e.to_string(),
        "LMDscandata: field event flag: flag is 2, not 0 or 1"
    );
}

#[test]
fn a_short_channel_says_how_much_it_needs() {
    let scan = LmdScan {
        channels16: vec![channel("DIST1", vec![1; 541])],
        ..full_scan()
    };
    let b = body(&scan, ColaProtocol::B);
    // Header 36 bytes, encoders 2 + 6, channel count 2, channel header 21.
    let e = LmdScan::parse(ColaProtocol::B, &b[..67 + 12]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "LMDscandata: short telegram: 12 bytes left, channel DIST1 needs 1082"
    );
}

#[test]
fn ros_bearings_are_the_device_angle_minus_90_degrees() {
    let d = f64::to_radians;
    assert!((ros_bearing_rad_from_device(d(90.0)) - 0.0).abs() < 1e-12);
    assert!((ros_bearing_rad_from_device(d(-45.0)) - d(-135.0)).abs() < 1e-12);
    assert!((ros_bearing_rad_from_device(d(225.0)) - d(135.0)).abs() < 1e-12);
    assert!((ros_bearing_rad_from_device(d(0.0)) + PI / 2.0).abs() < 1e-12);
    for x in [-2.0, 0.0, 1.0, 3.0] {
        assert!((device_rad_from_ros_bearing(ros_bearing_rad_from_device(x)) - x).abs() < 1e-12);
    }
}

#[test]
fn to_frame_gives_metres_nan_for_no_return_and_rep103_bearings() {
    let mut scan = full_scan();
    scan.channels16[0] = channel("DIST1", (0..541).map(|i| i as u16 * 10).collect());
    let f = scan.to_frame(Some(12.5), 0.05, 20.0).unwrap();
    assert_eq!(f.ranges_m.len(), 541);
    assert!(f.ranges_m[0].is_nan());
    assert!((f.ranges_m[1] - 0.010).abs() < 1e-12);
    assert!((f.ranges_m[540] - 5.4).abs() < 1e-12);
    assert!((f.angle_min_rad + 135f64.to_radians()).abs() < 1e-12);
    assert!((f.angle_increment_rad - 0.5f64.to_radians()).abs() < 1e-12);
    assert!((f.bearing_rad(540) - 135f64.to_radians()).abs() < 1e-9);
    assert!((f.bearing_rad(270)).abs() < 1e-9);
    assert_eq!(f.stamp_s, Some(12.5));
    let intensities = f.intensities.unwrap();
    assert_eq!(intensities[3], 3.0);
    // Scale and offset apply before mm → m.
    let scaled = full_scan().to_frame(None, 0.0, 100.0).unwrap();
    assert!((scaled.ranges_m[1] - (37.0 * 2.0 - 1.5) / 1000.0).abs() < 1e-12);
    // No DIST1: an error.
    let no_dist = LmdScan {
        channels16: vec![],
        ..full_scan()
    };
    assert!(matches!(
        no_dist.to_frame(None, 0.0, 1.0),
        Err(ColaError::Invalid { .. })
    ));
}

#[test]
fn from_frame_is_the_inverse_of_to_frame() {
    let frame = ScanFrame {
        stamp_s: None,
        angle_min_rad: (-135f64).to_radians(),
        angle_increment_rad: 0.5f64.to_radians(),
        range_min_m: 0.05,
        range_max_m: 20.0,
        ranges_m: (0..541)
            .map(|i| {
                if i % 7 == 0 {
                    f64::NAN
                } else {
                    0.5 + i as f64 * 0.01
                }
            })
            .collect(),
        intensities: Some((0..541).map(|i| f64::from(i % 300)).collect()),
        time_increment_s: None,
    };
    let counters = LmdCounters {
        serial_number: 42,
        telegram_counter: 7,
        scan_counter: 8,
        ..LmdCounters::default()
    };
    let scan = LmdScan::from_frame(&frame, counters);
    let dist = scan.channel("DIST1").unwrap();
    assert_eq!(dist.start_angle_raw, -450_000);
    assert_eq!(dist.step_raw, 5000);
    assert_eq!(
        (scan.serial_number, scan.telegram_counter, scan.scan_counter),
        (42, 7, 8)
    );
    for p in BOTH {
        let parsed = LmdScan::parse(p, &body(&scan, p)).unwrap();
        let back = parsed.to_frame(None, 0.05, 20.0).unwrap();
        assert!((back.angle_min_rad - frame.angle_min_rad).abs() < 1e-9);
        assert!((back.angle_increment_rad - frame.angle_increment_rad).abs() < 1e-12);
        for (a, b) in back.ranges_m.iter().zip(&frame.ranges_m) {
            assert!(a.is_nan() == b.is_nan() && (a.is_nan() || (a - b).abs() < 5e-4));
        }
        assert_eq!(back.intensities, frame.intensities);
    }
    // A clockwise frame is put counter-clockwise first.
    let mut cw = frame.clone();
    cw.angle_min_rad = 135f64.to_radians();
    cw.angle_increment_rad = -cw.angle_increment_rad;
    cw.ranges_m.reverse();
    let from_cw = LmdScan::from_frame(&cw, LmdCounters::default());
    assert_eq!(from_cw.channel("DIST1").unwrap().start_angle_raw, -450_000);
    assert_eq!(from_cw.channel("DIST1"), scan.channel("DIST1"));
}
