//! From segments to bearing windows and back: the window that selects a
//! segment's points (the margin rule `auto.rs` uses too), whether a window holds a
//! segment, and which segment lies nearest a point (for picking in a view).

use nalgebra::Point2;

use super::window::BearingWindow;
use crate::scan::ScanPoint;
use crate::segment::Segment;

/// The smallest bearing step (rad, magnitude) between neighbouring points,
/// clamped to `[1e-6, 0.05]` rad (the rule of `auto.rs`); scans of
/// clockwise drivers (bearings falling with the beam index) give the same step.
pub fn bearing_step(points: &[ScanPoint]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1].bearing_rad - w[0].bearing_rad).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min)
        .clamp(1e-6, 0.05)
}

/// The bearing window around a segment's bearings, widened by 0.45 of the
/// bearing step on each side (the automatic assignment's rule), so it
/// selects exactly the segment's beams and the windows of neighbouring
/// segments never touch.
pub fn window_for_segment(segment: &Segment, points: &[ScanPoint]) -> BearingWindow {
    let margin = 0.45 * bearing_step(points);
    let (lo, hi) = if segment.bearing_min_rad <= segment.bearing_max_rad {
        (segment.bearing_min_rad, segment.bearing_max_rad)
    } else {
        (segment.bearing_max_rad, segment.bearing_min_rad)
    };
    BearingWindow {
        min_rad: lo - margin,
        max_rad: hi + margin,
    }
}

/// More than half of the segment's points lie in the window.
pub fn segment_in_window(segment: &Segment, points: &[ScanPoint], window: &BearingWindow) -> bool {
    let Some(own) = points.get(segment.first..=segment.last) else {
        return false;
    };
    let inside = own
        .iter()
        .filter(|p| window.contains(p.bearing_rad))
        .count();
    2 * inside > own.len()
}

/// Distance (m) from `query` to the segment's fitted line, clipped to the
/// stretch between its end points' projections.
pub fn distance_to_segment_m(segment: &Segment, points: &[ScanPoint], query: &Point2<f64>) -> f64 {
    let line = &segment.fit.line;
    let (Some(first), Some(last)) = (points.get(segment.first), points.get(segment.last)) else {
        return f64::INFINITY;
    };
    let (a, b) = (line.along_m(&first.xy), line.along_m(&last.xy));
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    let t = line.along_m(query).clamp(lo, hi);
    let foot = line.point + line.direction.into_inner() * t;
    (query - foot).norm()
}

/// The id of the segment nearest `query` (sensor frame, m), if one is
/// within `max_distance_m`.
pub fn nearest_segment(
    segments: &[Segment],
    points: &[ScanPoint],
    query: &Point2<f64>,
    max_distance_m: f64,
) -> Option<usize> {
    segments
        .iter()
        .map(|s| (s.id, distance_to_segment_m(s, points, query)))
        .filter(|(_, d)| *d <= max_distance_m)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(id, _)| id)
}

/// The bearing (rad) of a point in the sensor frame.
pub fn bearing_of(point: &Point2<f64>) -> f64 {
    point.y.atan2(point.x)
}

/// Distance (m) from `query` to the ray from the sensor origin at `bearing_rad`.
pub fn distance_to_ray_m(query: &Point2<f64>, bearing_rad: f64) -> f64 {
    let (s, c) = bearing_rad.sin_cos();
    let along = query.x * c + query.y * s;
    if along <= 0.0 {
        query.coords.norm()
    } else {
        (query.y * c - query.x * s).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assign::{auto_assign, AssignParams, Role};
    use crate::pipeline::SensorView;
    use crate::segment::{segment_scan, SegmentParams};

    /// Points along a wall x = 2 from bearing -0.3 to 0.3, then a wall y = 1.5.
    fn points() -> Vec<ScanPoint> {
        let mut out = Vec::new();
        for i in 0..120 {
            let bearing = -0.3 + i as f64 * 0.01;
            let mut range = 2.0 / bearing.cos();
            if bearing.sin() > 0.0 {
                range = range.min(1.5 / bearing.sin());
            }
            out.push(ScanPoint {
                beam: i,
                bearing_rad: bearing,
                range_m: range,
                xy: Point2::new(range * bearing.cos(), range * bearing.sin()),
                samples: 1,
            });
        }
        out
    }

    #[test]
    fn window_selects_exactly_the_segment() {
        let pts = points();
        let segments = segment_scan(&pts, &SegmentParams::default());
        assert!(segments.len() >= 2, "{segments:?}");
        for s in &segments {
            let w = window_for_segment(s, &pts);
            let selected: Vec<usize> = w.select(&pts).iter().map(|p| p.beam).collect();
            let own: Vec<usize> = s.points(&pts).iter().map(|p| p.beam).collect();
            assert_eq!(selected, own);
            assert!(segment_in_window(s, &pts, &w));
            assert!((w.max_rad - s.bearing_max_rad - 0.45 * 0.01).abs() < 1e-12);
        }
        let other = window_for_segment(&segments[0], &pts);
        assert!(!segment_in_window(&segments[1], &pts, &other));
    }

    #[test]
    fn nearest_segment_picks_the_closest_within_reach() {
        let pts = points();
        let segments = segment_scan(&pts, &SegmentParams::default());
        let first = &segments[0];
        let mid = pts[(first.first + first.last) / 2].xy;
        let query = Point2::new(mid.x - 0.03, mid.y);
        assert_eq!(
            nearest_segment(&segments, &pts, &query, 0.1),
            Some(first.id)
        );
        assert_eq!(nearest_segment(&segments, &pts, &query, 0.01), None);
        // Beyond the end of a segment the distance is to its end point.
        let end = pts[first.first].xy;
        let beyond = Point2::new(end.x, end.y - 0.5);
        let d = distance_to_segment_m(first, &pts, &beyond);
        assert!((d - 0.5).abs() < 0.05, "{d}");
        assert_eq!(nearest_segment(&[], &pts, &query, 1.0), None);
    }

    #[test]
    fn rays_and_bearings() {
        let q = Point2::new(1.0, 1.0);
        assert!((bearing_of(&q) - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(distance_to_ray_m(&q, std::f64::consts::FRAC_PI_4) < 1e-12);
        assert!((distance_to_ray_m(&q, 0.0) - 1.0).abs() < 1e-12);
        // Behind the origin the distance is to the origin.
        assert!((distance_to_ray_m(&q, std::f64::consts::PI) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn automatic_windows_hold_their_segments() {
        let config = crate::sim::SimConfig {
            frames: 3,
            placements: 1,
            ..crate::sim::SimConfig::paper()
        };
        let sim = crate::sim::simulate(&config).unwrap();
        let capture = &sim.captures[0].capture;
        let params = SegmentParams::default();
        let p = SensorView::new(&capture.positioning, &params);
        let a = SensorView::new(&capture.acquisition, &params);
        let auto = auto_assign(
            &p.points,
            &p.segments,
            &a.points,
            &a.segments,
            &sim.rough,
            &AssignParams::default(),
        )
        .unwrap();
        let [ha, hb] = auto.positioning_segments;
        let [la, lb, lc] = auto.acquisition_segments;
        let find = |segs: &[Segment], id: usize| *segs.iter().find(|s| s.id == id).unwrap();
        let cases = [
            (Role::HA, find(&p.segments, ha), &p.points),
            (Role::HB, find(&p.segments, hb), &p.points),
            (Role::LA, find(&a.segments, la), &a.points),
            (Role::LB, find(&a.segments, lb), &a.points),
            (Role::LC, find(&a.segments, lc), &a.points),
        ];
        // The automatic window is the segment's, give or take the beams at
        // face boundaries the assignment settles (`trim.rs`).
        let step = bearing_step(&a.points).max(bearing_step(&p.points));
        for (role, segment, points) in cases {
            let auto_window = auto.assignment.window(role);
            let own = window_for_segment(&segment, points);
            assert!(segment_in_window(&segment, points, &auto_window), "{role}");
            assert!(
                (auto_window.min_rad - own.min_rad).abs() <= 6.0 * step,
                "{role}"
            );
            assert!(
                (auto_window.max_rad - own.max_rad).abs() <= 6.0 * step,
                "{role}"
            );
        }
    }
}
