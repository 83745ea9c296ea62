"""The counts behind the intervals of a fit, against their formulas: the residuals' degrees of freedom
(s^2 and Student's t of m - n_z), and the AR(1) effective sample count m (1 - rho) / (1 + rho) on a
recording with correlated noise, down to a short strongly correlated stance whose intervals
allowing for the correlation are not determined; and the estimate of rho allowing for the fit
(footsim.fitting.autocorrelation) against its trace formula and known AR(1) draws.

Small fits (two parameters, one stance, started at the truth, Wald intervals; without nuisances the
residuals are the samples', the short stances with them): under a second each.
"""
from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy import stats

from footsim.fitting import autocorrelation, identification, stance_windows, synthetic
from footsim.model import params
from footsim.model.library import load

NAMES = ["E", "K_T"]


@cache
def truth() -> dict[str, float]:
    v = params.load()
    return dict(v, dt=2e-4, E=0.5 * v["E"], K_T=0.7 * v["K_T"])


@cache
def fit(samples: int, rho: float, seed: int, nuisance: bool = False):
    """A recording of one stance of ``samples`` samples with AR(1) noise of lag-1 correlation
    ``rho``, fitted from the truth (with the stance's nuisances if ``nuisance``): (result, problem)."""
    rec, _ = synthetic.synthetic_recording(truth(), samples, 0.01, seed, lib=load(), noise_ar1=rho)
    values = dict(params.load(), dt=2e-4, M_max=truth()["M_max"])
    stances, _ = stance_windows.build(rec, values, truth()["M_max"] + truth()["m_p"], "all", len(NAMES))
    problem = identification.FitProblem(stances, values, NAMES, load(), nuisance=nuisance)
    start = np.array([c.z(truth()[c.name]) for c in problem.coords])
    result = identification.identify(stances, values, NAMES, load(), starts=[start], threads=1, intervals="wald",
                                     nuisance=nuisance)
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
    """40 samples whose residuals' correlation is found above 0.85 (of a true 0.99; the next test's
    first draw, fitted with the nuisances; that test is about how often it is found): they count as
    fewer independent samples than the fit has coordinates plus one, so no interval allowing for the
    correlation is determined, and the note says how many they count as."""
    result, problem = fit(40, 0.99, 0, nuisance=True)
    iv = result.intervals
    m, nz = problem.residuals(result.z).size, result.z.size
    assert iv.lag1 > 0.85
    n_eff = m * (1 - iv.lag1) / (1 + iv.lag1)
    assert n_eff <= nz + 1
    for c in iv.correlated:
        assert not c.determined and c.low is None and c.high is None
        assert "not determined allowing for the correlated residuals" in c.note
        assert f"count as {n_eff:.3g} independent samples for {nz} fitted coordinates" in c.note


def test_short_strongly_correlated_stances_are_never_determined():
    """Whatever the noise draw: none of four 40-sample stances with AR(1) noise of 0.99 gets an
    interval allowing for the correlation (their residuals' lag-1 statistic is 0.45-0.87: 11-16
    independent samples by the plain estimate). Fitted with the nuisances: without them the
    random sub-sample heel strike leaves a misfit larger than the noise (norm 9-14 against 2-11
    in units of sigma), and the residuals measure the misfit rather than the noise."""
    for seed in range(4):
        result, _ = fit(40, 0.99, seed, nuisance=True)
        assert not any(c.determined for c in result.intervals.correlated), seed


def test_lag1_is_pooled_over_stances():
    """Two stances: the products across their boundary do not count (each is centred on its own mean)."""
    a, b = np.array([1.0, 2.0, 3.0, 4.0]), np.array([10.0, 8.0, 12.0, 6.0])
    xa, xb = a - a.mean(), b - b.mean()
    expected = (xa[1:] @ xa[:-1] + xb[1:] @ xb[:-1]) / (xa @ xa + xb @ xb)
    assert autocorrelation.lag1(np.concatenate([a, b]), [4, 4]) == pytest.approx(expected, rel=1e-14)


def smooth_jacobian(sizes: list[int]) -> np.ndarray:
    """Three smooth columns over each stance, shared between the stances (like a parameter's)."""
    return np.vstack([np.column_stack([np.sin(np.pi * t), np.sin(2 * np.pi * t), t * t])
                      for t in (np.linspace(0.0, 1.0, n) for n in sizes)])


def residuals(J: np.ndarray, sizes: list[int], rho: float, rng: np.random.Generator) -> np.ndarray:
    """AR(1) noise of ``rho`` per stance, less its least-squares fit by ``J``'s columns."""
    e = np.concatenate([synthetic.ar1_noise(rng, n, 1.0, rho) for n in sizes])
    U = np.linalg.svd(J, full_matrices=False)[0]
    return e - U @ (U.T @ e)


def test_expected_lag1_is_the_trace_of_the_fitted_ar1_covariance():
    """Against dense matrices: tr(A G Sigma G^T) / tr(D G Sigma G^T), G = C (I - H), C each stance's
    centring, A the within-stance lag-1 form, D the stances' rows (two stances and three prior rows)."""
    rng = np.random.default_rng(0)
    sizes, m = [30, 25], 58
    J = rng.normal(size=(m, 4))
    C, A, D = np.eye(m), np.zeros((m, m)), np.zeros((m, m))
    offset = 0
    for n in sizes:
        C[offset: offset + n, offset: offset + n] -= 1.0 / n
        idx = np.arange(offset, offset + n - 1)
        A[idx, idx + 1] = A[idx + 1, idx] = 0.5
        D[offset: offset + n, offset: offset + n] = np.eye(n)
        offset += n
    G = C @ (np.eye(m) - J @ np.linalg.pinv(J))
    for rho in (0.0, 0.5, 0.95):
        sigma = np.eye(m)
        offset = 0
        for n in sizes:
            k = np.arange(n)
            sigma[offset: offset + n, offset: offset + n] = rho ** np.abs(k[:, None] - k[None, :])
            offset += n
        V = G @ sigma @ G.T
        expected = np.trace(A @ V) / np.trace(D @ V)
        got = autocorrelation.expected_lag1(autocorrelation.fit_basis(J, sizes), sizes, rho)
        assert got == pytest.approx(expected, rel=1e-10), rho


def test_ar1_rho_removes_the_bias_of_the_fitted_residuals():
    """30 draws of AR(1) noise of 0.8 on two stances of 150 samples, fitted by three smooth columns:
    the residuals' lag-1 statistic is biased low (by about 0.03), the moment estimate is not (within
    0.02 on average), and in the first 15 draws its upper 95 % end lies above the estimate every time
    and above the truth at least 11 times (binomial(15, 0.95): fewer has probability below 1e-3)."""
    rng = np.random.default_rng(3)
    sizes, rho = [150, 150], 0.8
    J = smooth_jacobian(sizes)
    plain = np.array([autocorrelation.lag1(residuals(J, sizes, rho, rng), sizes) for _ in range(30)])
    est = np.array([autocorrelation.ar1_rho(J, sizes, p) for p in plain])
    upper = np.array([autocorrelation.ar1_rho_upper(J, sizes, p) for p in plain[:15]])
    assert np.mean(est - plain) > 0.02
    assert np.mean(est) == pytest.approx(rho, abs=0.02)
    assert np.all(upper > est[:15]) and np.sum(upper >= rho) >= 11


def test_a_short_stance_allows_for_a_strong_correlation_it_cannot_exclude():
    """40 samples, three fitted columns, AR(1) noise of 0.9 (2.1 effective samples): the rho allowed
    for leaves at most n_z + 1 = 4 effective samples (nothing determined) in at least 18 of 20 draws
    (the moment estimate alone in 11); with white noise it is 0 in every draw."""
    rng = np.random.default_rng(4)
    sizes, nz = [40], 3
    J = smooth_jacobian(sizes)
    n_eff = []
    for _ in range(20):
        r = residuals(J, sizes, 0.9, rng)
        rho = autocorrelation.allowed_rho(J, sizes, autocorrelation.lag1(r, sizes), nz)
        n_eff.append(40 * (1 - rho) / (1 + rho))
    assert sum(n <= nz + 1 for n in n_eff) >= 18
    for _ in range(20):
        r = residuals(J, sizes, 0.0, rng)
        assert autocorrelation.allowed_rho(J, sizes, autocorrelation.lag1(r, sizes), nz) == 0.0
