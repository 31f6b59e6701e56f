"""Sensor data types and the robot's perception: depth to laser, stitching, place classification.

Depends on numpy, OpenCV and torch only: no py_trees, no ROS, no simulator.
"""
