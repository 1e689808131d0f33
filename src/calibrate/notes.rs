//! Notes added to a refined result: the target squareness check (a second
//! solve with the face angles free) and the next-placement advice.

use nalgebra::Isometry3;

use crate::advise::{next_placement, AdviceSetup};
use crate::pipeline::PlacementAnalysis;
use crate::refine::{sensor_sigma_m, RefineSettings, Refinement};
use crate::scan::SensorRole;

/// With 3+ placements, the face angles the data would pick (one
/// Gauss–Newton step from the square-target solution, `Budget::shape_check`): warns
/// when the target looks out of square by more than the tolerance and 3 sigma.
pub fn squareness(refined: &Refinement, settings: &RefineSettings) -> Vec<String> {
    let Some(shape) = refined.budget.shape_check else {
        return Vec::new();
    };
    ["A|B", "A|C", "B|C"]
        .iter()
        .zip(shape.dihedral_rad.iter().zip(shape.sigma_rad))
        .filter(|(_, (angle, sigma))| {
            let off = (**angle - std::f64::consts::FRAC_PI_2).abs();
            off > settings.face_angle_tolerance_rad && off > 3.0 * sigma
        })
        .map(|(name, (angle, sigma))| {
            format!(
                "target faces {name} seem to meet at {:.2}° ± {:.2}°, not 90°: check the target or solve with --estimate-target-angles",
                angle.to_degrees(),
                sigma.to_degrees()
            )
        })
        .collect()
}

/// Which further placement would shrink the largest bound, in words: the
/// paper's lidar models with this capture's frames and noise, the floor
/// just below the lowest estimated face C.
pub fn advice(
    analyses: &[&PlacementAnalysis],
    refinement: &Refinement,
    settings: &RefineSettings,
) -> Option<String> {
    let first = analyses.first()?;
    let mut setup = AdviceSetup::paper();
    setup.frames = first.positioning.averaged.n_frames.max(1);
    setup.sigma_m = [
        sensor_sigma_m(first, SensorRole::Positioning),
        sensor_sigma_m(first, SensorRole::Acquisition),
    ];
    setup.shape = refinement.shape.is_some();
    let targets: Vec<Isometry3<f64>> = refinement
        .placements
        .iter()
        .map(|d| d.positioning_from_target)
        .collect();
    let lowest = targets
        .iter()
        .map(|t| t.translation.vector.z)
        .fold(f64::INFINITY, f64::min);
    setup.floor_z_m = lowest.is_finite().then_some(lowest - 0.02);
    next_placement(
        &setup,
        &refinement.positioning_from_acquisition,
        &targets,
        settings.mode,
    )
    .ok()?
    .first()
    .map(|a| format!("next placement: {}", a.words))
}

/// Where a systematic source outweighs the statistical uncertainty of an
/// axis by far, which one, and what would shrink it.
pub fn budget_notes(r: &Refinement, mode: crate::refine::RefineMode) -> Vec<String> {
    use crate::refine::{BudgetSource, AXES};
    let Some(noise) = r.budget.line(BudgetSource::RangeNoise) else {
        return Vec::new();
    };
    let noise = noise.per_axis();
    let total = r.budget.total_sigma();
    let mut by_source: Vec<(BudgetSource, Vec<String>)> = Vec::new();
    for axis in 0..6 {
        if !r.estimated[axis] {
            continue;
        }
        let Some(line) = r.budget.dominant_systematic(axis) else {
            continue;
        };
        let share = line.per_axis()[axis];
        if share < 2.0 * noise[axis] || share < 0.5 * total[axis] {
            continue;
        }
        let text = if axis < 3 {
            format!(
                "{} ({:.1} of {:.1} mm)",
                AXES[axis],
                share * 1e3,
                total[axis] * 1e3
            )
        } else {
            format!(
                "{} ({:.2}° of {:.2}°)",
                AXES[axis],
                share.to_degrees(),
                total[axis].to_degrees()
            )
        };
        match by_source.iter_mut().find(|(s, _)| *s == line.source) {
            Some((_, axes)) => axes.push(text),
            None => by_source.push((line.source, vec![text])),
        }
    }
    by_source
        .into_iter()
        .map(|(source, axes)| {
            let remedy = match (source, mode) {
                (BudgetSource::RangeOffset(_), crate::refine::RefineMode::Level) => {
                    "give a measured correction (--range-offset-positioning / --range-offset-acquisition), or estimate the offsets from tilted placements (--mode 6dof --estimate-range-offsets)"
                }
                (BudgetSource::RangeOffset(_), _) => "estimate the offsets (--estimate-range-offsets)",
                (BudgetSource::Level, _) => {
                    "level the positioning lidar carefully (and state it with --level-sigma), or use tilted placements (--mode 6dof)"
                }
                (BudgetSource::TargetAngles, _) => {
                    "measure the target's face angles, or estimate them (--estimate-target-angles) from placements turned well apart"
                }
                (BudgetSource::HeldZ, _) => "measure z (--z) or use tilted placements (--mode 6dof)",
                (BudgetSource::RangeNoise, _) => "record more frames or placements",
            };
            format!(
                "the uncertainty of {} comes mostly from the {}: {remedy}",
                axes.join(", "),
                source.name()
            )
        })
        .collect()
}

/// Per capture and lidar, the beams the averaging dropped (bimodal, mixed
/// pixels, edge footprints), when any were.
pub fn beam_notes(names: &[String], analyses: &[&PlacementAnalysis]) -> Vec<String> {
    let mut out = Vec::new();
    for (name, a) in names.iter().zip(analyses) {
        for (lidar, view) in [
            ("positioning", &a.positioning),
            ("acquisition", &a.acquisition),
        ] {
            if let Some(summary) = view.averaged.counts.summary() {
                out.push(format!("{name}, {lidar} lidar: {summary}"));
            }
        }
    }
    out
}
