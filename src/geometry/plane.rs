//! Planes `n · x = d` with unit normal.

use nalgebra::{Matrix3, Point3, Unit, Vector3};

/// A plane: all `x` with `normal · x = offset_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub normal: Unit<Vector3<f64>>,
    pub offset_m: f64,
}

impl Plane {
    pub fn through(normal: Unit<Vector3<f64>>, point: &Point3<f64>) -> Self {
        Plane {
            normal,
            offset_m: normal.dot(&point.coords),
        }
    }

    /// Signed distance (m), positive on the side the normal points to.
    pub fn signed_distance_m(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) - self.offset_m
    }
}

/// The point common to three planes, `None` when they do not meet in one point.
pub fn intersect_three_planes(planes: &[Plane; 3]) -> Option<Point3<f64>> {
    let a = Matrix3::from_rows(&[
        planes[0].normal.transpose(),
        planes[1].normal.transpose(),
        planes[2].normal.transpose(),
    ]);
    if a.determinant().abs() < 1e-9 {
        return None;
    }
    let b = Vector3::new(planes[0].offset_m, planes[1].offset_m, planes[2].offset_m);
    a.lu().solve(&b).map(Point3::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_axis_planes_meet_at_their_offsets() {
        let p = Point3::new(1.0, -2.0, 0.5);
        let planes = [
            Plane::through(Vector3::x_axis(), &p),
            Plane::through(Vector3::y_axis(), &p),
            Plane::through(Vector3::z_axis(), &p),
        ];
        let o = intersect_three_planes(&planes).unwrap();
        assert!((o - p).norm() < 1e-12);
        assert!(planes[0].signed_distance_m(&Point3::new(2.0, 0.0, 0.0)) > 0.0);
    }
}
