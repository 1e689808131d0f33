//! The extrinsics a drive is reconstructed with, from a result file: its
//! rough pose ("rough") and its result ("calibrated", with the total sigma
//! and the acquisition lidar's range offset when it estimated one).

use std::path::Path;

use super::drive::Candidate;
use crate::geometry::isometry_from_matrix;
use crate::io::result_file::{read_result, ResultFile};
use crate::{Error, Result};

/// The rough and the calibrated candidate of a result file, in that order.
pub fn candidates_from_result(result: &ResultFile, name: &str) -> Result<[Candidate; 2]> {
    let pose = |m: &[[f64; 4]; 4], what: &str| {
        isometry_from_matrix(m)
            .map_err(|e| Error::InvalidInput(format!("{name}: the {what} matrix: {e}")))
    };
    let mut rough = Candidate::new("rough", pose(&result.rough.matrix, "rough")?);
    let mut calibrated = Candidate::new(
        "calibrated",
        pose(&result.positioning_from_acquisition, "result")?,
    );
    // A held axis has no sigma: 0 here, so the notes judge it by the drive's own.
    calibrated.sigma = result
        .sigma_total
        .or(result.sigma)
        .map(|s| s.to_array().map(|v| v.unwrap_or(0.0)));
    if let Some(offsets) = &result.range_offset_m {
        calibrated.acquisition_range_offset_m = offsets.acquisition.value;
        let a = &offsets.acquisition;
        calibrated.acquisition_range_offset_sigma_m = Some(if a.sigma_total > 0.0 {
            a.sigma_total
        } else {
            a.sigma
        });
        // The rough pose carries no correction: the same offset, uncorrected.
        rough.acquisition_range_offset_sigma_m = calibrated.acquisition_range_offset_sigma_m;
    }
    Ok([rough, calibrated])
}

/// `candidates_from_result` of the result file at `path`.
pub fn read_candidates(path: &Path) -> Result<[Candidate; 2]> {
    let result = read_result(path)?;
    candidates_from_result(&result, &path.display().to_string())
}
