//! The split-face check (`AssignmentIssue::PartOfFace`) on the bundled
//! samples and simulated captures: silent on the automatic assignment (both
//! segmenters, level and tilted; the paper's rule leaves one segment over
//! several acquisition faces and the windows trimmed inside it), and raised
//! when, with a small h0, a window holds only one piece of a face.

use std::path::{Path, PathBuf};

use dual_lidar_calib::assign::{
    auto_assign, check_assignment, window_for_segment, AssignParams, AssignmentIssue, CheckLimits,
    DraftAssignment, Role, RoleWindow, ScanData,
};
use dual_lidar_calib::geometry::Pose;
use dual_lidar_calib::io::{load_capture_dir, read_rough_pose};
use dual_lidar_calib::pipeline::SensorView;
use dual_lidar_calib::scan::SensorRole;
use dual_lidar_calib::segment::{SegmentMethod, SegmentParams};
use dual_lidar_calib::sim::{simulate, SimConfig};

fn sample_dirs(set: &str, n: usize) -> (Vec<PathBuf>, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample_scans")
        .join(set);
    let dirs = (1..=n)
        .map(|k| root.join(format!("placement_{k}")))
        .collect();
    (dirs, root.join("rough.json"))
}

struct Views {
    positioning: SensorView,
    acquisition: SensorView,
}

impl Views {
    fn check(&self, draft: &DraftAssignment) -> Vec<AssignmentIssue> {
        check_assignment(
            draft,
            ScanData {
                points: &self.positioning.points,
                segments: &self.positioning.segments,
            },
            ScanData {
                points: &self.acquisition.points,
                segments: &self.acquisition.segments,
            },
            &CheckLimits::default(),
        )
    }
}

fn views(dir: &Path, segment: &SegmentParams) -> Views {
    let loaded = load_capture_dir(dir).unwrap();
    Views {
        positioning: SensorView::new(&loaded.capture.positioning, segment),
        acquisition: SensorView::new(&loaded.capture.acquisition, segment),
    }
}

fn try_auto_draft(v: &Views, rough: &Pose, params: &AssignParams) -> Option<DraftAssignment> {
    let auto = auto_assign(
        &v.positioning.points,
        &v.positioning.segments,
        &v.acquisition.points,
        &v.acquisition.segments,
        &rough.to_isometry(),
        params,
    )
    .ok()?;
    Some(DraftAssignment::from(auto.assignment))
}

fn auto_draft(v: &Views, rough: &Pose, params: &AssignParams) -> DraftAssignment {
    try_auto_draft(v, rough, params).expect("the sample is assigned")
}

fn part_of_face(issues: &[AssignmentIssue]) -> Vec<&AssignmentIssue> {
    issues
        .iter()
        .filter(|i| matches!(i, AssignmentIssue::PartOfFace { .. }))
        .collect()
}

#[test]
fn automatic_assignments_of_the_samples_are_whole_faces() {
    for (set, n, params) in [
        ("paper", 3, AssignParams::default()),
        ("realistic_tilted", 6, AssignParams::tilted()),
    ] {
        let (dirs, rough) = sample_dirs(set, n);
        let rough = Pose::from_isometry(&read_rough_pose(&rough).unwrap());
        for dir in dirs {
            let v = views(&dir, &SegmentParams::default());
            let issues = v.check(&auto_draft(&v, &rough, &params));
            assert!(
                part_of_face(&issues).is_empty(),
                "{}: {issues:?}",
                dir.display()
            );
        }
    }
}

#[test]
fn automatic_assignments_of_simulated_captures_are_whole_faces() {
    let mut checked = 0;
    for tilted in [false, true] {
        let params = if tilted {
            AssignParams::tilted()
        } else {
            AssignParams::default()
        };
        for method in [SegmentMethod::Robust, SegmentMethod::Paper] {
            let segment = SegmentParams {
                method,
                ..SegmentParams::default()
            };
            for seed in 0..8u64 {
                let config = SimConfig {
                    seed,
                    paper: seed % 2 == 0,
                    tilted,
                    ..SimConfig::paper()
                };
                let sim = simulate(&config).unwrap();
                let rough = Pose::from_isometry(&sim.rough);
                for c in &sim.captures {
                    let v = Views {
                        positioning: SensorView::new(&c.capture.positioning, &segment),
                        acquisition: SensorView::new(&c.capture.acquisition, &segment),
                    };
                    let Some(draft) = try_auto_draft(&v, &rough, &params) else {
                        continue; // refused: nothing to check
                    };
                    let issues = v.check(&draft);
                    assert!(
                        part_of_face(&issues).is_empty(),
                        "tilted {tilted}, {method:?}, seed {seed}, {}: {issues:?}",
                        c.name
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 80, "only {checked} captures assigned");
}

#[test]
fn one_piece_of_a_face_split_at_a_small_h0_is_flagged() {
    let (dirs, rough) = sample_dirs("paper", 3);
    let rough = Pose::from_isometry(&read_rough_pose(&rough).unwrap());
    let small = SegmentParams {
        h0_m: 0.002,
        ..SegmentParams::default()
    };
    let mut flagged = 0;
    for dir in &dirs {
        // The whole faces from the default settings; the h0 = 2 mm pieces inside them.
        let whole = views(dir, &SegmentParams::default());
        let good = auto_draft(&whole, &rough, &AssignParams::default());
        let split = views(dir, &small);
        for role in [Role::HA, Role::HB] {
            let Some(face) = good.get(role) else {
                continue;
            };
            let face_points = face.window.select(&split.positioning.points).len();
            // The largest piece of the face, as a user would click it.
            let Some(piece) = split
                .positioning
                .segments
                .iter()
                .filter(|s| {
                    let w = window_for_segment(s, &split.positioning.points);
                    face.window.contains(w.min_rad) && face.window.contains(w.max_rad)
                })
                .max_by_key(|s| s.points(&split.positioning.points).len())
            else {
                continue;
            };
            let piece_points = piece.points(&split.positioning.points).len();
            if 3 * piece_points > 2 * face_points {
                continue; // not split much: nothing to flag
            }
            let mut draft = good;
            draft.set(
                role,
                Some(RoleWindow {
                    window: window_for_segment(piece, &split.positioning.points),
                    sensor: SensorRole::Positioning,
                }),
            );
            let issues = split.check(&draft);
            let found = part_of_face(&issues);
            assert_eq!(found.len(), 1, "{}: {role}: {issues:?}", dir.display());
            let AssignmentIssue::PartOfFace {
                role: r,
                in_window,
                on_line,
            } = found[0]
            else {
                unreachable!()
            };
            assert_eq!(*r, role);
            assert_eq!(*in_window, piece_points);
            assert!(
                on_line + 3 >= face_points && *on_line <= face_points + 3,
                "{}: {role}: run {on_line} vs face {face_points}",
                dir.display()
            );
            flagged += 1;
        }
    }
    assert!(flagged > 0, "h0 = 2 mm split no sample face");
}
