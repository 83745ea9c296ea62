"""The compiled walk against the same walk integrated here with the independent NumPy model of
tests/reference.py, in every contact mode: the foot's and the body's displacements over the stance
and the time of the roll onto the toe arc.

The reference follows the generated step's scheme (reference.warm_step: the solver's arc, the
clipped Newton steps from the extrapolated guesses), so the two integrate the same map and agree
to rounding; a 20 % change of a stiffness moves q1 by about 10 % and q3 by about 5 % of their peaks,
and the roll-over by milliseconds. The stance runs at dt = 5e-4 s, in both (RK4 is stable there:
the stiffest mode, the ankle spring on M_min, has a period of 8 ms), to keep the NumPy loop short.
"""
from __future__ import annotations

import numpy as np
import pytest
import reference as ref

from footsim.model import params, simulation
from footsim.model.library import load

DT = 5e-4
CASES = [("tangent", 0), ("sharp", 0), ("smooth", 0), ("spheres", 16)]
TOL = 1e-7
"""Largest difference of q1 and q3 over the stance, relative to their peaks."""


@pytest.fixture(scope="module")
def walks() -> dict:
    """Each mode's compiled walk and the reference's; the four modes run as the rows of one
    reference walk (each row its own mode and parameters)."""
    lib = load()
    values = params.load(overrides=[f"dt={DT}"])
    v, inp = simulation.case_setup("walk", values)
    n, out = simulation.steps(v), {}
    stages, x0 = inp.stages(DT, n), simulation.initial_state(v["v0"])
    P = {mode: simulation.parameter_vector(dict(v, n_spheres=float(spheres)), float(inp.theta1[0]), lib, mode)
         for mode, spheres in CASES}
    modes = [m for m, _ in CASES]
    reference = dict(zip(modes, zip(*(a.transpose(1, 0, *range(2, a.ndim))
                                      for a in ref.walk(np.tile(x0, (len(modes), 1)), stages, DT,
                                                        np.array([P[m] for m in modes]), modes,
                                                        dict(CASES)["spheres"])))))
    for mode, _ in CASES:
        X, Y, done = lib.run(x0, P[mode], stages, DT, simulation.BOUND, mode)
        assert done == n
        Xr, T2r, arc = reference[mode]
        out[mode] = dict(X=X, Y=Y, Xr=Xr, T2r=T2r, arc=arc, names=lib.manifest.outputs)
    return out


@pytest.mark.parametrize("mode", [m for m, _ in CASES])
def test_displacements_follow_the_reference(walks, mode):
    w = walks[mode]
    for i, name in ((0, "q1"), (1, "q3")):
        err = np.abs(w["X"][:, i] - w["Xr"][:, i]).max() / np.abs(w["Xr"][:, i]).max()
        assert err < TOL, f"{mode}: {name} off by {err:.2e} of its peak"
    theta2 = w["Y"][:, w["names"].index("theta2_rad")]
    assert np.abs(theta2 - w["T2r"]).max() < TOL * np.abs(w["T2r"]).max()


@pytest.mark.parametrize("mode", ["tangent", "sharp", "smooth"])
def test_the_roll_onto_the_toe_arc_is_at_the_references_step(walks, mode):
    w = walks[mode]
    active = w["Y"][:, w["names"].index("active")]
    assert (active == 3).any() and (w["arc"] == 3).any()
    assert np.argmax(active == 3) == np.argmax(w["arc"] == 3)
    assert np.array_equal(active, w["arc"])
