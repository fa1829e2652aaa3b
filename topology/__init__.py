"""Edges and junctions to layers, ranked configurations and a grasp target on the towel
(seed paper, Sections II-B and III). Pure; knows nothing of robots.
"""
