//! 3D reconstruction on the move (issue 11): every acquisition scan placed
//! with the positioning lidar's pose interpolated at each beam's own time
//! and an extrinsic, `world_from_positioning(t) · positioning_from_acquisition`,
//! into two voxel grids that keep only moments: a coarse one (`voxel_m`)
//! whose local planes measure how crisp the cloud is (`quality.rs`,
//! `planes.rs`), with each voxel's passes (visits apart in time) kept
//! apart so doubled surfaces can be measured; and a fine one for display
//! and export (one centroid per voxel). Memory is bounded by the voxels
//! touched, not by the scans.
//!
//! `drive.rs` is the entry point the CLI and the GUI call; `sweep.rs`
//! perturbs the extrinsic and the clock offset, `section.rs` cuts the cloud.

pub mod candidates;
pub mod drive;
pub mod export;
pub mod files;
pub mod grid;
pub mod moments;
pub mod planes;
pub mod quality;
pub mod section;
pub mod sweep;

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{Isometry3, Point3};

pub use grid::{key_of, VoxelKey, VoxelMap};
pub use moments::{Spread, VoxelMoments};

use crate::scan::ScanFrame;
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// Beams placed with one pose: the pose is interpolated at the middle
/// beam's time (at 0.1 ms a beam, 4 beams are 0.4 ms: 0.2 mm at 0.5 m/s).
const BEAMS_PER_POSE: usize = 4;

/// How to reconstruct.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReconstructSettings {
    /// Width of the quality voxels (m): a local plane is fitted per voxel,
    /// so it must hold several scan lines (at 1 m/s and 10 Hz they are 0.1 m apart).
    pub voxel_m: f64,
    /// Width of the display / export voxels (m); `None` keeps no display
    /// cloud (the sweeps do not need one).
    pub display_voxel_m: Option<f64>,
    /// The acquisition clock's offset against the trajectory's (s): a beam
    /// stamped `t` is placed with the pose at `t + time_offset_s`.
    pub time_offset_s: f64,
    /// Place each beam at its own time (`ScanFrame::time_increment_s`);
    /// `false` places a whole scan at its stamp.
    pub deskew: bool,
    /// Points in a voxel more than this apart in time (s) belong to different passes.
    pub pass_gap_s: f64,
    /// Ranges outside these limits (m) are left out, on top of the scan's own.
    pub range_limits_m: (f64, f64),
    /// Use every `scan_stride`-th acquisition scan (1: all).
    pub scan_stride: usize,
    /// The acquisition lidar's constant range offset (m; it reports true
    /// range + offset, as the calibration's result file has it): subtracted.
    pub range_offset_m: f64,
}

impl Default for ReconstructSettings {
    fn default() -> Self {
        ReconstructSettings {
            voxel_m: 0.2,
            display_voxel_m: Some(0.03),
            time_offset_s: 0.0,
            deskew: true,
            pass_gap_s: 1.0,
            range_limits_m: (0.0, f64::INFINITY),
            scan_stride: 1,
            range_offset_m: 0.0,
        }
    }
}

impl ReconstructSettings {
    /// Checks the numbers a user can type.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::InvalidInput(what.to_string()));
        if !(self.voxel_m.is_finite() && self.voxel_m >= 0.01) {
            return bad("the quality voxel must be at least 0.01 m");
        }
        if let Some(d) = self.display_voxel_m {
            if !(d.is_finite() && d >= 0.001) {
                return bad("the display voxel must be at least 0.001 m");
            }
        }
        if !self.time_offset_s.is_finite() {
            return bad("the time offset must be a finite number of seconds");
        }
        if !(self.pass_gap_s.is_finite() && self.pass_gap_s > 0.0) {
            return bad("the pass gap must be a positive number of seconds");
        }
        let (lo, hi) = self.range_limits_m;
        if !(lo >= 0.0 && hi > lo) {
            return bad("the range limits must satisfy 0 <= min < max");
        }
        if !(self.range_offset_m.is_finite() && self.range_offset_m.abs() < 1.0) {
            return bad("the range offset must be a finite number of metres under 1 m");
        }
        if self.scan_stride == 0 {
            return bad("the scan stride must be at least 1");
        }
        Ok(())
    }
}

/// One visit of a quality voxel: its points and when it began and ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pass {
    pub start_s: f64,
    pub end_s: f64,
    pub moments: VoxelMoments,
}

/// A quality voxel: all its points, and per pass.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct QualityCell {
    pub all: VoxelMoments,
    pub passes: Vec<Pass>,
}

impl QualityCell {
    fn add(&mut self, p: &Point3<f64>, t_s: f64, gap_s: f64) {
        self.all.add(p);
        match self.passes.last_mut() {
            Some(pass) if (t_s - pass.end_s).abs() <= gap_s => {
                pass.moments.add(p);
                pass.end_s = pass.end_s.max(t_s);
            }
            _ => {
                let mut moments = VoxelMoments::default();
                moments.add(p);
                self.passes.push(Pass {
                    start_s: t_s,
                    end_s: t_s,
                    moments,
                });
            }
        }
    }
}

/// A display voxel: count and sum of its points.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct DisplayCell {
    n: u32,
    sum: [f64; 3],
}

/// One point of the display cloud: a display voxel's centroid (world
/// frame), and the thickness of the quality voxel around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudPoint {
    pub position_m: [f64; 3],
    /// RMS distance to the local plane (m); NaN where the quality voxel is
    /// no surface patch (an edge, a corner, one scan line).
    pub thickness_m: f32,
    /// Points behind the centroid.
    pub n: u32,
}

/// A reconstruction under way.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    settings: ReconstructSettings,
    quality: VoxelMap<QualityCell>,
    display: VoxelMap<DisplayCell>,
    /// Scans with at least one beam placed.
    pub scans_placed: u64,
    /// Scans none of whose beams the trajectory covers.
    pub scans_outside: u64,
    /// Points placed.
    pub points: u64,
}

impl Reconstruction {
    /// An empty reconstruction (settings as given; `validate` them first).
    pub fn new(settings: ReconstructSettings) -> Reconstruction {
        Reconstruction {
            settings,
            quality: VoxelMap::default(),
            display: VoxelMap::default(),
            scans_placed: 0,
            scans_outside: 0,
            points: 0,
        }
    }

    pub fn settings(&self) -> &ReconstructSettings {
        &self.settings
    }

    /// Adds one world point measured at `t_s` (trajectory clock).
    pub fn add_point(&mut self, p: &Point3<f64>, t_s: f64) {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return;
        }
        let xyz = [p.x, p.y, p.z];
        let gap = self.settings.pass_gap_s;
        self.quality
            .entry(key_of(&xyz, self.settings.voxel_m))
            .or_default()
            .add(p, t_s, gap);
        if let Some(size) = self.settings.display_voxel_m {
            let cell = self.display.entry(key_of(&xyz, size)).or_default();
            cell.n = cell.n.saturating_add(1);
            for (s, v) in cell.sum.iter_mut().zip(xyz) {
                *s += v;
            }
        }
        self.points += 1;
    }

    /// Places one acquisition scan (`place_scan`). Returns whether any beam was placed.
    pub fn add_scan(
        &mut self,
        frame: &ScanFrame,
        trajectory: &Trajectory,
        positioning_from_acquisition: &Isometry3<f64>,
    ) -> bool {
        let settings = self.settings;
        let placed = place_scan(
            frame,
            trajectory,
            positioning_from_acquisition,
            &settings,
            &mut |p, t| self.add_point(p, t),
        );
        if placed {
            self.scans_placed += 1;
        } else {
            self.scans_outside += 1;
        }
        placed
    }

    /// The quality voxels.
    pub fn quality_cells(&self) -> impl Iterator<Item = (&VoxelKey, &QualityCell)> {
        self.quality.iter()
    }

    /// The quality voxel at `key`.
    pub fn quality_cell(&self, key: &VoxelKey) -> Option<&QualityCell> {
        self.quality.get(key)
    }

    /// Every quality voxel's moments (all passes together).
    pub fn voxels(&self) -> impl Iterator<Item = (&VoxelKey, &VoxelMoments)> {
        self.quality.iter().map(|(k, c)| (k, &c.all))
    }

    /// The display cloud: one centroid per display voxel, with the
    /// thickness of its quality voxel (empty without display voxels).
    pub fn cloud(&self) -> Vec<CloudPoint> {
        let extent = quality::PATCH_EXTENT * self.settings.voxel_m;
        // One eigen-decomposition per quality voxel, not one per display voxel in it.
        let thickness: VoxelMap<f32> = self
            .quality
            .iter()
            .map(|(k, q)| {
                let t = q
                    .all
                    .spread()
                    .filter(|s| s.is_patch(extent))
                    .map_or(f32::NAN, |s| s.thickness_m() as f32);
                (*k, t)
            })
            .collect();
        self.display
            .values()
            .filter(|c| c.n > 0)
            .map(|c| {
                let p = c.sum.map(|s| s / f64::from(c.n));
                CloudPoint {
                    position_m: p,
                    thickness_m: thickness
                        .get(&key_of(&p, self.settings.voxel_m))
                        .copied()
                        .unwrap_or(f32::NAN),
                    n: c.n,
                }
            })
            .collect()
    }
}

/// Calls `visit` with every valid beam of one acquisition scan as a world
/// point and the trajectory time it was placed at: beam `i`, stamped
/// `stamp + beam_time_offset_s(i)` on the acquisition clock, with the pose
/// at that time plus `time_offset_s`. Returns whether any beam was placed
/// (the trajectory covers it).
pub fn place_scan(
    frame: &ScanFrame,
    trajectory: &Trajectory,
    positioning_from_acquisition: &Isometry3<f64>,
    settings: &ReconstructSettings,
    visit: &mut dyn FnMut(&Point3<f64>, f64),
) -> bool {
    let Some(stamp) = frame.stamp_s.filter(|s| s.is_finite()) else {
        return false;
    };
    let (lo, hi) = settings.range_limits_m;
    let n = frame.ranges_m.len();
    let mut placed = false;
    let mut start = 0;
    while start < n {
        let (end, mid) = if settings.deskew {
            let end = (start + BEAMS_PER_POSE).min(n);
            (end, frame.beam_time_offset_s((start + end - 1) / 2))
        } else {
            (n, 0.0)
        };
        let t = stamp + settings.time_offset_s + mid;
        if let Some(world_from_positioning) = trajectory.world_from_positioning_at(t) {
            let world_from_acquisition = world_from_positioning * positioning_from_acquisition;
            for i in start..end {
                let Some(r) = frame
                    .valid_range_m(i)
                    .filter(|r| *r >= lo && *r <= hi)
                    .map(|r| r - settings.range_offset_m)
                else {
                    continue;
                };
                let b = frame.bearing_rad(i);
                visit(
                    &(world_from_acquisition * Point3::new(r * b.cos(), r * b.sin(), 0.0)),
                    t,
                );
            }
            placed = true;
        }
        start = end;
    }
    placed
}

/// Reconstructs the scans (every `scan_stride`-th), reporting the fraction
/// done and stopping with `Error::Cancelled` when `cancel` is set.
pub fn reconstruct(
    frames: &[ScanFrame],
    trajectory: &Trajectory,
    positioning_from_acquisition: &Isometry3<f64>,
    settings: &ReconstructSettings,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<Reconstruction> {
    settings.validate()?;
    let mut r = Reconstruction::new(*settings);
    let total = frames.len().max(1);
    for (k, frame) in frames.iter().enumerate().step_by(settings.scan_stride) {
        if k % 256 == 0 {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return Err(Error::Cancelled);
            }
            progress(k as f64 / total as f64);
        }
        r.add_scan(frame, trajectory, positioning_from_acquisition);
    }
    progress(1.0);
    Ok(r)
}

#[cfg(test)]
mod tests;
