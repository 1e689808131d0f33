//! The joint solve over the used placements: what it runs on (its key),
//! started on a worker whenever that changes, and which captures it left
//! out and why. In level mode it takes the placements the operator solved;
//! in 6-DoF mode (tilted targets) every loaded and assigned capture.

use std::sync::Arc;

use super::joint_state::{Joint, JointKey, LeftOut};
use super::reply::ModelReply;
use super::{AppState, CaptureEntry, Model};
use crate::assign::Assignment;
use crate::gui::command::CaptureId;
use crate::gui::jobs::{calibrate_joint, JointItem, JointResult};
use crate::pipeline::AssignmentSource;
use crate::refine::RefineMode;

use super::capture::AssignmentOrigin;

fn assignment_key(a: &Assignment) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    for w in [a.h_a, a.h_b, a.l_a, a.l_b, a.l_c] {
        w.min_rad.to_bits().hash(&mut hasher);
        w.max_rad.to_bits().hash(&mut hasher);
    }
    hasher.finish()
}

impl AppState {
    /// A capture's input to the joint solve in the current mode, with its key.
    fn joint_input(&self, c: &CaptureEntry) -> Option<(JointItem, u64)> {
        let loaded = c.loaded()?.clone();
        let (assignment, source, key) = match self.settings.mode {
            RefineMode::Level => {
                let outcome = self.current_outcome(c).filter(|_| c.wanted)?;
                let solved = outcome.result.as_ref().ok()?;
                (
                    solved.analysis.assignment,
                    solved.analysis.assignment_source,
                    outcome.generation,
                )
            }
            RefineMode::Full6Dof => {
                let a = c.joint_assignment()?;
                let source = if c.origin == AssignmentOrigin::Auto {
                    AssignmentSource::Auto
                } else {
                    AssignmentSource::Given
                };
                (a, source, assignment_key(&a))
            }
        };
        Some((
            JointItem {
                loaded,
                assignment,
                source,
                forced_root: c.forced_root,
            },
            key,
        ))
    }

    /// What a joint solve run now would use.
    pub fn joint_key(&self) -> JointKey {
        JointKey {
            mode: self.settings.mode,
            inputs: self
                .captures
                .iter()
                .filter(|c| c.use_in_solve)
                .filter_map(|c| Some((c.id, self.joint_input(c)?.1)))
                .collect(),
            settings: self.calibration_settings(),
        }
    }

    /// Whether a capture takes part in the joint solve now.
    pub fn in_joint(&self, id: CaptureId) -> bool {
        self.joint
            .as_ref()
            .filter(|j| j.current)
            .is_some_and(|j| j.key.inputs.iter().any(|(i, _)| *i == id))
    }

    /// Position of a capture among the joint solve's inputs.
    pub fn joint_index(&self, id: CaptureId) -> Option<usize> {
        let j = self.joint.as_ref().filter(|j| j.current)?;
        j.key.inputs.iter().position(|(i, _)| *i == id)
    }

    /// The captures with "use in solve" on that the joint solve leaves
    /// out, and why.
    pub fn left_out(&self) -> Vec<LeftOut> {
        self.captures
            .iter()
            .filter(|c| c.use_in_solve && self.joint_input(c).is_none())
            .map(|c| {
                let why = if let Some(e) = c.load_error() {
                    format!("not loaded: {e}")
                } else if c.loaded().is_none() || c.analysis.is_none() {
                    "still loading".to_string()
                } else if self.settings.mode == RefineMode::Full6Dof {
                    "no complete assignment".to_string()
                } else if let Some(e) = self.refusal(c) {
                    format!("its solve refused: {e}")
                } else if let Some(issue) = c.blocking_issue() {
                    format!("its assignment is blocked: {issue}")
                } else if self.solve_key(c).is_none() {
                    "no complete assignment".to_string()
                } else if !c.wanted {
                    "not solved yet (press Solve)".to_string()
                } else {
                    "being solved".to_string()
                };
                LeftOut {
                    id: c.id,
                    name: c.name.clone(),
                    why,
                }
            })
            .collect()
    }
}

impl Model {
    /// Runs the joint solve again if what it would run on changed and no
    /// placement it needs is still being solved.
    pub(super) fn refresh_joint(&mut self) {
        let s = &mut self.state;
        let key = s.joint_key();
        if let Some(j) = &mut s.joint {
            j.current = j.key == key;
        }
        if s.joint_job.running || s.joint.as_ref().is_some_and(|j| j.current) {
            return;
        }
        let level_pending = s.settings.mode == RefineMode::Level
            && s.captures
                .iter()
                .any(|c| c.use_in_solve && c.wanted && c.solve_job.running);
        if level_pending {
            return;
        }
        if key.inputs.is_empty() {
            s.joint = None;
            return;
        }
        let Some(rough) = s.rough else { return };
        let items: Vec<JointItem> = s
            .captures
            .iter()
            .filter(|c| key.inputs.iter().any(|(id, _)| *id == c.id))
            .filter_map(|c| s.joint_input(c).map(|(item, _)| item))
            .collect();
        let Some(generation) = s.joint_job.start() else {
            return;
        };
        let rough_file = s.rough_file().cloned();
        let failed_key = key.clone();
        self.worker.run(
            "the joint solve",
            move |_| ModelReply::Refined {
                generation,
                result: calibrate_joint(&items, &rough, rough_file.as_deref(), &key.settings)
                    .map(Arc::new),
                key,
            },
            move |error| ModelReply::Refined {
                generation,
                key: failed_key.clone(),
                result: Err(error),
            },
        );
    }

    pub(super) fn refined(
        &mut self,
        generation: u64,
        key: JointKey,
        result: Result<Arc<JointResult>, String>,
    ) {
        let s = &mut self.state;
        if !s.joint_job.finish(generation) {
            return;
        }
        let current = key == s.joint_key();
        if current {
            match &result {
                Ok(j) => {
                    let n = j.refinement.placements.len();
                    s.unsaved_result = true;
                    let left: Vec<String> = s
                        .left_out()
                        .iter()
                        .map(|l| format!("{} ({})", l.name, l.why))
                        .collect();
                    let took = s
                        .solve_pressed
                        .take()
                        .map(|t| {
                            format!(" ({:.0} ms after Solve)", t.elapsed().as_secs_f64() * 1e3)
                        })
                        .unwrap_or_default();
                    s.info(if left.is_empty() {
                        format!("joint solve over {n} placement(s) done{took}")
                    } else {
                        format!(
                            "joint solve over {n} placement(s) done{took}; left out: {}",
                            left.join("; ")
                        )
                    });
                }
                Err(e) => s.error(format!("joint solve refused: {e}")),
            }
        }
        s.joint = Some(Joint {
            key,
            result,
            current,
        });
    }
}
