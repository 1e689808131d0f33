//! Round trips, alignment, truncations and arbitrary bytes for `pose_msgs.rs`.

use super::*;
use proptest::prelude::*;

fn header(seq: u32, frame: &str) -> Header {
    Header {
        seq,
        stamp_ns: 1_700_000_123_456_789_012,
        frame_id: frame.into(),
    }
}

fn pose(k: f64) -> PoseFields {
    let h = (0.5f64).sqrt();
    PoseFields {
        position: [1.0 + k, -2.0, 0.25],
        orientation_xyzw: [0.0, 0.0, h, h],
    }
}

fn tf(seq: u32, frames: &[&str]) -> TfMessage {
    TfMessage {
        transforms: frames
            .iter()
            .enumerate()
            .map(|(k, f)| TransformStampedMsg {
                header: header(seq, f),
                child_frame_id: format!("{f}_child"),
                transform: pose(k as f64),
            })
            .collect(),
    }
}

fn odom(seq: u32, frame: &str) -> OdometryMsg {
    OdometryMsg {
        header: header(seq, frame),
        child_frame_id: "base_link".into(),
        pose: pose(0.5),
        pose_covariance: std::array::from_fn(|i| i as f64 * 0.01),
        twist: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        twist_covariance: std::array::from_fn(|i| -(i as f64)),
    }
}

/// Every message, encoded in `enc` (ROS 2 has no seq, so CDR round trips need 0).
fn all_encoded(enc: Encoding, frame: &str) -> Vec<(PoseMsgKind, Vec<u8>)> {
    let seq = if enc == Encoding::Ros1 { 7 } else { 0 };
    vec![
        (PoseMsgKind::Tf, tf(seq, &[frame, "odom"]).encode(enc)),
        (PoseMsgKind::Odometry, odom(seq, frame).encode(enc)),
        (
            PoseMsgKind::PoseStamped,
            PoseStampedMsg {
                header: header(seq, frame),
                pose: pose(1.0),
            }
            .encode(enc),
        ),
        (
            PoseMsgKind::PoseWithCovarianceStamped,
            PoseWithCovarianceStampedMsg {
                header: header(seq, frame),
                pose: pose(2.0),
                covariance: std::array::from_fn(|i| i as f64),
            }
            .encode(enc),
        ),
    ]
}

fn decode_any(kind: PoseMsgKind, data: &[u8], enc: Encoding) -> Result<(), String> {
    match kind {
        PoseMsgKind::Tf => TfMessage::decode(data, enc).map(|_| ()),
        k => decode_stamped_pose(k, data, enc).map(|_| ()),
    }
}

#[test]
fn every_message_round_trips_in_both_encodings_whatever_the_padding() {
    for enc in [Encoding::Ros1, Encoding::Cdr] {
        let seq = if enc == Encoding::Ros1 { 7 } else { 0 };
        for id in ["", "m", "ma", "map", "odom", "world"] {
            let t = tf(seq, &[id, "odom", id]);
            assert_eq!(
                TfMessage::decode(&t.encode(enc), enc).unwrap(),
                t,
                "{enc:?} {id:?}"
            );
            let o = odom(seq, id);
            assert_eq!(OdometryMsg::decode(&o.encode(enc), enc).unwrap(), o);
            let p = PoseStampedMsg {
                header: header(seq, id),
                pose: pose(3.0),
            };
            assert_eq!(PoseStampedMsg::decode(&p.encode(enc), enc).unwrap(), p);
            let c = PoseWithCovarianceStampedMsg {
                header: header(seq, id),
                pose: pose(4.0),
                covariance: [0.5; 36],
            };
            assert_eq!(
                PoseWithCovarianceStampedMsg::decode(&c.encode(enc), enc).unwrap(),
                c
            );
            let s = decode_stamped_pose(PoseMsgKind::Odometry, &o.encode(enc), enc).unwrap();
            assert_eq!((s.child_frame_id.as_str(), s.pose), ("base_link", o.pose));
        }
    }
}

#[test]
fn cdr_aligns_doubles_to_eight_bytes_after_the_encapsulation_header() {
    let p = PoseStampedMsg {
        header: header(0, ""),
        pose: pose(0.0),
    };
    // sec, nanosec, length 1, NUL: 13 bytes, padded to 16; then 7 doubles.
    let bytes = p.encode(Encoding::Cdr);
    assert_eq!(bytes.len(), 4 + 16 + 56);
    assert_eq!(&bytes[4 + 16..4 + 24], &pose(0.0).position[0].to_le_bytes());
    // ROS 1: seq, sec, nsec, length 0, then the doubles packed.
    assert_eq!(p.encode(Encoding::Ros1).len(), 16 + 56);
}

#[test]
fn big_endian_cdr_is_read() {
    let mut out = vec![0x00, 0x00, 0x00, 0x00];
    out.extend_from_slice(&1u32.to_be_bytes()); // one transform
    out.extend_from_slice(&5i32.to_be_bytes());
    out.extend_from_slice(&250_000_000u32.to_be_bytes());
    out.extend_from_slice(&5u32.to_be_bytes());
    out.extend_from_slice(b"odom\0");
    out.extend_from_slice(&[0, 0, 0]); // 21 → 24
    out.extend_from_slice(&10u32.to_be_bytes());
    out.extend_from_slice(b"base_link\0");
    out.extend_from_slice(&[0, 0]); // 38 → 40
    for v in [1.0f64, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0] {
        out.extend_from_slice(&v.to_be_bytes());
    }
    let m = TfMessage::decode(&out, Encoding::Cdr).unwrap();
    let t = &m.transforms[0];
    assert_eq!(t.header.stamp_ns, 5_250_000_000);
    assert_eq!(
        (t.header.frame_id.as_str(), t.child_frame_id.as_str()),
        ("odom", "base_link")
    );
    assert_eq!(t.transform.position, [1.0, 2.0, 3.0]);
}

#[test]
fn every_truncation_is_an_error_naming_the_field() {
    for enc in [Encoding::Ros1, Encoding::Cdr] {
        for (kind, bytes) in all_encoded(enc, "map") {
            for n in 0..bytes.len() {
                let e = decode_any(kind, &bytes[..n], enc);
                // A cut inside CDR's end padding still decodes; nothing else may.
                if e.is_ok() {
                    assert!(
                        enc == Encoding::Cdr && bytes.len() - n < 8,
                        "{kind:?} {enc:?} cut at {n}"
                    );
                }
            }
            let e = decode_any(kind, &bytes[..bytes.len() / 2], enc).unwrap_err();
            assert!(e.contains("truncated"), "{e}");
        }
    }
}

#[test]
fn huge_counts_extra_bytes_and_bad_quaternions_are_refused() {
    let mut bytes = tf(0, &["map"]).encode(Encoding::Ros1);
    bytes[..4].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = TfMessage::decode(&bytes, Encoding::Ros1).unwrap_err();
    assert!(e.contains("transforms") && e.contains("elements"), "{e}");
    // A PoseWithCovarianceStamped is not a PoseStamped.
    let c = PoseWithCovarianceStampedMsg {
        header: header(0, "map"),
        pose: pose(0.0),
        covariance: [0.0; 36],
    };
    let e = PoseStampedMsg::decode(&c.encode(Encoding::Ros1), Encoding::Ros1).unwrap_err();
    assert!(e.contains("left over"), "{e}");
    let e = TfMessage::decode(&[0x00, 0x07, 0, 0, 0, 0, 0, 0], Encoding::Cdr).unwrap_err();
    assert!(e.contains("encapsulation"), "{e}");
    let mut p = pose(0.0);
    p.orientation_xyzw = [0.0; 4];
    assert!(p.isometry().unwrap_err().contains("length 0"));
    p.orientation_xyzw = [0.0, 0.0, 0.0, f64::NAN];
    assert!(p.isometry().unwrap_err().contains("non-finite"));
    let iso = pose(0.0).isometry().unwrap();
    let back = PoseFields::from_isometry(&iso);
    assert!(
        (back.isometry().unwrap().rotation.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12
    );
}

#[test]
fn type_names_of_both_spellings_are_known() {
    assert_eq!(
        PoseMsgKind::from_type_name("tf2_msgs/TFMessage"),
        Some(PoseMsgKind::Tf)
    );
    assert_eq!(
        PoseMsgKind::from_type_name("nav_msgs/msg/Odometry"),
        Some(PoseMsgKind::Odometry)
    );
    assert_eq!(
        PoseMsgKind::from_type_name("geometry_msgs/msg/PoseWithCovarianceStamped"),
        Some(PoseMsgKind::PoseWithCovarianceStamped)
    );
    assert_eq!(PoseMsgKind::from_type_name("sensor_msgs/LaserScan"), None);
}

fn arb_header(cdr: bool) -> impl Strategy<Value = Header> {
    (
        any::<u32>(),
        0i64..4_000_000_000,
        0u32..1_000_000_000,
        "[a-z_/]{0,12}",
    )
        .prop_map(move |(seq, sec, nsec, frame_id)| Header {
            seq: if cdr { 0 } else { seq },
            // ROS 1 stamps are u32 seconds; CDR's are i32.
            stamp_ns: i128::from(if cdr { sec % (i32::MAX as i64) } else { sec }) * 1_000_000_000
                + i128::from(nsec),
            frame_id,
        })
}

fn arb_pose() -> impl Strategy<Value = PoseFields> {
    (
        prop::array::uniform3(-1e6f64..1e6),
        prop::array::uniform4(-1f64..1.0),
    )
        .prop_map(|(position, orientation_xyzw)| PoseFields {
            position,
            orientation_xyzw,
        })
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(data in prop::collection::vec(any::<u8>(), 0..400), cdr in any::<bool>()) {
        let enc = if cdr { Encoding::Cdr } else { Encoding::Ros1 };
        for kind in PoseMsgKind::ALL {
            let _ = decode_any(kind, &data, enc);
        }
    }

    #[test]
    fn corrupted_messages_never_panic(at in 0usize..2000, byte in any::<u8>(), cdr in any::<bool>()) {
        let enc = if cdr { Encoding::Cdr } else { Encoding::Ros1 };
        for (kind, mut bytes) in all_encoded(enc, "odom") {
            let k = at % bytes.len();
            bytes[k] = byte;
            let _ = decode_any(kind, &bytes, enc);
        }
    }

    #[test]
    fn encode_then_decode_is_the_identity(
        cdr in any::<bool>(),
        transforms in prop::collection::vec((any::<bool>(), "[a-z]{0,9}", arb_pose()), 0..5),
        h in arb_header(false),
        p in arb_pose(),
        cov in prop::array::uniform32(-1e3f64..1e3),
    ) {
        let enc = if cdr { Encoding::Cdr } else { Encoding::Ros1 };
        let mut h = h;
        if cdr {
            h.seq = 0;
            h.stamp_ns %= i128::from(i32::MAX) * 1_000_000_000;
        }
        let t = TfMessage {
            transforms: transforms
                .into_iter()
                .map(|(b, child, transform)| TransformStampedMsg {
                    header: Header { frame_id: if b { h.frame_id.clone() } else { String::new() }, ..h.clone() },
                    child_frame_id: child,
                    transform,
                })
                .collect(),
        };
        prop_assert_eq!(TfMessage::decode(&t.encode(enc), enc).unwrap(), t);
        let mut covariance = [0.0; 36];
        covariance[..32].copy_from_slice(&cov);
        let o = OdometryMsg {
            header: h.clone(),
            child_frame_id: h.frame_id.chars().rev().collect(),
            pose: p,
            pose_covariance: covariance,
            twist: [cov[0], cov[1], cov[2], cov[3], cov[4], cov[5]],
            twist_covariance: covariance,
        };
        prop_assert_eq!(OdometryMsg::decode(&o.encode(enc), enc).unwrap(), o);
        let c = PoseWithCovarianceStampedMsg { header: h.clone(), pose: p, covariance };
        prop_assert_eq!(PoseWithCovarianceStampedMsg::decode(&c.encode(enc), enc).unwrap(), c);
        let s = PoseStampedMsg { header: h, pose: p };
        prop_assert_eq!(PoseStampedMsg::decode(&s.encode(enc), enc).unwrap(), s);
    }
}
