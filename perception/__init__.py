"""Depth frame to the towel's edges and junctions (seed paper, Section II-A).

Pure functions on numpy arrays; no file, robot or simulation access.
"""
