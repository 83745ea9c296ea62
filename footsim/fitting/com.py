"""The identification's optional centre-of-mass extension: the body's vertical acceleration as an
effective weight share (``com=K`` of ``footsim.identify``, ``identify.py --com K``; off by default,
which is the paper's model).

    a = com.acceleration(t, T, amplitudes)          # a(t) [m/s^2] on the model's clock
    w_eff = com.effective_share(w, t, T, amplitudes, g)
    lo, hi = com.bounds(T, 2 * K)                   # the amplitudes' ranges [m/s^2]
    com.excursion_m(amplitudes, T)                  # the CoM's peak-to-peak excursion [m]

The paper's model has no degree of freedom for the body's vertical centre-of-mass motion: in
single support it carries w = 1, so its force is about the body weight plus the ankle's
oscillation. The extension prescribes the vertical acceleration of the body over each stance as
K harmonics of the stance duration,

    a(t) = sum_{k=1..K} A_k cos(2 pi k t / T) + B_k sin(2 pi k t / T),

t after the model's start, T the fitted stance duration, the amplitudes ``[A_1, B_1, A_2, ...]``
fitted per stance, and lets it act as an effective weight. The whole body obeys
``F + F_contra = m (g + a)``, so this foot carries ``F / BW = w + a / g`` with the static share
``w = 1 - F_contra / BW`` (not clipped at 0: the other foot may carry more than the body weight):
the model runs with ``w_eff = max(w + a / g, 0)``, i.e. ``M(t) = max(M_max w_eff, M_min)``. Only
the inputs change; derive/ and the runner do not. The definitions, the measurements behind them
and the limits are in docs/identification.md ("The centre-of-mass extension").
"""
from __future__ import annotations

import math

import numpy as np

from footsim.errors import InputError

MAX_HARMONICS = 3
"""``com=K``: at most this many harmonics (2 K amplitudes per stance)."""
MAX_EXCURSION_M = 0.05
"""[m] Each amplitude moves the centre of mass by at most +-5 cm (10 cm peak to peak; walking 2-6 cm,
running 5-10 cm) ..."""
MAX_ACCELERATION_G = 1.0
"""... and accelerates it by at most 1 g (walking's vertical GRF peaks at 1.1-1.4 body weights,
its mid-stance valley at 0.5-0.8)."""
UNIT = "m/s^2"
SHAPE = ("a(t) = sum_k A_k cos(2 pi k t / T) + B_k sin(2 pi k t / T), t after the model's start, T the fitted "
         "stance duration; amplitudes [A_1, B_1, A_2, B_2, ...]")
DEFINITION = ("w_eff = max(w + a(t) / g, 0) with w = 1 - F_contra / BW the static share (or the walking "
              "template): the whole body's F + F_contra = m (g + a)")


def check_harmonics(harmonics: object) -> int:
    """The number of harmonics of ``com``, refused unless a whole number 0..MAX_HARMONICS."""
    text = str(harmonics).strip() if isinstance(harmonics, (int, np.integer, str)) else ""
    if isinstance(harmonics, bool) or not text.isdigit() or int(text) > MAX_HARMONICS:
        raise InputError(f"$com {harmonics!r}: give the number of harmonics of the centre-of-mass "
                         f"acceleration, 0 (off, the paper's model) to {MAX_HARMONICS}")
    return int(text)


def _harmonic(j: int) -> tuple[int, object]:
    """Amplitude j (0-based): its harmonic number k and shape (cos and sin in turn)."""
    return j // 2 + 1, (np.cos if j % 2 == 0 else np.sin)


def names(terms: int) -> list[str]:
    """The amplitudes' names: A1, B1, A2, ..."""
    return [f"{'AB'[j % 2]}{j // 2 + 1}" for j in range(terms)]


def basis(t: np.ndarray, T: float, terms: int) -> np.ndarray:
    """(len(t), terms): the shapes of a(t) per unit amplitude at the model times ``t`` [s]."""
    t = np.asarray(t, dtype=float)
    cols = [f(2.0 * math.pi * k * t / T) for k, f in map(_harmonic, range(terms))]
    return np.stack(cols, axis=1) if cols else np.zeros((t.size, 0))


def acceleration(t: np.ndarray, T: float, amplitudes) -> np.ndarray:
    """a(t) [m/s^2] at the model times ``t`` [s] of a stance of duration ``T`` [s]."""
    amplitudes = np.asarray(amplitudes, dtype=float)
    return basis(t, T, amplitudes.size) @ amplitudes


def effective_share(w: np.ndarray, t: np.ndarray, T: float, amplitudes, g: float) -> np.ndarray:
    """The weight share the model runs with: ``max(w + a(t) / g, 0)``."""
    return np.maximum(np.asarray(w, dtype=float) + acceleration(t, T, amplitudes) / g, 0.0)


def bounds(T: float, terms: int, g: float = 9.81) -> tuple[np.ndarray, np.ndarray]:
    """The amplitudes' ranges [m/s^2] for a stance of duration ``T``: +-min((2 pi k / T)^2 x
    MAX_EXCURSION_M, MAX_ACCELERATION_G x g) for an amplitude of harmonic k."""
    k = np.array([_harmonic(j)[0] for j in range(terms)], dtype=float)
    top = np.minimum((2.0 * math.pi * k / T) ** 2 * MAX_EXCURSION_M, MAX_ACCELERATION_G * g)
    return -top, top


def displacement(t: np.ndarray, T: float, amplitudes) -> np.ndarray:
    """The CoM's vertical displacement [m] (up positive, about its mean) that a(t) integrates to."""
    amplitudes = np.asarray(amplitudes, dtype=float)
    k = np.array([_harmonic(j)[0] for j in range(amplitudes.size)], dtype=float)
    return -basis(t, T, amplitudes.size) @ (amplitudes * (T / (2.0 * math.pi * k)) ** 2)


def excursion_m(amplitudes, T: float) -> float:
    """Peak-to-peak vertical excursion [m] of the CoM over the stance."""
    z = displacement(np.linspace(0.0, T, 401), T, amplitudes)
    return float(np.max(z) - np.min(z))


def highest_s(amplitudes, T: float) -> float:
    """When [s after the model's start] the CoM is highest (walking: about mid-stance)."""
    t = np.linspace(0.0, T, 401)
    return float(t[np.argmax(displacement(t, T, amplitudes))])


def static_amplitudes(t: np.ndarray, force: np.ndarray, w: np.ndarray, T: float, weight_N: float, g: float,
                      terms: int) -> np.ndarray:
    """The amplitudes of the quasi-static force ``BW (w + a(t) / g)`` closest to the measured
    ``force`` at the times ``t`` (least squares, clipped into :func:`bounds`): the fit's start."""
    X = basis(t, T, terms) * (weight_N / g)
    A = np.linalg.lstsq(X, np.asarray(force, dtype=float) - weight_N * np.asarray(w, dtype=float), rcond=None)[0]
    lo, hi = bounds(T, terms, g)
    return np.clip(A, 0.9 * lo, 0.9 * hi)
