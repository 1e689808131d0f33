//! Automatic suggestion of H_A/H_B and L_A/L_B/L_C from segments.

/// Auto-assignment settings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AssignParams {}

/// An automatic assignment with its score.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoAssignment {}

pub fn auto_assign() {}
