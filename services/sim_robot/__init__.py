"""Simulated UR5e-class robot: MuJoCo world, pinocchio controller, camera, task scenes."""
