"""What footsim does to a recording before fitting it (footsim.recordings.conditioning): zero offsets,
zero-lag filters, checked time columns, the body mass against the force, and R^2 below 0 flagged.

On CSV files written here from synthetic recordings (footsim.fitting.synthetic); the C3D cases are
in tests/test_c3d.py.
"""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import footsim
from footsim.cli import identify as identify_cli
from footsim.errors import InputError
from footsim.fitting import from_files
from footsim.fitting.results import r2_warning
from footsim.fitting.synthetic import synthetic_recording
from footsim.model import params
from footsim.model.library import load
from footsim.recordings import conditioning
from footsim.recordings.options import RecordingOptions
from footsim.recordings.readers import read_recording
from footsim.recordings.recording import Recording

ROOT = Path(__file__).resolve().parents[1]
RUNNER = ROOT / "runners" / "identify.py"
FORCE_OFFSET_N, CONTRA_OFFSET_N = 40.0, -25.0


@cache
def synthetic() -> tuple[Recording, float]:
    """Two stances at 1000 Hz (T = 0.75 s) with the other foot's force, and the body mass [kg]."""
    v = params.load()
    truth = dict(v, zeta=v["zeta"] * 0.6)
    rec, _ = synthetic_recording(truth, 750, 0.01, 21, 2, contra=True, lib=load())
    return rec, truth["M_max"] + truth["m_p"]


def write_csv(path: Path, time: np.ndarray, force: np.ndarray, contra: np.ndarray | None = None) -> Path:
    cols = [time, force] + ([contra] if contra is not None else [])
    header = "time,force_R" + (",force_L" if contra is not None else "")
    path.write_text("\n".join([header] + [",".join(f"{c[i]:.6f}" for c in cols) for i in range(len(time))]) + "\n")
    return path


def with_offsets(tmp_path: Path) -> Path:
    rec, _ = synthetic()
    return write_csv(tmp_path / "offset.csv", rec.time, rec.force + FORCE_OFFSET_N, rec.contra + CONTRA_OFFSET_N)


# --- zero offsets ------------------------------------------------------------------------------


def test_offsets_removed_and_reported(tmp_path: Path) -> None:
    rec, mass = synthetic()
    path = with_offsets(tmp_path)
    zeroed = conditioning.read(str(path), RecordingOptions(contra_lowpass=0))
    offsets = zeroed.conditioning["offsets"]
    # the noise is 1 % of the peak (about 8 N): the median of ~1000 swing samples is within 1 N
    assert offsets["force"]["value_N"] == pytest.approx(FORCE_OFFSET_N, abs=1.0)
    assert offsets["contra"]["value_N"] == pytest.approx(CONTRA_OFFSET_N, abs=1.5)
    assert offsets["force"]["subtracted"] and offsets["force"]["samples"] > 500
    np.testing.assert_allclose(zeroed.force, rec.force + FORCE_OFFSET_N - offsets["force"]["value_N"], atol=1e-5)
    # the synthetic recording has no offset: zeroing it subtracts almost nothing
    clean = conditioning.condition(rec, RecordingOptions())
    assert abs(clean.conditioning["offsets"]["force"]["value_N"]) < 1.0
    # identified.json's report names the offsets
    job = from_files.prepare({str(path): RecordingOptions(mass=mass)}, fit=["zeta"])
    assert job.files[0]["conditioning"]["offsets"]["force"]["value_N"] == pytest.approx(FORCE_OFFSET_N, abs=1.0)
    assert len(job.stances) == 2


def test_the_offset_of_a_noisy_plate_is_not_biased() -> None:
    """A running stance at 500 Hz (1200 N for 0.26 s) with 18 N of noise and a +4 N offset: the
    band above the running median's lowest level alone kept only the swing's lower noise (about
    50 samples) and the offset came out 4.7 N low on average over 20 draws; the symmetric passes
    keep the swing (over 300 samples) and the mean error is within 0.6 N (3 of its standard errors,
    the spread of one estimate being about 1.2 N)."""
    errors, used = [], []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        time = np.arange(0.0, 1.0, 1.0 / 500.0)
        u = time - 0.36 - rng.uniform(0.0, 1.0 / 500.0)
        force = np.where((u >= 0) & (u <= 0.26), 1200.0 * np.sin(np.pi * np.clip(u, 0.0, 0.26) / 0.26), 0.0)
        found = conditioning.offset(time, force + 4.0 + rng.normal(0.0, 18.0, time.size))
        errors.append(found.value_N - 4.0)
        used.append(found.samples)
    assert abs(np.mean(errors)) < 0.6 and min(used) > 300, (np.mean(errors), min(used))


def test_no_zero_keeps_the_raw_force(tmp_path: Path) -> None:
    path = with_offsets(tmp_path)
    raw = conditioning.read(str(path), RecordingOptions(zero=False, contra_lowpass=0))
    np.testing.assert_array_equal(raw.force, read_recording(path).force)
    assert not raw.conditioning["offsets"]["force"]["subtracted"]
    assert raw.conditioning["offsets"]["force"]["value_N"] == pytest.approx(FORCE_OFFSET_N, abs=1.0)


def test_a_plate_that_never_unloads_keeps_its_force() -> None:
    t = np.arange(2000) / 1000.0
    standing = Recording("standing", t, 700.0 + 80.0 * np.sin(2 * np.pi * 0.7 * t), None, "force", None)
    out = conditioning.condition(standing, RecordingOptions())
    np.testing.assert_array_equal(out.force, standing.force)
    assert out.conditioning["offsets"]["force"] == {"value_N": None, "samples": 0, "subtracted": False}
    assert any("never unloads" in n for n in out.notes)


def test_an_untouched_other_plate_is_no_other_plate() -> None:
    rec, _ = synthetic()
    noise = np.random.default_rng(3).normal(0.0, 2.0, rec.time.size)
    flat = dataclasses.replace(rec, contra=25.0 + noise)
    out = conditioning.condition(flat, RecordingOptions())
    assert out.contra is None and out.contra_label is None
    assert out.conditioning["offsets"]["contra"]["untouched"]
    assert any("carries no foot" in n for n in out.notes)


# --- filters -----------------------------------------------------------------------------------


def test_lowpass_is_zero_lag() -> None:
    t = np.arange(3000) / 1000.0
    slow = 300.0 * np.sin(2 * np.pi * 3.0 * t)
    noisy = slow + 40.0 * np.sin(2 * np.pi * 150.0 * t)
    out = conditioning.lowpass(t, noisy, 20.0)
    inner = slice(300, -300)
    # the 3 Hz sine keeps its phase and amplitude (a causal 4th-order filter would delay it by ~30 ms)
    assert np.max(np.abs(out[inner] - slow[inner])) < 0.01 * 300.0
    lag = np.argmax(np.correlate(out[inner], slow[inner], "full")) - (slow[inner].size - 1)
    assert lag == 0


def test_filters_are_reported_and_checked() -> None:
    rec, _ = synthetic()
    out = conditioning.condition(rec, RecordingOptions(lowpass=50.0))
    filters = out.conditioning["filters"]
    assert filters["force"]["cutoff_Hz"] == 50.0 and filters["force"]["source"] == "given"
    assert "sosfiltfilt" in filters["force"]["type"]
    assert filters["contra"] is None and conditioning.CONTRA_LOWPASS_DEFAULT_HZ is None
    given = conditioning.condition(rec, RecordingOptions(contra_lowpass=30.0)).conditioning["filters"]["contra"]
    assert given["cutoff_Hz"] == 30.0 and given["source"] == "given"
    assert conditioning.condition(rec, RecordingOptions(contra_lowpass=0)).conditioning["filters"]["contra"] is None
    assert conditioning.condition(rec, RecordingOptions()).conditioning["filters"]["force"] is None
    with pytest.raises(InputError) as info:
        conditioning.condition(rec, RecordingOptions(lowpass=600.0))
    assert "$lowpass 600" in info.value.template and "500 Hz" in str(info.value)
    with pytest.raises(InputError) as info:
        RecordingOptions(lowpass=-5.0).checked()
    assert info.value.render({}).startswith("--lowpass -5.0")


# --- time columns ------------------------------------------------------------------------------


@pytest.mark.parametrize("kind, words", [
    ("jump", "time jumps from 0.299 s to 50.3 s"),
    ("back", "time goes back"),
    ("repeat", "duplicate time"),
    ("rate", "the sampling rate varies"),
])
def test_broken_time_columns_are_refused_with_their_line(tmp_path: Path, kind: str, words: str) -> None:
    rec, _ = synthetic()
    t = np.array(rec.time)
    k = 300  # sample 300 is on line 302 (header on line 1)
    if kind == "jump":
        t[k:] += 50.0
    elif kind == "back":
        t[k] = t[k - 2]
    elif kind == "repeat":
        t[k] = t[k - 1]
    else:
        t[k:] = t[k] + (t[k:] - t[k]) * 1.02   # 2 % slower from sample 300 on
    path = write_csv(tmp_path / f"{kind}.csv", t, rec.force, rec.contra)
    with pytest.raises(InputError) as info:
        read_recording(path)
    message = str(info.value)
    assert "\n" not in message and words in message
    line = 302 if kind != "rate" else None
    if line:
        assert f"line {line}," in message
    else:
        assert "line " in message and "resample" in message
    res = subprocess.run([sys.executable, str(RUNNER), str(path), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and words in res.stderr
    assert not (tmp_path / "o").exists()


def test_rounded_or_jittered_time_stamps_are_uniform() -> None:
    """1/120 s written to the millisecond steps 8 and 9 ms; stamps jittered by +-1.3 ms around a
    10 ms clock (the bundled treadmill file) average out over 50 steps; a 2 % change of the rate does not."""
    assert conditioning.time_problem(np.round(np.arange(600) / 120.0, 3), 1e-3) is None
    clock = np.arange(3000) / 100.0
    assert conditioning.time_problem(clock + np.random.default_rng(0).uniform(-1.3e-3, 1.3e-3, clock.size)) is None
    slower = np.concatenate([clock[:1500], clock[1500] + 1.02 * (clock[1500:] - clock[1500])])
    k, what = conditioning.time_problem(slower)
    assert "the sampling rate varies" in what and 1500 <= k <= 1550


def test_resample_instead(tmp_path: Path) -> None:
    rec, _ = synthetic()
    t = np.array(rec.time)
    t[1200:] += 0.05    # a 50 ms gap in the swing after the first stance
    path = write_csv(tmp_path / "gap.csv", t, rec.force, rec.contra)
    out = conditioning.read(str(path), RecordingOptions(resample=1000.0))
    assert np.allclose(np.diff(out.time), 1e-3) and out.time[-1] == pytest.approx(t[-1], abs=1e-3)
    assert any(n.startswith("resampled to 1000 Hz by linear interpolation") for n in out.notes)
    assert out.conditioning["time"].startswith("resampled")
    np.testing.assert_allclose(out.force, np.interp(out.time, t, read_recording(path, regular=False).force
                                                    - out.conditioning["offsets"]["force"]["value_N"]), atol=1e-9)


# --- the body mass against the force; R^2 below 0 ----------------------------------------------


def test_a_mass_at_odds_with_the_force_is_warned(tmp_path: Path) -> None:
    rec, mass = synthetic()
    path = write_csv(tmp_path / "walk.csv", rec.time, rec.force, rec.contra)
    right = from_files.prepare({str(path): RecordingOptions(mass=mass)}, fit=["zeta"])
    assert right.files[0]["warnings"] == []
    heavy = from_files.prepare({str(path): RecordingOptions(mass=2.2 * mass)}, fit=["zeta"])
    (warning,) = heavy.files[0]["warnings"]
    assert "body weights" in warning and "outside the 0.6-1.3 of walking" in warning
    st = footsim.simulate(str(path), stance=1, mass=2.2 * mass, contra_lowpass=None)
    assert st.summary["peak_contact_force_N"] > 0


def test_r2_below_zero_is_flagged(tmp_path: Path) -> None:
    rec, mass = synthetic()
    # a child's walk read with an adult's mass (known exactly: not fitted): the force is
    # 40 % of what the mass says
    path = write_csv(tmp_path / "child.csv", rec.time, 0.4 * rec.force, 0.4 * rec.contra)
    out = tmp_path / "o"
    res = subprocess.run([sys.executable, str(RUNNER), str(path), "--mass", f"{mass:.3f}:0", "--stance", "1",
                          "--fit", "zeta", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    report = json.loads((out / "identified.json").read_text())
    assert report["r_squared"] < 0 and report["r_squared_below_zero"] is True
    assert any(w.startswith("R^2 ") and "below 0" in w for w in report["warnings"])
    assert "outside the 0.6-1.3 of walking" in report["recordings"][0]["warnings"][0]
    assert "(BELOW 0: worse than the mean force)" in res.stdout
    assert "is BELOW 0: the fit is not usable" in res.stdout.strip().splitlines()[-1]
    assert r2_warning(0.5) is None


# --- the command line's and the API's options ------------------------------------------------


def test_identify_options_per_file() -> None:
    args = identify_cli.parser().parse_args(["a.csv", "b.c3d", "--no-zero", "b.c3d", "--lowpass", "a.csv=50",
                                             "--contra-lowpass", "off", "--resample", "b.c3d=1000"])
    o = identify_cli._options(args)
    assert (o["a.csv"].zero, o["a.csv"].lowpass, o["a.csv"].contra_lowpass, o["a.csv"].resample) == (None, 50.0, 0.0, None)
    assert (o["b.c3d"].zero, o["b.c3d"].lowpass, o["b.c3d"].contra_lowpass, o["b.c3d"].resample) == (False, None, 0.0, 1000.0)
    every = identify_cli._options(identify_cli.parser().parse_args(["a.csv", "b.c3d", "--no-zero"]))
    assert every["a.csv"].zero is False and every["b.c3d"].zero is False
    with pytest.raises(InputError, match=r"--lowpass 'fast': not a frequency in Hz"):
        identify_cli._options(identify_cli.parser().parse_args(["a.csv", "--lowpass", "fast"]))


def test_api_keyword_arguments(tmp_path: Path) -> None:
    rec, mass = synthetic()
    path = write_csv(tmp_path / "walk.csv", rec.time, rec.force + FORCE_OFFSET_N, rec.contra)
    zeroed = footsim.simulate(str(path), stance=1, mass=mass)
    raw = footsim.simulate(str(path), stance=1, mass=mass, zero=False, lowpass=100.0, contra_lowpass=None)
    assert zeroed.summary != raw.summary
    assert footsim._conditioning(True, None, None, None) == {
        "zero": None, "lowpass": None, "contra_lowpass": None, "resample": None}
    assert footsim._conditioning(False, 50.0, 30.0, 500.0) == {
        "zero": False, "lowpass": 50.0, "contra_lowpass": 30.0, "resample": 500.0}
    with pytest.raises(InputError, match=r"\$zero|zero"):
        footsim.simulate("walk", zero=False)
