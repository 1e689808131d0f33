//! How far the straight run of points a role's window lies on continues
//! beyond the window. A face split by the segmentation (a small `h0`) shows
//! as a run much longer than the window that leaves the window's segments;
//! faces meeting at the target's corner are not collinear, so the run stops
//! there.

use super::window::BearingWindow;
use crate::geometry::LineFit;
use crate::scan::ScanPoint;
use crate::segment::Segment;

/// A point is on the line within `max(RMS_FACTOR · rms, MIN_TOLERANCE_M)`.
pub const RMS_FACTOR: f64 = 3.0;
pub const MIN_TOLERANCE_M: f64 = 0.003;
/// Beams (missing or off the line) the walk steps over between two points on it.
pub const MAX_GAP_BEAMS: usize = 2;
/// The run is flagged when it holds more than this many times the window's
/// points, and at least `MIN_EXTRA_POINTS` more.
pub const RUN_RATIO: f64 = 1.2;
pub const MIN_EXTRA_POINTS: usize = 5;

/// The window's points and the points of the straight run through them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StraightRun {
    pub in_window: usize,
    pub on_line: usize,
    /// Indices (into the points) of the run's first and last point.
    pub first: usize,
    pub last: usize,
}

impl StraightRun {
    /// The run continues well beyond the window.
    pub fn is_part_of_face(&self) -> bool {
        self.on_line as f64 > RUN_RATIO * self.in_window as f64
            && self.on_line >= self.in_window + MIN_EXTRA_POINTS
    }

    /// Some point of the run lies outside all of `segments` (the ones the
    /// window touches): the face goes on in other pieces. A window trimmed
    /// inside one segment (as the automatic assignment does next to the
    /// bends of a segment over several faces) stays inside.
    pub fn leaves(&self, segments: &[&Segment]) -> bool {
        (self.first..=self.last).any(|i| !segments.iter().any(|s| s.first <= i && i <= s.last))
    }
}

/// Walks outward beam by beam from each edge of `window` over `points`
/// (valid beams in beam order) while the points lie within the tolerance of
/// `fit` (the line through the window's points), stepping over at most
/// `MAX_GAP_BEAMS` beams (missing, or off the line) between two points on
/// it; the run holds every point from its first to its last point on the
/// line. `None` when the window holds no point.
pub fn straight_run(
    points: &[ScanPoint],
    window: &BearingWindow,
    fit: &LineFit,
) -> Option<StraightRun> {
    let inside: Vec<usize> = (0..points.len())
        .filter(|&i| window.contains(points[i].bearing_rad))
        .collect();
    let (&first, &last) = (inside.first()?, inside.last()?);
    let tolerance_m = (RMS_FACTOR * fit.rms_m).max(MIN_TOLERANCE_M);
    let on_line = |p: &ScanPoint| fit.line.signed_distance_m(&p.xy).abs() <= tolerance_m;
    // The points spanned from the edge to the outermost point on the line
    // (noisy points stepped over inside the run belong to it).
    let walk = |edge: usize, outward: &mut dyn Iterator<Item = usize>| -> usize {
        let mut last_on_line = edge;
        for i in outward {
            let p = &points[i];
            if p.beam.abs_diff(points[last_on_line].beam).saturating_sub(1) > MAX_GAP_BEAMS {
                break;
            }
            if on_line(p) {
                last_on_line = i;
            }
        }
        last_on_line.abs_diff(edge)
    };
    let before = walk(first, &mut (0..first).rev());
    let after = walk(last, &mut (last + 1..points.len()));
    Some(StraightRun {
        in_window: inside.len(),
        on_line: inside.len() + before + after,
        first: first - before,
        last: last + after,
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::Point2;

    use super::*;

    fn point(beam: usize, xy: Point2<f64>) -> ScanPoint {
        ScanPoint {
            beam,
            bearing_rad: xy.y.atan2(xy.x),
            range_m: xy.coords.norm(),
            xy,
            samples: 1,
        }
    }

    /// The window over points `from..=to` of `points` (by index).
    fn window_over(points: &[ScanPoint], from: usize, to: usize) -> BearingWindow {
        let half_step = 0.25 * (points[1].bearing_rad - points[0].bearing_rad).abs();
        BearingWindow::new(
            points[from].bearing_rad - half_step,
            points[to].bearing_rad + half_step,
        )
        .unwrap()
    }

    fn fit_of(points: &[ScanPoint], window: &BearingWindow) -> LineFit {
        let xy: Vec<_> = window.select(points).iter().map(|p| p.xy).collect();
        LineFit::fit(&xy).unwrap()
    }

    /// A wall x = 2 m seen at bearings -0.3..0.3 rad: 62 points.
    fn wall() -> Vec<ScanPoint> {
        (0..62)
            .map(|i| {
                let b = -0.3 + i as f64 * 0.6 / 61.0;
                point(i, Point2::new(2.0, 2.0 * b.tan()))
            })
            .collect()
    }

    #[test]
    fn a_window_over_part_of_a_wall_sees_the_whole_wall() {
        let points = wall();
        let window = window_over(&points, 10, 48);
        let run = straight_run(&points, &window, &fit_of(&points, &window)).unwrap();
        assert_eq!(
            run,
            StraightRun {
                in_window: 39,
                on_line: 62,
                first: 0,
                last: 61,
            }
        );
        assert!(run.is_part_of_face());
    }

    #[test]
    fn a_run_leaves_the_segments_it_reaches_beyond() {
        let points = wall();
        let seg = |first: usize, last: usize| {
            let xy: Vec<_> = points[first..=last].iter().map(|p| p.xy).collect();
            let fit = LineFit::fit(&xy).unwrap();
            Segment {
                id: 0,
                first,
                last,
                fit,
                bearing_min_rad: points[first].bearing_rad,
                bearing_max_rad: points[last].bearing_rad,
                length_m: 0.0,
            }
        };
        let window = window_over(&points, 10, 48);
        let run = straight_run(&points, &window, &fit_of(&points, &window)).unwrap();
        assert!(!run.leaves(&[&seg(0, 61)]));
        assert!(run.leaves(&[&seg(10, 48)]));
        assert!(run.leaves(&[&seg(0, 48)]));
        assert!(!run.leaves(&[&seg(0, 30), &seg(31, 61)]));
    }

    #[test]
    fn the_whole_wall_is_not_part_of_a_face() {
        let points = wall();
        let window = window_over(&points, 0, 61);
        let run = straight_run(&points, &window, &fit_of(&points, &window)).unwrap();
        assert_eq!(
            run,
            StraightRun {
                in_window: 62,
                on_line: 62,
                first: 0,
                last: 61,
            }
        );
        assert!(!run.is_part_of_face());
    }

    #[test]
    fn gaps_of_two_beams_are_stepped_over_longer_ones_end_the_run() {
        // Beams 30 and 31 missing, then 38..=40 missing.
        let mut points = wall();
        points.retain(|p| ![30, 31, 38, 39, 40].contains(&p.beam));
        let window = window_over(&points, 0, 19); // beams 0..=19
        let run = straight_run(&points, &window, &fit_of(&points, &window)).unwrap();
        // 20 in the window, beams 20..=29 and 32..=37 beyond it; 41.. cut off.
        assert_eq!(
            run,
            StraightRun {
                in_window: 20,
                on_line: 36,
                first: 0,
                last: 35,
            }
        );
    }

    #[test]
    fn noisy_points_stepped_over_belong_to_the_run() {
        // Beams 40, 41 and 50 pushed 2 cm off the wall: stepped over, counted.
        let mut points = wall();
        for beam in [40, 41, 50] {
            points[beam].xy.x += 0.02;
        }
        let window = window_over(&points, 0, 19);
        let run = straight_run(&points, &window, &fit_of(&points, &window)).unwrap();
        assert_eq!(
            run,
            StraightRun {
                in_window: 20,
                on_line: 62,
                first: 0,
                last: 61,
            }
        );
        // Three in a row end the run before them.
        points[42].xy.x += 0.02;
        let run = straight_run(&points, &window, &fit_of(&points, &window)).unwrap();
        assert_eq!(
            run,
            StraightRun {
                in_window: 20,
                on_line: 40,
                first: 0,
                last: 39,
            }
        );
    }

    #[test]
    fn the_run_stops_at_a_corner() {
        // A concave right-angled corner at (2, 0.4): the wall x = 2 below it,
        // the wall y = 0.4 (receding) after it, one beam per 0.01 rad.
        let corner = (0.4f64 / 2.0).atan();
        let points: Vec<ScanPoint> = (0..100)
            .map(|i| {
                let b = -0.4 + i as f64 * 0.01;
                let r = if b <= corner {
                    2.0 / b.cos()
                } else {
                    0.4 / b.sin()
                };
                point(i, Point2::new(r * b.cos(), r * b.sin()))
            })
            .collect();
        let last_on_wall = points
            .iter()
            .rposition(|p| p.bearing_rad <= corner)
            .unwrap();
        let window = window_over(&points, 0, last_on_wall);
        let run = straight_run(&points, &window, &fit_of(&points, &window)).unwrap();
        assert_eq!(run.in_window, last_on_wall + 1);
        assert!(run.on_line <= run.in_window + 1, "{run:?}");
        assert!(!run.is_part_of_face());
    }
}
