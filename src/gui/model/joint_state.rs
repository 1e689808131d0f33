//! What the joint solve was run on and what it gave (data only; the
//! logic is in `joint.rs`).

use std::sync::Arc;

use crate::calibrate::CalibrationSettings;
use crate::gui::command::CaptureId;
use crate::gui::jobs::JointResult;
use crate::refine::RefineMode;

/// What a joint solve was run on.
#[derive(Debug, Clone, PartialEq)]
pub struct JointKey {
    pub mode: RefineMode,
    /// The used captures with a key of their input, in list order.
    pub inputs: Vec<(CaptureId, u64)>,
    pub settings: CalibrationSettings,
}

/// The last joint solve.
#[derive(Debug, Clone)]
pub struct Joint {
    pub key: JointKey,
    pub result: Result<Arc<JointResult>, String>,
    /// Its key is the current one (kept up to date by the model).
    pub current: bool,
}

/// A capture that is not in the joint solve although "use in solve" is on.
#[derive(Debug, Clone, PartialEq)]
pub struct LeftOut {
    pub id: CaptureId,
    pub name: String,
    pub why: String,
}
