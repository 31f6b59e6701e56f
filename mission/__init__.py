"""The application: command line, configuration, the mission runner and the robot backends."""
