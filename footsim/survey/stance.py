"""The stance a survey repeats: one of the paper's cases, or a stance of its own inputs (a CSV).

    stance = stance_mod.of_case("walk")
    stance, values = stance_mod.of_file(Path("my_stance.csv"), values)    # values["T"]: the file's span
    stance_mod.check_variable("E", stance)                                # InputError if it cannot vary

An inputs file is a CSV (comma-separated) whose header names ``time_s``, one of ``weight_share``
(0-1) or ``effective_mass_kg`` (w = M / M_max), and optionally ``theta1_deg`` (without it, the
preset's linear leg angle); other columns are ignored; the stance lasts the span of ``time_s``.
This reader is the survey's own, minimal, until ``simulate.py --inputs`` (footsim.stance_inputs)
provides the shared one.
"""
from __future__ import annotations

import csv
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from footsim import batch, params
from footsim.errors import InputError
from footsim.inputs import Inputs

TIME, SHARE, MASS, THETA1 = "time_s", "weight_share", "effective_mass_kg", "theta1_deg"
DISCRETE = ("n_spheres", *params.CHOICES)
"""Parameters that are choices or whole numbers: set them with --set, not --vary."""
CASE_ONLY = {"M_run": "run", "impact_velocity_factor": "impact"}
"""Parameters that act on one case only."""


@dataclass(frozen=True)
class Stance:
    """What footsim.batch.summaries needs besides the parameters, and what may not vary."""

    case: str | None                  # walk, impact, run; None: an inputs file
    label: str                        # the case, or the file's name
    table: batch.Table
    T: float | None                   # the file's span [s]; None for a case (T is a parameter)
    fixed: dict[str, str] = field(default_factory=dict)   # name: why it cannot vary here
    sha256: str = ""                  # of the inputs file


def of_case(case: str) -> Stance:
    """A case of the paper (footsim.simulation.CASES)."""
    fixed = {n: f"it acts on the {c} case only" for n, c in CASE_ONLY.items() if c != case}
    return Stance(case, case, batch.case_table(case), None, fixed)


def of_file(path: Path, values: dict[str, float]) -> tuple[Stance, dict[str, float]]:
    """The stance of an inputs file, and ``values`` with T its span; InputError naming the line."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"--inputs {path}: cannot read it ({exc.strerror})") from None
    try:
        rows = list(csv.reader(data.decode("utf-8-sig").splitlines()))
    except UnicodeDecodeError:
        raise InputError(f"--inputs {path}: not a text (UTF-8) file") from None
    header = [h.strip() for h in rows[0]] if rows else []
    if TIME not in header or (SHARE in header) == (MASS in header):
        raise InputError(f"--inputs {path}: the header must name {TIME} and one of {SHARE} or {MASS} "
                         f"(optional: {THETA1}); it has {', '.join(header) or 'nothing'}")
    share_col = SHARE if SHARE in header else MASS
    cols = [TIME, share_col, *([THETA1] if THETA1 in header else [])]
    lines = [k for k, r in enumerate(rows[1:], start=2) if any(x.strip() for x in r)]
    table = np.array([[_number(rows[k - 1], header.index(c), c, path, k) for c in cols]
                      for k in lines]).reshape(-1, len(cols))
    if len(table) < 2:
        raise InputError(f"--inputs {path}: needs at least two rows of inputs")
    t = table[:, 0]
    for k in np.flatnonzero(np.diff(t) <= 0):
        raise InputError(f"--inputs {path}: line {lines[k + 1]}: {TIME} = {float(t[k + 1])!r} does not increase")
    w = table[:, 1] if share_col == SHARE else table[:, 1] / values["M_max"]
    for k in np.flatnonzero((w < 0) | (w > 1)):
        what = (f"{SHARE} = {float(w[k])!r}" if share_col == SHARE else
                f"{MASS} = {float(table[k, 1])!r} kg (M_max = {values['M_max']:g} kg)")
        raise InputError(f"--inputs {path}: line {lines[k]}: {what}: the share lies in [0, 1]")
    span = float(t[-1] - t[0])
    theta = (np.radians(table[:, 2]) if THETA1 in header else
             values["theta1_start"] + (values["theta1_end"] - values["theta1_start"]) * (t - t[0]) / span)
    v = dict(values, T=span)
    params.check(v, f"--inputs {path}")
    fixed = {"T": "the stance lasts the inputs file's span",
             "theta1_start": "the leg angle is tabulated once from the inputs file",
             "theta1_end": "the leg angle is tabulated once from the inputs file",
             **({"M_max": f"the weight share is {MASS} / M_max, tabulated once"} if share_col == MASS else {}),
             **{n: "it acts on a case of the paper only" for n in CASE_ONLY}}
    table_ = batch.inputs_table(Inputs(t - t[0], w, theta))
    return Stance(None, path.name, table_, span, fixed, hashlib.sha256(data).hexdigest()), v


def _number(row: list[str], col: int, name: str, path: Path, line: int) -> float:
    text = row[col].strip() if col < len(row) else ""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--inputs {path}: line {line}: {name} = {text!r} is not a number") from None
    if not math.isfinite(value):
        raise InputError(f"--inputs {path}: line {line}: {name} = {text!r} is not finite")
    return value


def check_variable(name: str, stance: Stance) -> None:
    """Refuse a name ``--vary`` cannot take: unknown, discrete, derived, or fixed by the stance."""
    names = set(params.units()) - set(params.DERIVED) - set(DISCRETE)
    if name in DISCRETE:
        raise InputError(f"--vary {name}: cannot be varied (a discrete choice; set it with --set)")
    if name in params.DERIVED:
        raise InputError(f"--vary {name}: cannot be varied (it is {params.DERIVED[name]})")
    if name not in names:
        raise InputError(f"--vary {name}: unknown parameter (variable: {', '.join(sorted(names))})")
    if name in stance.fixed:
        raise InputError(f"--vary {name}: cannot be varied in this survey ({stance.fixed[name]})")

