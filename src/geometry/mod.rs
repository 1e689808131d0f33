//! Geometry primitives: poses, 2D lines, planes, rotations. No files, no UI.

mod line2;
mod plane;
mod pose;
mod pose_error;
mod rotation;

pub use line2::{Line2, LineAccumulator, LineFit};
pub use plane::{intersect_three_planes, Plane};
pub use pose::{isometry_from_matrix, matrix_from_isometry, Pose};
pub use pose_error::pose_error;
pub use rotation::{angle_between_rad, nearest_rotation, rotation_angle_rad};
