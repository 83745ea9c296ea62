"""Synthetic force-plate recordings of simulated stances, for round trips, tests and the benchmark.

    rec, heel_strikes = synthetic_recording(truth, samples=1000, noise=0.01, seed=0, stances=1)
    rec, _ = synthetic_recording(truth, com=(2.5, -0.8), contra=True)   # a(t) = 2.5 cos - 0.8 sin [m/s^2]

The force is the paper's sharp model (tangent mode), as a plate would record it: each sample the
mean over its interval (:mod:`footsim.fitting.problem`); the fit runs the smooth mode, so round trips
include the smoothing's error. Noise is Gaussian (white, or AR(1) with ``noise_ar1``). ``com``
gives every stance the body's vertical acceleration of the centre-of-mass extension
(:mod:`footsim.fitting.com`): its amplitudes [A_1, B_1, ...] in m/s^2, two per harmonic.

:func:`two_plate_recording` is a lab's recording of a known foot, as the coverage check
(runners/benchmark_coverage.py, tests/test_coverage.py) needs it: walking or running, at a
sampling rate in Hz, the truth's own leg angle and masses, noise on both plates and an offset on
the prosthesis plate; :func:`write_csv` writes it as a user's file.

    rec, strikes = two_plate_recording(truth, "run", rate_hz=1000.0, seed=3)
    write_csv(rec, Path("run.csv"))      # time_s, force_R_N, force_L_N
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from footsim.fitting.stance_windows import StanceWindow
from footsim.fitting.problem import FitProblem
from footsim.model import simulation
from footsim.model.prescribed import walk
from footsim.model.library import Library, load
from footsim.recordings.recording import Recording


def ar1_noise(rng: np.random.Generator, size: int, sd: float, rho: float) -> np.ndarray:
    """Gaussian noise of standard deviation ``sd`` with lag-1 autocorrelation ``rho``."""
    white = rng.normal(0.0, sd, size)
    if rho == 0.0:
        return white
    out = np.empty(size)
    out[0] = white[0]
    c = np.sqrt(1.0 - rho * rho)
    for k in range(1, size):
        out[k] = rho * out[k - 1] + c * white[k]
    return out


def synthetic_recording(truth: dict[str, float], samples: int = 1000, noise: float = 0.01, seed: int = 0,
                        stances: int = 1, swing: float = 0.3, contra: bool = False,
                        lib: Library | None = None, noise_ar1: float = 0.0,
                        contra_noise: float | None = None, com: tuple[float, ...] = ()
                        ) -> tuple[Recording, list[float]]:
    """A recording of ``stances`` simulated stances of ``truth`` with ``samples`` samples per stance
    duration, zero force in the swing phases between them, and Gaussian noise of ``noise`` x the
    peak force; and the true heel strikes [s].

    On the walking template; heel strikes fall between samples at random. With ``contra`` the
    recording also has the other foot's force ``(1 - w) x body weight``, w of the template, with
    noise of ``contra_noise`` (default ``noise``) x body weight.
    """
    lib = lib or load()
    rng = np.random.default_rng(seed)
    T = truth["T"]
    step = T / samples
    t = np.arange(int((stances * (T + swing) + swing) / step)) * step
    force = np.zeros_like(t)
    other = np.full_like(t, np.nan)
    weight = simulation.body_weight(truth)
    strikes = []
    template = walk(T, truth["theta1_start"], truth["theta1_end"])
    for k in range(stances):
        hs = swing + k * (T + swing) + rng.uniform(0.0, step)
        strikes.append(hs)
        inside = (t > hs - step / 2) & (t <= hs + T)   # every sample whose interval overlaps the stance
        tau = t[inside] - hs
        st = StanceWindow(k + 1, hs, T, np.flatnonzero(inside), tau, np.zeros(tau.size), 1.0, None, None,
                    sample_interval_s=step)
        problem = FitProblem([st], truth, ["E"], lib, nuisance=False, smooth=False, com_harmonics=len(com) // 2)
        force[inside] = problem.force(np.concatenate(([0.0], com)))
        other[inside] = (1.0 - np.interp(tau, template.time, template.weight_share)) * weight
    force += ar1_noise(rng, force.size, noise * float(np.max(force)), noise_ar1)
    if not contra:
        return Recording("synthetic", t, force, None, "force", None), strikes
    # the other foot carries the body in the swing of this one
    sd = noise if contra_noise is None else contra_noise
    other = np.where(np.isnan(other), weight, other) + rng.normal(0.0, sd * weight, t.size)
    return Recording("synthetic", t, force, other, "force", "contra"), strikes


GAITS = ("walk", "run")
"""The gaits of :func:`two_plate_recording`."""
RUN_FLIGHT_S = 0.05
"""Running: the flight between one foot's toe-off and the other's touchdown [s]."""
RUN_OTHER_PEAK = 2.0
"""Running: the other foot's force, a half sine of this peak x body weight over the stance duration."""
WALK_SWING_S = 0.4
"""Walking: the prosthetic foot's swing between its stances [s] (the other foot alone on its plate)."""


def _true_stance(truth: dict[str, float], hs: float, t: np.ndarray, step: float,
                 table: tuple, lib: Library | None) -> tuple[np.ndarray, np.ndarray]:
    """The samples overlapping the stance of ``truth`` from heel strike ``hs`` (a mask of ``t``) and
    the sharp model's force there, each sample the mean over its interval; ``table``: the weight
    share (time after the heel strike [s], share [-]; (None, None): the walking template's)."""
    T = truth["T"]
    inside = (t > hs - step / 2) & (t <= hs + T)
    tau = t[inside] - hs
    st = StanceWindow(1, hs, T, np.flatnonzero(inside), tau, np.zeros(tau.size), 1.0, *table,
                      sample_interval_s=step)
    return inside, FitProblem([st], truth, ["E"], lib, nuisance=False, smooth=False).force(np.zeros(1))


def two_plate_recording(truth: dict[str, float], gait: str = "walk", rate_hz: float = 500.0, stances: int = 2,
                        noise: float = 0.015, contra_noise: float = 0.01, offset_N: float = 4.0, seed: int = 0,
                        lib: Library | None = None, contra_off_s: float = 0.0,
                        share_stretch: float = 0.0) -> tuple[Recording, list[float]]:
    """A two-plate recording of ``stances`` stances of the foot ``truth``, as a lab records it.

    Parameters
    ----------
    truth : dict of str to float
        The true parameters (a complete preset): the stance duration ``T``, the leg angle
        ``theta1_start`` to ``theta1_end`` [rad] and the masses ``M_max`` and ``m_p`` [kg] among them.
    gait : {"walk", "run"}
        Walking: the walking template's weight share on this foot, the rest of the body weight on
        the other plate, the whole body weight there in this foot's swing (:data:`WALK_SWING_S`).
        Running: the whole body on this foot from touchdown to toe-off; the other foot's stances
        (half sines of :data:`RUN_OTHER_PEAK` body weights) before and after each, with a flight
        of :data:`RUN_FLIGHT_S` between.
    rate_hz : float
        The sampling rate [Hz]; each sample is the mean of the sharp model's force over its
        interval, and each heel strike falls between two samples at random.
    stances : int
        The prosthetic foot's stances.
    noise : float
        White Gaussian noise on the prosthesis plate, as a fraction of its peak force.
    contra_noise : float
        White Gaussian noise on the other plate, as a fraction of body weight.
    offset_N : float
        The prosthesis plate's zero offset [N], added to every sample.
    seed : int
        Seed of the heel strikes' positions and of the noise.
    lib : Library, optional
        The compiled model (default :func:`footsim.model.library.load`).
    contra_off_s : float
        Walking: the other foot lands beside its plate this long [s] before each of this foot's
        toe-offs and stays there through this foot's swing (the plate reads only its noise).
    share_stretch : float
        Walking: the true weight share is the walking template's stretched in time by
        ``1 + share_stretch`` [-] (0: the template itself), for the truth's force and the other plate.

    Returns
    -------
    Recording
        Time [s], the prosthesis plate's force ("force_R_N") and the other plate's ("force_L_N").
    list of float
        The true heel strikes [s].

    Raises
    ------
    ValueError
        An unknown ``gait``.

    Examples
    --------
    >>> truth = dict(params.load(), theta1_start=0.14, theta1_end=-0.38, T=0.26)   # doctest: +SKIP
    >>> rec, strikes = two_plate_recording(truth, "run", rate_hz=1000.0, seed=3)      # doctest: +SKIP
    """
    if gait not in GAITS:
        raise ValueError(f"gait {gait!r}: one of {', '.join(GAITS)}")
    lib = lib or load()
    rng = np.random.default_rng(seed)
    T, step = truth["T"], 1.0 / rate_hz
    weight = simulation.body_weight(truth)
    running = gait == "run"
    swing = 2 * RUN_FLIGHT_S + T if running else WALK_SWING_S
    t = np.arange(int((stances * (T + swing) + swing) / step)) * step
    force = np.zeros_like(t)
    other = np.zeros_like(t) if running else np.full_like(t, weight)
    strikes = []
    if running:
        table = (np.array([-0.1, T + 0.1]), np.ones(2))
    else:
        template = walk(T, truth["theta1_start"], truth["theta1_end"])
        table = (template.time * (1.0 + share_stretch), template.weight_share)
    model_table = table if running or share_stretch else (None, None)   # (None, None): the template itself
    for k in range(stances):
        hs = swing + k * (T + swing) + rng.uniform(0.0, step)
        strikes.append(hs)
        inside, force[inside] = _true_stance(truth, hs, t, step, model_table, lib)
        if running:
            for start in (hs - RUN_FLIGHT_S - T, hs + T + RUN_FLIGHT_S):
                hump = (t >= start) & (t <= start + T)
                other[hump] = RUN_OTHER_PEAK * weight * np.sin(np.pi * (t[hump] - start) / T)
        else:
            other[inside] = (1.0 - np.interp(t[inside] - hs, *table)) * weight
            other[(t > hs + T - contra_off_s) & (t <= hs + T + swing)] = 0.0
    force += offset_N + rng.normal(0.0, noise * float(np.max(force)), t.size)
    other += rng.normal(0.0, contra_noise * weight, t.size)
    return Recording("synthetic", t, force, other, "force_R_N", "force_L_N"), strikes


def write_csv(rec: Recording, path: Path) -> Path:
    """Write a recording as the CSV file a user would give ``footsim identify``.

    Parameters
    ----------
    rec : Recording
        Time [s], the prosthesis plate's force [N] and, if there, the other plate's [N].
    path : Path
        The file to write.

    Returns
    -------
    Path
        ``path``, holding the columns time_s, force_R_N and (with an other plate) force_L_N, to
        6 decimals of a second and 4 of a newton.
    """
    columns = [rec.time, rec.force] + ([rec.contra] if rec.contra is not None else [])
    header = "time_s,force_R_N" + (",force_L_N" if rec.contra is not None else "")
    rows = [",".join(f"{x:.{6 if j == 0 else 4}f}" for j, x in enumerate(row)) for row in zip(*columns)]
    Path(path).write_text("\n".join([header, *rows]) + "\n")
    return Path(path)
