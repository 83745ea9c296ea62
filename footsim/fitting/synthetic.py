"""Synthetic force-plate recordings of simulated stances, for round trips, tests and the benchmark.

    rec, heel_strikes = synthetic_recording(truth, samples=1000, noise=0.01, seed=0, stances=1)
    rec, _ = synthetic_recording(truth, com=(2.5, -0.8), contra=True)   # a(t) = 2.5 cos - 0.8 sin [m/s^2]

The force is the paper's sharp model (tangent mode), as a plate would record it: each sample the
mean over its interval (:mod:`footsim.fitting.problem`); the fit runs the smooth mode, so round trips
include the smoothing's error. Noise is Gaussian (white, or AR(1) with ``noise_ar1``). ``com``
gives every stance the body's vertical acceleration of the centre-of-mass extension
(:mod:`footsim.fitting.com`): its amplitudes [A_1, B_1, ...] in m/s^2, two per harmonic.
"""
from __future__ import annotations

import numpy as np

from footsim.fitting.stance_windows import StanceWindow
from footsim.fitting.problem import FitProblem
from footsim.model import simulation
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
    from footsim.model.prescribed import walk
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
