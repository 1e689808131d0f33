//! Rotations: the nearest rotation to a matrix (SVD) and angle helpers.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// The rotation closest (Frobenius) to `m`, with determinant +1.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Rotation3<f64> {
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Rotation3::identity();
    };
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    Rotation3::from_matrix_unchecked(u * d * v_t)
}

/// Angle of a rotation (rad, in [0, π]).
pub fn rotation_angle_rad(r: &Rotation3<f64>) -> f64 {
    r.angle()
}

/// Unsigned angle between two vectors (rad, in [0, π]).
pub fn angle_between_rad(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let cross = a.cross(b).norm();
    cross.atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rotation_of_a_rotation_is_itself() {
        let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let back = nearest_rotation(r.matrix());
        assert!((back.matrix() - r.matrix()).norm() < 1e-12);
    }

    #[test]
    fn nearest_rotation_fixes_reflections() {
        let m = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let r = nearest_rotation(&m);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
    }
}
