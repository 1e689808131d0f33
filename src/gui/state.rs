//! The app's model: captures and what is known about each, the rough pose,
//! the settings. No drawing here; `apply.rs` changes it, panels read it.

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::Isometry3;

use super::command::CaptureId;
use super::worker::{Solved, Views};
use crate::assign::{
    check_assignment, AssignParams, Assignment, AssignmentIssue, AutoAssignment, CheckLimits,
    DraftAssignment, ScanData,
};
use crate::io::capture_dir::LoadedCapture;
use crate::io::session::{CaptureSource, SessionSettings};
use crate::pipeline::{Calibration, PipelineSettings, PlacementAnalysis};
use crate::refine::{RefineMode, Refinement};
use crate::scan::SensorRole;
use crate::solve::SolveSettings;

/// Where the shown assignment came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AssignmentOrigin {
    /// Nothing yet.
    None,
    /// The automatic suggestion (follows re-segmentation).
    Auto,
    /// The capture's `assignment.json`.
    File,
    /// Edited by hand (or restored from a session).
    Manual,
}

/// What the capture list shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaptureStatus {
    Loading,
    Error,
    Ready,
    Assigned,
    Solved,
}

impl CaptureStatus {
    pub fn label(self) -> &'static str {
        match self {
            CaptureStatus::Loading => "loading",
            CaptureStatus::Error => "error",
            CaptureStatus::Ready => "ready",
            CaptureStatus::Assigned => "assigned",
            CaptureStatus::Solved => "solved",
        }
    }
}

/// One capture (target placement) and everything known about it.
#[derive(Debug, Clone)]
pub struct CaptureEntry {
    pub id: CaptureId,
    pub source: CaptureSource,
    pub name: String,
    /// The latest progress line while loading.
    pub progress: Option<String>,
    /// Why loading failed (the core's one-line error).
    pub load_error: Option<String>,
    pub loaded: Option<Arc<LoadedCapture>>,
    pub views: Option<Arc<Views>>,
    pub auto: Option<Result<AutoAssignment, String>>,
    pub draft: DraftAssignment,
    pub origin: AssignmentOrigin,
    /// A draft restored from a session, applied once the capture is analysed.
    pub pending_draft: Option<DraftAssignment>,
    pub issues: Vec<AssignmentIssue>,
    pub selected_segment: Option<(SensorRole, usize)>,
    pub forced_root: Option<usize>,
    pub solved: Option<Result<Arc<Solved>, String>>,
    /// Inputs changed since the shown result was solved.
    pub stale: bool,
    pub analysing: bool,
    /// Settings changed while an analysis was running: run again.
    pub analysis_dirty: bool,
    pub analysis_generation: u64,
    pub solving: bool,
    pub solve_generation: u64,
    /// Solve as soon as the analysis is ready (`--solve`, "Solve all").
    pub solve_when_ready: bool,
    /// Where the assignment was last saved.
    pub saved_assignment: Option<PathBuf>,
    /// Used in the joint solve and the export ("use in solve").
    pub use_in_solve: bool,
}

impl CaptureEntry {
    pub fn new(id: CaptureId, source: CaptureSource) -> Self {
        CaptureEntry {
            id,
            name: source.name(),
            source,
            progress: Some("queued".into()),
            load_error: None,
            loaded: None,
            views: None,
            auto: None,
            draft: DraftAssignment::default(),
            origin: AssignmentOrigin::None,
            pending_draft: None,
            issues: Vec::new(),
            selected_segment: None,
            forced_root: None,
            solved: None,
            stale: false,
            analysing: false,
            analysis_dirty: false,
            analysis_generation: 0,
            solving: false,
            solve_generation: 0,
            solve_when_ready: false,
            saved_assignment: None,
            use_in_solve: true,
        }
    }

    pub fn status(&self) -> CaptureStatus {
        if self.load_error.is_some() {
            CaptureStatus::Error
        } else if self.loaded.is_none() || self.views.is_none() {
            CaptureStatus::Loading
        } else if matches!(self.solved, Some(Ok(_))) && !self.stale {
            CaptureStatus::Solved
        } else if self.draft.complete().is_some() {
            CaptureStatus::Assigned
        } else {
            CaptureStatus::Ready
        }
    }

    /// The current solution, if solved and not out of date.
    pub fn solution(&self) -> Option<&Arc<Solved>> {
        match &self.solved {
            Some(Ok(s)) => Some(s),
            _ => None,
        }
    }

    /// The assignment a 6-DoF refinement uses: the shown one when complete,
    /// else the capture's `assignment.json`; `None` until loaded.
    pub fn joint_assignment(&self) -> Option<Assignment> {
        let loaded = self.loaded.as_ref()?;
        self.draft.complete().or(loaded.assignment)
    }

    /// Re-runs the assignment checks.
    pub fn recheck(&mut self, limits: &CheckLimits) {
        self.issues = match &self.views {
            Some(v) => check_assignment(
                &self.draft,
                ScanData {
                    points: &v.positioning.points,
                    segments: &v.positioning.segments,
                },
                ScanData {
                    points: &v.acquisition.points,
                    segments: &v.acquisition.segments,
                },
                limits,
            ),
            None => Vec::new(),
        };
    }

    /// No issue stands in the way of solving.
    pub fn can_solve(&self) -> bool {
        self.loaded.is_some()
            && self.draft.complete().is_some()
            && !self.issues.iter().any(|i| i.is_blocking())
    }
}

/// The joint refinement over the used placements, as the core's
/// `calibrate` returned it: the result file export writes, and its parts.
#[derive(Debug, Clone)]
pub struct JointResult {
    /// Level mode: the closed form over the used placements (their order), the seed.
    pub calibration: Option<Calibration>,
    /// 6-DoF mode: each used capture's directory and analysis (their order).
    pub analyses: Vec<(PathBuf, PlacementAnalysis)>,
    pub refinement: Refinement,
    /// The result file (export writes exactly this).
    pub result: crate::io::result_file::ResultFile,
}

/// The last joint refinement and what it was run on.
#[derive(Debug, Clone)]
pub struct Joint {
    /// The mode it ran in.
    pub mode: RefineMode,
    /// The used captures with their solve generation, in list order.
    pub inputs: Vec<(CaptureId, u64)>,
    /// 1-based list numbers of the captures left out.
    pub excluded: Vec<usize>,
    /// The settings it ran with.
    pub settings: crate::calibrate::CalibrationSettings,
    pub result: Result<Arc<JointResult>, String>,
}

/// A line for the status bar / message log.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// The whole model.
#[derive(Debug, Clone)]
pub struct AppState {
    pub captures: Vec<CaptureEntry>,
    pub selected: Option<CaptureId>,
    pub rough: Option<Isometry3<f64>>,
    pub rough_file: Option<PathBuf>,
    pub settings: SessionSettings,
    pub assign: AssignParams,
    pub messages: Vec<Message>,
    /// A solved result not yet exported.
    pub unsaved_result: bool,
    pub last_export: Option<PathBuf>,
    pub next_id: CaptureId,
    pub dark: bool,
    /// The last joint refinement (maybe out of date: see `current_joint`).
    pub joint: Option<Joint>,
    pub refining: bool,
    pub refine_generation: u64,
}

impl Default for AppState {
    fn default() -> Self {
        AppState {
            captures: Vec::new(),
            selected: None,
            rough: None,
            rough_file: None,
            settings: SessionSettings::default(),
            assign: AssignParams::default(),
            messages: Vec::new(),
            unsaved_result: false,
            last_export: None,
            next_id: 1,
            dark: true,
            joint: None,
            refining: false,
            refine_generation: 0,
        }
    }
}

impl AppState {
    pub fn capture(&self, id: CaptureId) -> Option<&CaptureEntry> {
        self.captures.iter().find(|c| c.id == id)
    }

    pub fn capture_mut(&mut self, id: CaptureId) -> Option<&mut CaptureEntry> {
        self.captures.iter_mut().find(|c| c.id == id)
    }

    /// The capture shown in the views.
    pub fn shown(&self) -> Option<&CaptureEntry> {
        self.selected.and_then(|id| self.capture(id))
    }

    pub fn shown_mut(&mut self) -> Option<&mut CaptureEntry> {
        let id = self.selected?;
        self.capture_mut(id)
    }

    /// The captures the joint solve and the export use: solved, up to date
    /// and "use in solve", in list order.
    pub fn used_captures(&self) -> impl Iterator<Item = &CaptureEntry> {
        self.captures
            .iter()
            .filter(|c| c.use_in_solve && !c.stale && c.solution().is_some())
    }

    /// What a joint refinement run now would use: in level mode the used
    /// solved captures with their solve generation; in 6-DoF mode the used
    /// loaded and assigned captures with a key of their analysis generation
    /// and assignment.
    pub fn joint_inputs(&self) -> Vec<(CaptureId, u64)> {
        match self.settings.mode {
            RefineMode::Level => self
                .used_captures()
                .map(|c| (c.id, c.solve_generation))
                .collect(),
            RefineMode::Full6Dof => self
                .captures
                .iter()
                .filter(|c| c.use_in_solve)
                .filter_map(|c| {
                    let assignment = c.joint_assignment()?;
                    let text = serde_json::to_string(&assignment).unwrap_or_default();
                    let mut hasher = std::collections::hash_map::DefaultHasher::new();
                    std::hash::Hash::hash(&(c.analysis_generation, text), &mut hasher);
                    Some((c.id, std::hash::Hasher::finish(&hasher)))
                })
                .collect(),
        }
    }

    /// Whether a capture can take part in the joint refinement (used or not).
    pub fn joint_candidate(&self, c: &CaptureEntry) -> bool {
        match self.settings.mode {
            RefineMode::Level => !c.stale && c.solution().is_some(),
            RefineMode::Full6Dof => c.joint_assignment().is_some(),
        }
    }

    /// 1-based list numbers of the captures left out of the solve.
    pub fn excluded_numbers(&self) -> Vec<usize> {
        self.captures
            .iter()
            .enumerate()
            .filter(|(_, c)| !c.use_in_solve)
            .map(|(i, _)| i + 1)
            .collect()
    }

    /// The joint refinement, if it succeeded on the current inputs.
    pub fn current_joint(&self) -> Option<&Arc<JointResult>> {
        let joint = self.joint.as_ref()?;
        let current = joint.mode == self.settings.mode
            && joint.inputs == self.joint_inputs()
            && joint.excluded == self.excluded_numbers()
            && joint.settings == self.calibration_settings();
        joint
            .result
            .as_ref()
            .ok()
            .filter(|_| current && !joint.inputs.is_empty())
    }

    pub fn solve_settings(&self) -> SolveSettings {
        SolveSettings {
            min_points_per_face: self.settings.min_points_per_face,
            z: self.settings.z.policy().unwrap_or_default(),
            ..SolveSettings::default()
        }
    }

    pub fn check_limits(&self) -> CheckLimits {
        CheckLimits::from(&self.solve_settings())
    }

    /// The calibration settings of the joint solve and the export (the
    /// same core settings the CLI builds from its flags).
    pub fn calibration_settings(&self) -> crate::calibrate::CalibrationSettings {
        crate::calibrate::CalibrationSettings {
            pipeline: self.pipeline_settings(None),
            mode: self.settings.mode,
            estimate_range_offsets: self.settings.estimate_range_offsets,
            excluded: self.excluded_numbers(),
            ..crate::calibrate::CalibrationSettings::default()
        }
    }

    /// The automatic assignment's settings: without the level assumption
    /// in 6-DoF mode (tilted targets).
    pub fn assign_params(&self) -> AssignParams {
        match self.settings.mode {
            RefineMode::Level => self.assign,
            RefineMode::Full6Dof => AssignParams::tilted(),
        }
    }

    /// The pipeline settings for one capture (its forced root).
    pub fn pipeline_settings(&self, forced_root: Option<usize>) -> PipelineSettings {
        let mut solve = self.solve_settings();
        solve.forced_root = forced_root;
        PipelineSettings {
            segment: self.settings.segment,
            assign: self.assign_params(),
            solve,
        }
    }

    pub fn info(&mut self, text: impl Into<String>) {
        self.messages.push(Message {
            text: text.into(),
            error: false,
        });
    }

    pub fn error(&mut self, text: impl Into<String>) {
        self.messages.push(Message {
            text: text.into(),
            error: true,
        });
    }

    /// The latest message.
    pub fn last_message(&self) -> Option<&Message> {
        self.messages.last()
    }

    /// Every input of every solution changed: mark all results out of date.
    pub fn mark_all_stale(&mut self) {
        for c in &mut self.captures {
            if c.solved.is_some() {
                c.stale = true;
            }
        }
    }
}
