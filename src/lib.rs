//! dual-lidar-calib: the headless core.
//!
//! Data flows `scan` (files) → `segment` → `assign` → `solve` → `io` (result
//! file). `sim` ray-casts the paper's rig to make captures with known truth.
//! Nothing here imports egui; the GUI and the CLI sit on top.

// `!(x > 0.0)` is the NaN-safe way to refuse a value; keep it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod advise;
pub mod assign;
pub mod bag;
pub mod calibrate;
pub mod device;
pub mod error;
pub mod evaluate;
pub mod export;
pub mod geometry;
#[cfg(feature = "gui")]
pub mod gui;
pub mod io;
pub mod pipeline;
pub mod reconstruct;
pub mod refine;
pub mod scan;
pub mod segment;
pub mod sim;
pub mod solve;
pub mod trajectory;

pub use error::{Error, Result};

/// The software version written into result files.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
