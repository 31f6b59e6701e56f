"""The ROS 2 side of the mission: message conversions (pure, against the rosbags typestore's
ROS 2 definitions, no ROS installation needed) and, imported lazily, the rclpy backend."""
