"""The project's root exception and the errors every room may raise.

Each error is meant to be shown to a person as one line, so messages name
what is wrong and, where there is one, the fix.
"""


class UnfoldTowelError(Exception):
    """Root of every error this project raises on purpose."""


class ConfigError(UnfoldTowelError):
    """A cell or scenario file is invalid; the message starts with the key path."""

    def __init__(self, key_path: str, message: str) -> None:
        self.key_path = key_path
        self.message = message
        super().__init__(f"{key_path}: {message}" if key_path else message)


class PerceptionError(UnfoldTowelError):
    """A depth frame that cannot give towel features: malformed, empty, mismatched with
    its camera, or showing no towel below the gripper. The message says which."""


class TopologyError(UnfoldTowelError):
    """Features that cannot be read as a hanging towel: no layer closes, a junction names
    an edge it does not touch, or the grasp pixel is off the towel. The message says which."""


class HardwareError(UnfoldTowelError):
    """A device failed or refused: a camera that timed out, an arm that faulted, a gripper
    that lost what it held. The task stops the cell and the command exits 3."""


class SafetyError(UnfoldTowelError):
    """A command the safety layer refused before any device saw it; the message names
    the limit and by how much it is exceeded."""
