//! Commands and replies: the exact bytes of the usual commands, every
//! reply variant encode → parse in both encodings, sFA codes, bad headers.

use super::lmd_tests::full_scan;
use super::message::{split_header, AUTHORISED_CLIENT_PASSWORD};
use super::*;

const BOTH: [ColaProtocol; 2] = [ColaProtocol::A, ColaProtocol::B];

#[test]
fn the_usual_commands_have_their_exact_bytes() {
    let a = |c: Command| c.encode(ColaProtocol::A);
    let b = |c: Command| c.encode(ColaProtocol::B);
    assert_eq!(a(Command::login()), b"sMN SetAccessMode 03 F4724744");
    // As the real LMS111 capture has it.
    assert_eq!(
        b(Command::login()),
        b"sMN SetAccessMode \x03\xf4\x72\x47\x44"
    );
    assert_eq!(a(Command::start_stream()), b"sEN LMDscandata 1");
    assert_eq!(b(Command::start_stream()), b"sEN LMDscandata \x01");
    assert_eq!(a(Command::stop_stream()), b"sEN LMDscandata 0");
    assert_eq!(a(Command::poll_scan()), b"sRN LMDscandata");
    assert_eq!(b(Command::firmware_version()), b"sRN FirmwareVersion");
    assert_eq!(a(Command::device_ident()), b"sRN DeviceIdent");
    assert_eq!(a(Command::serial_number()), b"sRN SerialNumber");
    assert_eq!(a(Command::scan_config()), b"sRN LMPscancfg");
    assert_eq!(a(Command::device_state()), b"sRN SCdevicestate");
    assert_eq!(a(Command::start_measurement()), b"sMN LMCstartmeas");
    assert_eq!(b(Command::run()), b"sMN Run");
}

#[test]
fn commands_round_trip() {
    let commands = [
        Command::login(),
        Command::start_stream(),
        Command::stop_stream(),
        Command::poll_scan(),
        Command::run(),
        Command::WriteVariable {
            name: "EIHstCola".into(),
            body: vec![1],
        },
        Command::Other {
            kind: "sMN".into(),
            name: "mLMPsetscancfg".into(),
            body: b"+2000 +1".to_vec(),
        },
    ];
    for p in BOTH {
        for c in &commands {
            let back = parse_command(p, &c.encode(p)).unwrap();
            assert_eq!(&back, c, "{p:?}");
        }
    }
    assert_eq!(
        parse_command(ColaProtocol::A, b"sMN SetAccessMode 3 F4724744").unwrap(),
        Command::SetAccessMode {
            level: 3,
            password: AUTHORISED_CLIENT_PASSWORD
        }
    );
    assert!(parse_command(ColaProtocol::A, b"sEN LMDscandata 2").is_err());
    assert!(parse_command(ColaProtocol::A, b"sMN SetAccessMode 3").is_err());
}

fn every_reply() -> Vec<Reply> {
    vec![
        Reply::DeviceIdent(DeviceIdent {
            name: "LMS1xx_FieldEval".into(),
            version: "V1.80.2".into(),
        }),
        Reply::SerialNumber("18090362".into()),
        Reply::FirmwareVersion("V1.80.2  ".into()),
        Reply::ScanConfig(ScanConfig {
            frequency_hz: 50.0,
            active_sectors: 1,
            sectors: vec![Sector {
                resolution_rad: 0.5f64.to_radians(),
                start_rad_device: (-45f64).to_radians(),
                stop_rad_device: 225f64.to_radians(),
            }],
        }),
        Reply::AccessMode { granted: true },
        Reply::AccessMode { granted: false },
        Reply::EventAck {
            name: "LMDscandata".into(),
            on: true,
        },
        Reply::MethodAck {
            name: "Run".into(),
            body: b"1".to_vec(),
        },
        Reply::MethodAck {
            name: "LMCstartmeas".into(),
            body: Vec::new(),
        },
        Reply::ScanData(Box::new(full_scan())),
        Reply::DeviceError { code: 2 },
        Reply::DeviceError { code: 0x20 },
        Reply::Other {
            kind: "sWA".into(),
            name: "LMPoutputRange".into(),
            body: Vec::new(),
        },
        Reply::Other {
            kind: "sRA".into(),
            name: "LocationName".into(),
            body: b"B not defined".to_vec(),
        },
    ]
}

#[test]
fn every_reply_round_trips_in_both_encodings() {
    for p in BOTH {
        for reply in every_reply() {
            let bytes = reply.encode(p);
            let back = parse_reply(p, &bytes).unwrap_or_else(|e| panic!("{p:?} {reply:?}: {e}"));
            let expected = match &reply {
                Reply::ScanConfig(c) => {
                    let Reply::ScanConfig(b) = &back else {
                        panic!("{back:?}")
                    };
                    assert_eq!(b.sectors.len(), c.sectors.len());
                    for (x, y) in b.sectors.iter().zip(&c.sectors) {
                        assert!((x.start_rad_device - y.start_rad_device).abs() < 1e-12);
                        assert!((x.stop_rad_device - y.stop_rad_device).abs() < 1e-12);
                        assert!((x.resolution_rad - y.resolution_rad).abs() < 1e-12);
                    }
                    back.clone()
                }
                other => other.clone(),
            };
            assert_eq!(back, expected, "{p:?}");
            // And a second round is byte-identical.
            assert_eq!(back.encode(p), bytes);
        }
    }
}

#[test]
fn real_reply_bytes_parse() {
    let b = ColaProtocol::B;
    assert_eq!(
        parse_reply(b, b"sRA FirmwareVersion \x00\x09V1.80.2  ").unwrap(),
        Reply::FirmwareVersion("V1.80.2  ".into())
    );
    assert_eq!(
        parse_reply(b, b"sAN SetAccessMode \x01").unwrap(),
        Reply::AccessMode { granted: true }
    );
    assert_eq!(
        parse_reply(b, b"sEA LMDscandata \x01").unwrap(),
        Reply::EventAck {
            name: "LMDscandata".into(),
            on: true
        }
    );
    let a = ColaProtocol::A;
    assert_eq!(
        parse_reply(
            a,
            b"sRA DeviceIdent 10 LMS10x_FieldEval 10 V1.36-21.10.2010"
        )
        .unwrap(),
        Reply::DeviceIdent(DeviceIdent {
            name: "LMS10x_FieldEval".into(),
            version: "V1.36-21.10.2010".into()
        })
    );
    let Reply::ScanConfig(c) =
        parse_reply(a, b"sRA LMPscancfg 1388 1 1388 FFF92230 225510").unwrap()
    else {
        panic!()
    };
    assert_eq!(c.frequency_hz, 50.0);
    assert_eq!(c.active_sectors, 1);
    assert!((c.sectors[0].resolution_rad - 0.5f64.to_radians()).abs() < 1e-12);
    assert!((c.sectors[0].start_rad_device + 45f64.to_radians()).abs() < 1e-12);
    assert!((c.sectors[0].stop_rad_device - 225f64.to_radians()).abs() < 1e-12);
    assert!(parse_reply(a, b"sAN SetAccessMode 1 2").is_err());
}

#[test]
fn sfa_codes_parse_and_have_meanings() {
    assert_eq!(
        parse_reply(ColaProtocol::A, b"sFA 2").unwrap(),
        Reply::DeviceError { code: 2 }
    );
    assert_eq!(
        parse_reply(ColaProtocol::A, b"sFA 14").unwrap(),
        Reply::DeviceError { code: 0x14 }
    );
    assert_eq!(
        parse_reply(ColaProtocol::B, b"sFA \x00\x05").unwrap(),
        Reply::DeviceError { code: 5 }
    );
    assert_eq!(
        parse_reply(ColaProtocol::B, b"sFA \x03").unwrap(),
        Reply::DeviceError { code: 3 }
    );
    assert!(parse_reply(ColaProtocol::A, b"sFA").is_err());
    assert_eq!(sfa_meaning(1), "method access denied (log in first)");
    assert_eq!(sfa_meaning(2), "unknown method index");
    assert_eq!(sfa_meaning(3), "unknown variable index");
    assert_eq!(sfa_meaning(10), "variable write access denied");
    assert_eq!(sfa_meaning(999), "unknown SOPAS error code");
}

#[test]
fn bad_headers_are_errors_not_panics() {
    for bytes in [
        &b""[..],
        b"sR",
        b"123 X",
        b"sRAX",
        b"sRA ",
        b"sRA  X",
        b"sRA \x01",
    ] {
        assert!(split_header(bytes).is_err(), "{bytes:?}");
        assert!(parse_reply(ColaProtocol::B, bytes).is_err());
        assert!(parse_command(ColaProtocol::A, bytes).is_err());
    }
    assert_eq!(
        split_header(b"sWA EIHstCola ").unwrap(),
        ("sWA".to_string(), "EIHstCola".to_string(), &b""[..])
    );
}
