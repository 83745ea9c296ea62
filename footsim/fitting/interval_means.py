"""The model's force averaged over each measured sample's interval: what the fit compares a sample with.

    grid = SampleIntervals.locate(stance.tau - shift, sample_width(stance), n, dt)
    f = grid.mean(F)             # F (n,) or (n, k) on the model grid k dt -> (m,) or (m, k)
    d = grid.end_difference(F)   # F(b) - F(a): d/ds of the mean over [a - s, b - s] is -d / width

A sample at ``tau`` stands for the interval ``[tau - w/2, tau + w/2]`` (``w`` the sampling interval)
and is compared with the mean over it of the model's force, piecewise linear between the RK4
grid's points and zero before the model's start (docs/identification.md, "The heel strike"):
transients shorter than a sample cannot hide between samples, and the means move continuously
with the model's start.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footsim.fitting.stance_windows import StanceWindow


def sample_width(s: StanceWindow) -> np.ndarray:
    """The interval [s] each sample of ``s`` stands for: the stance's sampling interval, else the
    median spacing of its samples."""
    step = s.sample_interval_s
    if not step > 0:
        step = float(np.median(np.diff(s.tau))) if s.tau.size > 1 else 1e-3
    return np.full(s.tau.size, float(step))


@dataclass(frozen=True)
class SampleIntervals:
    """Where each sample's interval ``[a, b]`` (model time [s]) lies on the model grid ``k dt``,
    ``k < n``: ``a`` in step ``ja`` at the fraction ``fa`` of it, ``b`` in step ``jb`` at ``fb``."""

    ja: np.ndarray
    fa: np.ndarray
    jb: np.ndarray
    fb: np.ndarray
    a: np.ndarray
    b: np.ndarray
    width: np.ndarray
    dt: float

    @classmethod
    def locate(cls, centre: np.ndarray, width: np.ndarray, n: int, dt: float) -> SampleIntervals:
        """The intervals ``[centre - width/2, centre + width/2]`` (model time [s]) on a grid of ``n``
        points ``k dt``."""
        a = centre - width / 2
        b = a + width
        top = (n - 1) * dt

        def on_grid(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            pos = np.clip(t, 0.0, top) / dt
            j = np.minimum(np.floor(pos).astype(int), n - 2)
            return j, pos - j

        ja, fa = on_grid(a)
        jb, fb = on_grid(b)
        return cls(ja, fa, jb, fb, a, b, width, dt)

    def mean(self, F: np.ndarray) -> np.ndarray:
        """Mean over each interval of the piecewise-linear ``F`` (zero before the model's start);
        ``F`` (n,) or (n, k), the result (m,) or (m, k)."""
        F = np.asarray(F, dtype=float)
        dt = self.dt
        C = np.concatenate([np.zeros((1,) + F.shape[1:]), np.cumsum(0.5 * (F[1:] + F[:-1]), axis=0)]) * dt

        def integral(j: np.ndarray, f: np.ndarray, t: np.ndarray) -> np.ndarray:
            f = f.reshape(f.shape + (1,) * (F.ndim - 1))
            val = C[j] + dt * (F[j] * f + (F[j + 1] - F[j]) * f * f / 2)
            return np.where((t >= 0.0).reshape(f.shape), val, 0.0)

        width = self.width.reshape(self.width.shape + (1,) * (F.ndim - 1))
        return (integral(self.jb, self.fb, self.b) - integral(self.ja, self.fa, self.a)) / width

    def end_difference(self, F: np.ndarray) -> np.ndarray:
        """``F(b) - F(a)`` of the piecewise-linear ``F`` (n,), zero before the model's start."""
        return _at(F, self.jb, self.fb, self.b) - _at(F, self.ja, self.fa, self.a)


def _at(F: np.ndarray, j: np.ndarray, f: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The piecewise-linear ``F`` at the model times ``t`` (zero before its start)."""
    return np.where(t >= 0.0, (1.0 - f) * F[j] + f * F[j + 1], 0.0)
