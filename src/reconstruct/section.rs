//! A section through the cloud: a vertical slab across the trajectory at
//! some distance along it, its raw points in the cut's own coordinates,
//! and the width between the walls either side (paper Fig. 9: a 220 cm
//! corridor measured as 220.55 cm). The walls are fitted as planes in 3D,
//! so a cut that is not square to the corridor measures the same width.

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use super::{place_scan, ReconstructSettings, VoxelMoments};
use crate::geometry::Plane;
use crate::scan::ScanFrame;
use crate::trajectory::Trajectory;

/// A vertical slab: points within `half_width_m` of the plane through
/// `origin_m` with the horizontal unit normal `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    pub origin_m: [f64; 3],
    pub normal: [f64; 3],
    pub half_width_m: f64,
}

impl Cut {
    /// A cut through `origin` square to `heading` (its horizontal part).
    pub fn new(origin: [f64; 3], heading: [f64; 3], half_width_m: f64) -> Option<Cut> {
        let h = Vector3::new(heading[0], heading[1], 0.0);
        let n = h.try_normalize(1e-12)?;
        (half_width_m.is_finite() && half_width_m > 0.0).then_some(Cut {
            origin_m: origin,
            normal: [n.x, n.y, 0.0],
            half_width_m,
        })
    }

    fn normal(&self) -> Vector3<f64> {
        Vector3::from(self.normal)
    }

    /// The horizontal direction across the cut, to the left of its normal.
    pub fn across(&self) -> Vector3<f64> {
        Vector3::z().cross(&self.normal())
    }

    /// A world point in the cut's coordinates.
    pub fn to_section(&self, p: &Point3<f64>) -> SectionPoint {
        let d = p - Point3::from(self.origin_m);
        SectionPoint {
            across_m: d.dot(&self.across()),
            along_m: d.dot(&self.normal()),
            z_m: p.z,
        }
    }
}

/// A point of a section: across the cut (left +), along its normal, and height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionPoint {
    pub across_m: f64,
    pub along_m: f64,
    pub z_m: f64,
}

/// The length of the trajectory's path (m).
pub fn trajectory_length_m(trajectory: &Trajectory) -> f64 {
    trajectory
        .poses()
        .windows(2)
        .map(|w| (w[1].translation.vector - w[0].translation.vector).norm())
        .sum()
}

/// The cut square to the path `distance_m` along it (clamped to the path),
/// through the positioning lidar's position there.
pub fn cut_along_trajectory(
    trajectory: &Trajectory,
    distance_m: f64,
    half_width_m: f64,
) -> Option<Cut> {
    let poses = trajectory.poses();
    let mut walked = 0.0;
    for w in poses.windows(2) {
        let step = w[1].translation.vector - w[0].translation.vector;
        let len = step.norm();
        if len > 1e-9 && walked + len >= distance_m {
            let s = ((distance_m - walked) / len).clamp(0.0, 1.0);
            let p = w[0].translation.vector + s * step;
            return Cut::new([p.x, p.y, p.z], [step.x, step.y, step.z], half_width_m);
        }
        walked += len;
    }
    // Beyond the end (or a path that never moves): the last pose, facing its x.
    let last: &Isometry3<f64> = poses.last()?;
    let heading = last.rotation * Vector3::x();
    let p = last.translation.vector;
    Cut::new(
        [p.x, p.y, p.z],
        [heading.x, heading.y, heading.z],
        half_width_m,
    )
}

/// The raw points of the scans (every `scan_stride`-th) inside the slab.
pub fn section_points(
    frames: &[ScanFrame],
    trajectory: &Trajectory,
    positioning_from_acquisition: &Isometry3<f64>,
    settings: &ReconstructSettings,
    cut: &Cut,
) -> Vec<SectionPoint> {
    let mut points = Vec::new();
    for frame in frames.iter().step_by(settings.scan_stride.max(1)) {
        place_scan(
            frame,
            trajectory,
            positioning_from_acquisition,
            settings,
            &mut |p, _| {
                let s = cut.to_section(p);
                if s.along_m.abs() <= cut.half_width_m {
                    points.push(s);
                }
            },
        );
    }
    points
}

/// One wall of a section, fitted as a plane (in the cut's coordinates:
/// x across, y along, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallFit {
    pub plane: Plane,
    /// RMS distance of its points to the plane (m).
    pub rms_m: f64,
    pub points: usize,
}

/// The width between the walls either side of a cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WidthMeasure {
    /// Distance between the two wall planes along their mean normal, at the cut (m).
    pub width_m: f64,
    /// Where each wall crosses the cut's across axis at its origin (m; left +).
    pub left_m: f64,
    pub right_m: f64,
    /// 1σ of the width from the walls' scatter (m).
    pub sigma_m: f64,
    /// Angle between the two walls (rad): far from 0, they are no corridor.
    pub angle_between_rad: f64,
    pub left: WallFit,
    pub right: WallFit,
}

/// Walls further from parallel than this (5°) are no corridor to measure.
pub const MAX_WALL_ANGLE_RAD: f64 = 0.087_266_462_599_716_48;

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// The wall on one side: the densest band of `across` values, then a plane
/// fitted and trimmed at 3σ twice.
fn wall(points: &[&SectionPoint]) -> Option<WallFit> {
    const BIN_M: f64 = 0.02;
    const BAND_M: f64 = 0.08;
    if points.len() < 10 {
        return None;
    }
    let lo = points
        .iter()
        .map(|p| p.across_m)
        .fold(f64::INFINITY, f64::min);
    let bins = ((points
        .iter()
        .map(|p| p.across_m)
        .fold(f64::NEG_INFINITY, f64::max)
        - lo)
        / BIN_M) as usize
        + 1;
    let mut counts = vec![0usize; bins.min(100_000)];
    for p in points {
        let b = (((p.across_m - lo) / BIN_M) as usize).min(counts.len() - 1);
        counts[b] += 1;
    }
    let peak = (0..counts.len()).max_by_key(|&b| counts[b])?;
    let centre = lo + (peak as f64 + 0.5) * BIN_M;
    let mut kept: Vec<Point3<f64>> = points
        .iter()
        .filter(|p| (p.across_m - centre).abs() <= BAND_M)
        .map(|p| Point3::new(p.across_m, p.along_m, p.z_m))
        .collect();
    let mut fit = None;
    for _ in 0..3 {
        let mut m = VoxelMoments::default();
        kept.iter().for_each(|p| m.add(p));
        let spread = m.spread()?;
        let plane = Plane::through(Unit::new_normalize(spread.normal), &m.mean()?);
        let rms = spread.thickness_m();
        fit = Some(WallFit {
            plane,
            rms_m: rms,
            points: kept.len(),
        });
        let limit = 3.0 * rms.max(1e-4);
        kept.retain(|p| plane.signed_distance_m(p).abs() <= limit);
        if kept.len() < 10 {
            break;
        }
    }
    fit
}

/// The width between the walls left and right of the cut: the points
/// between a quarter and three quarters of the section's height (clear of
/// floor and ceiling), at least 0.2 m either side of the cut's origin.
pub fn corridor_width(points: &[SectionPoint]) -> Result<WidthMeasure, String> {
    if points.len() < 20 {
        return Err(format!(
            "only {} points in the section: move the cut where the acquisition lidar saw walls",
            points.len()
        ));
    }
    let mut z: Vec<f64> = points.iter().map(|p| p.z_m).collect();
    z.sort_by(f64::total_cmp);
    let (z_lo, z_hi) = (percentile(&z, 0.02), percentile(&z, 0.98));
    let band = (z_lo + 0.25 * (z_hi - z_lo), z_hi - 0.25 * (z_hi - z_lo));
    let side = |left: bool| -> Vec<&SectionPoint> {
        points
            .iter()
            .filter(|p| p.z_m >= band.0 && p.z_m <= band.1)
            .filter(|p| {
                if left {
                    p.across_m > 0.2
                } else {
                    p.across_m < -0.2
                }
            })
            .collect()
    };
    let left = wall(&side(true)).ok_or("no wall found left of the cut")?;
    let right = wall(&side(false)).ok_or("no wall found right of the cut")?;
    // Both normals pointing +across.
    let orient = |n: Vector3<f64>| if n.x < 0.0 { -n } else { n };
    let (nl, nr) = (
        orient(left.plane.normal.into_inner()),
        orient(right.plane.normal.into_inner()),
    );
    let angle_between_rad = nl.dot(&nr).clamp(-1.0, 1.0).acos();
    if angle_between_rad > MAX_WALL_ANGLE_RAD {
        return Err(format!(
            "the walls either side are {:.1}° apart: no corridor at this cut",
            angle_between_rad.to_degrees()
        ));
    }
    let mean = (nl + nr).normalize();
    // Each wall's point on the across axis (along = 0, z mid-band), and the
    // width along the mean normal between the two planes there.
    let z_mid = 0.5 * (band.0 + band.1);
    let crossing = |w: &WallFit| -> f64 {
        // n·(x, 0, z_mid) = offset → x.
        let n = w.plane.normal.into_inner();
        if n.x.abs() < 1e-6 {
            f64::NAN
        } else {
            (w.plane.offset_m - n.z * z_mid) / n.x
        }
    };
    let (left_m, right_m) = (crossing(&left), crossing(&right));
    let pl = Point3::new(left_m, 0.0, z_mid);
    let pr = Point3::new(right_m, 0.0, z_mid);
    let width_m = mean.dot(&(pl - pr)).abs();
    if !width_m.is_finite() {
        return Err("the walls found are not upright enough to measure a width".into());
    }
    let sigma_m = (left.rms_m.powi(2) / left.points as f64
        + right.rms_m.powi(2) / right.points as f64)
        .sqrt();
    Ok(WidthMeasure {
        width_m,
        left_m,
        right_m,
        sigma_m,
        angle_between_rad,
        left,
        right,
    })
}
