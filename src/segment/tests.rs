//! Scene-level tests of `segment_scan` on ray-cast synthetic scans.

use nalgebra::Point2;

use super::testscan::{corner_scene, label_runs, scan, Scene};
use super::*;

fn robust() -> SegmentParams {
    SegmentParams::default()
}

fn paper() -> SegmentParams {
    SegmentParams {
        method: SegmentMethod::Paper,
        ..SegmentParams::default()
    }
}

/// Structural invariants every output must satisfy.
pub(super) fn assert_well_formed(points: &[ScanPoint], segs: &[Segment]) {
    for (k, s) in segs.iter().enumerate() {
        assert_eq!(s.id, k);
        assert!(s.first <= s.last && s.last < points.len());
        assert!(s.points(points).iter().all(is_finite_point));
        assert!(s.fit.n_points == s.n_points());
        assert!(s.length_m.is_finite() && s.length_m >= 0.0);
        assert!(s.bearing_min_rad <= s.bearing_max_rad);
        if k > 0 {
            assert!(segs[k - 1].last < s.first, "overlap or out of order");
        }
    }
}

/// Noise-free checks: one segment per label run, each holding exactly the
/// points of its wall (a boundary point may belong to the neighbour only if
/// it lies on this wall's line too), with the wall's line to 1e-9.
pub(super) fn assert_exact(
    scene: &Scene,
    points: &[ScanPoint],
    labels: &[usize],
    segs: &[Segment],
) {
    assert_well_formed(points, segs);
    let truth = label_runs(labels);
    assert_eq!(
        segs.len(),
        truth.len(),
        "segments {segs:?}\ntruth {truth:?}"
    );
    for (s, &(wall, first, last)) in segs.iter().zip(&truth) {
        let w = &scene.walls[wall];
        for i in s.first..=s.last {
            assert!(
                labels[i] == wall || w.line_distance(&points[i].xy) < 1e-9,
                "point {i} of wall {} in the segment of wall {wall}",
                labels[i]
            );
        }
        assert!(s.first.abs_diff(first) <= 1 && s.last.abs_diff(last) <= 1);
        let d = s.fit.line.direction.into_inner();
        let wd = w.direction();
        assert!((d.x * wd.y - d.y * wd.x).abs() < 1e-9, "direction off");
        assert!(w.line_distance(&s.fit.line.point) < 1e-9, "offset off");
        let expected_len = (s.fit.line.along_m(&points[s.last].xy)
            - s.fit.line.along_m(&points[s.first].xy))
        .abs();
        assert!((s.length_m - expected_len).abs() < 1e-12);
    }
}

/// How the two corner faces (walls 0 and 1) came out.
struct Faces {
    /// Each face is exactly one segment, both ends within two points.
    found: bool,
    /// Some face is split: two segments lie mostly on it.
    split: bool,
}

fn corner_faces(labels: &[usize], segs: &[Segment]) -> Faces {
    let truth = label_runs(labels);
    let mut faces = Faces {
        found: true,
        split: false,
    };
    for face in [0, 1] {
        let &(_, first, last) = truth.iter().find(|t| t.0 == face).unwrap();
        let on_face: Vec<&Segment> = segs
            .iter()
            .filter(|s| {
                (s.first..=s.last).filter(|&i| labels[i] == face).count() * 2 > s.n_points()
            })
            .collect();
        faces.split |= on_face.len() > 1;
        let near = |s: &Segment| s.first.abs_diff(first) <= 2 && s.last.abs_diff(last) <= 2;
        faces.found &= matches!(on_face[..], [s] if near(s));
    }
    faces
}

#[test]
fn empty_and_tiny_inputs() {
    let scene = Scene::single_wall(Point2::new(2.0, -1.0), Point2::new(2.0, 1.0));
    let (pts, _) = scan(&scene, 0.5, 0.0, 0);
    for params in [robust(), paper()] {
        assert!(segment_scan(&[], &params).is_empty());
        assert!(segment_scan(&pts[..1], &params).is_empty());
        let two = SegmentParams {
            min_points: 2,
            ..params
        };
        let segs = segment_scan(&pts[..2], &two);
        assert_eq!(segs.len(), 1);
        assert_eq!((segs[0].first, segs[0].last), (0, 1));
        // min_points 0 or 1 still means at least two points per segment
        let zero = SegmentParams {
            min_points: 0,
            ..params
        };
        assert!(segment_scan(&pts[..1], &zero).is_empty());
    }
}

#[test]
fn all_collinear_points_are_one_exact_segment() {
    let scene = Scene::single_wall(Point2::new(2.5, -3.0), Point2::new(1.0, 3.0));
    let (pts, labels) = scan(&scene, 0.35, 0.0, 0);
    for params in [robust(), paper()] {
        let segs = segment_scan(&pts, &params);
        assert_exact(&scene, &pts, &labels, &segs);
        assert_eq!((segs[0].first, segs[0].last), (0, pts.len() - 1));
        let true_len = (pts[0].xy - pts[pts.len() - 1].xy).norm();
        assert!((segs[0].length_m - true_len).abs() < 1e-9);
    }
}

#[test]
fn garbage_input_never_panics() {
    let scene = corner_scene(2.0, 0.0);
    let (clean, _) = scan(&scene, 0.5, 0.01, 3);
    let bad = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        0.0,
    ];
    for (k, &v) in bad.iter().enumerate() {
        let mut pts = clean.clone();
        for i in (k..pts.len()).step_by(7) {
            pts[i].xy.x = v;
            pts[i].range_m = v;
            pts[i].bearing_rad = v;
        }
        // duplicates and out-of-order beams
        pts[20] = pts[21];
        pts[40].beam = 0;
        for params in [robust(), paper()] {
            let segs = segment_scan(&pts, &params);
            assert_well_formed(&pts, &segs);
        }
    }
    // all points at one spot: no line is defined, nothing comes out
    let same = vec![clean[0]; 50];
    for params in [robust(), paper()] {
        assert!(segment_scan(&same, &params).is_empty());
    }
}

#[test]
fn noise_free_corner_is_exact() {
    for (range, bearing, spacing) in [
        (1.5, 0.0, 0.5),
        (1.5, 0.3, 0.35),
        (2.0, -0.2, 0.5),
        (2.0, 0.1, 0.35),
        (2.5, 0.0, 0.35),
        (2.5, 0.5, 0.5),
    ] {
        let scene = corner_scene(range, bearing);
        let (pts, labels) = scan(&scene, spacing, 0.0, 0);
        let truth = label_runs(&labels);
        assert_eq!(truth.len(), 4, "background, face B, face A, background");
        assert!(truth[1..3]
            .iter()
            .all(|t| (40..=80).contains(&(t.2 + 1 - t.1))));
        let segs = segment_scan(&pts, &robust());
        assert_exact(&scene, &pts, &labels, &segs);
    }
}

#[test]
fn noisy_corner_faces_found_in_99_percent() {
    for (range, spacing) in [(1.5, 0.5), (2.5, 0.35)] {
        let scene = corner_scene(range, 0.1);
        let found = (0..200)
            .filter(|&seed| {
                let (pts, labels) = scan(&scene, spacing, 0.01, seed);
                let segs = segment_scan(&pts, &robust());
                assert_well_formed(&pts, &segs);
                let faces = corner_faces(&labels, &segs);
                assert!(!faces.split, "seed {seed}: a face is split: {segs:?}");
                faces.found
            })
            .count();
        assert!(found >= 198, "range {range}: faces found in {found}/200");
    }
}

#[test]
fn averaged_noise_level_is_easy() {
    // 1 cm over 20 frames averaged per beam: ~2.2 mm
    let scene = corner_scene(2.0, -0.1);
    for seed in 0..50 {
        let (pts, labels) = scan(&scene, 0.35, 0.0022, seed);
        let segs = segment_scan(&pts, &robust());
        assert_eq!(segs.len(), 4);
        assert!(corner_faces(&labels, &segs).found);
    }
}

/// At 1 cm noise the paper's rule fails either way. With `h0_m` below the
/// point spacing (5 mm, exact when noise-free) it shatters the faces into
/// pieces of a few points (with `min_points` 2: over ten times as many
/// pieces as the robust rule finds segments; with the default 8: hardly any
/// segment is left). With the default 3 cm it does not cut the corner. It
/// rarely finds both faces whole; the robust rule always does.
#[test]
fn paper_rule_fails_at_one_centimetre() {
    let scene = corner_scene(2.0, 0.1);
    let small = SegmentParams {
        h0_m: 0.005,
        ..paper()
    };
    let shards = SegmentParams {
        min_points: 2,
        ..small
    };
    let (mut n_small, mut n_shards, mut n_robust) = (0, 0, 0);
    let (mut whole_small, mut whole_default, mut whole_robust) = (0, 0, 0);
    for seed in 0..50 {
        let (pts, labels) = scan(&scene, 0.35, 0.01, seed);
        let s = segment_scan(&pts, &small);
        let d = segment_scan(&pts, &paper());
        let r = segment_scan(&pts, &robust());
        n_small += s.len();
        n_shards += segment_scan(&pts, &shards).len();
        n_robust += r.len();
        whole_small += usize::from(corner_faces(&labels, &s).found);
        whole_default += usize::from(corner_faces(&labels, &d).found);
        whole_robust += usize::from(corner_faces(&labels, &r).found);
    }
    assert_eq!(n_robust, 200);
    assert_eq!(whole_robust, 50);
    assert!(n_shards > 10 * n_robust, "{n_shards} pieces");
    assert!(n_small < 50, "{n_small} segments of 8 or more points");
    assert!(
        whole_small == 0,
        "5 mm: both faces whole in {whole_small}/50"
    );
    assert!(
        whole_default < 25,
        "3 cm: both faces whole in {whole_default}/50"
    );
}

/// A hole in a wall (beams with no return) whose sides are collinear: the
/// range jump breaks, and the pieces are not merged across it.
#[test]
fn range_jump_breaks_collinear_wall() {
    let scene = Scene::new(vec![
        (Point2::new(2.0, -1.5), Point2::new(2.0, -0.3)),
        (Point2::new(2.0, 0.3), Point2::new(2.0, 1.5)),
    ]);
    let (pts, labels) = scan(&scene, 0.5, 0.0, 0);
    let segs = segment_scan(&pts, &robust());
    assert_exact(&scene, &pts, &labels, &segs);
}

#[test]
fn short_pieces_are_dropped() {
    // a 6 cm post 1 m in front of a wall: ~3 points
    let scene = Scene::new(vec![
        (Point2::new(3.0, -2.0), Point2::new(3.0, 2.0)),
        (Point2::new(1.0, -0.03), Point2::new(1.0, 0.03)),
    ]);
    let (pts, labels) = scan(&scene, 0.5, 0.0, 0);
    let n_post = labels.iter().filter(|&&l| l == 1).count();
    assert!((2..8).contains(&n_post));
    let segs = segment_scan(&pts, &robust());
    assert_eq!(segs.len(), 2, "the wall on both sides of the post");
    assert!(segs.iter().all(|s| s.points(&pts).len() > 8));
    let keep = SegmentParams {
        min_points: 2,
        ..robust()
    };
    let segs = segment_scan(&pts, &keep);
    assert_exact(&scene, &pts, &labels, &segs);
}

/// Missing beams in a wall: up to `max_beam_gap` do not break at all; more
/// break the run, and the collinear pieces are merged again (no range jump).
#[test]
fn beam_gap_in_a_wall_stays_one_segment() {
    let scene = Scene::single_wall(Point2::new(2.0, -1.5), Point2::new(2.0, 1.5));
    let (pts, _) = scan(&scene, 0.5, 0.0, 0);
    for missing in [2usize, 3, 6, 8] {
        let mut cut = pts.clone();
        cut.drain(60..60 + missing);
        let segs = segment_scan(&cut, &robust());
        assert_eq!(segs.len(), 1, "{missing} missing beams");
        assert_eq!((segs[0].first, segs[0].last), (0, cut.len() - 1));
        assert!(
            segs[0]
                .fit
                .line
                .signed_distance_m(&Point2::new(2.0, 7.0))
                .abs()
                < 1e-9
        );
    }
    // a merge bridges the gap only while there is no range jump: 0.1 m +
    // 5 % of ~2 m is 0.2 m, about 11 beams of 0.5° here
    let mut cut = pts.clone();
    cut.drain(60..75);
    assert_eq!(segment_scan(&cut, &robust()).len(), 2);
}

/// A corner whose nearest beams are missing: the beam gap breaks, each face
/// is still exact.
#[test]
fn beam_gap_at_a_corner() {
    let scene = corner_scene(2.0, 0.0);
    let (mut pts, mut labels) = scan(&scene, 0.5, 0.0, 0);
    let corner = label_runs(&labels)[2].1;
    pts.drain(corner - 3..corner + 3);
    labels.drain(corner - 3..corner + 3);
    assert_exact(&scene, &pts, &labels, &segment_scan(&pts, &robust()));
}

/// Two parallel walls 5 cm apart, one after the other: not one line.
#[test]
fn offset_parallel_walls_are_not_merged() {
    let scene = Scene::new(vec![
        (Point2::new(2.0, -1.5), Point2::new(2.0, 0.0)),
        (Point2::new(2.05, 0.0), Point2::new(2.05, 1.5)),
    ]);
    let (pts, labels) = scan(&scene, 0.5, 0.0, 0);
    assert_exact(&scene, &pts, &labels, &segment_scan(&pts, &robust()));
}

/// Up to `lookahead - 1` consecutive outliers (8 cm off a wall) do not cut
/// it; `lookahead` of them do, and the wall is not merged across them.
#[test]
fn isolated_outliers_do_not_cut_a_face() {
    let scene = Scene::single_wall(Point2::new(2.0, -1.5), Point2::new(2.0, 1.5));
    let (pts, _) = scan(&scene, 0.5, 0.0, 0);
    let bump = |k: usize| {
        let mut p = pts.clone();
        for q in &mut p[50..50 + k] {
            q.range_m -= 0.08;
            q.xy = Point2::new(
                q.range_m * q.bearing_rad.cos(),
                q.range_m * q.bearing_rad.sin(),
            );
        }
        p
    };
    for k in [1, 2] {
        let segs = segment_scan(&bump(k), &robust());
        assert_eq!(segs.len(), 1, "{k} outliers");
        assert_eq!(segs[0].n_points(), pts.len());
    }
    let segs = segment_scan(&bump(3), &robust());
    assert_eq!(segs.len(), 2);
    assert_eq!((segs[0].last, segs[1].first), (49, 53));
    assert!(segs.iter().all(|s| s.fit.rms_m < 1e-6));
}
