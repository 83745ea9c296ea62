"""Tests of footsim.fitting.intervals: calibration of the 95 % intervals over seeded noise draws, checked on
both sides (not too narrow, not too wide), the profile likelihood, and correlated residuals.

To stay affordable the draws are short (600 samples of one stance, RK4 step 0.2 ms for truth and
fit alike) and each fit starts at the truth (the robust start is tested in test_identify.py).
"""
from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from scipy import stats

from footsim.fitting import stance_windows, identification, intervals, synthetic
from footsim.model import params
from footsim.model.library import load

NAMES = ["E", "K_T", "K_theta", "zeta"]
FACTORS = {"E": 0.5, "K_T": 0.7, "K_theta": 1.3, "zeta": 0.6}
DRAWS = 20
SAMPLES = 600
ALPHA = 0.01
"""Each statistical check fails by chance with probability 1 %."""
Z95 = float(stats.norm.ppf(0.975))
"""The two-sided 95 % quantile the widths are read with, independent of footsim.fitting.intervals (its t
quantile of several hundred degrees of freedom is 0.2 % larger)."""


@cache
def truth() -> dict[str, float]:
    v = params.load()
    return dict(v, dt=2e-4, **{n: v[n] * f for n, f in FACTORS.items()})


def fit_values() -> dict[str, float]:
    return dict(params.load(), dt=2e-4, M_max=truth()["M_max"])


def mass() -> float:
    return truth()["M_max"] + truth()["m_p"]


@cache
def draw(seed: int, ar1: float = 0.0):
    """One noise draw, fitted from the truth: (result, problem, optimum z)."""
    rec, _ = synthetic.synthetic_recording(truth(), SAMPLES, 0.01, 500 + seed, lib=load(), noise_ar1=ar1)
    stances, _ = stance_windows.build(rec, fit_values(), mass(), "all", len(NAMES))
    problem = identification.FitProblem(stances, fit_values(), NAMES, load())
    start = np.array([c.z(truth()[c.name]) for c in problem.coords])
    result = identification.identify(stances, fit_values(), NAMES, load(), starts=[start], threads=1)
    return result, problem, result.z


def band(dof: float, n_tests: int = 1) -> tuple[float, float]:
    """Two-sided band of chi2(dof) / dof holding with probability 1 - ALPHA / n_tests."""
    a = ALPHA / n_tests / 2
    return stats.chi2.ppf(a, dof) / dof, stats.chi2.ppf(1 - a, dof) / dof


def equivalent_sd(c, interval, q: float = Z95) -> float:
    """The standard deviation in z that a (possibly asymmetric) 95 % interval stands for."""
    return (c.z(interval.high) - c.z(interval.low)) / (2 * q)


def test_white_noise_intervals_are_calibrated_on_both_sides() -> None:
    """Over 20 draws: the intervals hold the truth about 95 % of the time (binomial lower bound),
    the reported covariance matches the spread of the estimates (Mahalanobis distances of the
    errors against chi2(4), two-sided), and so do the interval widths: jointly (the distances with
    the standard deviations the widths stand for, against chi2(80)/80: widths 1.5x too wide or
    too narrow fail) and parameter by parameter (mean squared error in units of the interval's
    standard deviation against chi2(20)/20)."""
    hits = {n: 0 for n in NAMES}
    d2, d2_widths, e2 = [], [], {n: [] for n in NAMES}
    for seed in range(DRAWS):
        result, problem, z = draw(seed)
        err = z[:problem.unknowns.n_params] - np.array([c.z(truth()[c.name]) for c in problem.coords])
        d2.append(float(err @ np.linalg.solve(result.covariance, err)))
        for k, (c, iv) in enumerate(zip(problem.coords, result.ci)):
            assert iv.determined, (c.name, iv)
            hits[c.name] += iv.low <= truth()[c.name] <= iv.high
            e2[c.name].append((err[k] / equivalent_sd(c, iv)) ** 2)
        sd = np.sqrt(np.diag(result.covariance))
        widths = np.array([equivalent_sd(c, iv) for c, iv in zip(problem.coords, result.ci)])
        implied = result.covariance / np.outer(sd, sd) * np.outer(widths, widths)
        d2_widths.append(float(err @ np.linalg.solve(implied, err)))
    lowest = stats.binom.ppf(ALPHA / len(NAMES), DRAWS, 0.95)
    for name, count in hits.items():
        assert count >= lowest, f"{name}: the 95 % interval held the truth {count} of {DRAWS} times"
    lo, hi = band(len(NAMES) * DRAWS)
    assert lo < np.mean(d2) / len(NAMES) < hi, f"Mahalanobis: mean d^2 / 4 = {np.mean(d2) / 4:.2f}, band {lo:.2f}-{hi:.2f}"
    assert lo < np.mean(d2_widths) / len(NAMES) < hi, \
        f"Mahalanobis with the intervals' widths: mean d^2 / 4 = {np.mean(d2_widths) / 4:.2f}, band {lo:.2f}-{hi:.2f}"
    lo, hi = band(DRAWS, len(NAMES))
    for name, values in e2.items():
        assert lo < np.mean(values) < hi, f"{name}: mean squared error / sd^2 = {np.mean(values):.2f}, band {lo:.2f}-{hi:.2f}"


def test_profile_likelihood_at_the_truth_is_chi_square() -> None:
    """The profile intervals rest on delta chi-square / s^2 being chi2-distributed: at the truth
    (the four parameters fixed, the nuisances re-optimised) it must follow chi2(4) over the draws,
    which checks the scaling of the profile on both sides."""
    values = []
    for seed in range(DRAWS):
        result, problem, z = draw(seed)
        prof = intervals._Profile(problem, z, result.intervals.covariance_full, result.intervals.reduced_chi_square)
        at_truth = z.copy()
        at_truth[:problem.unknowns.n_params] = [c.z(truth()[c.name]) for c in problem.coords]
        values.append(_delta_all(prof, problem, at_truth))
    lo, hi = band(len(NAMES) * DRAWS)
    assert lo < np.mean(values) / len(NAMES) < hi, f"mean delta / 4 = {np.mean(values) / 4:.2f}, band {lo:.2f}-{hi:.2f}"


def _delta_all(prof, problem, z: np.ndarray) -> float:
    """delta chi-square / s^2 with every parameter fixed at ``z`` and the nuisances re-optimised."""
    from scipy import optimize
    n = problem.unknowns.n_params
    free = np.arange(n, problem.unknowns.n_z)
    lo, hi = problem.z_bounds()

    def fun(x):
        full = z.copy()
        full[free] = x
        return problem.fast_residuals(full)

    res = optimize.least_squares(fun, np.clip(z[free], lo[free] + 1e-9, hi[free] - 1e-9),
                                 bounds=(lo[free], hi[free]), method="trf", ftol=1e-8, xtol=1e-8)
    return (2 * res.cost - prof.chi2) / prof.s2


def test_profile_interval_ends_are_where_the_profile_reaches_the_threshold() -> None:
    """Forced profile intervals: at each end the profile chi-square is the threshold (within the
    root tolerance), and on this nearly quadratic problem they agree with the Wald intervals."""
    result, problem, z = draw(0)
    iv = intervals.compute(problem, z, "profile")
    thr = iv.quantile ** 2
    prof = intervals._Profile(problem, z, iv.covariance_full, iv.reduced_chi_square)
    assert iv.profiled == NAMES
    for i, (c, p, w) in enumerate(zip(problem.coords, iv.white, result.ci)):
        assert p.method == "profile likelihood" and p.determined and p.note is None
        for end in (p.low, p.high):
            delta, _ = prof.point(i, c.z(end), z)
            assert abs(math.sqrt(delta / thr) - 1.0) < 2 * intervals.ROOT_TOLERANCE, (c.name, end, delta)
        wald = equivalent_sd(c, w)
        assert abs(equivalent_sd(c, p) / wald - 1.0) < 0.1, c.name


def test_correlated_residuals_are_allowed_for() -> None:
    """AR(1) noise with rho = 0.6 (variance inflation about (1 + rho) / (1 - rho) = 4, different for
    each parameter): the intervals for independent residuals are too narrow, those allowing for the
    correlation (Newey-West) match the spread of the estimates, parameter by parameter, two-sided."""
    rho = 0.6
    e2_white, e2_corr = {n: [] for n in NAMES}, {n: [] for n in NAMES}
    for seed in range(DRAWS):
        result, problem, z = draw(seed, rho)
        err = z[:problem.unknowns.n_params] - np.array([c.z(truth()[c.name]) for c in problem.coords])
        for k, c in enumerate(problem.coords):
            e2_white[c.name].append((err[k] / equivalent_sd(c, result.ci[k])) ** 2)
            e2_corr[c.name].append((err[k] / equivalent_sd(c, result.ci_correlated[k])) ** 2)
    lo, hi = band(DRAWS * len(NAMES))
    assert np.mean([np.mean(v) for v in e2_white.values()]) > hi, "independent-residual intervals should be too narrow"
    lo, hi = band(DRAWS, len(NAMES))
    for name, values in e2_corr.items():
        assert lo < np.mean(values) < hi, f"{name}: mean squared error / sd^2 = {np.mean(values):.2f}, band {lo:.2f}-{hi:.2f}"


def test_ar1_inflation_depends_on_the_jacobian_column() -> None:
    """A slowly varying column sees the full (1 + rho) / (1 - rho) of AR(1) residuals, a column
    alternating from sample to sample none of it (floored at 1); the lag-1 estimate is unbiased."""
    rng = np.random.default_rng(1)
    rho, m = 0.8, 4000
    x = synthetic.ar1_noise(rng, m, 1.0, rho)
    assert intervals.lag1(x, [m // 2, m // 2]) == pytest.approx(rho, abs=0.03)
    assert abs(intervals.lag1(rng.normal(size=m), [m])) < 3 / math.sqrt(m)
    t = np.linspace(0.0, 1.0, m)
    J = np.column_stack([np.sin(np.pi * t), (-1.0) ** np.arange(m)])
    cov = np.linalg.inv(J.T @ J)
    inflation = intervals.ar1_inflation(J, [m], rho, cov, 1.0)
    assert inflation[0] == pytest.approx((1 + rho) / (1 - rho), rel=0.02)
    assert inflation[1] == 1.0


def test_undetermined_direction_has_infinite_variance() -> None:
    J = np.array([[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]])   # the two columns are parallel
    cov = intervals.covariance(J, 1.0)
    assert np.all(np.isinf(cov))


def test_a_fit_that_missed_the_lowest_minimum_is_restarted_where_the_checks_found_it(monkeypatch) -> None:
    """A fit that ends away from the lowest minimum (here: its first solve stopped 2 sd along E
    from the optimum, the others at their conditional optimum) is found out by the intervals'
    checks, which see a chi-square below the end's (intervals.LowerMinimum); identify restarts
    there, ends at the optimum and says so."""
    result, problem, z = draw(0)
    sd = float(result.intervals.std_z[0])
    prof = intervals._Profile(problem, z, result.intervals.covariance_full, result.intervals.reduced_chi_square)
    _, off = prof.point(0, z[0] + 2.0 * sd, z)
    with pytest.raises(intervals.LowerMinimum) as found:
        intervals.compute(problem, off, "auto")
    assert 2.0 * problem.fast_cost(found.value.z) < 2.0 * problem.fast_cost(off) - intervals.LOWER_CHI2 * prof.s2
    solve, calls = identification._solve, []

    def stopped_early(p, z0):
        res = solve(p, z0)
        if not calls:
            res.x, res.cost = off.copy(), p.fast_cost(off)
        calls.append(z0)
        return res

    monkeypatch.setattr(identification, "_solve", stopped_early)
    stances, values = problem.stances, fit_values()
    again = identification.identify(stances, values, NAMES, load(), starts=[z[:len(NAMES)]], threads=1)
    assert len(calls) >= 2 and "the fit restarted there" in again.warnings[0]
    np.testing.assert_allclose(again.z[:len(NAMES)], z[:len(NAMES)], atol=0.05 * sd)


def test_other_minima_below_the_threshold_join_the_interval() -> None:
    """intervals.with_minima: another point the fit found whose chi-square lies below the threshold
    (here 1 sd along E's conditional direction, a rise of about 1) widens every interval to its own
    local interval for the threshold less its rise, with a note; one above the threshold changes nothing."""
    result, problem, z = draw(0)
    iv = result.intervals
    d = iv.covariance_full[:, 0] / iv.covariance_full[0, 0]
    chi2 = float(problem.residuals(z) @ problem.residuals(z))

    def other(sds: float):
        zm = z + sds * float(iv.std_z[0]) * d
        return zm, 2.0 * problem.fast_cost(zm)

    near, far = other(1.0), other(3.0)
    assert (far[1] - chi2) / iv.reduced_chi_square > iv.quantile ** 2
    assert intervals.with_minima(iv, problem, z, [far]).white == iv.white
    wide = intervals.with_minima(iv, problem, z, [near])
    rise = (near[1] - chi2) / iv.reduced_chi_square
    std = np.sqrt(np.diag(intervals.covariance(problem.jacobian(near[0]), iv.reduced_chi_square)))
    c = problem.coords[0]
    assert 0.5 < rise < 2.0
    assert wide.white[0].high == pytest.approx(c.value(near[0][0] + math.sqrt(iv.quantile ** 2 - rise) * std[0]),
                                               rel=1e-9)
    assert wide.white[0].low == iv.white[0].low and "another minimum" in wide.white[0].note
