//! One capture from scans to calibration: average, segment, assign, solve.
