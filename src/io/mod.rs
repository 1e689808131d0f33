//! Files: capture directories, rough pose, assignment and result files.

pub mod atomic;
pub mod rough;

pub use atomic::write_atomic;
pub use rough::{read_rough_pose, write_rough_pose};
