"""footsim.model.batch against footsim.model.simulation, row by row: the same numbers bit for bit, in every
runner mode (the lanes of tangent and sharp, one stance at a time for spheres and the incremental
rolling), for the cases and for a file's stance, and also where the stance is chaotic (Eq. 6
without a root, near divergence), where any rounding difference of the inputs would grow to
percents; and the diverged rows with simulate's message."""
from __future__ import annotations

import math

import numpy as np
import pytest

from footsim.errors import DivergenceError
from footsim.model import batch, params, prescribed, simulation
from footsim.model.library import load

CONFIGS = {
    "walk": ("walk", {}),
    "impact, chaotic": ("impact", {"M_min": (0.5, 50.0), "dt": (1e-4, 1e-3)}),
    "run": ("run", {}),
    "walk, coarse steps": ("walk", {"dt": (1e-3, 4e-3)}),
    "walk, sharp junction": ("walk", {"junction": 1.0}),
    "walk, spheres": ("walk", {"n_spheres": 8.0}),
    "walk, incremental rolling": ("walk", {"rolling": 1.0}),
}


def samples(extra: dict, n: int, seed: int) -> list[dict[str, float]]:
    """``n`` parameter sets around the preset: E, K_T and T varied, ``extra`` fixed or (lo, hi)."""
    rng = np.random.default_rng(seed)
    base = params.load()
    out = []
    for _ in range(n):
        v = dict(base, E=base["E"] * rng.uniform(0.5, 2.0), K_T=base["K_T"] * rng.uniform(0.5, 2.0),
                 T=base["T"] * rng.uniform(0.8, 1.2))
        for name, value in extra.items():
            v[name] = float(rng.uniform(*value)) if isinstance(value, tuple) else value
        out.append(v)
    return out


def simulated(case: str | None, v: dict[str, float], inp: prescribed.Inputs | None = None) -> dict:
    """simulate's summary, or its DivergenceError as a row."""
    try:
        if case is None:
            return {**simulation.simulate_stance("mine", v, inp).summary, "status": "ok", "message": ""}
        return {**simulation.simulate(case, v).summary, "status": "ok", "message": ""}
    except DivergenceError as exc:
        return {"status": "diverged", "message": str(exc)}


def same(row: dict, expected: dict) -> bool:
    return all(row[k] == x or (isinstance(x, float) and math.isnan(x) and math.isnan(row[k]))
               for k, x in expected.items())


@pytest.mark.parametrize("config", list(CONFIGS))
def test_rows_equal_simulate_bit_for_bit(config):
    case, extra = CONFIGS[config]
    values = samples(extra, 24, seed=len(config))
    rows = batch.summaries(case, values, threads=2)
    expected = [simulated(case, v) for v in values]
    wrong = [i for i, (r, e) in enumerate(zip(rows, expected)) if not same(r, e)]
    assert not wrong, f"{config}: rows {wrong} differ, e.g. {rows[wrong[0]]} against {expected[wrong[0]]}"
    if config == "impact, chaotic":
        assert any(e["status"] == "diverged" for e in expected)   # the sample reaches the edge


def test_a_files_stance_equals_simulate_stance():
    t = np.linspace(0.0, 0.62, 40)
    inp = prescribed.Inputs(t, np.interp(t, [0, 0.12, 0.5, 0.62], [0, 1, 1, 0]), np.radians(20 - 65 * t))
    values = [dict(v, T=0.62) for v in samples({"dt": (2e-4, 2e-3)}, 16, seed=7)]
    rows = batch.summaries(None, values, inputs=inp, name="mine", threads=1)
    for r, v in zip(rows, values):
        assert same(r, simulated(None, v, inp))


def test_a_mode_that_does_not_exist_and_a_bad_table_are_refused():
    lib = load()
    v, inp = simulation.case_setup("walk", params.load())
    P = simulation.model_vector(v, lib)[None]
    S = np.array([batch.settings_row(v, 1)])
    tables = np.stack([inp.time, inp.weight_share, inp.theta1])[None]
    with pytest.raises(ValueError, match="table index"):
        lib.batch("tangent", "exact", P, S, tables, simulation.BOUND, simulation.THETA2_BOUND)
    with pytest.raises(ValueError, match="give a case"):
        batch.summaries(None, [v])
