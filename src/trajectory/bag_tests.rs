//! Unit tests of `trajectory/bag.rs`: parsing sources, stamps, cleaning a series.

use super::*;
use nalgebra::Vector3;

fn at(x: f64) -> Isometry3<f64> {
    Isometry3::new(Vector3::new(x, 0.0, 0.0), Vector3::zeros())
}

#[test]
fn sources_parse_from_cli_text_and_print_back() {
    let tf = TrajectorySource::parse("tf:map:laser").unwrap();
    assert_eq!(
        tf,
        TrajectorySource::Tf {
            world_frame: "map".into(),
            positioning_frame: "laser".into()
        }
    );
    assert_eq!(tf.to_string(), "tf:map:laser");
    assert_eq!(
        "tf:/odom:/laser"
            .parse::<TrajectorySource>()
            .unwrap()
            .to_string(),
        "tf:odom:laser"
    );
    let topic: TrajectorySource = "topic:/odom".parse().unwrap();
    assert_eq!(
        topic,
        TrajectorySource::Topic {
            topic: "/odom".into()
        }
    );
    assert_eq!(topic.to_string(), "topic:/odom");
    for (bad, says) in [
        ("/odom", "expected topic:"),
        ("topic:", "no topic name"),
        ("tf:map", "two frame names"),
        ("tf:map:", "two frame names"),
        ("tf:a:b:c", "two frame names"),
        ("tf:map:map", "both 'map'"),
        ("pose:/x", "unknown kind 'pose'"),
    ] {
        let e = TrajectorySource::parse(bad).unwrap_err();
        assert!(e.contains(says) && e.contains(bad), "{bad}: {e}");
    }
}

#[test]
fn stamps_fall_back_to_log_time_when_zero() {
    assert_eq!(stamp_s(0, 2_500_000_000), 2.5);
    assert_eq!(stamp_s(1_250_000_000, 9), 1.25);
    let s = stamp_s(1_700_000_000_020_000_000, 0);
    assert!((s - 1_700_000_000.02).abs() < 1e-6);
}

#[test]
fn repeated_stamps_are_dropped_and_disorder_sorted_with_warnings() {
    let mut w = Vec::new();
    let s = clean_series(
        "/odom",
        vec![
            (0.0, at(0.0)),
            (1.0, at(1.0)),
            (1.0, at(9.0)),
            (3.0, at(3.0)),
            (2.0, at(2.0)),
        ],
        &mut w,
    );
    let stamps: Vec<f64> = s.iter().map(|p| p.0).collect();
    assert_eq!(stamps, [0.0, 1.0, 2.0, 3.0]);
    assert_eq!(s[1].1, at(1.0), "the first of a repeated stamp is kept");
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].contains("1 stamps earlier") && w[0].contains("/odom"),
        "{w:?}"
    );
    assert!(w[1].contains("1 messages repeat"), "{w:?}");
    let mut quiet = Vec::new();
    clean_series("x", vec![(0.0, at(0.0)), (1.0, at(1.0))], &mut quiet);
    assert!(quiet.is_empty());
}
