"""Files the commands write, each whole or not at all.

Written next to the target under a hidden name and renamed into place, so a
reader (or a crash) never sees half a file.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.errors import ConfigError, UnfoldTowelError


class OutputError(UnfoldTowelError):
    """An output file that cannot be written."""


def write_all(files: dict[Path, bytes]) -> None:
    """Write every file or none: all are staged beside their targets first, then renamed."""
    for path in files:
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise OutputError(f"cannot write {path}: folder {folder} does not exist")
    staged: list[tuple[str, Path]] = []
    try:
        for path, data in files.items():
            handle, staging = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
            staged.append((staging, path))
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.chmod(staging, 0o666 & ~_umask())  # as open() would make it, not mkstemp's 0600
    except BaseException:
        for staging, _ in staged:
            Path(staging).unlink(missing_ok=True)
        raise
    for staging, path in staged:
        os.replace(staging, path)


def check_writable_parent(path: Path, option: str) -> None:
    """Refuse, before anything moves, an output the command line names whose folder
    cannot be written (a usage error: exit 2)."""
    parent = path.absolute().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise ConfigError(option, f"cannot create {path}: {parent} is not a writable folder")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def json_bytes(data: Any) -> bytes:
    return (json.dumps(data, indent=1) + "\n").encode()


def png_bytes(image: npt.NDArray[np.uint8]) -> bytes:
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise OutputError("cannot encode the picture as PNG")
    return bytes(encoded.tobytes())
