"""Read the vertical ground reaction force of a C3D file's force platforms (through ezc3d).

    rec = footsim.recordings.readers.read_recording("trial.c3d", force_col="1", contra_col="2")

Platforms are chosen by number (1-based, the order of FORCE_PLATFORM); by default platform 1 is
the prosthetic side and the other foot the first other platform (2). The time base is the analog
rate. The vertical force is the force normal to the platform, in the platform's own frame, from its
analog channels as ezc3d scales them (ANALOG:SCALE, OFFSET, GEN_SCALE), converted to N from
ANALOG:UNITS (N, nt, newton(s), daN, kN, lbf, any case); a mostly negative force (force on the plate)
is negated and its label gets a '-', as in the CSV reader. Platform types 1, 2 and 3 are read. C3D
gives a platform no side, so ``side`` cannot choose one. A body mass the file stores
(:data:`MASS_PARAMETERS`, e.g. SUBJECT:WEIGHT or PROCESSING:Bodymass) is the recording's
``stored_mass_kg``.
"""

from __future__ import annotations

from pathlib import Path

import ezc3d
import numpy as np

from footsim.errors import InputError
from footsim.recordings.recording import MIN_SAMPLES, Recording, check_unit, frozen, oriented

# rows of FORCE_PLATFORM:CHANNEL (0-based) whose sum is the vertical force, by FORCE_PLATFORM:TYPE:
# 1 (Fx Fy Fz X Y Tz) and 2 (Fx Fy Fz Mx My Mz): Fz; 3 (Kistler fx12 fx34 fy14 fy23 fz1..fz4): fz1..fz4
VERTICAL_ROWS = {1: (2,), 2: (2,), 3: (4, 5, 6, 7)}
NEWTONS_PER = {"N": 1.0, "NT": 1.0, "NEWTON": 1.0, "NEWTONS": 1.0, "DAN": 10.0, "KN": 1000.0,
               "LBF": 4.4482216152605}  # ANALOG:UNITS, upper case ('nt': older files)
MASS_PARAMETERS = (("SUBJECT", "WEIGHT"), ("SUBJECT", "MASS"), ("SUBJECT", "BODYMASS"), ("PROCESSING", "BODYMASS"),
                   ("PROCESSING", "WEIGHT"), ("PROCESSING", "MASS"))
"""Where files store the body mass [kg] (GROUP, PARAMETER; matched in any case), the first found is used."""
_EZC3D_ERRORS = (OSError, RuntimeError, ValueError, IndexError)  # how ezc3d reports a bad file


def read(
    path: str,
    time_col: str | None = None,
    force_col: str | None = None,
    contra_col: str | None = None,
    side: str | None = None,
) -> Recording:
    """Time [s] at the analog rate and vertical force [N] of platform ``force_col`` (default 1) and
    of ``contra_col`` (default: the first other platform, if any)."""
    if time_col is not None:
        raise InputError(f"{path}: a C3D file's time base is its analog rate; $time_col does not apply")
    if side is not None and force_col is None:
        raise InputError(f"{path}: C3D force platforms have no side; choose the prosthetic side's "
                         "platform by number ($force_col 1, 2, ...)")
    c3d = _open(path)
    count = _platform_count(path, c3d)
    force_n = _number(path, force_col, count, "force") if force_col else 1
    others = [k for k in range(1, count + 1) if k != force_n]
    contra_n = _number(path, contra_col, count, "contra") if contra_col else (others[0] if others else None)
    if contra_n == force_n:
        raise InputError(f"{path}: platform {force_n} chosen as both force and contra")
    time = _time(path, c3d)
    force, force_label = oriented(_vertical(path, c3d, force_n, time), f"platform {force_n}")
    check_unit(path, f"platform {force_n}", force)
    contra, contra_label = None, None
    if contra_n is not None:
        contra, contra_label = oriented(_vertical(path, c3d, contra_n, time), f"platform {contra_n}")
    mass, where = stored_mass(c3d)
    return Recording(path, frozen(time), frozen(force), frozen(contra), force_label, contra_label, mass, where)


def stored_mass(c3d: ezc3d.c3d) -> tuple[float | None, str | None]:
    """The body mass [kg] the file stores and where ('SUBJECT:WEIGHT'), or (None, None); zero or
    non-numeric values count as not stored."""
    groups = {g.upper(): g for g in c3d["parameters"]}
    for group, name in MASS_PARAMETERS:
        if group not in groups:
            continue
        params = c3d["parameters"][groups[group]]
        keys = {k.upper(): k for k in params if isinstance(params[k], dict)}
        if name not in keys:
            continue
        try:
            value = float(np.ravel(params[keys[name]]["value"])[0])
        except (TypeError, ValueError, IndexError):
            continue
        if np.isfinite(value) and value > 0:
            return value, f"{groups[group]}:{keys[name]}"
    return None, None


def _open(path: str) -> ezc3d.c3d:
    """The parsed file; a missing, empty or damaged one is an InputError."""
    if not Path(path).is_file():
        raise InputError(f"{path}: file not found")
    try:
        return ezc3d.c3d(path)
    except _EZC3D_ERRORS as err:
        reason = str(err).split(":")[0].split(". ")[0].rstrip(".")  # 'File is empty: iostream error'
        raise InputError(f"{path}: not a C3D file, or a damaged one ({reason})") from None


def _platform_count(path: str, c3d: ezc3d.c3d) -> int:
    """FORCE_PLATFORM:USED (ezc3d supplies 0 where the file has none), refused if zero."""
    used = int(np.ravel(c3d["parameters"]["FORCE_PLATFORM"]["USED"]["value"])[0])
    if used < 1:
        raise InputError(f"{path}: no force platforms (FORCE_PLATFORM:USED is {used})")
    return used


def _number(path: str, spec: str, count: int, role: str) -> int:
    """A platform number from an option: 1 .. count."""
    spec = str(spec).strip()
    if not spec.isdigit():
        raise InputError(f"{path}: {role} platform {spec!r}: C3D platforms are chosen by number (1-{count})")
    number = int(spec)
    if not 1 <= number <= count:
        plural = "s" * (count != 1)
        raise InputError(f"{path}: no force platform {number}; the file has {count} platform{plural} (1-{count})")
    return number


def _time(path: str, c3d: ezc3d.c3d) -> np.ndarray:
    """Sample times [s] of the analog channels, from the first frame on."""
    analogs = c3d["header"]["analogs"]
    rate = float(analogs["frame_rate"])
    samples = c3d["data"]["analogs"].shape[2]
    if not rate > 0:
        raise InputError(f"{path}: analog rate {rate:g} Hz; expected a positive rate")
    if samples < MIN_SAMPLES:
        raise InputError(f"{path}: only {samples} analog samples, need at least {MIN_SAMPLES}")
    return (analogs["first_frame"] + np.arange(samples)) / rate


def _vertical(path: str, c3d: ezc3d.c3d, number: int, time: np.ndarray) -> np.ndarray:
    """Vertical force [N] of platform ``number``: the sum of its vertical channels, in newtons."""
    group = c3d["parameters"]["FORCE_PLATFORM"]
    types = np.ravel(group["TYPE"]["value"])
    channel = np.asarray(group["CHANNEL"]["value"])
    if channel.ndim == 1:  # one platform, stored as a vector
        channel = channel[:, None]
    if types.size < number or channel.ndim != 2 or channel.shape[1] < number:
        raise InputError(f"{path}: FORCE_PLATFORM:TYPE or CHANNEL does not describe platform {number}")
    kind = int(types[number - 1])
    if kind not in VERTICAL_ROWS:
        raise InputError(f"{path}: force platform {number} is of TYPE {kind}; types 1, 2 and 3 are read")
    rows = VERTICAL_ROWS[kind]
    analogs = c3d["data"]["analogs"][0]
    if channel.shape[0] <= max(rows) or not all(1 <= channel[r, number - 1] <= len(analogs) for r in rows):
        raise InputError(f"{path}: FORCE_PLATFORM:CHANNEL of platform {number} names no analog channel "
                         f"(the file has {len(analogs)})")
    index = [int(channel[r, number - 1]) - 1 for r in rows]
    force = analogs[index].sum(axis=0) * _newtons_per_unit(path, c3d, number, index)
    bad = np.flatnonzero(~np.isfinite(force))
    if bad.size:
        raise InputError(f"{path}: platform {number}: not a finite force at {time[bad[0]]:g} s")
    return force


def _newtons_per_unit(path: str, c3d: ezc3d.c3d, number: int, index: list[int]) -> float:
    """Newtons per unit of the channels (ANALOG:UNITS; none given: newtons)."""
    units = c3d["parameters"]["ANALOG"]["UNITS"]["value"]
    named = sorted({units[i].strip() for i in index if i < len(units)} - {""})
    if not named:
        return 1.0
    if len(named) == 1 and named[0].upper() in NEWTONS_PER:
        return NEWTONS_PER[named[0].upper()]
    raise InputError(f"{path}: platform {number}: force in {', '.join(named)!r} (ANALOG:UNITS); "
                     "expected N, daN, kN or lbf")
