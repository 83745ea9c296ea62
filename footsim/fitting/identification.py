"""Identify stiffness and damping of the foot from measured vertical ground reaction forces.

    stances, _ = stance_windows.build(recording, values, body_mass_kg)     # one or several recordings
    result = identification.identify(stances, values, ["E", "K_T", "K_theta", "zeta"])
    result.table(), result.to_json()

Weighted nonlinear least squares with shared parameters over all stances (:mod:`footsim.fitting.problem`),
each stance with its own heel-strike shift and duration change; a robust start (the preset and
a Sobol scan ranked with the fast runner, the best :data:`STARTS` refined with SciPy's ``trf``
and the exact Jacobian, two at a time on two threads); 95 % intervals by
:mod:`footsim.fitting.intervals`, whose profiles, where they find a point below the optimum (a
lower minimum along a ridge the start missed), restart the fit there (:data:`RESTARTS`), and
which hold the other minima found below their thresholds (:data:`DISTINCT`); the report by
:mod:`footsim.fitting.results`. The measurements behind the choices (optimizer, window,
smoothing) are in docs/identification.md.
"""
from __future__ import annotations

import math
import time as _time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy import optimize

from footsim.errors import InputError
from footsim.fitting import intervals as intervals_mod
from footsim.fitting.coordinates import FIT_DEFAULT
from footsim.fitting.stance_windows import StanceWindow
from footsim.fitting.problem import FitProblem
from footsim.fitting.results import FitResult, r_squared, warnings_for
from footsim.fitting.unknowns import (DURATION, LEG_TOE_OFF_DEG, LEG_TOUCHDOWN_DEG, NUISANCE_UNIT_S, SHIFT,
                                      TOUCHDOWN, V0_UNIT)
from footsim.model import sobol
from footsim.model.library import Library

SCAN_POINTS = 32
SCAN_DECADE = math.log(20.0)
STARTS = 3
MAX_NFEV = 100
FTOL = 1e-6
"""Relative change of the cost that ends a start; 1e-6 of a cost of m/2 is far below one unit of
chi-square, the scale on which optima differ statistically."""
XTOL = 1e-6
RESTARTS = 2
"""Restarts from a lower minimum that the intervals' profiles find (:class:`footsim.fitting.intervals.LowerMinimum`)
at most; after them such points count as the optimum's chi-square."""
DISTINCT = 0.05
"""Two optima are distinct minima where a fitted coordinate differs by this much (5 % for a log one);
the other minima the starts and restarts found widen the intervals (:func:`footsim.fitting.intervals.with_minima`)."""


def scan_starts(problem: FitProblem, points: int = SCAN_POINTS, starts: int = STARTS,
                seed: int = 0, threads: int = 2) -> list[np.ndarray]:
    """Distinct starts (parameters' coordinates only): the lowest cost of a Sobol scan of
    ``theta_ref / 20 .. theta_ref x 20`` within the bounds, the preset, then the next lowest (the
    costs on ``threads`` threads: the compiled runs release the GIL). The first two run together;
    the preset among them makes their agreement evidence, not two starts of one basin."""
    n = problem.unknowns.n_params
    lo, hi = (b[:n] for b in problem.z_bounds())
    box_lo = np.array([max(l, -SCAN_DECADE) if c.log else l for l, c in zip(lo, problem.coords)])
    box_hi = np.array([min(h, SCAN_DECADE) if c.log else h for h, c in zip(hi, problem.coords)])
    cands = [np.clip(np.zeros(n), lo, hi)]
    if points > 0:
        sob = sobol.scrambled(n, points, np.random.default_rng(seed))   # qmc.Sobol(n, seed=seed)'s points
        cands += list(box_lo + sob * (box_hi - box_lo))
    with ThreadPoolExecutor(max_workers=max(1, threads)) as pool:
        costs = list(pool.map(lambda z: problem.copy().fast_cost(problem.start(z)), cands))
    width = np.maximum(box_hi - box_lo, 1e-12)
    order = [int(i) for i in np.argsort(costs)]
    chosen: list[np.ndarray] = []
    for i in [order[0], 0, *order[1:]]:   # cands[0] is the preset
        if len(chosen) < starts and all(np.max(np.abs(cands[i] - c) / width) > 0.15 for c in chosen):
            chosen.append(cands[i])
    return chosen


def _solve(problem: FitProblem, z0: np.ndarray) -> optimize.OptimizeResult:
    lo, hi = problem.z_bounds()
    z0 = np.clip(problem.start(z0) if z0.size == problem.unknowns.n_params else z0, lo + 1e-10, hi - 1e-10)
    res = optimize.least_squares(problem.residuals, z0, jac=problem.jacobian, bounds=(lo, hi),
                                 method="trf", x_scale=1.0, max_nfev=MAX_NFEV,
                                 ftol=FTOL, xtol=XTOL, gtol=1e-8)
    res.start = z0
    res.model_evaluations = problem.evaluations
    return res


def _same(a: optimize.OptimizeResult, b: optimize.OptimizeResult, n: int, dof: int) -> bool:
    """Two optima agree: costs within one unit of (reduced) chi-square, parameters within 5 %."""
    tol = max(a.cost, b.cost) / max(dof, 1)
    return abs(a.cost - b.cost) <= tol and np.max(np.abs(a.x[:n] - b.x[:n]), initial=0.0) < 0.05


def identify(stances: list[StanceWindow], values: dict[str, float], names=FIT_DEFAULT,
             lib: Library | None = None, starts: list[np.ndarray] | None = None,
             scan_points: int = SCAN_POINTS, n_starts: int = STARTS, threads: int = 2,
             nuisance: bool = True, bounds: dict[str, tuple[float, float, bool]] | None = None,
             intervals: str = "auto", exact: bool = True, com_harmonics: int = 0, fit_leg: bool = False,
             fixed: tuple | list = ()) -> FitResult:
    """Fit ``names`` to the measured force of ``stances`` (module docstring).

    ``starts`` (the parameters' coordinates: ln(theta / preset) for log coordinates) replaces the
    robust start; ``nuisance`` fits the heel-strike shift and the duration of each stance too;
    ``bounds`` replaces :data:`BOUNDS` (:func:`footsim.fitting.coordinates.with_overrides`); ``intervals``:
    "auto", "profile" or "wald" (:func:`footsim.fitting.intervals.compute`); ``exact``: the Jacobian's
    columns from the sensitivity runner, else forward differences over the fast one; ``com_harmonics``:
    the centre-of-mass extension's harmonics per stance (:mod:`footsim.fitting.com`; 0, the paper's
    model, by default); ``fit_leg``: each stance's leg angle at touchdown and toe-off are fitted
    (:mod:`footsim.fitting.unknowns`) in place of the preset's; ``fixed``: the fixed inputs with a
    standard uncertainty (:class:`footsim.fitting.fixed_inputs.FixedInput`), which widen the intervals,
    and what the fit assumes (:func:`footsim.fitting.fixed_inputs.assumed`: the other plate's noise, a
    completed weight share, an assumed leg angle; :func:`footsim.fitting.from_files.prepare` adds them);
    a stance's body mass is fitted with its stated uncertainty as a prior (``StanceWindow.mass_sd_kg``).
    """
    t0 = _time.perf_counter()
    problem = FitProblem(stances, values, list(names), lib, nuisance=nuisance, bounds=bounds, exact=exact,
                         com_harmonics=com_harmonics, fit_leg=fit_leg)
    m, layout = problem.measured.size, problem.unknowns
    if m <= layout.n_z:
        raise InputError(f"{m} samples cannot determine {layout.n_z} parameters")
    if starts is None:
        starts = scan_starts(problem, scan_points, n_starts, threads=threads)
    results: list[optimize.OptimizeResult] = []
    pending = [np.asarray(s, dtype=float) for s in starts]
    workers = max(1, min(threads, len(pending)))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        while pending:
            batch, pending = pending[:workers], pending[workers:]
            results += list(pool.map(lambda z: _solve(problem.copy(), z), batch))
            if len(results) >= 2 and _same(*sorted(results, key=lambda r: r.cost)[:2], layout.n_params, m - layout.n_z):
                break
    best = min(results, key=lambda r: r.cost)
    restarts: list[str] = []
    while True:
        try:
            out = _summarize(problem, best, results, intervals, [*problem.fitted_inputs(), *fixed], threads,
                             lower=len(restarts) < RESTARTS)
            break
        except intervals_mod.LowerMinimum as found:
            again = _solve(problem.copy(), found.z)
            results.append(again)
            restarts.append(f"{found}: the fit restarted there and its cost fell by "
                            f"{best.cost - again.cost:.3g} (the start had missed the lowest minimum)")
            best = min(best, again, key=lambda r: r.cost)
    out.warnings[:0] = restarts
    out.wall_s = _time.perf_counter() - t0
    return out


def _at_bound(problem: FitProblem, z: np.ndarray) -> dict[str, str]:
    """The fitted parameters whose value ended at a bound of their range."""
    zl, zh = problem.z_bounds()
    out = {}
    for k, c in enumerate(problem.coords):
        if z[k] - zl[k] < 1e-6:
            out[c.name] = "lower"
        elif zh[k] - z[k] < 1e-6:
            out[c.name] = "upper"
    return out


def bound_effects(problem: FitProblem, z: np.ndarray) -> list[dict]:
    """What each heel-strike shift or duration change that ended at its bound did to the fitted
    parameters, linearised: the Gauss-Newton step from the optimum with that nuisance alone released,
    ``dz = -(J^T J)^+ e_j (J^T r)_j`` (the other coordinates follow it along their conditional
    optimum), gives where it would go without the bound and how far the bound held the parameters
    from there (docs/identification.md, "The nuisances")."""
    layout = problem.unknowns
    if not layout.nuisance:
        return []
    lo, hi = problem.z_bounds()
    Jw, r = problem.jacobian(z), problem.residuals(z)
    gradient = Jw.T @ r
    inverse = intervals_mod.covariance(Jw, 1.0)
    n = layout.n_params
    out = []
    for k, s in enumerate(problem.stances):
        for what, label in ((SHIFT, "heel-strike shift"), (DURATION, "duration change")):
            j = layout.index(k, what)
            tol = 1e-3 * max(hi[j], 1.0)
            side = "lower" if z[j] - lo[j] < tol else "upper" if hi[j] - z[j] < tol else None
            if side is None:
                continue
            step = -inverse[:, j] * gradient[j]
            if not np.all(np.isfinite(step)):
                step = np.zeros_like(z)
            moved = {}
            for i, c in enumerate(problem.coords):
                at, free = c.value(float(z[i])), c.value(float(z[i] + step[i]))
                moved[c.name] = (at / free - 1.0) if c.log else (at - free)
            out.append({"stance": k, "nuisance": label, "side": side,
                        "value_ms": float(z[j]) * NUISANCE_UNIT_S * 1e3,
                        "free_ms": float(z[j] + step[j]) * NUISANCE_UNIT_S * 1e3,
                        "parameters_moved": moved,
                        "relative": {c.name: c.log for c in problem.coords}})
    return out


def _summarize(problem: FitProblem, best, results, mode: str, fixed: tuple | list = (), threads: int = 2,
               lower: bool = True) -> FitResult:
    z = best.x
    iv = intervals_mod.compute(problem, z, mode, threads, fixed=fixed, lower=lower)
    n = problem.unknowns.n_params
    others = [(r.x, 2.0 * float(r.cost)) for r in results
              if r is not best and np.max(np.abs(r.x[:n] - z[:n]), initial=0.0) >= DISTINCT]
    iv = intervals_mod.with_minima(iv, problem, z, others)
    r = problem.residuals(z)[:problem.samples]
    f = r / problem.weights + problem.measured
    layout = problem.unknowns
    n = layout.n_params
    cov = iv.covariance_full[:n, :n]
    std = iv.std_z[:n]
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    coords = problem.coords
    resid = f - problem.measured
    res = FitResult(
        names=problem.names, units=[c.unit for c in coords], log=[c.log for c in coords],
        value=np.array([c.value(zi) for c, zi in zip(coords, z[:n])]),
        ci=iv.white, ci_correlated=iv.correlated,
        start=np.array([c.value(zi) for c, zi in zip(coords, best.start[:n])]),
        bounds=[(c.lower, c.upper) for c in coords], covariance=cov, correlation=corr, std_z=std,
        rmse_N=float(np.sqrt(np.mean(resid**2))), r_squared=r_squared(problem.measured, f), samples=r.size,
        stances=problem.stances, simulated=f, measured=problem.measured.copy(),
        iterations=int(best.njev),
        evaluations=int(problem.evaluations + sum(x.model_evaluations for x in results)),
        converged=bool(best.status > 0), message=str(best.message), wall_s=0.0, intervals=iv,
        values=problem.parameters(z), at_bound=_at_bound(problem, z))
    if layout.nuisance:
        unit = NUISANCE_UNIT_S * 1e3
        res.shift_ms, res.duration_change_ms = layout.entries(z, SHIFT) * unit, layout.entries(z, DURATION) * unit
        res.shift_ci_ms = iv.quantile * layout.entries(iv.std_z, SHIFT) * unit
        res.duration_ci_ms = iv.quantile * layout.entries(iv.std_z, DURATION) * unit
        if layout.fit_v0:
            res.touchdown_m_s = layout.entries(z, TOUCHDOWN) * V0_UNIT
            res.touchdown_ci_m_s = iv.quantile * layout.entries(iv.std_z, TOUCHDOWN) * V0_UNIT
    if layout.fit_leg:
        res.leg_angle_deg = layout.leg_entries(z)
        res.leg_angle_ci_deg = iv.quantile * layout.leg_entries(iv.std_z)
        res.leg_angle_bounds_deg = (LEG_TOUCHDOWN_DEG, LEG_TOE_OFF_DEG)
    if layout.com_terms:
        res.com_m_s2 = layout.com_amplitudes(z)
        res.com_ci_m_s2 = iv.quantile * layout.com_amplitudes(iv.std_z)
        res.com_bounds_m_s2 = [problem.com_bounds(s) for s in problem.stances]
        res.com_T_s = problem.stances_T(z)
    res.starts = [{"start": {c.name: c.value(zi) for c, zi in zip(coords, x.start[:n])},
                   "optimum": {c.name: c.value(zi) for c, zi in zip(coords, x.x[:n])},
                   "cost": float(x.cost), "iterations": int(x.njev), "status": int(x.status)}
                  for x in results]
    res.z = np.array(z, dtype=float)
    res.z_bounds = problem.z_bounds()
    res.nuisance_bounds = bound_effects(problem, z)
    res.smoothing = smoothing_json(problem, z)
    res.warnings = warnings_for(res)
    res.dense = problem.dense_force(z)
    return res


def smoothing_json(problem: FitProblem, z: np.ndarray) -> dict:
    """The smoothing the fit used and, at the optimum, its measured effect on the simulated force."""
    out = {"contact_mode": problem.mode, "smoothed": problem.smooth}
    if problem.smooth:
        out.update({
            "smooth_max": "max(x, 0) -> (x + sqrt(x^2 + eps^2)) / 2",
            **problem.lib.manifest.smooth_maxima,
            "versus": f"the sharp {problem.sharp_mode} mode at the optimum, model grid over the fitted windows",
            **problem.smoothing_difference(z)})
    return out
