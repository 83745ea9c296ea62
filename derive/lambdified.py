"""The SymPy model of :mod:`derive.dynamics` lambdified with NumPy: the one reference that the tests
and the benchmarks (``make bench``) evaluate the compiled model against.

    from derive.lambdified import lambdified
    sym = lambdified("tangent")                 # built once per contact mode
    sym.rhs(X, U, theta2, P)                    # (N, 4); X (N, 4), U (N, 2) = (w, theta1), P (N, n_p) or (n_p,)
    theta2 = sym.theta2(x, u, p, guess)         # Eq. 6 at one state, by scalar Newton
    force = sym.contact_force(X, U, P)          # theta2 solved at every row, then F_C [N]

Not part of the generation (nothing in generated/ depends on it) and never imported by footsim/.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Callable

import numpy as np
import sympy as sp

from derive import dynamics, parameters

NEWTON_TOL, NEWTON_MAX = 1e-12, 50
"""Scalar Newton on Eq. 6: stop when the step is below NEWTON_TOL [rad], at most NEWTON_MAX steps."""
BRACKET = (-0.5, 0.5)
"""theta2 [rad] searched by brentq where Newton does not converge."""
ARGS = [*dynamics.STATE, *dynamics.INPUTS, dynamics.THETA2, *parameters.vector()]
"""The arguments of every lambdified function, flat: q1, q3, u1, u3, w, theta1, theta2, then the
parameter vector in the order of :func:`derive.parameters.vector`."""


@dataclass(frozen=True)
class Lambdified:
    """The SymPy model of one contact mode, lambdified with NumPy.

    The raw functions take the flat :data:`ARGS` (scalars or arrays that broadcast):
    ``newton(*ARGS) -> [residual, d residual / d theta2]`` of Eq. 6 [N m, N m/rad],
    ``rhs_at(*ARGS) -> [dq1, dq3, du1, du3]``, ``outputs_at(*ARGS)`` (:attr:`output_names`), and
    ``sided(*ARGS, *HEEL_SIDE)``: the residual and its derivative on the arc chosen by the heel-side
    flags (``derive.dynamics.build(sides=True)``; None in sphere mode). The methods take sample
    arrays: rows are samples, X (N, 4), U (N, 2), theta2 (N,) or a scalar, P (N, n_p) or (n_p,).
    """

    mode: str
    output_names: tuple[str, ...]
    newton: Callable
    rhs_at: Callable
    outputs_at: Callable
    sided: Callable | None

    @staticmethod
    def _args(X, U, t2, P) -> list:
        X, U, P = np.atleast_2d(X), np.atleast_2d(U), np.atleast_2d(P)
        return [*X.T, *U.T, np.asarray(t2, dtype=float) + 0.0 * X[:, 0], *P.T]

    def _pair(self, X, U, t2, P, sides) -> list:
        if sides is None:
            return self.newton(*self._args(X, U, t2, P))
        return self.sided(*self._args(X, U, t2, P), *np.atleast_2d(sides).T)

    def residual(self, X, U, t2, P, sides=None) -> np.ndarray:
        """Eq. 6's residual [N m] at each row; ``sides`` (N, 2), 1 on the heel side of a junction:
        on the arc the flags choose."""
        return np.asarray(self._pair(X, U, t2, P, sides)[0], dtype=float)

    def residual_dtheta2(self, X, U, t2, P, sides=None) -> np.ndarray:
        """The residual's derivative in theta2 [N m/rad] at each row (``sides`` as in :meth:`residual`)."""
        return np.asarray(self._pair(X, U, t2, P, sides)[1], dtype=float)

    def rhs(self, X, U, t2, P) -> np.ndarray:
        """The state derivative (N, 4) at the rows."""
        args = self._args(X, U, t2, P)
        return np.stack(np.broadcast_arrays(*self.rhs_at(*args)), axis=1).astype(float)

    def outputs(self, X, U, t2, P) -> np.ndarray:
        """The output channels (N, len(output_names)) at the rows."""
        args = self._args(X, U, t2, P)
        return np.stack(np.broadcast_arrays(*self.outputs_at(*args)), axis=1).astype(float)

    def theta2(self, x, u, p, guess: float = 0.0) -> float:
        """Eq. 6 at one state ``x`` (4,), inputs ``u`` = (w, theta1) and parameters ``p``: scalar
        Newton from ``guess``, brentq over :data:`BRACKET` where Newton does not converge."""
        t = guess
        for _ in range(NEWTON_MAX):
            r, dr = self.newton(*x, *u, t, *p)
            if dr == 0 or not np.isfinite(dr):
                break
            step = r / dr
            t -= step
            if abs(step) < NEWTON_TOL:
                return float(t)
        from scipy.optimize import brentq
        return float(brentq(lambda th: self.newton(*x, *u, th, *p)[0], *BRACKET, xtol=NEWTON_TOL))

    def theta2_many(self, X, U, p) -> np.ndarray:
        """Eq. 6 at every row of X (N, 4), U (N, 2) by vectorized Newton from a cold start,
        theta2 = -residual(0) / K_theta."""
        X, U = np.atleast_2d(X), np.atleast_2d(U)
        t = -self.residual(X, U, 0.0, p) / np.asarray(p)[parameters.NAMES.index("K_theta")]
        for _ in range(NEWTON_MAX):
            r, dr = self._pair(X, U, t, p, None)
            step = np.asarray(r, dtype=float) / np.asarray(dr, dtype=float)
            t = t - step
            if np.max(np.abs(step)) < NEWTON_TOL:
                break
        return t

    def contact_force(self, X, U, p) -> np.ndarray:
        """The contact force F_C [N] at every row, theta2 solved for each."""
        t2 = self.theta2_many(X, U, p)
        return self.outputs(X, U, t2, p)[:, self.output_names.index("contact_force_N")]


@cache
def lambdified(mode: str = "tangent") -> Lambdified:
    """The model of contact ``mode`` (see ``derive.dynamics.build``) lambdified, built once per mode."""
    model = dynamics.build(mode)
    lam = lambda e, extra=(): sp.lambdify(ARGS + list(extra), e, modules="numpy")  # noqa: E731
    sided = dynamics.build(mode, sides=True) if mode != "spheres" else None
    return Lambdified(mode, tuple(model.outputs), lam([model.residual, model.residual_dtheta2]),
                      lam(list(model.rhs)), lam(list(model.outputs.values())),
                      sided and lam([sided.residual, sided.residual_dtheta2], dynamics.HEEL_SIDE))
