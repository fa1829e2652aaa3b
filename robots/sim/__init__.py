"""The simulated world: MuJoCo cloth in mocap grippers, a structured-light depth
camera with its noise model, a fast layered towel generator, and ground truth
for judging. Ground truth never leaves this package except to benchmarks.
"""
