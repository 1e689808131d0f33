//! dual-lidar-calib: the headless core.
//!
//! Data flows `scan` (files) → `segment` → `assign` → `solve` → `io` (result
//! file). `sim` ray-casts the paper's rig to make captures with known truth.
//! Nothing here imports egui; the GUI and the CLI sit on top.

pub mod assign;
pub mod error;
pub mod geometry;
pub mod io;
pub mod pipeline;
pub mod scan;
pub mod segment;
pub mod sim;
pub mod solve;

pub use error::{Error, Result};

/// The software version written into result files.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
