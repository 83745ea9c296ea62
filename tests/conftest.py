"""Shared fixtures: the compiled library, the preset, and the SymPy model lambdified with NumPy."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Callable

import numpy as np
import pytest
import sympy as sp

from derive import dynamics, parameters
from footsim.model import params, simulation
from footsim.model.library import load


@pytest.fixture(scope="session")
def lib():
    return load()


@pytest.fixture(scope="session")
def preset() -> dict[str, float]:
    return params.load()


@dataclass(frozen=True)
class Walk:
    values: dict[str, float]
    stages: np.ndarray      # (n, 6)
    p: np.ndarray           # parameter vector of the preset, H_ref at heel strike
    x0: np.ndarray
    dt: float


def walk_case(lib, values: dict[str, float]) -> Walk:
    v, inp = simulation.case_setup("walk", values)
    n = simulation.steps(v)
    p = simulation.parameter_vector(v, float(inp.theta1[0]), lib)
    return Walk(v, inp.stages(v["dt"], n), p, np.array([0.0, 0.0, v["v0"], v["v0"]]), v["dt"])


@pytest.fixture(scope="session")
def walk(lib, preset) -> Walk:
    return walk_case(lib, preset)


@dataclass(frozen=True)
class Symbolic:
    """The SymPy model of one contact mode, lambdified with NumPy over sample arrays:
    residual(X, U, t2, P), residual_dtheta2(...), rhs(...) -> (N, 4), outputs(...) -> (N, 14);
    the arc from the foot angle. ``sides`` given (N, 2), 1 on the heel side of a junction: the
    residual and its derivative on that arc (derive.dynamics.build(sides=True))."""

    mode: str
    _residual: Callable
    _dres: Callable
    _rhs: Callable
    _outputs: Callable
    _sided: Callable | None
    _dsided: Callable | None

    @staticmethod
    def _args(X, U, t2, P):
        X, U, P = np.atleast_2d(X), np.atleast_2d(U), np.atleast_2d(P)
        return [*X.T, *U.T, np.asarray(t2, dtype=float) + 0.0 * X[:, 0], *P.T]

    def residual(self, X, U, t2, P, sides=None):
        if sides is None:
            return np.asarray(self._residual(*self._args(X, U, t2, P)), dtype=float)
        return np.asarray(self._sided(*self._args(X, U, t2, P), *np.atleast_2d(sides).T), dtype=float)

    def residual_dtheta2(self, X, U, t2, P, sides=None):
        if sides is None:
            return np.asarray(self._dres(*self._args(X, U, t2, P)), dtype=float)
        return np.asarray(self._dsided(*self._args(X, U, t2, P), *np.atleast_2d(sides).T), dtype=float)

    def rhs(self, X, U, t2, P):
        args = self._args(X, U, t2, P)
        return np.stack(np.broadcast_arrays(*self._rhs(*args)), axis=1).astype(float)

    def outputs(self, X, U, t2, P):
        args = self._args(X, U, t2, P)
        return np.stack(np.broadcast_arrays(*self._outputs(*args)), axis=1).astype(float)


@cache
def symbolic_model(mode: str) -> Symbolic:
    model = dynamics.build(mode)
    args = [*dynamics.STATE, *dynamics.INPUTS, dynamics.THETA2, *parameters.vector()]
    lam = lambda e, extra=(): sp.lambdify(args + list(extra), e, modules="numpy")  # noqa: E731
    sided = dynamics.build(mode, sides=True) if mode != "spheres" else None
    return Symbolic(mode, lam(model.residual), lam(model.residual_dtheta2), lam(list(model.rhs)),
                    lam(list(model.outputs.values())),
                    sided and lam(sided.residual, dynamics.HEEL_SIDE),
                    sided and lam(sided.residual_dtheta2, dynamics.HEEL_SIDE))


@pytest.fixture(scope="session")
def symbolic() -> Callable[[str], Symbolic]:
    return symbolic_model
