"""Uploaded recordings and inputs tables: checked for size and kind, kept in a temporary folder of
their own, removed when replaced or when the page closes.

    upload = uploads.save("walk.mot", data)    # an Upload (InputError: too large, unknown kind)
    upload.path                                # the file, in its temporary folder
    upload.remove()                            # the folder and the file gone
"""
from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from footsim.errors import InputError

LIMIT_BYTES = 50 * 2**20
"""Largest upload: 50 MiB (a C3D of several minutes of gait)."""
KINDS = (".csv", ".mot", ".sto", ".c3d")
"""What footsim simulate --inputs reads: inputs tables and recordings (CSV), OpenSim, C3D."""


@dataclass
class Upload:
    """One uploaded file in its own temporary folder."""

    name: str
    path: Path

    def remove(self) -> None:
        """Delete the file and its folder (again: nothing)."""
        shutil.rmtree(self.path.parent, ignore_errors=True)


def save(name: str, data: bytes) -> Upload:
    """Write an upload into a new temporary folder under its own base name.

    Raises
    ------
    InputError
        More than :data:`LIMIT_BYTES`, an empty file, or a kind footsim does not read.
    """
    base = Path(name).name
    if Path(base).suffix.lower() not in KINDS:
        raise InputError(f"{base}: not a recording or inputs table (footsim reads {', '.join(KINDS)})")
    if len(data) > LIMIT_BYTES:
        raise InputError(f"{base}: {len(data) / 2**20:.1f} MiB is larger than the upload limit of "
                         f"{LIMIT_BYTES // 2**20} MiB")
    if not data:
        raise InputError(f"{base}: the file is empty")
    folder = Path(tempfile.mkdtemp(prefix="footsim-studio-"))
    path = folder / base
    path.write_bytes(data)
    return Upload(base, path)
