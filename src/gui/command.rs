//! Everything a panel can ask for. Panels push commands into a
//! [`CommandSink`] while drawing; the app applies them after the frame is
//! drawn and asks for one more frame so their effect is seen at once.
//!
//! [`ModelCommand`]s change the model (captures, assignment, solves, files);
//! [`UiCommand`]s change only what the window shows (dialogs, theme, quit).

use std::path::PathBuf;

use crate::assign::{Role, RoleWindow};
use crate::geometry::Pose;
use crate::io::session::{CaptureSource, SessionZ};
use crate::refine::RefineMode;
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
    /// A ROS bag file (a rosbag2 directory is typed or picked as a folder).
    BagFile,
    BagFolder,
    /// Where imported windows are written.
    BagOutDir,
    /// Where a robot-stack export goes.
    ExportAs,
    /// The parent of new live capture directories.
    LiveOutDir,
    /// The drive window's files.
    DriveAcquisition,
    DrivePositioning,
    DriveTrajectory,
    DriveCalibration,
    /// Where the drive's calibrated cloud is exported.
    DriveCloud,
}

/// A change to the drive check (reconstruction on the move).
#[derive(Debug, Clone, PartialEq)]
pub enum DriveCommand {
    /// Load the drive's files and reconstruct it with the rough and the calibrated extrinsic.
    Run {
        files: Box<crate::reconstruct::files::DriveFiles>,
        settings: Box<crate::reconstruct::drive::DriveSettings>,
    },
    /// Cut the section again, `distance_m` along the trajectory.
    Cut {
        distance_m: f64,
        half_width_m: f64,
    },
    /// Write candidate `index`'s cloud (0 rough, 1 calibrated) as PLY or PCD.
    ExportCloud {
        index: usize,
        path: PathBuf,
    },
    Cancel,
}

/// A change to the open ROS bag.
#[derive(Debug, Clone, PartialEq)]
pub enum BagCommand {
    /// Open a bag (file or rosbag2 directory) and read its topics.
    Open(PathBuf),
    /// Use these topics for the two lidars (finds the still windows again).
    SetTopics(crate::bag::import::TopicPair),
    /// Find the still windows again (same topics).
    Scan,
    /// Change window `index` (log time, ns).
    SetWindow {
        index: usize,
        from_ns: u64,
        to_ns: u64,
    },
    /// Tick or untick window `index` for the import.
    UseWindow(usize, bool),
    /// Add a window by hand (log time, ns).
    AddWindow {
        from_ns: u64,
        to_ns: u64,
    },
    RemoveWindow(usize),
    /// Write the ticked windows as capture directories under `out` and load them.
    Import {
        out: PathBuf,
    },
    /// Stop the running bag job.
    Cancel,
    /// Close the bag.
    Close,
}

/// A change to the live lidars.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveCommand {
    /// Connect to these device URLs (either may be left out); replaces a running connection.
    Connect {
        positioning: Option<String>,
        acquisition: Option<String>,
    },
    Disconnect,
    /// Record `frames` frames of each lidar into the new directory `dir`, then load it.
    Capture {
        frames: usize,
        dir: PathBuf,
    },
    CancelCapture,
    /// Look for serial ports again.
    ListSerialPorts,
}

/// A change to the model.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelCommand {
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
    SetRefineMode(RefineMode),
    /// Estimate each lidar's range offset in the joint solve.
    SetEstimateRangeOffsets(bool),
    /// Write the result file of the current joint solve.
    ExportResult(PathBuf),
    /// Write the current result in a robot-stack format (the CLI's `export`).
    ExportAs {
        format: crate::export::ExportFormat,
        path: PathBuf,
    },
    /// The TF frame names of the ROS exports.
    SetExportFrames(crate::export::Frames),
    SaveSession(PathBuf),
    LoadSession(PathBuf),
    /// Something about the open ROS bag.
    Bag(BagCommand),
    /// Something about the live lidars.
    Live(LiveCommand),
    /// Something about the drive check.
    Drive(DriveCommand),
}

/// A change to what the window shows.
#[derive(Debug, Clone, PartialEq)]
pub enum UiCommand {
    /// Ask for a path with the system dialog (the typed field is the alternative).
    Dialog(DialogPurpose),
    /// Put text on the clipboard; `what` names it in the confirmation.
    Copy {
        text: String,
        what: &'static str,
    },
    SetDark(bool),
    /// Show the ROS bag window.
    ShowBagWindow,
    /// Show the live lidars window.
    ShowLiveWindow,
    /// Show the drive check window.
    ShowDriveWindow,
    /// The operator confirmed quitting with an unexported result.
    QuitAnyway,
    CancelQuit,
}

/// Either kind of request.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    Model(ModelCommand),
    Ui(UiCommand),
}

impl From<ModelCommand> for Command {
    fn from(c: ModelCommand) -> Self {
        Command::Model(c)
    }
}

impl From<UiCommand> for Command {
    fn from(c: UiCommand) -> Self {
        Command::Ui(c)
    }
}

/// Where panels put their requests while drawing.
#[derive(Debug, Default)]
pub struct CommandSink {
    commands: Vec<Command>,
}

impl CommandSink {
    pub fn push(&mut self, command: impl Into<Command>) {
        self.commands.push(command.into());
    }

    pub fn is_empty(&self) -> bool {
        self.commands.is_empty()
    }

    /// Everything pushed so far, in order.
    pub fn take(&mut self) -> Vec<Command> {
        std::mem::take(&mut self.commands)
    }
}
