"""Read the vertical ground reaction force of a C3D file's force platforms (through ezc3d).

    rec = footsim.recordings.readers.read_recording("trial.c3d", force_col="1", contra_col="2")

Platforms are chosen by number (1-based, the order of FORCE_PLATFORM); by default platform 1 is
the prosthetic side and the other foot the first other platform (2). The time base is the analog
rate, from the first frame on: frame f (1-based, the header's or TRIAL:ACTUAL_START_FIELD's first
frame and on) starts at (f - 1) / the point rate, as Vicon and Qualisys count it. The vertical
force is the force normal to the platform, in the platform's own frame, from its analog channels as
ezc3d scales them (ANALOG:SCALE, OFFSET, GEN_SCALE), converted to N from
ANALOG:UNITS (N, nt, newton(s), daN, kN, lbf, any case); a mostly negative force (force on the plate)
is negated and its label gets a '-', as in the CSV reader. Platform types 1, 2 and 3 are read. C3D
gives a platform no side, so ``side`` cannot choose one. A body mass the file stores
(:data:`MASS_PARAMETERS`, e.g. SUBJECT:WEIGHT or PROCESSING:Bodymass) is the recording's
``stored_mass_kg``.

    leg = footsim.recordings.c3d.read_shank("trial.c3d", "LKNE,LANK")   # theta1 from two markers

:func:`read_shank` gives the leg angle theta1 from a knee and an ankle marker (the shank to the
vertical in the sagittal plane, the model's sign): the vertical is the prosthetic platform's normal
(FORCE_PLATFORM:CORNERS, pointing to the markers' side), the walking direction the way the knee
moves forward of the ankle while that platform carries the foot; gaps of up to :data:`MAX_GAP_S`
are bridged, longer ones leave the angle unknown there (a stance across one is refused).
"""

from __future__ import annotations

from pathlib import Path

import ezc3d
import numpy as np

from footsim.errors import InputError
from footsim.recordings.recording import MIN_SAMPLES, LegAngle, Recording, check_unit, frozen, oriented

# rows of FORCE_PLATFORM:CHANNEL (0-based) whose sum is the vertical force, by FORCE_PLATFORM:TYPE:
# 1 (Fx Fy Fz X Y Tz) and 2 (Fx Fy Fz Mx My Mz): Fz; 3 (Kistler fx12 fx34 fy14 fy23 fz1..fz4): fz1..fz4
VERTICAL_ROWS = {1: (2,), 2: (2,), 3: (4, 5, 6, 7)}
NEWTONS_PER = {"N": 1.0, "NT": 1.0, "NEWTON": 1.0, "NEWTONS": 1.0, "DAN": 10.0, "KN": 1000.0,
               "LBF": 4.4482216152605}  # ANALOG:UNITS, upper case ('nt': older files)
MASS_PARAMETERS = (("SUBJECT", "WEIGHT"), ("SUBJECT", "MASS"), ("SUBJECT", "BODYMASS"), ("PROCESSING", "BODYMASS"),
                   ("PROCESSING", "WEIGHT"), ("PROCESSING", "MASS"))
"""Where files store the body mass [kg] (GROUP, PARAMETER; matched in any case), the first found is used."""
_EZC3D_ERRORS = (OSError, RuntimeError, ValueError, IndexError)  # how ezc3d reports a bad file
FRAME_WORD = 65536
"""The header's first frame is one 16-bit word; TRIAL:ACTUAL_START_FIELD holds later ones in two (low, high)."""
MAX_GAP_S = 0.05
"""[s] a marker gap up to this long (between the known frames either side) is bridged: theta1 linear
across it; a longer one leaves theta1 unknown there."""
LOADED_FRACTION = 0.5
"""The prosthetic platform carries the foot where its force exceeds this fraction of its peak (99th percentile)."""
MIN_SWING_M = 0.05
"""[m] over its loaded spans the knee must move at least this far forward of the ankle (the shank
rotating over the foot, some 7 deg of a 0.4 m shank) to give the walking direction."""
METRES_PER = {"MM": 1e-3, "CM": 1e-2, "M": 1.0}
"""POINT:UNITS (upper case; none given: mm)."""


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


def first_frame(c3d: ezc3d.c3d) -> int:
    """The file's first frame, 0-based: TRIAL:ACTUAL_START_FIELD (two 16-bit words, low first, 1-based)
    where the file has it (a first frame beyond the header's 16 bits), else the header's (ezc3d's, 0-based)."""
    groups = {g.upper(): g for g in c3d["parameters"]}
    trial = c3d["parameters"].get(groups.get("TRIAL", ""), {})
    field = trial.get("ACTUAL_START_FIELD") if isinstance(trial, dict) else None
    words = np.ravel(field["value"]) if isinstance(field, dict) and "value" in field else np.array([])
    if words.size == 2:
        start = (int(words[0]) & 0xFFFF) + FRAME_WORD * (int(words[1]) & 0xFFFF)
        if start >= 1:
            return start - 1
    return int(c3d["header"]["points"]["first_frame"])


def _time(path: str, c3d: ezc3d.c3d) -> np.ndarray:
    """Sample times [s] of the analog channels, from the first frame on (module docstring)."""
    analogs = c3d["header"]["analogs"]
    rate = float(analogs["frame_rate"])
    samples = c3d["data"]["analogs"].shape[2]
    if not rate > 0:
        raise InputError(f"{path}: analog rate {rate:g} Hz; expected a positive rate")
    if samples < MIN_SAMPLES:
        raise InputError(f"{path}: only {samples} analog samples, need at least {MIN_SAMPLES}")
    point_rate = float(c3d["header"]["points"]["frame_rate"])
    start = first_frame(c3d) / point_rate if point_rate > 0 else analogs["first_frame"] / rate
    return start + np.arange(samples) / rate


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


def read_shank(path: str, markers: str, platform: str | None = None) -> LegAngle:
    """The leg angle theta1 [rad] from the knee and ankle markers ``markers`` ('KNEE,ANKLE', POINT:LABELS,
    matched in any case, also after a 'Subject:' prefix), at the point rate from the first frame on.

    theta1 is the angle of the shank (ankle to knee) to the vertical in the sagittal plane, positive
    with the ankle ahead of the knee (heel strike), negative with the knee ahead (toe-off), as the
    model's theta1: ``atan2(-s . forward, s . up)``, ``s = knee - ankle``. ``up`` is the normal of
    platform ``platform`` (the prosthetic side's, default 1; FORCE_PLATFORM:CORNERS), on the markers'
    side; ``forward`` the horizontal direction in which the knee moves relative to the ankle while that
    platform carries the foot (its force above :data:`LOADED_FRACTION` of its peak: the shank rotates
    forward over the foot in every stance, overground or on a treadmill). A frame where a marker is
    missing (NaN, all zeros, or a negative residual) is a gap: up to :data:`MAX_GAP_S` between the known frames either side it is bridged (theta1
    linear, a note); a longer one is a gap of the :class:`LegAngle` (a stance across it is refused).
    """
    c3d = _open(path)
    spec = str(markers)
    names = [n.strip() for n in spec.split(",")]
    if len(names) != 2 or not all(names):
        raise InputError(f"{path}: $shank_markers {spec!r}: give the knee and the ankle marker, KNEE,ANKLE")
    labels = [str(label).strip() for label in c3d["parameters"]["POINT"]["LABELS"]["value"]]
    knee_i, ankle_i = (_marker(path, labels, name, spec) for name in names)
    rate = float(c3d["header"]["points"]["frame_rate"])
    if not rate > 0:
        raise InputError(f"{path}: $shank_markers: point rate {rate:g} Hz; expected a positive rate")
    points = np.asarray(c3d["data"]["points"], dtype=float)
    residuals = np.asarray(c3d["data"]["meta_points"]["residuals"], dtype=float)
    knee, ankle = points[:3, knee_i, :].T, points[:3, ankle_i, :].T
    present = _present(knee, residuals[0, knee_i]) & _present(ankle, residuals[0, ankle_i])
    time = (first_frame(c3d) + np.arange(knee.shape[0])) / rate
    source = f"markers {labels[knee_i]}, {labels[ankle_i]}"
    if np.count_nonzero(present) < MIN_SAMPLES:
        raise InputError(f"{path}: $shank_markers {spec}: both markers present in {np.count_nonzero(present)} "
                         f"frames, need at least {MIN_SAMPLES}")
    number = _number(path, platform, _platform_count(path, c3d), "force") if platform else 1
    up = _up(path, c3d, number, (knee[present] + ankle[present]) / 2, spec)
    shank = knee - ankle
    if np.median(shank[present] @ up) <= 0:
        raise InputError(f"{path}: $shank_markers {spec}: {labels[knee_i]} is below {labels[ankle_i]}; "
                         "give the knee marker first, KNEE,ANKLE")
    forward = _forward(path, c3d, number, time[present], shank[present], up, spec)
    theta = np.arctan2(-(shank @ forward), shank @ up)
    return _bridged(time, theta, present, source)


def _marker(path: str, labels: list[str], name: str, spec: str) -> int:
    """The index of marker ``name`` in POINT:LABELS: exact, else in any case, else after a 'Subject:' prefix."""
    for match in (lambda label: label == name, lambda label: label.lower() == name.lower(),
                  lambda label: label.rpartition(":")[2].lower() == name.lower()):
        found = [i for i, label in enumerate(labels) if match(label)]
        if len(found) == 1:
            return found[0]
        if len(found) > 1:
            raise InputError(f"{path}: $shank_markers {spec}: {name!r} names {len(found)} markers "
                             f"({', '.join(labels[i] for i in found)})")
    shown = ", ".join(labels[:30]) + (", ..." if len(labels) > 30 else "")
    raise InputError(f"{path}: $shank_markers {spec}: no marker {name!r}; markers: {shown or 'none'}")


def _present(xyz: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """Frames where a marker (frames, 3) is known: finite, not all zeros, residual not negative."""
    finite = np.all(np.isfinite(xyz), axis=1)
    return finite & np.any(np.nan_to_num(xyz) != 0.0, axis=1) & ~(residual < 0)


def _metres(c3d: ezc3d.c3d) -> float:
    """Metres per unit of the marker positions (POINT:UNITS; none given: mm)."""
    units = c3d["parameters"]["POINT"].get("UNITS", {}).get("value", [])
    unit = str(units[0]).strip().upper() if len(units) else "MM"
    return METRES_PER.get(unit, 1e-3)


def _up(path: str, c3d: ezc3d.c3d, number: int, markers: np.ndarray, spec: str) -> np.ndarray:
    """The lab's vertical: the unit normal of platform ``number``'s corners, on the markers' side."""
    corners = np.asarray(c3d["parameters"]["FORCE_PLATFORM"]["CORNERS"]["value"], dtype=float)
    if corners.size < 12 * number:
        raise InputError(f"{path}: $shank_markers {spec}: FORCE_PLATFORM:CORNERS does not give platform "
                         f"{number}'s plane, so the vertical is not known")
    c = corners.reshape(3, 4, -1)[:, :, number - 1].T  # (4 corners, xyz)
    normal = np.cross(c[2] - c[0], c[3] - c[1])
    size = float(np.linalg.norm(normal))
    if not size > 1e-9 * max(float(np.max(np.abs(c))), 1.0) ** 2:
        raise InputError(f"{path}: $shank_markers {spec}: the corners of platform {number} "
                         "(FORCE_PLATFORM:CORNERS) span no plane, so the vertical is not known")
    up = normal / size
    return up if np.median((markers - c.mean(axis=0)) @ up) > 0 else -up


def _forward(path: str, c3d: ezc3d.c3d, number: int, time: np.ndarray, shank: np.ndarray, up: np.ndarray,
             spec: str) -> np.ndarray:
    """The walking direction: the horizontal way the knee moves relative to the ankle while platform
    ``number`` carries the foot (the shank rotates forward over the foot in every stance, overground
    or on a treadmill), summed over its loaded spans; ``time`` [s] and ``shank`` (knee - ankle) at the
    frames where both markers are present."""
    force_time = _time(path, c3d)
    force = oriented(_vertical(path, c3d, number, force_time), "")[0]
    loaded = force > LOADED_FRACTION * float(np.percentile(force, 99))
    edges = np.flatnonzero(np.diff(np.concatenate(([0], loaded.astype(np.int8), [0]))))
    swing = np.zeros(3)
    for i0, i1 in zip(edges[::2], edges[1::2]):
        t0, t1 = force_time[i0], force_time[i1 - 1]
        if t0 >= time[0] and t1 <= time[-1]:
            swing += [np.interp(t1, time, shank[:, j]) - np.interp(t0, time, shank[:, j]) for j in range(3)]
    swing -= (swing @ up) * up
    length = float(np.linalg.norm(swing)) * _metres(c3d)
    if length < MIN_SWING_M:
        raise InputError(f"{path}: $shank_markers {spec}: the knee moves {length:.3g} m forward of the ankle while "
                         f"platform {number} carries the foot, less than {MIN_SWING_M:g} m, so the walking direction "
                         "is not known")
    return swing / np.linalg.norm(swing)


def _bridged(time: np.ndarray, theta: np.ndarray, present: np.ndarray, source: str) -> LegAngle:
    """theta1 at the known frames, gaps up to :data:`MAX_GAP_S` bridged linearly, longer ones listed."""
    known = present.copy()
    gaps, notes, bridged = [], [], 0
    edges = np.flatnonzero(np.diff(np.concatenate(([1], present.astype(np.int8), [1]))))
    for i0, i1 in zip(edges[::2], edges[1::2]):  # frames i0 .. i1 - 1 missing
        if i0 == 0 or i1 == present.size:
            continue  # before the first or after the last known frame: the table is shorter
        before, after = float(time[i0 - 1]), float(time[i1])
        if after - before <= MAX_GAP_S + 1e-9:
            theta[i0:i1] = np.interp(time[i0:i1], [before, after], [theta[i0 - 1], theta[i1]])
            known[i0:i1] = True
            bridged += 1
        else:
            gaps.append((before, after))
    if bridged:
        notes.append(f"{source}: {bridged} gap{'s' * (bridged != 1)} of at most {1e3 * MAX_GAP_S:g} ms bridged "
                     "(theta1 linear across)")
    return LegAngle(frozen(time[known]), frozen(theta[known]), source, "shank_markers", tuple(gaps), tuple(notes))
