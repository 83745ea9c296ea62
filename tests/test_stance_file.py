"""simulate.py --inputs FILE: inputs tables and force-plate recordings as stances, and bad input.

Bad input must give exit status 2, one line on stderr, no traceback and no output folder.
"""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from footsim.errors import InputError
from footsim.fitting.synthetic import synthetic_recording
from footsim.model import params, prescribed, simulation
from footsim.recordings import stance_file
from footsim.recordings.options import RecordingOptions

ROOT = Path(__file__).resolve().parents[1]
SIMULATE = ROOT / "runners" / "simulate.py"
TREADMILL = ROOT / "footsim" / "data" / "treadmill_vertical_grf.csv"


def run(*args: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SIMULATE), *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)


def column(path: Path, name: str) -> np.ndarray:
    with path.open(newline="") as fh:
        return np.array([float(row[name]) for row in csv.DictReader(fh)])


def write(path: Path, header: str, rows) -> Path:
    path.write_text(header + "\n" + "".join(",".join(f"{v!r}" if isinstance(v, float) else str(v) for v in row)
                                            + "\n" for row in rows))
    return path


@cache
def walk() -> simulation.Result:
    return simulation.simulate("walk", params.load())


def test_the_walks_own_inputs_give_its_force(tmp_path):
    """The issue's test: every 5th row of walk.csv (time_s, effective_mass_kg, theta1_deg) gives
    the walk's contact force within 0.5 % of its peak (measured: 0.0012 %)."""
    res = run("--case", "walk", "--out", tmp_path / "case")
    assert res.returncode == 0, res.stderr
    walk_csv = tmp_path / "case" / "walk.csv"
    with walk_csv.open(newline="") as fh:
        rows = list(csv.DictReader(fh))[::5]
    mine = tmp_path / "mystance.csv"
    mine.write_text("time_s,effective_mass_kg,theta1_deg\n"
                    + "".join(f"{r['time_s']},{r['effective_mass_kg']},{r['theta1_deg']}\n" for r in rows))
    out = tmp_path / "out"
    res = run("--inputs", mine, "--out", out)
    assert res.returncode == 0, res.stderr
    expected, got = column(walk_csv, "contact_force_N"), column(out / "mystance.csv", "contact_force_N")
    assert got.shape == expected.shape
    assert np.max(np.abs(got - expected)) <= 0.005 * np.max(expected)
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"mystance"}
    assert abs(summary["mystance"]["peak_contact_force_N"] - expected.max()) <= 0.005 * expected.max()
    for name in ("contact_force", "theta2", "body_displacement", "foot_displacement"):
        assert (out / f"mystance_{name}.png").stat().st_size > 1000
    assert "mystance.csv" in res.stdout and "peak contact force" in res.stdout and "paper" not in res.stdout


def test_weight_share_and_the_default_leg_angle_reproduce_the_walk(tmp_path):
    """The template's weight share at its own times, starting at 10 s, without theta1_deg: the
    walk case (its linear leg angle from theta1_start to theta1_end over the span)."""
    values = params.load()
    template = prescribed.walk(values["T"], values["theta1_start"], values["theta1_end"])
    path = write(tmp_path / "share.csv", "time_s,weight_share",
                 zip((10.0 + template.time).tolist(), template.weight_share.tolist()))
    st = stance_file.load(path, values)
    assert st.name == "share" and abs(st.values["T"] - values["T"]) < 1e-12
    assert "no theta1_deg" in st.description
    r = simulation.simulate_stance(st.name, st.values, st.inputs)
    ref = walk()
    assert r.channels["theta1_rad"][0] == pytest.approx(values["theta1_start"], abs=1e-12)
    assert r.channels["theta1_rad"][-1] == pytest.approx(values["theta1_end"], abs=1e-9)
    force, expected = r.channels["contact_force_N"], ref.channels["contact_force_N"]
    assert np.max(np.abs(force - expected)) <= 1e-9 * np.max(expected)


@pytest.fixture(scope="module")
def two_stances(tmp_path_factory) -> tuple[Path, float]:
    """A synthetic recording of two preset walks with the other foot's force, noise-free, as CSV,
    and the preset's body mass."""
    values = params.load()
    rec, _ = synthetic_recording(values, samples=1000, noise=0.0, seed=3, stances=2, contra=True, contra_noise=0.0)
    path = tmp_path_factory.mktemp("recording") / "trial.csv"
    write(path, "time,force_R,force_L", zip(rec.time.tolist(), rec.force.tolist(), rec.contra.tolist()))
    return path, values["M_max"] + values["m_p"]


def test_a_recording_stance_with_the_other_foots_share(tmp_path, two_stances):
    """--stance 2 of a recording of two preset walks (--mass: the preset's body): M(t) from the other
    plate gives the walk's force to 1 % of its peak (measured 0.5 %: the detected T is 0.75075 s)."""
    path, mass = two_stances
    out = tmp_path / "out"
    res = run("--inputs", path, "--stance", "2", "--mass", mass, "--out", out)
    assert res.returncode == 0, res.stderr
    assert "stance 2" in res.stdout and "contralateral force" in res.stdout
    got = out / "trial_stance2.csv"
    t, force = column(got, "time_s"), column(got, "contact_force_N")
    ref = walk()
    assert abs(t[-1] - ref.time[-1]) < 0.003
    expected = np.interp(t, ref.time, ref.channels["contact_force_N"])
    assert np.max(np.abs(force - expected)) <= 0.01 * ref.summary["peak_contact_force_N"]
    assert column(got, "effective_mass_kg").max() == pytest.approx(mass - params.load()["m_p"], rel=1e-3)
    assert (out / "trial_stance2_contact_force.png").exists()
    assert set(json.loads((out / "summary.json").read_text())) == {"trial_stance2"}


def test_a_recording_without_the_other_foot_uses_the_template(tmp_path):
    res = run("--inputs", TREADMILL, "--stance", "2")
    assert res.returncode == 0, res.stderr
    assert "walking template" in res.stdout and "stance 2" in res.stdout


def table(tmp_path: Path, header: str, *rows: str) -> Path:
    path = tmp_path / "bad.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


GOOD = ("0,0,18", "0.1,0.5,10", "0.2,1,0")
BAD_TABLES = {
    "time not increasing": ("time_s,weight_share,theta1_deg", ("0,0,18", "0.1,0.5,10", "0.1,1,0"), "line 4"),
    "share above 1": ("time_s,weight_share", ("0,0", "0.1,1.2", "0.2,1"), "outside [0, 1]"),
    "share below 0": ("time_s,weight_share", ("0,0", "0.1,-0.1", "0.2,1"), "outside [0, 1]"),
    "no time column": ("t,weight_share", ("0,0", "0.1,1"), "missing column time_s"),
    "no share or mass": ("time_s,theta1_deg", ("0,18", "0.2,0"), "missing column weight_share or effective_mass_kg"),
    "both share and mass": ("time_s,weight_share,effective_mass_kg", ("0,0,0", "0.2,1,54"), "both"),
    "non-numeric": ("time_s,weight_share", ("0,0", "0.1,half", "0.2,1"), "line 3, column 'weight_share'"),
    "nan": ("time_s,weight_share", ("0,0", "0.1,nan", "0.2,1"), "not a finite number"),
    "one row": ("time_s,weight_share", ("0,0",), "at least 2"),
    "negative mass": ("time_s,effective_mass_kg", ("0,0", "0.1,-3", "0.2,50"), "negative"),
    "mass above M_max": ("time_s,effective_mass_kg", ("0,0", "0.1,80", "0.2,50"), "exceeds M_max"),
    "leg angle beyond 90 deg": ("time_s,weight_share,theta1_deg", ("0,0,18", "0.1,0.5,95", "0.2,1,0"), "+-90 deg"),
    "span of a few dt": ("time_s,weight_share", ("0,0", "0.0005,1"), "less than 10 RK4 steps"),
    "leg angle too fast": ("time_s,weight_share,theta1_deg", ("0,0,40", "0.0001,0.5,-40", "0.2,1,-40"),
                           "turns by"),
    "short row": ("time_s,weight_share", ("0,0", "0.1", "0.2,1"), "line 3: 1 fields"),
}


@pytest.mark.parametrize("case", BAD_TABLES, ids=list(BAD_TABLES))
def test_bad_inputs_table_is_one_line_and_status_2(tmp_path, case):
    header, rows, fragment = BAD_TABLES[case]
    path = table(tmp_path, header, *rows)
    out = tmp_path / "out"
    res = run("--inputs", path, "--out", out)
    assert res.returncode == 2, res.stdout + res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert fragment in lines[0] and str(path) in lines[0], lines[0]
    assert not out.exists()


@pytest.mark.parametrize("args, fragment", [
    (["--stance", "3"], "--stance 3"),
    ([], "2 stances; choose one with --stance K"),
    (["--stance", "1", "--mass", "3"], "--mass 3"),
], ids=["stance out of range", "several stances", "implausible mass"])
def test_bad_recording_options(tmp_path, two_stances, args, fragment):
    path, mass = two_stances
    extra = [] if "--mass" in args else ["--mass", str(mass)]
    out = tmp_path / "out"
    res = run("--inputs", path, *args, *extra, "--out", out)
    assert res.returncode == 2, res.stdout + res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], res.stderr
    assert not out.exists()


@pytest.mark.parametrize("args, fragment", [
    (["--case", "walk"], "not both"),
    (["--stance", "2"], "force-plate recording"),
], ids=["case and inputs", "recording option on a table"])
def test_conflicting_options(tmp_path, args, fragment):
    path = table(tmp_path, "time_s,weight_share,theta1_deg", *GOOD)
    res = run("--inputs", path, *args)
    assert res.returncode == 2 and fragment in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_recording_options_need_inputs():
    res = run("--case", "walk", "--mass", "70")
    assert res.returncode == 2 and "--mass apply to --inputs" in res.stderr


def test_an_inputs_object_is_checked_like_a_table():
    values = params.load()
    bad = prescribed.Inputs(np.array([0.0, 0.2, 0.1]), np.array([0.0, 0.5, 1.0]), np.zeros(3))
    with pytest.raises(InputError, match="row 2: time_s"):
        stance_file.from_inputs(bad, values)
    st = stance_file.from_inputs(prescribed.Inputs(np.array([5.0, 5.2]), np.array([0.0, 1.0]), np.zeros(2)), values)
    assert st.inputs.time[0] == 0.0 and st.values["T"] == pytest.approx(0.2)


def test_a_mot_recording_gives_the_csvs_stance(tmp_path, two_stances):
    """The same recording as OpenSim .mot (the other formats go through footsim.recordings.readers too)."""
    path, mass = two_stances
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))[1:]
    mot = tmp_path / "trial.mot"
    mot.write_text("trial\nversion=1\nendheader\ntime\tground_force_vy\t1_ground_force_vy\n"
                   + "".join("\t".join(r) + "\n" for r in rows))
    values = params.load()
    options = RecordingOptions(stance=1, mass=mass)
    a, b = stance_file.load(path, values, options), stance_file.load(mot, values, options)
    assert a.name == "trial_stance1" == b.name and a.values == b.values
    assert np.array_equal(a.inputs.weight_share, b.inputs.weight_share)


def leg_curve_deg(t: np.ndarray) -> np.ndarray:
    """A measured-looking leg angle [deg] against the recording's time [s]: not the preset's straight line."""
    return 8.0 + 14.0 * np.cos(2.0 * np.pi * t / 1.6) - 6.0 * t


@pytest.fixture(scope="module")
def with_leg_column(tmp_path_factory, two_stances) -> Path:
    """two_stances with a leg-angle column leg_deg (degrees, by its name)."""
    path, _ = two_stances
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))[1:]
    out = tmp_path_factory.mktemp("leg") / "trial_leg.csv"
    write(out, "time,force_R,force_L,leg_deg", [(*r, f"{leg_curve_deg(float(r[0])):.9f}") for r in rows])
    return out


def test_a_recordings_leg_angle_column_is_the_stances_theta1(with_leg_column, two_stances):
    """simulate --inputs and the survey's --inputs take theta1 from --leg-angle-col (RecordingOptions.leg_angle_col),
    interpolated onto the stance's grid, and say so; without it the preset's straight line."""
    from footsim.recordings import conditioning, stances
    from footsim.studies.survey import stance as survey_stance
    _, mass = two_stances
    values = params.load()
    options = RecordingOptions(stance=2, mass=mass, leg_angle_col="leg_deg")
    st = stance_file.load(with_leg_column, values, options)
    rec = conditioning.read(str(with_leg_column), options)
    hs = stances.numbered(rec.time, rec.force)[0][1].heel_strike_s
    assert st.leg_angle == "column 'leg_deg'" and "leg angle from the column 'leg_deg'" in st.description
    np.testing.assert_allclose(np.degrees(st.inputs.theta1), leg_curve_deg(st.inputs.time + hs), rtol=0, atol=0.02)
    preset = stance_file.load(with_leg_column, values, RecordingOptions(stance=2, mass=mass))
    assert preset.leg_angle == stance_file.PRESET_LEG_ANGLE and "leg angle linear" in preset.description
    assert preset.inputs.theta1[0] == pytest.approx(values["theta1_start"])
    survey, _ = survey_stance.of_file(with_leg_column, values, options)
    assert survey.leg_angle == "column 'leg_deg'" and "from the column 'leg_deg'" in survey.fixed["theta1_start"]
    np.testing.assert_array_equal(survey.inputs.theta1, st.inputs.theta1)


def test_simulate_and_survey_take_the_leg_angle_options(tmp_path, with_leg_column, two_stances, capsys, monkeypatch):
    """The same flags as identify's; summary.json and survey.json say where theta1 came from (no figures
    drawn: they are not what this checks)."""
    from footsim.cli import simulate, survey
    from footsim.model import figures
    monkeypatch.setattr(figures, "write_stance_figures", lambda *a, **k: None)
    monkeypatch.setattr(survey.report, "scatter", lambda *a, **k: None)
    _, mass = two_stances
    common = ["--inputs", str(with_leg_column), "--stance", "2", "--mass", str(mass), "--leg-angle-col", "leg_deg"]
    assert simulate.main([*common, "--out", str(tmp_path / "sim")]) == 0
    assert "leg angle from the column 'leg_deg'" in capsys.readouterr().out
    summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    assert summary["trial_leg_stance2"]["leg_angle"] == "column 'leg_deg'"
    folder = tmp_path / "survey"
    assert survey.main([*common, "--vary", "E=4e6:6e6", "--samples", "4", "--threads", "1", "--out", str(folder)]) == 0
    meta = json.loads((folder / "survey.json").read_text())
    assert meta["leg_angle"] == "column 'leg_deg'" and meta["arguments"]["leg_angle_col"] == "leg_deg"
    with pytest.raises(InputError, match="no leg angle column 'leg'"):
        simulate.main([*common[:-1], "leg"])


def test_the_python_api_takes_the_leg_angle_options(with_leg_column, two_stances):
    """footsim.simulate passes leg_angle_col through to the recording's options (the same theta1 as the
    command's); a misspelt column is refused naming the argument, not the flag."""
    import footsim
    _, mass = two_stances
    options = RecordingOptions(stance=2, mass=mass, leg_angle_col="leg_deg")
    st = stance_file.load(with_leg_column, params.load(), options)
    r = footsim.simulate(with_leg_column, stance=2, mass=mass, leg_angle_col="leg_deg")
    preset = footsim.simulate(with_leg_column, stance=2, mass=mass)
    from footsim.model import simulation
    np.testing.assert_array_equal(r["theta1_rad"], simulation.simulate_stance(st.name, st.values, st.inputs)["theta1_rad"])
    assert np.abs(r["contact_force_N"] - preset["contact_force_N"]).max() > 1.0
    with pytest.raises(InputError, match=r"leg_angle_col") as err:
        footsim.simulate(with_leg_column, stance=2, mass=mass, leg_angle_col="leg", leg_angle_unit="deg")
    assert "--" not in str(err.value)
