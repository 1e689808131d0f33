//! Files: capture directories, rough pose, assignment and result files.

pub mod atomic;

pub use atomic::write_atomic;
