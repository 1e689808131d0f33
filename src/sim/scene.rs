//! The simulated world: bounded rectangles for the target's three faces, the
//! room and the platform body. World = the room (z up along the vertical,
//! floor at `z = -POSITIONING_HEIGHT_M`, origin at the positioning lidar);
//! it is the positioning lidar's frame `P` unless `Realism` tilts `P`
//! (`realism.rs`).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::realism::{rotation_between, Realism};
use crate::refine::TargetShape;

/// Height of the positioning lidar above the floor (m): the floor is at `z = -0.35`.
pub const POSITIONING_HEIGHT_M: f64 = 0.35;
/// Width of the vertical target faces A and B (m, along the floor from the vertex).
pub const WALL_WIDTH_M: f64 = 1.2;
/// Height of the vertical target faces A and B (m, from the floor).
pub const WALL_HEIGHT_M: f64 = 1.0;
/// Side of the square horizontal face C (m).
pub const BOARD_SIDE_M: f64 = 1.2;
/// Thickness of the board that forms face C (m); its top is face C.
pub const BOARD_THICKNESS_M: f64 = 0.02;
/// Room extent in the world frame (m): x from `ROOM_X_M.0` to `.1`, y likewise.
pub const ROOM_X_M: (f64, f64) = (-2.5, 5.5);
/// Room extent in y (m); 6 m wide, the rig 0.8 m right of the centre line.
pub const ROOM_Y_M: (f64, f64) = (-2.2, 3.8);
/// Ceiling height above the floor (m).
pub const CEILING_HEIGHT_M: f64 = 2.8;

/// Height of face C (the board's top) in the world frame (m).
pub fn board_top_z_m() -> f64 {
    -POSITIONING_HEIGHT_M + BOARD_THICKNESS_M
}

/// A face of the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    /// Vertical face at the larger bearing (left, +y) seen from the rig.
    A,
    /// Vertical face at the smaller bearing (right).
    B,
    /// Horizontal face (the board's top).
    C,
}

/// What a rectangle belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// A target face, seen from its front (the side `normal` points to).
    Target(Face),
    /// Anything else: room, floor, platform, board edges.
    Clutter,
}

/// A bounded rectangle: `centre + a u + b v` with `|a| <= half_u`, `|b| <= half_v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub centre: Point3<f64>,
    /// Unit normal (`u × v`); for target faces it points to the front.
    pub normal: Vector3<f64>,
    pub u: Vector3<f64>,
    pub v: Vector3<f64>,
    pub half_u: f64,
    pub half_v: f64,
    pub surface: Surface,
}

impl Rect {
    /// The rectangle spanned from `corner` by the edges `eu` and `ev`.
    pub fn from_corner(
        corner: Point3<f64>,
        eu: Vector3<f64>,
        ev: Vector3<f64>,
        surface: Surface,
    ) -> Self {
        let half_u = 0.5 * eu.norm();
        let half_v = 0.5 * ev.norm();
        let u = eu / (2.0 * half_u);
        let v = ev / (2.0 * half_v);
        Rect {
            centre: corner + 0.5 * eu + 0.5 * ev,
            normal: u.cross(&v).normalize(),
            u,
            v,
            half_u,
            half_v,
            surface,
        }
    }

    /// The rectangle moved by `iso`.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Self {
        Rect {
            centre: iso * self.centre,
            normal: iso * self.normal,
            u: iso * self.u,
            v: iso * self.v,
            ..*self
        }
    }
}

/// An axis-aligned box, kept for the "lidar inside a box" check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Point3<f64>,
    pub max: Point3<f64>,
}

impl Aabb {
    /// Whether `p` lies inside or on the box.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }

    /// The six faces as clutter rectangles.
    pub fn faces(&self) -> [Rect; 6] {
        let (lo, hi) = (self.min, self.max);
        let d = hi - lo;
        let (ex, ey, ez) = (
            Vector3::new(d.x, 0.0, 0.0),
            Vector3::new(0.0, d.y, 0.0),
            Vector3::new(0.0, 0.0, d.z),
        );
        let c = Surface::Clutter;
        [
            Rect::from_corner(lo, ey, ez, c),
            Rect::from_corner(lo + ex, ey, ez, c),
            Rect::from_corner(lo, ex, ez, c),
            Rect::from_corner(lo + ey, ex, ez, c),
            Rect::from_corner(lo, ex, ey, c),
            Rect::from_corner(lo + ez, ex, ey, c),
        ]
    }
}

/// The platform under and behind `P`: the body (front face 0.38 m behind `P`,
/// 0.84 m wide, 0.05–0.65 m above the floor; `P`'s rear beams hit it) and the
/// mast with its equipment rack behind the acquisition lidar (x −0.76..−0.56,
/// y ±0.55, up to 1.85 m above the floor; `A`'s rear side beams hit it).
pub fn platform_boxes() -> Vec<Aabb> {
    let floor = -POSITIONING_HEIGHT_M;
    vec![
        Aabb {
            min: Point3::new(-1.10, -0.42, floor + 0.05),
            max: Point3::new(-0.38, 0.42, floor + 0.65),
        },
        Aabb {
            min: Point3::new(-0.76, -0.55, floor + 0.65),
            max: Point3::new(-0.56, 0.55, floor + 1.85),
        },
    ]
}

/// The room: floor, ceiling and four walls, all clutter.
pub fn room_rects() -> Vec<Rect> {
    let room = Aabb {
        min: Point3::new(ROOM_X_M.0, ROOM_Y_M.0, -POSITIONING_HEIGHT_M),
        max: Point3::new(
            ROOM_X_M.1,
            ROOM_Y_M.1,
            -POSITIONING_HEIGHT_M + CEILING_HEIGHT_M,
        ),
    };
    room.faces().to_vec()
}

/// The pose of the target frame in the world (the room; `P`'s frame unless
/// `Realism` tilts `P`): origin at the vertex O on face
/// C (board top), x along face A's bottom edge, y along face B's, z up.
/// `distance_m` and `bearing_rad` place the vertex as seen from `P`;
/// `yaw_offset_rad` turns the corner counter-clockwise from facing `P`.
pub fn world_from_target(distance_m: f64, bearing_rad: f64, yaw_offset_rad: f64) -> Isometry3<f64> {
    let vertex = Vector3::new(
        distance_m * bearing_rad.cos(),
        distance_m * bearing_rad.sin(),
        board_top_z_m(),
    );
    // The bisector of x and y points back at P when the yaw offset is zero.
    let yaw = bearing_rad + 0.75 * std::f64::consts::PI + yaw_offset_rad;
    Isometry3::from_parts(
        Translation3::from(vertex),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

/// The target in its own frame: faces A (`y = 0`, normal +y), B (`x = 0`,
/// normal +x), C (`z = 0`, normal +z), and the board's two outer edges as clutter.
pub fn target_rects_in_target() -> Vec<Rect> {
    let t = BOARD_THICKNESS_M;
    let origin = Point3::origin();
    let x = Vector3::x();
    let y = Vector3::y();
    let z = Vector3::z();
    let bottom = Point3::new(0.0, 0.0, -t);
    vec![
        // Face A: x from 0 to W, z from the floor up; normal z × x = +y.
        Rect::from_corner(
            bottom,
            WALL_HEIGHT_M * z,
            WALL_WIDTH_M * x,
            Surface::Target(Face::A),
        ),
        // Face B: normal x... y × z = +x.
        Rect::from_corner(
            bottom,
            WALL_WIDTH_M * y,
            WALL_HEIGHT_M * z,
            Surface::Target(Face::B),
        ),
        // Face C: normal x × y = +z.
        Rect::from_corner(
            origin,
            BOARD_SIDE_M * x,
            BOARD_SIDE_M * y,
            Surface::Target(Face::C),
        ),
        Rect::from_corner(
            Point3::new(BOARD_SIDE_M, 0.0, -t),
            BOARD_SIDE_M * y,
            t * z,
            Surface::Clutter,
        ),
        Rect::from_corner(
            Point3::new(0.0, BOARD_SIDE_M, -t),
            t * z,
            BOARD_SIDE_M * x,
            Surface::Clutter,
        ),
    ]
}

/// How far (m) faces A and B reach past their common vertical edge when the
/// edge is closed (`target_rects_closed`): hidden behind the other face,
/// they only plug the zero-width crack that rays exactly along the edge
/// (a beam's footprint always has some) would otherwise pass through.
pub const EDGE_OVERLAP_M: f64 = 0.002;

/// The target in its own frame with its faces off square by
/// `face_angle_error_rad = [ab, ac, bc]` (rad, the convention of
/// `refine::TargetShape`): faces A and C turned about the vertex (the
/// target origin) by the minimal rotation that takes their normals `+y`,
/// `+z` to `TargetShape::normals()`; face B and the board edges unchanged.
/// Exactly `target_rects_in_target()` when all three are zero.
pub fn target_rects_with_shape(face_angle_error_rad: &[f64; 3]) -> Vec<Rect> {
    target_rects_closed(face_angle_error_rad, false)
}

/// `target_rects_with_shape`, with faces A and B reaching `EDGE_OVERLAP_M`
/// past the A|B edge (behind each other) when `close_edge`.
pub fn target_rects_closed(face_angle_error_rad: &[f64; 3], close_edge: bool) -> Vec<Rect> {
    let mut rects = target_rects_in_target();
    if close_edge {
        for rect in &mut rects {
            let back = match rect.surface {
                Surface::Target(Face::A) => -Vector3::x(),
                Surface::Target(Face::B) => -Vector3::y(),
                _ => continue,
            };
            // Grow the rectangle by the overlap on its vertex side only.
            let (axis, half) = if rect.u.dot(&back).abs() > 0.5 {
                (rect.u, &mut rect.half_u)
            } else {
                (rect.v, &mut rect.half_v)
            };
            *half += 0.5 * EDGE_OVERLAP_M;
            rect.centre += 0.5 * EDGE_OVERLAP_M * back.dot(&axis).signum() * axis;
        }
    }
    if face_angle_error_rad.iter().all(|e| *e == 0.0) {
        return rects;
    }
    let [n_a, _, n_c] = TargetShape::from_array(*face_angle_error_rad).normals();
    for rect in &mut rects {
        let turn = match rect.surface {
            Surface::Target(Face::A) => rotation_between(&Vector3::y(), &n_a),
            Surface::Target(Face::C) => rotation_between(&Vector3::z(), &n_c),
            _ => continue,
        };
        *rect = rect.transformed(&Isometry3::from_parts(Translation3::identity(), turn));
    }
    rects
}

/// Everything a ray can hit.
#[derive(Debug, Clone)]
pub struct Scene {
    pub rects: Vec<Rect>,
    /// Solid boxes a lidar must not sit inside.
    pub boxes: Vec<Aabb>,
}

impl Scene {
    /// The target at `world_from_target`, with the room and platform when `clutter`.
    pub fn new(world_from_target: &Isometry3<f64>, clutter: bool) -> Self {
        Scene::with_shape(world_from_target, clutter, &[0.0; 3])
    }

    /// `Scene::new` with the target's faces off square by
    /// `face_angle_error_rad` (`target_rects_with_shape`).
    pub fn with_shape(
        world_from_target: &Isometry3<f64>,
        clutter: bool,
        face_angle_error_rad: &[f64; 3],
    ) -> Self {
        Scene::build(world_from_target, clutter, face_angle_error_rad, false)
    }

    /// The scene of a simulation with `realism`: the target's faces off
    /// square by its face-angle errors, and the A|B edge closed
    /// (`target_rects_closed`) when the footprint is on or the faces are
    /// off square; exactly `Scene::new` otherwise.
    pub fn for_realism(
        world_from_target: &Isometry3<f64>,
        clutter: bool,
        realism: &Realism,
    ) -> Self {
        let errors = &realism.face_angle_error_rad;
        let close = realism.footprint || errors.iter().any(|e| *e != 0.0);
        Scene::build(world_from_target, clutter, errors, close)
    }

    fn build(
        world_from_target: &Isometry3<f64>,
        clutter: bool,
        face_angle_error_rad: &[f64; 3],
        close_edge: bool,
    ) -> Self {
        let mut rects: Vec<Rect> = target_rects_closed(face_angle_error_rad, close_edge)
            .iter()
            .map(|r| r.transformed(world_from_target))
            .collect();
        let mut boxes = Vec::new();
        if clutter {
            rects.extend(room_rects());
            boxes = platform_boxes();
            for b in &boxes {
                rects.extend(b.faces());
            }
        }
        Scene { rects, boxes }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_faces_are_perpendicular_and_face_the_rig() {
        let w = world_from_target(2.5, 0.1, -0.05);
        let rects: Vec<Rect> = target_rects_in_target()
            .iter()
            .map(|r| r.transformed(&w))
            .collect();
        let (a, b, c) = (rects[0], rects[1], rects[2]);
        assert!(a.normal.dot(&b.normal).abs() < 1e-12);
        assert!(a.normal.dot(&c.normal).abs() < 1e-12);
        assert!((c.normal - Vector3::z()).norm() < 1e-12);
        // The rig (origin) is in front of both walls.
        let o = Point3::origin();
        assert!(a.normal.dot(&(o - a.centre)) > 0.0);
        assert!(b.normal.dot(&(o - b.centre)) > 0.0);
        // Face A lies at the larger bearing.
        assert!(a.centre.y.atan2(a.centre.x) > b.centre.y.atan2(b.centre.x));
        assert!((c.centre.z - board_top_z_m()).abs() < 1e-12);
    }
}
