//! The pose formats: URDF, xacro, static TF for ROS 2 and ROS 1, Autoware YAML.

use super::{convention_lines, num, ExportFormat, Frames};
use crate::geometry::Pose;
use crate::io::result_file::ResultFile;

/// The header as comment lines: `prefix` before each line.
fn header(result: &ResultFile, format: ExportFormat, frames: &Frames, prefix: &str) -> String {
    convention_lines(result, format, frames)
        .iter()
        .map(|l| format!("{prefix}{l}\n"))
        .collect()
}

fn xml_comment(result: &ResultFile, format: ExportFormat, frames: &Frames) -> String {
    format!("<!--\n{}-->\n", header(result, format, frames, "  "))
}

fn xyz_text(pose: &Pose) -> String {
    pose.xyz_m.map(num).join(" ")
}

fn rpy_text(pose: &Pose) -> String {
    pose.rpy_rad.map(num).join(" ")
}

/// The joint's name: `{parent}_to_{child}`.
pub(super) fn joint_name(frames: &Frames) -> String {
    format!("{}_to_{}", frames.parent, frames.child)
}

/// A name made of `[A-Za-z0-9_]` only (xacro property prefixes, ROS node names).
pub(super) fn identifier(name: &str) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    id = id.trim_matches('_').to_string();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert_str(0, "f_");
    }
    id
}

/// The two links and the fixed joint, with `xyz` / `rpy` as the origin's
/// attribute texts (numbers in URDF, `${...}` in xacro).
fn links_and_joint(frames: &Frames, xyz: &str, rpy: &str) -> String {
    format!(
        r#"  <link name="{parent}"/>
  <link name="{child}"/>
  <joint name="{joint}" type="fixed">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/>
  </joint>
"#,
        parent = frames.parent,
        child = frames.child,
        joint = joint_name(frames),
    )
}

/// URDF: the two links and a fixed joint with the pose as its origin.
pub fn urdf(result: &ResultFile, frames: &Frames, pose: &Pose) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n{comment}<robot name=\"dual_lidar_calibration\">\n{body}</robot>\n",
        comment = xml_comment(result, ExportFormat::Urdf, frames),
        body = links_and_joint(frames, &xyz_text(pose), &rpy_text(pose)),
    )
}

/// The xacro property names: `{prefix}_x` ... `{prefix}_yaw`.
pub fn xacro_property_names(frames: &Frames) -> [String; 6] {
    let prefix = identifier(&joint_name(frames));
    ["x", "y", "z", "roll", "pitch", "yaw"].map(|axis| format!("{prefix}_{axis}"))
}

/// xacro: the pose as six properties and the joint using them.
pub fn xacro(result: &ResultFile, frames: &Frames, pose: &Pose) -> String {
    let names = xacro_property_names(frames);
    let values = pose.to_vector();
    let properties: String = names
        .iter()
        .zip(values)
        .map(|(n, v)| format!("  <xacro:property name=\"{n}\" value=\"{}\"/>\n", num(v)))
        .collect();
    let [x, y, z, roll, pitch, yaw] = names.map(|n| format!("${{{n}}}"));
    format!(
        r#"<?xml version="1.0"?>
{comment}<!-- Include it with <xacro:include filename="..."/>, or copy the properties and the joint into your robot's xacro. -->
<robot name="dual_lidar_calibration" xmlns:xacro="http://www.ros.org/wiki/xacro">
{properties}{body}</robot>
"#,
        comment = xml_comment(result, ExportFormat::Xacro, frames),
        body = links_and_joint(
            frames,
            &format!("{x} {y} {z}"),
            &format!("{roll} {pitch} {yaw}")
        ),
    )
}

/// The ROS 2 flags `--x X ... --frame-id P --child-frame-id C`, as words.
fn ros2_args(frames: &Frames, pose: &Pose) -> Vec<String> {
    let v = pose.to_vector();
    let mut words = Vec::new();
    for (flag, value) in ["--x", "--y", "--z", "--roll", "--pitch", "--yaw"]
        .iter()
        .zip(v)
    {
        words.push(flag.to_string());
        words.push(num(value));
    }
    words.extend([
        "--frame-id".to_string(),
        frames.parent.clone(),
        "--child-frame-id".to_string(),
        frames.child.clone(),
    ]);
    words
}

/// ROS 2: the `static_transform_publisher` command line (the file runs as a
/// shell script) and, commented, the same as a Python launch `Node`.
pub fn tf2_ros2(result: &ResultFile, frames: &Frames, pose: &Pose) -> String {
    let args = ros2_args(frames, pose);
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    format!(
        "#!/bin/sh\n{header}#\n\
# 1) Shell: run this file, or paste the next line into a terminal (ROS 2, flags by name):\n\
ros2 run tf2_ros static_transform_publisher {cmd}\n\
#\n\
# 2) Python launch file: paste the Node below into the list returned by\n\
#    generate_launch_description() of your *.launch.py\n\
#    (with: from launch_ros.actions import Node):\n\
#\n\
# Node(\n\
#     package='tf2_ros',\n\
#     executable='static_transform_publisher',\n\
#     name='{name}_static_tf',\n\
#     arguments=[{list}],\n\
# ),\n",
        header = header(result, ExportFormat::Tf2Ros2, frames, "# "),
        cmd = args.join(" "),
        name = identifier(&joint_name(frames)),
        list = quoted.join(", "),
    )
}

/// ROS 1: `rosrun tf2_ros static_transform_publisher x y z yaw pitch roll
/// parent child` (positional, YAW PITCH ROLL) and a commented roslaunch line.
pub fn tf_ros1(result: &ResultFile, frames: &Frames, pose: &Pose) -> String {
    let [x, y, z] = pose.xyz_m.map(num);
    let [roll, pitch, yaw] = pose.rpy_rad.map(num);
    let args = format!(
        "{x} {y} {z} {yaw} {pitch} {roll} {} {}",
        frames.parent, frames.child
    );
    format!(
        "#!/bin/sh\n{header}#\n\
# ROS 1 static_transform_publisher TAKES ITS ANGLES IN THE ORDER YAW PITCH ROLL,\n\
# NOT ROLL PITCH YAW: the arguments are  x y z YAW PITCH ROLL parent_frame child_frame.\n\
# (Swapping them is a known source of wrong calibrations.)\n\
#\n\
# 1) Shell: run this file, or paste the next line into a terminal (ROS 1):\n\
rosrun tf2_ros static_transform_publisher {args}\n\
#\n\
# 2) roslaunch: paste the node below inside <launch> ... </launch> of your .launch file:\n\
#\n\
# <node pkg=\"tf2_ros\" type=\"static_transform_publisher\" name=\"{name}_static_tf\" args=\"{args}\"/>\n",
        header = header(result, ExportFormat::TfRos1, frames, "# "),
        name = identifier(&joint_name(frames)),
    )
}

/// Autoware's `sensor_kit_calibration.yaml` layout: `parent: child: x .. yaw`.
pub fn autoware_yaml(result: &ResultFile, frames: &Frames, pose: &Pose) -> String {
    let [x, y, z, roll, pitch, yaw] = pose.to_vector().map(yaml_float);
    format!(
        "{header}#\n# Layout of Autoware's sensor_kit_calibration.yaml (parent frame, then child frame).\n\
{parent}:\n  {child}:\n    x: {x}\n    y: {y}\n    z: {z}\n    roll: {roll}\n    pitch: {pitch}\n    yaw: {yaw}\n",
        header = header(result, ExportFormat::AutowareYaml, frames, "# "),
        parent = frames.parent,
        child = frames.child,
    )
}

/// A number YAML (and a typed ROS 2 parameter) reads as a float: `0` → `0.0`.
fn yaml_float(v: f64) -> String {
    let text = num(v);
    if text.contains(['.', 'e', 'E']) || !v.is_finite() {
        text
    } else {
        format!("{text}.0")
    }
}
