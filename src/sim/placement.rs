//! Target placements: where the corner stands, which beams hit which face,
//! and random placements validated by those labels.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::raycast::cast_scan;
use super::scene::{
    board_top_z_m, world_from_target, Face, Scene, Surface, BOARD_SIDE_M, BOARD_THICKNESS_M,
    CEILING_HEIGHT_M, POSITIONING_HEIGHT_M, ROOM_X_M, ROOM_Y_M, WALL_HEIGHT_M, WALL_WIDTH_M,
};
use super::sensor::SensorModel;
use crate::assign::Role;
use crate::scan::SensorRole;

/// Fewest beams every role must get for a random placement to be accepted.
pub const MIN_BEAMS_PER_ROLE: usize = 25;
/// A random placement giving every role this many beams is taken at once.
pub const COMFORTABLE_BEAMS_PER_ROLE: usize = 40;
/// The beams asked of every role fall linearly from
/// `COMFORTABLE_BEAMS_PER_ROLE` to `MIN_BEAMS_PER_ROLE` over this many tries,
/// so hard rigs still get random (not optimised, hence varied) placements.
pub const COMFORTABLE_TRIES: usize = 300;
/// Random placements tried per requested placement before giving up.
pub const MAX_PLACEMENT_TRIES: usize = 2000;
/// Bearing of the vertex within ±15° (rad).
pub const MAX_BEARING_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// Corner turned within ±15° of facing the rig (rad).
pub const MAX_YAW_OFFSET_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// The vertex lies this far (m) beyond where the acquisition scan plane meets
/// face C along the vertex bearing, so the scan crosses C inside the corner.
pub const BEYOND_SCAN_LINE_M: (f64, f64) = (0.15, 0.50);
/// Clearance (m) between the target and the room walls.
const ROOM_MARGIN_M: f64 = 0.1;

/// Every corner of the target at `world_from_target` lies at least 0.1 m
/// inside the simulated room's walls (in x and y).
pub fn target_inside_room_walls(world_from_target: &Isometry3<f64>) -> bool {
    target_corners_in_target().iter().all(|c| {
        let p = world_from_target * c;
        p.x > ROOM_X_M.0 + ROOM_MARGIN_M
            && p.x < ROOM_X_M.1 - ROOM_MARGIN_M
            && p.y > ROOM_Y_M.0 + ROOM_MARGIN_M
            && p.y < ROOM_Y_M.1 - ROOM_MARGIN_M
    })
}

/// Where the target stands: the vertex at `distance_m` and `bearing_rad` from
/// `P` (horizontally, in the world: the room, which is `P`'s frame unless
/// `Realism` tilts `P`), the corner turned counter-clockwise
/// by `yaw_offset_rad` from facing `P`. A level target stands on the floor
/// (vertex on the board top); a tilted one is turned by `tilt_roll_rad` about
/// its own x axis (face A's bottom edge) and then by `tilt_pitch_rad` about
/// its own y axis (face B's bottom edge), and propped `height_m` above the
/// level board-top height, so its pose in the world (`world_from_target`) is
/// `[x, y, board_top + height, tilt_roll, tilt_pitch, yaw]` (REP-103).
/// The tilt fields default to zero (a level target on the floor).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetPlacement {
    pub distance_m: f64,
    pub bearing_rad: f64,
    pub yaw_offset_rad: f64,
    /// Tilt about the target's x axis (rad): positive leans face A back (its normal up).
    #[serde(default)]
    pub tilt_roll_rad: f64,
    /// Tilt about the target's y axis (rad): negative leans face B back (its normal up).
    #[serde(default)]
    pub tilt_pitch_rad: f64,
    /// Lift of the vertex above the level board-top height (m, >= 0).
    #[serde(default)]
    pub height_m: f64,
}

/// The target's outer corners in its own frame (walls, board top and bottom).
pub fn target_corners_in_target() -> [Point3<f64>; 12] {
    let t = BOARD_THICKNESS_M;
    let (w, h, b) = (WALL_WIDTH_M, WALL_HEIGHT_M - t, BOARD_SIDE_M);
    [
        Point3::new(0.0, 0.0, -t),
        Point3::new(0.0, 0.0, h),
        Point3::new(w, 0.0, -t),
        Point3::new(w, 0.0, h),
        Point3::new(0.0, w, -t),
        Point3::new(0.0, w, h),
        Point3::new(b, 0.0, 0.0),
        Point3::new(0.0, b, 0.0),
        Point3::new(b, b, 0.0),
        Point3::new(b, 0.0, -t),
        Point3::new(0.0, b, -t),
        Point3::new(b, b, -t),
    ]
}

/// Slack (m) of the floor check, for round-off of a target standing on it.
const FLOOR_TOLERANCE_M: f64 = 1e-9;

impl TargetPlacement {
    /// A level placement on the floor.
    pub fn level(distance_m: f64, bearing_rad: f64, yaw_offset_rad: f64) -> Self {
        TargetPlacement {
            distance_m,
            bearing_rad,
            yaw_offset_rad,
            tilt_roll_rad: 0.0,
            tilt_pitch_rad: 0.0,
            height_m: 0.0,
        }
    }

    /// The placement whose `world_from_target` is `pose` (exact for poses
    /// of the form `[x, y, z, roll, pitch, yaw]` this type produces; the
    /// height is measured from the level board top and may come out negative
    /// for a pose below it, which `validate` refuses).
    pub fn from_world_from_target(pose: &Isometry3<f64>) -> Self {
        let v = pose.translation.vector;
        let (roll, pitch, yaw) = pose.rotation.euler_angles();
        let bearing_rad = v.y.atan2(v.x);
        let wrap = |a: f64| {
            (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        // Round-off of a level pose stays level.
        let snap = |a: f64| if a.abs() < 1e-12 { 0.0 } else { a };
        TargetPlacement {
            distance_m: v.x.hypot(v.y),
            bearing_rad,
            yaw_offset_rad: wrap(yaw - bearing_rad - 0.75 * std::f64::consts::PI),
            tilt_roll_rad: snap(roll),
            tilt_pitch_rad: snap(pitch),
            height_m: snap(v.z - board_top_z_m()),
        }
    }

    /// Whether the target is tilted (some face neither vertical nor horizontal).
    pub fn is_tilted(&self) -> bool {
        self.tilt_roll_rad != 0.0 || self.tilt_pitch_rad != 0.0
    }

    /// The target frame in the world (see `scene::world_from_target`), tilted
    /// about the vertex and lifted by `height_m`.
    pub fn world_from_target(&self) -> Isometry3<f64> {
        let level = world_from_target(self.distance_m, self.bearing_rad, self.yaw_offset_rad);
        if !self.is_tilted() && self.height_m == 0.0 {
            return level;
        }
        let tilt = UnitQuaternion::from_euler_angles(self.tilt_roll_rad, self.tilt_pitch_rad, 0.0);
        Isometry3::from_parts(
            Translation3::new(0.0, 0.0, self.height_m),
            UnitQuaternion::identity(),
        ) * level
            * Isometry3::from_parts(Translation3::identity(), tilt)
    }

    /// The lowest point of the target (world z, m) at this placement.
    pub fn lowest_z_m(&self) -> f64 {
        let w = self.world_from_target();
        target_corners_in_target()
            .iter()
            .map(|c| (w * c).z)
            .fold(f64::INFINITY, f64::min)
    }

    /// Checks the numbers are finite and the target stands inside the room,
    /// on or above the floor and below the ceiling.
    pub fn validate(&self) -> crate::Result<()> {
        let finite = [
            self.distance_m,
            self.bearing_rad,
            self.yaw_offset_rad,
            self.tilt_roll_rad,
            self.tilt_pitch_rad,
            self.height_m,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite || self.distance_m <= 0.0 || self.height_m < 0.0 {
            return Err(crate::Error::InvalidInput(format!(
                "target placement {self:?} needs finite numbers, a positive distance and a height >= 0"
            )));
        }
        let w = self.world_from_target();
        let floor = -POSITIONING_HEIGHT_M;
        let inside = target_inside_room_walls(&w)
            && target_corners_in_target().iter().all(|c| {
                let p = w * c;
                p.z >= floor - FLOOR_TOLERANCE_M && p.z < floor + CEILING_HEIGHT_M - ROOM_MARGIN_M
            });
        if !inside {
            return Err(crate::Error::InvalidInput(format!(
                "target placement {self:?} puts the target outside the simulated room (or through its floor)"
            )));
        }
        Ok(())
    }
}

/// Three fixed, clearly different placements for the paper's rig (Table 1,
/// runs 1–3): straight ahead at 2.24 m; 10° left at 2.26 m, turned 8°
/// clockwise; 9° right at 2.26 m, turned 10° counter-clockwise. Each gives
/// every role at least 40 beams on the paper rig.
pub fn paper_placements() -> Vec<TargetPlacement> {
    let deg = std::f64::consts::PI / 180.0;
    vec![
        TargetPlacement::level(2.24, 0.0, 0.0),
        TargetPlacement::level(2.26, 10.0 * deg, -8.0 * deg),
        TargetPlacement::level(2.26, -9.0 * deg, 10.0 * deg),
    ]
}

/// The role of a hit seen by `sensor`, `None` for clutter (or face C seen by `P`).
pub fn role_of(sensor: SensorRole, surface: Option<Surface>) -> Option<Role> {
    match (sensor, surface?) {
        (SensorRole::Positioning, Surface::Target(Face::A)) => Some(Role::HA),
        (SensorRole::Positioning, Surface::Target(Face::B)) => Some(Role::HB),
        (SensorRole::Acquisition, Surface::Target(Face::A)) => Some(Role::LA),
        (SensorRole::Acquisition, Surface::Target(Face::B)) => Some(Role::LB),
        (SensorRole::Acquisition, Surface::Target(Face::C)) => Some(Role::LC),
        _ => None,
    }
}

/// Exact ranges and per-beam truth labels of one sensor.
pub struct LabelledScan {
    pub ranges_m: Vec<f64>,
    pub faces: Vec<Option<Role>>,
}

/// Casts one sensor's beams once, noise-free, and labels them.
pub fn labelled_scan(
    scene: &Scene,
    model: &SensorModel,
    sensor: SensorRole,
    world_from_sensor: &Isometry3<f64>,
) -> LabelledScan {
    let (ranges_m, surfaces) = cast_scan(scene, model, world_from_sensor);
    let faces = surfaces.into_iter().map(|s| role_of(sensor, s)).collect();
    LabelledScan { ranges_m, faces }
}

/// Beams per role over both sensors' labels, in `Role::ALL` order.
pub fn role_counts(
    positioning: &[Option<Role>],
    acquisition: &[Option<Role>],
) -> [(Role, usize); 5] {
    Role::ALL.map(|role| {
        let n = positioning
            .iter()
            .chain(acquisition)
            .filter(|f| **f == Some(role))
            .count();
        (role, n)
    })
}

/// Whether the labelled beams, in bearing order, form one unbroken run per
/// role in the order `expected` (clutter or no return may only lie outside
/// the runs): `[H_B, H_A]` for `P`, `[L_B, L_C, L_A]` for `A`.
pub fn labels_in_order(faces: &[Option<Role>], expected: &[Role]) -> bool {
    let labelled: Vec<(usize, Role)> = faces
        .iter()
        .enumerate()
        .filter_map(|(i, f)| f.map(|r| (i, r)))
        .collect();
    let mut runs: Vec<Role> = Vec::new();
    for (k, &(i, role)) in labelled.iter().enumerate() {
        if k > 0 && labelled[k - 1].0 + 1 != i {
            return false;
        }
        if runs.last() != Some(&role) {
            runs.push(role);
        }
    }
    runs == expected
}

/// Distance along `bearing_rad` from `P` at which the acquisition scan plane
/// meets the board-top height, if it does ahead of `P`.
pub fn scan_line_distance_m(
    positioning_from_acquisition: &Isometry3<f64>,
    bearing_rad: f64,
) -> Option<f64> {
    scan_line_distance_at_m(positioning_from_acquisition, bearing_rad, board_top_z_m())
}

/// Distance along `bearing_rad` from `P` at which the acquisition scan plane
/// meets the height `z_m` (world), if it does ahead of `P`.
pub fn scan_line_distance_at_m(
    positioning_from_acquisition: &Isometry3<f64>,
    bearing_rad: f64,
    z_m: f64,
) -> Option<f64> {
    let n = positioning_from_acquisition.rotation * nalgebra::Vector3::z();
    let origin = positioning_from_acquisition.translation.vector;
    let denom = n.x * bearing_rad.cos() + n.y * bearing_rad.sin();
    if denom.abs() < 1e-9 {
        return None;
    }
    let rho = (n.dot(&origin) - n.z * z_m) / denom;
    (rho.is_finite() && rho > 0.0).then_some(rho)
}

/// Both lidars' noise-free labels with the target at `world_from_target`.
pub fn label_target(
    world_from_target: &Isometry3<f64>,
    positioning: &SensorModel,
    acquisition: &SensorModel,
    positioning_from_acquisition: &Isometry3<f64>,
    clutter: bool,
) -> (LabelledScan, LabelledScan) {
    let scene = Scene::new(world_from_target, clutter);
    let p = labelled_scan(
        &scene,
        positioning,
        SensorRole::Positioning,
        &Isometry3::identity(),
    );
    let a = labelled_scan(
        &scene,
        acquisition,
        SensorRole::Acquisition,
        positioning_from_acquisition,
    );
    (p, a)
}

/// The fewest beams of any role when both lidars' labels form one unbroken
/// run per role in the expected order (`[H_B, H_A]`, `[L_B, L_C, L_A]`);
/// `None` when they do not.
pub fn fewest_ordered_beams(
    positioning: &[Option<Role>],
    acquisition: &[Option<Role>],
) -> Option<usize> {
    let ordered = labels_in_order(positioning, &[Role::HB, Role::HA])
        && labels_in_order(acquisition, &[Role::LB, Role::LC, Role::LA]);
    ordered.then(|| {
        role_counts(positioning, acquisition)
            .iter()
            .map(|(_, n)| *n)
            .min()
            .unwrap_or(0)
    })
}

/// Magnitude range of each tilt angle of a random tilted placement (rad):
/// 7–15°. On the paper's rig (positioning lidar 0.35 m above the floor,
/// 1.2 m boards) larger tilts either put the target through the floor or,
/// propped up, lift the vertex above the positioning scan plane, or tip
/// face C up across it (the positioning lidar then sees C's underside).
pub const TILT_RANGE_RAD: (f64, f64) = (
    7.0 * std::f64::consts::PI / 180.0,
    15.0 * std::f64::consts::PI / 180.0,
);
/// Clearance (m) left under a propped-up tilted target.
pub const PROP_CLEARANCE_M: f64 = 0.005;

/// `placement` lifted just enough to clear the floor by `PROP_CLEARANCE_M`
/// (unchanged when it already clears it, or is level).
pub fn propped(placement: TargetPlacement) -> TargetPlacement {
    if !placement.is_tilted() {
        return placement;
    }
    let lowest = TargetPlacement {
        height_m: 0.0,
        ..placement
    }
    .lowest_z_m();
    TargetPlacement {
        height_m: (-POSITIONING_HEIGHT_M + PROP_CLEARANCE_M - lowest).max(0.0),
        ..placement
    }
}

/// Draws a placement that gives every role at least `MIN_BEAMS_PER_ROLE`
/// beams (noise-free labels), each role one unbroken run of beams in the
/// order `labels_in_order` checks. Bearing and corner yaw are uniform within
/// ±15°; the vertex lies `BEYOND_SCAN_LINE_M` beyond the acquisition scan
/// line. The first candidate is taken whose fewest beams per role reach the
/// current bar: `COMFORTABLE_BEAMS_PER_ROLE` at first, relaxed linearly to
/// `MIN_BEAMS_PER_ROLE` over `COMFORTABLE_TRIES` tries; an error after
/// `MAX_PLACEMENT_TRIES` tries. With `tilted`, each of the two tilt angles
/// is drawn with a magnitude in `TILT_RANGE_RAD` and a random sign, and the
/// target is propped just clear of the floor (`propped`); the level draws
/// are unchanged, so level simulations keep their seeds' placements.
pub fn random_placement<R: rand::Rng + ?Sized>(
    rng: &mut R,
    positioning: &SensorModel,
    acquisition: &SensorModel,
    positioning_from_acquisition: &Isometry3<f64>,
    clutter: bool,
    tilted: bool,
) -> crate::Result<TargetPlacement> {
    let mut best: Option<(usize, TargetPlacement)> = None;
    for tries in 0..MAX_PLACEMENT_TRIES {
        let relax = (COMFORTABLE_BEAMS_PER_ROLE - MIN_BEAMS_PER_ROLE)
            * tries.min(COMFORTABLE_TRIES)
            / COMFORTABLE_TRIES;
        let bar = COMFORTABLE_BEAMS_PER_ROLE - relax;
        let bearing_rad = rng.random_range(-MAX_BEARING_RAD..=MAX_BEARING_RAD);
        let yaw_offset_rad = rng.random_range(-MAX_YAW_OFFSET_RAD..=MAX_YAW_OFFSET_RAD);
        let beyond = rng.random_range(BEYOND_SCAN_LINE_M.0..=BEYOND_SCAN_LINE_M.1);
        let mut placement = TargetPlacement::level(1.0, bearing_rad, yaw_offset_rad);
        if tilted {
            let mut tilt = || {
                let magnitude = rng.random_range(TILT_RANGE_RAD.0..=TILT_RANGE_RAD.1);
                if rng.random_bool(0.5) {
                    magnitude
                } else {
                    -magnitude
                }
            };
            placement.tilt_roll_rad = tilt();
            placement.tilt_pitch_rad = tilt();
            placement = propped(placement);
        }
        let vertex_z = board_top_z_m() + placement.height_m;
        let Some(rho) =
            scan_line_distance_at_m(positioning_from_acquisition, bearing_rad, vertex_z)
        else {
            continue;
        };
        placement.distance_m = rho + beyond;
        if placement.validate().is_err() {
            continue;
        }
        let (p, a) = label_target(
            &placement.world_from_target(),
            positioning,
            acquisition,
            positioning_from_acquisition,
            clutter,
        );
        let Some(fewest) = fewest_ordered_beams(&p.faces, &a.faces) else {
            continue;
        };
        if fewest >= bar {
            return Ok(placement);
        }
        if best.is_none_or(|(n, _)| fewest > n) {
            best = Some((fewest, placement));
        }
    }
    let detail = match best {
        Some((n, p)) => format!("the best of them, {p:?}, gave only {n}"),
        None => "none put the target inside the room ahead of the acquisition scan line".into(),
    };
    Err(crate::Error::InvalidInput(format!(
        "no target placement gives every face at least {MIN_BEAMS_PER_ROLE} beams on this rig \
         after {MAX_PLACEMENT_TRIES} tries ({detail})"
    )))
}
