//! Which points lie on which target face: roles, bearing windows and the
//! automatic suggestion.

mod auto;
mod check;
mod corner;
mod cuts;
mod segment_window;
mod straight_run;
mod trim;
mod triple;
mod window;

pub use auto::{auto_assign, AssignParams, AutoAssignment};
pub use check::{
    check_assignment, AssignmentIssue, CheckLimits, DraftAssignment, RoleWindow, ScanData,
};
pub use segment_window::{
    bearing_of, bearing_step, distance_to_ray_m, distance_to_segment_m, nearest_segment,
    segment_in_window, window_for_segment,
};
pub use window::{Assignment, BearingWindow, Role};
