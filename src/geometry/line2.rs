//! Total-least-squares 2D lines and an O(1)-update accumulator for them.

use nalgebra::{Point2, Unit, Vector2};

/// An infinite 2D line through `point` along unit `direction`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line2 {
    pub point: Point2<f64>,
    pub direction: Unit<Vector2<f64>>,
}

impl Line2 {
    /// Unit normal (direction turned +90°).
    pub fn normal(&self) -> Vector2<f64> {
        Vector2::new(-self.direction.y, self.direction.x)
    }

    /// Signed perpendicular distance (m) of `p` from the line.
    pub fn signed_distance_m(&self, p: &Point2<f64>) -> f64 {
        self.normal().dot(&(p - self.point))
    }

    /// Coordinate of `p`'s projection along the direction, from `point`.
    pub fn along_m(&self, p: &Point2<f64>) -> f64 {
        self.direction.dot(&(p - self.point))
    }

    /// Intersection with another line, `None` when (nearly) parallel.
    pub fn intersect(&self, other: &Line2) -> Option<Point2<f64>> {
        let d1 = self.direction.into_inner();
        let d2 = other.direction.into_inner();
        let det = d1.x * (-d2.y) - d1.y * (-d2.x);
        if det.abs() < 1e-9 {
            return None;
        }
        let rhs = other.point - self.point;
        let s = (rhs.x * (-d2.y) - rhs.y * (-d2.x)) / det;
        Some(self.point + d1 * s)
    }
}

/// A fitted line with its quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub line: Line2,
    /// Root mean square perpendicular residual (m).
    pub rms_m: f64,
    pub n_points: usize,
}

impl LineFit {
    /// Total least squares over `points` (two-pass, numerically careful).
    /// `None` for fewer than two points or all points coincident.
    pub fn fit(points: &[Point2<f64>]) -> Option<LineFit> {
        if points.len() < 2 {
            return None;
        }
        let n = points.len() as f64;
        let mean = points
            .iter()
            .fold(Vector2::zeros(), |acc, p| acc + p.coords)
            / n;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in points {
            let d = p.coords - mean;
            sxx += d.x * d.x;
            sxy += d.x * d.y;
            syy += d.y * d.y;
        }
        Self::from_moments(Point2::from(mean), sxx / n, sxy / n, syy / n, points.len())
    }

    /// The line from central second moments (covariance entries).
    fn from_moments(mean: Point2<f64>, cxx: f64, cxy: f64, cyy: f64, n: usize) -> Option<LineFit> {
        let trace = cxx + cyy;
        if !(trace > 0.0) || !trace.is_finite() {
            return None;
        }
        // Eigen-decomposition of the 2x2 covariance: the direction of the
        // largest eigenvalue; the smallest is the mean squared residual.
        let half_diff = 0.5 * (cxx - cyy);
        let root = (half_diff * half_diff + cxy * cxy).sqrt();
        let small = (0.5 * trace - root).max(0.0);
        let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
        let direction = Unit::new_normalize(Vector2::new(angle.cos(), angle.sin()));
        Some(LineFit {
            line: Line2 {
                point: mean,
                direction,
            },
            rms_m: small.sqrt(),
            n_points: n,
        })
    }
}

/// Running sums for a TLS line: add or remove a point in O(1).
/// Coordinates are taken relative to the first point added, which keeps the
/// sums well conditioned far from the origin.
#[derive(Debug, Clone, Copy, Default)]
pub struct LineAccumulator {
    origin: Vector2<f64>,
    n: usize,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

impl LineAccumulator {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    pub fn add(&mut self, p: &Point2<f64>) {
        if self.n == 0 {
            *self = LineAccumulator {
                origin: p.coords,
                ..Self::default()
            };
        }
        let d = p.coords - self.origin;
        self.n += 1;
        self.sx += d.x;
        self.sy += d.y;
        self.sxx += d.x * d.x;
        self.sxy += d.x * d.y;
        self.syy += d.y * d.y;
    }

    pub fn remove(&mut self, p: &Point2<f64>) {
        let d = p.coords - self.origin;
        self.n = self.n.saturating_sub(1);
        self.sx -= d.x;
        self.sy -= d.y;
        self.sxx -= d.x * d.x;
        self.sxy -= d.x * d.y;
        self.syy -= d.y * d.y;
    }

    /// Merges another accumulator into this one.
    pub fn merge(&mut self, other: &LineAccumulator) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        // Shift `other`'s sums to this origin.
        let s = other.origin - self.origin;
        let m = other.n as f64;
        self.sxx += other.sxx + 2.0 * s.x * other.sx + m * s.x * s.x;
        self.syy += other.syy + 2.0 * s.y * other.sy + m * s.y * s.y;
        self.sxy += other.sxy + s.x * other.sy + s.y * other.sx + m * s.x * s.y;
        self.sx += other.sx + m * s.x;
        self.sy += other.sy + m * s.y;
        self.n += other.n;
    }

    /// The TLS fit of the points added so far.
    pub fn fit(&self) -> Option<LineFit> {
        if self.n < 2 {
            return None;
        }
        let n = self.n as f64;
        let mx = self.sx / n;
        let my = self.sy / n;
        let cxx = self.sxx / n - mx * mx;
        let cxy = self.sxy / n - mx * my;
        let cyy = self.syy / n - my * my;
        let mean = Point2::new(mx + self.origin.x, my + self.origin.y);
        LineFit::from_moments(mean, cxx, cxy, cyy, self.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points_on(a: f64, b: f64, n: usize) -> Vec<Point2<f64>> {
        (0..n)
            .map(|i| {
                let x = i as f64 * 0.01 + 1.0;
                Point2::new(x, a * x + b)
            })
            .collect()
    }

    #[test]
    fn exact_points_give_zero_residual() {
        let pts = points_on(0.5, -1.0, 50);
        let fit = LineFit::fit(&pts).unwrap();
        assert!(fit.rms_m < 1e-12);
        for p in &pts {
            assert!(fit.line.signed_distance_m(p).abs() < 1e-12);
        }
    }

    #[test]
    fn accumulator_matches_two_pass_fit() {
        let pts: Vec<_> = (0..40)
            .map(|i| Point2::new(3.0 + 0.02 * i as f64, -2.0 + 0.01 * ((i * 7) % 5) as f64))
            .collect();
        let mut acc = LineAccumulator::new();
        pts.iter().for_each(|p| acc.add(p));
        let a = acc.fit().unwrap();
        let b = LineFit::fit(&pts).unwrap();
        assert!((a.rms_m - b.rms_m).abs() < 1e-9);
        assert!(a.line.direction.dot(&b.line.direction).abs() > 1.0 - 1e-12);
        let mut first = LineAccumulator::new();
        let mut second = LineAccumulator::new();
        pts[..15].iter().for_each(|p| first.add(p));
        pts[15..].iter().for_each(|p| second.add(p));
        first.merge(&second);
        assert!((first.fit().unwrap().rms_m - b.rms_m).abs() < 1e-9);
        acc.remove(&pts[39]);
        let c = LineFit::fit(&pts[..39]).unwrap();
        assert!((acc.fit().unwrap().rms_m - c.rms_m).abs() < 1e-9);
    }

    #[test]
    fn perpendicular_lines_intersect_at_the_corner() {
        let a = Line2 {
            point: Point2::new(0.0, 1.0),
            direction: Unit::new_normalize(Vector2::new(1.0, 0.0)),
        };
        let b = Line2 {
            point: Point2::new(2.0, 5.0),
            direction: Unit::new_normalize(Vector2::new(0.0, 1.0)),
        };
        let p = a.intersect(&b).unwrap();
        assert!((p - Point2::new(2.0, 1.0)).norm() < 1e-12);
    }
}
