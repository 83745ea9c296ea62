"""95 % confidence intervals of the identified parameters: Wald or profile likelihood, for
independent residuals and allowing for correlated ones; cut at the physical bounds, or "not
determined".

    iv = intervals.compute(problem, z_hat, mode="auto")   # after identification's least squares
    iv.white[k].low, iv.white[k].high, iv.white[k].method, iv.correlated[k] ...

The rules and their calibration are in docs/identification.md ("Intervals"); in short: the Wald interval
``z +- t sqrt(cov_ii)`` is kept where the profile chi-square along the parameter's conditional
direction rises as a quadratic predicts (checked at both ends with two extra model runs);
elsewhere (nonlinear, near or beyond a bound, undetermined directions, ``mode="profile"``) the
interval is where the profile chi-square (the other parameters re-optimised) stays below the
threshold, or the bound where it never gets there. Allowing for correlated residuals (AR(1)
with ``rho`` from the residuals' lag-1 correlation allowing for what the fit absorbed,
:mod:`footsim.fitting.autocorrelation`), each parameter's variance is the least-squares
sandwich under that noise, and the ``m`` samples count as ``n_eff = m (1 - rho) / (1 + rho)``
independent ones: when ``n_eff <= n_z + 1`` nothing is determined that way. The fixed inputs'
uncertainty (:mod:`footsim.fitting.fixed_inputs`: m_p, the leg angle where assumed, ...) widens
both kinds: how far each input's 95 % range moves the estimate below and above it (refits) is
added in quadrature to that side's half-width, a Wald one's or a profile one's (in the fitting
coordinate: relative for log-coordinates). A body mass with a stated uncertainty is fitted with
it as a prior, so its part is in the covariance and the profiles already.
"""
from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np
from scipy import optimize, special

from footsim.fitting import fixed_inputs as fixed_mod
from footsim.fitting.autocorrelation import allowed_rho, ar1_times, lag1

LINEAR_TOLERANCE = 0.2
"""The Wald interval stands when the chi-square rise at its ends is within 20 % of the threshold."""
ROOT_TOLERANCE = 0.05
"""A profile end is found when sqrt(delta chi-square) is within 5 % of sqrt(threshold) (the
interval's end within about 5 % of its half-width)."""
MAX_STEPS = 5
"""Profile points per end and threshold before the last bracket is interpolated."""
PROFILE_NFEV = 30
RANK_TOLERANCE = 1e-10
LOWER_CHI2 = 0.5
"""A profile point (or a Wald end's check) whose chi-square lies this far below the optimum's (in units
of s^2) is a lower minimum the fit missed (:class:`LowerMinimum`): the same optimum, within the fit's
tolerance, differs by about 1e-4 (1e-6 of the cost); half a unit of chi-square moves a 95 %
interval's ends visibly."""


class LowerMinimum(Exception):
    """The profile of a coordinate found a point below the fit's optimum by more than
    :data:`LOWER_CHI2`: the fit's start missed the lowest minimum (on a ridge such as E with K_T);
    ``identification.identify`` restarts the fit there."""

    def __init__(self, z: np.ndarray, delta: float, coordinate: str) -> None:
        super().__init__(f"the profile of {coordinate} found a chi-square {-delta:.3g} below the optimum's")
        self.z, self.delta, self.coordinate = np.asarray(z, dtype=float), float(delta), coordinate


@dataclass(frozen=True)
class Interval:
    """One 95 % interval in the parameter's units; ``low``/``high`` None when not determined."""

    low: float | None
    high: float | None
    method: str              # "wald" or "profile likelihood"
    note: str | None = None  # why an end is a bound, or why there is no interval

    @property
    def determined(self) -> bool:
        return self.low is not None and self.high is not None

    def json(self) -> list[float] | None:
        return [float(self.low), float(self.high)] if self.determined else None


@dataclass
class Intervals:
    """Everything the intervals of one fit rest on."""

    white: list[Interval]
    correlated: list[Interval]
    covariance_full: np.ndarray   # of all coordinates, s^2 (J^T J)^+ (inf where undetermined)
    std_z: np.ndarray             # of all coordinates
    reduced_chi_square: float
    quantile: float               # t_0.975(m - n_z)
    lag1: float                   # the residuals' AR(1) correlation allowed for (autocorrelation.allowed_rho)
    correlation_time: float       # tau = (1 + rho) / (1 - rho) >= 1 (1: rho not significant)
    effective_samples: float      # m / tau
    profiled: list[str]
    inflation: np.ndarray | None = None   # per fitted parameter: AR(1) variance / independent-residual variance
    fixed: tuple = ()                     # the fixed inputs with an uncertainty (fixed_inputs.FixedInput)
    fixed_effects: fixed_mod.Effects | None = None   # each coordinate's shift per input's sd, its reach each side
    thresholds: tuple = ()   # per fitted parameter {"white": t^2, "correlated": t_eff^2 x inflation}: delta chi2 / s^2

    def shares(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Of the first ``n`` coordinates (the fitted parameters): the Wald half-width with the fixed
        inputs, and the shares of its square, noise first (:func:`footsim.fitting.fixed_inputs.shares`)."""
        e = self.fixed_effects or fixed_mod.Effects.none(n)
        return fixed_mod.shares(self.quantile * self.std_z[:n], fixed_mod.Effects(e.per_sd[:n], e.low[:n], e.high[:n],
                                                                                        widens=e.widens))


def covariance(Jw: np.ndarray, s2: float) -> np.ndarray:
    """``s^2 (J^T J)^+`` by SVD; coordinates in a null direction get infinite variance."""
    _, S, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = S > (S[0] if S.size else 0.0) * RANK_TOLERANCE
    full = s2 * ((Vt[keep].T / S[keep] ** 2) @ Vt[keep])
    if not np.all(keep):
        null = np.any(np.abs(Vt[~keep]) > 1e-3, axis=0)
        full[np.ix_(null, null)] = np.inf
    return full


def ar1_inflation(Jw: np.ndarray, sizes: list[int], rho: float, cov: np.ndarray, s2: float) -> np.ndarray:
    """Per coordinate: the variance of the least-squares estimate under AR(1) residuals of lag-1
    correlation ``rho`` (independent between stances), ``(J^T J)^-1 J^T R J (J^T J)^-1 s^2`` with
    ``R_ij = rho^|i - j|``, over its variance for independent residuals ``cov``; at least 1.
    Unlike the single factor ``(1 + rho) / (1 - rho)`` it allows for how smooth each parameter's
    Jacobian column is (a slowly varying column sees more of the correlated noise)."""
    RJ = ar1_times(Jw, sizes, rho)   # rows after the stances' samples (the nuisances' priors) are independent
    inv = cov / s2
    with np.errstate(invalid="ignore"):
        var = np.diag(inv @ (Jw.T @ RJ) @ inv) * s2
        out = np.where(np.isfinite(var) & (np.diag(cov) > 0), var / np.diag(cov), np.inf)
    return np.maximum(out, 1.0)


def compute(problem, z: np.ndarray, mode: str = "auto", threads: int = 2, fixed: tuple | list = (),
            lower: bool = True) -> Intervals:
    """The intervals of the fitted parameters of ``problem`` at its optimum ``z``; ``mode``: "auto"
    (Wald where it holds, else profile), "profile" (always profile) or "wald" (never profile; cut
    at the bounds); ``fixed``: the fixed inputs whose uncertainty widens them (module docstring).
    With ``lower``, a profile or Wald check that finds a point below the optimum raises
    :class:`LowerMinimum` (before the fixed inputs' refits); without, such points count as the
    optimum's chi-square."""
    if mode not in ("auto", "profile", "wald"):
        raise ValueError(f"interval mode {mode!r}: auto, profile or wald")
    Jw = problem.jacobian(z)   # first: the residuals then come from the same run (cached)
    r = problem.residuals(z)
    m, nz, n = r.size, z.size, problem.unknowns.n_params
    dof = max(m - nz, 1)
    s2 = float(r @ r) / dof
    full = covariance(Jw, s2)
    std = np.sqrt(np.abs(np.diag(full)))
    q = float(special.stdtrit(dof, 0.975))   # Student's t quantile (scipy.stats.t.ppf's own)
    sizes = [s.tau.size for s in problem.stances]
    rho1 = allowed_rho(Jw, sizes, lag1(r, sizes), nz)
    tau = (1 + rho1) / (1 - rho1) if rho1 < 1 else math.inf
    n_eff = m / tau
    q_c = float(special.stdtrit(max(n_eff - nz, 1.0), 0.975))
    inflation = ar1_inflation(Jw, sizes, rho1, full, s2) if tau > 1 and n_eff > nz + 1 else np.ones(nz)
    prof = _Profile(problem, z, full, s2, float(r @ r))
    correlated = tau > 1.0 and n_eff > nz + 1
    thresholds = [{"white": q * q, **({"correlated": q_c * q_c * float(inflation[i])} if correlated else {})}
                  for i in range(n)]
    out: dict[str, list[Interval]] = {"white": [], "correlated": []}
    needs = [{k: mode == "profile" or (mode == "auto" and not prof.wald_holds(i, thr))
              for k, thr in thresholds[i].items()} for i in range(n)]
    todo = [i for i in range(n) if any(needs[i].values())]

    def run(i: int) -> dict:
        worker = _Profile(problem.copy(), z, full, s2, prof.chi2)
        worker.checked, worker.found = prof.checked, prof.found
        return worker.ends(i, [thr for k, thr in thresholds[i].items() if needs[i][k]])

    with ThreadPoolExecutor(max_workers=max(1, min(threads, len(todo)))) as pool:
        all_ends = dict(zip(todo, pool.map(run, todo)))
    if lower and prof.found:
        chi2, at, i = min(prof.found, key=lambda f: f[0])
        raise LowerMinimum(at, (chi2 - prof.chi2) / s2, problem.coords[i].name if i < n else "a nuisance")
    effects = fixed_mod.effects(problem, np.asarray(z, dtype=float), Jw, list(fixed), threads, q * std, full, s2, q)
    f_low, f_high = effects.sides()
    profiled = [problem.coords[i].name for i in todo]
    for i in range(n):
        c = problem.coords[i]
        need, ends = needs[i], all_ends.get(i, {})
        for kind, thr in thresholds[i].items():
            if need[kind]:
                out[kind].append(_from_profile(c, ends[thr], kind, float(z[i]), (float(f_low[i]), float(f_high[i]))))
            else:
                half = math.sqrt(thr) * std[i]
                out[kind].append(_wald(c, float(z[i]), (math.hypot(half, f_low[i]), math.hypot(half, f_high[i])), kind))
        if not correlated:
            out["correlated"].append(out["white"][-1] if tau == 1.0 else Interval(
                None, None, "none", f"not determined allowing for the correlated residuals: they count as "
                                    f"{n_eff:.3g} independent samples for {nz} fitted coordinates"))
    return Intervals(out["white"], out["correlated"], full, std, s2, q, rho1, tau, n_eff, profiled, inflation[:n],
                     tuple(fixed), effects, tuple(thresholds))


def with_minima(iv: Intervals, problem, z: np.ndarray, others: list[tuple[np.ndarray, float]]) -> Intervals:
    """``iv`` (the intervals at the lowest optimum ``z``) widened to hold the other minima the fit
    found (``others``: their coordinates and chi-square) that lie below an interval's threshold:
    the chi-square threshold holds them, but a profile from ``z`` stops at the rise between the
    basins. Each such minimum's local interval (its own Wald half-width for the threshold less its
    rise, the fixed inputs' reach at ``z`` added in quadrature) joins the interval's hull, with a note."""
    r = problem.residuals(z)
    chi2 = float(r @ r)
    f_low, f_high = (iv.fixed_effects or fixed_mod.Effects.none(z.size)).sides()
    out = {"white": list(iv.white), "correlated": list(iv.correlated)}
    for zm, chi2_m in others:
        rise = (chi2_m - chi2) / iv.reduced_chi_square
        std = np.sqrt(np.abs(np.diag(covariance(problem.jacobian(zm), iv.reduced_chi_square))))
        for kind, cis in out.items():
            for i, levels in enumerate(iv.thresholds):
                c, ci = problem.coords[i], cis[i]
                thr = levels.get(kind, levels["white"])   # without a correlated threshold they are the white intervals
                if not ci.determined or rise >= thr or not np.isfinite(std[i]):
                    continue
                half = math.sqrt(thr - rise) * std[i]
                zl, zh = c.z_bounds()
                lo = max(zm[i] - math.hypot(half, f_low[i]), zl)
                hi = min(zm[i] + math.hypot(half, f_high[i]), zh)
                low, high = min(ci.low, c.value(lo)), max(ci.high, c.value(hi))
                if (low, high) == (ci.low, ci.high):
                    continue
                note = (f"another minimum of the fit lies {rise:.2g} above the optimum in chi-square, within the "
                        f"95 % threshold: the interval holds both")
                cis[i] = Interval(low, high, ci.method, note if ci.note is None else f"{ci.note}; {note}")
    return replace(iv, white=out["white"], correlated=out["correlated"])


def _wald(coord, z: float, half: tuple[float, float], kind: str) -> Interval:
    """``[z - half[0], z + half[1]]`` mapped to the parameter, cut at the physical bounds (with the reason)."""
    what = "allowing for the correlated residuals, " if kind == "correlated" else ""
    zl, zh = coord.z_bounds()
    if not all(map(math.isfinite, half)) or (z - half[0] <= zl and z + half[1] >= zh):
        return Interval(None, None, "wald", f"not determined: {what}the Wald interval covers the whole physical "
                                            f"range [{coord.lower:.4g}, {coord.upper:.4g}]")
    lo, hi = max(z - half[0], zl), min(z + half[1], zh)
    note = None
    if lo == zl or hi == zh:
        note = f"{what}the Wald interval reaches beyond the physical range and is cut at its bound"
    return Interval(coord.value(lo), coord.value(hi), "wald", note)


def _from_profile(coord, ends: dict[int, tuple[float, bool]], kind: str, z: float = 0.0,
                  fixed: tuple[float, float] = (0.0, 0.0)) -> Interval:
    """An interval from the two profile ends (z, reached the threshold?), each end that was reached
    moved out by the fixed inputs' reach on its side, ``fixed`` (below, above), in quadrature to its
    distance from ``z`` (and cut at the bound)."""
    (z_lo, got_lo), (z_hi, got_hi) = ends[-1], ends[+1]
    zl, zh = coord.z_bounds()
    if got_lo and fixed[0] > 0:
        z_lo = max(z - math.hypot(z - z_lo, fixed[0]), zl)
    if got_hi and fixed[1] > 0:
        z_hi = min(z + math.hypot(z_hi - z, fixed[1]), zh)
    lo_v, hi_v = coord.value(z_lo), coord.value(z_hi)
    unit = f" {coord.unit}" if coord.unit != "-" else ""
    what = "allowing for the correlated residuals, " if kind == "correlated" else ""
    if not got_lo and not got_hi:
        return Interval(None, None, "profile likelihood",
                        f"not determined: {what}the profile chi-square stays below its 95 % threshold over the "
                        f"whole physical range [{coord.lower:.4g}, {coord.upper:.4g}]{unit}")
    note = None
    if not got_lo or not got_hi:
        side, bound = ("lower", coord.lower) if not got_lo else ("upper", coord.upper)
        note = (f"{what}the data set no {side} limit within the physical range: the interval is cut at "
                f"the bound {bound:.4g}{unit}")
    return Interval(lo_v, hi_v, "profile likelihood", note)


class _Profile:
    """Profile chi-square of one coordinate: the others (parameters and nuisances) re-optimised by
    ``trf`` over the plain runner with forward differences (the Jacobian's accuracy does not
    matter for the value of a minimum, and one plain run per coordinate costs less than one
    sensitivity run with all of the manifest's columns)."""

    def __init__(self, problem, z: np.ndarray, cov: np.ndarray, s2: float, chi2: float | None = None) -> None:
        self.problem = problem
        self.z = np.asarray(z, dtype=float)
        self.cov = cov
        self.s2 = s2
        self.lo, self.hi = problem.z_bounds()
        self.chi2 = 2.0 * problem.fast_cost(self.z) if chi2 is None else chi2
        self.checked: dict[tuple[int, int], tuple[float, float]] = {}   # Wald-end checks: (distance, delta)
        self.found: list[tuple[float, np.ndarray, int]] = []   # (chi2, z, coordinate): below the optimum (LOWER_CHI2)

    def _delta(self, chi2: float, z: np.ndarray, i: int) -> float:
        """The rise ``(chi2 - chi2_hat) / s^2`` >= 0, the point kept where it lies below the optimum
        by more than :data:`LOWER_CHI2`."""
        delta = (chi2 - self.chi2) / self.s2
        if delta < -LOWER_CHI2:
            self.found.append((chi2, np.array(z, dtype=float), i))
        return max(delta, 0.0)

    def _direction(self, i: int) -> np.ndarray:
        """dz per unit of z_i along the conditional optimum of the quadratic approximation."""
        c = self.cov[:, i]
        if not np.all(np.isfinite(c)) or not np.isfinite(c[i]) or c[i] <= 0:
            d = np.zeros(self.z.size)
        else:
            d = c / c[i]
        d[i] = 1.0
        return d

    def wald_holds(self, i: int, thr: float) -> bool:
        """The quadratic prediction holds at both Wald ends (chi-square rise within tolerance, the
        ends inside the bounds). The rises found (at the ends, or at the bounds where the ends lie
        beyond) are kept: upper bounds of the profile's, they start its search."""
        var = self.cov[i, i]
        if not np.isfinite(var) or var <= 0:
            return False
        half = math.sqrt(thr * var)
        d = self._direction(i)
        holds = True
        for sign in (-1, 1):
            room = (self.hi[i] - self.z[i]) if sign > 0 else (self.z[i] - self.lo[i])
            dist = min(half, room)
            if dist <= 0:
                holds = False
                continue
            zt = np.clip(self.z + sign * dist * d, self.lo, self.hi)
            delta = self._delta(2.0 * self.problem.fast_cost(zt), zt, i)
            if (i, sign) not in self.checked or self.checked[(i, sign)][0] > dist:
                self.checked[(i, sign)] = (dist, delta)
            holds &= dist == half and (1.0 - LINEAR_TOLERANCE) * thr <= delta <= thr / (1.0 - LINEAR_TOLERANCE)
        return bool(holds)

    def point(self, i: int, zi: float, warm: np.ndarray) -> tuple[float, np.ndarray]:
        """Delta chi-square (in units of s^2) and the optimum with coordinate i fixed at zi."""
        free = np.array([k for k in range(self.z.size) if k != i], dtype=int)
        full = np.array(warm, dtype=float)
        full[i] = zi

        def assemble(x: np.ndarray) -> np.ndarray:
            out = full.copy()
            out[free] = x
            return out

        if free.size:
            eps = 1e-10
            x0 = np.clip(full[free], self.lo[free] + eps, self.hi[free] - eps)
            last: dict = {}

            def fun(x: np.ndarray) -> np.ndarray:
                last["x"], last["r"] = x.copy(), self.problem.fast_residuals(assemble(x))
                return last["r"]

            def jac(x: np.ndarray) -> np.ndarray:
                base = last["r"] if "x" in last and np.array_equal(last["x"], x) else None
                return self.problem.fd_jacobian(assemble(x), free, base)

            res = optimize.least_squares(fun, x0, jac=jac, bounds=(self.lo[free], self.hi[free]), method="trf",
                                         max_nfev=PROFILE_NFEV, ftol=1e-6, xtol=1e-6, gtol=1e-8)
            z_opt = assemble(res.x)
            chi2 = 2.0 * float(res.cost)
        else:
            z_opt = full
            chi2 = 2.0 * self.problem.fast_cost(full)
        return self._delta(chi2, z_opt, i), z_opt

    def ends(self, i: int, thresholds: list[float]) -> dict[float, dict[int, tuple[float, bool]]]:
        """For each threshold and side (-1, +1): the end in z and whether the threshold was reached
        (False: the profile stays below it up to the bound, which is returned)."""
        out: dict[float, dict[int, tuple[float, bool]]] = {thr: {} for thr in thresholds}
        var = self.cov[i, i]
        guess_sd = math.sqrt(var) if np.isfinite(var) and var > 0 else 0.25 * (self.hi[i] - self.lo[i])
        d = self._direction(i)
        for sign in (-1, +1):
            limit = (self.hi[i] - self.z[i]) if sign > 0 else (self.z[i] - self.lo[i])
            points = [(0.0, 0.0, self.z.copy())]   # (distance, delta chi-square, optimum)
            sd = guess_sd
            if (i, sign) in self.checked:   # the quadratic check's rise (an upper bound of the profile's)
                dist, delta = self.checked[(i, sign)]
                sd = dist / math.sqrt(delta) if delta > 0 else 4.0 * dist
            for thr in sorted(thresholds):
                out[thr][sign] = self._root(i, sign, thr, limit, sd, d, points)
        return out

    def _warm(self, points, dist: float, sign: int, d: np.ndarray) -> np.ndarray:
        """A start for the profile point at ``dist``: along the path through the two nearest points
        computed, else along the quadratic approximation's conditional direction."""
        near = sorted(points, key=lambda p: abs(p[0] - dist))[:2]
        if len(near) == 2 and abs(near[0][0] - near[1][0]) > 0:
            (d0, _, z0), (d1, _, z1) = near
            slope = (z0 - z1) / (d0 - d1)
            return np.clip(z0 + (dist - d0) * slope, self.lo, self.hi)
        return np.clip(near[0][2] + (dist - near[0][0]) * sign * d, self.lo, self.hi)

    def _root(self, i, sign, thr, limit, guess_sd, d, points) -> tuple[float, bool]:
        """The distance where the profile reaches ``thr``: extrapolated outwards until bracketed,
        then regula falsi in sqrt(delta) (linear for a quadratic profile), bisecting when it stalls."""
        target = math.sqrt(thr)
        for _ in range(MAX_STEPS):
            a, b = _bracket(points, thr)
            if b is not None:
                dist = _interpolate(a, b, target)
                span = b[0] - a[0]
                if not a[0] + 0.1 * span <= dist <= b[0] - 0.1 * span:   # stalls at an end: bisect
                    dist = 0.5 * (a[0] + b[0])
            elif a[0] >= limit:
                return self.z[i] + sign * limit, False
            elif a[1] > 0:
                dist = min(a[0] * target / math.sqrt(a[1]), 4.0 * a[0]) * 1.05
            else:
                dist = max(target * guess_sd, 2.0 * a[0], 1e-3)
            dist = min(max(dist, 1e-9), limit)
            warm = self._warm(points, dist, sign, d)
            delta, z_opt = self.point(i, self.z[i] + sign * dist, warm)
            points.append((dist, delta, z_opt))
            if abs(math.sqrt(delta) - target) <= ROOT_TOLERANCE * target:
                return self.z[i] + sign * dist, True
            if dist >= limit and delta < thr:
                return self.z[i] + sign * limit, False
        a, b = _bracket(points, thr)
        if b is None:   # not bracketed yet: look at the bound itself
            delta, z_opt = self.point(i, self.z[i] + sign * limit, self._warm(points, limit, sign, d))
            points.append((limit, delta, z_opt))
            if delta < thr:
                return self.z[i] + sign * limit, False
            a, b = _bracket(points, thr)
        return self.z[i] + sign * _interpolate(a, b, target), True


def _bracket(points, thr):
    """The farthest point below ``thr`` inside the nearest point at or above it (None if none)."""
    above = [p for p in points if p[1] >= thr]
    b = min(above, key=lambda p: p[0]) if above else None
    below = [p for p in points if p[1] < thr and (b is None or p[0] < b[0])]
    return max(below, key=lambda p: p[0]), b


def _interpolate(a, b, target: float) -> float:
    """Where sqrt(delta) reaches ``target`` on the line through two profile points."""
    sa, sb = math.sqrt(a[1]), math.sqrt(b[1])
    return a[0] + (target - sa) * (b[0] - a[0]) / (sb - sa) if sb > sa else 0.5 * (a[0] + b[0])
