"""The counts behind the intervals of a fit, against their formulas: the residuals' degrees of freedom
(s^2 and Student's t of m - n_z), and the AR(1) effective sample count m (1 - rho) / (1 + rho) on a
recording with correlated noise, down to a short strongly correlated stance whose intervals
allowing for the correlation are not determined.

Small fits (two parameters, one stance, started at the truth, no nuisances: the residuals are the
samples', Wald intervals): under a second each.
"""
from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy import stats

from footsim.fitting import identification, intervals, stance_windows, synthetic
from footsim.model import params
from footsim.model.library import load

NAMES = ["E", "K_T"]


@cache
def truth() -> dict[str, float]:
    v = params.load()
    return dict(v, dt=2e-4, E=0.5 * v["E"], K_T=0.7 * v["K_T"])


@cache
def fit(samples: int, rho: float, seed: int):
    """A recording of one stance of ``samples`` samples with AR(1) noise of lag-1 correlation
    ``rho``, fitted from the truth: (result, problem)."""
    rec, _ = synthetic.synthetic_recording(truth(), samples, 0.01, seed, lib=load(), noise_ar1=rho)
    values = dict(params.load(), dt=2e-4, M_max=truth()["M_max"])
    stances, _ = stance_windows.build(rec, values, truth()["M_max"] + truth()["m_p"], "all", len(NAMES))
    problem = identification.FitProblem(stances, values, NAMES, load(), nuisance=False)
    start = np.array([c.z(truth()[c.name]) for c in problem.coords])
    result = identification.identify(stances, values, NAMES, load(), starts=[start], threads=1, intervals="wald",
                                     nuisance=False)
    return result, problem


def test_white_intervals_use_m_minus_nz_degrees_of_freedom():
    """s^2 = r.r / (m - n_z), the covariance s^2 (J^T J)^-1, and the Wald half-width Student's
    t_0.975(m - n_z) times its standard deviation (compared to rounding: at several hundred degrees
    of freedom one more or fewer moves t by 1e-5)."""
    result, problem = fit(600, 0.0, 1)
    iv = result.intervals
    r = problem.residuals(result.z)
    m, nz = r.size, result.z.size
    assert iv.reduced_chi_square == pytest.approx(float(r @ r) / (m - nz), rel=1e-12)
    assert iv.quantile == pytest.approx(stats.t.ppf(0.975, m - nz), rel=1e-12)
    J = problem.jacobian(result.z)
    assert iv.covariance_full == pytest.approx(iv.reduced_chi_square * np.linalg.inv(J.T @ J), rel=1e-6)
    for i, (c, w) in enumerate(zip(problem.coords, iv.white)):
        assert w.method == "wald" and w.note is None
        half = stats.t.ppf(0.975, m - nz) * np.sqrt(iv.covariance_full[i, i])
        assert c.z(w.high) - result.z[i] == pytest.approx(half, rel=1e-9)
        assert result.z[i] - c.z(w.low) == pytest.approx(half, rel=1e-9)


def test_effective_samples_of_ar1_residuals():
    """rho = 0.6: the residuals' lag-1 correlation is found (within 0.1: the fit absorbs a little),
    and the m samples count as m (1 - rho) / (1 + rho), a quarter of them."""
    result, problem = fit(600, 0.6, 1)
    iv = result.intervals
    m = problem.residuals(result.z).size
    assert iv.lag1 == pytest.approx(0.6, abs=0.1)
    assert iv.effective_samples == pytest.approx(m * (1 - iv.lag1) / (1 + iv.lag1), rel=1e-12)
    assert iv.effective_samples == pytest.approx(m / 4, rel=0.25)
    assert iv.correlation_time == pytest.approx(m / iv.effective_samples, rel=1e-12)
    nz = result.z.size
    for i, (c, w) in enumerate(zip(problem.coords, iv.correlated)):
        # Wald, with Student's t of n_eff - n_z degrees of freedom and the parameter's AR(1) variance
        assert w.method == "wald" and w.determined
        half = stats.t.ppf(0.975, iv.effective_samples - nz) * np.sqrt(iv.inflation[i] * iv.covariance_full[i, i])
        assert c.z(w.high) - result.z[i] == pytest.approx(half, rel=1e-9)
        assert result.z[i] - c.z(w.low) == pytest.approx(half, rel=1e-9)


def test_white_residuals_count_as_every_sample():
    result, problem = fit(600, 0.0, 1)
    iv = result.intervals
    assert iv.effective_samples == problem.residuals(result.z).size and iv.correlation_time == 1.0
    assert iv.correlated == iv.white


def test_a_short_strongly_correlated_stance_is_not_determined():
    """40 samples whose residuals' lag-1 correlation is found above 0.85 (of a true 0.99; the next
    test is about how often it is found): they count as fewer independent samples than the fit
    has coordinates plus one, so no interval allowing for the correlation is determined, and the
    note says how many they count as."""
    result, problem = fit(40, 0.99, 6)
    iv = result.intervals
    m, nz = problem.residuals(result.z).size, result.z.size
    assert iv.lag1 > 0.85
    n_eff = m * (1 - iv.lag1) / (1 + iv.lag1)
    assert n_eff <= nz + 1
    for c in iv.correlated:
        assert not c.determined and c.low is None and c.high is None
        assert "not determined allowing for the correlated residuals" in c.note
        assert f"count as {n_eff:.3g} independent samples for {nz} fitted coordinates" in c.note


@pytest.mark.xfail(strict=True, reason="the lag-1 correlation of 40 residuals of a true 0.99 is estimated at "
                   "0.32-0.87 (seeds 0-9): biased low (the fit absorbs the slow noise, and the mean is removed), "
                   "so that such a stance often counts as 9-20 independent samples and gets intervals")
def test_short_strongly_correlated_stances_are_never_determined():
    """Whatever the noise draw: none of four 40-sample stances with AR(1) noise of 0.99 gets an
    interval allowing for the correlation."""
    for seed in range(4):
        result, _ = fit(40, 0.99, seed)
        assert not any(c.determined for c in result.intervals.correlated), seed


def test_lag1_is_pooled_over_stances():
    """Two stances: the products across their boundary do not count (each is centred on its own mean)."""
    a, b = np.array([1.0, 2.0, 3.0, 4.0]), np.array([10.0, 8.0, 12.0, 6.0])
    xa, xb = a - a.mean(), b - b.mean()
    expected = (xa[1:] @ xa[:-1] + xb[1:] @ xb[:-1]) / (xa @ xa + xb @ xb)
    assert intervals.lag1(np.concatenate([a, b]), [4, 4]) == pytest.approx(expected, rel=1e-14)
