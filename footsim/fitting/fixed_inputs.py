"""The inputs the fit holds fixed but knows only to a standard uncertainty (the body mass, the
foot's mass m_p, any parameter declared uncertain), and their part of the fitted parameters' intervals.

    fixed = [FixedInput("m_p", 1.2, 0.2, "kg", "given", lambda d: (stances, dict(values, m_p=1.2 + d)))]
    D = fixed_inputs.effects(problem, z_hat, Jw, fixed)   # (n_z, k): the estimates' shift per input sd

Each input moves the fitted force; at the optimum the estimates follow by the linearised least
squares, ``dz = -J^+ dr`` (``J`` the weighted Jacobian in ``z``, ``dr`` the change of the weighted
residuals when the input moves by one standard uncertainty, a central difference over +-1 sd of
the plain runner: the inputs' own nonlinearity over their uncertainty is in it). The fitted
coordinates' covariance gains ``D D^T`` (``J^+ J_fixed Sigma_fixed J_fixed^T J^+T``, the inputs
independent). :mod:`footsim.fitting.intervals` adds ``1.96 |D_ik|`` in quadrature to each
interval's half-widths (docs/identification.md, "What is fitted, what is assumed").

What the fit assumes of its own is added by :func:`assumed` (``identification.identify`` does): the
other plate's noise (:class:`PlateNoise`: white noise of the standard deviation measured on that
plate, propagated by Monte Carlo draws through the same linearised least squares), each stance's
weight share completed from the walking template (+-:data:`COMPLETION_SD`), and an assumed leg angle
(the preset's, +-:data:`LEG_ANGLE_SD_DEG` at touchdown and at toe-off).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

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

Solve = Callable[[np.ndarray], np.ndarray]
"""``dz = solve(dr)``: the estimates' shift for a change ``dr`` of the weighted residuals, ``-J^+ dr``."""


@dataclass(frozen=True)
class FixedInput:
    """One fixed input with its standard uncertainty.

    Parameters
    ----------
    name : str
        What it is ("body mass", "m_p", ...; with several recordings the body mass names its file).
    value, sd : float
        Its value and standard uncertainty, in ``unit``.
    unit : str
        Its unit.
    source : str
        Where the uncertainty comes from ("given", or the default and why).
    move : callable
        ``move(delta)`` -> (stances, values): what the fit runs with when the input is at
        ``value + delta``.
    """

    name: str
    value: float
    sd: float
    unit: str
    source: str
    move: Callable[[float], tuple[list[StanceWindow], dict[str, float]]]

    advice = "know it better, or fit it"

    def json(self) -> dict:
        return {"value": self.value, "standard_uncertainty": self.sd, "unit": self.unit, "source": self.source}

    def effect(self, problem: FitProblem, z: np.ndarray, solve: Solve) -> np.ndarray:
        """(n_z,): the estimates' shift when the input moves by one standard uncertainty, from the
        central difference of the weighted residuals over +-sd."""
        r = [problem.moved(*self.move(sign * self.sd)).fast_residuals(z) for sign in (1.0, -1.0)]
        return solve(0.5 * (r[0] - r[1]))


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
    source: str = "measured: the other plate's white noise from the differences of its force over the stances"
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


def share_noise(s: StanceWindow) -> float:
    """[-] the white noise of a stance's measured weight share: the standard deviation of its
    differences over the recording's samples outside the completed spans, over sqrt(2), those beyond
    4 robust standard deviations (``1.4826 MAD``) left out (the few steps where a foot lands); 0
    without another plate."""
    if s.share is None or s.share_unclipped is None:
        return 0.0
    w = np.asarray(s.share_unclipped, dtype=float)[1:-1]   # the table's ends are interpolated
    if s.share_completed is not None:
        w = w[~np.asarray(s.share_completed, dtype=bool)[1:-1]]
    if w.size < 10:
        return 0.0
    d = np.diff(w)
    d = d - np.median(d)
    robust = 1.4826 * float(np.median(np.abs(d)))
    return float(np.sqrt(np.mean(d[np.abs(d) <= 4.0 * robust] ** 2)) / math.sqrt(2.0)) if robust > 0 else 0.0


def noisy_share(s: StanceWindow, sd: float, rng: np.random.Generator) -> StanceWindow:
    """The stance with white noise of ``sd`` added to its measured share (not where completed)."""
    if s.share is None or sd <= 0:
        return s
    unclipped = np.asarray(s.share_unclipped, dtype=float) + rng.normal(0.0, sd, s.share.size)
    completed = np.zeros(s.share.size, bool) if s.share_completed is None else s.share_completed
    return replace(s, share=np.where(completed, s.share, np.maximum(unclipped, 0.0)), share_unclipped=unclipped)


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


def effects(problem: FitProblem, z: np.ndarray, Jw: np.ndarray, fixed: list) -> np.ndarray:
    """(n_z, k): the shift of each fitted coordinate when fixed input k moves by one standard
    uncertainty, ``-J^+ (r(+sd) - r(-sd)) / 2`` (module docstring; the other plate's noise: the
    root-mean-square shift, :class:`PlateNoise`); zero for an input without uncertainty."""
    out = np.zeros((z.size, len(fixed)))
    if not fixed:
        return out
    U, S, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = S > (S[0] if S.size else 0.0) * 1e-10

    def solve(dr: np.ndarray) -> np.ndarray:
        return -(Vt[keep].T @ ((U[:, keep].T @ dr) / S[keep]))

    for k, f in enumerate(fixed):
        if f.sd > 0:
            out[:, k] = f.effect(problem, z, solve)
    return out


def shares(noise_half: np.ndarray, effect: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per fitted coordinate: the total half-width ``sqrt(noise_half^2 + sum_k (1.96 D_ik)^2)`` and
    (n, 1 + k) the shares of its square (the residual noise's first, then each input's), which sum to 1."""
    parts = np.column_stack([noise_half ** 2, (NORMAL_975 * effect) ** 2])
    total = np.sum(parts, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt(total), np.where(np.isfinite(total[:, None]) & (total[:, None] > 0), parts / total[:, None],
                                        np.nan)
