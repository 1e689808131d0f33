//! Shared drawing helpers: the fixed role colours, the segment palette,
//! formatting, decimation (for drawing only) and plot item builders.

use egui::Color32;
use egui_plot::{Line, PlotPoints, Polygon};

use crate::assign::Role;

/// The colour of a target face: A orange, B blue, C green (the same face
/// has the same colour in both lidars' views).
pub fn role_color(role: Role) -> Color32 {
    match role {
        Role::HA | Role::LA => Color32::from_rgb(240, 128, 30),
        Role::HB | Role::LB => Color32::from_rgb(40, 140, 240),
        Role::LC => Color32::from_rgb(40, 180, 80),
    }
}

/// Face colour by index 0 = A, 1 = B, 2 = C.
pub fn face_color(face: usize) -> Color32 {
    role_color([Role::LA, Role::LB, Role::LC][face.min(2)])
}

/// Muted colours for segments without a role (distinct from the role colours).
pub fn segment_color(id: usize, dark: bool) -> Color32 {
    const PALETTE: [(u8, u8, u8); 6] = [
        (150, 110, 190),
        (190, 150, 90),
        (120, 160, 160),
        (190, 120, 140),
        (140, 140, 100),
        (110, 130, 190),
    ];
    let (r, g, b) = PALETTE[id % PALETTE.len()];
    if dark {
        Color32::from_rgb(r, g, b)
    } else {
        Color32::from_rgb(r / 3 * 2, g / 3 * 2, b / 3 * 2)
    }
}

/// Grey for points in no segment.
pub fn loose_color(dark: bool) -> Color32 {
    if dark {
        Color32::from_gray(110)
    } else {
        Color32::from_gray(150)
    }
}

/// Every `k`-th item so that at most `max` are drawn (drawing only; the
/// solver always sees every point).
pub fn decimate<T: Copy>(items: &[T], max: usize) -> Vec<T> {
    let step = items.len().div_ceil(max.max(1)).max(1);
    items.iter().step_by(step).copied().collect()
}

/// A polyline item.
pub fn polyline<'a>(
    name: impl Into<String>,
    points: Vec<[f64; 2]>,
    color: Color32,
    width: f32,
) -> Line<'a> {
    Line::new(name, PlotPoints::from(points))
        .color(color)
        .width(width)
}

/// A closed outline, lightly filled.
pub fn outline<'a>(name: impl Into<String>, points: Vec<[f64; 2]>, color: Color32) -> Polygon<'a> {
    Polygon::new(name, PlotPoints::from(points))
        .stroke(egui::Stroke::new(1.5, color))
        .fill_color(color.gamma_multiply(0.12))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_at_most_max_and_the_first() {
        let v: Vec<usize> = (0..1000).collect();
        let d = decimate(&v, 300);
        assert!(d.len() <= 300 && d.len() >= 200, "{}", d.len());
        assert_eq!(d[0], 0);
        assert_eq!(decimate(&v[..10], 300).len(), 10);
        assert!(decimate::<usize>(&[], 5).is_empty());
    }

    #[test]
    fn role_colours_are_distinct_per_view() {
        assert_ne!(role_color(Role::HA), role_color(Role::HB));
        let l = [
            role_color(Role::LA),
            role_color(Role::LB),
            role_color(Role::LC),
        ];
        assert!(l[0] != l[1] && l[1] != l[2] && l[0] != l[2]);
        assert_eq!(
            role_color(Role::HA),
            role_color(Role::LA),
            "same face, same colour"
        );
    }
}
