"""Motion controllers behind the drive and rotate leaves: path following, rotation, stuck detection.

Pure functions and small state machines on `mapping.geometry` poses.
"""
