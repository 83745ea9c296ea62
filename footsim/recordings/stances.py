"""Stance phases, body mass and weight share from measured vertical ground reaction forces."""

from __future__ import annotations

import numpy as np

from footsim.errors import InputError

THRESHOLD_FRACTION = 0.05  # of the robust peak force
PEAK_PERCENTILE = 99.0
MIN_THRESHOLD_N = 20.0
MIN_STANCE_S = 0.2


def contact_threshold(force: np.ndarray) -> float:
    """Default contact threshold [N]: 5 % of the robust peak (99th percentile), at least 20 N."""
    return max(THRESHOLD_FRACTION * float(np.percentile(force, PEAK_PERCENTILE)), MIN_THRESHOLD_N)


def detect_stances(
    time: np.ndarray,
    force: np.ndarray,
    threshold_N: float | None = None,
    min_duration_s: float = MIN_STANCE_S,
    source: str = "",
) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) of complete stance phases, where force > threshold [N].

    Stances cut off by either end of the recording and stances shorter than
    ``min_duration_s`` are dropped; ``source`` names the recording in the error message.
    """
    runs = stance_runs(time, force, threshold_N, min_duration_s)
    stances = [(i0, i1) for i0, i1, cut_start, cut_end in runs if not (cut_start or cut_end)]
    if not stances:
        threshold = contact_threshold(np.asarray(force, dtype=float)) if threshold_N is None else float(threshold_N)
        raise InputError(
            f"{source or 'force signal'}: no complete stance (force above {threshold:.0f} N "
            f"for at least {min_duration_s:g} s, not cut off by the start or end)"
        )
    return stances


def stance_runs(
    time: np.ndarray,
    force: np.ndarray,
    threshold_N: float | None = None,
    min_duration_s: float = MIN_STANCE_S,
) -> list[tuple[int, int, bool, bool]]:
    """Index ranges [i0, i1) where force > threshold [N], with flags: cut off by the start, by the
    end of the recording. Complete ranges shorter than ``min_duration_s`` are dropped, cut ones
    are kept whatever their length (their duration is not known)."""
    time, force = _signal(time, force)
    threshold = contact_threshold(force) if threshold_N is None else float(threshold_N)
    n = len(force)
    out = []
    for i0, i1 in _runs(force, threshold):
        cut_start, cut_end = i0 == 0, i1 == n
        if cut_start or cut_end or time[i1] - time[i0] >= min_duration_s:
            out.append((i0, i1, cut_start, cut_end))
    return out


def estimate_body_mass(
    time: np.ndarray,
    force: np.ndarray,
    contra: np.ndarray | None = None,
    g: float = 9.81,
    source: str = "",
) -> tuple[float, str]:
    """Body mass [kg] from whole strides (heel strike to heel strike of ``force``), and how it was found.

    Over whole strides the mean total vertical force equals body weight. With ``contra``
    both feet are summed; without it one foot carries half of it (symmetric gait assumed).
    """
    time, force = _signal(time, force)
    strikes = heel_strikes(time, force)
    strides = len(strikes) - 1
    needed = 1 if contra is not None else 2
    if strides < needed:
        feet = "both feet" if contra is not None else "one foot"
        raise InputError(
            f"{source or 'force signal'}: {_strides(strides)} (heel strike to heel strike), "
            f"need at least {needed} to estimate the body mass from {feet}"
        )
    window = slice(strikes[0], strikes[-1] + 1)
    duration = float(time[strikes[-1]] - time[strikes[0]])
    span = f"{_strides(strides)} ({duration:.2f} s, heel strike to heel strike)"
    if contra is None:
        mean = np.trapezoid(force[window], time[window]) / duration
        method = f"Twice the mean vertical force of one foot over {span} divided by g, assuming a symmetric gait."
        return 2.0 * mean / g, method
    _, contra = _signal(time, contra)
    mean = np.trapezoid(force[window] + contra[window], time[window]) / duration
    return mean / g, f"Mean vertical force of both feet over {span} divided by g."


def heel_strikes(
    time: np.ndarray,
    force: np.ndarray,
    threshold_N: float | None = None,
    min_duration_s: float = MIN_STANCE_S,
) -> np.ndarray:
    """Indices of heel strikes: first samples of stances, including a stance cut off by the end."""
    time, force = _signal(time, force)
    threshold = contact_threshold(force) if threshold_N is None else float(threshold_N)
    n = len(force)
    starts = [
        i0
        for i0, i1 in _runs(force, threshold)
        if i0 > 0 and (i1 == n or time[i1] - time[i0] >= min_duration_s)
    ]
    return np.array(starts, dtype=int)


def weight_share(force: np.ndarray, contra: np.ndarray, body_weight_N: float) -> np.ndarray:
    """Share of body weight on the prosthetic side: the share the other foot does not carry.

    ``clip(1 - contra / body_weight_N, 0, 1)``; ``force`` only fixes the expected shape.
    """
    force, contra = np.asarray(force, dtype=float), np.asarray(contra, dtype=float)
    if force.shape != contra.shape:
        raise ValueError(f"force and contra differ in shape: {force.shape} and {contra.shape}")
    if not body_weight_N > 0:
        raise InputError(f"body weight must be positive, got {body_weight_N} N")
    return np.clip(1.0 - contra / body_weight_N, 0.0, 1.0)


def _strides(count: int) -> str:
    """'1 whole stride', '3 whole strides'."""
    count = max(count, 0)
    return f"{count} whole stride{'s' * (count != 1)}"


def _runs(force: np.ndarray, threshold: float) -> list[tuple[int, int]]:
    """All index ranges [i0, i1) where force > threshold."""
    above = np.concatenate(([False], force > threshold, [False]))
    edges = np.flatnonzero(np.diff(above.astype(np.int8)))
    return [(int(i0), int(i1)) for i0, i1 in zip(edges[::2], edges[1::2])]


def _signal(time: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both as 1-D float arrays of the same length."""
    time, force = np.asarray(time, dtype=float), np.asarray(force, dtype=float)
    if time.ndim != 1 or time.shape != force.shape:
        raise ValueError(f"time and force must be 1-D arrays of one length: {time.shape}, {force.shape}")
    return time, force
