"""runners/identify.py end to end: outputs, readers through the command line, and every bad input.

Bad input must give exit status 2, one line on stderr naming the file and the line or column, no
traceback, and no output folder. The full run runs the script in a fresh interpreter (script); the
other cases call the command's main in this process as the script does (cli: its exit status,
stdout and stderr; an uncaught exception fails the test), which spares each an interpreter's
start-up and imports. Where a test is about something else than the intervals, the body mass is
given exactly (``--mass KG:0``, the synthetic recording's own): the fit then does not fit the mass
(the full run, the round trip and test_trust.py do).
"""
from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from footsim.cli import main
from footsim.fitting.synthetic import synthetic_recording
from footsim.model import params
from footsim.model.library import load

ROOT = Path(__file__).resolve().parents[1]
RUNNER = ROOT / "runners" / "identify.py"
TREADMILL = ROOT / "footsim" / "data" / "treadmill_vertical_grf.csv"


def script(*args: str | Path) -> subprocess.CompletedProcess:
    """runners/identify.py ARGS in a fresh interpreter."""
    return subprocess.run([sys.executable, str(RUNNER), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def cli(*args: str | Path, cwd: Path | None = None, command: str = "identify") -> subprocess.CompletedProcess:
    """``footsim identify ARGS`` (or another ``command``) in this process, as runners/identify.py calls
    it (footsim.cli.main, which ends in sys.exit), run in the folder ``cwd``: its exit status, stdout
    and stderr."""
    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        os.chdir(cwd or here)
        with redirect_stdout(out), redirect_stderr(err), pytest.raises(SystemExit) as done:
            main([command, *map(str, args)])
    finally:
        os.chdir(here)
    code = done.value.code
    return subprocess.CompletedProcess(args, code if isinstance(code, int) else 1 if code else 0,
                                       out.getvalue(), err.getvalue())


@cache
def synthetic(contra: bool = True, stances: int = 1):
    v = params.load()
    truth = dict(v, E=v["E"] * 0.5, K_T=v["K_T"] * 0.7, K_theta=v["K_theta"] * 1.3, zeta=v["zeta"] * 0.6)
    rec, _ = synthetic_recording(truth, 1100, 0.01, 11, stances, contra=contra, lib=load())
    return rec, truth["M_max"] + truth["m_p"]


@cache
def synthetic_zeta(seed: int = 12):
    """The preset with zeta x0.6 (one parameter to fit: cheap), with the other foot's force."""
    v = params.load()
    truth = dict(v, zeta=v["zeta"] * 0.6)
    rec, _ = synthetic_recording(truth, 1100, 0.01, seed, 1, contra=True, lib=load())
    return rec, truth["M_max"] + truth["m_p"], truth["zeta"]


def csv_lines(header: str | None = "time,force_R,force_L", sep: str = ",", contra: bool = True,
              rec=None) -> list[str]:
    rec = rec if rec is not None else synthetic(contra)[0]
    cols = [rec.time, rec.force] + ([rec.contra] if contra else [])
    lines = [header.replace(",", sep)] if header else []
    lines += [sep.join(f"{c[i]:.6f}" for c in cols) for i in range(len(rec.time))]
    return lines


def write(path: Path, lines: list[str] | str, bom: bool = False) -> Path:
    text = lines if isinstance(lines, str) else "\n".join(lines) + "\n"
    path.write_bytes(("\ufeff" if bom else "").encode() + text.encode())
    return path


def mot_text(names: list[str], columns: list[np.ndarray]) -> str:
    head = ["walk_grf.mot", "version=1", f"nRows={len(columns[0])}", f"nColumns={len(names)}",
            "inDegrees=yes", "endheader", "\t".join(names)]
    rows = ["\t".join(f"{c[i]:.6f}" for c in columns) for i in range(len(columns[0]))]
    return "\n".join(head + rows) + "\n"


# --- a full run ----------------------------------------------------------------------------


def test_full_run_writes_json_csv_png_and_a_table(tmp_path: Path) -> None:
    rec, mass = synthetic(True)
    data = write(tmp_path / "walk.csv", csv_lines())
    out = tmp_path / "result"
    run = script(data, "--mass", f"{mass:.4f}", "--out", out)
    assert run.returncode == 0, run.stderr
    assert "parameter" in run.stdout and "R^2" in run.stdout and "contralateral force" in run.stdout
    report = json.loads((out / "identified.json").read_text())
    assert set(report["parameters"]) == {"E", "K_T", "K_theta", "zeta"}
    for entry in report["parameters"].values():
        lo, hi = entry["ci95"]
        assert lo < entry["value"] < hi and entry["unit"]
    for key in ("covariance", "correlation", "rmse_N", "r_squared", "samples_used", "stances_used",
                "iterations", "converged", "wall_time_s", "warnings", "body_mass_kg"):
        assert key in report, key
    assert np.array(report["correlation"]).shape == (4, 4)
    assert report["converged"] and report["r_squared"] > 0.99
    assert [r["recording"] for r in report["recordings"]] == [report["recording"]] == [str(data)]
    for entry in report["parameters"].values():
        assert entry["determined"] and entry["ci95_method"] in ("wald", "profile likelihood")
        assert entry["bounds"][0] <= entry["ci95"][0] and entry["ci95"][1] <= entry["bounds"][1]
    (stance,) = report["stances_used"]
    assert stance["effective_mass_completed"] == [] and stance["assumptions"] == []
    assert 0.1 < stance["touchdown_velocity_m_s"] < 0.25
    assert report["force_column"] == "force_R" and report["contra_column"] == "force_L"
    table = np.genfromtxt(out / "fit.csv", delimiter=",", names=True)
    assert table.dtype.names == ("time_s", "measured_N", "simulated_N", "residual_N", "stance", "recording")
    assert len(table) == report["samples_used"]
    np.testing.assert_allclose(table["residual_N"], table["simulated_N"] - table["measured_N"], atol=2e-4)
    assert (out / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_headerless_treadmill_file_with_estimated_mass(tmp_path: Path) -> None:
    run = cli(TREADMILL, "--stance", "2", "--fit", "zeta", "--out", tmp_path / "o")
    assert run.returncode == 0, run.stderr
    assert "estimated" in run.stdout and "symmetric gait" in run.stdout
    report = json.loads((tmp_path / "o" / "identified.json").read_text())
    assert report["stances_used"][0]["number"] == 2
    assert report["body_mass_source"].startswith("estimated")
    assert set(report["parameters"]) == {"zeta"}


def test_opensim_left_side(tmp_path: Path) -> None:
    """The left foot ('1_' prefix) carries the stance; --side left picks it, the right is contra."""
    rec, mass = synthetic(True)
    zero = np.zeros_like(rec.time)
    names = ["time", "ground_force_vx", "ground_force_vy", "ground_force_vz",
             "1_ground_force_vx", "1_ground_force_vy", "1_ground_force_vz"]
    path = write(tmp_path / "walk_grf.mot", mot_text(names, [rec.time, zero, rec.contra, zero,
                                                             zero, rec.force, zero]))
    run = cli(path, "--side", "left", "--mass", f"{mass:.3f}:0", "--fit", "zeta", "--out", tmp_path / "o")
    assert run.returncode == 0, run.stderr
    report = json.loads((tmp_path / "o" / "identified.json").read_text())
    assert report["force_column"] == "1_ground_force_vy"
    assert report["contra_column"] == "ground_force_vy"


# --- readers through the command line (stopped at --stance 9, after reading and detection) ---


def stance_error(path: Path, *extra: str) -> str:
    run = cli(path, "--stance", "9", "--mass", "70", *extra)
    assert run.returncode == 2, run.stdout + run.stderr
    assert "Traceback" not in run.stderr
    line = run.stderr.strip()
    assert "\n" not in line
    return line


@pytest.mark.parametrize("variant", ["semicolon+bom", "tab", "headerless", "crlf", "plate names"])
def test_csv_variants_are_read(tmp_path: Path, variant: str) -> None:
    if variant == "semicolon+bom":
        path = write(tmp_path / "a.csv", csv_lines(sep=";"), bom=True)
    elif variant == "tab":
        path = write(tmp_path / "a.csv", csv_lines(sep="\t"))
    elif variant == "headerless":
        path = write(tmp_path / "a.csv", csv_lines(header=None, contra=False))
    elif variant == "crlf":
        path = write(tmp_path / "a.csv", "\r\n".join(csv_lines()) + "\r\n")
    else:
        path = write(tmp_path / "a.csv", csv_lines(header="Time (s),FP1_Fz,FP2_Fz"))
    assert stance_error(path) == f"error: --stance 9: {path} has 1 complete stance (1-1)"


@pytest.mark.parametrize("names, side, force", [
    (["time", "ground_force_vy", "1_ground_force_vy"], "right", "ground_force_vy"),
    (["time", "R_ground_force_vy", "L_ground_force_vy"], "left", "L_ground_force_vy"),
    (["time", "ground_force_r_vy", "ground_force_l_vy"], "right", "ground_force_r_vy"),
])
def test_mot_naming_conventions(tmp_path: Path, names: list[str], side: str, force: str) -> None:
    rec, _ = synthetic(True)
    stance_col, other = (rec.force, rec.contra)
    cols = [rec.time, stance_col, other] if names.index(force) == 1 else [rec.time, other, stance_col]
    path = write(tmp_path / "walk.mot", mot_text(names, cols))
    assert stance_error(path, "--side", side) == f"error: --stance 9: {path} has 1 complete stance (1-1)"


# --- bad input -----------------------------------------------------------------------------


def bad(tmp_path: Path, content: str | list[str], *extra: str, name: str = "bad.csv") -> str:
    path = write(tmp_path / name, content)
    out = tmp_path / "out"
    run = cli(path, "--out", out, *extra)
    assert run.returncode == 2, run.stdout + run.stderr
    assert "Traceback" not in run.stderr
    message = run.stderr.strip()
    assert "\n" not in message and message.startswith("error: ")
    assert str(path) in message
    assert not out.exists()
    return message


def edited(row: int, col: int, cell: str, header: str = "time,force_R,force_L") -> list[str]:
    lines = csv_lines(header)
    cells = lines[row].split(",")
    cells[col] = cell
    lines[row] = ",".join(cells)
    return lines


def test_empty_file(tmp_path: Path) -> None:
    assert "the file is empty" in bad(tmp_path, "")


def test_header_only(tmp_path: Path) -> None:
    assert "line 1: header row but no data rows" in bad(tmp_path, "time,force\n")


def test_non_numeric_cell(tmp_path: Path) -> None:
    assert "line 6, column 'force_R': 'abc' is not a number" in bad(tmp_path, edited(5, 1, "abc"))


def test_nan(tmp_path: Path) -> None:
    assert "line 8, column 'force_L': 'nan' is not a finite number" in bad(tmp_path, edited(7, 2, "nan"))


def test_time_not_increasing(tmp_path: Path) -> None:
    message = bad(tmp_path, edited(10, 0, "0.001"))
    assert "line 11, column 'time'" in message and "time goes back" in message


def test_duplicate_times(tmp_path: Path) -> None:
    lines = csv_lines()
    lines[21] = lines[20].split(",")[0] + "," + ",".join(lines[21].split(",")[1:])
    message = bad(tmp_path, lines)
    assert "line 22, column 'time': duplicate time" in message


def test_missing_force_column(tmp_path: Path) -> None:
    message = bad(tmp_path, csv_lines(header="time,pressure,temperature"))
    assert "line 1: no vertical force column" in message


def test_force_column_override_not_found(tmp_path: Path) -> None:
    assert "no force column 'Fz9'" in bad(tmp_path, csv_lines(), "--force-col", "Fz9")


def test_fewer_samples_than_a_stance_needs(tmp_path: Path) -> None:
    rec, _ = synthetic(False)
    keep = slice(None, None, 70)   # ~21 Hz: 15 samples in a stance
    lines = ["time,force"] + [f"{t:.6f},{f:.4f}" for t, f in zip(rec.time[keep], rec.force[keep])]
    message = bad(tmp_path, lines, "--mass", "70")
    assert "column 'force': stance 1" in message and "need at least" in message


def test_no_stance_above_threshold(tmp_path: Path) -> None:
    lines = ["time,force"] + [f"{0.01 * i:.2f},{700 + np.sin(i):.3f}" for i in range(300)]
    assert "column 'force': no complete stance" in bad(tmp_path, lines, "--mass", "70")


def test_ambiguous_separator(tmp_path: Path) -> None:
    lines = ["time;force,x"] + [f"{0.01 * i:.2f};{100 + i},{i}" for i in range(30)]
    assert "line 1: ambiguous column separator (comma and semicolon both fit)" in bad(tmp_path, lines)


def test_force_in_kilonewtons(tmp_path: Path) -> None:
    rec, _ = synthetic(False)
    lines = ["time,force"] + [f"{t:.6f},{f / 1000:.6f}" for t, f in zip(rec.time, rec.force)]
    assert "column 'force': peak |force|" in bad(tmp_path, lines)


def test_time_in_milliseconds(tmp_path: Path) -> None:
    rec, _ = synthetic(False)
    lines = ["time,force"] + [f"{t * 1000:.3f},{f:.4f}" for t, f in zip(rec.time, rec.force)]
    assert "column 'time': median time step" in bad(tmp_path, lines)


def test_mot_without_endheader(tmp_path: Path) -> None:
    assert "without an 'endheader'" in bad(tmp_path, "time\tground_force_vy\n0\t1\n", name="x.mot")


@pytest.mark.parametrize("args, message", [
    (("--mass", "-5"), "--mass -5"),
    (("--fit", "E,stiffness"), "--fit stiffness: unknown parameter"),
    (("--fit", "law"), "--fit law: cannot be fitted"),
    (("--stance", "two"), "--stance 'two'"),
    (("--side", "up"), "invalid choice: 'up'"),
    (("--params", "missing.toml"), "missing.toml: no such parameter file"),
])
def test_bad_arguments(tmp_path: Path, args: tuple[str, ...], message: str) -> None:
    data = write(tmp_path / "walk.csv", csv_lines())
    out = tmp_path / "out"
    run = cli(data, "--out", out, *args)
    assert run.returncode == 2, run.stdout + run.stderr
    assert "Traceback" not in run.stderr and "\n" not in run.stderr.strip()
    assert message in run.stderr
    assert not out.exists()


# --- several recordings, per-file options, search ranges -----------------------------------------


def test_two_recordings_fitted_jointly_and_reported_per_file(tmp_path: Path) -> None:
    """A two-plate CSV and a one-plate .mot of the same foot: one fit, the table, identified.json
    and fit.png per file and per stance; --mass per file (one known exactly, the other 2 kg off with
    3 kg of uncertainty: fitted, its own body mass, back to the truth), --side for one file only."""
    rec, mass, zeta = synthetic_zeta(12)
    other, _, _ = synthetic_zeta(13)
    a = write(tmp_path / "a.csv", csv_lines(rec=rec))
    b = write(tmp_path / "b.mot", mot_text(["time", "L_ground_force_vy"], [other.time, other.force]))
    out = tmp_path / "o"
    run = cli(a, b, "--mass", f"a.csv={mass:.4f}:0", "--mass", f"b.mot={mass + 2:.4f}:3", "--side", "b.mot=left",
              "--fit", "zeta", "--bounds", "zeta=0.05:1.5", "--out", out)
    assert run.returncode == 0, run.stderr
    assert f"{a}: R^2" in run.stdout and f"{b}: R^2" in run.stdout
    report = json.loads((out / "identified.json").read_text())
    assert [r["recording"] for r in report["recordings"]] == [str(a), str(b)]
    assert report["recordings"][1]["side"] == "left" and report["recordings"][1]["force_column"] == "L_ground_force_vy"
    assert [r["contra_column"] for r in report["recordings"]] == ["force_L", None]
    assert all(r["r_squared"] > 0.99 and r["stances"] == [1] for r in report["recordings"])
    assert [(s["recording"], s["number"]) for s in report["stances_used"]] == [(str(a), 1), (str(b), 1)]
    assert report["search_ranges"] == {"zeta": {"bounds": [0.05, 1.5], "space": "log", "source": "bounds"}}
    lo, hi = report["parameters"]["zeta"]["ci95"]
    assert lo < zeta < hi
    assert "recording" not in report     # one recording's keys only for a single file
    inputs = report["fixed_inputs"]["inputs"]
    assert inputs["body_mass[a.csv]"]["standard_uncertainty"] == 0.0 and "estimate" not in inputs["body_mass[a.csv]"]
    assert inputs["body_mass[b.mot]"]["estimate"] == pytest.approx(mass, abs=0.3)
    for s in report["stances_used"]:
        assert 0.0 <= s["touchdown_velocity_m_s"] <= 1.0 and s["r_squared"] > 0.99
    table = np.genfromtxt(out / "fit.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert set(table["recording"]) == {str(a), str(b)}
    assert (out / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_result_at_a_bound_is_flagged(tmp_path: Path) -> None:
    """zeta's truth 0.44 below --bounds zeta=0.5:1: zeta ends at the lower bound, said in a
    warning (naming --bounds; identified.json the library's argument, bounds), in the table and in
    identified.json."""
    rec, mass, _ = synthetic_zeta()
    data = write(tmp_path / "walk.csv", csv_lines(rec=rec))
    out = tmp_path / "o"
    run = cli(data, "--mass", f"{mass:.4f}:0", "--fit", "zeta", "--bounds", "zeta=0.5:1", "--out", out)
    assert run.returncode == 0, run.stderr
    assert "(at lower bound)" in run.stdout
    assert "warning: zeta ended at the lower bound of its physical range [0.5, 1] -" in run.stdout
    assert "(widen it with --bounds if the range is wrong" in run.stdout     # the command line's flag ...
    report = json.loads((out / "identified.json").read_text())
    assert any("(widen it with bounds if the range is wrong" in w for w in report["warnings"])   # ... the library's argument
    entry = report["parameters"]["zeta"]
    assert entry["at_bound"] == "lower" and entry["value"] == pytest.approx(0.5, rel=1e-6)
    assert entry["bounds"] == [0.5, 1.0] and entry["ci95"][0] == pytest.approx(0.5)
    assert "cut at the bound" in entry["ci95_note"]


def test_simulated_walk_round_trip(tmp_path: Path) -> None:
    """simulate.py's walk.csv starts at heel strike and ends with the force not back at zero;
    resampled to 1 kHz with 1 % noise it is identified with the body mass M_max + m_p: the
    preset's parameters lie inside the reported 95 % intervals, and the assumptions are said."""
    sim = tmp_path / "sim"
    done = cli("--case", "walk", "--out", sim, command="simulate")
    assert done.returncode == 0, done.stderr
    table = np.genfromtxt(sim / "walk.csv", delimiter=",", names=True)
    t = np.arange(0.0, table["time_s"][-1] + 1e-9, 1e-3)
    force = np.interp(t, table["time_s"], table["contact_force_N"])
    force += np.random.default_rng(1).normal(0.0, 0.01 * force.max(), force.size)
    data = write(tmp_path / "walk_1khz.csv", ["time_s,contact_force_N"] + [f"{a:.6f},{b:.4f}" for a, b in zip(t, force)])
    v = params.load()
    out = tmp_path / "o"
    run = cli(data, "--force-col", "contact_force_N", "--mass", f"{v['M_max'] + v['m_p']:g}", "--out", out)
    assert run.returncode == 0, run.stderr
    report = json.loads((out / "identified.json").read_text())
    for name, entry in report["parameters"].items():
        lo, hi = entry["ci95"]
        assert lo <= v[name] <= hi, (name, entry["value"], v[name], lo, hi)
    (stance,) = report["stances_used"]
    assert any("toe-off assumed at the last sample" in a for a in stance["assumptions"])
    assert any("heel strike" in a for a in stance["assumptions"])
    assert any("toe-off assumed at the last sample" in w for w in report["warnings"])


@pytest.mark.parametrize("args, message", [
    (("--bounds", "stiffness=1:2"), "--bounds stiffness: unknown parameter"),
    (("--bounds", "K_T=2e5:1e5"), "--bounds 'K_T=2e5:1e5': LO must be below HI"),
    (("--bounds", "K_T=0:1e5"), "K_T is fitted in log space, LO must be positive"),
    (("--bounds", "K_T=abc:1e5"), "LO and HI must be numbers"),
    (("--bounds", "K_T=1e5"), "give NAME=LO:HI"),
    (("--bounds", "law=0:1"), "--bounds law: cannot be fitted"),
    (("--mass", "abc"), "--mass 'abc': not a number"),
    (("--mass", "70", "--mass", "80"), "--mass: two values for every file"),
    (("--mass", "other.csv=70"), "other.csv is not one of the recordings"),
    (("--side", "walk.csv=up"), "invalid choice: 'up'"),
    (("--intervals", "bayes"), "invalid choice: 'bayes'"),
    (("--com", "4"), "--com '4': give the number of harmonics"),
    (("--com", "one"), "--com 'one': give the number of harmonics"),
])
def test_bad_options(tmp_path: Path, args: tuple[str, ...], message: str) -> None:
    data = write(tmp_path / "walk.csv", csv_lines())
    out = tmp_path / "out"
    run = cli(data, "--out", out, *args, cwd=tmp_path)
    assert run.returncode == 2, run.stdout + run.stderr
    assert "Traceback" not in run.stderr and "\n" not in run.stderr.strip()
    assert message in run.stderr
    assert not out.exists()


def test_a_missing_file_among_several(tmp_path: Path) -> None:
    data = write(tmp_path / "walk.csv", csv_lines())
    out = tmp_path / "out"
    run = cli(data, tmp_path / "missing.mot", "--mass", "70", "--out", out)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip() == f"error: {tmp_path / 'missing.mot'}: file not found"
    assert not out.exists()
