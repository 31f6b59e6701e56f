"""Robot backends implementing `behaviours.ports`: the embedded simulator (default) and ROS 2."""
