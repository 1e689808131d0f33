//! Which points lie on which target face: roles, bearing windows and the
//! automatic suggestion.

mod auto;
mod window;

pub use auto::{auto_assign, AssignParams, AutoAssignment};
pub use window::{Assignment, BearingWindow, Role};
