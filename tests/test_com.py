"""The centre-of-mass extension of the identification (footsim/fitting/com.py, ``identify.py --com K``).

A synthetic stance whose body moves with a known vertical acceleration is fitted with and without
the extension: with it the amplitudes come back within their intervals; without it (the default,
the paper's model) nothing about the fit changes.
"""
from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import footsim
from footsim.errors import InputError
from footsim.fitting import com, stance_windows, identification, synthetic
from footsim.model import params
from footsim.model.library import load

TRUE_COM = (2.0, -0.7)
"""[m/s^2] a(t) = 2.0 cos(2 pi t / T) - 0.7 sin(2 pi t / T): a CoM excursion of 6 cm peak to peak."""


@cache
def truth() -> dict[str, float]:
    v = params.load()
    return dict(v, K_T=v["K_T"] * 0.7, zeta=v["zeta"] * 0.6)


def mass() -> float:
    return truth()["M_max"] + truth()["m_p"]


@cache
def recording():
    rec, _ = synthetic.synthetic_recording(truth(), 600, 0.01, 3, 1, lib=load(), com=TRUE_COM)
    return rec


def write_csv(path: Path) -> Path:
    rec = recording()
    path.write_text("time,force\n" + "".join(f"{t:.6f},{f:.4f}\n" for t, f in zip(rec.time, rec.force)))
    return path


def test_the_definition() -> None:
    """w_eff = max(w + a / g, 0); a pure cosine of amplitude A moves the CoM by 2 A (T / 2 pi)^2."""
    T, t = 0.6, np.linspace(0.0, 0.6, 7)
    a = com.acceleration(t, T, [2.0, -0.7])
    assert np.allclose(a, 2.0 * np.cos(2 * math.pi * t / T) - 0.7 * np.sin(2 * math.pi * t / T))
    w = np.array([0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0])
    assert np.allclose(com.effective_share(w, t, T, [2.0, -0.7], 9.81), np.maximum(w + a / 9.81, 0.0))
    assert com.excursion_m([3.0, 0.0], T) == pytest.approx(2 * 3.0 * (T / (2 * math.pi)) ** 2, rel=1e-4)
    lo, hi = com.bounds(T, 4)
    assert np.allclose(hi, [(2 * math.pi / T) ** 2 * 0.05] * 2 + [9.81] * 2) and np.allclose(lo, -hi)
    assert com.names(4) == ["A1", "B1", "A2", "B2"]


@pytest.mark.parametrize("bad", ["4", "x", "-1", "1.5", True, 2.0])
def test_bad_number_of_harmonics(bad) -> None:
    with pytest.raises(InputError) as err:
        com.check_harmonics(bad)
    assert str(err.value).startswith(f"com {bad!r}: ")           # the argument of footsim.identify
    assert err.value.render({}).startswith(f"--com {bad!r}: ")   # the command line's flag


def test_zero_amplitudes_are_the_papers_model() -> None:
    """With the extension on and its amplitudes zero the force is the default's, bit for bit."""
    stances, _ = stance_windows.build(recording(), truth(), mass(), "all", 2)
    default = identification.FitProblem(stances, truth(), ["K_T", "zeta"], load())
    extended = identification.FitProblem(stances, truth(), ["K_T", "zeta"], load(), com_harmonics=1)
    assert extended.unknowns.n_z == default.unknowns.n_z + 2
    z = extended.start(np.zeros(2))
    z[extended.unknowns.com_index(0, 0):extended.unknowns.com_index(0, 1) + 1] = 0.0
    assert np.array_equal(extended.force(z), default.force(default.start(np.zeros(2))))


def test_round_trip_and_the_default_unchanged(tmp_path: Path) -> None:
    """Through footsim.identify: the true amplitudes inside their 95 % intervals and the fit
    within its noise; without ``com`` no amplitude is fitted and the force lacks the motion (the
    body mass known exactly: not fitted, which is not the subject here)."""
    data = write_csv(tmp_path / "walk.csv")
    extended = footsim.identify(data, fit="K_T,zeta", mass=(mass(), 0.0), com=1, intervals="wald").to_dict()
    (stance,) = extended["stances_used"]
    c = stance["com_acceleration"]
    for true, (lo, hi) in zip(TRUE_COM, c["amplitudes_ci95_m_s2"]):
        assert lo < true < hi, (true, lo, hi)
    assert c["excursion_peak_to_peak_m"] == pytest.approx(com.excursion_m(TRUE_COM, truth()["T"]), rel=0.05)
    assert extended["r_squared"] > 0.99 and extended["com_extension"]["harmonics"] == 1
    assert abs(extended["parameters"]["K_T"]["value"] / truth()["K_T"] - 1) < 0.05
    default = footsim.identify(data, fit="K_T,zeta", mass=(mass(), 0.0), intervals="wald").to_dict()
    assert default["com_extension"] == "off (the paper's model)"
    assert "com_acceleration" not in default["stances_used"][0]
    assert default["r_squared"] < 0.9
