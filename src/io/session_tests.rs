use super::*;
use crate::assign::{BearingWindow, Role, RoleWindow};
use crate::segment::SegmentMethod;

const POS: &str = r#"{"sensor": "positioning", "frames": [{"angle_min": 0.0,
    "angle_increment": 0.1, "ranges": [1.0, 1.1, 1.2]}]}"#;
const ACQ: &str = r#"{"sensor": "acquisition", "frames": [{"angle_min": -0.1,
    "angle_increment": 0.05, "ranges": [2.0, 2.1]}]}"#;

fn full_session() -> Session {
    let mut draft = DraftAssignment::default();
    draft.set(
        Role::HA,
        Some(RoleWindow {
            window: BearingWindow::new(0.1, 0.6).unwrap(),
            sensor: SensorRole::Positioning,
        }),
    );
    draft.set(
        Role::LC,
        Some(RoleWindow {
            window: BearingWindow::new(-0.15, 0.15).unwrap(),
            sensor: SensorRole::Positioning,
        }),
    );
    let mut settings = SessionSettings::default();
    settings.segment.h0_m = 0.045;
    settings.segment.method = SegmentMethod::Paper;
    settings.z = SessionZ {
        policy: ZChoice::Measured,
        measured_m: Some(0.951),
    };
    settings.min_points_per_face = 12;
    Session {
        version: SESSION_VERSION,
        captures: vec![
            SessionCapture {
                source: CaptureSource::Dir {
                    dir: PathBuf::from("scans/placement_1"),
                },
                assignment: Some(draft),
                forced_root: Some(1),
                excluded: true,
                solved: true,
            },
            SessionCapture {
                source: CaptureSource::Files {
                    positioning: PathBuf::from("a/p.csv"),
                    acquisition: PathBuf::from("a/q.json"),
                },
                assignment: None,
                forced_root: None,
                excluded: false,
                solved: false,
            },
        ],
        rough: Some(SessionRough {
            pose: Pose::new([-0.31, -0.015, 0.96], [0.0175, 0.4974, 0.0175]),
        }),
        rough_file: Some(PathBuf::from("scans/rough.json")),
        settings,
        selected: Some(1),
        export_frames: Some(SessionFrames {
            parent: "base_laser".into(),
            child: "tilt_laser".into(),
        }),
    }
}

#[test]
fn a_full_session_round_trips_through_text_and_file() {
    let session = full_session();
    let text = session_to_json(&session).unwrap();
    assert!(text.contains("\"dir\": \"scans/placement_1\""), "{text}");
    assert!(text.contains("\"policy\": \"measured\""), "{text}");
    assert_eq!(parse_session(&text).unwrap(), session);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("session.json");
    write_session(&path, &session).unwrap();
    assert_eq!(read_session(&path).unwrap(), session);
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no temporary file left"
    );
}

#[test]
fn missing_fields_take_defaults() {
    let s = parse_session(r#"{"version": 1, "captures": [{"source": {"dir": "x"}}]}"#).unwrap();
    assert_eq!(s.captures[0].assignment, None);
    assert_eq!(s.captures[0].forced_root, None);
    // Sessions from before the "use in solve" toggle use every capture.
    assert!(!s.captures[0].excluded);
    assert_eq!(s.rough, None);
    assert_eq!(s.settings, SessionSettings::default());
    assert_eq!(s.settings.z.policy(), Some(ZPolicy::Rough));
    let z = SessionZ {
        policy: ZChoice::Measured,
        measured_m: None,
    };
    assert_eq!(z.policy(), None);
}

#[test]
fn bad_sessions_are_refused_in_one_line() {
    let cases = [
        ("{", "invalid session JSON"),
        (
            r#"{"version": 2, "captures": []}"#,
            "session version 2 is not supported",
        ),
        (r#"{"version": 1}"#, "missing field `captures`"),
        (
            r#"{"version": 1, "captures": [], "selected": 0}"#,
            "selected capture 0 does not exist",
        ),
        (
            r#"{"version": 1, "captures": [], "settings": {"segment": {"h0_m": -1}}}"#,
            "segment.h0_m must be a positive number",
        ),
        (
            r#"{"version": 1, "captures": [{"source": {"file": "x"}}]}"#,
            "invalid session JSON",
        ),
    ];
    for (text, expected) in cases {
        let err = parse_session(text).unwrap_err();
        assert!(err.contains(expected), "{text}: {err}");
        assert!(!err.contains('\n'), "{err}");
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.json");
    std::fs::write(&path, "{").unwrap();
    let err = read_session(&path).unwrap_err().to_string();
    assert!(err.starts_with(&path.display().to_string()), "{err}");
    let mut bad = full_session();
    bad.selected = Some(5);
    let err = write_session(&path, &bad).unwrap_err().to_string();
    assert!(err.contains("refusing to write"), "{err}");
}

#[test]
fn scan_file_pairs_load_and_swaps_are_caught() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p.json");
    let a = dir.path().join("a.json");
    std::fs::write(&p, POS).unwrap();
    std::fs::write(&a, ACQ).unwrap();
    let source = CaptureSource::Files {
        positioning: p.clone(),
        acquisition: a.clone(),
    };
    let loaded = load_capture_source(&source).unwrap();
    assert_eq!(loaded.capture.positioning.frames[0].ranges_m.len(), 3);
    assert_eq!(loaded.dir, dir.path());
    let swapped = CaptureSource::Files {
        positioning: a.clone(),
        acquisition: p,
    };
    let err = load_capture_source(&swapped).unwrap_err().to_string();
    assert!(err.starts_with(&a.display().to_string()), "{err}");
    assert!(err.contains("look swapped"), "{err}");
    let missing = CaptureSource::Dir {
        dir: dir.path().join("nope"),
    };
    let err = load_capture_source(&missing).unwrap_err().to_string();
    assert!(err.contains("capture directory not found"), "{err}");
    assert_eq!(missing.name(), "nope");
    assert_eq!(
        source.name(),
        dir.path().file_name().unwrap().to_string_lossy()
    );
}
