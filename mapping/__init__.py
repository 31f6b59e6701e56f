"""The robot's picture of the building: grids, frontiers, planning, rooms and the semantic map.

Pure numpy/scipy code; it may use `perception`'s sensor types and nothing above it.
"""
