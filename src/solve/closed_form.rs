//! The target frame seen by the acquisition lidar, in closed form.
//!
//! Each face normal is perpendicular to its scan line, and the three normals
//! are mutually perpendicular. With `n_A(a) = cos a·u + sin a·v` (`u, v ⊥ l_A`),
//! `n_B ∥ l_B × n_A` and `n_C = n_A × n_B`, the last condition `n_C · l_C = 0`
//! becomes `(n_A·l_B)(n_A·l_C) = l_B·l_C`, i.e. `α cos 2a + β sin 2a = κ`:
//! two roots. (The paper's pencil `n = (y + m z, −x, −m x)` degenerates when a
//! line runs along y, as the floor line does in this rig; this form does not.)

use nalgebra::{Point3, Unit, Vector3};

use crate::geometry::{intersect_three_planes, Plane};
use crate::{Error, Result};

/// A 3D line: a point and a unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line3 {
    pub point: Point3<f64>,
    pub direction: Unit<Vector3<f64>>,
}

/// One solution of the closed form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The pencil parameter `a` (rad).
    pub a_rad: f64,
    /// `[n'_A, n'_B, n'_C]`, each oriented toward the acquisition lidar.
    pub normals: [Unit<Vector3<f64>>; 3],
    /// Where the three faces meet.
    pub vertex: Point3<f64>,
}

/// Tolerance on `|κ| / hypot(α, β)` above 1 that still counts as a double root.
const TANGENT_TOLERANCE: f64 = 1e-6;

/// Both roots for the lines `[L_A, L_B, L_C]` (all in one frame), normals
/// oriented toward `sensor_origin`.
pub fn closed_form_roots(lines: &[Line3; 3], sensor_origin: &Point3<f64>) -> Result<Vec<Root>> {
    let [l_a, l_b, l_c] = [lines[0].direction, lines[1].direction, lines[2].direction];
    for (i, j, name) in [
        (0, 1, "L_A and L_B"),
        (0, 2, "L_A and L_C"),
        (1, 2, "L_B and L_C"),
    ] {
        let s = lines[i].direction.cross(&lines[j].direction).norm();
        if s < 10f64.to_radians().sin() {
            return Err(Error::Rejected(format!(
                "{name} are near-parallel ({:.1}° apart): the faces are not determined",
                s.asin().to_degrees()
            )));
        }
    }
    let u = Unit::new_normalize(l_a.cross(&least_aligned_axis(&l_a)));
    let v = Unit::new_normalize(l_a.cross(&u));
    let (b1, b2) = (u.dot(&l_b), v.dot(&l_b));
    let (c1, c2) = (u.dot(&l_c), v.dot(&l_c));
    let alpha = 0.5 * (b1 * c1 - b2 * c2);
    let beta = 0.5 * (b1 * c2 + b2 * c1);
    let kappa = l_b.dot(&l_c) - 0.5 * (b1 * c1 + b2 * c2);
    let amplitude = alpha.hypot(beta);
    if !(amplitude > 1e-12) {
        return Err(Error::Rejected(
            "closed form is degenerate (every a solves it): the lines do not pin the faces".into(),
        ));
    }
    let ratio = kappa / amplitude;
    if ratio.abs() > 1.0 + TANGENT_TOLERANCE || !ratio.is_finite() {
        return Err(Error::Rejected(format!(
            "no real root (|κ|/√(α²+β²) = {:.4} > 1): L_A, L_B, L_C cannot lie on three perpendicular faces; check the assignment",
            ratio.abs()
        )));
    }
    let phi = beta.atan2(alpha);
    let delta = ratio.clamp(-1.0, 1.0).acos();
    let mut roots = Vec::with_capacity(2);
    for two_a in [phi + delta, phi - delta] {
        let a = 0.5 * two_a;
        let n_a = u.into_inner() * a.cos() + v.into_inner() * a.sin();
        let b = l_b.cross(&n_a);
        if b.norm() < 1e-9 {
            continue;
        }
        let n_b = b.normalize();
        let n_c = n_a.cross(&n_b).normalize();
        let mut normals = [
            Unit::new_normalize(n_a),
            Unit::new_unchecked(n_b),
            Unit::new_unchecked(n_c),
        ];
        for (n, line) in normals.iter_mut().zip(lines.iter()) {
            if n.dot(&(sensor_origin - line.point)) < 0.0 {
                *n = -*n;
            }
        }
        let planes = [
            Plane::through(normals[0], &lines[0].point),
            Plane::through(normals[1], &lines[1].point),
            Plane::through(normals[2], &lines[2].point),
        ];
        if let Some(vertex) = intersect_three_planes(&planes) {
            roots.push(Root {
                a_rad: a,
                normals,
                vertex,
            });
        }
    }
    if roots.is_empty() {
        return Err(Error::Rejected(
            "closed form gave no usable root (the faces do not meet in a vertex)".into(),
        ));
    }
    Ok(roots)
}

/// The coordinate axis least aligned with `v` (for a stable perpendicular).
fn least_aligned_axis(v: &Vector3<f64>) -> Vector3<f64> {
    let a = v.abs();
    if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    /// Lines of a scan plane through an axis-aligned corner at `vertex`
    /// (faces x = vx, y = vy, z = vz), rotated by `r`.
    fn corner_lines(r: &Rotation3<f64>) -> ([Line3; 3], Point3<f64>, Point3<f64>) {
        let vertex = Point3::new(2.0, 1.0, -1.0);
        // Faces: A: y = 1 (normal -y toward sensor), B: x = 2 (normal -x), C: z = -1 (normal +z).
        // A scan plane through sensor (0,0,0) cutting all three: plane with normal m.
        let m = Vector3::new(0.3, -0.4, 1.0).normalize();
        let line_in = |n: Vector3<f64>, p: Point3<f64>| {
            let d = m.cross(&n).normalize();
            // A point on both planes: solve minimal-norm.
            let a = nalgebra::Matrix2x3::from_rows(&[m.transpose(), n.transpose()]);
            let rhs = nalgebra::Vector2::new(0.0, n.dot(&p.coords));
            let x = a.pseudo_inverse(1e-12).unwrap() * rhs;
            Line3 {
                point: r * Point3::from(x),
                direction: Unit::new_normalize(r * d),
            }
        };
        let lines = [
            line_in(Vector3::y(), vertex),
            line_in(Vector3::x(), vertex),
            line_in(Vector3::z(), vertex),
        ];
        (lines, r * vertex, Point3::origin())
    }

    #[test]
    fn one_root_is_the_true_corner() {
        for r in [
            Rotation3::identity(),
            Rotation3::from_euler_angles(0.2, -0.5, 1.0),
            Rotation3::from_euler_angles(-0.1, 0.52, -2.0),
        ] {
            let (lines, vertex, origin) = corner_lines(&r);
            let roots = closed_form_roots(&lines, &origin).unwrap();
            assert_eq!(roots.len(), 2);
            let truth = [r * -Vector3::y(), r * -Vector3::x(), r * Vector3::z()];
            let best = roots
                .iter()
                .map(|root| {
                    let err: f64 = root
                        .normals
                        .iter()
                        .zip(truth.iter())
                        .map(|(n, t)| (n.into_inner() - t).norm())
                        .sum();
                    (err, root)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap();
            assert!(best.0 < 1e-9, "normal error {}", best.0);
            assert!((best.1.vertex - vertex).norm() < 1e-9);
            for (n, line) in best.1.normals.iter().zip(lines.iter()) {
                assert!(n.dot(&line.direction).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn parallel_lines_are_refused() {
        let (mut lines, _, origin) = corner_lines(&Rotation3::identity());
        lines[1].direction = lines[0].direction;
        let err = closed_form_roots(&lines, &origin).unwrap_err().to_string();
        assert!(err.contains("near-parallel"), "{err}");
    }
}
