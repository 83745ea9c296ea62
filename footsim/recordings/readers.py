"""Read measured vertical ground-reaction-force recordings: CSV, OpenSim .mot/.sto and C3D files.

Every problem with a file raises ``InputError`` with one line naming the file and the
line (1-based, as in a text editor) or the column. C3D files are read by :mod:`footsim.recordings.c3d`.
:func:`leg_angle` reads the measured leg angle theta1 the options name: a column
(:func:`read_leg_angle`) or a C3D file's shank markers (:func:`footsim.recordings.c3d.read_shank`).
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from footsim.errors import InputError
from footsim.recordings import conditioning
from footsim.recordings.options import SIDES, RecordingOptions
from footsim.recordings.recording import MIN_SAMPLES, LegAngle, Recording, check_unit, frozen, oriented

MAX_MEDIAN_STEP_S = 0.1  # above: milliseconds or frame numbers
SNIFF_ROWS = 100
SEPARATORS = {",": "comma", ";": "semicolon", "\t": "tab"}
OPENSIM_SUFFIXES = (".mot", ".sto")
C3D_SUFFIX = ".c3d"

_FORCE_WORDS = {"force", "forces", "grf", "grfs", "vgrf", "f"}
_NOT_FORCE_WORDS = {"px", "py", "pz", "cop", "torque", "torques", "moment", "moments", "mx", "my", "mz"}
_VERTICAL_WORDS = {"vertical", "vert", "vgrf", "v"}
_TIME_WORDS = {"time", "t"}
_SIDE_WORDS = {"r": "right", "right": "right", "rt": "right", "l": "left", "left": "left", "lt": "left"}
_OPENSIM_AXIS = re.compile(r"^v?([xyz])$")  # ground_force_vy, force_right_y
_PLATE_AXIS = re.compile(r"^([rl]?)f([xyz])$")  # Fz, Fy_R, RFz
_PREFERRED_VERTICAL = {"opensim": "y", "plate": "z"}


@dataclass(frozen=True)
class _Table:
    """Cells of a delimited table: column names and (line number, cells) rows."""

    names: list[str]
    header_line: int | None  # None for a headerless file
    rows: list[tuple[int, list[str]]]


@dataclass(frozen=True)
class _Column:
    """What a column name says about its content."""

    index: int
    name: str
    is_time: bool
    is_force: bool
    axis: str | None  # 'x', 'y', 'z', 'vertical' or None
    style: str | None  # 'opensim' (vy, _y) or 'plate' (Fz)
    side: str | None  # 'right', 'left' or None
    plate: int  # 1-based force-plate number


def read_recording(
    path: str | Path,
    time_col: str | None = None,
    force_col: str | None = None,
    contra_col: str | None = None,
    side: str | None = None,
    regular: bool = True,
) -> Recording:
    """Read time [s] and vertical GRF [N] of the prosthetic side (and of the other side, if present).

    Columns are detected from their names; ``time_col``, ``force_col``, ``contra_col`` (a name,
    or a 0-based index as a string) and ``side`` ('left' or 'right') override the detection.
    Without ``side`` the prosthetic side is the right one, or the first plate. A force column
    that is mostly negative (force on the plate instead of on the foot) is negated and its
    label gets a leading '-'. A ``.c3d`` file is read by :func:`footsim.recordings.c3d.read`: there
    ``force_col`` and ``contra_col`` are force-platform numbers (1-based). Time must increase
    strictly; with ``regular`` it must also be uniform, without gaps
    (:func:`footsim.recordings.conditioning.time_problem`; else ``$resample`` resamples it).
    """
    name = str(path)
    if side is not None and side not in SIDES:
        raise InputError(f"$side must be 'left' or 'right', got {side!r}")
    if Path(name).suffix.lower() == C3D_SUFFIX:
        from footsim.recordings import (
            c3d,  # imports ezc3d, which the other formats do not need
        )

        return c3d.read(name, time_col, force_col, contra_col, side)  # the analog rate: uniform
    table = _parse_table(name, _read_lines(name))
    time_i, force_i, contra_i = _choose_columns(name, table, time_col, force_col, contra_col, side)
    time = _values(name, table, time_i)
    _check_time(name, table, time_i, time, regular)
    force, force_label = oriented(_values(name, table, force_i), table.names[force_i])
    check_unit(name, f"column {force_label!r}", force)
    contra, contra_label = None, None
    if contra_i is not None:
        contra, contra_label = oriented(_values(name, table, contra_i), table.names[contra_i])
    return Recording(name, frozen(time), frozen(force), frozen(contra), force_label, contra_label)


def _read_lines(path: str) -> list[str]:
    """The file's lines, without byte-order mark and line ends."""
    file = Path(path)
    if not file.is_file():
        raise InputError(f"{path}: file not found")
    try:
        data = file.read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot read the file ({err.strerror})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise InputError(f"{path}, line {line}: not UTF-8 text; save the file as UTF-8") from None
    if not text.strip():
        raise InputError(f"{path}: the file is empty")
    return [line.rstrip("\r") for line in text.split("\n")]


def _parse_table(path: str, lines: list[str]) -> _Table:
    """Split the lines after any OpenSim header into a table with a header row (if any)."""
    start = _opensim_data_start(path, lines)
    rows = [(i + 1, line.strip()) for i, line in enumerate(lines) if i >= start and line.strip()]
    if not rows:
        raise InputError(f"{path}, line {start}: nothing after 'endheader'")
    separator = _sniff_separator(path, rows)
    cells = [(number, split(text, separator)) for number, text in rows]
    first_line, first = cells[0]
    has_header = start > 0 or not any(is_number(cell) for cell in first)
    if has_header:
        names, header_line, data = first, first_line, cells[1:]
    else:
        names, header_line, data = [f"column {i}" for i in range(len(first))], None, cells
    if not data:
        raise InputError(f"{path}, line {first_line}: header row but no data rows")
    for number, row in data:
        if len(row) != len(names):
            raise InputError(
                f"{path}, line {number}: {len(row)} field{'s' * (len(row) != 1)}, "
                f"expected {len(names)} as in line {first_line}"
            )
    if len(data) < MIN_SAMPLES:
        last = data[-1][0]
        raise InputError(f"{path}, line {last}: only {len(data)} data rows, need at least {MIN_SAMPLES}")
    return _Table(names, header_line, data)


def _opensim_data_start(path: str, lines: list[str]) -> int:
    """Index of the line after 'endheader' (0 for files without an OpenSim header)."""
    marker = next((i for i, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
    if marker is not None:
        return marker + 1
    if Path(path).suffix.lower() in OPENSIM_SUFFIXES:
        raise InputError(f"{path}: OpenSim file without an 'endheader' line")
    return 0


def _sniff_separator(path: str, rows: list[tuple[int, str]]) -> str:
    """The one separator that splits the first rows consistently; refuse if there is none or several."""
    sample = [text for _, text in rows[:SNIFF_ROWS]]
    present = separators_in(sample[0])
    consistent = [sep for sep in present if len({len(split(text, sep)) for text in sample}) == 1]
    candidates = consistent or present
    if len(candidates) == 1:
        return candidates[0]
    line = rows[0][0]
    if not candidates:
        raise InputError(f"{path}, line {line}: no comma, semicolon or tab separates the columns")
    names = " and ".join(SEPARATORS[sep] for sep in candidates)
    raise InputError(f"{path}, line {line}: ambiguous column separator ({names} both fit)")


def separators_in(line: str) -> list[str]:
    """The separators of :data:`SEPARATORS` the line holds, in that order."""
    return [sep for sep in SEPARATORS if sep in line]


def line_separator(line: str) -> str:
    """The separator of a single line (a header): the first of comma, semicolon and tab it holds,
    else comma."""
    return next(iter(separators_in(line)), ",")


def split(text: str, separator: str) -> list[str]:
    """Cells of one line, unquoted and stripped."""
    return [cell.strip() for cell in next(csv.reader([text], delimiter=separator))]


def is_number(cell: str) -> bool:
    """True if the cell parses as a float (including nan and inf)."""
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _tokens(name: str) -> list[str]:
    """Lower-case words and digit runs of a column name: 'FP1_Fz' -> ['fp', '1', 'fz']."""
    spaced = re.sub(r"(?<=[a-z])(?=[A-Z])", "_", name)
    return re.findall(r"[a-z]+|\d+", spaced.lower())


def _classify(index: int, name: str) -> _Column:
    """Read time/force, axis, side and plate number from a column name."""
    tokens = _tokens(name)
    words = set(tokens)
    axis, style, marked_side = _axis(tokens)
    is_force = (bool(words & _FORCE_WORDS) or style == "plate") and not words & _NOT_FORCE_WORDS
    if words & _VERTICAL_WORDS:
        axis = "vertical"
    side = marked_side or next((_SIDE_WORDS[t] for t in tokens if t in _SIDE_WORDS), None)
    is_time = bool(tokens) and tokens[0] in _TIME_WORDS and not is_force
    return _Column(index, name, is_time, is_force, axis, style, side, _plate(tokens))


def _axis(tokens: list[str]) -> tuple[str | None, str | None, str | None]:
    """Axis, naming style and side marker from axis tokens (vy, _y, Fz, RFz)."""
    for token in tokens:
        if match := _PLATE_AXIS.match(token):
            return match[2], "plate", _SIDE_WORDS.get(match[1])
        if match := _OPENSIM_AXIS.match(token):
            return match[1], "opensim", None
    return None, None, None


def _plate(tokens: list[str]) -> int:
    """Force-plate number: OpenSim prefix '1_' is plate 2 (0-based), 'FP1'/'Fz1' is plate 1."""
    if tokens and tokens[0].isdigit():
        return int(tokens[0]) + 1
    return next((int(t) for t in tokens if t.isdigit()), 1)


def _headerless_column(index: int) -> _Column:
    """Headerless files: time first, then forces of plate 1, 2, ... in column order."""
    return _Column(index, f"column {index}", index == 0, index > 0, None, None, None, index)


def _choose_columns(
    path: str,
    table: _Table,
    time_col: str | None,
    force_col: str | None,
    contra_col: str | None,
    side: str | None,
) -> tuple[int, int, int | None]:
    """Indices of the time, force and contralateral-force columns: overrides first, then detection."""
    if table.header_line is None:
        columns = [_headerless_column(i) for i in range(len(table.names))]
    else:
        columns = [_classify(i, name) for i, name in enumerate(table.names)]
    time_i = _resolve(path, table, time_col, "time") if time_col else _detect_time(path, table, columns)
    force_i = _resolve(path, table, force_col, "force") if force_col else None
    contra_i = _resolve(path, table, contra_col, "contra") if contra_col else None
    candidates = [c for c in _vertical_candidates(columns) if c.index not in (time_i, force_i, contra_i)]
    if force_i is None:
        force, contra = _pick_pair(path, table, candidates, side)
        force_i = force.index
        if contra_i is None and contra is not None:
            contra_i = contra.index
    elif contra_i is None:
        contra_i = _only(candidates)
    _check_distinct(path, table, time_i, force_i, contra_i)
    return time_i, force_i, contra_i


ROLE_ARGUMENTS = {"time": "time_col", "force": "force_col", "contra": "contra_col", "leg angle": "leg_angle_col"}
"""The argument that names each role's column, for the error that does not find it."""


def _resolve(path: str, table: _Table, spec: str, role: str) -> int:
    """Column index for an override: exact name, case-insensitive name, or 0-based index."""
    names = table.names
    spec = str(spec)
    exact = [i for i, n in enumerate(names) if n == spec]
    folded = [i for i, n in enumerate(names) if n.lower() == spec.lower()]
    for matches in (exact, folded):
        if len(matches) == 1:
            return matches[0]
    if spec.isdigit() and int(spec) < len(names):
        return int(spec)
    raise InputError(f"{path}{_where(table)}: no {role} column {spec!r} (${ROLE_ARGUMENTS[role]}); "
                     f"columns: {', '.join(names)}")


def _detect_time(path: str, table: _Table, columns: list[_Column]) -> int:
    """The first column named like time (time, t, time_s, Time (s)), else the first column."""
    named = next((c.index for c in columns if c.is_time), None)
    if named is not None:
        return named
    if columns[0].is_force:
        raise InputError(f"{path}{_where(table)}: no time column; columns: {', '.join(table.names)}")
    return 0


def _vertical_candidates(columns: list[_Column]) -> list[_Column]:
    """Force columns that are vertical: named so, or y (OpenSim style) / z (force-plate style)."""
    forces = [c for c in columns if c.is_force]
    explicit = [c for c in forces if c.axis == "vertical"]
    with_axis = [c for c in forces if c.axis]
    if explicit or not with_axis:
        return explicit or forces
    return [c for c in with_axis if c.axis == _vertical_axis(c.style, with_axis)]


def _vertical_axis(style: str | None, columns: list[_Column]) -> str:
    """Vertical axis of a naming style: y for OpenSim, z for plates if present, else the other one."""
    axes = {c.axis for c in columns if c.style == style}
    preferred = _PREFERRED_VERTICAL[style or "opensim"]
    return preferred if preferred in axes else ({"y", "z"} - {preferred}).pop()


def _pick_pair(
    path: str, table: _Table, candidates: list[_Column], side: str | None
) -> tuple[_Column, _Column | None]:
    """Prosthetic-side and contralateral columns among the vertical-force candidates."""
    listing = f"columns: {', '.join(table.names)}"
    if not candidates:
        raise InputError(f"{path}{_where(table)}: no vertical force column; {listing}")
    if len(candidates) == 1 and candidates[0].side is None:
        return candidates[0], None
    by_side = _by_side(candidates)
    wanted = side or "right"
    if by_side is None:
        found = ", ".join(c.name for c in candidates)
        raise InputError(
            f"{path}{_where(table)}: ambiguous vertical force columns ({found}); choose one with $force_col"
        )
    if wanted not in by_side:
        raise InputError(f"{path}{_where(table)}: no {wanted}-side vertical force column; {listing}")
    return by_side[wanted], by_side.get("left" if wanted == "right" else "right")


def _by_side(candidates: list[_Column]) -> dict[str, _Column] | None:
    """Map 'right'/'left' to columns by side markers, or else by plate order (first plate = right)."""
    sides = [c.side for c in candidates]
    if all(sides):
        return {c.side: c for c in candidates} if len(set(sides)) == len(sides) else None
    if any(sides) or len(candidates) != 2:
        return None
    first, second = sorted(candidates, key=lambda c: c.plate)
    return None if first.plate == second.plate else {"right": first, "left": second}


def _only(candidates: list[_Column]) -> int | None:
    """Index of the single remaining candidate, or None."""
    return candidates[0].index if len(candidates) == 1 else None


def _check_distinct(path: str, table: _Table, time_i: int, force_i: int, contra_i: int | None) -> None:
    """Refuse one column playing two roles."""
    seen: dict[int, str] = {}
    for role, index in (("time", time_i), ("force", force_i), ("contra", contra_i)):
        if index in seen:
            name = table.names[index]
            raise InputError(
                f"{path}{_where(table)}: column {name!r} chosen as both {seen[index]} and {role}"
            )
        if index is not None:
            seen[index] = role


def _where(table: _Table) -> str:
    """', line N' pointing at the header row, if there is one."""
    return "" if table.header_line is None else f", line {table.header_line}"


def _values(path: str, table: _Table, index: int) -> np.ndarray:
    """One column as floats; refuse non-numeric and non-finite cells."""
    name = table.names[index]
    values = np.empty(len(table.rows))
    for k, (line, cells) in enumerate(table.rows):
        values[k] = number(cells[index], f"{path}, line {line}, column {name!r}")
    return values


def number(cell: str, where: str) -> float:
    """A cell as a finite float; an InputError naming ``where`` (file, line and column) otherwise."""
    try:
        value = float(cell)
    except ValueError:
        hint = " (decimal comma? use a decimal point)" if "," in cell else ""
        what = "empty cell" if not cell else f"{cell!r} is not a number{hint}"
        raise InputError(f"{where}: {what}") from None
    if not np.isfinite(value):
        raise InputError(f"{where}: {cell!r} is not a finite number")
    return value


def _check_time(path: str, table: _Table, index: int, time: np.ndarray, regular: bool = True) -> None:
    """Time must increase strictly, in seconds, and (``regular``) uniformly, to the cells' rounding."""
    name = table.names[index]
    steps = np.diff(time)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = bad[0]
        line, previous = table.rows[k + 1][0], table.rows[k][0]
        if steps[k] == 0:
            problem = f"duplicate time {time[k]:g} s (same as line {previous})"
        else:
            problem = f"time goes back from {time[k]:g} s (line {previous}) to {time[k + 1]:g} s"
        raise InputError(f"{path}, line {line}, column {name!r}: {problem}; time must increase strictly")
    step = float(np.median(steps))
    if step > MAX_MEDIAN_STEP_S:
        raise InputError(
            f"{path}, column {name!r}: median time step {step:g}; expected seconds, "
            "this looks like milliseconds or frame numbers"
        )
    if not regular:
        return
    problem = conditioning.time_problem(time, _resolution([cells[index] for _, cells in table.rows]))
    if problem is not None:
        k, what = problem
        raise InputError(f"{path}, line {table.rows[k][0]}, column {name!r}: {what}; give $resample HZ "
                         "to resample the recording")


def _resolution(cells: list[str]) -> float:
    """The rounding [s] of a column's cells: 10^-(most decimals written), 0 for exponent forms."""
    if any("e" in c.lower() for c in cells):
        return 0.0
    decimals = max((len(c.strip().partition(".")[2]) for c in cells), default=0)
    return 10.0 ** -decimals


LEG_ANGLE_UNITS = ("deg", "rad")
MAX_LEG_ANGLE_RAD = 1.5
"""[rad] a leg angle beyond +-86 deg is no shank in stance: the column is in degrees or is another one."""


def read_leg_angle(path: str | Path, column: str, unit: str | None = None, time_col: str | None = None
                   ) -> tuple[np.ndarray, np.ndarray, str]:
    """The leg angle theta1 (the shank to the vertical, the model's sign: positive with the ankle ahead
    of the knee, as at heel strike) of a CSV or OpenSim file: its time [s], theta1 [rad] and the column's name. ``unit``
    'deg' or 'rad'; None: by the column's name (``..._deg``, ``..._rad``), else an InputError
    naming ``$leg_angle_unit``."""
    name = str(path)
    if Path(name).suffix.lower() == C3D_SUFFIX:
        raise InputError(f"{name}: $leg_angle_col names a column of a CSV or OpenSim file, not of a C3D file "
                         "(its knee and ankle markers: $shank_markers KNEE,ANKLE)")
    if unit is not None and unit not in LEG_ANGLE_UNITS:
        raise InputError(f"$leg_angle_unit {unit!r}: deg or rad")
    table = _parse_table(name, _read_lines(name))
    columns = ([_headerless_column(i) for i in range(len(table.names))] if table.header_line is None
               else [_classify(i, n) for i, n in enumerate(table.names)])
    time_i = _resolve(name, table, time_col, "time") if time_col else _detect_time(name, table, columns)
    leg_i = _resolve(name, table, column, "leg angle")
    label = table.names[leg_i]
    if unit is None:
        unit = next((u for u in LEG_ANGLE_UNITS if label.lower().endswith(f"_{u}") or f"({u})" in label.lower()), None)
        if unit is None:
            raise InputError(f"{name}: leg-angle column {label!r} does not say its unit (_deg or _rad in its "
                             "name): give $leg_angle_unit deg or rad")
    theta = _values(name, table, leg_i)
    theta = np.radians(theta) if unit == "deg" else theta
    if np.max(np.abs(theta)) > MAX_LEG_ANGLE_RAD:
        raise InputError(f"{name}, column {label!r}: |leg angle| up to {np.degrees(np.max(np.abs(theta))):.0f} deg "
                         f"read as {unit}; a shank in stance stays within +-{np.degrees(MAX_LEG_ANGLE_RAD):.0f} deg "
                         "(wrong $leg_angle_unit?)")
    return _values(name, table, time_i), theta, label


def leg_angle(path: str | Path, options: RecordingOptions) -> LegAngle | None:
    """The measured leg angle ``options`` ask for: a C3D file's shank markers (``shank_markers``,
    :func:`footsim.recordings.c3d.read_shank`, on the prosthetic platform ``force_col``'s vertical) or
    a CSV / OpenSim column (``leg_angle_col``, :func:`read_leg_angle`); None without either."""
    name, o = str(path), options
    if o.shank_markers is not None:
        if Path(name).suffix.lower() != C3D_SUFFIX:
            raise InputError(f"{name}: $shank_markers names markers of a C3D file; give a CSV or OpenSim file's "
                             "leg angle with $leg_angle_col")
        from footsim.recordings import c3d
        return c3d.read_shank(name, o.shank_markers, o.force_col)
    if o.leg_angle_col is None:
        return None
    time, theta, label = read_leg_angle(name, o.leg_angle_col, o.leg_angle_unit, o.time_col)
    return LegAngle(frozen(time), frozen(theta), f"column {label!r}")
