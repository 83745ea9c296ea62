"""Write a simulation's results: one CSV per case and summary.json, atomically (all or nothing)."""
from __future__ import annotations

import csv
import json
import math
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np

from footsim.model.simulation import Result

COLUMNS: tuple[tuple[str, str, float], ...] = (
    # (CSV column, output channel, scale from SI)
    ("time_s", "", 1.0),
    ("q1_m", "q1_m", 1.0), ("q2_m", "q2_m", 1.0), ("q3_m", "q3_m", 1.0),
    ("theta1_deg", "theta1_rad", 180.0 / math.pi), ("theta2_deg", "theta2_rad", 180.0 / math.pi),
    ("contact_force_N", "contact_force_N", 1.0), ("contact_x_m", "contact_x_m", 1.0),
    ("active", "active", 1.0), ("effective_mass_kg", "effective_mass_kg", 1.0),
    ("lever_arm_m", "lever_arm_m", 1.0), ("delta_q2_m", "delta_q2_m", 1.0),
    ("u1_m_s", "u1_m_s", 1.0), ("u3_m_s", "u3_m_s", 1.0), ("eq6_residual_Nm", "eq6_residual_Nm", 1.0),
)
"""``active`` is the arc (1 heel, 2 mid-foot, 3 toe) or, in sphere mode, the sphere number."""


def write_csv(path: Path, r: Result) -> None:
    """One row per time step, the unit in every column name."""
    cols = [r.time if not ch else r.channels[ch] * scale for _, ch, scale in COLUMNS]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([name for name, _, _ in COLUMNS])
        for row in np.column_stack(cols):
            w.writerow([f"{v:.10g}" for v in row])


def write_summary(path: Path, results: list[Result]) -> None:
    """summary.json: one object per case with the paper's numbers."""
    path.write_text(json.dumps({r.case: r.summary for r in results}, indent=2) + "\n")


@contextmanager
def staged(out: Path) -> Iterator[Path]:
    """A scratch folder beside ``out`` whose files move into ``out`` only if the block succeeds."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        yield tmp
        out.mkdir(exist_ok=True)
        for f in tmp.iterdir():
            shutil.move(str(f), out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
