//! The replies of the model's background jobs (data only; `replies.rs`
//! applies them). Every reply names what it is about: a capture id, a job
//! generation, the inputs it was made from.

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::Isometry3;

use super::capture::{AnalysisKey, SolveKey};
use super::joint_state::JointKey;
use crate::assign::AutoAssignment;
use crate::gui::command::CaptureId;
use crate::gui::jobs::{JointResult, Solved, Views};
use crate::io::capture_dir::LoadedCapture;
use crate::io::session::Session;

/// A reply from one of the model's jobs.
#[derive(Debug)]
pub enum ModelReply {
    Progress {
        id: CaptureId,
        text: String,
    },
    Loaded {
        id: CaptureId,
        result: Result<Arc<LoadedCapture>, String>,
        /// A `rough.json` found beside the capture (or in its parent), with where.
        rough_found: Option<(PathBuf, String)>,
    },
    Analysed {
        id: CaptureId,
        generation: u64,
        key: AnalysisKey,
        views: Option<Arc<Views>>,
        auto: Result<AutoAssignment, String>,
    },
    Solved {
        id: CaptureId,
        generation: u64,
        key: SolveKey,
        result: Result<Arc<Solved>, String>,
    },
    Refined {
        generation: u64,
        key: JointKey,
        result: Result<Arc<JointResult>, String>,
    },
    Rough {
        path: PathBuf,
        found: Option<String>,
        result: Result<Isometry3<f64>, String>,
    },
    Session {
        path: PathBuf,
        result: Result<Session, String>,
    },
    AssignmentWritten {
        id: CaptureId,
        path: PathBuf,
        result: Result<(), String>,
    },
    /// The result of joint generation `generation` was written (or not).
    ResultWritten {
        generation: u64,
        path: PathBuf,
        result: Result<(), String>,
    },
    /// A robot-stack export was written (with the captures it could not load), or not.
    Exported {
        format: crate::export::ExportFormat,
        path: PathBuf,
        result: Result<Vec<String>, String>,
    },
    SessionWritten {
        path: PathBuf,
        result: Result<(), String>,
    },
    /// A bag job's progress or outcome (`generation`: the bag job it answers).
    Bag {
        generation: u64,
        reply: BagReply,
    },
    /// A drive job's progress or outcome (`generation`: the drive job it answers).
    Drive {
        generation: u64,
        reply: DriveReply,
    },
    /// A job failed without a reply of its own kind.
    Failed {
        error: String,
    },
}

/// What a bag job sends.
#[derive(Debug)]
pub enum BagReply {
    /// Fraction done.
    Progress(f64),
    Opened(Result<Arc<crate::bag::import::BagSummary>, String>),
    Scanned {
        topics: crate::bag::import::TopicPair,
        result: Result<Arc<crate::bag::import::Timeline>, String>,
    },
    Imported(Result<Vec<crate::bag::import::ImportedWindow>, String>),
    /// The job panicked or could not start.
    Failed(String),
}

/// What a drive job sends.
#[derive(Debug)]
pub enum DriveReply {
    /// The stage in words and its fraction done.
    Progress(String, f64),
    Done(Result<Arc<crate::reconstruct::files::DriveOutcome>, String>),
    /// New sections, one per candidate.
    Cut(Vec<Option<crate::reconstruct::drive::SectionReport>>),
    /// A cloud was written (the path), or not.
    Exported(Result<String, String>),
    /// The job panicked or could not start.
    Failed(String),
}
