"""The inputs known only to a standard uncertainty and their part of the fitted parameters'
intervals: those the fit holds fixed (the foot's mass m_p, any parameter declared uncertain, what
the fit assumes) and the body mass, which it fits with its uncertainty as a prior.

    fixed = [FixedInput("m_p", 1.2, 0.2, "kg", "given", lambda d: (stances, dict(values, m_p=1.2 + d)))]
    eff = fixed_inputs.effects(problem, z_hat, Jw, fixed)   # eff.per_sd, eff.low, eff.high: (n_z, k)

A fixed input enters by refits: the fit is repeated with the input moved by +-1 standard
uncertainty (from the estimate) and, unless that and the slope at the estimate say its effect is
negligible against the noise (:data:`NEGLIGIBLE`), by +-1.96 (from the +-1 refits, so that the
chain follows the same optimum); where the points at +-1 or the slope lie off the parabola through
the estimate and the ends (:data:`CURVATURE`), at +-0.5 too. The slope at the estimate is the
linearised least squares, ``dz = -J^+ dr`` (``J`` the weighted Jacobian in ``z``, ``dr`` the
central difference of the weighted residuals over +-1 sd: two runs of the plain runner). The
estimates' lowest and highest values over those points are how far the input's 95 % range
reaches below and above the estimate (``eff.low``, ``eff.high``, in the fitting coordinate); a
refit that did not converge or ended at a bound is in ``eff.notes``. Refits, not the linearised
least squares at the estimate, because an input's effect can be far from linear over its
uncertainty: walking, when the body mass was still held fixed, its being 1 % high or low moved one
walk's ln K_theta by -0.75 and +0.39, and the slope at the estimate was -0.52 on the median of 40
walks, near 0 on one side and -1.3 on the other in some (docs/identification.md, "What is fitted,
what is assumed").
``eff.per_sd`` is the secant over +-1 sd, each parameter's shift per standard uncertainty of the
input, for the report. :mod:`footsim.fitting.intervals` adds ``eff.low`` and ``eff.high`` in
quadrature to each side of an interval, the inputs independent.

A body mass with a stated uncertainty is not held fixed but fitted, with that uncertainty as a
prior (a residual row, :mod:`footsim.fitting.problem`): the data know it better than a scale
does (one walk's chi-square rose by 80-110 with the mass 1 % off). A :class:`FittedInput` reports
it: its part of each interval is already in the joint fit's covariance ``C`` (the estimate's
shift per standard uncertainty of the value given is ``C[:, j] / s^2``, its squared part of the
half-width ``t^2 C[:, j]^2 / s^2``), so it does not widen them again (``Effects.widens``). Unlike
the fixed inputs' parts (:data:`NORMAL_975`), it scales with the reduced chi-square ``s^2`` and the
t quantile as the whole covariance does: the prior is one row of the joint fit.

What the fit assumes of its own is added by :func:`assumed` (``identification.identify`` does): the
other plate's noise (:class:`PlateNoise`: white noise of the standard deviation measured on that
plate, propagated by Monte Carlo draws through the linearised least squares at the estimate,
``dz = -J^+ dr``, as many small independent errors are: its 95 % reach is 1.96 times the shifts'
root mean square on both sides), each stance's weight share completed from the walking template
(+-:data:`COMPLETION_SD`), and an assumed leg angle (the preset's, +-:data:`LEG_ANGLE_SD_DEG` at
touchdown and at toe-off).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from footsim.recordings.conditioning import median_sd

if TYPE_CHECKING:
    from footsim.fitting.problem import FitProblem
    from footsim.fitting.stance_windows import StanceWindow

MASS_SD_FRACTION = 0.01
"""Without a stated uncertainty a given body mass is known to 1 % (a clinical scale, clothing and
shoes: 0.7 kg at 70 kg) ..."""
ESTIMATED_MASS_SD_FRACTION = 0.02
"""... and one estimated from whole strides of the recording to 2 %."""
NORMAL_975 = 1.959963984540054
"""The inputs' uncertainties are stated, not estimated from the residuals: their part of a 95 %
interval uses the normal quantile."""
DOMINANT_SHARE = 0.5
"""A fixed input dominates a parameter's interval above this share of its squared half-width."""
DATA_KNOWS_CHI2 = 4.0
"""Where the data fit worse by more than this (chi-square) with an input one standard uncertainty
lower and higher, they alone know it to better than half its stated uncertainty, and its part of
the intervals is wider than they allow; better by more than this on one side, they point there
(a warning says which)."""
PULL_SDS = 3.0
"""A fitted input (a body mass) the data place further than this many of its standard
uncertainties from the value given is a warning: the value given may be off."""
PLATE_NOISE_DRAWS = 40
"""Monte Carlo draws of the other plate's noise (the half-widths' part from it to about 11 %)."""
PLATE_NOISE_SEED = 0
"""The draws are the same in every run (a fit is reproducible)."""
COMPLETION_SD = 0.1
"""[-] the walking template's weight share, where it completes the other plate, is known to 0.1
(one standard uncertainty, the same offset over the stance's completed spans): a double support 2 %
of the stance longer or shorter moves the share in the unloading by about that much."""
LEG_ANGLE_SD_DEG = 3.0
"""[deg] an assumed leg angle (the preset's) is known to 3 deg at touchdown and at toe-off (the
spread of shank angles between subjects walking at one speed)."""
NEGLIGIBLE = 0.05
"""A fixed input whose reach at +-1.96 standard uncertainties, extrapolated from its refits at +-1 as
the parabola through them and the estimate, and from its slope at the estimate, is below 5 % of the
noise's half-width for every fitted parameter is not refitted further (it widens the intervals by
at most 0.1 %)."""
CURVATURE = 0.1
"""The refits at +-0.5 standard uncertainty are added where a fitted parameter's shifts at +-1, or
1.96 times its slope at the estimate, lie further than 10 % of its reach (or of its noise
half-width, if larger) from the parabola through the estimate and the refits at +-1.96 (the
effect is not always monotone: the lowest and highest estimates over the points bound the
interval)."""
REFIT_NFEV = 100
"""Model evaluations per refit at most (a refit starts next to its optimum: 5-40 are usual); one
that stops there, or ends with a coordinate at a bound that the estimate was not at, is noted
(:attr:`Effects.notes`, a warning of the fit)."""

REFIT_TOL = 1e-6
"""A refit stops as the fit does (``identification.FTOL``, ``XTOL``): where a step changes the cost by
less than 1e-6 of it (far below one unit of chi-square) and the coordinates by less than 1e-6."""

Solve = Callable[[np.ndarray], np.ndarray]
"""``dz = solve(dr)``: the estimates' shift for a change ``dr`` of the weighted residuals, ``-J^+ dr``."""


@dataclass(frozen=True)
class Effects:
    """What the fixed inputs do to the fitted coordinates (module docstring).

    Attributes
    ----------
    per_sd : ndarray, (n_z, k)
        Each coordinate's shift per standard uncertainty of input k (the refits' secant over +-1 sd;
        the other plate's noise: the shifts' root mean square; a fitted input: ``C[:, j] / s^2``).
    low, high : ndarray, (n_z, k)
        How far input k's 95 % range reaches below and above the estimate (>= 0).
    widens : ndarray of bool, (k,), optional
        Whether input k widens the intervals (False: a :class:`FittedInput`, whose part the joint
        fit's covariance holds already; None: all do).
    rise : ndarray, (k, 2), optional
        See the attribute's note.
    """

    per_sd: np.ndarray
    low: np.ndarray
    high: np.ndarray
    notes: tuple[tuple[int, str], ...] = ()
    """(input k, what): the refits that did not converge or ended at a bound (:data:`REFIT_NFEV`)."""
    widens: np.ndarray | None = None
    rise: np.ndarray | None = None
    """(k, 2): how much worse the data fit (chi-square, in units of the optimum's reduced chi-square)
    where input k is one standard uncertainty lower and higher (its refits at -1 and +1; NaN for an
    input not refitted). Well above 1, the data know the input better than its stated uncertainty
    (its part of the intervals is wider than they allow); below -1, they point to that side."""

    @classmethod
    def none(cls, n_z: int) -> Effects:
        """No fixed inputs."""
        return cls(*(np.zeros((n_z, 0)) for _ in range(3)), rise=np.zeros((0, 2)))

    def widening(self) -> np.ndarray:
        """(k,) bool: the inputs that widen the intervals (:attr:`widens`)."""
        return np.ones(self.low.shape[1], bool) if self.widens is None else np.asarray(self.widens, bool)

    def sides(self) -> tuple[np.ndarray, np.ndarray]:
        """(n_z,) each: the reach below and above the estimate of the inputs that widen the
        intervals, together, in quadrature."""
        w = self.widening()
        return np.sqrt(np.sum(self.low[:, w] ** 2, axis=1)), np.sqrt(np.sum(self.high[:, w] ** 2, axis=1))


@dataclass(frozen=True)
class FixedInput:
    """One fixed input with its standard uncertainty.

    Parameters
    ----------
    name : str
        What it is ("m_p", "theta1_start", ...; a body mass known exactly, or with M_max fitted,
        "body_mass", with several recordings naming its file).
    value, sd : float
        Its value and standard uncertainty, in ``unit``.
    unit : str
        Its unit.
    source : str
        Where the uncertainty comes from ("given", or the default and why).
    move : callable or None
        ``move(delta)`` -> (stances, values): what the fit runs with when the input is at
        ``value + delta`` (None for an input known exactly, ``sd`` 0: never moved).
    """

    name: str
    value: float
    sd: float
    unit: str
    source: str
    move: Callable[[float], tuple[list[StanceWindow], dict[str, float]]] | None

    advice = "know it better, or fit it"

    def json(self) -> dict:
        return {"value": self.value, "standard_uncertainty": self.sd, "unit": self.unit, "source": self.source}

    def slope(self, problem: FitProblem, z: np.ndarray, solve: Solve) -> np.ndarray:
        """(n_z,): the estimates' shift per standard uncertainty at the estimate, linearised (module
        docstring)."""
        r = [problem.moved(*self.move(sign * self.sd)).fast_residuals(z) for sign in (1.0, -1.0)]
        return solve(0.5 * (r[0] - r[1]))

    def shift(self, problem: FitProblem, z: np.ndarray, start: np.ndarray,
              step: float) -> tuple[np.ndarray, str | None, float]:
        """(n_z,): the estimate's shift from the optimum ``z`` when the input moves by ``step``
        standard uncertainties (signed), the refit started from ``start``; what went wrong with the
        refit (:func:`refit`), if anything; and the moved problem's cost at the refit (the data's
        fit with the input there)."""
        moved = problem.moved(*self.move(step * self.sd))
        x, note = refit(moved, start, z)
        return x - z, note, moved.fast_cost(x)


def recording_label(name: str, source: str, several: bool) -> str:
    """How the report names an input of one recording (``name``: "body_mass", "force_offset"):
    ``name`` alone, with ``several`` recordings ``name[FILE NAME]``."""
    return f"{name}[{Path(source).name}]" if several else name


@dataclass(frozen=True)
class FittedInput:
    """An input fitted with its stated uncertainty as a prior (module docstring): a body mass.

    Parameters
    ----------
    name : str
        "body_mass" (with several recordings, it names its file).
    value, sd : float
        The value given and its standard uncertainty, in ``unit``.
    unit : str
        Its unit.
    source : str
        Where the uncertainty comes from.
    index : int
        Its entry of ``z`` (in standard uncertainties from ``value``).
    """

    name: str
    value: float
    sd: float
    unit: str
    source: str
    index: int

    advice = "know it better"

    def json(self) -> dict:
        """Its entry of identified.json's ``fixed_inputs.inputs`` (the estimate added by the result)."""
        return {"value": self.value, "standard_uncertainty": self.sd, "unit": self.unit, "source": self.source,
                "fitted": "with the value and standard uncertainty as a prior"}

    def estimate(self, z: np.ndarray, std_z: np.ndarray) -> tuple[float, float, float]:
        """The fitted value, its standard uncertainty (in ``unit``) and its pull from the value given
        (in standard uncertainties) at ``z`` (``std_z``: the coordinates' standard errors)."""
        d = float(z[self.index])
        return self.value + d * self.sd, float(std_z[self.index]) * self.sd, d

    def effect(self, cov: np.ndarray, s2: float, q: float) -> tuple[np.ndarray, np.ndarray]:
        """(n_z,) each: the estimates' shift per standard uncertainty of the value given, ``C[:, j] /
        s^2``, and its 95 % part of each half-width, ``q |C[:, j]| / s`` (module docstring)."""
        c = np.where(np.isfinite(cov[:, self.index]), cov[:, self.index], 0.0)
        return c / s2, q * np.abs(c) / math.sqrt(s2)


@dataclass(frozen=True)
class PlateNoise:
    """The other plate's noise, which enters the model with its weight share ``1 - F_contra / BW``
    (errors in the inputs): white, of the standard deviation measured on each stance's share
    (:func:`share_noise`), drawn :data:`PLATE_NOISE_DRAWS` times; the estimates' root-mean-square shift
    over the draws, ``sqrt(mean_d (J^+ dr_d)^2)``, is its effect (the draws' mean included: where the
    share is clipped at 0 the noise biases it). The completed spans (the template) carry none of it.

    Parameters
    ----------
    stances : tuple of StanceWindow
        The fit's stances (those without another plate are left as they are).
    sd_share : tuple of float
        Each stance's noise in units of its weight share [-] (0: none or no other plate).
    weight_N : float
        The body weight [N] that turns ``sd_share`` into newtons for the report.
    """

    stances: tuple
    sd_share: tuple
    weight_N: float
    name: str = "other_plate_noise"
    unit: str = "N"
    source: str = "measured: the other plate's white noise from the second differences of its force over the stances"
    advice: str = "low-pass filter the other plate ($contra_lowpass) or record it with less noise"

    @property
    def value(self) -> float:
        """[N] the noise's standard deviation (the largest of the stances')."""
        return float(max(self.sd_share)) * self.weight_N

    @property
    def sd(self) -> float:
        return self.value

    def json(self) -> dict:
        return {"value": self.value, "standard_uncertainty": self.sd, "unit": self.unit, "source": self.source,
                "draws": PLATE_NOISE_DRAWS}

    def effect(self, problem: FitProblem, z: np.ndarray, solve: Solve) -> np.ndarray:
        """(n_z,): the root-mean-square shift of each coordinate over the draws (class docstring)."""
        rng = np.random.default_rng(PLATE_NOISE_SEED)
        r0 = problem.fast_residuals(z)
        total = np.zeros(z.size)
        for _ in range(PLATE_NOISE_DRAWS):
            drawn = [noisy_share(s, sd, rng) for s, sd in zip(self.stances, self.sd_share)]
            total += solve(problem.moved(drawn, problem.values).fast_residuals(z) - r0) ** 2
        return np.sqrt(total / PLATE_NOISE_DRAWS)


@dataclass(frozen=True)
class PlateOffset:
    """The error of a recording's zero offset (``footsim.recordings.conditioning.offset``: the median of
    ``samples`` unloaded samples of noise ``sigma_N``, standard error ``1.2533 sigma / sqrt(samples)``),
    subtracted from every fitted sample of that recording's stances. It enters the residuals
    linearly, ``dr = sd w`` on those samples, and the estimates by the linearised least squares at
    the estimate, ``dz = -J^+ dr`` (its 95 % reach 1.96 times that, on both sides).

    Parameters
    ----------
    recording : str
        The recording's path (``StanceWindow.source`` of its stances).
    label : str
        How the report names it.
    value : float
        [N] the offset subtracted.
    sigma_N : float
        [N] the plate's noise.
    samples : int
        The unloaded samples it is the median of.
    """

    recording: str
    label: str
    value: float
    sigma_N: float
    samples: int
    unit: str = "N"
    advice: str = "record more of the swing (the foot off the plate) before and after the stances"

    @property
    def name(self) -> str:
        return self.label

    @property
    def sd(self) -> float:
        """[N] the offset's standard error (:func:`footsim.recordings.conditioning.median_sd`)."""
        return median_sd(self.sigma_N, self.samples)

    @property
    def source(self) -> str:
        return (f"measured: the median of {self.samples} unloaded samples with {self.sigma_N:.3g} N of noise, "
                "standard error 1.2533 sigma / sqrt(samples)")

    def json(self) -> dict:
        return {"value": self.value, "standard_uncertainty": self.sd, "unit": self.unit, "source": self.source}

    def effect(self, problem: FitProblem, z: np.ndarray, solve: Solve) -> np.ndarray:
        """(n_z,): each coordinate's shift when the offset is ``sd`` larger (the fitted force ``sd`` lower)."""
        mask = np.concatenate([np.full(s.tau.size, s.source == self.recording) for s in problem.stances])
        dr = np.zeros(problem.residuals(z).size)
        dr[:mask.size] = np.where(mask, self.sd * problem.weights, 0.0)
        return solve(dr)


def share_noise(s: StanceWindow) -> float:
    """[-] the white noise of a stance's measured weight share: the standard deviation of its second
    differences over the recording's samples outside the completed spans, over sqrt(6), those beyond
    4 robust standard deviations (``1.4826 MAD``) left out (the few steps where a foot lands); 0
    without another plate. Second differences, not first: the other foot's own force changes fast
    enough at 500 Hz to add to first differences (a walk's 1 % of body weight, 5.49 N, came out
    6.34 +- 0.27 N from first differences over 8 synthetic walks, 5.39 +- 0.40 N from second ones)."""
    if s.share is None or s.share_unclipped is None:
        return 0.0
    w = np.asarray(s.share_unclipped, dtype=float)[1:-1]   # the table's ends are interpolated
    if s.share_completed is not None:
        w = w[~np.asarray(s.share_completed, dtype=bool)[1:-1]]
    if w.size < 10:
        return 0.0
    d = np.diff(w, 2)
    d = d - np.median(d)
    robust = 1.4826 * float(np.median(np.abs(d)))
    return float(np.sqrt(np.mean(d[np.abs(d) <= 4.0 * robust] ** 2)) / math.sqrt(6.0)) if robust > 0 else 0.0


def noisy_share(s: StanceWindow, sd: float, rng: np.random.Generator) -> StanceWindow:
    """The stance with white noise of ``sd`` added to its measured share (not where completed)."""
    if s.share is None or sd <= 0:
        return s
    return s.with_measured_share(np.asarray(s.share_unclipped, dtype=float) + rng.normal(0.0, sd, s.share.size))


def assumed(stances: list[StanceWindow], values: dict[str, float], fit_leg: bool,
            given: tuple | list = ()) -> list:
    """What the fit assumes beyond the ``given`` fixed inputs, with its uncertainty (module
    docstring): the other plate's noise, each stance's completed weight share, the preset's leg
    angle where it is neither fitted nor measured (unless ``given`` names theta1_start or theta1_end)."""
    out: list = []
    sd = tuple(share_noise(s) for s in stances)
    if any(x > 0 for x in sd):
        mass = next((s.body_mass_kg for s in stances if s.body_mass_kg), values["M_max"] + values["m_p"])
        out.append(PlateNoise(tuple(stances), sd, mass * values["g"]))
    for k, s in enumerate(stances):
        if s.completion:
            def move(d: float, k=k):
                moved = list(stances)
                moved[k] = replace(stances[k], completion_offset=d)
                return moved, values
            out.append(FixedInput(f"completed_share[{s.label}]", 0.0, COMPLETION_SD, "-",
                                  f"default: the walking template's share where it completes the other plate, "
                                  f"offset known to {COMPLETION_SD:g}", move))
    names = {f.name for f in given}
    if not fit_leg and any(s.leg_time is None for s in stances):
        for name, what in (("theta1_start", "touchdown"), ("theta1_end", "toe-off")):
            if name in names:
                continue
            def move(d: float, name=name):
                return stances, dict(values, **{name: values[name] + d})
            out.append(FixedInput(name, float(values[name]), math.radians(LEG_ANGLE_SD_DEG), "rad",
                                  f"default: the preset's leg angle at {what}, assumed, known to "
                                  f"{LEG_ANGLE_SD_DEG:g} deg", move))
    return out


def refit(problem: FitProblem, z0: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, str | None]:
    """The optimum of ``problem`` (a fixed input moved) from ``z0`` next to it, within its bounds,
    and None or why it may not be one: it stopped at :data:`REFIT_NFEV` model runs, or it ended with
    a coordinate at a bound where the estimate ``z`` was not."""
    from scipy.optimize import least_squares
    lo, hi = problem.z_bounds()
    x0 = np.clip(z0, lo + 1e-10, hi - 1e-10)
    res = least_squares(problem.residuals, x0, jac=problem.jacobian, bounds=(lo, hi), method="trf",
                        x_scale=1.0, max_nfev=REFIT_NFEV, ftol=REFIT_TOL, xtol=REFIT_TOL, gtol=1e-8)
    if res.status == 0:
        return res.x, f"did not converge within {REFIT_NFEV} model runs"
    width = np.maximum(hi - lo, 1e-12)
    before = (np.abs(z - lo) < 1e-6 * width) | (np.abs(hi - z) < 1e-6 * width)
    at = np.flatnonzero((res.active_mask != 0) & ~before)
    if not at.size:
        return res.x, None
    layout = problem.unknowns
    names = dict.fromkeys(problem.coords[i].name if i < layout.n_params else "the body mass"
                          if i >= layout.mass_offset else "a nuisance or leg angle" for i in at)
    return res.x, f"ended with {', '.join(names)} at a bound"


def effects(problem: FitProblem, z: np.ndarray, Jw: np.ndarray, fixed: list, threads: int = 2,
            noise_half: np.ndarray | None = None, cov: np.ndarray | None = None, s2: float = 1.0,
            q: float = NORMAL_975) -> Effects:
    """What each fixed input does to the fitted coordinates at the optimum ``z`` (module docstring):
    the refits of a :class:`FixedInput` (in ``threads``; ``noise_half``, the noise's 95 % half-width
    of each coordinate, decides what is negligible), the linearised Monte Carlo of
    :class:`PlateNoise` (``Jw`` the weighted Jacobian at ``z``), a :class:`FittedInput`'s part of
    the joint covariance ``cov`` (``s2`` the reduced chi-square, ``q`` the t quantile); nothing for
    an input without uncertainty."""
    z = np.asarray(z, dtype=float)
    per_sd, low, high = (np.zeros((z.size, len(fixed))) for _ in range(3))
    widens = np.array([not isinstance(f, FittedInput) for f in fixed], bool)
    if cov is None and not np.all(widens):
        raise ValueError("a FittedInput's part of the intervals needs the joint covariance (cov)")
    if not fixed:
        return Effects(per_sd, low, high, rise=np.zeros((0, 2)))
    refitted = [k for k, f in enumerate(fixed) if f.sd > 0 and isinstance(f, FixedInput)]
    n = problem.unknowns.n_params
    U, S, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = S > (S[0] if S.size else 0.0) * 1e-10

    def solve(dr: np.ndarray) -> np.ndarray:
        return -(Vt[keep].T @ ((U[:, keep].T @ dr) / S[keep]))

    notes: list[tuple[int, str]] = []
    costs: dict[tuple[int, float], float] = {}
    with ThreadPoolExecutor(max_workers=max(1, threads)) as pool:
        def run(tasks: list[tuple[int, np.ndarray, float]]) -> dict[tuple[int, float], np.ndarray]:
            out = {}
            for (k, _, d), (dz, note, cost) in zip(tasks, pool.map(
                    lambda t: fixed[t[0]].shift(problem, z, t[1], t[2]), tasks)):
                out[(k, d)], costs[(k, d)] = dz, cost
                if note:
                    notes.append((k, f"{d:+.2f} standard uncertainties: {note}"))
            return out

        slopes = dict(zip(refitted, pool.map(lambda k: fixed[k].slope(problem, z, solve)[:n], refitted)))
        points = run([(k, z, d) for k in refitted for d in (1.0, -1.0)])
        half = None if noise_half is None else np.asarray(noise_half)[:n]
        ends = [k for k in refitted if half is None or np.any(np.maximum.reduce(
            [_parabola(points, k, 1.0)[:n], _parabola(points, k, -1.0)[:n], NORMAL_975 * np.abs(slopes[k])]
        ) > NEGLIGIBLE * half)]
        points.update(run([(k, z + points[(k, d)], NORMAL_975 * d) for k in ends for d in (1.0, -1.0)]))
        bent = [k for k in ends if _bent(points, slopes[k], k, n, half)]
        points.update(run([(k, z, 0.5 * d) for k in bent for d in (1.0, -1.0)]))
        for k in set(refitted) - set(ends):   # negligible: the parabola's ends
            for d in (1.0, -1.0):
                points[(k, NORMAL_975 * d)] = _parabola(points, k, d, signed=True)
    for k, f in enumerate(fixed):
        if f.sd <= 0:
            continue
        if isinstance(f, FittedInput):
            per_sd[:, k], low[:, k] = f.effect(cov, s2, q)
            high[:, k] = low[:, k]
        elif k in refitted:
            both = np.vstack([dz for (j, _), dz in points.items() if j == k])
            per_sd[:, k] = 0.5 * (points[(k, 1.0)] - points[(k, -1.0)])
            low[:, k] = np.maximum(-both.min(axis=0), 0.0)
            high[:, k] = np.maximum(both.max(axis=0), 0.0)
        else:
            per_sd[:, k] = f.effect(problem, z, solve)
            low[:, k] = high[:, k] = NORMAL_975 * np.abs(per_sd[:, k])
    return Effects(per_sd, low, high, tuple(sorted(notes)), widens, _rises(problem, z, costs, len(fixed)))


def _rises(problem: FitProblem, z: np.ndarray, costs: dict[tuple[int, float], float], k: int) -> np.ndarray:
    """(k, 2): :attr:`Effects.rise` from the refits' costs at -1 and +1 standard uncertainty."""
    rise = np.full((k, 2), np.nan)
    if costs:
        r = problem.fast_residuals(z)
        s2 = float(r @ r) / max(r.size - z.size, 1)
        for (j, d), cost in costs.items():
            if abs(d) == 1.0:
                rise[j, int(d > 0)] = (2.0 * cost - float(r @ r)) / s2
    return rise


def _parabola(points: dict, k: int, side: float, signed: bool = False) -> np.ndarray:
    """Input ``k``'s shift at 1.96 standard uncertainties to ``side`` on the parabola through its
    refits at +-1 and the estimate (its absolute value unless ``signed``)."""
    up, down = points[(k, 1.0)], points[(k, -1.0)]
    at = side * NORMAL_975 * 0.5 * (up - down) + NORMAL_975 ** 2 * 0.5 * (up + down)
    return at if signed else np.abs(at)


def _bent(points: dict, slope: np.ndarray, k: int, n: int, half: np.ndarray | None) -> bool:
    """Whether input ``k``'s shifts at +-1, or 1.96 times its ``slope`` at the estimate, lie off the
    parabola through the estimate and its refits at +-1.96 by more than :data:`CURVATURE` of the
    reach or of the noise's half-width ``half`` (the larger: what would change the interval), for
    one of the ``n`` fitted parameters."""
    hi, lo = points[(k, NORMAL_975)][:n], points[(k, -NORMAL_975)][:n]
    b, c = 0.5 * (hi - lo) / NORMAL_975, 0.5 * (hi + lo) / NORMAL_975 ** 2
    off = [np.abs(points[(k, d)][:n] - (d * b + c)) for d in (1.0, -1.0)] + [NORMAL_975 * np.abs(slope - b)]
    scale = np.maximum(np.abs(hi), np.abs(lo))
    return bool(np.any(np.maximum.reduce(off) > CURVATURE * (scale if half is None else np.maximum(scale, half))))


def shares(noise_half: np.ndarray, effects: Effects) -> tuple[np.ndarray, np.ndarray]:
    """Per fitted coordinate: the half-width ``sqrt(noise_half^2 + sum_k (low_ik^2 + high_ik^2) / 2)``
    over the inputs that widen it (each input's two sides averaged; a fitted input's part is in
    ``noise_half``, the joint fit's, and is taken out of the noise's share) and (n, 1 + k) the
    shares of its square (the residual noise's first, then each input's), which sum to 1."""
    inputs = 0.5 * (effects.low ** 2 + effects.high ** 2)
    w = effects.widening()
    noise = np.maximum(noise_half ** 2 - np.sum(inputs[:, ~w], axis=1), 0.0)
    parts = np.column_stack([noise, inputs])
    total = noise_half ** 2 + np.sum(inputs[:, w], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt(total), np.where(np.isfinite(total[:, None]) & (total[:, None] > 0), parts / total[:, None],
                                        np.nan)
