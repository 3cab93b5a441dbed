"""The robot: parameters, geometry, the dynamics' kernels, trajectories, kinematics."""
