//! The app's model: captures and what is known about each, the rough pose,
//! the settings, the joint result, messages. [`AppState`] is the data and
//! answers what panels ask; [`Model`] owns it with the worker that runs its
//! jobs, applies [`ModelCommand`]s and takes [`ModelReply`]s. No egui here.

mod apply;
mod bag;
mod bag_state;
mod capture;
mod drive;
mod export;
mod joint;
mod joint_state;
mod live;
mod replies;
mod reply;
mod session;

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::Isometry3;

pub use bag_state::{
    guess_topics, timeline_series, BagJob, BagJobKind, BagState, BagWindow, TIMELINE_CAP,
    TIMELINE_POINTS,
};
pub use capture::{
    Analysis, AnalysisKey, AssignmentOrigin, CaptureEntry, CaptureStatus, Job, LoadState, SolveKey,
    SolveOutcome,
};
pub use drive::{DriveJobKind, DriveState};
pub use joint_state::{Joint, JointKey, LeftOut};
pub use live::LiveState;
pub use reply::{BagReply, ModelReply};

use super::command::{CaptureId, ModelCommand};
use super::jobs::{JointResult, Solved};
use super::worker::{Waker, Worker};
use crate::assign::{AssignParams, CheckLimits};
use crate::io::session::SessionSettings;
use crate::pipeline::PipelineSettings;
use crate::refine::RefineMode;
use crate::solve::SolveSettings;

/// A line for the status bar / message log.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// Where the rough pose came from.
#[derive(Debug, Clone, PartialEq)]
pub enum RoughSource {
    /// Read from a file; `found` says where it was found when nobody named it.
    File {
        path: PathBuf,
        found: Option<String>,
    },
    Typed,
    /// Restored from a session.
    Session,
}

/// The whole model's data.
#[derive(Debug, Clone)]
pub struct AppState {
    pub captures: Vec<CaptureEntry>,
    pub selected: Option<CaptureId>,
    pub rough: Option<Isometry3<f64>>,
    pub rough_source: Option<RoughSource>,
    pub settings: SessionSettings,
    pub assign: AssignParams,
    pub messages: Vec<Message>,
    /// A joint result not yet exported.
    pub unsaved_result: bool,
    pub last_export: Option<PathBuf>,
    /// The session file last saved or opened.
    pub session_file: Option<PathBuf>,
    pub next_id: CaptureId,
    /// The last joint refinement (see `current_joint`).
    pub joint: Option<Joint>,
    pub joint_job: Job,
    /// Solve each capture as soon as it is ready (`--solve`).
    pub solve_on_load: bool,
    /// A rough pose file is being read (no other is looked for meanwhile).
    pub rough_pending: bool,
    /// When the operator last pressed Solve (the joint result says how long it took).
    pub solve_pressed: Option<std::time::Instant>,
    /// The open ROS bag.
    pub bag: BagState,
    /// Robot-stack exports written (format, file), newest last.
    pub last_exports: Vec<(crate::export::ExportFormat, PathBuf)>,
    /// TF frame names of the ROS exports (kept in the session).
    pub export_frames: crate::export::Frames,
    /// The live lidars (connection, newest frames, capture progress).
    pub live: LiveState,
    /// The drive check (reconstruction on the move, before and after).
    pub drive: DriveState,
}

impl Default for AppState {
    fn default() -> Self {
        AppState {
            captures: Vec::new(),
            selected: None,
            rough: None,
            rough_source: None,
            settings: SessionSettings::default(),
            assign: AssignParams::default(),
            messages: Vec::new(),
            unsaved_result: false,
            last_export: None,
            session_file: None,
            next_id: 1,
            joint: None,
            joint_job: Job::default(),
            solve_on_load: false,
            rough_pending: false,
            solve_pressed: None,
            bag: BagState::default(),
            export_frames: crate::export::Frames::default(),
            last_exports: Vec::new(),
            live: LiveState::default(),
            drive: DriveState::default(),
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

    /// 1-based position of a capture in the list.
    pub fn number_of(&self, id: CaptureId) -> Option<usize> {
        self.captures.iter().position(|c| c.id == id).map(|i| i + 1)
    }

    /// The rough pose file, if it came from one.
    pub fn rough_file(&self) -> Option<&PathBuf> {
        match &self.rough_source {
            Some(RoughSource::File { path, .. }) => Some(path),
            _ => None,
        }
    }

    /// What a solve of `c` would be run with now.
    pub fn solve_key(&self, c: &CaptureEntry) -> Option<SolveKey> {
        c.solve_key(self.rough, &self.pipeline_settings())
    }

    /// The capture's own solve on its current inputs (finished), if any.
    pub fn current_outcome<'a>(&'a self, c: &'a CaptureEntry) -> Option<&'a SolveOutcome> {
        c.outcome_for(self.solve_key(c))
    }

    /// The capture's own (closed-form) solution on its current inputs, once
    /// the operator asked for it.
    pub fn solution<'a>(&'a self, c: &'a CaptureEntry) -> Option<&'a Arc<Solved>> {
        if !c.wanted {
            return None;
        }
        self.current_outcome(c)?.result.as_ref().ok()
    }

    /// Every capture the operator asked to solve, with its current outcome
    /// (`None` while it runs).
    pub fn solved_outcomes(&self) -> impl Iterator<Item = (&CaptureEntry, Option<&SolveOutcome>)> {
        self.captures
            .iter()
            .filter(|c| c.wanted)
            .map(|c| (c, self.current_outcome(c)))
    }

    pub fn status(&self, c: &CaptureEntry) -> CaptureStatus {
        match &c.load {
            capture::LoadState::Failed(_) => return CaptureStatus::Error,
            capture::LoadState::Loading(_) => return CaptureStatus::Loading,
            capture::LoadState::Loaded(_) if c.analysis.is_none() => return CaptureStatus::Loading,
            _ => {}
        }
        let key = self.solve_key(c);
        if key.is_none() {
            return CaptureStatus::Ready;
        }
        if !c.wanted {
            return CaptureStatus::Assigned;
        }
        match c.outcome_for(key) {
            Some(o) if o.result.is_ok() => CaptureStatus::Solved,
            Some(_) => CaptureStatus::Refused,
            None if c.blocking_issue().is_some() => CaptureStatus::Refused,
            None => CaptureStatus::Solving,
        }
    }

    /// The solve's refusal of the current assignment, in the solve's own
    /// words (known before the operator presses Solve).
    pub fn refusal<'a>(&'a self, c: &'a CaptureEntry) -> Option<&'a str> {
        self.current_outcome(c)?
            .result
            .as_ref()
            .err()
            .map(|e| e.as_str())
    }

    /// The geometric checks and the solve both accept the assignment.
    pub fn can_solve(&self, c: &CaptureEntry) -> bool {
        self.solve_key(c).is_some() && c.blocking_issue().is_none() && self.refusal(c).is_none()
    }

    /// The joint result on the current inputs, if it succeeded.
    pub fn current_joint(&self) -> Option<&Arc<JointResult>> {
        let joint = self.joint.as_ref().filter(|j| j.current)?;
        joint.result.as_ref().ok()
    }

    /// The result: the pose the export writes, shown beside Export and used
    /// by every judging view. `None` while the joint solve runs, when it
    /// refused, or when its inputs changed since.
    pub fn final_pose(&self) -> Option<Isometry3<f64>> {
        self.current_joint()
            .map(|j| j.refinement.positioning_from_acquisition)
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

    /// The automatic assignment's settings: without the level assumption
    /// in 6-DoF mode (tilted targets).
    pub fn assign_params(&self) -> AssignParams {
        match self.settings.mode {
            RefineMode::Level => self.assign,
            RefineMode::Full6Dof => AssignParams::tilted(),
        }
    }

    /// The pipeline settings of a placement's solve (its forced root is
    /// added per capture).
    pub fn pipeline_settings(&self) -> PipelineSettings {
        PipelineSettings {
            segment: self.settings.segment,
            assign: self.assign_params(),
            solve: self.solve_settings(),
        }
    }

    /// The calibration settings of the joint solve and the export (the
    /// same core settings the CLI builds from its flags).
    pub fn calibration_settings(&self) -> crate::calibrate::CalibrationSettings {
        crate::calibrate::CalibrationSettings {
            pipeline: self.pipeline_settings(),
            mode: self.settings.mode,
            estimate_range_offsets: self.settings.estimate_range_offsets,
            excluded: self.excluded_numbers(),
            ..crate::calibrate::CalibrationSettings::default()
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

    /// Any error message so far.
    pub fn errors(&self) -> impl Iterator<Item = &str> {
        self.messages
            .iter()
            .filter(|m| m.error)
            .map(|m| m.text.as_str())
    }
}

/// The model and the worker that runs its jobs.
pub struct Model {
    pub state: AppState,
    worker: Worker<ModelReply>,
    live: live::LiveHandle,
}

impl Model {
    pub fn new(waker: Waker) -> Self {
        Model {
            state: AppState::default(),
            worker: Worker::new(waker),
            live: live::LiveHandle::default(),
        }
    }

    /// Jobs still running.
    pub fn busy(&self) -> usize {
        self.worker.busy()
    }

    /// Takes every reply that arrived, then starts what the new state
    /// needs; whether anything changed.
    pub fn poll(&mut self) -> bool {
        let replies = self.worker.poll();
        let any = !replies.is_empty() | self.poll_live();
        for reply in replies {
            self.handle(reply);
        }
        if any {
            self.refresh();
        }
        any
    }

    /// Applies commands, then starts what the new state needs.
    pub fn apply_all(&mut self, commands: impl IntoIterator<Item = ModelCommand>) {
        for command in commands {
            self.apply(command);
        }
        self.refresh();
    }

    /// Starts the jobs whose inputs changed: segmentation, each
    /// placement's solve, the joint solve.
    pub fn refresh(&mut self) {
        self.refresh_analyses();
        self.refresh_solves();
        self.refresh_joint();
    }

    /// Runs a job that panics (for tests of the failure path).
    #[doc(hidden)]
    pub fn run_panicking_job(&mut self) {
        self.worker.run(
            "a test job",
            |_| -> ModelReply { panic!("deliberate test panic") },
            |error| ModelReply::Failed { error },
        );
    }
}
