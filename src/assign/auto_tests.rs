use nalgebra::Isometry3;

use super::*;
use crate::assign::{segment_in_window, window_for_segment};
use crate::geometry::LineFit;
use crate::pipeline::SensorView;
use crate::segment::SegmentParams;
use crate::sim::{simulate, SimCapture, SimConfig};

fn paper_sim(tilted: bool) -> crate::sim::Simulation {
    simulate(&SimConfig {
        frames: 5,
        placements: 3,
        tilted,
        ..SimConfig::paper()
    })
    .unwrap()
}

fn views(cap: &SimCapture) -> (SensorView, SensorView) {
    let params = SegmentParams::default();
    (
        SensorView::new(&cap.capture.positioning, &params),
        SensorView::new(&cap.capture.acquisition, &params),
    )
}

fn assign(
    p: &SensorView,
    a: &SensorView,
    rough: &Isometry3<f64>,
    params: &AssignParams,
) -> Result<AutoAssignment> {
    auto_assign(
        &p.points,
        &p.segments,
        &a.points,
        &a.segments,
        rough,
        params,
    )
}

/// Every window's points carry its role's label (90 % at least).
fn assert_matches_truth(cap: &SimCapture, p: &SensorView, a: &SensorView, auto: &AutoAssignment) {
    for role in Role::ALL {
        let (points, labels) = match role {
            Role::HA | Role::HB => (&p.points, &cap.positioning_faces),
            _ => (&a.points, &cap.acquisition_faces),
        };
        let selected = auto.assignment.window(role).select(points);
        let right = selected
            .iter()
            .filter(|q| labels[q.beam] == Some(role))
            .count();
        assert!(
            !selected.is_empty() && right * 10 >= selected.len() * 9,
            "{}: {role} holds {right} of {} right",
            cap.name,
            selected.len()
        );
    }
}

/// The segment `id` cut in two at its middle point, both halves refitted;
/// later ids shift up by one.
fn split(segments: &[Segment], points: &[ScanPoint], id: usize) -> Vec<Segment> {
    let mut out = Vec::new();
    for s in segments {
        if s.id != id {
            out.push(*s);
            continue;
        }
        let mid = (s.first + s.last) / 2;
        for (first, last) in [(s.first, mid), (mid + 1, s.last)] {
            let xy: Vec<_> = points[first..=last].iter().map(|p| p.xy).collect();
            let fit = LineFit::fit(&xy).unwrap();
            let along = |k: usize| fit.line.along_m(&points[k].xy);
            out.push(Segment {
                id: 0,
                first,
                last,
                fit,
                bearing_min_rad: points[first].bearing_rad.min(points[last].bearing_rad),
                bearing_max_rad: points[first].bearing_rad.max(points[last].bearing_rad),
                length_m: (along(last) - along(first)).abs(),
            });
        }
    }
    for (k, s) in out.iter_mut().enumerate() {
        s.id = k;
    }
    out
}

#[test]
fn paper_captures_are_assigned_right_in_both_modes() {
    let sim = paper_sim(false);
    for cap in &sim.captures {
        let (p, a) = views(cap);
        for params in [AssignParams::default(), AssignParams::tilted()] {
            let auto = assign(&p, &a, &sim.rough, &params).unwrap();
            assert_matches_truth(cap, &p, &a, &auto);
            assert!(auto
                .runner_up_score
                .is_none_or(|r| r - auto.score >= params.ambiguity_margin));
        }
    }
}

#[test]
fn tilted_captures_are_assigned_right_in_tilted_mode() {
    let sim = paper_sim(true);
    for cap in &sim.captures {
        let (p, a) = views(cap);
        let auto = assign(&p, &a, &sim.rough, &AssignParams::tilted()).unwrap();
        assert_matches_truth(cap, &p, &a, &auto);
    }
}

#[test]
fn a_face_split_in_two_is_merged_whole() {
    let sim = paper_sim(false);
    let cap = &sim.captures[0];
    let (p, a) = views(cap);
    let params = AssignParams::default();
    let whole = assign(&p, &a, &sim.rough, &params).unwrap();
    // Split H_B and L_C, each at its middle.
    let [_, hb] = whole.positioning_segments;
    let [_, _, lc] = whole.acquisition_segments;
    let p_split = split(&p.segments, &p.points, hb);
    let a_split = split(&a.segments, &a.points, lc);
    let auto = auto_assign(
        &p.points, &p_split, &a.points, &a_split, &sim.rough, &params,
    )
    .unwrap();
    assert_matches_truth(cap, &p, &a, &auto);
    assert_eq!(auto.role_segments[1].len(), 2, "{:?}", auto.role_segments);
    assert_eq!(auto.role_segments[4].len(), 2, "{:?}", auto.role_segments);
    // The merged windows select what the whole segments did.
    assert_eq!(auto.assignment.h_b, whole.assignment.h_b);
    assert_eq!(auto.assignment.l_c, whole.assignment.l_c);
}

#[test]
fn a_second_reading_close_in_misfit_is_refused_as_ambiguous() {
    let sim = paper_sim(false);
    let cap = &sim.captures[0];
    let (p, a) = views(cap);
    // A copy of the acquisition scan 3 cm off along its x axis: a second
    // consistent reading on other points, its misfit close to the first.
    let n = a.points.len();
    let mut points = a.points.clone();
    points.extend(a.points.iter().map(|q| ScanPoint {
        xy: nalgebra::Point2::new(q.xy.x + 0.03, q.xy.y),
        ..*q
    }));
    let mut segments = a.segments.clone();
    let k = segments.len();
    segments.extend(a.segments.iter().map(|s| {
        let mut fit = s.fit;
        fit.line.point.x += 0.03;
        Segment {
            id: s.id + k,
            first: s.first + n,
            last: s.last + n,
            fit,
            ..*s
        }
    }));
    let params = AssignParams {
        ambiguity_margin: 10.0,
        ..AssignParams::default()
    };
    let err = auto_assign(
        &p.points,
        &p.segments,
        &points,
        &segments,
        &sim.rough,
        &params,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("ambiguous"), "{err}");
    // With the default margin the same scans are told apart or refused, never mixed.
    if let Ok(auto) = auto_assign(
        &p.points,
        &p.segments,
        &points,
        &segments,
        &sim.rough,
        &AssignParams::default(),
    ) {
        let [la, lb, lc] = auto.acquisition_segments;
        assert!((la < k) == (lb < k) && (lb < k) == (lc < k), "{auto:?}");
    }
}

#[test]
fn a_scan_without_the_target_is_refused_with_words() {
    let sim = paper_sim(false);
    let cap = &sim.captures[0];
    let (p, a) = views(cap);
    let err = auto_assign(
        &p.points,
        &[],
        &a.points,
        &a.segments,
        &sim.rough,
        &AssignParams::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("no corner"), "{err}");
    // A rough pose turned half a turn puts no acquisition cut on the faces.
    let turned = sim.rough * Isometry3::rotation(nalgebra::Vector3::z() * std::f64::consts::PI);
    let err = assign(&p, &a, &turned, &AssignParams::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no three acquisition segments"), "{err}");
}

#[test]
fn windows_hold_their_segments_and_little_else() {
    let sim = paper_sim(false);
    for cap in &sim.captures {
        let (p, a) = views(cap);
        let auto = assign(&p, &a, &sim.rough, &AssignParams::default()).unwrap();
        let ids = [
            auto.positioning_segments[0],
            auto.positioning_segments[1],
            auto.acquisition_segments[0],
            auto.acquisition_segments[1],
            auto.acquisition_segments[2],
        ];
        for (role, id) in Role::ALL.into_iter().zip(ids) {
            let view = if matches!(role, Role::HA | Role::HB) {
                &p
            } else {
                &a
            };
            let s = view.segments.iter().find(|s| s.id == id).unwrap();
            let w = auto.assignment.window(role);
            assert!(segment_in_window(s, &view.points, &w), "{role}");
            let outside = w
                .select(&view.points)
                .iter()
                .filter(|q| !s.points(&view.points).iter().any(|o| o.beam == q.beam))
                .count();
            assert!(
                10 * outside <= s.n_points(),
                "{role}: {outside} points outside"
            );
            let own = window_for_segment(s, &view.points);
            assert!(w.min_rad >= own.min_rad - 0.05 && w.max_rad <= own.max_rad + 0.05);
        }
    }
}

#[test]
fn tilted_constructor_relaxes_only_the_tilt_checks() {
    let t = AssignParams::tilted();
    let d = AssignParams::default();
    assert!(!t.assume_level && d.assume_level);
    assert!((t.corner_angle_tolerance_rad - 40f64.to_radians()).abs() < 1e-12);
    assert_eq!(t.min_points, d.min_points);
    assert_eq!(t.plane_tolerance_m, d.plane_tolerance_m);
}
