//! The joint refinement in the result file: its pose replaces the closed
//! form's, with its uncertainty and per-placement diagnostics (level mode),
//! or it is the whole result (6-DoF mode, no closed form).

use std::path::Path;

use nalgebra::Isometry3;

use super::result_file::{
    pooled_coplanarity, result_file, CoplanarityRecord, PoseRecord, RefinedPlacementRecord,
    RefinementRecord, ResultFile, SigmaRecord,
};
use crate::geometry::matrix_from_isometry;
use crate::pipeline::{Calibration, PipelineSettings, PlacementOutcome};
use crate::solve::Coplanarity;

/// Replaces the pose of a closed-form result file by the joint refinement's
/// and adds its uncertainty. `used` maps refinement placement `k` to its
/// index in `result.placements`; `excluded` are 1-based placement numbers.
pub fn with_refinement(
    mut result: ResultFile,
    calibration: &Calibration,
    refinement: &crate::refine::Refinement,
    used: &[usize],
    excluded: &[usize],
) -> ResultFile {
    use crate::refine::AXES;
    let m = refinement.positioning_from_acquisition;
    let pose = PoseRecord::new(&m);
    let rough = crate::geometry::isometry_from_matrix(&result.rough.matrix).unwrap_or(m);
    let used_outcomes: Vec<PlacementOutcome> = used
        .iter()
        .filter_map(|&i| calibration.placements.get(i).cloned())
        .collect();
    result.f_cop_m = CoplanarityRecord {
        before: pooled_coplanarity(&used_outcomes, &rough),
        after: pooled_coplanarity(&used_outcomes, &m),
    };
    result.positioning_from_acquisition = pose.matrix;
    result.xyz = pose.xyz;
    result.rpy = pose.rpy;
    result.quaternion_xyzw = pose.quaternion_xyzw;
    result.compensation = matrix_from_isometry(&(m * rough.inverse()));
    result.estimator = "joint refinement (range residuals of every assigned beam, Cauchy loss), seeded by the closed form".into();
    result.sigma = Some(SigmaRecord::from_array(refinement.sigma));
    for (k, &i) in used.iter().enumerate() {
        if let (Some(record), Some(d)) =
            (result.placements.get_mut(i), refinement.placements.get(k))
        {
            record.refined = Some(refined_record(d));
        }
    }
    let axes = |want: bool| -> Vec<String> {
        (0..6)
            .filter(|&i| refinement.estimated[i] == want)
            .map(|i| AXES[i].to_string())
            .collect()
    };
    let cov = refinement.covariance;
    result.refinement = Some(RefinementRecord {
        mode: refinement.mode,
        estimated: axes(true),
        held: axes(false),
        covariance: std::array::from_fn(|r| std::array::from_fn(|c| cov[(r, c)])),
        strongest_correlation: refinement
            .strongest_correlation
            .map(|(i, j, r)| (AXES[i].to_string(), AXES[j].to_string(), r)),
        condition_number: refinement.observability.condition_number,
        weakest_direction: crate::refine::direction_words(
            &refinement.observability.weakest_direction,
        ),
        residual_scale: refinement.residual_scale,
        iterations: refinement.report.iterations,
        converged: refinement.report.converged,
        target_angles_rad: refinement
            .shape
            .map(|sh| std::array::from_fn(|k| [sh.dihedral_rad[k], sh.sigma_rad[k]])),
        notes: refinement.notes.clone(),
        excluded: excluded.to_vec(),
        placements: refinement.placements.iter().map(refined_record).collect(),
    });
    result
}

fn refined_record(d: &crate::refine::PlacementDiagnostics) -> RefinedPlacementRecord {
    RefinedPlacementRecord {
        observations: d.observations,
        residual_rms_m: d.residual_rms_m,
        normalized_rms: d.normalized_rms,
        f_cop_m: d.f_cop_m,
        outlier: d.outlier,
        positioning_from_target: matrix_from_isometry(&d.positioning_from_target),
    }
}

/// The result file of a 6-DoF refinement (no closed form per placement:
/// tilted targets break its level assumption). `f_cop` is measured against
/// the refined target faces.
pub fn result_file_full(
    analyses: &[(&Path, &crate::pipeline::PlacementAnalysis)],
    refinement: &crate::refine::Refinement,
    rough: &Isometry3<f64>,
    rough_file: Option<&Path>,
    settings: &PipelineSettings,
    excluded: &[usize],
) -> ResultFile {
    let list: Vec<&crate::pipeline::PlacementAnalysis> = analyses.iter().map(|(_, a)| *a).collect();
    let cop = |m: &Isometry3<f64>| {
        let v = crate::refine::f_cop_against_refined_target(&list, refinement, m);
        Coplanarity {
            a: v[0],
            b: v[1],
            c: v[2],
            all: v[3],
        }
    };
    let empty = Calibration {
        placements: Vec::new(),
        combined: crate::solve::CombinedPose {
            positioning_from_acquisition: refinement.positioning_from_acquisition,
            xyz_std_m: [0.0; 3],
            rpy_std_rad: [0.0; 3],
            n: 0,
        },
    };
    let mut result = result_file(&empty, rough, rough_file, settings);
    result = with_refinement(result, &empty, refinement, &[], excluded);
    result.f_cop_m = CoplanarityRecord {
        before: cop(rough),
        after: cop(&refinement.positioning_from_acquisition),
    };
    result.z_source = "estimated".into();
    result.combination = format!(
        "joint 6-DoF refinement over {} tilted placements",
        analyses.len()
    );
    result.inputs.captures = analyses
        .iter()
        .map(|(p, _)| p.display().to_string())
        .collect();
    result.estimator = "joint 6-DoF refinement (range residuals of every assigned beam, Cauchy loss), seeded by the rough pose and the acquisition lidar's closed form".into();
    result
}
