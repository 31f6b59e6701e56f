"""Factories that compose behaviours into the mission tree, and tree rendering."""
