"""Shared fixtures: the compiled library, the preset, the walking stance, the SymPy model
lambdified with NumPy (derive/lambdified.py, the reference that runners/benchmark.py runs too), and
a command run in this process as its runner script runs it (:func:`command`)."""
from __future__ import annotations

import io
import os
import subprocess
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Callable

import numpy as np
import pytest
import sympy as sp

from derive import dynamics
from derive.lambdified import ARGS, Lambdified, lambdified
from footsim.cli import main as footsim_main
from footsim.model import params, simulation
from footsim.model.library import load


ONE_WORKER = {"test_consistency", "test_design", "test_fmu", "test_geometry", "test_physics", "test_population",
              "test_reference_walk", "test_simulate", "test_smoothing", "test_stance_file", "test_studio",
              "test_studio_jobs", "test_studio_page", "test_survey", "test_survey_cluster", "test_intervals",
              "test_identify_cli"}
"""Test files whose module-scoped fixtures (or cached fits) are costly: each runs on one pytest-xdist
worker (``--dist loadgroup``), so that they are built once, and they are handed out first; every other
test then goes to whichever worker is free, so that the workers finish together."""


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        name = item.module.__name__.rpartition(".")[2]
        if name in ONE_WORKER:
            item.add_marker(pytest.mark.xdist_group(name))
    items.sort(key=lambda item: item.module.__name__.rpartition(".")[2] not in ONE_WORKER)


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


class Symbolic:
    """A contact mode's :class:`derive.lambdified.Lambdified`, whose ``residual`` evaluates Eq. 6's
    residual lambdified on its own (the same SymPy expression, printed alike: the same values):
    Lambdified.residual evaluates the pair with the derivative, 2-5x the work, and the bisections of
    the tests call the residual alone thousands of times. Everything else is the Lambdified's."""

    def __init__(self, mode: str):
        self.lambdified = lambdified(mode)
        lam = lambda e, extra=(): sp.lambdify(ARGS + list(extra), e, modules="numpy")  # noqa: E731
        self._residual = lam(dynamics.build(mode).residual)
        self._sided = None if mode == "spheres" else \
            lam(dynamics.build(mode, sides=True).residual, dynamics.HEEL_SIDE)

    def __getattr__(self, name: str):
        return getattr(self.lambdified, name)

    def residual(self, X, U, t2, P, sides=None) -> np.ndarray:
        """Eq. 6's residual [N m] at each row, as Lambdified.residual (``sides``: on the arc the flags choose)."""
        args = Lambdified._args(X, U, t2, P)
        if sides is None:
            return np.asarray(self._residual(*args), dtype=float)
        return np.asarray(self._sided(*args, *np.atleast_2d(sides).T), dtype=float)


@pytest.fixture(scope="session")
def symbolic() -> Callable[[str], Symbolic]:
    """The SymPy model of a contact mode lambdified with NumPy (derive/lambdified.py, built once per
    mode), its residual on its own (:class:`Symbolic`)."""
    return cache(Symbolic)


def run_command(*argv: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """``footsim ARGV`` in this process, as runners/NAME.py calls it (footsim.cli.main, which ends in
    sys.exit), run in the folder ``cwd``: its exit status, stdout and stderr (an uncaught exception
    fails the test). It spares a test an interpreter's start-up and imports; a test of what a real
    process does (its exit status and stderr, a signal) runs the script instead."""
    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        os.chdir(cwd or here)
        with redirect_stdout(out), redirect_stderr(err), pytest.raises(SystemExit) as done:
            footsim_main([str(a) for a in argv])
    finally:
        os.chdir(here)
    code = done.value.code
    return subprocess.CompletedProcess(argv, code if isinstance(code, int) else 1 if code else 0,
                                       out.getvalue(), err.getvalue())


@pytest.fixture(scope="session")
def command() -> Callable[..., subprocess.CompletedProcess]:
    """:func:`run_command`: ``command("identify", FILE, "--out", DIR, cwd=...)``."""
    return run_command
