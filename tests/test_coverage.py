"""Coverage of the identification's 95 % intervals with a body mass known only to its stated
uncertainty (issue 18, item 4): the small version of runners/benchmark_coverage.py (which also
draws m_p, walks, and runs at 1 kHz, 20 draws per gait).

Six draws of a synthetic running stance (footsim.fitting.synthetic.two_plate_recording: 0.26 s
at 500 Hz, noise on both plates, a +4 N offset) whose truth has a body mass drawn from 56 kg +- 5 %;
the fit (footsim.fitting.from_files, as footsim.identify runs it) is given the nominal mass with
that uncertainty, which it fits as a prior, and fits K_T and K_theta (the leg angle given exactly,
the start at the truth, Wald intervals: the robust start and the profiles are tested elsewhere).
Held fixed at the nominal value, the mass's error would dominate these estimates; fitted, the data
place it to a small part of its stated uncertainty. The widths are checked against the errors on
both sides, pooled over the draws, both parameters and the mass (18 values: a per-parameter check
needs the benchmark's draws), and the same check is shown to fail for intervals three times too
wide. Fixed seeds: the draws are the same at every run.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from footsim.fitting import from_files, identification, synthetic
from footsim.model import params, simulation
from footsim.model.library import load
from footsim.recordings.options import RecordingOptions

NAMES = ["K_T", "K_theta"]
DRAWS = 6
MASS_KG, MASS_SD_KG = 56.0, 2.8
ALPHA = 0.01
"""Each statistical check fails by chance with probability 1 %."""
Z95 = float(stats.norm.ppf(0.975))


def running() -> dict[str, float]:
    """The preset's foot running: 0.26 s, the leg angle 8 deg to -22 deg, RK4 step 0.2 ms."""
    return dict(params.load(None), dt=2e-4, T=0.26, theta1_start=math.radians(8.0), theta1_end=math.radians(-22.0))


def draw(seed: int, tmp: Path) -> list[tuple[float, float, bool]]:
    """One draw: per fitted parameter and for the body mass (the error, in ln for the parameters
    and in kg for the mass, the sd its interval stands for, whether the interval holds the truth)."""
    rng = np.random.default_rng(seed)
    mass = rng.normal(MASS_KG, MASS_SD_KG)
    truth = dict(running(), M_max=mass - running()["m_p"])
    rec, _ = synthetic.two_plate_recording(truth, "run", 500.0, 1, 0.005, 0.005, 4.0, seed, load())
    path = synthetic.write_csv(rec, tmp / f"run_{seed}.csv")
    exact = {n: (truth[n], 0.0) for n in ("theta1_start", "theta1_end")}
    job = from_files.prepare({str(path): RecordingOptions(mass=MASS_KG, mass_sd=MASS_SD_KG)}, running(), NAMES,
                             leg_angle="preset", intervals="wald", uncertain=exact)
    problem = identification.FitProblem(job.stances, job.values, NAMES, load())
    start = np.array([c.z(truth[c.name]) for c in problem.coords])
    res = identification.identify(job.stances, job.values, NAMES, load(), starts=[start], threads=1,
                                  intervals="wald", fixed=job.fixed)
    out = []
    for i, (n, c) in enumerate(zip(NAMES, res.ci)):
        assert c.determined, (n, c)
        sd = (math.log(c.high) - math.log(c.low)) / (2 * Z95)
        out.append((math.log(res.value[i] / truth[n]), sd, c.low <= truth[n] <= c.high))
    (body,) = [f for f in res.intervals.fixed if f.name == "body_mass"]
    value, sd, _ = body.estimate(res.z, res.intervals.std_z)
    half = res.intervals.quantile * sd
    out.append((value - mass, sd * res.intervals.quantile / Z95, abs(value - mass) <= half))
    return out


def band(values: int) -> tuple[float, float]:
    """Two-sided band of chi2(values) / values holding with probability 1 - ALPHA."""
    return stats.chi2.ppf(ALPHA / 2, values) / values, stats.chi2.ppf(1 - ALPHA / 2, values) / values


def calibrated(errors: np.ndarray, sd: np.ndarray) -> bool:
    """The widths match the errors: the mean squared error in units of the intervals' sd within the band."""
    lo, hi = band(errors.size)
    return bool(lo < np.mean((errors / sd) ** 2) < hi)


def test_intervals_with_an_uncertain_body_mass_hold_the_truth_and_match_the_spread(tmp_path):
    """The intervals (of K_T, K_theta and the fitted body mass) hold the truth about 95 % of the time
    (binomial 1 % quantile) and their widths match the errors on both sides; the same check fails
    for intervals three times as wide; the data know the mass to under a fifth of the 2.8 kg stated."""
    rows = [r for seed in range(DRAWS) for r in draw(seed, tmp_path)]
    errors, sd = (np.array([r[k] for r in rows]) for k in range(2))
    held = sum(r[2] for r in rows)
    assert held >= stats.binom.ppf(ALPHA, len(rows), 0.95), f"held the truth {held} of {len(rows)} times"
    lo, hi = band(errors.size)
    assert calibrated(errors, sd), f"mean (error / sd)^2 = {np.mean((errors / sd) ** 2):.2f}, band {lo:.2f}-{hi:.2f}"
    assert not calibrated(errors, 3.0 * sd), "the check does not see intervals three times too wide"
    mass = slice(len(NAMES), None, len(NAMES) + 1)
    assert np.max(sd[mass]) < 0.2 * MASS_SD_KG and np.sqrt(np.mean(errors[mass] ** 2)) < 0.2 * MASS_SD_KG


@pytest.mark.parametrize("gait", ["walk", "run"])
def test_two_plate_recording_is_what_it_says(gait):
    """The generator's recording: its rate, the offset and noise of the prosthesis plate, and the
    other plate's force (the body weight in this foot's swing when walking, nothing in the flight
    when running)."""
    truth = dict(params.load(None), dt=2e-4, T=0.26 if gait == "run" else 0.75)
    rec, strikes = synthetic.two_plate_recording(truth, gait, 1000.0, 2, 0.015, 0.01, 4.0, seed=3, lib=load())
    assert np.allclose(np.diff(rec.time), 1e-3) and len(strikes) == 2
    weight = simulation.body_weight(truth)
    before = rec.time < strikes[0] - 0.06   # this foot in the air, 10 ms clear of the other's stance
    peak = float(np.max(rec.force)) - 4.0
    assert np.median(rec.force[before]) == pytest.approx(4.0, abs=4 * 0.015 * peak / math.sqrt(before.sum()))
    assert np.std(rec.force[before]) == pytest.approx(0.015 * peak, rel=0.2)
    flight = (rec.time > strikes[0] - synthetic.RUN_FLIGHT_S + 0.005) & (rec.time < strikes[0] - 0.005)
    level = 0.0 if gait == "run" else weight
    assert np.mean(rec.contra[flight]) == pytest.approx(level, abs=0.01 * weight)
    assert np.std(rec.contra[before & ~flight if gait == "walk" else flight]) == pytest.approx(0.01 * weight, rel=0.3)
