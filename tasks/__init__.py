"""The unfolding state machine and the command line: the only room that wires the others."""
