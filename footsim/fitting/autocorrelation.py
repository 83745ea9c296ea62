"""The AR(1) correlation of a fit's noise from its residuals, allowing for what the fit absorbed.

    rho = autocorrelation.allowed_rho(Jw, sizes, autocorrelation.lag1(r, sizes), n_z)

The residuals of a least-squares fit are ``r = M e`` with ``M = I - H``, ``H`` the hat matrix of the
weighted Jacobian ``Jw``: the fitted coordinates absorb the slow part of correlated noise ``e``, and
each stance's mean is removed before the lag-1 statistic is taken, so that statistic is biased low,
the more so the shorter the stance (40 samples of a true 0.99 behind three smooth columns:
0.72 +- 0.12). :func:`ar1_rho` picks the ``rho`` whose expected statistic under AR(1) noise ``e``
(correlation ``rho^|i-j|`` within a stance, independent between stances and on the rows after
them) equals the observed one (there: 0.92 +- 0.12). A short stance's statistic spreads too
widely to tell 0.6 from 0.99, so :func:`allowed_rho` takes the upper 95 % end
(:func:`ar1_rho_upper`) where that end leaves no more effective samples than fitted coordinates
plus one. Measured bias and spread: docs/identification.md, "Intervals".
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy import optimize
from scipy.signal import lfilter

RANK_TOLERANCE = 1e-10
RHO_MAX = 1.0 - 1e-9
"""The top of the search: where even this cannot reach the observed statistic, ``rho`` is 1."""


def lag1(r: np.ndarray, sizes: list[int]) -> float | np.ndarray:
    """Lag-1 autocorrelation of the residuals ``r``, pooled over the stances (``sizes`` samples each,
    each centred on its own mean; rows after them left out); of each column for a 2-D ``r``."""
    num = den = 0.0
    offset = 0
    for size in sizes:
        x = r[offset: offset + size] - np.mean(r[offset: offset + size], axis=0)
        offset += size
        num = num + np.sum(x[1:] * x[:-1], axis=0)
        den = den + np.sum(x * x, axis=0)
    if np.ndim(den):
        return np.divide(num, den, out=np.zeros_like(den), where=den > 0)
    return float(num / den) if den > 0 else 0.0


def allowed_rho(Jw: np.ndarray, sizes: list[int], observed: float, n_z: int, level: float = 0.95) -> float:
    """The ``rho`` the intervals allow for: :func:`ar1_rho`, unless the data cannot exclude (at ``level``)
    a correlation at which the ``m`` samples count as at most ``n_z + 1`` independent ones,
    ``m (1 - rho) / (1 + rho) <= n_z + 1``: then :func:`ar1_rho_upper`'s end (at least that ``rho``).
    That holds for an estimate of 0 too: a short stance's statistic can fall below significance even
    for a true 0.99."""
    rho = ar1_rho(Jw, sizes, observed)
    m = Jw.shape[0]
    limit = (m - n_z - 1) / (m + n_z + 1)   # n_eff = n_z + 1
    if rho >= limit:
        return rho
    excess = _quantile_excess(Jw, sizes, observed, level)
    if excess(limit) > 0.0:   # excluded: the estimate stands
        return rho
    if excess(RHO_MAX) <= 0.0:
        return 1.0
    return float(optimize.brentq(excess, limit, RHO_MAX, xtol=1e-3))


def ar1_rho(Jw: np.ndarray, sizes: list[int], observed: float) -> float:
    """The AR(1) correlation ``rho`` of the noise, by moment matching of the residuals' lag-1 statistic.

    Parameters
    ----------
    Jw : (m, n_z) array
        The weighted Jacobian at the optimum in the fitted coordinates; its first ``sum(sizes)`` rows
        are the stances' samples, one stance after the other, the rows after them (the nuisances'
        priors) independent.
    sizes : list of int
        The samples of each stance.
    observed : float
        The residuals' lag-1 statistic, each stance centred on its own mean and the products pooled
        (:func:`lag1`).

    Returns
    -------
    float
        0 where ``observed`` is not significant (at most ``2 / sqrt(m)``) or not above what white
        noise gives after the fit; 1 where not even ``rho -> 1`` gives a statistic as high (the
        residuals are more correlated than any stationary AR(1) would leave them); otherwise the
        root in [0, 1) of ``E[num](rho) / E[den](rho) = observed``, ``num`` and ``den`` the
        statistic's quadratic forms (:func:`expected_lag1`).
    """
    m = Jw.shape[0]
    if not observed > 2.0 / math.sqrt(m):
        return 0.0
    basis = fit_basis(Jw, sizes)

    def excess(rho: float) -> float:
        return expected_lag1(basis, sizes, rho) - observed

    if excess(0.0) >= 0.0:
        return 0.0
    if excess(RHO_MAX) < 0.0:
        return 1.0
    return float(optimize.brentq(excess, 0.0, RHO_MAX, xtol=1e-6))


def ar1_rho_upper(Jw: np.ndarray, sizes: list[int], observed: float, level: float = 0.95) -> float:
    """The upper ``level`` confidence end of ``rho``: the largest ``rho`` whose residuals' lag-1
    statistic has its ``1 - level`` quantile at ``observed`` (:func:`_quantile_excess`); 0 where white
    noise already puts that quantile above ``observed``, 1 where not even ``rho -> 1`` does."""
    excess = _quantile_excess(Jw, sizes, observed, level)
    if excess(RHO_MAX) <= 0.0:
        return 1.0
    if excess(0.0) >= 0.0:
        return 0.0
    return float(optimize.brentq(excess, 0.0, RHO_MAX, xtol=1e-3))


def expected_lag1(basis: tuple[np.ndarray, np.ndarray], sizes: list[int], rho: float) -> float:
    """``E[sum_s x_s[1:] . x_s[:-1]] / E[sum_s x_s . x_s]`` for ``x = C M e``, ``e`` AR(1) of ``rho``.

    With ``C`` the centring of each stance, ``C M = I - P R^T`` (``R = [u, U]``, ``P = [u, C U]``:
    ``U`` an orthonormal basis of ``Jw``'s columns, ``u`` each stance's normalised constant), so a
    quadratic form's expectation ``tr(Q C M Sigma M^T C)`` is
    ``tr(Q Sigma) - 2 tr(R^T Sigma Q P) + tr(P^T Q P R^T Sigma R)``: ``Sigma`` and ``Q`` act on
    the ``m x k`` bases (an AR(1) filter and a shift), never an ``m x m`` matrix: O(m k^2).
    """
    P, R = basis
    n = sum(sizes)
    SR = ar1_times(R, sizes, rho)
    RtSR = R.T @ SR
    AP, DP = np.zeros_like(P), np.zeros_like(P)   # Q P for the numerator and the denominator
    AP[:n], DP[:n] = _shift(P[:n], sizes), P[:n]
    num = rho * (n - len(sizes)) - 2.0 * np.sum(SR * AP) + np.sum((P.T @ AP) * RtSR)
    den = n - 2.0 * np.sum(SR * DP) + np.sum((P.T @ DP) * RtSR)
    return float(num / den) if den > 0 else 0.0


def fit_basis(Jw: np.ndarray, sizes: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The ``(P, R)`` of :func:`expected_lag1` for the weighted Jacobian ``Jw`` and the stances' ``sizes``
    (``U`` from the SVD of ``Jw``, its numerical rank)."""
    U = _column_space(Jw)
    u = np.zeros((Jw.shape[0], len(sizes)))
    offset = 0
    for k, size in enumerate(sizes):
        u[offset: offset + size, k] = 1.0 / math.sqrt(size)
        offset += size
    return np.hstack([u, U - u @ (u.T @ U)]), np.hstack([u, U])


def _quantile_excess(Jw: np.ndarray, sizes: list[int], observed: float, level: float,
                     draws: int = 200, seed: int = 0) -> Callable[[float], float]:
    """``rho ->`` the ``1 - level`` quantile of the residuals' lag-1 statistic under AR(1) noise of
    ``rho``, less ``observed``: ``draws`` noise vectors from a fixed ``seed`` (the same for every
    ``rho``, so the function is continuous), each through the fit's ``C M`` (exact for a linear
    fit): O(draws m k) per call."""
    U = _column_space(Jw)
    white = np.random.default_rng(seed).standard_normal((Jw.shape[0], draws))

    def excess(rho: float) -> float:
        e = white.copy()
        c = math.sqrt(1.0 - rho * rho)
        offset = 0
        for size in sizes:   # e_0 = w_0 (the stationary start), e_k = rho e_(k-1) + c w_k
            block = white[offset: offset + size]
            e[offset: offset + size] = lfilter([c], [1.0, -rho], block, axis=0, zi=(1.0 - c) * block[:1])[0]
            offset += size
        return float(np.quantile(lag1(e - U @ (U.T @ e), sizes), 1.0 - level)) - observed

    return excess


def _column_space(Jw: np.ndarray) -> np.ndarray:
    """An orthonormal basis of ``Jw``'s columns (its numerical rank, by SVD)."""
    U, S, _ = np.linalg.svd(Jw, full_matrices=False)
    return U[:, S > (S[0] if S.size else 0.0) * RANK_TOLERANCE]


def ar1_times(X: np.ndarray, sizes: list[int], rho: float) -> np.ndarray:
    """``Sigma(rho) X``: within each stance ``sum_j rho^|i-j| X_j`` (a forward and a backward AR(1)
    filter less the identity), the rows after the stances unchanged."""
    out = X.copy()
    offset = 0
    for size in sizes:
        block = X[offset: offset + size]
        fwd = lfilter([1.0], [1.0, -rho], block, axis=0)
        bwd = lfilter([1.0], [1.0, -rho], block[::-1], axis=0)[::-1]
        out[offset: offset + size] = fwd + bwd - block
        offset += size
    return out


def _shift(X: np.ndarray, sizes: list[int]) -> np.ndarray:
    """``A X`` with ``x^T A x = sum x_i x_(i+1)`` within each stance: ``(X_(i-1) + X_(i+1)) / 2``."""
    out = np.zeros_like(X)
    offset = 0
    for size in sizes:
        block = X[offset: offset + size]
        out[offset: offset + size - 1] += 0.5 * block[1:]
        out[offset + 1: offset + size] += 0.5 * block[:-1]
        offset += size
    return out
