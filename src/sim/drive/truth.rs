//! What a drive's truth holds: the true extrinsic, rough pose and clock
//! offset, and every surface of the world as a bounded plane with the
//! acquisition lidar's hits on it (count, noise thickness, passes).

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::world::DriveWorld;
use crate::sim::{Rect, Surface};

/// The truth of a drive.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveTruth {
    /// The true `positioning_from_acquisition`.
    pub positioning_from_acquisition: Isometry3<f64>,
    /// The rough pose given with the drive.
    pub rough: Isometry3<f64>,
    /// `A`'s clock minus the true clock (s); a reconstruction needs
    /// `time_offset_s = −acquisition_clock_offset_s`.
    pub acquisition_clock_offset_s: f64,
    pub world: DriveWorld,
    /// Every surface, with the acquisition lidar's hits on it.
    pub planes: Vec<TruthPlane>,
    /// The cube, in the cube room.
    pub cube: Option<CubeTruth>,
    /// The corridor's width and axis, in the corridor.
    pub corridor: Option<CorridorTruth>,
}

impl DriveTruth {
    /// Index in `planes` of the plane `p` lies on (within `tolerance_m` of
    /// it, inside its extent grown by `tolerance_m`); the nearest when several do.
    pub fn plane_of(&self, p: &Point3<f64>, tolerance_m: f64) -> Option<usize> {
        self.planes
            .iter()
            .enumerate()
            .filter_map(|(k, plane)| plane.distance_if_on(p, tolerance_m).map(|d| (d, k)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, k)| k)
    }

    /// Index of the plane named `name`.
    pub fn plane_named(&self, name: &str) -> Option<usize> {
        self.planes.iter().position(|p| p.name == name)
    }
}

/// One planar surface of a world and what the acquisition lidar saw of it.
/// The plane is bounded like a `Rect`: `centre + a u + b v` with
/// `|a| <= half_u_m`, `|b| <= half_v_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthPlane {
    /// "floor", "ceiling", "wall x+", "cube +x" (in the cube's frame), "cube top", "box 1 -y", ...
    pub name: String,
    /// Unit normal, pointing into the free space the lidars see it from.
    pub normal: Vector3<f64>,
    /// `normal · p = offset_m` for every point `p` of the plane (m).
    pub offset_m: f64,
    /// Centre of the bounded plane (world, m).
    pub centre: Point3<f64>,
    /// First in-plane axis (unit).
    pub u: Vector3<f64>,
    /// Second in-plane axis (unit, `u × v = normal`).
    pub v: Vector3<f64>,
    /// Half extent along `u` (m).
    pub half_u_m: f64,
    /// Half extent along `v` (m).
    pub half_v_m: f64,
    /// Acquisition beams whose exact range hit this plane within the sensor's limits.
    pub hits: usize,
    /// RMS of `σ·cos(incidence)` over those hits (m): the thickness along
    /// the normal that the range noise alone gives the plane (0 without hits).
    pub noise_rms_m: f64,
    /// Time intervals (s, on the true clock: the trajectory's) of
    /// contiguous hits; a gap of more than `PASS_GAP_S` splits a pass.
    pub passes: Vec<(f64, f64)>,
    /// Hits in each pass, in the order of `passes`.
    pub pass_hits: Vec<usize>,
}

impl TruthPlane {
    pub(super) fn from_rect(name: impl Into<String>, rect: &Rect) -> Self {
        TruthPlane {
            name: name.into(),
            normal: rect.normal,
            offset_m: rect.normal.dot(&rect.centre.coords),
            centre: rect.centre,
            u: rect.u,
            v: rect.v,
            half_u_m: rect.half_u,
            half_v_m: rect.half_v,
            hits: 0,
            noise_rms_m: 0.0,
            passes: Vec::new(),
            pass_hits: Vec::new(),
        }
    }

    /// The plane as a ray-casting rectangle.
    pub fn rect(&self) -> Rect {
        Rect {
            centre: self.centre,
            normal: self.normal,
            u: self.u,
            v: self.v,
            half_u: self.half_u_m,
            half_v: self.half_v_m,
            surface: Surface::Clutter,
        }
    }

    /// Distance of `p` from the plane (m) when `p` lies within
    /// `tolerance_m` of it and inside its extent grown by `tolerance_m`.
    pub fn distance_if_on(&self, p: &Point3<f64>, tolerance_m: f64) -> Option<f64> {
        let d = (self.normal.dot(&p.coords) - self.offset_m).abs();
        let r = p - self.centre;
        (d <= tolerance_m
            && r.dot(&self.u).abs() <= self.half_u_m + tolerance_m
            && r.dot(&self.v).abs() <= self.half_v_m + tolerance_m)
            .then_some(d)
    }
}

/// The cube of `DriveWorld::CubeRoom`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubeTruth {
    /// The cube's frame (origin at its centre, axes along its edges, z up) in the world.
    pub world_from_cube: Isometry3<f64>,
    /// Edge length (m).
    pub side_m: f64,
}

/// The corridor of `DriveWorld::Corridor`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CorridorTruth {
    /// Distance between the side walls (m).
    pub width_m: f64,
    /// A point on the floor, on the centre line, at the first end wall (world, m).
    pub origin: [f64; 3],
    /// Unit vector along the corridor (world).
    pub axis: [f64; 3],
}
