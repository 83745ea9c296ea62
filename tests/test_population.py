"""``footsim identify --each``: every recording fitted on its own (footsim/studies/population.py).

A folder of three short synthetic recordings (one stance each) and one bad file: every good row and
the bad row with its message; the units in population.csv's columns; an interrupted run (SIGINT
to the process) resumed without refitting, its rows those of an uninterrupted run; a resume with
other options refused naming them; the same rows from a real Dask LocalCluster on loopback.

The command runs in this process (the ``command`` fixture, as runners/identify.py calls it) but where
a real process is the point: the interrupted run (a real SIGINT) and the unreachable scheduler (its
whole stderr). The recordings' body mass is given
exactly (``--mass KG:0``, the mass they were simulated with): the fits do not fit it
(test_trust.py's subject).
"""
from __future__ import annotations

import csv
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from footsim.errors import InputError
from footsim.fitting.synthetic import synthetic_recording
from footsim.model import params
from footsim.model.library import load
from footsim.recordings.options import RecordingOptions
from footsim.studies import population

ROOT = Path(__file__).resolve().parents[1]
RUNNER = ROOT / "runners" / "identify.py"
ZETA = (0.6, 0.8, 1.0)
"""The recordings' zeta, as factors of the preset's."""
FIT = ["--fit", "E,zeta", "--intervals", "wald"]
PRESET = params.load()
MASS = PRESET["M_max"] + PRESET["m_p"]
"""[kg] the synthetic recordings' body mass."""
GIVEN_MASS = ["--mass", f"{MASS!r}:0"]
"""The mass known exactly (a standard uncertainty of 0 kg)."""
BAD = "bad.csv"
BAD_MESSAGE = "bad.csv, line 3: only 2 data rows, need at least 10"


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """s1.csv, s2.csv, s3.csv (one stance of 200 samples each, the other foot's force too) and bad.csv."""
    root = tmp_path_factory.mktemp("population")
    for k, factor in enumerate(ZETA, start=1):
        rec, _ = synthetic_recording(dict(PRESET, zeta=PRESET["zeta"] * factor), 200, 0.01, k, 1, contra=True,
                                     lib=load())
        np.savetxt(root / f"s{k}.csv", np.column_stack([rec.time, rec.force, rec.contra]), delimiter=",",
                   header="time,force_R,force_L", comments="", fmt="%.6f")
    (root / BAD).write_text("time,force_R\n0,1\n0.1,x\n")
    return root


FILES = ["s1.csv", "s2.csv", "s3.csv", BAD]


def each(command, folder: Path, out: str, *extra: str) -> subprocess.CompletedProcess:
    """``footsim identify --each`` of the folder's files into ``out``, in this process."""
    return command("identify", "--each", *FILES, *FIT, *GIVEN_MASS, "--out", out, *extra, cwd=folder)


def table(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def uninterrupted(command, folder: Path) -> Path:
    proc = each(command, folder, "whole", "--processes", "2")
    assert proc.returncode == 0, proc.stderr
    assert f"failed: {BAD}: {BAD_MESSAGE}" in proc.stdout
    assert "3 of 4 files identified" in proc.stdout
    return folder / "whole"


def test_every_good_row_and_the_bad_row_with_its_message(uninterrupted: Path) -> None:
    rows = table(uninterrupted / "population.csv")
    assert [r["file"] for r in rows] == FILES
    good, bad = rows[:3], rows[3]
    for r, factor in zip(good, ZETA):
        assert r["status"] == "ok" and r["stance"] == "1" and r["message"] == ""
        lo, value, hi = float(r["zeta_lo_1"]), float(r["zeta_1"]), float(r["zeta_hi_1"])
        assert lo < value < hi
        assert abs(value / (PRESET["zeta"] * factor) - 1) < 0.5
        assert float(r["r_squared_1"]) > 0.95
        assert float(r["body_mass_kg"]) == pytest.approx(MASS) == float(r["body_mass_fitted_kg"])   # known exactly
    assert bad["status"] == "failed" and bad["message"] == BAD_MESSAGE
    assert all(bad[k] == "" for k in ("stance", "E_Pa", "zeta_1", "r_squared_1"))
    assert (uninterrupted / "population.png").stat().st_size > 10_000


def test_population_columns_carry_units(uninterrupted: Path) -> None:
    header = next(csv.reader((uninterrupted / "population.csv").open()))
    assert header == ["file", "stance", "status", "E_Pa", "E_lo_Pa", "E_hi_Pa", "zeta_1", "zeta_lo_1", "zeta_hi_1",
                      "r_squared_1", "rmse_N", "samples", "body_mass_kg", "body_mass_fitted_kg", "body_mass_source",
                      "converged",
                      "warnings", "message"]
    assert population.columns(["K_T", "K_theta"], ["N/m", "N m/rad"])[3:9] == [
        "K_T_N_per_m", "K_T_lo_N_per_m", "K_T_hi_N_per_m", "K_theta_Nm_per_rad", "K_theta_lo_Nm_per_rad",
        "K_theta_hi_Nm_per_rad"]


def test_interrupted_run_resumes_without_refitting(command, folder: Path, uninterrupted: Path) -> None:
    out = folder / "cut"
    proc = subprocess.Popen([sys.executable, str(RUNNER), "--each", *FILES, *FIT, *GIVEN_MASS, "--out", "cut",
                             "--processes", "1"], cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while not list((out / "fits").glob("*.json")):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "fits").glob("*.json")}
    assert 1 <= len(kept) < len(FILES)
    assert f"of {len(FILES)} files are saved in cut; run the same command with --resume" in stderr
    assert not (out / "population.csv").exists()

    resumed = each(command, folder, "cut", "--processes", "1", "--resume")   # here
    assert resumed.returncode == 0, resumed.stderr
    assert {n: (out / "fits" / n).stat().st_mtime_ns for n in kept} == kept     # not refitted
    assert (out / "population.csv").read_text() == (uninterrupted / "population.csv").read_text()


def test_resume_with_other_options_is_refused_naming_them(command, folder: Path, uninterrupted: Path) -> None:
    other = command("identify", "--each", *FILES, "--fit", "zeta", "--intervals", "wald", *GIVEN_MASS,
                    "--out", "whole", "--resume", cwd=folder)
    assert other.returncode == 2
    assert other.stderr.startswith("error: --resume: --fit is ['zeta'], the interrupted run's ['E', 'zeta']")
    heavier = each(command, folder, "whole", "--resume", "--mass", "s2.csv=70")
    assert heavier.returncode == 2
    assert "error: --resume: --mass of s2.csv is 70.0, the interrupted run's" in heavier.stderr
    again = each(command, folder, "whole")
    assert again.returncode == 2 and "--out whole: holds a run of identify_each already; continue it with --resume" \
        in again.stderr


def test_library_refuses_bad_arguments_naming_them(folder: Path) -> None:
    with pytest.raises(InputError) as exc:
        population.identify_each([folder / "s1.csv"], folder / "x", workers=2, processes=2)
    assert str(exc.value) == "processes, workers: give one of them (where the fits run)"
    with pytest.raises(InputError, match=r"^fit Q: unknown parameter"):
        population.identify_each([folder / "s1.csv"], folder / "x", fit=["Q"])
    with pytest.raises(InputError, match=r"^recordings: .*s1.csv is given twice"):
        population.identify_each([folder / "s1.csv"] * 2, folder / "x")
    assert not (folder / "x").exists()


def test_dask_local_cluster_gives_the_same_rows(folder: Path, uninterrupted: Path) -> None:
    cwd = Path.cwd()
    os.chdir(folder)
    try:
        rows = population.identify_each(["s2.csv", BAD], "dask", RecordingOptions(mass=MASS, mass_sd=0.0), workers=1,
                                        progress=False, fit=["E", "zeta"], intervals="wald")
    finally:
        os.chdir(cwd)
    whole = table(uninterrupted / "population.csv")
    assert rows == [whole[1], whole[3]]


def test_unreachable_scheduler_is_one_line_and_no_folder(folder: Path) -> None:
    """A real process: nothing else on its stderr (Dask's logging included)."""
    with socket.socket() as s:      # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.run([sys.executable, str(RUNNER), "--each", *FILES, *FIT, *GIVEN_MASS, "--out", "nowhere",
                           "--scheduler", f"tcp://127.0.0.1:{port}"], capture_output=True, text=True, cwd=folder,
                          timeout=300)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith(f"error: --scheduler tcp://127.0.0.1:{port}: cannot reach the scheduler")
    assert proc.stderr.count("\n") == 1
    assert not (folder / "nowhere").exists()
