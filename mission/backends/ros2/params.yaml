# Parameters of the semantic_explorer node (`semantic-explorer ros2 run --params FILE`, or the
# launch file). Frames follow REP 105; topics are common RGB-D driver / Nav2 defaults.
semantic_explorer:
  ros__parameters:
    map_frame: map
    odom_frame: odom
    base_frame: base_link
    use_map_frame: true        # a SLAM node publishes map -> odom; false: map = odom
    twist_stamped: false       # true: cmd_vel is geometry_msgs/TwistStamped (Jazzy's Nav2)
    tick_rate_hz: 10.0         # tree ticks
    map_rate_hz: 1.0           # /map and frontier markers
    tree_rate_hz: 2.0          # tree snapshot JSON
    max_age_s: 0.5             # older sensor data is not used
    camera_mount: [0.0, 0.0, 0.5, 0.0, 0.0]   # x, y, z [m], yaw, pitch [rad] on base_link
    out_dir: out/ros2          # places/NNN and maps, as `run` writes them
    model: ""                  # classifier checkpoint; empty: the shipped model
    mission_config: ""         # a `run --config` YAML for the tree (its mission: section unused)
    topics:
      color: /camera/color/image_raw
      depth: /camera/aligned_depth_to_color/image_raw   # depth registered to colour
      camera_info: /camera/color/camera_info
      odom: /odom
      tf: /tf
      bumper: ""               # std_msgs/Bool on contact; empty: none
      scan: ""                 # a real laser instead of the virtual scan, e.g. /scan; empty: none
      slam_map: ""             # slam_toolbox's map instead of the tree's grid, e.g. /slam/map
      cmd_vel: /cmd_vel
      map: /map
      semantic_map: /semantic_map
      frontiers: /semantic_explorer/frontiers
      panorama: /semantic_explorer/panorama
      place: /semantic_explorer/place
      tree: /semantic_explorer/tree
