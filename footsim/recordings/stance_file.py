"""A stance from a file: an inputs table (CSV) or a force-plate recording, checked, as model inputs.

    stance = stance_file.load("mystance.csv", values)                        # an inputs table
    stance = stance_file.load("walk.mot", values, RecordingOptions(stance=2, mass=72.6))
    result = simulation.simulate_stance(stance.name, stance.values, stance.inputs)

An inputs table is a CSV (comma, semicolon or tab) whose header names ``time_s``, one of
``weight_share`` (0-1) or ``effective_mass_kg`` (w = M / M_max), and optionally ``theta1_deg``
(without it: the preset's linear leg angle from theta1_start to theta1_end over the span); other
columns are ignored. The stance lasts the span of ``time_s``, shifted to start at 0. Any other file
(no such column, or .mot, .sto, .c3d) is a force-plate recording, read and conditioned as identify.py
reads it (:mod:`footsim.recordings.conditioning`: zero offsets, filters): the stance from :mod:`footsim.recordings.stances`, M(t) from the other foot
(:func:`footsim.recordings.contralateral.stance_share`), M_max = body mass - m_p, T the stance's duration,
theta1(t) the recording's measured leg angle where the options name one (``leg_angle_col``,
``shank_markers``: :func:`footsim.recordings.readers.leg_angle`), else the preset's linear one.
``FileStance.leg_angle`` says which. Bad input raises InputError naming the file and line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from footsim.errors import InputError
from footsim.model.prescribed import Inputs, check_stages, linear_theta1, with_leg_angle
from footsim.model.params import MAX_STEPS
from footsim.model.simulation import steps
from footsim.recordings import conditioning, contralateral, readers, stances
from footsim.recordings.options import RecordingOptions
from footsim.recordings.recording import Recording

TIME, SHARE, MASS, THETA1 = "time_s", "weight_share", "effective_mass_kg", "theta1_deg"
TABLE_COLUMNS = (SHARE, MASS, THETA1)
"""A CSV whose header names one of these is an inputs table."""
MIN_SPAN_STEPS = 10
"""A stance spans at least this many RK4 steps."""
MAX_THETA1_DEG = 90.0
PRESET_LEG_ANGLE = "preset (linear from theta1_start to theta1_end)"


@dataclass(frozen=True)
class FileStance:
    """One stance ready to simulate."""

    name: str                  # names the outputs: the file's stem (and the stance number)
    source: str                # the file as given
    label: str                 # names the stance in titles: the file's name (and the stance number)
    values: dict[str, float]   # the parameters with T (and M_max of a recording's body mass)
    inputs: Inputs             # w [-] and theta1 [rad], time from heel strike [s]
    description: str           # one line: what the stance is and where M(t) and theta1(t) come from
    notes: tuple[str, ...] = ()  # what was assumed (a cropped stance, a completed weight share)
    leg_angle: str = PRESET_LEG_ANGLE  # where theta1(t) comes from: "column 'theta1_deg'", "markers K, A"


def load(path: str | Path, values: dict[str, float], options: RecordingOptions | None = None) -> FileStance:
    """The stance of ``path``: an inputs table or a recording (module docstring)."""
    options = options or RecordingOptions()
    if is_inputs_table(path):
        options.refuse_without_recording(f"{path} (an inputs table)")
        return read_table(path, values)
    try:
        rec = conditioning.read(str(path), options.checked())
    except InputError as exc:
        if not _has_header(path) or options.given():
            raise
        raise InputError(f"{path}: neither an inputs table (header: {TIME} and {SHARE} or {MASS}, optionally "
                         f"{THETA1}) nor a force-plate recording ({exc.template})") from None
    return from_recording(rec, values, options)


def is_inputs_table(path: str | Path) -> bool:
    """True for a CSV whose first line names a column of :data:`TABLE_COLUMNS`."""
    return bool(set(header(path)) & set(TABLE_COLUMNS))


def header(path: str | Path) -> list[str]:
    """The cells of a text file's first line; none for .mot, .sto, .c3d or an unreadable file (the
    recording reader says what is wrong with it)."""
    if Path(path).suffix.lower() in (*readers.OPENSIM_SUFFIXES, readers.C3D_SUFFIX):
        return []
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            first = fh.readline()
    except (OSError, UnicodeDecodeError):
        return []
    return readers.split(first, readers.line_separator(first))


def _has_header(path: str | Path) -> bool:
    """The first line names columns (a headerless CSV is a recording)."""
    cells = header(path)
    return bool(cells) and not any(readers.is_number(c) for c in cells)


def read_table(path: str | Path, values: dict[str, float]) -> FileStance:
    """An inputs table as a stance (module docstring)."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{name}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{name}: cannot read the file as UTF-8 text ({exc})") from None
    lines = [(k + 1, line) for k, line in enumerate(text.splitlines()) if line.strip()]
    if not lines:
        raise InputError(f"{name}: the file is empty")
    sep = readers.line_separator(lines[0][1])
    header = readers.split(lines[0][1], sep)
    if TIME not in header:
        raise InputError(f"{name}, line {lines[0][0]}: missing column {TIME} (columns: {', '.join(header)})")
    if SHARE in header and MASS in header:
        raise InputError(f"{name}, line {lines[0][0]}: both {SHARE} and {MASS}; give one")
    if SHARE not in header and MASS not in header:
        raise InputError(f"{name}, line {lines[0][0]}: missing column {SHARE} or {MASS} (columns: {', '.join(header)})")
    used = [c for c in (TIME, SHARE, MASS, THETA1) if c in header]
    rows = lines[1:]
    if len(rows) < 2:
        raise InputError(f"{name}: {len(rows)} data row{'s' * (len(rows) != 1)}, a stance needs at least 2")
    table = {c: np.empty(len(rows)) for c in used}
    for k, (number, line) in enumerate(rows):
        cells = readers.split(line, sep)
        if len(cells) != len(header):
            raise InputError(f"{name}, line {number}: {len(cells)} fields, expected {len(header)} as in the header")
        for c in used:
            table[c][k] = readers.number(cells[header.index(c)], f"{name}, line {number}, column {c!r}")
    where = lambda k: f"{name}, line {rows[k][0]}"  # noqa: E731
    mass_column = MASS in table
    m_max = values["M_max"]
    if mass_column:
        mass = table[MASS]
        k = int(np.argmin(mass))
        if mass[k] < 0:
            raise InputError(f"{where(k)}: {MASS} = {mass[k]:g} is negative")
        k = int(np.argmax(mass))
        if mass[k] > m_max:
            raise InputError(f"{where(k)}: {MASS} = {mass[k]:g} exceeds M_max = {m_max:g} kg (raise it with "
                             "$set M_max=KG)")
        share = mass / m_max
    else:
        share = table[SHARE]
    theta1 = np.radians(table[THETA1]) if THETA1 in table else None
    inputs, T = _inputs(table[TIME], share, theta1, values, name, where, MASS if mass_column else SHARE, THETA1)
    described = (f"M(t) = max(M_max w, M_min), w = {MASS} / M_max (M_max = {m_max:g} kg)" if mass_column
                 else f"M(t) = max(M_max w, M_min), w = {SHARE} (M_max = {m_max:g} kg)")
    leg = f"leg angle from {THETA1}" if theta1 is not None else (
        "leg angle linear from theta1_start to theta1_end (no theta1_deg column)")
    return FileStance(Path(name).stem, name, Path(name).name, dict(values, T=T), inputs,
                      f"{name}: {T:g} s stance; {described}; {leg}",
                      leg_angle=f"column {THETA1!r}" if theta1 is not None else PRESET_LEG_ANGLE)


def from_inputs(inputs: Inputs, values: dict[str, float], name: str = "inputs") -> FileStance:
    """An :class:`Inputs` table (w [-], theta1 [rad]) checked as a stance: its span, shifted to 0."""
    arrays = [np.array(a, dtype=float).ravel() for a in (inputs.time, inputs.weight_share, inputs.theta1)]
    if len({a.size for a in arrays}) != 1:
        raise InputError(f"{name}: time, weight_share and theta1 differ in length "
                         f"({', '.join(str(a.size) for a in arrays)})")
    if arrays[0].size < 2:
        raise InputError(f"{name}: {arrays[0].size} rows, a stance needs at least 2")
    for label, a in zip(("time", "weight_share", "theta1"), arrays):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(f"{name}, row {bad[0]}: {label} = {a[bad[0]]} is not a finite number")
    time, share, theta1 = arrays
    checked, T = _inputs(time, share, theta1, values, name, lambda k: f"{name}, row {k}", "weight_share", "theta1")
    return FileStance(name, name, name, dict(values, T=T), checked, f"{name}: {T:g} s stance from an Inputs table")


def _inputs(time: np.ndarray, share: np.ndarray, theta1: np.ndarray | None, values: dict[str, float],
            source: str, where, share_label: str, theta1_label: str) -> tuple[Inputs, float]:
    """The checked inputs of ``source``, time shifted to start at 0, and their span T [s]; ``theta1``
    [rad] (None: the preset's linear leg angle); ``where(k)`` names row k in a message, the labels
    the columns."""
    bad = np.flatnonzero(np.diff(time) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise InputError(f"{where(k)}: {TIME} = {time[k]:g} s does not increase (previous {time[k - 1]:g} s)")
    bad = np.flatnonzero((share < 0) | (share > 1))
    if bad.size:
        k = int(bad[0])
        raise InputError(f"{where(k)}: {share_label} gives a weight share of {share[k]:g}, outside [0, 1]")
    if theta1 is not None:
        _check_theta1(theta1, where, theta1_label)
    T, dt = float(time[-1] - time[0]), values["dt"]
    if T < MIN_SPAN_STEPS * dt:
        raise InputError(f"{where(len(time) - 1)}: the stance spans {T:g} s, less than {MIN_SPAN_STEPS} RK4 steps "
                         f"(dt = {dt:g} s)")
    if T / dt > MAX_STEPS:
        raise InputError(f"{where(len(time) - 1)}: the stance spans {T:g} s, {T / dt:.3g} RK4 steps of {dt:g} s, "
                         f"more than {MAX_STEPS:.0e}")
    t = time - time[0]
    if theta1 is None:
        theta1 = linear_theta1(t, T, values["theta1_start"], values["theta1_end"])
    checked = Inputs(t, share, theta1)
    check_stages(checked.stages(dt, steps(dict(values, T=T))), dt, source)
    return checked, T


def _check_theta1(theta1: np.ndarray, where, label: str) -> None:
    """Refuse a leg angle [rad] beyond +-:data:`MAX_THETA1_DEG`; ``where(k)`` names point k, ``label`` its source."""
    bad = np.flatnonzero(np.abs(theta1) > math.radians(MAX_THETA1_DEG))
    if bad.size:
        k = int(bad[0])
        raise InputError(f"{where(k)}: {label} gives a leg angle of {math.degrees(theta1[k]):g} deg, "
                         f"outside +-{MAX_THETA1_DEG:g} deg")


def from_recording(rec: Recording, values: dict[str, float], options: RecordingOptions) -> FileStance:
    """One stance of a force-plate recording (:mod:`footsim.recordings.stances`), with the inputs
    identify.py fits it with: w(t) from the other plate (:mod:`footsim.recordings.contralateral`)."""
    o = options
    mass, mass_source = stances.body_mass(rec, o.mass, values["g"])
    v = dict(values, M_max=stances.effective_mass_max(mass, values, rec.path))
    s, number = _chosen(rec, o.stance)
    hs, T = s.heel_strike_s, s.toe_off_s - s.heel_strike_s
    if T < MIN_SPAN_STEPS * v["dt"]:
        raise InputError(f"{rec.path}: stance {number} lasts {T:g} s, less than {MIN_SPAN_STEPS} RK4 steps")
    v["T"] = T
    table = None
    if rec.contra is not None:
        weight = mass * values["g"]
        g = contralateral.gait(rec.time, rec.force, rec.contra, weight)
        table = contralateral.stance_share(rec, hs, T, weight, g, covers_end=not s.force_at_end)
    inputs = contralateral.inputs(table, T, v["theta1_start"], v["theta1_end"])
    name = f"{Path(rec.path).stem}_stance{number}"
    leg = "linear from theta1_start to theta1_end"
    if rec.leg is not None:
        t, theta1 = rec.leg.over(hs, hs + T, f"{rec.path}, stance {number}")
        inputs = with_leg_angle(inputs, t - hs, theta1)
        _check_theta1(inputs.theta1, lambda k: f"{rec.path}, stance {number} at {hs + inputs.time[k]:.3f} s",
                      f"the {rec.leg.source}")
        leg = f"from the {rec.leg.source}"
    description = (f"{rec.path}: stance {number} ({hs:.3f}-{hs + T:.3f} s, T = {T:.3f} s), "
                   f"force {rec.force_label!r}; body mass {mass:.1f} kg ({mass_source}); M(t) = max(M_max w, M_min), "
                   f"M_max = {v['M_max']:.1f} kg, w from the {contralateral.share_source(table)}; leg angle {leg}")
    completion = () if table is None else table.completion
    plateau = stances.plateau_warning(rec, [s], mass, values["g"])
    description += "; " + describe(rec.conditioning)
    notes = (*rec.notes, *([plateau] if plateau else []), *s.assumptions,
             *(f"{c['where']}: {c['reason']}" for c in completion))
    return FileStance(name, rec.path, f"{Path(rec.path).name}, stance {number}", v, inputs, description,
                      tuple(notes), rec.leg.source if rec.leg is not None else PRESET_LEG_ANGLE)


def describe(report: dict) -> str:
    """One line of what :mod:`footsim.recordings.conditioning` did (its ``report``): offsets, filters."""
    parts = []
    for plate, off in report.get("offsets", {}).items():
        if off.get("subtracted"):
            parts.append(f"{plate} offset {off['value_N']:.3g} N subtracted ({off['samples']} unloaded samples)")
        elif off.get("untouched"):
            parts.append(f"{plate} plate untouched, not used")
        else:
            parts.append(f"{plate} not zeroed")
    for plate, f in report.get("filters", {}).items():
        parts.append(f"{plate} low-pass {f['cutoff_Hz']:g} Hz" if f else f"{plate} not filtered")
    if report.get("time", "").startswith("resampled"):
        parts.append(report["time"])
    return ", ".join(parts)


def _chosen(rec: Recording, stance: int | str | None) -> tuple[stances.Stance, int]:
    """The stance ``stance`` (1-based; None: the recording's only one) and its number."""
    source = f"{rec.path}, column {rec.force_label!r}"
    found, _ = stances.numbered(rec.time, rec.force, source)
    if all(s.reason is not None for s in found) and stance is None:
        raise stances.none_usable(source)
    if stance is None:
        if len(found) > 1:
            raise InputError(f"{rec.path}: {len(found)} stances; choose one with $stance K (1-{len(found)})")
        k = 0
    else:
        cropped = sum(1 for s in found if s.reason is None and s.assumptions)
        (k,) = stances.select(len(found), str(stance), rec.path, cropped)
        if found[k].reason is not None:
            raise InputError(f"{source}: stance {k + 1} is {found[k].reason} (cut off by the recording?)")
    return found[k], k + 1

