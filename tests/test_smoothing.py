"""The roll from one arc onto the next, and the smooth contact mode of the identification.

The default contact ("patch", derive/contact.py) blends the arcs' Hertz stiffness while the contact
patch spans a junction, so that Eq. 6 keeps a root and the force does not chatter where the sole's
radius drops from 0.288 m (mid-foot) to 0.03 m (toe); the paper's sharp switch stays available
(setting ``junction = "sharp"``, contact mode sharp) and is the control here. The smooth mode is the patch contact with
smooth maxima in the contact law (the identification's gradients at touchdown and lift-off).

Measured (preset): the Eq. 6 residual stays below 3e-14 N m at every step of walk, impact and run
(4e-12 with the sharp junction); the walk force has 4 local extrema after 0.6 T (the body's slow
wobble at 0.46, 0.55 and 0.60 s, and the dip of the push-off at 0.74 s; none closer than 0.04 s to
another), against 46 with the sharp junction, 43 of them within 0.72-0.74 s; the smooth mode's force
is within 0.37 N (0.06 % of the peak) of the patch contact's.
"""
from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy.signal import argrelextrema

from footsim.model import params, simulation
from footsim.model.library import load

FITTED = ("E", "K_T", "K_theta", "zeta")


@cache
def walk():
    lib = load()
    v, inp = simulation.case_setup("walk", params.load())
    n, dt = simulation.steps(v), v["dt"]
    return lib, v, inp.stages(dt, n), dt, n, float(inp.theta1[0])


def run(mode: str, sens: bool = False, **values: float):
    lib, v, stages, dt, n, theta_ref = walk()
    v = dict(v, **values)
    p = simulation.parameter_vector(v, theta_ref, lib, mode)
    x0 = simulation.initial_state(v["v0"])
    if sens:
        _, Y, dY, done = lib.run_sens(x0, p, stages, dt, simulation.BOUND, mode)
        assert done == n
        return p, Y, dY
    _, Y, done = lib.run(x0, p, stages, dt, simulation.BOUND, mode)
    assert done == n
    return p, Y, None


def channel(Y: np.ndarray, name: str) -> np.ndarray:
    return Y[:, load().manifest.outputs.index(name)]


def extrema(force: np.ndarray) -> np.ndarray:
    """Indices of the strict local extrema of a sampled force."""
    return np.sort(np.concatenate([argrelextrema(force, np.greater)[0], argrelextrema(force, np.less)[0]]))


@pytest.fixture(scope="module")
def cases() -> dict:
    return {(case, junction): simulation.simulate(case, params.load(overrides=[f"junction={junction}"]))
            for case in simulation.CASES for junction in ("patch", "sharp")}


@pytest.mark.parametrize("case", simulation.CASES)
def test_eq6_is_met_at_every_step(cases, case):
    """With the patch contact Eq. 6 has a root at every step and the solver meets it."""
    residual = np.abs(cases[(case, "patch")].channels["eq6_residual_Nm"])
    assert residual.max() < 1e-8, f"{residual.max():.2e} N m at step {residual.argmax()}"


def test_the_sharp_junction_meets_eq6_too(cases):
    """With the paper's sharp switch of K_H the solver's rule (a junction is passed when the arc
    before it has no root left) also finds a root at every step; its force jumps instead (below)."""
    assert np.abs(cases[("walk", "sharp")].channels["eq6_residual_Nm"]).max() < 1e-8


def test_no_chatter_at_the_roll_onto_the_toe_arc(cases):
    """After 0.6 T the walk force's extrema are the slow dynamics' (no two within 20 ms; at most 2
    from 20 ms before the contact reaches the toe arc to the end), where the sharp switch
    chatters (dozens of extrema within 20 ms)."""
    counts = {}
    for junction in ("patch", "sharp"):
        r = cases[("walk", junction)]
        late = r.time > 0.6 * r.values["T"]
        t = r.time[late][extrema(r.channels["contact_force_N"][late])]
        switch = r.time[np.argmax(r.channels["active"] == 3)]
        counts[junction] = (len(t), int(np.sum(np.diff(t) < 0.02)), int(np.sum(t > switch - 0.02)))
    total, close, at_switch = counts["patch"]
    assert close == 0 and at_switch <= 2, counts
    assert counts["sharp"][1] > 10, counts            # the control chatters


def test_smooth_force_is_close_to_the_patch_one():
    """The smooth maxima change the force by at most 5 mN where it crosses zero and eps^2 / 4F
    elsewhere (derive/contact.py), plus the touchdown's viscous term: measured 0.37 N at the heel
    strike, far below force-plate noise."""
    patch = channel(run("tangent")[1], "contact_force_N")
    smooth = channel(run("smooth")[1], "contact_force_N")
    diff = np.abs(smooth - patch)
    assert np.max(diff) < 1e-3 * np.max(patch), f"{np.max(diff):.3g} N"
    assert np.max(np.abs(channel(run("smooth")[1], "eq6_residual_Nm"))) < 1e-8


@pytest.mark.parametrize("name", [*FITTED, "m_p"])
def test_smooth_sensitivities_match_central_differences(name):
    lib, v, stages, dt, _, _ = walk()
    p, Y, dY = run("smooth", sens=True)
    i_force = lib.manifest.outputs.index("contact_force_N")
    exact = dY[:, i_force, lib.manifest.sensitivity_parameters.index(name)]
    i = lib.manifest.parameters.index(name)
    h = 1e-6 * p[i]
    x0 = simulation.initial_state(v["v0"])
    forces = []
    for sign in (1, -1):
        q = p.copy()
        q[i] += sign * h
        forces.append(channel(lib.run(x0, q, stages, dt, simulation.BOUND, "smooth")[1], "contact_force_N"))
    fd = (forces[0] - forces[1]) / (2 * h)
    assert np.max(np.abs(exact - fd)) < 1e-5 * np.max(np.abs(fd))


@pytest.mark.parametrize("name", FITTED)
def test_no_gradient_jump_at_the_arc_switch(name):
    """Step-to-step change of p dF/dp (central differences, relative step 1e-5) within 10 ms of the
    roll onto the toe arc, relative to its largest value: below 2 % with the patch contact, and at
    least 5 times that with the sharp switch (the control)."""
    lib, v, stages, dt, n, theta_ref = walk()
    near = np.abs(np.arange(n) - np.argmax(channel(run("tangent")[1], "active") == 3)) * dt < 0.01
    jumps = {}
    for mode in ("tangent", "sharp"):
        p = simulation.parameter_vector(v, theta_ref, lib, mode)
        i = lib.manifest.parameters.index(name)
        forces = []
        for sign in (1, -1):
            q = p.copy()
            q[i] *= 1 + sign * 1e-5
            forces.append(channel(lib.run(simulation.initial_state(v["v0"]), q, stages, dt, simulation.BOUND,
                                          mode)[1], "contact_force_N"))
        g = (forces[0] - forces[1]) / 2e-5
        jumps[mode] = float(np.max(np.abs(np.diff(g))[near[:-1]]) / np.max(np.abs(g)))
    assert jumps["tangent"] < 0.02, jumps
    assert jumps["sharp"] > 5 * jumps["tangent"], jumps
