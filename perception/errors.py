"""The one error perception raises: the frame cannot give towel features."""

from unfold_towel.errors import UnfoldTowelError


class PerceptionError(UnfoldTowelError):
    """Bad depth input or nothing to see; the message says which, in one line."""
