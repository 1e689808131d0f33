//! The one place where SI values become display text: lengths in mm,
//! angles in degrees, a sigma always in the unit of its value, changes
//! with their unit. Panels format through these functions only.

use crate::geometry::Pose;

/// Names of the six pose axes, `[x, y, z, roll, pitch, yaw]`.
pub const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Whether axis `k` is a length (else an angle).
pub fn is_length(k: usize) -> bool {
    k < 3
}

/// The display unit of axis `k`.
pub fn unit(k: usize) -> &'static str {
    if is_length(k) {
        "mm"
    } else {
        "°"
    }
}

/// A row label with its unit: "x (mm)", "roll (°)".
pub fn axis_label(k: usize) -> String {
    format!("{} ({})", AXES[k.min(5)], unit(k))
}

/// An SI value of axis `k` (m or rad) in display units (mm or degrees).
pub fn to_display(k: usize, si: f64) -> f64 {
    if is_length(k) {
        si * 1e3
    } else {
        si.to_degrees()
    }
}

/// A display value of axis `k` (mm or degrees) in SI units.
pub fn from_display(k: usize, shown: f64) -> f64 {
    if is_length(k) {
        shown * 1e-3
    } else {
        shown.to_radians()
    }
}

/// The six pose values in display units.
pub fn pose_display(pose: &Pose) -> [f64; 6] {
    let v = pose.to_vector();
    std::array::from_fn(|k| to_display(k, v[k]))
}

fn decimals(k: usize) -> usize {
    if is_length(k) {
        1
    } else {
        3
    }
}

/// A value of axis `k` without its unit (the unit is in the row label).
pub fn value(k: usize, si: f64) -> String {
    format!("{:.*}", decimals(k), to_display(k, si))
}

/// A value of axis `k` with its unit.
pub fn value_unit(k: usize, si: f64) -> String {
    format!("{} {}", value(k, si), unit(k)).replace(" °", "°")
}

/// A change of axis `k` with sign and unit.
pub fn change(k: usize, si: f64) -> String {
    format!("{:+.*} {}", decimals(k), to_display(k, si), unit(k)).replace(" °", "°")
}

/// A 1-sigma of axis `k` in the unit of its value; "held" when the data do
/// not determine the axis.
pub fn sigma(k: usize, si: Option<f64>) -> String {
    match si {
        Some(s) if s.is_finite() => {
            format!("±{:.*} {}", decimals(k) + 1, to_display(k, s), unit(k)).replace(" °", "°")
        }
        Some(_) => "not determined".into(),
        None => "held".into(),
    }
}

/// A length in mm.
pub fn mm(m: f64, decimals: usize) -> String {
    if m.is_finite() {
        format!("{:.decimals$} mm", m * 1e3)
    } else {
        "– mm".into()
    }
}

/// An angle in degrees.
pub fn deg(rad: f64, decimals: usize) -> String {
    if rad.is_finite() {
        format!("{:.decimals$}°", rad.to_degrees())
    } else {
        "–°".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_follow_the_axis() {
        assert_eq!(axis_label(0), "x (mm)");
        assert_eq!(axis_label(4), "pitch (°)");
        assert_eq!(value(0, -0.3301), "-330.1");
        assert_eq!(value_unit(4, 30f64.to_radians()), "30.000°");
        assert_eq!(change(1, 0.0012), "+1.2 mm");
        assert_eq!(change(5, -0.5f64.to_radians()), "-0.500°");
        assert_eq!(sigma(2, Some(0.00042)), "±0.42 mm");
        assert_eq!(sigma(3, Some(0.01f64.to_radians())), "±0.0100°");
        assert_eq!(sigma(2, None), "held");
        assert_eq!(mm(0.00123, 2), "1.23 mm");
        assert_eq!(deg(f64::NAN, 1), "–°");
        for k in 0..6 {
            assert!((from_display(k, to_display(k, 0.123)) - 0.123).abs() < 1e-12);
        }
    }
}
