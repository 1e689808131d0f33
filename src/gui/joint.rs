//! The joint refinement over the used captures: started on a worker thread
//! whenever its inputs change (a solve, a "use in solve" toggle, a removed
//! capture), and its reply.

use std::sync::Arc;

use super::app::CalibApp;
use super::command::CaptureId;
use super::export::solved_outcomes;
use super::state::{Joint, JointResult};
use super::worker::Reply;
use crate::pipeline::{combine, PipelineSettings, PlacementOutcome};
use crate::refine::{refine, RefineSettings};

/// The closed form over the outcomes, then the joint refinement seeded by
/// its mean, as `dual-lidar-calib solve` does it.
pub fn refine_joint(
    outcomes: Vec<PlacementOutcome>,
    rough: &nalgebra::Isometry3<f64>,
    settings: &PipelineSettings,
) -> Result<JointResult, String> {
    let calibration = combine(outcomes).map_err(|e| e.to_string())?;
    let analyses: Vec<_> = calibration.placements.iter().map(|p| &p.analysis).collect();
    let solutions: Vec<_> = calibration.placements.iter().map(|p| &p.solution).collect();
    let refinement = refine(
        &analyses,
        &solutions,
        &calibration.combined.positioning_from_acquisition,
        rough,
        &RefineSettings {
            z: settings.solve.z,
            ..RefineSettings::default()
        },
    )
    .map_err(|e| format!("joint refinement: {e}"))?;
    Ok(JointResult {
        calibration,
        refinement,
    })
}

impl CalibApp {
    /// Runs the joint refinement again if its inputs changed and no capture
    /// is still being solved.
    pub(super) fn refresh_joint(&mut self) {
        if self.state.captures.iter().any(|c| c.solving) {
            return;
        }
        let inputs = self.state.joint_inputs();
        let excluded = self.state.excluded_numbers();
        if inputs.is_empty() {
            self.state.joint = None;
            self.state.refining = false;
            self.state.refine_generation += 1;
            return;
        }
        if let Some(j) = &self.state.joint {
            if j.inputs == inputs && j.excluded == excluded {
                return;
            }
        }
        let Some(rough) = self.state.rough else {
            return;
        };
        let outcomes = solved_outcomes(&self.state);
        let settings = self.state.pipeline_settings(None);
        self.state.refine_generation += 1;
        self.state.refining = true;
        let generation = self.state.refine_generation;
        self.worker.run(move |_| Reply::Refined {
            generation,
            result: refine_joint(outcomes, &rough, &settings).map(Arc::new),
            inputs,
            excluded,
        });
    }

    pub(super) fn refined(
        &mut self,
        generation: u64,
        inputs: Vec<(CaptureId, u64)>,
        excluded: Vec<usize>,
        result: Result<Arc<JointResult>, String>,
    ) {
        if generation != self.state.refine_generation {
            return;
        }
        self.state.refining = false;
        match &result {
            Ok(j) => {
                let n = j.refinement.placements.len();
                self.state.unsaved_result = true;
                self.state
                    .info(format!("joint refinement over {n} placement(s) done"));
            }
            Err(e) => self.state.error(e.clone()),
        }
        self.state.joint = Some(Joint {
            inputs,
            excluded,
            result,
        });
        // Inputs may have changed while it ran.
        self.refresh_joint();
    }
}
