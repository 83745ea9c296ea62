"""Prescribed inputs of the model: the weight share w(t) behind M(t) and the leg angle theta1(t)."""
from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

import numpy as np

from footsim.errors import InputError

TEMPLATE = Path(__file__).parent.parent / "data" / "walk_template.csv"
MAX_STEP_ROTATION_RAD = 0.5
"""Largest change of the leg angle from an RK4 step's first stage to its others: the generated step
rotates the foot angle's sine and cosine by truncated Taylor series (derive/codegen.py STAGE_TERMS),
exact to rounding up to this change (plus the extrapolated ankle angle)."""


@dataclass(frozen=True)
class Inputs:
    """The prescribed inputs of a stance: tables of w [-] (the share of the body weight on the
    prosthesis) and theta1 [rad] (the leg angle) against time [s], linear between their points.

    Parameters
    ----------
    time : numpy.ndarray
        Increasing times [s]; the stance lasts their span (:func:`footsim.simulate` shifts it to start at 0).
    weight_share : numpy.ndarray
        w at those times, 0 to 1: the effective mass is ``M(t) = max(M_max w(t), M_min)``.
    theta1 : numpy.ndarray
        The leg angle at those times [rad].

    Examples
    --------
    >>> t = np.linspace(0.0, 0.6, 61)
    >>> own = Inputs(t, np.interp(t, [0, 0.1, 0.5, 0.6], [0, 1, 1, 0]), np.radians(20 - 70 * t))
    >>> footsim.simulate(own)                         # doctest: +SKIP
    """

    time: np.ndarray
    weight_share: np.ndarray
    theta1: np.ndarray

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear interpolation of both tables at the times ``t`` [s]."""
        return np.interp(t, self.time, self.weight_share), np.interp(t, self.time, self.theta1)

    def stages(self, dt: float, n: int) -> np.ndarray:
        """(n, 6) rows (w, theta1) at t, t + dt/2, t + dt for the RK4 steps t = k dt."""
        t = np.arange(n) * dt
        cols = [np.stack(self.at(t + h), axis=1) for h in (0.0, dt / 2, dt)]
        return np.ascontiguousarray(np.hstack(cols))


def check_stages(stages: np.ndarray, dt: float, where: str) -> None:
    """Refuse stage inputs whose leg angle turns by more than :data:`MAX_STEP_ROTATION_RAD` within
    one RK4 step (``where`` names the stance in the message)."""
    change = np.maximum(np.abs(stages[:, 3] - stages[:, 1]), np.abs(stages[:, 5] - stages[:, 1]))
    k = int(np.argmax(change))
    if change[k] > MAX_STEP_ROTATION_RAD:
        raise InputError(f"{where}: the leg angle turns by {change[k]:.3g} rad within the RK4 step at t = "
                         f"{k * dt:.6g} s (dt = {dt:g} s), more than the {MAX_STEP_ROTATION_RAD:g} rad the generated "
                         "step's rotations are exact for: smooth theta1 or reduce dt")


def with_leg_angle(inp: Inputs, t: np.ndarray, theta1: np.ndarray) -> Inputs:
    """``inp`` with its leg angle from the table ``t`` [s, on ``inp``'s clock], ``theta1`` [rad] (a
    measured one), on the union of both time grids within ``inp``'s span, linear between the table's
    points and held at its ends beyond it; the weight share as before."""
    t, theta1 = np.asarray(t, dtype=float), np.asarray(theta1, dtype=float)
    inside = (t > inp.time[0]) & (t < inp.time[-1])
    time = np.union1d(inp.time, t[inside])
    return Inputs(time, np.interp(time, inp.time, inp.weight_share), np.interp(time, t, theta1))


@cache
def walk_weight_share() -> tuple[np.ndarray, np.ndarray]:
    """The walking template: stance fraction [-] and weight share [-] (from the treadmill recording,
    see NOTICE and scripts/make_walk_template.py)."""
    with TEMPLATE.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    s = np.array([float(r["stance_fraction"]) for r in rows])
    w = np.array([float(r["weight_share"]) for r in rows])
    return s, w


def linear_theta1(t: np.ndarray, T: float, start: float, end: float) -> np.ndarray:
    """theta1 [rad] at the times ``t`` [s], falling at a constant rate from ``start`` at heel strike
    to ``end`` at toe-off ``T`` (the shank as an inverted pendulum)."""
    return start + (end - start) * t / T


def linear_leg_angle(T: float, start: float, end: float, n: int = 101) -> tuple[np.ndarray, np.ndarray]:
    """:func:`linear_theta1` on ``n`` points from heel strike to toe-off."""
    t = np.linspace(0.0, T, n)
    return t, linear_theta1(t, T, start, end)


def _frozen(inp: Inputs) -> Inputs:
    for a in (inp.time, inp.weight_share, inp.theta1):
        a.flags.writeable = False
    return inp


@lru_cache(maxsize=4096)
def walk(T: float, theta1_start: float, theta1_end: float) -> Inputs:
    """Walking: weight share from the template scaled to the stance duration, linear leg angle
    (cached: the arrays are read-only)."""
    s, w = walk_weight_share()
    t, th = linear_leg_angle(T, theta1_start, theta1_end, len(s))
    return _frozen(Inputs(s * T, w.copy(), np.interp(s * T, t, th)))


@lru_cache(maxsize=4096)
def constant_share(T: float, share: float, theta1_start: float, theta1_end: float) -> Inputs:
    """Constant weight share (running: one foot carries the body all the time), linear leg angle
    (cached: the arrays are read-only)."""
    t, th = linear_leg_angle(T, theta1_start, theta1_end)
    return _frozen(Inputs(t, np.full_like(t, share), th))
