//! The joint refinement over the used captures: started on a worker thread
//! whenever its inputs change (a solve, a "use in solve" toggle, a removed
//! capture), and its reply. In 6-DoF mode (tilted targets) it runs on the
//! loaded and assigned captures, without the closed form.

use std::path::PathBuf;
use std::sync::Arc;

use super::app::CalibApp;
use super::command::CaptureId;
use super::export::solved_outcomes;
use super::state::{Joint, JointResult};
use super::worker::Reply;
use crate::assign::Assignment;
use crate::io::capture_dir::LoadedCapture;
use crate::pipeline::{analyse_capture, combine, PipelineSettings, PlacementOutcome};
use crate::refine::{refine, RefineMode, RefineSettings};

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
        calibration: Some(calibration),
        analyses: Vec::new(),
        refinement,
    })
}

/// The 6-DoF refinement seeded by the rough pose, as `dual-lidar-calib solve
/// --mode 6dof` does it: each capture analysed with the relaxed assignment
/// tolerances of tilted faces, no closed form.
pub fn refine_joint_full(
    captures: Vec<(Arc<LoadedCapture>, Assignment)>,
    rough: &nalgebra::Isometry3<f64>,
    settings: &PipelineSettings,
) -> Result<JointResult, String> {
    let mut relaxed = *settings;
    // Tilted faces: the positioning corner is not square, C not horizontal.
    relaxed.assign.corner_angle_tolerance_rad = 40f64.to_radians();
    relaxed.assign.horizontal_tolerance_rad = 45f64.to_radians();
    let mut analyses: Vec<(PathBuf, _)> = Vec::new();
    for (loaded, assignment) in captures {
        let analysis = analyse_capture(&loaded.capture, Some(&assignment), rough, &relaxed)
            .map_err(|e| format!("{}: {e}", loaded.dir.display()))?;
        analyses.push((loaded.dir.clone(), analysis));
    }
    let list: Vec<_> = analyses.iter().map(|(_, a)| a).collect();
    let refinement = refine(
        &list,
        &[],
        rough,
        rough,
        &RefineSettings {
            mode: RefineMode::Full6Dof,
            z: settings.solve.z,
            ..RefineSettings::default()
        },
    )
    .map_err(|e| format!("joint 6-DoF refinement: {e}"))?;
    Ok(JointResult {
        calibration: None,
        analyses,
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
        let mode = self.state.settings.mode;
        if let Some(j) = &self.state.joint {
            if j.mode == mode && j.inputs == inputs && j.excluded == excluded {
                return;
            }
        }
        let Some(rough) = self.state.rough else {
            return;
        };
        let outcomes = solved_outcomes(&self.state);
        let captures: Vec<_> = inputs
            .iter()
            .filter_map(|(id, _)| {
                let c = self.state.capture(*id)?;
                Some((c.loaded.clone()?, c.joint_assignment()?))
            })
            .collect();
        let settings = self.state.pipeline_settings(None);
        self.state.refine_generation += 1;
        self.state.refining = true;
        let generation = self.state.refine_generation;
        self.worker.run(move |_| Reply::Refined {
            generation,
            mode,
            result: match mode {
                RefineMode::Level => refine_joint(outcomes, &rough, &settings),
                RefineMode::Full6Dof => refine_joint_full(captures, &rough, &settings),
            }
            .map(Arc::new),
            inputs,
            excluded,
        });
    }

    /// In 6-DoF mode the inputs also change with loading and assignment
    /// edits: checked every frame while no refinement runs.
    pub(super) fn poll_joint(&mut self) {
        if self.state.settings.mode == RefineMode::Full6Dof && !self.state.refining {
            self.refresh_joint();
        }
    }

    pub(super) fn refined(
        &mut self,
        generation: u64,
        mode: RefineMode,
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
            mode,
            inputs,
            excluded,
            result,
        });
        // Inputs may have changed while it ran.
        self.refresh_joint();
    }
}
