"""Robot model, inverse kinematics, trajectories and collision checks for the cell.

This room knows arms, grippers, tables and cameras as rigid bodies; it knows
nothing of towels.
"""
