//! The drive worlds as bounded rectangles (`Rect`), each rectangle one named
//! truth plane, with the solids the lidars must stay out of and what the
//! world is (the cube's pose, the corridor's axis).
//!
//! World frame: floor at `z = 0`, z up (REP-103). Every plane's normal
//! points into the free space the lidars see it from.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::truth::{CorridorTruth, CubeTruth, TruthPlane};
use crate::sim::{Rect, Surface};
use crate::{Error, Result};

/// Room of `DriveWorld::CubeRoom` (m): x from 0 to 8, y from 0 to 6, z from 0 to 2.8.
pub const CUBE_ROOM_SIZE_M: [f64; 3] = [8.0, 6.0, 2.8];
/// Side of the cube standing in the room (m).
pub const CUBE_SIDE_M: f64 = 1.0;
/// Where the cube's vertical axis meets the floor (m): the room's centre.
pub const CUBE_CENTRE_XY_M: [f64; 2] = [4.0, 3.0];
/// The cube's yaw about the vertical (rad, 20°).
pub const CUBE_YAW_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// Length of `DriveWorld::Corridor` along its axis (world x, m).
pub const CORRIDOR_LENGTH_M: f64 = 30.0;
/// Height of the corridor (m).
pub const CORRIDOR_HEIGHT_M: f64 = 2.6;
/// Default corridor width (m).
pub const DEFAULT_CORRIDOR_WIDTH_M: f64 = 2.2;
/// Narrowest and widest corridor accepted (m): narrower leaves the weave
/// and the pillars no room, wider is beyond the acquisition lidar's reach.
pub const CORRIDOR_WIDTH_LIMITS_M: (f64, f64) = (1.4, 10.0);
/// Door recesses of the corridor: width, height, depth into the wall (m).
const DOOR_M: [f64; 3] = [1.0, 2.1, 0.2];
/// Pillars standing against the corridor walls: along the axis, out of the wall (m).
const PILLAR_M: [f64; 2] = [0.4, 0.2];

/// Which world a drive goes through.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DriveWorld {
    /// A room 8 × 6 × 2.8 m (`CUBE_ROOM_SIZE_M`) with a 1 m cube yawed by
    /// 20° at its centre, two boxes and a pillar near the walls; the
    /// platform loops around the cube.
    CubeRoom,
    /// A corridor along world x, 30 m long and 2.6 m high, `width_m` wide
    /// (centred on y = 0), with door recesses and pillars in its walls; the
    /// platform drives along it with a gentle weave.
    Corridor { width_m: f64 },
}

impl DriveWorld {
    /// The corridor of the default width (2.2 m).
    pub fn corridor() -> Self {
        DriveWorld::Corridor {
            width_m: DEFAULT_CORRIDOR_WIDTH_M,
        }
    }
}

/// An oriented box the lidars must stay out of.
#[derive(Debug, Clone, Copy)]
pub(super) struct Solid {
    world_from_box: Isometry3<f64>,
    half_m: Vector3<f64>,
}

impl Solid {
    pub(super) fn contains(&self, p: &Point3<f64>) -> bool {
        let q = self.world_from_box.inverse_transform_point(p);
        (0..3).all(|k| q[k].abs() <= self.half_m[k])
    }
}

/// A world built: its planes (no hits yet), the solids and the free space's bounds.
#[derive(Debug, Clone)]
pub(super) struct World {
    pub planes: Vec<TruthPlane>,
    /// `planes` as rectangles, in the same order (the ray caster's scene).
    pub rects: Vec<Rect>,
    pub solids: Vec<Solid>,
    /// Inside the walls: lowest and highest corner (m).
    pub bounds: (Point3<f64>, Point3<f64>),
    pub cube: Option<CubeTruth>,
    pub corridor: Option<CorridorTruth>,
}

/// Faces of a box by axis and sign, with their name suffixes.
const SIDES: [(&str, usize, f64); 6] = [
    ("+x", 0, 1.0),
    ("-x", 0, -1.0),
    ("+y", 1, 1.0),
    ("-y", 1, -1.0),
    ("top", 2, 1.0),
    ("bottom", 2, -1.0),
];

/// The face of a box (half extents `half`, at `world_from_box`) on `axis`
/// at `sign`, its normal outward, or inward when `inward` (a room's walls).
fn box_face(
    world_from_box: &Isometry3<f64>,
    half: &Vector3<f64>,
    axis: usize,
    sign: f64,
    inward: bool,
) -> Rect {
    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
    let e = |i: usize| Vector3::ith(i, 1.0);
    let n_sign = if inward { -sign } else { sign };
    Rect {
        centre: Point3::from(e(axis) * (sign * half[axis])),
        // e(a) × e(b) = e(axis), so u × v is the normal.
        normal: e(axis) * n_sign,
        u: e(a) * n_sign,
        v: e(b),
        half_u: half[a],
        half_v: half[b],
        surface: Surface::Clutter,
    }
    .transformed(world_from_box)
}

impl World {
    fn empty(bounds: (Point3<f64>, Point3<f64>)) -> Self {
        World {
            planes: Vec::new(),
            rects: Vec::new(),
            solids: Vec::new(),
            bounds,
            cube: None,
            corridor: None,
        }
    }

    fn add(&mut self, name: impl Into<String>, rect: Rect) {
        self.planes.push(TruthPlane::from_rect(name, &rect));
        self.rects.push(rect);
    }

    /// An axis-aligned box from `min` to `max` seen from outside (a solid),
    /// its faces named `"{prefix} {side}"` except those in `hidden`.
    fn add_box(&mut self, prefix: &str, min: [f64; 3], max: [f64; 3], hidden: &[&str]) {
        let half = 0.5 * (Vector3::from(max) - Vector3::from(min));
        let centre = 0.5 * (Vector3::from(max) + Vector3::from(min));
        self.add_oriented_box(
            prefix,
            &Isometry3::translation(centre.x, centre.y, centre.z),
            half,
            hidden,
            false,
        );
    }

    fn add_oriented_box(
        &mut self,
        prefix: &str,
        world_from_box: &Isometry3<f64>,
        half: Vector3<f64>,
        hidden: &[&str],
        inward: bool,
    ) {
        for (side, axis, sign) in SIDES {
            if !hidden.contains(&side) {
                let name = if prefix.is_empty() {
                    side.to_string()
                } else {
                    format!("{prefix} {side}")
                };
                self.add(name, box_face(world_from_box, &half, axis, sign, inward));
            }
        }
        if !inward {
            self.solids.push(Solid {
                world_from_box: *world_from_box,
                half_m: half,
            });
        }
    }

    /// The room's floor, ceiling and walls seen from inside.
    fn add_room(&mut self, min: [f64; 3], max: [f64; 3], names: [&str; 6]) {
        let half = 0.5 * (Vector3::from(max) - Vector3::from(min));
        let c = 0.5 * (Vector3::from(max) + Vector3::from(min));
        let iso = Isometry3::translation(c.x, c.y, c.z);
        for ((_, axis, sign), name) in SIDES.into_iter().zip(names) {
            self.add(name, box_face(&iso, &half, axis, sign, true));
        }
    }

    /// Builds `world`; an error for a corridor width outside `CORRIDOR_WIDTH_LIMITS_M`.
    pub(super) fn build(world: &DriveWorld) -> Result<World> {
        match *world {
            DriveWorld::CubeRoom => Ok(cube_room()),
            DriveWorld::Corridor { width_m } => {
                let (lo, hi) = CORRIDOR_WIDTH_LIMITS_M;
                if !(width_m >= lo && width_m <= hi) {
                    return Err(Error::InvalidInput(format!(
                        "corridor width {width_m} m is outside {lo}..{hi} m"
                    )));
                }
                Ok(corridor(width_m))
            }
        }
    }
}

/// The world's names of a room's faces in `SIDES` order.
const ROOM_NAMES: [&str; 6] = [
    "wall x+", "wall x-", "wall y+", "wall y-", "ceiling", "floor",
];

fn cube_room() -> World {
    let [lx, ly, lz] = CUBE_ROOM_SIZE_M;
    let mut w = World::empty((Point3::origin(), Point3::new(lx, ly, lz)));
    w.add_room([0.0; 3], CUBE_ROOM_SIZE_M, ROOM_NAMES);
    let half = 0.5 * CUBE_SIDE_M;
    let world_from_cube = Isometry3::from_parts(
        Translation3::new(CUBE_CENTRE_XY_M[0], CUBE_CENTRE_XY_M[1], half),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), CUBE_YAW_RAD),
    );
    w.add_oriented_box(
        "cube",
        &world_from_cube,
        Vector3::repeat(half),
        &["bottom"],
        false,
    );
    w.cube = Some(CubeTruth {
        world_from_cube,
        side_m: CUBE_SIDE_M,
    });
    // Features for a 2D scan matcher, clear of the loop around the cube.
    w.add_box(
        "box 1",
        [0.0, 0.0, 0.0],
        [0.8, 0.6, 1.0],
        &["-x", "-y", "bottom"],
    );
    w.add_box("box 2", [5.0, 5.6, 0.0], [6.0, 6.0, 0.7], &["+y", "bottom"]);
    w.add_box(
        "pillar",
        [7.4, 2.6, 0.0],
        [7.8, 3.0, lz],
        &["top", "bottom"],
    );
    w
}

fn corridor(width_m: f64) -> World {
    let (len, h, y) = (CORRIDOR_LENGTH_M, CORRIDOR_HEIGHT_M, 0.5 * width_m);
    let mut w = World::empty((Point3::new(0.0, -y, 0.0), Point3::new(len, y, h)));
    let names = ["end x+", "end x-", "wall y+", "wall y-", "ceiling", "floor"];
    // The side walls are added in pieces around the doors, below.
    let mut room = World::empty(w.bounds);
    room.add_room([0.0, -y, 0.0], [len, y, h], names);
    for (plane, rect) in room.planes.iter().zip(&room.rects) {
        if !plane.name.starts_with("wall") {
            w.add(plane.name.clone(), *rect);
        }
    }
    // Door recesses (x of their first jamb) and pillars (x of their first face), per wall.
    let doors: [(f64, f64); 4] = [(1.0, 6.0), (1.0, 18.0), (-1.0, 12.0), (-1.0, 24.0)];
    let pillars: [(f64, f64); 3] = [(-1.0, 4.0), (1.0, 11.0), (-1.0, 21.0)];
    let [dw, dh, dd] = DOOR_M;
    for side in [1.0, -1.0] {
        let tag = if side > 0.0 { "y+" } else { "y-" };
        let mut x0 = 0.0;
        let mut openings: Vec<f64> = doors
            .iter()
            .filter(|(s, _)| *s == side)
            .map(|(_, x)| *x)
            .collect();
        openings.sort_by(f64::total_cmp);
        for x in openings.iter().copied().chain([len]) {
            let (a, b) = (x0, x);
            let wall_half = Vector3::new(0.5 * (b - a), 0.0, 0.5 * h);
            let iso = Isometry3::translation(0.5 * (a + b), side * y, 0.5 * h);
            let rect = box_face(&iso, &wall_half, 1, side, true);
            w.add(format!("wall {tag} x {a:.1}..{b:.1}"), rect);
            x0 = x + dw;
        }
        for (k, x) in openings.iter().enumerate() {
            let name = format!("door {tag} {}", k + 1);
            // The lintel above the opening, in the wall's plane.
            let iso = Isometry3::translation(x + 0.5 * dw, side * y, 0.5 * (dh + h));
            let lintel = Vector3::new(0.5 * dw, 0.0, 0.5 * (h - dh));
            w.add(
                format!("{name} lintel"),
                box_face(&iso, &lintel, 1, side, true),
            );
            // The recess seen from inside, open towards the corridor.
            let (y_in, y_out) = (side * y, side * (y + dd));
            let open = if side > 0.0 { "-y" } else { "+y" };
            let mut recess = World::empty(w.bounds);
            recess.add_room(
                [*x, y_in.min(y_out), 0.0],
                [x + dw, y_in.max(y_out), dh],
                ["jamb x+", "jamb x-", "+y", "-y", "head", "floor"],
            );
            for (plane, rect) in recess.planes.iter().zip(&recess.rects) {
                if plane.name != open {
                    let part = if plane.name.ends_with('y') {
                        "back"
                    } else {
                        &plane.name
                    };
                    w.add(format!("{name} {part}"), *rect);
                }
            }
        }
        let (pl, pd) = (PILLAR_M[0], PILLAR_M[1]);
        for (k, (_, x)) in pillars.iter().filter(|(s, _)| *s == side).enumerate() {
            let (y_wall, y_face) = (side * y, side * (y - pd));
            let hidden = [if side > 0.0 { "+y" } else { "-y" }, "top", "bottom"];
            w.add_box(
                &format!("pillar {tag} {}", k + 1),
                [*x, y_wall.min(y_face), 0.0],
                [x + pl, y_wall.max(y_face), h],
                &hidden,
            );
        }
    }
    w.corridor = Some(CorridorTruth {
        width_m,
        origin: [0.0, 0.0, 0.0],
        axis: [1.0, 0.0, 0.0],
    });
    w
}
