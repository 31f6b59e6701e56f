"""Thin py_trees adapters between the blackboard, pure functions and the robot ports."""
