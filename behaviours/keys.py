"""Blackboard keys: absolute, namespaced, defined once. Trees and behaviours never spell one."""

from __future__ import annotations

# The robot
ROBOT_POSE = "/robot/pose"  # mapping.geometry.Pose2D, map frame
ROBOT_PATH = "/robot/path"  # list[tuple[float, float]], positions driven through [m]
ROBOT_BUMPED = "/robot/bumped"  # bool, the bumper as last read

# Sensing
SENSOR_CLEAR = "/sensors/clear"  # np.ndarray (N,) [m], per beam of SENSOR_SCAN: no-return clearing
SENSOR_CLEAR_FROM = "/sensors/clear_from"  # np.ndarray (N,) [m], per beam: clearing starts here
SENSOR_FRAME = "/sensors/frame"  # perception.sensors.DepthFrame, the latest sensing frame
SENSOR_SCAN = "/sensors/scan"  # perception.sensors.LaserScan, virtual scan of that frame

# Maps
MAP_OCCUPANCY = "/map/occupancy"  # mapping.occupancy.OccupancyGrid
MAP_SEMANTIC = "/map/semantic"  # mapping.semantic.SemanticMap

# Exploration
EXPLORE_GOAL = "/explore/goal"  # the selected frontier goal, or None
EXPLORE_COSTMAP = "/explore/costmap"  # (OccupancyGrid, its revision, CostMap) of the last choice
EXPLORE_PATH = "/explore/path"  # np.ndarray (N, 2) [m], map frame, to the goal
EXPLORE_BLACKLIST = "/explore/blacklist"  # goals that failed, with their time
EXPLORE_FAILURE = "/explore/failure"  # str, why the last drive failed ("" when none)
EXPLORE_EXHAUSTED = "/explore/exhausted"  # "" while frontiers remain, else the reason
EXPLORE_SQUEEZE = "/explore/squeeze"  # bool, the goal is reachable only along the robot's trail

# The place being observed
PLACE_VIEWS = "/place/views"  # list[perception.sensors.RgbdFrame], the 8 views
PLACE_YAWS = "/place/yaws"  # list[float], yaw [rad] of each view, increasing (unwrapped)
PLACE_POSE = "/place/pose"  # Pose2D where the sweep began
PLACE_PANORAMA = "/place/panorama"  # np.ndarray (H, W, 3) uint8
PLACE_STITCH = "/place/stitch"  # the stitcher's per-seam diagnostics
PLACE_CLASSIFICATION = "/place/classification"  # perception...Classification
PLACE_ROOMS = "/place/rooms"  # Future[mapping.semantic_map.RoomLayout] of the grid at capture
PLACE_COUNT = "/place/count"  # int, places finished so far

# The mission
MISSION_START = "/mission/start"  # Pose2D where the mission began
MISSION_TERMINATION = "/mission/termination"  # str, one of report.TERMINATION_REASONS or ""
