use nalgebra::Point2;

use super::*;
use crate::assign::window_for_segment;
use crate::segment::{segment_scan, SegmentParams};

/// A concave corner at (2, 0) whose walls make `180° - 2 alpha` with each
/// other (alpha = 45°: perpendicular); with `side_wall`, a near wall x = 1
/// for bearings below -0.4 rad.
fn corner_scan(alpha: f64, side_wall: bool) -> Vec<ScanPoint> {
    let mut out = Vec::new();
    for i in 0..=180 {
        let b = -0.9 + i as f64 * 0.01;
        let r = if side_wall && b < -0.4 {
            1.0 / b.cos()
        } else if b >= 0.0 {
            2.0 * alpha.sin() / (alpha + b).sin()
        } else {
            2.0 * alpha.sin() / (alpha - b).sin()
        };
        if !side_wall && b < -0.6 {
            continue;
        }
        out.push(ScanPoint {
            beam: i,
            bearing_rad: b,
            range_m: r,
            xy: Point2::new(r * b.cos(), r * b.sin()),
            samples: 1,
        });
    }
    out
}

struct Fixture {
    p_points: Vec<ScanPoint>,
    p_segments: Vec<Segment>,
    a_points: Vec<ScanPoint>,
    a_segments: Vec<Segment>,
}

impl Fixture {
    fn new(alpha: f64) -> Self {
        let params = SegmentParams::default();
        let p_points = corner_scan(alpha, false);
        let a_points = corner_scan(std::f64::consts::FRAC_PI_4, true);
        let p_segments = segment_scan(&p_points, &params);
        let a_segments = segment_scan(&a_points, &params);
        assert_eq!(p_segments.len(), 2, "{p_segments:?}");
        assert_eq!(a_segments.len(), 3, "{a_segments:?}");
        Fixture {
            p_points,
            p_segments,
            a_points,
            a_segments,
        }
    }

    fn window(&self, sensor: SensorRole, segment: usize) -> RoleWindow {
        let (points, segments) = match sensor {
            SensorRole::Positioning => (&self.p_points, &self.p_segments),
            SensorRole::Acquisition => (&self.a_points, &self.a_segments),
        };
        RoleWindow {
            window: window_for_segment(&segments[segment], points),
            sensor,
        }
    }

    /// H_A on the left wall, H_B on the right one, L_A/L_B/L_C on the three
    /// acquisition segments.
    fn good(&self) -> DraftAssignment {
        let mut d = DraftAssignment::default();
        d.set(Role::HA, Some(self.window(SensorRole::Positioning, 1)));
        d.set(Role::HB, Some(self.window(SensorRole::Positioning, 0)));
        d.set(Role::LA, Some(self.window(SensorRole::Acquisition, 2)));
        d.set(Role::LB, Some(self.window(SensorRole::Acquisition, 1)));
        d.set(Role::LC, Some(self.window(SensorRole::Acquisition, 0)));
        d
    }

    fn check(&self, d: &DraftAssignment) -> Vec<AssignmentIssue> {
        check_assignment(
            d,
            ScanData {
                points: &self.p_points,
                segments: &self.p_segments,
            },
            ScanData {
                points: &self.a_points,
                segments: &self.a_segments,
            },
            &CheckLimits::default(),
        )
    }
}

#[test]
fn a_good_assignment_has_no_issues_and_is_complete() {
    let f = Fixture::new(std::f64::consts::FRAC_PI_4);
    let d = f.good();
    assert_eq!(f.check(&d), vec![]);
    let a = d.complete().expect("complete");
    assert_eq!(DraftAssignment::from(a), d);
    assert_eq!(
        d.roles_of_segment(SensorRole::Acquisition, &f.a_segments[2], &f.a_points),
        vec![Role::LA]
    );
}

#[test]
fn missing_and_wrong_lidar_roles_are_named() {
    let f = Fixture::new(std::f64::consts::FRAC_PI_4);
    let mut d = f.good();
    d.set(Role::LC, None);
    d.set(Role::HA, Some(f.window(SensorRole::Acquisition, 2)));
    let issues = f.check(&d);
    assert!(
        issues.contains(&AssignmentIssue::Missing { role: Role::LC }),
        "{issues:?}"
    );
    assert!(issues.contains(&AssignmentIssue::WrongLidar {
        role: Role::HA,
        given: SensorRole::Acquisition
    }));
    assert!(issues.iter().all(|i| i.is_blocking()), "{issues:?}");
    assert_eq!(d.complete(), None);
    let text: Vec<String> = issues.iter().map(|i| i.to_string()).collect();
    assert!(text.contains(&"L_C has no segment".to_string()), "{text:?}");
    assert!(
        text.contains(
            &"H_A is a positioning role but was given a segment of the acquisition scan"
                .to_string()
        ),
        "{text:?}"
    );
}

#[test]
fn two_roles_on_one_segment_and_overlaps_are_flagged() {
    let f = Fixture::new(std::f64::consts::FRAC_PI_4);
    let mut d = f.good();
    d.set(Role::LB, d.get(Role::LA));
    let issues = f.check(&d);
    assert!(
        issues.contains(&AssignmentIssue::SharedSegment {
            roles: [Role::LA, Role::LB],
            segment: 2
        }),
        "{issues:?}"
    );
    assert_eq!(
        issues[0].to_string(),
        "L_A and L_B are on the same acquisition segment #2"
    );
    // A window reaching a few beams into its neighbour: overlap, no shared segment.
    let mut d = f.good();
    let mut hb = f.window(SensorRole::Positioning, 0);
    hb.window.max_rad += 0.03;
    d.set(Role::HB, Some(hb));
    let issues = f.check(&d);
    assert!(
        issues.contains(&AssignmentIssue::Overlap {
            roles: [Role::HA, Role::HB],
            beams: 3
        }),
        "{issues:?}"
    );
    assert!(issues
        .iter()
        .any(|i| matches!(i, AssignmentIssue::SeveralSegments { role: Role::HB, .. })));
}

#[test]
fn windows_touching_between_beams_are_fine() {
    let f = Fixture::new(std::f64::consts::FRAC_PI_4);
    let mut d = f.good();
    let ha = d.get(Role::HA).unwrap();
    let mut hb = d.get(Role::HB).unwrap();
    hb.window.max_rad = ha.window.min_rad;
    d.set(Role::HB, Some(hb));
    assert!(hb.window.overlaps(&ha.window), "the windows touch");
    assert_eq!(f.check(&d), vec![]);
}

#[test]
fn too_few_points_and_bent_faces_are_flagged() {
    let f = Fixture::new(std::f64::consts::FRAC_PI_4);
    let mut d = f.good();
    let mut la = f.window(SensorRole::Acquisition, 2);
    la.window.max_rad = la.window.min_rad + 0.032;
    d.set(Role::LA, Some(la));
    let issues = f.check(&d);
    assert_eq!(
        issues,
        vec![AssignmentIssue::TooFewPoints {
            role: Role::LA,
            points: 3,
            min: 10
        }]
    );
    assert!(!issues[0].is_blocking());
    assert_eq!(
        issues[0].to_string(),
        "L_A has 3 points, at least 10 are needed"
    );
    // L_A over both walls of the acquisition corner (L_B cleared).
    let mut d = f.good();
    let both = BearingWindow::new(-0.39, 0.9).unwrap();
    d.set(
        Role::LA,
        Some(RoleWindow {
            window: both,
            sensor: SensorRole::Acquisition,
        }),
    );
    d.set(Role::LB, None);
    let issues = f.check(&d);
    assert!(
        issues
            .iter()
            .any(|i| matches!(i, AssignmentIssue::NotStraight { role: Role::LA, .. })),
        "{issues:?}"
    );
    assert!(issues.contains(&AssignmentIssue::SeveralSegments {
        role: Role::LA,
        segments: vec![1, 2]
    }));
}

#[test]
fn far_from_perpendicular_walls_are_flagged() {
    let f = Fixture::new(30f64.to_radians());
    let issues = f.check(&f.good());
    assert_eq!(issues.len(), 1, "{issues:?}");
    let AssignmentIssue::NotPerpendicular { angle_rad, .. } = issues[0] else {
        panic!("{issues:?}");
    };
    assert!((angle_rad.to_degrees() - 60.0).abs() < 0.01, "{angle_rad}");
    assert_eq!(
        issues[0].to_string(),
        "H_A and H_B meet at 60.0°, not within ±10.0° of 90°"
    );
}

#[test]
fn drafts_serialize_as_a_role_map() {
    let f = Fixture::new(std::f64::consts::FRAC_PI_4);
    let mut d = f.good();
    d.set(Role::HB, None);
    let text = serde_json::to_string(&d).unwrap();
    assert!(text.starts_with("{\"H_A\":{\"window\":["), "{text}");
    assert!(!text.contains("H_B"), "{text}");
    let back: DraftAssignment = serde_json::from_str(&text).unwrap();
    assert_eq!(back, d);
}

/// A segment over points `first..=last`.
fn piece(id: usize, first: usize, last: usize, points: &[ScanPoint]) -> Segment {
    let pts = &points[first..=last];
    let xy: Vec<_> = pts.iter().map(|p| p.xy).collect();
    let fit = LineFit::fit(&xy).unwrap();
    Segment {
        id,
        first,
        last,
        length_m: fit.line.along_m(&xy[xy.len() - 1]) - fit.line.along_m(&xy[0]),
        fit,
        bearing_min_rad: pts[0].bearing_rad,
        bearing_max_rad: pts[pts.len() - 1].bearing_rad,
    }
}

/// A straight wall x = 2 m of 62 points, the positioning scan, cut into
/// `pieces` (index ranges, as a small h0 would); H_A's window over beams
/// `from..=to` only.
fn wall_check(pieces: &[(usize, usize)], from: usize, to: usize) -> Vec<AssignmentIssue> {
    let points: Vec<ScanPoint> = (0..62)
        .map(|i| {
            let b = -0.3 + i as f64 * 0.01;
            let r = 2.0 / b.cos();
            ScanPoint {
                beam: i,
                bearing_rad: b,
                range_m: r,
                xy: Point2::new(r * b.cos(), r * b.sin()),
                samples: 1,
            }
        })
        .collect();
    let segments: Vec<Segment> = pieces
        .iter()
        .enumerate()
        .map(|(id, &(first, last))| piece(id, first, last, &points))
        .collect();
    let mut d = DraftAssignment::default();
    d.set(
        Role::HA,
        Some(RoleWindow {
            window: BearingWindow::new(
                points[from].bearing_rad - 0.004,
                points[to].bearing_rad + 0.004,
            )
            .unwrap(),
            sensor: SensorRole::Positioning,
        }),
    );
    let none = ScanData {
        points: &[],
        segments: &[],
    };
    check_assignment(
        &d,
        ScanData {
            points: &points,
            segments: &segments,
        },
        none,
        &CheckLimits::default(),
    )
    .into_iter()
    .filter(|i| !matches!(i, AssignmentIssue::Missing { .. }))
    .collect()
}

/// The wall cut in three pieces, the middle one of 39 points.
const SPLIT: [(usize, usize); 3] = [(0, 11), (12, 50), (51, 61)];

#[test]
fn a_window_over_one_piece_of_a_split_face_is_flagged() {
    let issues = wall_check(&SPLIT, 12, 50);
    assert_eq!(
        issues,
        vec![AssignmentIssue::PartOfFace {
            role: Role::HA,
            in_window: 39,
            on_line: 62
        }]
    );
    assert!(!issues[0].is_blocking());
    assert_eq!(
        issues[0].to_string(),
        "H_A: the window holds 39 of the 62 points on its straight line; \
         the face was split by the segmentation (raise h0) or widen the window"
    );
    // The whole wall, or all but a few beams at its ends: nothing to say
    // (the window covering several pieces is said by SeveralSegments).
    let whole = wall_check(&SPLIT, 0, 61);
    assert!(
        !whole
            .iter()
            .any(|i| matches!(i, AssignmentIssue::PartOfFace { .. })),
        "{whole:?}"
    );
    assert_eq!(wall_check(&[(0, 61)], 0, 61), vec![]);
    assert_eq!(wall_check(&[(0, 61)], 2, 59), vec![]);
}

#[test]
fn a_window_trimmed_inside_one_segment_is_not_a_split_face() {
    // The automatic assignment trims windows inside a segment that runs
    // over several faces (the paper's rule on the acquisition scan): the
    // run does not leave the window's segment, so the check keeps quiet.
    assert_eq!(wall_check(&[(0, 61)], 12, 50), vec![]);
}

#[test]
fn windows_ending_at_the_corner_are_whole_faces() {
    // The corner fixture: each H window runs from the wall's outer end to
    // the corner, and the wall beyond it, another segment, is not collinear.
    let f = Fixture::new(std::f64::consts::FRAC_PI_4);
    let issues = f.check(&f.good());
    assert!(
        !issues
            .iter()
            .any(|i| matches!(i, AssignmentIssue::PartOfFace { .. })),
        "{issues:?}"
    );
}
