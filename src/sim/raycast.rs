//! Ray casting against bounded rectangles: nearest hit wins.

use nalgebra::{Isometry3, Point3, Vector3};

use super::scene::{Rect, Scene, Surface};
use super::sensor::SensorModel;

/// Rays nearly parallel to a rectangle (|cos| below this) miss it.
const PARALLEL_EPS: f64 = 1e-12;
/// Hits nearer than this (m) are ignored (the ray's own origin).
const MIN_T_M: f64 = 1e-9;

/// The nearest hit of one ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the unit ray (m).
    pub range_m: f64,
    /// What was hit; a target face seen from behind counts as clutter.
    pub surface: Surface,
}

/// Distance along the unit ray `origin + t dir` to `rect`, if it hits.
pub fn intersect(rect: &Rect, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
    let denom = rect.normal.dot(dir);
    if denom.abs() < PARALLEL_EPS {
        return None;
    }
    let t = rect.normal.dot(&(rect.centre - origin)) / denom;
    if t.is_nan() || t <= MIN_T_M {
        return None;
    }
    let offset = origin + t * dir - rect.centre;
    (offset.dot(&rect.u).abs() <= rect.half_u && offset.dot(&rect.v).abs() <= rect.half_v)
        .then_some(t)
}

/// The nearest hit of a unit ray in the scene: its distance (m) and the
/// index of the rectangle hit in `scene.rects` (the first of equally near ones).
pub fn cast_rect(scene: &Scene, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for (k, rect) in scene.rects.iter().enumerate() {
        if let Some(t) = intersect(rect, origin, dir) {
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, k));
            }
        }
    }
    best
}

/// What a ray along `dir` sees of `rect`: its target face from the front,
/// clutter otherwise (a target face seen from behind counts as clutter).
pub fn surface_seen(rect: &Rect, dir: &Vector3<f64>) -> Surface {
    match rect.surface {
        Surface::Target(face) if rect.normal.dot(dir) < 0.0 => Surface::Target(face),
        _ => Surface::Clutter,
    }
}

/// The nearest hit of a unit ray in the scene.
pub fn cast(scene: &Scene, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<Hit> {
    cast_rect(scene, origin, dir).map(|(t, k)| Hit {
        range_m: t,
        surface: surface_seen(&scene.rects[k], dir),
    })
}

/// Casts every beam of a sensor at `world_from_sensor` once. Returns the exact
/// ranges (NaN for no hit or a hit outside the range limits) and, per beam,
/// the surface hit within the limits (`None` otherwise).
pub fn cast_scan(
    scene: &Scene,
    model: &SensorModel,
    world_from_sensor: &Isometry3<f64>,
) -> (Vec<f64>, Vec<Option<Surface>>) {
    let origin = world_from_sensor * Point3::origin();
    let mut ranges = Vec::with_capacity(model.n_beams);
    let mut surfaces = Vec::with_capacity(model.n_beams);
    for i in 0..model.n_beams {
        let phi = model.bearing_rad(i);
        let dir = world_from_sensor * Vector3::new(phi.cos(), phi.sin(), 0.0);
        match cast(scene, &origin, &dir) {
            Some(hit) if model.in_limits(hit.range_m) => {
                ranges.push(hit.range_m);
                surfaces.push(Some(hit.surface));
            }
            _ => {
                ranges.push(f64::NAN);
                surfaces.push(None);
            }
        }
    }
    (ranges, surfaces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::scene::Face;

    #[test]
    fn nearest_rectangle_wins_and_bounds_hold() {
        let near = Rect::from_corner(
            Point3::new(1.0, -0.5, -0.5),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Surface::Clutter,
        );
        let far = Rect::from_corner(
            Point3::new(2.0, -0.5, -0.5),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Surface::Target(Face::A),
        );
        let scene = Scene {
            rects: vec![far, near],
            boxes: vec![],
        };
        let o = Point3::origin();
        let hit = cast(&scene, &o, &Vector3::x()).unwrap();
        assert_eq!(hit.range_m, 1.0);
        assert_eq!(hit.surface, Surface::Clutter);
        // Outside the rectangles' bounds: no hit; behind the origin: no hit.
        assert!(cast(&scene, &o, &Vector3::new(1.0, 1.0, 0.0).normalize()).is_none());
        assert!(cast(&scene, &o, &(-Vector3::x())).is_none());
    }
}
