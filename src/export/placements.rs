//! The captures behind a result, as the point-cloud and report exports use
//! them: each lidar's averaged scan points and the five faces' points.

use std::path::{Path, PathBuf};

use nalgebra::Point2;

use crate::assign::Assignment;
use crate::io::result_file::ResultFile;
use crate::pipeline::{face_points_from_assignment, PlacementAnalysis};
use crate::scan::{AveragedScan, Capture, ScanPoint};
use crate::solve::FacePoints;
use crate::{Error, Result};

/// One placement's points, in each lidar's own scan plane (m).
#[derive(Debug, Clone, PartialEq)]
pub struct ExportPlacement {
    /// 1-based number in the result's `inputs.captures` order.
    pub number: usize,
    /// The capture's name (its directory as recorded in the result).
    pub name: String,
    /// Every valid averaged beam of the positioning lidar.
    pub positioning: Vec<Point2<f64>>,
    /// Every valid averaged beam of the acquisition lidar.
    pub acquisition: Vec<Point2<f64>>,
    /// The points of H_A, H_B (positioning) and L_A, L_B, L_C (acquisition).
    pub faces: FacePoints,
}

impl ExportPlacement {
    /// From a loaded capture and its assignment: each beam averaged over the
    /// frames, `range_corrections_m` (`[positioning, acquisition]`, the
    /// known corrections the solve subtracted) applied, the faces selected
    /// by the assignment's bearing windows (as the pipeline does).
    pub fn from_capture(
        number: usize,
        name: impl Into<String>,
        capture: &Capture,
        assignment: &Assignment,
        range_corrections_m: [f64; 2],
    ) -> Self {
        let corrected = |scan, offset: f64| -> Vec<ScanPoint> {
            let mut points = AveragedScan::from_scan(scan).points();
            if offset != 0.0 {
                for p in &mut points {
                    let r = p.range_m - offset;
                    p.xy = Point2::new(r * p.bearing_rad.cos(), r * p.bearing_rad.sin());
                    p.range_m = r;
                }
            }
            points
        };
        let positioning = corrected(&capture.positioning, range_corrections_m[0]);
        let acquisition = corrected(&capture.acquisition, range_corrections_m[1]);
        let faces = face_points_from_assignment(&positioning, &acquisition, assignment);
        ExportPlacement {
            number,
            name: name.into(),
            positioning: positioning.iter().map(|p| p.xy).collect(),
            acquisition: acquisition.iter().map(|p| p.xy).collect(),
            faces,
        }
    }

    /// From an analysis the GUI already holds (no averaging again).
    pub fn from_analysis(number: usize, name: impl Into<String>, a: &PlacementAnalysis) -> Self {
        ExportPlacement {
            number,
            name: name.into(),
            positioning: a.positioning.points.iter().map(|p| p.xy).collect(),
            acquisition: a.acquisition.points.iter().map(|p| p.xy).collect(),
            faces: a.face_points.clone(),
        }
    }
}

/// The placements that could be loaded, and why the others could not.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExportPlacements {
    pub placements: Vec<ExportPlacement>,
    /// One line per capture that could not be used, naming its directory.
    pub missing: Vec<String>,
}

impl ExportPlacements {
    /// Already loaded placements (the GUI's).
    pub fn new(placements: Vec<ExportPlacement>) -> Self {
        ExportPlacements {
            placements,
            missing: Vec::new(),
        }
    }

    /// Loads the result's `inputs.captures` from disk: a relative path is
    /// tried as recorded, then relative to `base` (the result file's
    /// directory). Each capture's assignment is the one recorded in
    /// `result.placements`, else its `assignment.json`. Never fails: what
    /// cannot be loaded is named in `missing`.
    pub fn load(result: &ResultFile, base: Option<&Path>) -> Self {
        let corrections = given_corrections(result);
        let mut out = ExportPlacements::default();
        for (k, name) in result.inputs.captures.iter().enumerate() {
            let dir = resolve(name, base);
            let loaded = match crate::io::load_capture_dir(&dir) {
                Ok(l) => l,
                Err(e) => {
                    out.missing.push(e.to_string());
                    continue;
                }
            };
            let recorded = result
                .placements
                .iter()
                .find(|p| p.capture.as_deref() == Some(name.as_str()))
                .map(|p| p.assignment);
            let Some(assignment) = recorded.or(loaded.assignment) else {
                out.missing.push(format!(
                    "{}: no assignment recorded in the result and no assignment.json",
                    dir.display()
                ));
                continue;
            };
            out.placements.push(ExportPlacement::from_capture(
                k + 1,
                name.clone(),
                &loaded.capture,
                &assignment,
                corrections,
            ));
        }
        out
    }

    /// The placements, or an error naming what is missing (for the point
    /// clouds, which must not silently leave a placement out).
    pub fn usable(&self) -> Result<&[ExportPlacement]> {
        if let Some(first) = self.missing.first() {
            let more = match self.missing.len() {
                1 => String::new(),
                n => format!(" (and {} more)", n - 1),
            };
            return Err(Error::InvalidInput(format!(
                "the point cloud needs every capture: {first}{more}"
            )));
        }
        if self.placements.is_empty() {
            return Err(Error::InvalidInput(
                "the point cloud needs the captures: the result lists none".into(),
            ));
        }
        Ok(&self.placements)
    }
}

/// The range corrections the solve subtracted (`source == "given"`).
pub fn given_corrections(result: &ResultFile) -> [f64; 2] {
    match &result.range_offset_m {
        Some(r) => [&r.positioning, &r.acquisition].map(|o| {
            if o.source == "given" && o.value.is_finite() {
                o.value
            } else {
                0.0
            }
        }),
        None => [0.0, 0.0],
    }
}

fn resolve(name: &str, base: Option<&Path>) -> PathBuf {
    let path = PathBuf::from(name);
    if path.is_absolute() || path.exists() {
        return path;
    }
    match base {
        Some(b) if b.join(&path).exists() => b.join(&path),
        _ => path,
    }
}
