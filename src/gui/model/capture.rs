//! One capture (target placement) in the app and everything known about
//! it, as typed states: how far loading got, the segmentation and automatic
//! assignment, the assignment under edit, and its own closed-form solve.

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::Isometry3;

use super::super::command::CaptureId;
use super::super::jobs::{Solved, Views};
use crate::assign::{
    check_assignment, AssignParams, Assignment, AssignmentIssue, AutoAssignment, CheckLimits,
    DraftAssignment, ScanData,
};
use crate::io::capture_dir::LoadedCapture;
use crate::io::session::CaptureSource;
use crate::pipeline::PipelineSettings;
use crate::scan::SensorRole;
use crate::segment::SegmentParams;

/// How far loading got.
#[derive(Debug, Clone)]
pub enum LoadState {
    /// Being read; the latest progress line.
    Loading(String),
    /// Could not be read: the core's one-line error.
    Failed(String),
    Loaded(Arc<LoadedCapture>),
}

/// A background job's bookkeeping: the generation of the latest job
/// started (replies of older ones are dropped) and whether it still runs.
/// What to run next is decided by comparing the inputs a result was made
/// from with the current ones, so a change during a job runs it again.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Job {
    pub generation: u64,
    pub running: bool,
}

impl Job {
    /// Starts a new generation (when none runs).
    pub fn start(&mut self) -> Option<u64> {
        if self.running {
            return None;
        }
        self.generation += 1;
        self.running = true;
        Some(self.generation)
    }

    /// The reply of `generation` arrived: whether it is the latest.
    pub fn finish(&mut self, generation: u64) -> bool {
        if generation != self.generation {
            return false;
        }
        self.running = false;
        true
    }
}

/// What the segmentation and the automatic assignment were run with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisKey {
    pub segment: SegmentParams,
    pub rough: Option<Isometry3<f64>>,
    pub assign: AssignParams,
}

/// The segmented scans and the automatic suggestion.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub key: AnalysisKey,
    pub views: Arc<Views>,
    pub auto: Result<AutoAssignment, String>,
}

/// What one placement's solve was run with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveKey {
    pub assignment: Assignment,
    pub rough: Isometry3<f64>,
    pub settings: PipelineSettings,
}

/// A finished solve of one placement and what it was run on.
#[derive(Debug, Clone)]
pub struct SolveOutcome {
    pub key: SolveKey,
    /// The solve job's generation (changes with every new outcome).
    pub generation: u64,
    pub result: Result<Arc<Solved>, String>,
}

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

impl AssignmentOrigin {
    pub fn words(self) -> &'static str {
        match self {
            AssignmentOrigin::None => "none yet",
            AssignmentOrigin::Auto => "automatic suggestion",
            AssignmentOrigin::File => "from assignment.json",
            AssignmentOrigin::Manual => "edited by hand",
        }
    }
}

/// What the capture list shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaptureStatus {
    Loading,
    Error,
    Ready,
    Assigned,
    Solving,
    Solved,
    Refused,
}

impl CaptureStatus {
    pub fn label(self) -> &'static str {
        match self {
            CaptureStatus::Loading => "loading",
            CaptureStatus::Error => "error",
            CaptureStatus::Ready => "ready",
            CaptureStatus::Assigned => "assigned",
            CaptureStatus::Solving => "solving",
            CaptureStatus::Solved => "solved",
            CaptureStatus::Refused => "refused",
        }
    }
}

/// One capture and everything known about it.
#[derive(Debug, Clone)]
pub struct CaptureEntry {
    pub id: CaptureId,
    pub source: CaptureSource,
    pub name: String,
    pub load: LoadState,
    pub analysis: Option<Analysis>,
    pub analysis_job: Job,
    pub draft: DraftAssignment,
    pub origin: AssignmentOrigin,
    /// A draft restored from a session, applied once the capture is analysed.
    pub pending_draft: Option<DraftAssignment>,
    /// The geometric checks of the draft (the solve's verdict is apart).
    pub issues: Vec<AssignmentIssue>,
    pub selected_segment: Option<(SensorRole, usize)>,
    pub forced_root: Option<usize>,
    /// The latest solve of this placement: run in the background whenever
    /// the assignment is complete (the check "will solve accept it?").
    pub outcome: Option<SolveOutcome>,
    pub solve_job: Job,
    /// The operator asked for this capture's solution (Solve, Solve all,
    /// `--solve`): shown, and used by the joint solve in level mode.
    pub wanted: bool,
    /// Where the assignment was last written.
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
            load: LoadState::Loading("queued".into()),
            analysis: None,
            analysis_job: Job::default(),
            draft: DraftAssignment::default(),
            origin: AssignmentOrigin::None,
            pending_draft: None,
            issues: Vec::new(),
            selected_segment: None,
            forced_root: None,
            outcome: None,
            solve_job: Job::default(),
            wanted: false,
            saved_assignment: None,
            use_in_solve: true,
        }
    }

    pub fn loaded(&self) -> Option<&Arc<LoadedCapture>> {
        match &self.load {
            LoadState::Loaded(l) => Some(l),
            _ => None,
        }
    }

    pub fn load_error(&self) -> Option<&str> {
        match &self.load {
            LoadState::Failed(e) => Some(e),
            _ => None,
        }
    }

    pub fn views(&self) -> Option<&Arc<Views>> {
        self.analysis.as_ref().map(|a| &a.views)
    }

    pub fn auto(&self) -> Option<&Result<AutoAssignment, String>> {
        self.analysis.as_ref().map(|a| &a.auto)
    }

    /// What a solve would be run with now, if the assignment is complete.
    pub fn solve_key(
        &self,
        rough: Option<Isometry3<f64>>,
        settings: &PipelineSettings,
    ) -> Option<SolveKey> {
        self.loaded()?;
        let mut settings = *settings;
        settings.solve.forced_root = self.forced_root;
        Some(SolveKey {
            assignment: self.draft.complete()?,
            rough: rough?,
            settings,
        })
    }

    /// The latest outcome if it was made from `key` (the current inputs).
    pub fn outcome_for(&self, key: Option<SolveKey>) -> Option<&SolveOutcome> {
        self.outcome.as_ref().filter(|o| Some(o.key) == key)
    }

    /// The assignment a 6-DoF refinement uses: the shown one when complete,
    /// else the capture's `assignment.json`; `None` until loaded.
    pub fn joint_assignment(&self) -> Option<Assignment> {
        let loaded = self.loaded()?;
        self.draft.complete().or(loaded.assignment)
    }

    /// Re-runs the geometric checks of the draft.
    pub fn recheck(&mut self, limits: &CheckLimits) {
        self.issues = match self.views() {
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

    /// The first geometric issue that blocks solving.
    pub fn blocking_issue(&self) -> Option<&AssignmentIssue> {
        self.issues.iter().find(|i| i.is_blocking())
    }
}
