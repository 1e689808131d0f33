//! How the pose messages are declared in a bag: ROS 1 type names, md5sums
//! and message definitions, ROS 2 type names and `ros2msg` schema texts
//! (comments left out: neither the md5sum nor a reader depends on them).

use super::write::MessageType;

/// The `===` line that separates a definition from its dependencies.
macro_rules! sep {
    () => {
        "\n================================================================================\nMSG: "
    };
}

macro_rules! header1 {
    () => {
        concat!(
            sep!(),
            "std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
        )
    };
}

macro_rules! header2 {
    () => {
        concat!(
            sep!(),
            "std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n",
            sep!(),
            "builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
        )
    };
}

macro_rules! vec3_quat {
    ($p:literal) => {
        concat!(
            sep!(),
            $p,
            "Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n",
            sep!(),
            $p,
            "Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
        )
    };
}

macro_rules! pose {
    ($p:literal) => {
        concat!(
            sep!(),
            $p,
            "Pose\nPoint position\nQuaternion orientation\n",
            sep!(),
            $p,
            "Point\nfloat64 x\nfloat64 y\nfloat64 z\n",
            sep!(),
            $p,
            "Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
        )
    };
}

macro_rules! pose_cov {
    ($p:literal) => {
        concat!(
            sep!(),
            $p,
            "PoseWithCovariance\nPose pose\nfloat64[36] covariance\n",
            pose!($p)
        )
    };
}

/// `tf2_msgs/TFMessage`.
pub const TF_MESSAGE: MessageType = MessageType {
    ros1_name: "tf2_msgs/TFMessage",
    ros1_md5: "94810edda583a504dfda3829e70d7eec",
    ros1_definition: concat!(
        "geometry_msgs/TransformStamped[] transforms\n",
        sep!(),
        "geometry_msgs/TransformStamped\nHeader header\nstring child_frame_id\nTransform transform\n",
        header1!(),
        sep!(),
        "geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n",
        vec3_quat!("geometry_msgs/")
    ),
    ros2_name: "tf2_msgs/msg/TFMessage",
    ros2_schema: concat!(
        "geometry_msgs/TransformStamped[] transforms\n",
        sep!(),
        "geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\nTransform transform\n",
        header2!(),
        sep!(),
        "geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n",
        vec3_quat!("geometry_msgs/")
    ),
};

/// `nav_msgs/Odometry`.
pub const ODOMETRY: MessageType = MessageType {
    ros1_name: "nav_msgs/Odometry",
    ros1_md5: "cd5e73d190d741a2f92e81eda573aca7",
    ros1_definition: concat!(
        "Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
        header1!(),
        pose_cov!("geometry_msgs/"),
        sep!(),
        "geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n",
        sep!(),
        "geometry_msgs/Twist\nVector3 linear\nVector3 angular\n",
        sep!(),
        "geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    ),
    ros2_name: "nav_msgs/msg/Odometry",
    ros2_schema: concat!(
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
        header2!(),
        pose_cov!("geometry_msgs/"),
        sep!(),
        "geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n",
        sep!(),
        "geometry_msgs/Twist\nVector3 linear\nVector3 angular\n",
        sep!(),
        "geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    ),
};

/// `geometry_msgs/PoseStamped`.
pub const POSE_STAMPED: MessageType = MessageType {
    ros1_name: "geometry_msgs/PoseStamped",
    ros1_md5: "d3812c3cbc69362b77dc0b19b345f8f5",
    ros1_definition: concat!(
        "Header header\nPose pose\n",
        header1!(),
        pose!("geometry_msgs/")
    ),
    ros2_name: "geometry_msgs/msg/PoseStamped",
    ros2_schema: concat!(
        "std_msgs/Header header\nPose pose\n",
        header2!(),
        pose!("geometry_msgs/")
    ),
};

/// `geometry_msgs/PoseWithCovarianceStamped`.
pub const POSE_WITH_COVARIANCE_STAMPED: MessageType = MessageType {
    ros1_name: "geometry_msgs/PoseWithCovarianceStamped",
    ros1_md5: "953b798c0f514ff060a53a3498ce6246",
    ros1_definition: concat!(
        "Header header\nPoseWithCovariance pose\n",
        header1!(),
        pose_cov!("geometry_msgs/")
    ),
    ros2_name: "geometry_msgs/msg/PoseWithCovarianceStamped",
    ros2_schema: concat!(
        "std_msgs/Header header\nPoseWithCovariance pose\n",
        header2!(),
        pose_cov!("geometry_msgs/")
    ),
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definitions_name_their_dependencies_once_each() {
        for t in [
            TF_MESSAGE,
            ODOMETRY,
            POSE_STAMPED,
            POSE_WITH_COVARIANCE_STAMPED,
        ] {
            for text in [t.ros1_definition, t.ros2_schema] {
                let mut names: Vec<&str> = text
                    .lines()
                    .filter_map(|l| l.strip_prefix("MSG: "))
                    .collect();
                let n = names.len();
                names.sort_unstable();
                names.dedup();
                assert_eq!(names.len(), n, "{}: a dependency repeated", t.ros1_name);
                assert!(text.contains("MSG: std_msgs/Header"), "{}", t.ros1_name);
            }
            assert_eq!(t.ros1_md5.len(), 32);
            assert!(t.ros2_name.contains("/msg/"));
        }
        assert!(ODOMETRY.ros2_schema.contains("int32 sec"));
        assert!(ODOMETRY.ros1_definition.contains("uint32 seq"));
    }
}
