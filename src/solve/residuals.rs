//! What the coplanarity index averages, point by point: the signed distance
//! of each acquisition point to its ideal face, the points themselves in the
//! positioning frame, the ideal faces as outlines to draw, and histograms.
//! The faces are those of `f_cop` (`coplanarity::ideal_planes`).

use nalgebra::{Isometry3, Point2, Point3, Unit, Vector3};

use super::coplanarity::ideal_planes;
use super::positioning_frame::PositioningTarget;
use crate::geometry::Plane;

/// Signed point-to-face distances (m), positive on the lidar's side, per face.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaceResiduals {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
}

impl FaceResiduals {
    /// `[A, B, C]`.
    pub fn faces(&self) -> [&[f64]; 3] {
        [&self.a, &self.b, &self.c]
    }

    /// Mean absolute distance per face and over all points: `f_cop`.
    pub fn mean_abs(&self) -> [f64; 4] {
        let mean = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().map(|d| d.abs()).sum::<f64>() / v.len() as f64
            }
        };
        let all: Vec<f64> = self
            .a
            .iter()
            .chain(&self.b)
            .chain(&self.c)
            .copied()
            .collect();
        [mean(&self.a), mean(&self.b), mean(&self.c), mean(&all)]
    }
}

/// The ideal target faces in the positioning frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealFaces {
    /// `[A, B, C]`, normals toward the lidar (C up).
    pub planes: [Plane; 3],
    /// Where the three faces meet.
    pub corner: Point3<f64>,
}

impl IdealFaces {
    pub fn new(
        positioning_from_acquisition: &Isometry3<f64>,
        target: &PositioningTarget,
        vertex_in_acquisition: &Point3<f64>,
    ) -> IdealFaces {
        let (planes, corner) =
            ideal_planes(positioning_from_acquisition, target, vertex_in_acquisition);
        IdealFaces { planes, corner }
    }

    /// The two edges of face `face` (0 = A, 1 = B, 2 = C) leaving the
    /// corner, as unit directions along which the face extends.
    pub fn edges(&self, face: usize) -> [Unit<Vector3<f64>>; 2] {
        let i = face.min(2);
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let n = |f: usize| self.planes[f].normal.into_inner();
        // The edge shared with face k runs away from the corner on face j's front side.
        let edge = |other: usize, front: usize| {
            let d = n(i).cross(&n(other));
            let d = if d.dot(&n(front)) < 0.0 { -d } else { d };
            Unit::try_new(d, 1e-12).unwrap_or(Vector3::x_axis())
        };
        [edge(k, j), edge(j, k)]
    }

    /// The face as a quadrilateral from the corner, `size_m` along each edge.
    pub fn outline(&self, face: usize, size_m: f64) -> [Point3<f64>; 4] {
        let [e1, e2] = self.edges(face);
        let (e1, e2) = (e1.into_inner() * size_m, e2.into_inner() * size_m);
        let o = self.corner;
        [o, o + e1, o + e1 + e2, o + e2]
    }

    /// How far (m) the points reach from the corner along the face's edges:
    /// a size for `outline` that covers them.
    pub fn extent_m(&self, face: usize, points: &[Point3<f64>]) -> f64 {
        let [e1, e2] = self.edges(face);
        points
            .iter()
            .map(|p| {
                let d = p - self.corner;
                d.dot(&e1).max(d.dot(&e2))
            })
            .fold(0.0, f64::max)
    }
}

/// The acquisition points `[L_A, L_B, L_C]` (acquisition frame) in the
/// positioning frame under `positioning_from_acquisition`.
pub fn points_in_positioning(
    faces: [&[Point2<f64>]; 3],
    positioning_from_acquisition: &Isometry3<f64>,
) -> [Vec<Point3<f64>>; 3] {
    faces.map(|points| {
        points
            .iter()
            .map(|p| positioning_from_acquisition * Point3::new(p.x, p.y, 0.0))
            .collect()
    })
}

/// The signed distance of each acquisition point `[L_A, L_B, L_C]` to its
/// ideal face under `positioning_from_acquisition` (the faces of `f_cop`;
/// the mean of the absolute values is `coplanarity`).
pub fn face_residuals(
    faces: [&[Point2<f64>]; 3],
    positioning_from_acquisition: &Isometry3<f64>,
    target: &PositioningTarget,
    vertex_in_acquisition: &Point3<f64>,
) -> FaceResiduals {
    let ideal = IdealFaces::new(positioning_from_acquisition, target, vertex_in_acquisition);
    let points = points_in_positioning(faces, positioning_from_acquisition);
    let [a, b, c] = [0, 1, 2].map(|i| {
        points[i]
            .iter()
            .map(|q| ideal.planes[i].signed_distance_m(q))
            .collect()
    });
    FaceResiduals { a, b, c }
}

/// Counts of values in equal bins over `[start, start + bins · width)`;
/// values outside (or not finite) are counted apart.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    pub start: f64,
    pub bin_width: f64,
    pub counts: Vec<usize>,
    pub outside: usize,
}

impl Histogram {
    /// The centre of bin `i`.
    pub fn center(&self, i: usize) -> f64 {
        self.start + (i as f64 + 0.5) * self.bin_width
    }
}

/// A histogram of `values` with `bins` bins over `[lo, hi)`.
pub fn histogram(values: &[f64], lo: f64, hi: f64, bins: usize) -> Histogram {
    let bins = bins.max(1);
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0; bins];
    let mut outside = 0;
    for v in values {
        let k = ((v - lo) / width).floor();
        if k.is_finite() && k >= 0.0 && (k as usize) < bins {
            counts[k as usize] += 1;
        } else {
            outside += 1;
        }
    }
    Histogram {
        start: lo,
        bin_width: width,
        counts,
        outside,
    }
}

/// A symmetric range `[-r, r]` (m) that holds the given residual sets: the
/// largest absolute value, rounded up to a whole millimetre (at least 1 mm).
pub fn residual_range_m(sets: &[&[f64]]) -> f64 {
    let max = sets
        .iter()
        .flat_map(|s| s.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    ((max * 1e3).ceil() / 1e3).max(1e-3)
}

#[cfg(test)]
#[path = "residuals_tests.rs"]
mod tests;
