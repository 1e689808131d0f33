//! The joint refinement over the used captures: started on a worker thread
//! whenever its inputs change (a solve, a "use in solve" toggle, a removed
//! capture), and its reply. In 6-DoF mode (tilted targets) it runs on the
//! loaded and assigned captures, without the closed form.

use std::path::PathBuf;
use std::sync::Arc;

use super::app::CalibApp;
use super::command::CaptureId;
use super::state::{AssignmentOrigin, CaptureEntry, Joint, JointResult};
use super::worker::Reply;
use crate::assign::Assignment;
use crate::calibrate::{calibrate, CalibrationInput, CalibrationSettings};
use crate::io::capture_dir::LoadedCapture;
use crate::pipeline::AssignmentSource;
use crate::refine::RefineMode;

/// One used capture as the joint solve takes it.
pub struct JointItem {
    pub loaded: Arc<LoadedCapture>,
    pub assignment: Assignment,
    pub source: AssignmentSource,
    pub forced_root: Option<usize>,
}

impl JointItem {
    /// The capture with the assignment the joint solve uses in `mode`.
    pub fn of(c: &CaptureEntry, mode: RefineMode) -> Option<JointItem> {
        let loaded = c.loaded.clone()?;
        let (assignment, source) = match mode {
            RefineMode::Level => {
                let s = c.solution()?;
                (s.analysis.assignment, s.analysis.assignment_source)
            }
            RefineMode::Full6Dof => (
                c.joint_assignment()?,
                if c.origin == AssignmentOrigin::Auto {
                    AssignmentSource::Auto
                } else {
                    AssignmentSource::Given
                },
            ),
        };
        Some(JointItem {
            loaded,
            assignment,
            source,
            forced_root: c.forced_root,
        })
    }
}

/// The core's one calibration entry point over the used captures, as
/// `dual-lidar-calib solve` calls it: closed form, joint refinement, checks,
/// budget and the result file export writes.
pub fn calibrate_joint(
    items: &[JointItem],
    rough: &nalgebra::Isometry3<f64>,
    rough_file: Option<&std::path::Path>,
    settings: &CalibrationSettings,
) -> Result<JointResult, String> {
    let inputs: Vec<CalibrationInput> = items
        .iter()
        .map(|i| CalibrationInput {
            source: Some(i.loaded.dir.as_path()),
            capture: &i.loaded.capture,
            assignment: Some(i.assignment),
            assignment_source: i.source,
            forced_root: i.forced_root,
        })
        .collect();
    let c = calibrate(&inputs, rough, rough_file, settings).map_err(|e| e.to_string())?;
    let refinement = c
        .refinement
        .ok_or_else(|| "the joint refinement did not run".to_string())?;
    Ok(JointResult {
        calibration: c.calibration,
        analyses: c.analyses,
        refinement,
        result: c.result,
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
            if j.mode == mode
                && j.inputs == inputs
                && j.excluded == excluded
                && j.settings == self.state.calibration_settings()
            {
                return;
            }
        }
        let Some(rough) = self.state.rough else {
            return;
        };
        let items: Vec<JointItem> = inputs
            .iter()
            .filter_map(|(id, _)| JointItem::of(self.state.capture(*id)?, mode))
            .collect();
        let settings = self.state.calibration_settings();
        let rough_file: Option<PathBuf> = self.state.rough_file.clone();
        self.state.refine_generation += 1;
        self.state.refining = true;
        let generation = self.state.refine_generation;
        let ran_with = Box::new(settings.clone());
        self.worker.run(move |_| Reply::Refined {
            generation,
            mode,
            settings: ran_with,
            result: calibrate_joint(&items, &rough, rough_file.as_deref(), &settings).map(Arc::new),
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
        settings: Box<CalibrationSettings>,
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
            settings: *settings,
            result,
        });
        // Inputs may have changed while it ran.
        self.refresh_joint();
    }
}
