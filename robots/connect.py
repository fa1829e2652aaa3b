"""Connecting to a device over the network: retried until a timeout, then one line."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

from unfold_towel.errors import HardwareError

RETRY_S = 0.5
T = TypeVar("T")


def connect_with_retries(
    open_: Callable[[], T], what: str, port: int, timeout_s: float, hint: str
) -> T:
    """``open_()`` until it succeeds or ``timeout_s`` passes; then a HardwareError naming
    what could not be reached on which port, the last error, and ``hint``: the usual
    cause."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return open_()
        except (RuntimeError, OSError) as error:
            text = str(error).strip()
            last = text.splitlines()[0] if text else type(error).__name__
        if time.monotonic() + RETRY_S > deadline:
            raise HardwareError(
                f"cannot reach {what} on port {port} within {timeout_s:g} s ({last}): {hint}"
            )
        time.sleep(RETRY_S)


def run_manual_check(check: Callable[[], None]) -> None:
    """A driver's manual check script: a device problem is its one line and exit 1, not a
    traceback."""
    try:
        check()
    except HardwareError as error:
        raise SystemExit(str(error)) from None
