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
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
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

    def json(self) -> dict:
        return {"value": self.value, "standard_uncertainty": self.sd, "unit": self.unit, "source": self.source}


def effects(problem: FitProblem, z: np.ndarray, Jw: np.ndarray, fixed: list[FixedInput]) -> np.ndarray:
    """(n_z, k): the shift of each fitted coordinate when fixed input k moves by one standard
    uncertainty, ``-J^+ (r(+sd) - r(-sd)) / 2`` (module docstring); zero for an input without uncertainty."""
    out = np.zeros((z.size, len(fixed)))
    if not fixed:
        return out
    U, S, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = S > (S[0] if S.size else 0.0) * 1e-10
    for k, f in enumerate(fixed):
        if f.sd <= 0:
            continue
        r = [problem.moved(*f.move(sign * f.sd)).fast_residuals(z) for sign in (1.0, -1.0)]
        dr = 0.5 * (r[0] - r[1])
        out[:, k] = -(Vt[keep].T @ ((U[:, keep].T @ dr) / S[keep]))
    return out


def shares(noise_half: np.ndarray, effect: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per fitted coordinate: the total half-width ``sqrt(noise_half^2 + sum_k (1.96 D_ik)^2)`` and
    (n, 1 + k) the shares of its square (the residual noise's first, then each input's), which sum to 1."""
    parts = np.column_stack([noise_half ** 2, (NORMAL_975 * effect) ** 2])
    total = np.sum(parts, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt(total), np.where(np.isfinite(total[:, None]) & (total[:, None] > 0), parts / total[:, None],
                                        np.nan)
