"""The hardware interface (arms, grippers, depth camera) and its backends."""
