"""unfold-towel: unfold a towel hanging from one gripper of a dual-arm cell.

The repository's rooms are subpackages of this one import root:
``unfold_towel.perception``, ``unfold_towel.topology``, ``unfold_towel.arms``,
``unfold_towel.robots``, ``unfold_towel.tasks`` and ``unfold_towel.configs``.
This package itself holds only the vocabulary they share.
"""

__version__ = "0.1.0"
