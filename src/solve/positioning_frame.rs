//! The target frame seen by the level positioning lidar: two lines `H_A`,
//! `H_B` on the vertical faces give their normals and the vertical edge.

use nalgebra::{Point2, Point3, Unit, Vector3};

use crate::geometry::LineFit;
use crate::{Error, Result};

/// Face normals and the vertical edge from the positioning lidar (its frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositioningTarget {
    /// Normal of face A (horizontal, toward the lidar).
    pub n_a: Unit<Vector3<f64>>,
    /// Normal of face B (horizontal, toward the lidar).
    pub n_b: Unit<Vector3<f64>>,
    /// Normal of face C: up (the lidar is level and the floor face horizontal).
    pub n_c: Unit<Vector3<f64>>,
    /// Where `H_A` and `H_B` meet: a point of the vertical edge A∩B (z = 0).
    pub edge_xy_m: Point2<f64>,
    /// Angle between the two faces (rad), ideally π/2.
    pub face_angle_rad: f64,
}

impl PositioningTarget {
    /// A point of the vertical edge at height `z_m`.
    pub fn edge_point(&self, z_m: f64) -> Point3<f64> {
        Point3::new(self.edge_xy_m.x, self.edge_xy_m.y, z_m)
    }

    /// Normals as `[n_A, n_B, n_C]`.
    pub fn normals(&self) -> [Unit<Vector3<f64>>; 3] {
        [self.n_a, self.n_b, self.n_c]
    }
}

/// Builds the target frame from the fitted `H_A` and `H_B` lines.
/// Each face's normal is its own line's normal (the faces are vertical),
/// oriented toward the lidar at the origin.
pub fn positioning_target(
    h_a: &LineFit,
    h_b: &LineFit,
    max_face_angle_error_rad: f64,
) -> Result<PositioningTarget> {
    let oriented = |fit: &LineFit| {
        let n = fit.line.normal();
        // Toward the origin: n · (0 - point) > 0.
        let n = if n.dot(&fit.line.point.coords) > 0.0 {
            -n
        } else {
            n
        };
        Unit::new_normalize(Vector3::new(n.x, n.y, 0.0))
    };
    let n_a = oriented(h_a);
    let n_b = oriented(h_b);
    let face_angle_rad = std::f64::consts::PI - n_a.dot(&n_b).clamp(-1.0, 1.0).acos();
    let error = (face_angle_rad - std::f64::consts::FRAC_PI_2).abs();
    if error > max_face_angle_error_rad {
        return Err(Error::Rejected(format!(
            "H_A and H_B meet at {:.1}° (faces must be near-perpendicular; limit ±{:.1}° from 90°)",
            face_angle_rad.to_degrees(),
            max_face_angle_error_rad.to_degrees()
        )));
    }
    let edge_xy_m = h_a
        .line
        .intersect(&h_b.line)
        .ok_or_else(|| Error::Rejected("H_A and H_B are parallel: no corner edge".into()))?;
    Ok(PositioningTarget {
        n_a,
        n_b,
        n_c: Vector3::z_axis(),
        edge_xy_m,
        face_angle_rad,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fit_through(a: Point2<f64>, b: Point2<f64>) -> LineFit {
        let pts: Vec<_> = (0..=20).map(|i| a + (b - a) * (i as f64 / 20.0)).collect();
        LineFit::fit(&pts).unwrap()
    }

    #[test]
    fn corner_ahead_gives_edge_and_normals_toward_the_lidar() {
        // Vertex at (3, 0); A goes to the left-front, B to the right-front.
        let h_a = fit_through(Point2::new(3.0, 0.0), Point2::new(2.3, 0.7));
        let h_b = fit_through(Point2::new(3.0, 0.0), Point2::new(2.3, -0.7));
        let t = positioning_target(&h_a, &h_b, 0.1).unwrap();
        assert!((t.edge_xy_m - Point2::new(3.0, 0.0)).norm() < 1e-9);
        assert!(t.n_a.x < 0.0 && t.n_a.y < 0.0, "{:?}", t.n_a);
        assert!(t.n_b.x < 0.0 && t.n_b.y > 0.0, "{:?}", t.n_b);
        assert!((t.face_angle_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn oblique_faces_are_refused() {
        let h_a = fit_through(Point2::new(3.0, 0.0), Point2::new(2.0, 0.3));
        let h_b = fit_through(Point2::new(3.0, 0.0), Point2::new(2.3, -0.7));
        let err = positioning_target(&h_a, &h_b, 0.1).unwrap_err().to_string();
        assert!(err.contains("perpendicular"), "{err}");
    }
}
