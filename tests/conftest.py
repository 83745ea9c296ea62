"""Shared fixtures: the compiled library, the preset, the walking stance, and the SymPy model
lambdified with NumPy (derive/lambdified.py, the reference that runners/benchmark.py runs too)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pytest

from derive.lambdified import Lambdified, lambdified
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


@pytest.fixture(scope="session")
def symbolic() -> Callable[[str], Lambdified]:
    """The SymPy model of a contact mode lambdified with NumPy (derive/lambdified.py, built once per mode)."""
    return lambdified
