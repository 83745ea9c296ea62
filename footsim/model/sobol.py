"""Scrambled Sobol' points, the very numbers of ``scipy.stats.qmc.Sobol(d, scramble=True).random(n)``,
without importing scipy.stats (about 0.6 s of a process's start-up; NumPy only).

    U = sobol.scrambled(2, 1024, np.random.default_rng(seed))   # = qmc.Sobol(2, seed=seed).random(1024)
    U = sobol.scrambled(2, 1024, sobol.spawned(seed))            # = qmc.Sobol(2, rng=seed).random(1024)

The direction numbers are Joe and Kuo's (new-joe-kuo-6.21201), read from the file SciPy ships
them in (scipy/stats/_sobol_direction_numbers.npz); 30 bits; the scrambling is SciPy's: a random
lower-triangular linear matrix scramble of each dimension's direction numbers and a random digital
shift, drawn in that order from the generator given. (qmc.Sobol draws from ``default_rng(seed)`` given
``seed=seed``, the legacy keyword, but from its first spawned child given ``rng=seed``.) Point i is the shift XOR the
direction numbers of the bits set in i's Gray code (Bratley and Fox, ACM TOMS 14, 1988; Joe and
Kuo, ACM TOMS 29, 2003). tests/test_sobol.py checks the points against qmc.Sobol's.
"""
from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path

import numpy as np

BITS = 30
"""Bits of each coordinate (qmc.Sobol's default): at most 2**30 points."""


@lru_cache(maxsize=1)
def _direction_data() -> tuple[np.ndarray, np.ndarray]:
    """(poly, vinit): each dimension's primitive polynomial and initial direction numbers."""
    scipy_dir = Path(importlib.util.find_spec("scipy").submodule_search_locations[0])
    with np.load(scipy_dir / "stats" / "_sobol_direction_numbers.npz") as data:
        return data["poly"].astype(np.int64), data["vinit"].astype(np.int64)


def direction_numbers(d: int) -> np.ndarray:
    """(d, BITS) unscrambled direction numbers, column j scaled by 2**(BITS - 1 - j)."""
    poly, vinit = _direction_data()
    if d > len(poly):
        raise ValueError(f"at most {len(poly)} dimensions, not {d}")
    v = np.ones((d, BITS), dtype=np.int64)
    for k in range(1, d):
        p = int(poly[k])
        m = p.bit_length() - 1
        row = [int(x) for x in vinit[k, :m]]
        for j in range(m, BITS):
            new = row[j - m]
            for i in range(m):   # the polynomial's coefficients, highest first
                if (p >> (m - 1 - i)) & 1:
                    new ^= row[j - i - 1] << (i + 1)
            row.append(new)
        v[k] = row
    return v << (BITS - 1 - np.arange(BITS))


def _bits(x: np.ndarray) -> np.ndarray:
    """(..., BITS) the bits of integers ``x``, least significant first."""
    return (x[..., None] >> np.arange(BITS)) & 1


def spawned(seed: int) -> np.random.Generator:
    """The generator qmc.Sobol draws its scramble from when given ``rng=seed``: the first child of
    ``default_rng(seed)``'s seed sequence."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])


def scrambled(d: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, d) the first ``n`` points of the scrambled Sobol' sequence of ``d`` dimensions.

    Parameters
    ----------
    d : int
        Dimensions.
    n : int
        Points, at most 2**30 (a power of 2 keeps the sequence's balance; no warning here).
    rng : numpy.random.Generator
        Where the scramble is drawn from (:func:`spawned` for qmc.Sobol's ``rng=seed``).

    Returns
    -------
    numpy.ndarray
        (n, d) float64 in [0, 1), equal to qmc.Sobol's (module docstring).
    """
    if n > 1 << BITS:
        raise ValueError(f"at most 2**{BITS} points, not {n}")
    shift_bits = rng.integers(0, 2, size=(d, BITS), dtype=np.uint32).astype(np.int64)
    ltm = np.tril(rng.integers(0, 2, size=(d, BITS, BITS), dtype=np.uint32).astype(np.int64))
    ltm[:, np.arange(BITS), np.arange(BITS)] = 1
    shift = shift_bits @ (1 << np.arange(BITS))
    # The matrix scramble: bit BITS-1-p of a scrambled number is the parity of row p of ltm (its
    # column k the bit BITS-1-k) and the number's bits; reversed, it is a matrix product mod 2.
    lms = ltm[:, ::-1, ::-1]
    v_bits = _bits(direction_numbers(d))                      # (d, BITS numbers, BITS bits)
    out_bits = (lms[:, None, :, :] @ v_bits[..., None])[..., 0] & 1
    sv = out_bits @ (1 << np.arange(BITS))                     # (d, BITS)
    i = np.arange(n, dtype=np.int64)
    gray = i ^ (i >> 1)
    quasi = np.broadcast_to(shift, (n, d)).copy()
    for b in range(max(int(n - 1).bit_length(), 0)):
        quasi ^= ((gray >> b) & 1)[:, None] * sv[:, b]
    return quasi.astype(np.float64) * (1.0 / (1 << BITS))
