"""Tests of footsim.recordings.readers: formats, column detection, overrides and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from footsim.errors import InputError
from footsim.recordings.readers import read_recording

N = 20  # data rows in the synthetic files


def values(column: int, i: int) -> float:
    """Cell of a synthetic file: column 0 is time [s], the others forces [N] that differ per column."""
    return round(0.01 * i if column == 0 else 100.0 * column + 10.0 * np.sin(i + column), 3)


def table(names: list[str] | None, n_columns: int, sep: str = ",", n: int = N) -> str:
    """CSV text with an optional header row and n synthetic data rows."""
    lines = [sep.join(names)] if names else []
    lines += [sep.join(f"{values(c, i):.6g}" for c in range(n_columns)) for i in range(n)]
    return "\n".join(lines) + "\n"


def mot(names: list[str]) -> str:
    """OpenSim .mot text with the usual header lines, trailing tabs included."""
    head = ["synthetic.mot", "version=1", f"nRows={N}", f"nColumns={len(names)}", "inDegrees=yes", "endheader"]
    return "\t\n".join(head) + "\n" + table(names, len(names), "\t")


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    """Write a file into tmp_path."""
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8", newline="")
    return path


def error(path: Path, **overrides: str) -> str:
    """The one-line InputError message read_recording gives for path; it names the file."""
    with pytest.raises(InputError) as info:
        read_recording(path, **overrides)
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    return message


def column(names: list[str], name: str) -> np.ndarray:
    """Expected values of a named column."""
    c = names.index(name)
    return np.array([values(c, i) for i in range(N)])


# --- formats -----------------------------------------------------------------------------


@pytest.mark.parametrize("sep", [",", ";", "\t"])
def test_csv_with_header_any_separator(tmp_path: Path, sep: str) -> None:
    names = ["time", "force"]
    rec = read_recording(write(tmp_path, "walk.csv", table(names, 2, sep)))
    assert rec.force_label == "force" and rec.contra is None and rec.contra_label is None
    np.testing.assert_allclose(rec.time, column(names, "time"))
    np.testing.assert_allclose(rec.force, column(names, "force"), rtol=1e-6)


def test_headerless_two_columns(tmp_path: Path) -> None:
    rec = read_recording(write(tmp_path, "walk.csv", table(None, 2)))
    assert (rec.force_label, rec.contra_label) == ("column 1", None)
    assert len(rec.time) == N and rec.path == str(tmp_path / "walk.csv")


def test_headerless_three_columns_and_side(tmp_path: Path) -> None:
    path = write(tmp_path, "walk.csv", table(None, 3, ";"))
    rec = read_recording(path)
    assert (rec.force_label, rec.contra_label) == ("column 1", "column 2")
    left = read_recording(path, side="left")
    assert (left.force_label, left.contra_label) == ("column 2", "column 1")
    np.testing.assert_allclose(left.contra, rec.force)


def test_byte_order_mark_and_crlf(tmp_path: Path) -> None:
    text = table(None, 2).replace("\n", "\r\n")
    rec = read_recording(write(tmp_path, "walk.csv", "\ufeff".encode() + text.encode()))
    assert rec.time[0] == 0.0 and len(rec.time) == N
    named = read_recording(write(tmp_path, "named.csv", "\ufeff".encode() + table(["time", "grf"], 2).encode()))
    assert named.force_label == "grf"


def test_time_column_found_by_name_anywhere(tmp_path: Path) -> None:
    text = "Fz,Time (s)\n" + "".join(f"{500 + i},{0.01 * i}\n" for i in range(N))
    rec = read_recording(write(tmp_path, "walk.csv", text))
    assert rec.force_label == "Fz"
    np.testing.assert_allclose(rec.time, 0.01 * np.arange(N))


def test_records_are_read_only(tmp_path: Path) -> None:
    rec = read_recording(write(tmp_path, "walk.csv", table(None, 3)))
    with pytest.raises(ValueError):
        rec.force[0] = 0.0


def test_force_on_plate_is_negated(tmp_path: Path) -> None:
    text = "time,Fz\n" + "".join(f"{0.01 * i},{-500 - i}\n" for i in range(N))
    rec = read_recording(write(tmp_path, "walk.csv", text))
    assert rec.force_label == "-Fz" and rec.force.min() > 0


# --- column naming conventions --------------------------------------------------------------

OPENSIM = [
    "ground_force_vx", "ground_force_vy", "ground_force_vz", "ground_force_px", "ground_force_py",
    "1_ground_force_vx", "1_ground_force_vy", "1_ground_force_py", "ground_torque_y", "1_ground_torque_y",
]


@pytest.mark.parametrize(
    ("names", "force", "contra"),
    [
        (["time", *OPENSIM], "ground_force_vy", "1_ground_force_vy"),
        (["time", "l_ground_force_vy", "l_ground_force_py", "r_ground_force_vx", "r_ground_force_vy"],
         "r_ground_force_vy", "l_ground_force_vy"),
        (["time", "ground_force_l_vy", "ground_force_r_vy", "ground_force_r_px", "ground_torque_r_y"],
         "ground_force_r_vy", "ground_force_l_vy"),
        (["time", "L_ground_force_vy", "R_ground_force_vy", "R_ground_force_vz"],
         "R_ground_force_vy", "L_ground_force_vy"),
        (["time", "calcn_l_force_vy", "calcn_r_force_vx", "calcn_r_force_vy"],
         "calcn_r_force_vy", "calcn_l_force_vy"),
        (["time", "ground_force_vy"], "ground_force_vy", None),
    ],
)
def test_opensim_names(tmp_path: Path, names: list[str], force: str, contra: str | None) -> None:
    rec = read_recording(write(tmp_path, "walk.mot", mot(names)))
    assert (rec.force_label, rec.contra_label) == (force, contra)
    np.testing.assert_allclose(rec.force, column(names, force), rtol=1e-6)
    if contra:
        np.testing.assert_allclose(rec.contra, column(names, contra), rtol=1e-6)


@pytest.mark.parametrize(
    ("names", "force", "contra"),
    [
        (["Time", "FP1_Fx", "FP1_Fy", "FP1_Fz", "FP2_Fx", "FP2_Fz", "FP1_Mz"], "FP1_Fz", "FP2_Fz"),
        (["t", "Fx1", "Fz2", "Fy1", "Fz1"], "Fz1", "Fz2"),
        (["time_s", "left_vertical_force_N", "right_vertical_force_N"],
         "right_vertical_force_N", "left_vertical_force_N"),
        (["time", "force_right_x", "force_right_y", "force_left_x", "force_left_y"],
         "force_right_y", "force_left_y"),
        (["time", "Fx_R", "Fy_R", "Fy_L"], "Fy_R", "Fy_L"),
        (["time", "vgrf_left", "vgrf_right"], "vgrf_right", "vgrf_left"),
        (["Time (s)", "LFz", "RFz", "RFx"], "RFz", "LFz"),
        (["time", "GRF_L", "GRF_R"], "GRF_R", "GRF_L"),
        (["frame", "Fz"], "Fz", None),
    ],
)
def test_csv_names(tmp_path: Path, names: list[str], force: str, contra: str | None) -> None:
    rec = read_recording(write(tmp_path, "walk.csv", table(names, len(names))))
    assert (rec.force_label, rec.contra_label) == (force, contra)


def test_sto_file(tmp_path: Path) -> None:
    rec = read_recording(write(tmp_path, "walk.sto", mot(["time", *OPENSIM])))
    assert rec.force_label == "ground_force_vy"


# --- overrides -------------------------------------------------------------------------------


def test_side_left_swaps_opensim_plates(tmp_path: Path) -> None:
    rec = read_recording(write(tmp_path, "walk.mot", mot(["time", *OPENSIM])), side="left")
    assert (rec.force_label, rec.contra_label) == ("1_ground_force_vy", "ground_force_vy")


def test_force_and_contra_by_name(tmp_path: Path) -> None:
    path = write(tmp_path, "walk.mot", mot(["time", *OPENSIM]))
    rec = read_recording(path, force_col="ground_force_vx", contra_col="1_ground_force_vx")
    assert (rec.force_label, rec.contra_label) == ("ground_force_vx", "1_ground_force_vx")
    only_force = read_recording(path, force_col="1_ground_force_vy")
    assert (only_force.force_label, only_force.contra_label) == ("1_ground_force_vy", "ground_force_vy")
    only_contra = read_recording(path, contra_col="GROUND_FORCE_VZ")
    assert (only_contra.force_label, only_contra.contra_label) == ("ground_force_vy", "ground_force_vz")


def test_headerless_overrides_by_index(tmp_path: Path) -> None:
    path = write(tmp_path, "walk.csv", table(None, 4))
    rec = read_recording(path, force_col="3", contra_col="2")
    assert (rec.force_label, rec.contra_label) == ("column 3", "column 2")
    np.testing.assert_allclose(rec.force, [values(3, i) for i in range(N)], rtol=1e-6)


def test_time_col_override(tmp_path: Path) -> None:
    path = write(tmp_path, "walk.csv", "time,clock,Fz\n" + "".join(f"0,{0.01 * i},{500 + i}\n" for i in range(N)))
    assert "duplicate time" in error(path)
    np.testing.assert_allclose(read_recording(path, time_col="clock").time, 0.01 * np.arange(N))


def test_bad_side(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="side"):
        read_recording(write(tmp_path, "walk.csv", table(None, 2)), side="up")


# --- bad input: file and format --------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    assert "not found" in error(tmp_path / "nothing.csv")


@pytest.mark.parametrize("text", ["", "\n  \n", "\ufeff"])
def test_empty_file(tmp_path: Path, text: str) -> None:
    assert "empty" in error(write(tmp_path, "empty.csv", text))


def test_header_only(tmp_path: Path) -> None:
    assert "line 1: header row but no data rows" in error(write(tmp_path, "walk.csv", "time,force\n"))


def test_not_utf8(tmp_path: Path) -> None:
    text = table(["time", "force"], 2).encode() + b"0.5,\xe9\n"
    assert f"line {N + 2}: not UTF-8" in error(write(tmp_path, "walk.csv", text))


def test_no_separator(tmp_path: Path) -> None:
    assert "line 1: no comma, semicolon or tab" in error(write(tmp_path, "walk.csv", "force\n1\n2\n"))


def test_ambiguous_separator(tmp_path: Path) -> None:
    text = "".join(f"{i};5{i},3\n" for i in range(N))
    assert "line 1: ambiguous column separator (comma and semicolon" in error(write(tmp_path, "walk.csv", text))


def test_mot_without_endheader(tmp_path: Path) -> None:
    assert "endheader" in error(write(tmp_path, "walk.mot", table(["time", "ground_force_vy"], 2, "\t")))


def test_ragged_row(tmp_path: Path) -> None:
    lines = table(["time", "fz1", "fz2"], 3).splitlines()
    lines[7] = lines[7].rsplit(",", 1)[0]
    assert "line 8: 2 fields, expected 3 as in line 1" in error(write(tmp_path, "walk.csv", "\n".join(lines)))


def test_too_few_samples(tmp_path: Path) -> None:
    assert "only 9 data rows" in error(write(tmp_path, "walk.csv", table(["time", "force"], 2, n=9)))


# --- bad input: cells ------------------------------------------------------------------------


def replace_cell(text: str, line: int, col: int, cell: str, sep: str = ",") -> str:
    """Text with one cell (1-based line, 0-based column) replaced."""
    lines = text.splitlines()
    cells = lines[line - 1].split(sep)
    cells[col] = cell
    lines[line - 1] = sep.join(cells)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("cell", "expected"),
    [("abc", "'abc' is not a number"), ("", "empty cell"), ("nan", "'nan' is not a finite number"),
     ("-inf", "'-inf' is not a finite number")],
)
def test_bad_cell_names_line_and_column(tmp_path: Path, cell: str, expected: str) -> None:
    text = replace_cell(table(["time", "force"], 2), 6, 1, cell)
    assert f"line 6, column 'force': {expected}" in error(write(tmp_path, "walk.csv", text))


def test_bad_cell_in_mot(tmp_path: Path) -> None:
    text = replace_cell(mot(["time", *OPENSIM]), 12, 7, "x", "\t")
    assert "line 12, column '1_ground_force_vy': 'x'" in error(write(tmp_path, "walk.mot", text))


def test_decimal_comma_hint(tmp_path: Path) -> None:
    text = replace_cell(table(["time", "force"], 2, ";"), 4, 1, "745,3", ";")
    message = error(write(tmp_path, "walk.csv", text))
    assert "line 4, column 'force': '745,3' is not a number (decimal comma" in message


def test_duplicate_time(tmp_path: Path) -> None:
    text = replace_cell(table(["time", "force"], 2), 6, 0, "0.03")
    message = error(write(tmp_path, "walk.csv", text))
    assert "line 6, column 'time': duplicate time 0.03 s (same as line 5)" in message


def test_time_going_back(tmp_path: Path) -> None:
    text = replace_cell(table(None, 2), 6, 0, "0.01")
    assert "line 6, column 'column 0': time goes back" in error(write(tmp_path, "walk.csv", text))


def test_time_in_milliseconds(tmp_path: Path) -> None:
    text = "time,force\n" + "".join(f"{10 * i},{500 + i}\n" for i in range(N))
    assert "column 'time': median time step 10; expected seconds" in error(write(tmp_path, "walk.csv", text))


@pytest.mark.parametrize(("scale", "unit"), [(0.002, "kN or body-weight-normalised"), (1000.0, "mN")])
def test_wrong_force_unit(tmp_path: Path, scale: float, unit: str) -> None:
    text = "time,Fz\n" + "".join(f"{0.01 * i},{scale * (700 + i)}\n" for i in range(N))
    message = error(write(tmp_path, "walk.csv", text))
    assert "column 'Fz': peak |force|" in message and unit in message


# --- bad input: columns ----------------------------------------------------------------------


def test_no_force_column_lists_columns(tmp_path: Path) -> None:
    message = error(write(tmp_path, "walk.csv", table(["time", "knee_angle", "hip_angle"], 3)))
    assert "line 1: no vertical force column; columns: time, knee_angle, hip_angle" in message


def test_ambiguous_force_columns(tmp_path: Path) -> None:
    message = error(write(tmp_path, "walk.csv", table(["time", "Fz1", "Fz2", "Fz3"], 4)))
    assert "line 1: ambiguous vertical force columns (Fz1, Fz2, Fz3)" in message


def test_headerless_with_many_columns_needs_force_col(tmp_path: Path) -> None:
    assert "ambiguous vertical force columns (column 1, column 2, column 3)" in error(
        write(tmp_path, "walk.csv", table(None, 4))
    )


def test_missing_side(tmp_path: Path) -> None:
    path = write(tmp_path, "walk.csv", table(["time", "Fz_R", "Fx_R"], 3))
    assert "no left-side vertical force column" in error(path, side="left")


def test_unknown_override(tmp_path: Path) -> None:
    path = write(tmp_path, "walk.csv", table(["time", "Fz"], 2))
    assert "line 1: no force column 'Fy' (force_col); columns: time, Fz" in error(path, force_col="Fy")


def test_column_in_two_roles(tmp_path: Path) -> None:
    path = write(tmp_path, "walk.csv", table(["time", "Fz"], 2))
    assert "column 'Fz' chosen as both force and contra" in error(path, force_col="Fz", contra_col="Fz")


@pytest.mark.parametrize(("options", "message"), [
    ({"leg_angle_col": "leg_deg", "shank_markers": "KNEE,ANKLE"},
     "shank_markers and leg_angle_col both give the leg angle: give one"),
    ({"leg_angle_unit": "deg"}, "leg_angle_unit deg: the unit of a leg-angle column; give leg_angle_col"),
    ({"leg_angle_unit": "rad", "shank_markers": "KNEE,ANKLE"},
     "leg_angle_unit rad: the unit of a leg-angle column; give leg_angle_col, not shank_markers"),
    ({"leg_angle_col": "leg", "leg_angle_unit": "grad"}, "leg_angle_unit 'grad': deg or rad"),
])
def test_leg_angle_options_that_contradict_each_other(options: dict, message: str) -> None:
    from footsim.recordings.options import RecordingOptions
    with pytest.raises(InputError) as info:
        RecordingOptions(**options).checked()
    assert str(info.value) == message


def test_shank_markers_need_a_c3d_file(tmp_path: Path) -> None:
    from footsim.recordings import readers
    from footsim.recordings.options import RecordingOptions
    path = write(tmp_path, "walk.csv", table(["time", "Fz"], 2))
    with pytest.raises(InputError, match=r"walk.csv: shank_markers names markers of a C3D file; give a CSV or "
                                         r"OpenSim file's leg angle with leg_angle_col"):
        readers.leg_angle(path, RecordingOptions(shank_markers="KNEE,ANKLE"))
    assert readers.leg_angle(path, RecordingOptions()) is None
