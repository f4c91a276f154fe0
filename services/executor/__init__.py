"""The executor: runs a compiled program on a robot through the robot interface."""
