//! Test helper: ray-cast 2D wall segments from the origin into `ScanPoint`s,
//! with seeded Gaussian range noise along the beams.

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::scan::ScanPoint;

/// A wall from `a` to `b`.
#[derive(Debug, Clone, Copy)]
pub struct Wall {
    pub a: Point2<f64>,
    pub b: Point2<f64>,
}

impl Wall {
    /// Unit direction from `a` to `b`.
    pub fn direction(&self) -> Vector2<f64> {
        (self.b - self.a).normalize()
    }

    /// Perpendicular distance of `p` from the wall's infinite line.
    pub fn line_distance(&self, p: &Point2<f64>) -> f64 {
        let d = self.direction();
        let v = p - self.a;
        (d.x * v.y - d.y * v.x).abs()
    }

    /// Range along the ray at `bearing`, if it hits.
    fn cast(&self, bearing: f64) -> Option<f64> {
        let u = Vector2::new(bearing.cos(), bearing.sin());
        let d = self.b - self.a;
        let a = self.a.coords;
        let cross = |p: Vector2<f64>, q: Vector2<f64>| p.x * q.y - p.y * q.x;
        let den = cross(u, d);
        if den.abs() < 1e-12 {
            return None;
        }
        let r = cross(a, d) / den;
        let t = cross(a, u) / den;
        (r > 0.0 && (0.0..=1.0).contains(&t)).then_some(r)
    }
}

/// Walls and the scanner's field of view.
#[derive(Debug, Clone)]
pub struct Scene {
    pub walls: Vec<Wall>,
    pub bearing_min_rad: f64,
    pub bearing_max_rad: f64,
}

impl Scene {
    /// Walls given by end points, field of view ±120°.
    pub fn new(walls: Vec<(Point2<f64>, Point2<f64>)>) -> Scene {
        Scene {
            walls: walls.into_iter().map(|(a, b)| Wall { a, b }).collect(),
            bearing_min_rad: -120f64.to_radians(),
            bearing_max_rad: 120f64.to_radians(),
        }
    }

    /// One wall.
    pub fn single_wall(a: Point2<f64>, b: Point2<f64>) -> Scene {
        Scene::new(vec![(a, b)])
    }
}

/// A right-angle concave corner (two faces of length `0.45 * range_m`) with
/// its vertex `range_m` away at bearing `bearing_rad`, turned by 10° about
/// the vertex, and a background wall 1.5 m behind it; field of view ±40°
/// around `bearing_rad`. Walls: 0 = face A, 1 = face B, 2 = background.
pub fn corner_scene(range_m: f64, bearing_rad: f64) -> Scene {
    let toward = Vector2::new(bearing_rad.cos(), bearing_rad.sin());
    let vertex = Point2::from(toward * range_m);
    let turn = |v: Vector2<f64>, deg: f64| {
        let (s, c) = deg.to_radians().sin_cos();
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    };
    let len = 0.45 * range_m;
    let face_a = vertex + turn(-toward, 45.0 + 10.0) * len;
    let face_b = vertex + turn(-toward, -45.0 + 10.0) * len;
    let bg_centre = Point2::from(toward * (range_m + 1.5));
    let side = turn(toward, 90.0) * 6.0;
    Scene {
        walls: vec![
            Wall {
                a: vertex,
                b: face_a,
            },
            Wall {
                a: vertex,
                b: face_b,
            },
            Wall {
                a: bg_centre - side,
                b: bg_centre + side,
            },
        ],
        bearing_min_rad: bearing_rad - 40f64.to_radians(),
        bearing_max_rad: bearing_rad + 40f64.to_radians(),
    }
}

/// Scans `scene` with beams `spacing_deg` apart from its minimum bearing,
/// range noise `sigma_m` (seeded). Returns the valid points (beams that hit
/// nothing are left out) and the index of the wall each point lies on.
pub fn scan(
    scene: &Scene,
    spacing_deg: f64,
    sigma_m: f64,
    seed: u64,
) -> (Vec<ScanPoint>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma_m.max(0.0)).unwrap();
    let inc = spacing_deg.to_radians();
    let n_beams = ((scene.bearing_max_rad - scene.bearing_min_rad) / inc).floor() as usize + 1;
    let mut pts = Vec::with_capacity(n_beams);
    let mut labels = Vec::with_capacity(n_beams);
    for beam in 0..n_beams {
        let bearing_rad = scene.bearing_min_rad + beam as f64 * inc;
        let hit = scene
            .walls
            .iter()
            .enumerate()
            .filter_map(|(k, w)| w.cast(bearing_rad).map(|r| (k, r)))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        let Some((wall, r)) = hit else { continue };
        let range_m = if sigma_m > 0.0 {
            r + noise.sample(&mut rng)
        } else {
            r
        };
        pts.push(ScanPoint {
            beam,
            bearing_rad,
            range_m,
            xy: Point2::new(range_m * bearing_rad.cos(), range_m * bearing_rad.sin()),
            samples: 1,
        });
        labels.push(wall);
    }
    (pts, labels)
}

/// Runs of equal labels: `(label, first, last)`.
pub fn label_runs(labels: &[usize]) -> Vec<(usize, usize, usize)> {
    let mut runs: Vec<(usize, usize, usize)> = Vec::new();
    for (i, &l) in labels.iter().enumerate() {
        match runs.last_mut() {
            Some(run) if run.0 == l && run.2 + 1 == i => run.2 = i,
            _ => runs.push((l, i, i)),
        }
    }
    runs
}
