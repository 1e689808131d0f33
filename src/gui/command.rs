//! Everything a panel can ask the app to do. Panels push commands while
//! drawing; the app applies them after the frame is drawn.

use std::path::PathBuf;

use crate::assign::{Role, RoleWindow};
use crate::geometry::Pose;
use crate::io::session::{CaptureSource, SessionZ};
use crate::scan::SensorRole;
use crate::segment::SegmentParams;

/// A capture's identity in this run of the app.
pub type CaptureId = u64;

/// Which path a file dialog asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogPurpose {
    CaptureDir,
    PositioningFile,
    AcquisitionFile,
    RoughFile,
    OpenSession,
    SaveSession,
    ExportResult,
}

/// A request to the app.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Ask for a path with the system dialog (the typed field is the alternative).
    Dialog(DialogPurpose),
    /// Load a capture (directory or scan-file pair).
    LoadCapture(CaptureSource),
    RemoveCapture(CaptureId),
    SelectCapture(CaptureId),
    /// Read a rough pose file.
    LoadRoughFile(PathBuf),
    /// Use a typed rough pose.
    SetRough(Pose),
    SetSegmentParams(SegmentParams),
    SetMinPoints(usize),
    /// Select a segment of the shown capture (`None` clears the selection).
    SelectSegment(Option<(SensorRole, usize)>),
    /// Give the selected segment a role.
    AssignRole(Role),
    ClearRole(Role),
    /// Clear every role held by the selected segment.
    ClearSelectedRoles,
    /// Set a role's bearing window (numeric edit or a dragged edge).
    SetWindow(Role, RoleWindow),
    /// Go back to the automatic suggestion.
    UseAutoAssignment,
    /// Write the shown capture's assignment as its `assignment.json`.
    SaveAssignment,
    /// Solve the shown capture.
    Solve,
    /// Solve every capture with a complete assignment.
    SolveAll,
    /// Force a closed-form root (`None`: the solver's choice) and solve again.
    ForceRoot(Option<usize>),
    SetZ(SessionZ),
    /// Use a capture in the joint solve and the export, or leave it out.
    SetUseInSolve(CaptureId, bool),
    /// The joint refinement's mode (level or 6-DoF).
    SetRefineMode(crate::refine::RefineMode),
    /// Estimate each lidar's range offset in the joint solve.
    SetEstimateRangeOffsets(bool),
    ExportResult(PathBuf),
    CopyMatrix,
    CopyPose,
    SaveSession(PathBuf),
    LoadSession(PathBuf),
    SetDark(bool),
    /// The operator confirmed quitting with unsaved results.
    QuitAnyway,
    CancelQuit,
}
