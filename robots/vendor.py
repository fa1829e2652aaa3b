"""Vendor SDKs, imported only when a real device is opened.

The drivers' SDKs are optional extras, so a cell config validates, and the sim
and the tests run, where none is installed. :func:`vendor` is the one place
that imports them; its error says which extra to install.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import HardwareError

EXTRAS: dict[str, tuple[str, ...]] = {
    "ur": ("rtde_control", "rtde_receive", "dashboard_client"),
    "realsense": ("pyrealsense2",),
    "openni": ("openni",),
}
"""Each extra of the distribution and the modules it brings."""


def vendor(module: str) -> ModuleType:
    """``import module``, or a HardwareError naming the extra that installs it."""
    extra = next(name for name, modules in EXTRAS.items() if module in modules)
    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise HardwareError(
            f"the {extra} driver needs '{module}' ({error}): pip install 'unfold-towel[{extra}]'"
        ) from None


def extras_needed(config: CellConfig) -> list[str]:
    """The extras the config's devices need."""
    if config.devices is None:
        return []
    return ["ur", config.devices.camera.driver]


def missing_extras(config: CellConfig) -> list[str]:
    """The needed extras with a module not installed here (found without importing it)."""
    return [
        extra
        for extra in extras_needed(config)
        if any(importlib.util.find_spec(module) is None for module in EXTRAS[extra])
    ]
