//! The result in the formats a robot stack takes: URDF / xacro, static TF
//! (ROS 2 and ROS 1), Autoware YAML, point clouds (PLY, PCD) and an HTML report.
