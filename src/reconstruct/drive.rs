//! The one entry point for checking an extrinsic on a drive: the CLI's
//! `reconstruct` and the GUI's drive window both call `analyse_drive`.
//! It estimates the acquisition clock's offset (if asked) with the last
//! candidate (the calibrated extrinsic), reconstructs every candidate with
//! it, finds planes, sweeps the last candidate's axes and cuts a section.

use std::sync::atomic::AtomicBool;

use nalgebra::Isometry3;

use super::planes::{find_planes, FoundPlane, PlaneSettings};
use super::quality::{crispness, Crispness, MIN_VOXEL_POINTS};
use super::section::{
    corridor_width, cut_along_trajectory, section_points, Cut, SectionPoint, WidthMeasure,
};
use super::sweep::{estimate_time_offset, perturbation_curves, Curve, SweepInput, SweepSteps};
use super::{reconstruct, CloudPoint, ReconstructSettings};
use crate::scan::Scan;
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// A drive: the acquisition lidar's scans and the positioning lidar's trajectory.
#[derive(Debug, Clone)]
pub struct DriveData {
    pub acquisition: Scan,
    pub trajectory: Trajectory,
    /// Where the trajectory came from, in words ("trajectory.tum", "ICP on the positioning scans").
    pub trajectory_source: String,
}

/// An extrinsic to reconstruct with.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// "rough", "calibrated", ...
    pub label: String,
    pub positioning_from_acquisition: Isometry3<f64>,
    /// The calibration's total 1σ per axis (x, y, z m; roll, pitch, yaw rad), if it gave one.
    pub sigma: Option<[f64; 6]>,
    /// The acquisition lidar's range offset to correct (m; 0 when not estimated).
    pub acquisition_range_offset_m: f64,
    /// Its total 1σ (m): estimated, or the prior the calibration assumed;
    /// `None` when the result file does not say.
    pub acquisition_range_offset_sigma_m: Option<f64>,
}

impl Candidate {
    /// A candidate with no sigma and no range offset.
    pub fn new(label: &str, positioning_from_acquisition: Isometry3<f64>) -> Candidate {
        Candidate {
            label: label.to_string(),
            positioning_from_acquisition,
            sigma: None,
            acquisition_range_offset_m: 0.0,
            acquisition_range_offset_sigma_m: None,
        }
    }

    fn settings(&self, base: &ReconstructSettings) -> ReconstructSettings {
        ReconstructSettings {
            range_offset_m: self.acquisition_range_offset_m,
            ..*base
        }
    }
}

/// A section to cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionRequest {
    /// Distance along the trajectory's path (m).
    pub distance_m: f64,
    pub half_width_m: f64,
}

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSettings {
    pub reconstruct: ReconstructSettings,
    pub planes: PlaneSettings,
    /// Estimate the clock offset over ± this many seconds (then used for all candidates).
    pub time_offset_range_s: Option<f64>,
    /// Perturbation curves of the last candidate.
    pub curves: Option<SweepSteps>,
    /// Every how many scans the sweeps use (they run many reconstructions).
    pub sweep_stride: usize,
    pub section: Option<SectionRequest>,
}

impl Default for DriveSettings {
    fn default() -> Self {
        DriveSettings {
            reconstruct: ReconstructSettings::default(),
            planes: PlaneSettings::default(),
            time_offset_range_s: None,
            curves: None,
            sweep_stride: 1,
            section: None,
        }
    }
}

/// A section and the width measured in it.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionReport {
    pub cut: Cut,
    pub points: Vec<SectionPoint>,
    pub width: std::result::Result<WidthMeasure, String>,
    /// The width's systematic 1σ (m): both walls are measured by the
    /// acquisition lidar, so its range offset counts twice (2σ of the
    /// offset); `None` when the calibration does not say how well it knows it.
    pub systematic_m: Option<f64>,
}

impl SectionReport {
    /// The width's total 1σ (m): statistical and systematic combined (GUM);
    /// `None` without a width or without the systematic part.
    pub fn total_sigma_m(&self) -> Option<f64> {
        let w = self.width.as_ref().ok()?;
        Some(w.sigma_m.hypot(self.systematic_m?))
    }

    /// The width in words, in mm: value, statistical and systematic 1σ.
    pub fn describe(&self) -> String {
        match &self.width {
            Ok(w) => {
                let sys = match (self.systematic_m, self.total_sigma_m()) {
                    (Some(s), Some(t)) => format!(
                        " ± {:.1} (the acquisition lidar's range offset, twice) = ± {:.1} mm total",
                        s * 1e3,
                        t * 1e3
                    ),
                    _ => {
                        " (the range offset's uncertainty is not in the result file: add it)".into()
                    }
                };
                format!(
                    "width {:.1} ± {:.1} mm (statistical){sys}; walls {:.2}° apart",
                    w.width_m * 1e3,
                    w.sigma_m * 1e3,
                    w.angle_between_rad.to_degrees()
                )
            }
            Err(e) => e.clone(),
        }
    }
}

/// One candidate's reconstruction.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateReport {
    pub candidate: Candidate,
    pub scans_placed: u64,
    pub scans_outside: u64,
    pub points: u64,
    pub crispness: Option<Crispness>,
    pub planes: Vec<FoundPlane>,
    pub cloud: Vec<CloudPoint>,
    /// Empty unless asked (and only for the last candidate).
    pub curves: Vec<Curve>,
    pub section: Option<SectionReport>,
}

/// Everything `analyse_drive` found.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveReport {
    pub candidates: Vec<CandidateReport>,
    /// The clock offset used for every candidate (s).
    pub time_offset_s: f64,
    /// The offset's sweep, when it was estimated (deltas from the settings' offset).
    pub time_offset_curve: Option<Curve>,
    /// What a user should read: coverage, clock offset, curves that
    /// disagree with the calibration or do not determine an axis.
    pub notes: Vec<String>,
}

/// Reconstructs the drive with each candidate (see the module doc).
/// `progress` gets a stage in words and the fraction of it done.
pub fn analyse_drive(
    data: &DriveData,
    candidates: &[Candidate],
    settings: &DriveSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<DriveReport> {
    settings.reconstruct.validate()?;
    let Some(last) = candidates.last() else {
        return Err(Error::InvalidInput(
            "reconstruct needs at least one extrinsic".into(),
        ));
    };
    let frames = &data.acquisition.frames;
    let mut notes = Vec::new();
    let mut recon = settings.reconstruct;
    let mut sweep_settings = recon;
    sweep_settings.scan_stride = settings.sweep_stride.max(1);
    let mut time_offset_curve = None;
    if let Some(range_s) = settings.time_offset_range_s {
        let input = SweepInput {
            frames,
            trajectory: &data.trajectory,
            positioning_from_acquisition: last.positioning_from_acquisition,
            settings: last.settings(&sweep_settings),
        };
        let curve = estimate_time_offset(&input, range_s, 11, cancel, &|f| {
            progress("estimating the clock offset", f)
        })?;
        match curve.fit {
            // Driving straight, a clock offset and an error of x move the
            // points alike: without turns the minimum is x's, not the clock's.
            Some(fit) if heading_range_rad(&data.trajectory) < MIN_TURN_FOR_CLOCK_RAD => {
                notes.push(format!(
                    "the clock offset was not applied ({:+.1} ms used): the drive turns through \
                     only {:.0}°, and without turns a clock offset cannot be told from an error \
                     of x (the sweep's minimum was {:+.1} ms); estimate it on a drive with turns",
                    recon.time_offset_s * 1e3,
                    heading_range_rad(&data.trajectory).to_degrees(),
                    (recon.time_offset_s + fit.minimum_at) * 1e3
                ));
            }
            Some(fit) => {
                recon.time_offset_s += fit.minimum_at;
                notes.push(format!(
                    "clock offset estimated: the acquisition stamps {:+.1} ms against the \
                     trajectory's (± {:.1} ms from the curvature, points taken as independent: \
                     a lower bound; simulated drives land within 3 ms)",
                    recon.time_offset_s * 1e3,
                    fit.sigma * 1e3
                ));
                // Driving straight, a clock offset moves every point along the
                // heading as an error of x does: only turns tell them apart.
                let speed = mean_speed_mps(&data.trajectory);
                if let (Some(s), true) = (last.sigma, speed > 0.05) {
                    if s[0] > 0.0 {
                        notes.push(format!(
                            "the clock offset trades off against x at this drive's {:.2} m/s: the \
                             calibration's σx {:.1} mm is {:.0} ms of offset on a straight run; \
                             trust the offset only as far as the drive turns",
                            speed,
                            s[0] * 1e3,
                            s[0] / speed * 1e3
                        ));
                    }
                }
            }
            None => notes.push(format!(
                "the clock offset could not be estimated (no clear minimum within ±{:.0} ms); \
                 {:+.1} ms used",
                range_s * 1e3,
                recon.time_offset_s * 1e3
            )),
        }
        time_offset_curve = Some(curve);
    }
    sweep_settings.time_offset_s = recon.time_offset_s;
    let mut planes = settings.planes;
    if planes.viewpoint.is_none() {
        planes.viewpoint = Some(mean_position(&data.trajectory));
    }
    let mut reports = Vec::new();
    for (k, candidate) in candidates.iter().enumerate() {
        let stage = format!("reconstructing with the {} extrinsic", candidate.label);
        let own = candidate.settings(&recon);
        let r = reconstruct(
            frames,
            &data.trajectory,
            &candidate.positioning_from_acquisition,
            &own,
            cancel,
            &mut |f| progress(&stage, f),
        )?;
        let is_last = k + 1 == candidates.len();
        let curves = match (&settings.curves, is_last) {
            (Some(steps), true) => {
                let input = SweepInput {
                    frames,
                    trajectory: &data.trajectory,
                    positioning_from_acquisition: candidate.positioning_from_acquisition,
                    settings: candidate.settings(&sweep_settings),
                };
                perturbation_curves(&input, steps, cancel, &|f| {
                    progress("perturbing each axis", f)
                })?
            }
            _ => Vec::new(),
        };
        let section = settings
            .section
            .and_then(|req| cut_section(data, candidate, &recon, &req));
        reports.push(CandidateReport {
            candidate: candidate.clone(),
            scans_placed: r.scans_placed,
            scans_outside: r.scans_outside,
            points: r.points,
            crispness: crispness(&r, MIN_VOXEL_POINTS),
            planes: find_planes(&r, &planes),
            cloud: r.cloud(),
            curves,
            section,
        });
    }
    notes.extend(coverage_notes(&reports, frames.len()));
    notes.extend(curve_notes(reports.last()));
    Ok(DriveReport {
        candidates: reports,
        time_offset_s: recon.time_offset_s,
        time_offset_curve,
        notes,
    })
}

/// The section `req` asks for, through the drive reconstructed with
/// `candidate` (its range offset applied), and the width measured in it.
pub fn cut_section(
    data: &DriveData,
    candidate: &Candidate,
    settings: &ReconstructSettings,
    req: &SectionRequest,
) -> Option<SectionReport> {
    let cut = cut_along_trajectory(&data.trajectory, req.distance_m, req.half_width_m)?;
    let points = section_points(
        &data.acquisition.frames,
        &data.trajectory,
        &candidate.positioning_from_acquisition,
        &candidate.settings(settings),
        &cut,
    );
    let width = corridor_width(&points);
    Some(SectionReport {
        cut,
        points,
        width,
        systematic_m: candidate.acquisition_range_offset_sigma_m.map(|s| 2.0 * s),
    })
}

/// The mean position of the trajectory's poses (m).
fn mean_position(trajectory: &Trajectory) -> [f64; 3] {
    let n = trajectory.len().max(1) as f64;
    let sum = trajectory
        .poses()
        .iter()
        .fold(nalgebra::Vector3::zeros(), |acc, p| {
            acc + p.translation.vector
        });
    let m = sum / n;
    [m.x, m.y, m.z]
}

/// The clock offset is applied only when the drive's heading spans at least this (45°).
pub const MIN_TURN_FOR_CLOCK_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// How far the positioning lidar's heading ranges over the drive (rad,
/// unwrapped: a full loop is 2π).
pub fn heading_range_rad(trajectory: &Trajectory) -> f64 {
    let yaw = |p: &nalgebra::Isometry3<f64>| {
        let x = p.rotation * nalgebra::Vector3::x();
        x.y.atan2(x.x)
    };
    let mut poses = trajectory.poses().iter();
    let Some(first) = poses.next() else {
        return 0.0;
    };
    let (mut last, mut unwrapped) = (yaw(first), 0.0_f64);
    let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
    for p in poses {
        let y = yaw(p);
        let mut d = y - last;
        d -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
        unwrapped += d;
        last = y;
        lo = lo.min(unwrapped);
        hi = hi.max(unwrapped);
    }
    hi - lo
}

/// The mean speed along the trajectory (m/s).
pub fn mean_speed_mps(trajectory: &Trajectory) -> f64 {
    let (t0, t1) = trajectory.span_s();
    let length = super::section::trajectory_length_m(trajectory);
    if t1 > t0 {
        length / (t1 - t0)
    } else {
        0.0
    }
}

fn coverage_notes(reports: &[CandidateReport], scans: usize) -> Vec<String> {
    let mut notes = Vec::new();
    if let Some(r) = reports.first() {
        if r.scans_outside > 0 {
            notes.push(format!(
                "{} of {} acquisition scans fall outside the trajectory and were left out",
                r.scans_outside, scans
            ));
        }
    }
    if let [first, .., last] = reports {
        if let (Some(a), Some(b)) = (&first.crispness, &last.crispness) {
            let verdict = if b.median_thickness_m < 0.9 * a.median_thickness_m {
                "crisper than"
            } else if b.median_thickness_m > 1.1 * a.median_thickness_m {
                "LESS crisp than"
            } else {
                "about as crisp as"
            };
            notes.push(format!(
                "the {} extrinsic is {verdict} the {}: median local thickness {:.1} mm against {:.1} mm",
                last.candidate.label,
                first.candidate.label,
                b.median_thickness_m * 1e3,
                a.median_thickness_m * 1e3
            ));
        }
    }
    notes
}

/// Curves that do not determine their axis, or whose minimum disagrees
/// with the candidate by more than three of its sigmas combined.
fn curve_notes(report: Option<&CandidateReport>) -> Vec<String> {
    let Some(report) = report else {
        return Vec::new();
    };
    let mut notes = Vec::new();
    for (k, curve) in report.curves.iter().enumerate() {
        let (unit, scale) = if curve.axis.is_rotation() {
            ("°", 180.0 / std::f64::consts::PI)
        } else {
            ("mm", 1e3)
        };
        let Some(fit) = curve.fit else {
            notes.push(format!(
                "{}: no minimum within the swept range; this drive does not determine it (held)",
                curve.axis.name()
            ));
            continue;
        };
        let calib = report.candidate.sigma.map_or(0.0, |s| s[k]);
        let combined = (fit.sigma.powi(2) + calib.powi(2)).sqrt();
        if fit.minimum_at.abs() > 3.0 * combined {
            notes.push(format!(
                "{}: the drive is crispest {:+.2} {unit} from the {} extrinsic, more than 3σ \
                 (σ drive {:.2} {unit}, σ calibration {:.2} {unit}): check the calibration",
                curve.axis.name(),
                fit.minimum_at * scale,
                report.candidate.label,
                fit.sigma * scale,
                calib * scale
            ));
        }
    }
    notes
}
