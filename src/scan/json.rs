//! The JSON scan file (shaped like ROS `sensor_msgs/LaserScan`).
