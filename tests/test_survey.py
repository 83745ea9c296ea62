"""runners/survey.py: rows equal simulate(), statuses, methods, indices, interruption and --resume,
an inputs file, and bad input (one line, exit status 2, nothing written)."""
from __future__ import annotations

import csv
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from footsim.errors import DivergenceError, InputError
from footsim.model import params, simulation
from footsim.recordings import stance_file
from footsim.recordings.options import RecordingOptions
from footsim.cli import survey as runner
from footsim.studies.survey import chunks, report, sampling

ROOT = Path(__file__).resolve().parent.parent
SURVEY = ROOT / "runners" / "survey.py"
RESIDUAL = "eq6_residual_max_Nm"
"""Zero up to rounding (1e-14 N m): compared absolutely, to 1e-9 N m."""
WELL_POSED = ["--case", "impact", "--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:5e5", "--vary", "M_min=0.1:80",
              "--samples", "128", "--method", "lhs", "--seed", "3"]
"""ok, and refused where M_min >= M_max; Eq. 6 keeps its root (rows equal simulate() to rounding)."""
DIVERGING = ["--case", "walk", "--vary", "dt=5e-3:1e-2", "--vary", "E=1e6:1e7:log", "--samples", "32"]
"""Diverged within the first steps (dt from 2 ms on diverges; near 2 ms where and whether depends on rounding)."""
MIXED = ["--vary", "dt=1e-3:4e-3", "--vary", "M_min=1:80", "--vary", "K_T=1e5:5e5"]
"""Cheap stances (750-190 steps) of every status, some chaotic (Eq. 6 without a root)."""


def survey(out: Path, *args: str) -> int:
    return runner.main([*args, "--out", str(out)])


def read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def cli(script: Path, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=timeout)


def assert_same_summary(row: dict[str, str], summary: dict) -> None:
    for key, value in summary.items():
        if key == "contact_left_sole":
            assert row[key] == str(value).lower()
        elif key == RESIDUAL:
            assert abs(float(row[key]) - value) <= 1e-9, key
        else:
            assert float(row[key]) == pytest.approx(value, rel=1e-9, abs=0), key


@pytest.fixture(scope="module")
def surveyed(tmp_path_factory) -> dict[str, tuple[Path, list[dict[str, str]]]]:
    out = {}
    for name, args in (("well_posed", WELL_POSED), ("diverging", DIVERGING), ("mixed", [*MIXED, "--samples", "256"])):
        path = tmp_path_factory.mktemp(name) / "s"
        assert survey(path, *args) == 0
        out[name] = path, read(path / "samples.csv")
    return out


def test_a_row_per_sample_with_every_status(surveyed):
    out, rows = surveyed["mixed"]
    assert [int(r["sample"]) for r in rows] == list(range(256))
    assert list(rows[0]) == ["sample", "dt", "M_min", "K_T", *chunks.METRICS, "status", "message"]
    assert {r["status"] for r in rows} == {"ok", "diverged", "refused"}
    for r in rows:
        refused = float(r["M_min"]) >= 54.0
        assert (r["status"] == "refused") == refused
        if refused:
            assert r["message"] == f"parameter M_min = {float(r['M_min']):g} kg must be below M_max"
        if r["status"] != "ok":
            assert all(r[m] == "" for m in chunks.METRICS)
        if r["status"] == "ok":
            assert ("Eq. 6 left a residual" in r["message"]) == (float(r[RESIDUAL]) > simulation.RESIDUAL_WARN)
    assert (out / "survey_scatter.png").stat().st_size > 10_000
    assert not (out / "chunks").exists()
    assert json.loads((out / "survey.json").read_text())["arguments"]["method"] == "sobol"


def _sets(row: dict[str, str], names: tuple[str, ...]) -> list[str]:
    return [f"{n}={row[n]}" for n in names]


def test_rows_equal_simulate_in_process(surveyed):
    """Random rows of each status against simulation.simulate with the same values as --set."""
    rng = np.random.default_rng(7)
    _, rows = surveyed["well_posed"]
    for status in ("ok", "refused"):
        for r in rng.choice([r for r in rows if r["status"] == status], size=3, replace=False):
            sets = _sets(r, ("E", "K_T", "M_min"))
            if status == "refused":
                with pytest.raises(InputError) as exc:
                    params.load(None, sets)
                assert exc.value.render({}) == f"--set M_min: {r['message']}"
            else:
                assert_same_summary(r, simulation.simulate("impact", params.load(None, sets)).summary)
    _, rows = surveyed["diverging"]
    for r in rng.choice(rows, size=3, replace=False):
        assert r["status"] == "diverged"
        with pytest.raises(DivergenceError) as exc:
            simulation.simulate("walk", params.load(None, _sets(r, ("dt", "E"))))
        assert str(exc.value) == r["message"]


def test_a_row_equals_the_simulate_cli(surveyed, tmp_path, command):
    """footsim simulate in this process, as runners/simulate.py runs it."""
    _, rows = surveyed["well_posed"]
    r = next(r for r in rows if r["status"] == "ok")
    proc = command("simulate", "--case", "impact", *[f"--set={s}" for s in _sets(r, ("E", "K_T", "M_min"))],
                   "--out", tmp_path / "sim")
    assert proc.returncode == 0, proc.stderr
    assert_same_summary(r, json.loads((tmp_path / "sim" / "summary.json").read_text())["impact"])


def test_rows_do_not_depend_on_chunks_or_threads(surveyed, tmp_path):
    """Byte for byte, the chaotic stances too."""
    out, _ = surveyed["mixed"]
    assert survey(tmp_path / "s", *MIXED, "--samples", "256", "--chunk", "80", "--threads", "1") == 0
    assert (tmp_path / "s" / "samples.csv").read_bytes() == (out / "samples.csv").read_bytes()


def test_methods_give_their_points():
    grid = sampling.points("grid", sampling.parse_vary(["E=1e6:1e7:log", "zeta=0.2:1"]), 9, 0)
    assert grid[:, 0] == pytest.approx([1e6] * 3 + [10 ** 6.5] * 3 + [1e7] * 3, rel=1e-12)
    assert grid[:, 1] == pytest.approx([0.2, 0.6, 1.0] * 3)
    lhs = sampling.unit_points("lhs", 16, 2, 1)
    assert all(sorted(np.floor(lhs[:, j] * 16)) == list(range(16)) for j in range(2))
    sobol = sampling.unit_points("sobol", 64, 3, 1)
    assert sobol.shape == (64, 3) and np.all((sobol >= 0) & (sobol < 1))
    assert np.array_equal(sobol, sampling.unit_points("sobol", 64, 3, 1))
    assert not np.array_equal(sobol, sampling.unit_points("sobol", 64, 3, 2))
    assert sampling.unit_points("saltelli", 8, 3, 1).shape == (8 * 8, 3)


def test_sensitivity_indices(tmp_path):
    """The sole's deformation (the foot displacement) is the contact's, E; the ankle spring K_T adds
    to the body's displacement only."""
    out = tmp_path / "sobol"
    code = survey(out, "--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:5e5",
                  "--vary", "zeta=0.5:0.9", "--samples", "64", "--sensitivity")
    assert code == 0
    assert len(read(out / "samples.csv")) == 64 * 8
    indices = json.loads((out / "sensitivity.json").read_text())
    assert set(indices) == set(chunks.METRICS)
    for metric in ("peak_contact_force_N", "foot_displacement_peak_mm"):
        assert set(indices[metric]) == {"S1", "ST", "S1_conf", "ST_conf"}
        assert set(indices[metric]["S1"]) == {"E", "K_T", "zeta"}
    foot = indices["foot_displacement_peak_mm"]["ST"]
    assert foot["E"] > 0.8 and foot["K_T"] < 0.05 and foot["zeta"] < 0.05
    assert indices["body_displacement_peak_mm"]["ST"]["K_T"] > 0.2
    assert indices["contact_left_sole"]["S1"]["E"] is None and "note" in indices["contact_left_sole"]
    assert (out / "sensitivity.png").stat().st_size > 10_000
    _indices_are_salibs(out / "samples.csv", indices, ["E", "K_T", "zeta"])


def _indices_are_salibs(samples: Path, indices: dict, names: list[str]) -> None:
    """sensitivity.json holds what SALib's sobol.analyze gives on samples.csv's columns, each index
    under its own name (S1 and ST differ little where the model is nearly additive: compared to
    rounding). The bootstrap's intervals with the seed the survey gives SALib for --seed 0."""
    from SALib.analyze import sobol

    rows = read(samples)
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    for metric in ("peak_contact_force_N", "foot_displacement_peak_mm", "body_displacement_peak_mm",
                   "theta2_max_deg"):
        y = np.array([float(r[metric]) for r in rows])
        salib = sobol.analyze(problem, y, calc_second_order=True, seed=report.SALIB_SEED_ZERO)
        for key in ("S1", "ST", "S1_conf", "ST_conf"):
            assert [indices[metric][key][n] for n in names] == pytest.approx(list(salib[key]), rel=1e-12, abs=1e-15), \
                (metric, key)
        assert all(indices[metric]["S1"][n] != indices[metric]["ST"][n] for n in names)


def test_sensitivity_refused_with_samples_not_ok(tmp_path, capsys):
    out = tmp_path / "s"
    assert survey(out, *MIXED, "--samples", "4", "--sensitivity") == 1
    err = capsys.readouterr().err
    assert "error: sensitivity:" in err and "diverged" in err and "refused of 32 samples" in err
    assert len(read(out / "samples.csv")) == 32 and not (out / "sensitivity.json").exists()


SECOND_CHUNK_WAITS = """
import runpy, sys, time
from footsim.studies.survey import cluster
evaluate = cluster.evaluate
def evaluate_once_interrupted(job, threads):
    if job.index == 1:
        time.sleep(120)     # the second chunk is where the test's SIGINT finds the survey
    return evaluate(job, threads)
cluster.evaluate = evaluate_once_interrupted
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
"""
"""runners/survey.py ARGS (``python -c SECOND_CHUNK_WAITS runners/survey.py ARGS``) whose second chunk
waits for the signal, however slowly the machine runs the test: the survey is interrupted while it
evaluates a chunk, after the first is written, never after it has finished."""


def test_interrupted_survey_resumes_to_the_uninterrupted_rows(tmp_path):
    """SIGINT after the first chunk (a real process, a real signal): the finished chunks stay,
    --resume completes them; the rows equal a run that was not interrupted (and another number of
    chunks), byte for byte."""
    args = ["--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:5e5", "--samples", "1024", "--chunk", "64"]
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "-c", SECOND_CHUNK_WAITS, str(SURVEY), *args, "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = out / "chunks" / "000000.csv"
    deadline = time.monotonic() + 120
    while not first.exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.002)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "run the same command with --resume" in err
    kept = sorted(p.name for p in (out / "chunks").iterdir())
    assert 1 <= len(kept) < 16 and kept[0] == "000000.csv" and not any(k.startswith(".") for k in kept)
    assert not (out / "samples.csv").exists()
    assert len(read(first)) == 64

    with pytest.raises(InputError, match="--resume: --samples is 512, the interrupted survey's 1024"):
        survey(out, *args, "--samples", "512", "--resume")
    assert sorted(p.name for p in (out / "chunks").iterdir()) == kept

    assert survey(out, *args, "--resume") == 0
    assert survey(tmp_path / "whole", *args[:-1], "512") == 0
    assert (out / "samples.csv").read_bytes() == (tmp_path / "whole" / "samples.csv").read_bytes()


def test_inputs_file_equals_the_walk_case(tmp_path):
    """The walk case's own inputs, tabulated at its template points, as an inputs file."""
    values = params.load()
    _, inp = simulation.case_setup("walk", values)
    path = tmp_path / "walk_inputs.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "weight_share", "theta1_deg"])
        w.writerows([repr(float(t)), repr(float(s)), repr(math.degrees(th))]
                    for t, s, th in zip(inp.time, inp.weight_share, inp.theta1))
    vary = ["--vary", "E=1e6:1e7:log", "--vary", "zeta=0.2:1", "--samples", "16"]
    assert survey(tmp_path / "file", "--inputs", str(path), *vary) == 0
    assert survey(tmp_path / "case", "--case", "walk", *vary) == 0
    for a, b in zip(read(tmp_path / "file" / "samples.csv"), read(tmp_path / "case" / "samples.csv"), strict=True):
        assert a["status"] == b["status"] == "ok"
        assert_same_summary(a, {m: (b[m] == "true") if m == "contact_left_sole" else float(b[m])
                                for m in chunks.METRICS})


def test_recording_rows_equal_simulate_stance(tmp_path):
    """A force-plate recording's stance (simulate.py --inputs FILE --stance 1) with E and K_T varied."""
    rec = ROOT / "footsim" / "data" / "treadmill_vertical_grf.csv"
    out = tmp_path / "s"
    assert survey(out, "--inputs", str(rec), "--stance", "1", "--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:5e5",
                  "--samples", "8") == 0
    options = RecordingOptions(stance=1)
    for r in read(out / "samples.csv")[:3]:
        st = stance_file.load(rec, params.load(None, _sets(r, ("E", "K_T"))), options)
        assert_same_summary(r, simulation.simulate_stance(st.name, st.values, st.inputs).summary)


BAD = {
    "unknown name": (["--vary", "E_sole=1:2"], "--vary E_sole: unknown parameter"),
    "discrete": (["--vary", "n_spheres=0:8"], "--vary n_spheres: cannot be varied (a discrete choice"),
    "derived": (["--vary", "H_ref=0:1"], "--vary H_ref: cannot be varied (it is the ankle height"),
    "another case's": (["--vary", "M_run=40:60"], "--vary M_run: cannot be varied in this survey"),
    "LO >= HI": (["--vary", "E=2e6:1e6"], "LO must be below HI"),
    "log of LO <= 0": (["--vary", "zeta=0:1:log"], "a log range needs LO > 0"),
    "malformed": (["--vary", "E=1e6"], "give NAME=LO:HI"),
    "twice": (["--vary", "E=1:2", "--vary", "E=2:3"], "--vary E: given twice"),
    "varied and set": (["--vary", "E=1e6:2e6", "--set", "E=3e6"], "also given with --set"),
    "no --vary": ([], "--vary: give at least one"),
    "not a number": (["--vary", "E=1e6:2e6", "--samples", "many"], "survey.py: argument --samples: invalid int"),
    "case and inputs": (["--vary", "E=1e6:2e6", "--case", "run", "--inputs", "{inputs}"], "not allowed with"),
    "samples < 1": (["--vary", "E=1e6:2e6", "--samples", "0"], "--samples 0: give at least 1"),
    "too many samples": (["--vary", "E=1e6:2e6", "--samples", "2000000"], "exceed the limit of 1000000"),
    "saltelli not a power of 2": (["--vary", "E=1e6:2e6", "--samples", "100", "--sensitivity"],
                                  "saltelli needs a power of 2 base samples (e.g. 64 or 128"),
    "saltelli too many": (["--vary", "E=1e6:2e6", "--vary", "zeta=0.2:1", "--samples", "262144", "--method",
                           "saltelli"], "1572864 stances exceed the limit"),
    "grid not k^d": (["--vary", "E=1e6:2e6", "--vary", "zeta=0.2:1", "--samples", "10", "--method", "grid"],
                     "needs k^2 points in all, k >= 2 per parameter (e.g. 9 or 16)"),
    "grid of 1": (["--vary", "E=1e6:2e6", "--samples", "1", "--method", "grid"], "k >= 2 per parameter"),
    "sensitivity with lhs": (["--vary", "E=1e6:2e6", "--method", "lhs", "--sensitivity"], "need --method saltelli"),
    "threads 0": (["--vary", "E=1e6:2e6", "--threads", "0"], "--threads 0: give at least 1"),
    "a bad --set": (["--vary", "E=1e6:2e6", "--set", "M_min=60"], "--set M_min: parameter M_min = 60 kg"),
    "T of an inputs file": (["--vary", "T=0.5:0.8", "--inputs", "{inputs}"], "--vary T: cannot be varied"),
    "inputs: no such file": (["--vary", "E=1e6:2e6", "--inputs", "{missing}"], "none.csv: file not found"),
    "M_max of a mass table": (["--vary", "M_max=50:60", "--inputs", "{mass}"],
                              "--vary M_max: cannot be varied in this survey (the weight share is effective_mass_kg"),
    "--stance without --inputs": (["--vary", "E=1e6:2e6", "--stance", "1"], "--stance apply to --inputs FILE"),
}
INPUTS = {
    "missing column": ("time_s,theta1_deg\n0,10\n0.5,-10\n", "missing column weight_share or effective_mass_kg"),
    "non-numeric": ("time_s,weight_share\n0,0\n0.3,abc\n0.6,0\n", "line 3, column 'weight_share': 'abc' is not a"),
    "non-increasing time": ("time_s,weight_share\n0,0\n0.3,1\n0.3,0\n", "line 4: time_s = 0.3 s does not increase"),
    "share above 1": ("time_s,weight_share\n0,0\n0.3,1.2\n0.6,0\n", "weight share of 1.2, outside [0, 1]"),
}
"""The reader is footsim.recordings.stance_file (its own tests); here: the survey passes its errors on."""


def _one_line_error(out: Path, args: list[str], expected: str) -> None:
    with pytest.raises(InputError) as exc:
        survey(out, *args)
    assert expected in str(exc.value) and "\n" not in str(exc.value)
    assert not out.exists()


@pytest.mark.parametrize("args, expected", BAD.values(), ids=BAD.keys())
def test_bad_input(tmp_path, args, expected):
    inputs, mass = tmp_path / "in.csv", tmp_path / "mass.csv"
    inputs.write_text("time_s,weight_share\n0,0\n0.4,1\n0.7,0\n")
    mass.write_text("time_s,effective_mass_kg\n0,0\n0.4,54\n0.7,0\n")
    args = [a.format(inputs=inputs, mass=mass, missing=tmp_path / "none.csv") for a in args]
    _one_line_error(tmp_path / "s", args, expected)


@pytest.mark.parametrize("text, expected", INPUTS.values(), ids=INPUTS.keys())
def test_bad_inputs_file(tmp_path, text, expected):
    path = tmp_path / "in.csv"
    path.write_text(text)
    _one_line_error(tmp_path / "s", ["--inputs", str(path), "--vary", "E=1e6:2e6"], expected)


def test_bad_input_on_the_command_line(tmp_path):
    """Through survey.py: one line on stderr, exit status 2, no folder; an existing survey is kept."""
    proc = cli(SURVEY, "--vary", "E=1e6:2e6:log", "--vary", "law=0:2", "--out", str(tmp_path / "s"))
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == "error: --vary law: cannot be varied (a discrete choice; set it with --set)\n"
    assert not (tmp_path / "s").exists()
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "survey.json").write_text("{}")
    proc = cli(SURVEY, "--vary", "E=1e6:2e6", "--out", str(tmp_path / "t"))
    assert proc.returncode == 2 and "holds a survey already; continue it with --resume" in proc.stderr
    assert [p.name for p in (tmp_path / "t").iterdir()] == ["survey.json"]
