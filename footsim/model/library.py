"""The compiled model: load it (compiling it once if missing), refuse a stale generated/, call it.

    from footsim.model.library import load
    lib = load()
    X, Y, done = lib.run(x0, p, stages, dt, bound)          # a whole stance in one C call
    theta2, residual = lib.evaluate("theta2_tangent", X, U, P)   # any generated function, batched

Everything comes from generated/ and its manifest.json: parameter order and units, output
channels, contact modes, function signatures.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from footsim.errors import StaleBuildError  # noqa: F401 (re-exported: where Library raises it)
from footsim.model import artifacts

_DOUBLE_P = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")


@dataclass(frozen=True)
class Manifest:
    """What generated/manifest.json says about the model."""

    parameters: tuple[str, ...]
    sensitivity_parameters: tuple[str, ...]
    outputs: tuple[str, ...]
    state: tuple[str, ...]
    modes: tuple[str, ...]
    rolling: tuple[str, ...]
    sensitivity_modes: tuple[str, ...]
    incremental_modes: tuple[str, ...]
    smooth_maxima: dict[str, float]
    functions: dict[str, dict]

    @classmethod
    def read(cls, generated: Path) -> "Manifest":
        data = artifacts.manifest(generated)
        return cls(
            tuple(q["name"] for q in data["parameters"]), tuple(data["sensitivity_parameters"]),
            tuple(data["outputs"]), tuple(data["state"]), tuple(data["modes"]), tuple(data["rolling"]),
            tuple(data["sensitivity_modes"]), tuple(data["incremental_modes"]), data["smooth_maxima"],
            data["functions"])


class Library:
    """The compiled footsim model: the whole-stance runners and every generated function."""

    def __init__(self, generated: Path = artifacts.GENERATED_DIR, build: Path = artifacts.BUILD_DIR):
        reason = artifacts.stale_reason(generated)
        if reason:
            raise StaleBuildError(f"generated/ is stale ({reason}): run `make derive`")
        self.manifest = Manifest.read(generated)
        self.path = artifacts.compile_library(generated, build)
        self._dll = ctypes.CDLL(str(self.path))
        self._dll.footsim_batch.restype = ctypes.c_int
        self._dll.footsim_batch.argtypes = [ctypes.c_int, ctypes.c_long, ctypes.c_long, _DOUBLE_P, _DOUBLE_P,
                                            ctypes.c_long, ctypes.c_long, _DOUBLE_P, ctypes.c_int,
                                            np.ctypeslib.ndpointer(dtype=np.intc, flags="C_CONTIGUOUS"),
                                            ctypes.c_double, ctypes.c_double, ctypes.c_int, _DOUBLE_P]
        head = [ctypes.c_int, ctypes.c_long, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, ctypes.c_double, ctypes.c_double]
        self._dll.footsim_run.restype = self._dll.footsim_run_sens.restype = ctypes.c_long
        self._dll.footsim_run.argtypes = [*head, _DOUBLE_P, _DOUBLE_P]
        self._dll.footsim_run_sens.argtypes = [*head, ctypes.c_long, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P]

    def run(self, x0: np.ndarray, p: np.ndarray, stages: np.ndarray, dt: float, bound: float,
            mode: str = "tangent", rolling: str = "exact") -> tuple[np.ndarray, np.ndarray, int]:
        """Simulate ``len(stages)`` RK4 steps in one compiled call, in contact mode ``tangent``,
        ``spheres`` or ``smooth`` (smooth maxima in the contact law), with the ``exact`` or the
        paper's ``incremental`` rolling (Eq. 12; not for ``smooth``).

        ``stages`` is (n, 6). Returns the states (n + 1, 4), the outputs (n, ny) at the start of each
        step, and the number of steps that stayed finite and within ``bound``.
        """
        n = len(stages)
        X = np.zeros((n + 1, len(self.manifest.state)))
        Y = np.zeros((n, len(self.manifest.outputs)))
        done = self._dll.footsim_run(self.code(mode, rolling), n, _c(x0), _c(p), _c(stages), dt, bound, X, Y)
        return X, Y, int(done)

    def run_sens(self, x0: np.ndarray, p: np.ndarray, stages: np.ndarray, dt: float, bound: float,
                 mode: str = "tangent", columns: tuple[str, ...] | None = None,
                 directions: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """As :meth:`run` (mode ``tangent`` or ``smooth``, exact rolling), plus the derivatives of
        the outputs, (n, ny, k): in the parameters ``columns`` (names; default the manifest's
        ``sensitivity_parameters``), or along ``directions`` (k, np) of p. Forward directional
        derivatives chained with the steps (footsim_step_dir_MODE, one direction per SIMD lane);
        X and Y are :meth:`run`'s, bit for bit."""
        modes = self.manifest.sensitivity_modes
        if mode not in modes:
            raise ValueError(f"no sensitivity runner for contact mode {mode!r} (modes: {', '.join(modes)})")
        if directions is None:
            names = self.manifest.parameters
            directions = np.zeros((len(columns or self.manifest.sensitivity_parameters), len(names)))
            for j, name in enumerate(columns or self.manifest.sensitivity_parameters):
                directions[j, names.index(name)] = 1.0
        DP = _c(directions)
        n, ny, k = len(stages), len(self.manifest.outputs), len(DP)
        X = np.zeros((n + 1, len(self.manifest.state)))
        Y = np.zeros((n, ny))
        dY = np.zeros((n, k, ny))
        done = self._dll.footsim_run_sens(self.code(mode, "exact"), n, _c(x0), _c(p), _c(stages), dt, bound, k, DP,
                                          X, Y, dY)
        return X, Y, dY.transpose(0, 2, 1), int(done)

    def batch(self, mode: str, rolling: str, P: np.ndarray, settings: np.ndarray, tables: np.ndarray,
              bound: float, theta2_bound: float, threads: int = 1) -> np.ndarray:
        """Many stances in one compiled call (footsim/csrc/batch.c), on ``threads`` threads:
        ``P`` (n, np) the model's parameters (H_ref computed in C), ``settings`` (n, 6) per
        stance (RK4 steps, dt, v0, table, theta_lo, theta_hi), ``tables`` (ntab, 3, nt) the
        inputs, rows time [s], w, theta1 [rad] (interpolated as numpy.interp). Returns (n, 9):
        peak contact force [N], theta2 min and max [rad], q3 and q1 max [m], max |Eq. 6 residual|
        [N m], left the sole (0/1), steps whose state stayed in range, first step with a bad
        output (-1: none)."""
        P, S, TB = _c(P), _c(settings), _c(tables)
        if TB.ndim != 3 or TB.shape[1] != 3:
            raise ValueError(f"footsim_batch: tables are (ntab, 3, nt), got {TB.shape}")
        M = np.zeros((len(P), 9))
        outs = self.manifest.outputs
        channels = np.array([outs.index(c) for c in ("contact_force_N", "theta1_rad", "theta2_rad", "q3_m", "q1_m",
                                                     "eq6_residual_Nm")], dtype=np.intc)
        code = self._dll.footsim_batch(self.code(mode, rolling), len(P), P.shape[1], P, S, TB.shape[0], TB.shape[2],
                                       TB, self.manifest.parameters.index("H_ref"), channels, bound, theta2_bound,
                                       int(threads), M)
        if code != 0:
            raise ValueError(f"footsim_batch refused mode {mode!r} / {rolling!r} or a table index")
        return M

    @property
    def lanes(self) -> int:
        """Stances per vector step in the batch runner (4: AVX2, 8: AVX-512)."""
        return int(self._dll.footsim_batch_lanes())

    def evaluate(self, name: str, *inputs: np.ndarray) -> list[np.ndarray]:
        """Call the generated function ``footsim_NAME`` on a batch: each input is (n, size), or
        (size,) shared by all n samples; returns one (n, size) array per output (column-major
        flattening for matrices, as in the C)."""
        sig = self.manifest.functions.get(f"footsim_{name}")
        if sig is None:
            raise KeyError(f"no generated function footsim_{name}")
        sizes_in = [r * c for _, r, c in sig["inputs"]]
        if len(inputs) != len(sizes_in):
            raise ValueError(f"footsim_{name} takes {len(sizes_in)} inputs, got {len(inputs)}")
        arrays = [_rows(a, k) for a, k in zip(inputs, sizes_in)]
        n = max(len(a) for a in arrays)
        for a, k, (label, _, _) in zip(arrays, sizes_in, sig["inputs"]):
            if len(a) not in (1, n) or a.shape[1] != k:
                raise ValueError(f"footsim_{name}: input {label} is {a.shape}, expected ({n}, {k}) or ({k},)")
        outs = [np.zeros((n, r * c)) for _, r, c in sig["outputs"]]
        in_p = (ctypes.c_void_p * len(arrays))(*[a.ctypes.data for a in arrays])
        strides = (ctypes.c_long * len(arrays))(*[0 if len(a) == 1 else a.shape[1] for a in arrays])
        out_p = (ctypes.c_void_p * len(outs))(*[o.ctypes.data for o in outs])
        getattr(self._dll, f"footsim_{name}_batch")(ctypes.c_long(n), in_p, strides, out_p)
        return outs

    def code(self, mode: str, rolling: str) -> int:
        """The driver's mode number (footsim/csrc/run.c): contact mode + len(modes) x rolling."""
        m = self.manifest
        if mode not in m.modes:
            raise ValueError(f"unknown contact mode {mode!r} (modes: {', '.join(m.modes)})")
        if rolling != "exact" and mode not in m.incremental_modes:
            raise ValueError(f"contact mode {mode!r} has no {rolling} rolling (modes: {', '.join(m.incremental_modes)})")
        return m.modes.index(mode) + len(m.modes) * m.rolling.index(rolling)


def _rows(a: np.ndarray, k: int) -> np.ndarray:
    """An input as (rows, k): (k,) and scalars are one shared row, (n,) is n rows when k = 1."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 0 or (a.ndim == 1 and a.size == k):
        return np.ascontiguousarray(a.reshape(1, k))
    return np.ascontiguousarray(a.reshape(len(a), -1))


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


@cache
def load() -> Library:
    """The library of this checkout, loaded once."""
    return Library()
