"""Sole geometry: the tangent contact point, the lever arm e, the rolling drop Delta q2 (exact and the
paper's incremental Eq. 12), the sphere discretization's convergence, and check_sole."""
from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref
import sympy as sp

from derive import sole
from derive.parameters import NAMES
from footsim.model import params, simulation
from footsim.model import sole as sole_checks


def sole_range(p, margin=1e-9):
    """Foot angles theta for which the ground normal lies within the sole's normals."""
    A = ref.arcs(p)
    return -math.pi / 2 - A[2, 4] + margin, -math.pi / 2 - A[0, 3] - margin


def soles(walk):
    """The preset's sole and three random tangent-continuous ones near it."""
    rng = np.random.default_rng(3)
    return [walk.p] + [ref.random_parameters(rng, walk.p, "tangent") for _ in range(3)]


def geometry(lib, mode, theta, p):
    """geometry_MODE at many theta: columns x_c, y_c, R, active, e, ankle_height, delta_q2."""
    return np.hstack(lib.evaluate(f"geometry_{mode}", np.asarray(theta)[:, None], p))


# ----------------------------------------------------------------------------------------------
# the tangent point
# ----------------------------------------------------------------------------------------------

def test_contact_point_is_the_lowest_point_of_the_sole(lib, walk):
    per_arc = 20001
    worst_h, worst_x = 0.0, 0.0
    for p in soles(walk):
        pts, phis = ref.sample_sole(p, per_arc)
        A = ref.arcs(p)
        dphi = float(np.max((A[:, 4] - A[:, 3]) / (per_arc - 1)))
        Rmax = float(A[:, 2].max())
        lo, hi = sole_range(p)
        theta = np.linspace(lo, hi, 801)
        g = geometry(lib, "tangent", theta, p)
        for k, th in enumerate(theta):
            gx, gy = ref.rotate(pts[:, 0], pts[:, 1], th)
            j = int(np.argmin(gy))
            hc = ref.rotate(g[k, 0], g[k, 1], th)[1]                # contact height below the ankle
            # the tangent point is at or below every sample, and at most the sampling sag above the lowest
            assert hc <= gy[j] + 1e-13
            assert gy[j] - hc <= Rmax * dphi**2 / 8 + 1e-13
            d = math.hypot(g[k, 0] - pts[j, 0], g[k, 1] - pts[j, 1])
            assert d <= Rmax * dphi + 1e-12
            worst_h, worst_x = max(worst_h, gy[j] - hc), max(worst_x, d)
            # its normal is the ground's: it lies on an arc, with the active arc's centre and radius
            i = int(g[k, 3]) - 1
            cx, cy, R = A[i, :3]
            assert abs(math.hypot(g[k, 0] - cx, g[k, 1] - cy) - R) <= 1e-14
            assert A[i, 3] - 1e-12 <= -math.pi / 2 - th <= A[i, 4] + 1e-12
            assert g[k, 2] == R
    print(f"\nlowest sample vs tangent point: height {worst_h:.1e} m, position {worst_x:.1e} m "
          f"(samples every {dphi:.1e} rad)")


def test_lever_arm_is_the_horizontal_ankle_to_contact_distance(lib, walk):
    for p in soles(walk):
        lo, hi = sole_range(p)
        theta = np.linspace(lo, hi, 2001)
        for mode, n in (("tangent", 0), ("spheres", 5)):
            q = ref.with_values(p, n_spheres=n)
            g = geometry(lib, mode, theta, q)
            x_ground, y_ground = ref.rotate(g[:, 0], g[:, 1], theta)   # foot frame -> ground frame
            np.testing.assert_allclose(g[:, 4], x_ground, rtol=0, atol=1e-15)
            np.testing.assert_allclose(g[:, 5], -y_ground, rtol=0, atol=1e-15)
            # Eq. 7 as printed: e = (x_c - y_c tan theta) cos theta
            np.testing.assert_allclose(g[:, 4], (g[:, 0] - g[:, 1] * np.tan(theta)) * np.cos(theta), atol=1e-14)
        # the independently computed tangent point
        x, y, R, idx = ref.tangent_contact(theta, p)
        g = geometry(lib, "tangent", theta, p)
        np.testing.assert_allclose(g[:, :4], np.stack([x, y, R, idx], axis=1), rtol=0, atol=1e-15)


def test_lever_arm_at_the_neutral_angles(lib, walk):
    """e is forward-positive. The tangent point lies straight below its arc's centre, so e is the
    ground-frame horizontal position of the active arc's centre; at theta = 0 on the mid-foot arc it
    is the x of that arc's lowest point, and the ankle height is R - c_y."""
    p = walk.p
    A = ref.arcs(p)
    g = geometry(lib, "tangent", np.array([0.0]), p)
    assert g[0, 3] == 2
    assert g[0, 4] == pytest.approx(A[1, 0], abs=1e-15)
    assert g[0, 5] == pytest.approx(A[1, 2] - A[1, 1], abs=1e-15)
    lo, hi = sole_range(p)
    theta = np.linspace(lo, hi, 1001)
    g = geometry(lib, "tangent", theta, p)
    c = A[g[:, 3].astype(int) - 1]
    np.testing.assert_allclose(g[:, 4], ref.rotate(c[:, 0], c[:, 1], theta)[0], rtol=0, atol=1e-15)


def test_derivative_of_delta_q2_is_the_lever_arm(lib, walk, symbolic):
    h = 1e-6
    for p in soles(walk):
        lo, hi = sole_range(p, margin=1e-3)
        theta = np.linspace(lo, hi, 1001)
        for mode, n in (("tangent", 0), ("spheres", 4)):
            q = ref.with_values(p, n_spheres=n)
            gp, gm, g = (geometry(lib, mode, theta + d, q) for d in (h, -h, 0.0))
            fd = (gp[:, 6] - gm[:, 6]) / (2 * h)
            same = (gp[:, 3] == g[:, 3]) & (gm[:, 3] == g[:, 3])   # no change of sphere within +-h
            # central difference: truncation h^2 |e''| / 6 < 1e-13, rounding eps H / h ~ 2e-11
            np.testing.assert_allclose(fd[same], g[same, 4], rtol=0, atol=1e-9)
            assert same.mean() > 0.95
    # and symbolically: d(Delta q2)/d(theta) - e vanishes on every arc
    th = sp.Symbol("theta", real=True)
    c = sole.contact(th, "tangent")
    diff = sp.diff(sole.delta_q2(th, c), th) - sole.lever_arm(c, th)
    f = sp.lambdify([th, *[sp.Symbol(nm, real=True) for nm in NAMES]], diff, modules="numpy")
    for p in soles(walk):
        lo, hi = sole_range(p)
        theta = np.linspace(lo, hi, 501)
        assert np.abs(f(theta, *p)).max() <= 1e-15


def test_incremental_delta_q2_agrees_with_the_exact_one_to_first_order(lib, walk):
    """Eq. 12 turns the foot about the contact point, which ignores that the contact point moves as
    the sole rolls: it agrees with the exact Delta q2(theta + dtheta) - Delta q2(theta) to first order.
    The error is R dtheta^2 / 2 (R of the active arc): y - y' = e sin(dtheta) + H (1 - cos(dtheta)),
    exact = e dtheta + (H - R) dtheta^2 / 2 + O(dtheta^3)."""
    th, dth = sp.symbols("theta dtheta", real=True)
    pars = [sp.Symbol(nm, real=True) for nm in NAMES]
    incr = sp.lambdify([th, dth, *pars], sole.delta_q2_increment(th, dth, "tangent"), modules="numpy")
    p = walk.p
    lo, hi = sole_range(p, margin=0.02)
    theta = np.linspace(lo, hi, 997)
    g0 = geometry(lib, "tangent", theta, p)
    ratios = []
    for sign in (1.0, -1.0):
        r = []
        for d in (1e-2, 1e-3, 1e-4):
            dtheta = sign * d
            g1 = geometry(lib, "tangent", theta + dtheta, p)
            exact = g1[:, 6] - g0[:, 6]
            inc = incr(theta, dtheta, *p)
            err = np.abs(inc - exact)
            r.append(err.max() / d)
            same_arc = g1[:, 3] == g0[:, 3]
            if d <= 1e-3:
                np.testing.assert_allclose(err[same_arc] / d**2, g0[same_arc, 2] / 2, rtol=2e-2)
        ratios.append(r)
        assert 7 < r[0] / r[1] < 13 and 7 < r[1] / r[2] < 13, r
    print("\nmax |Eq. 12 - exact| / dtheta at dtheta = 1e-2, 1e-3, 1e-4 (+, -): "
          + "; ".join(", ".join(f"{v:.2e}" for v in r) for r in ratios))


# ----------------------------------------------------------------------------------------------
# spheres
# ----------------------------------------------------------------------------------------------

SPHERES = (4, 16, 64, 256)


def test_sphere_geometry_converges_to_the_tangent_point(lib, walk):
    """Ankle height error ~ R (span / 2n)^2 / 2 (the sampled point is above the lowest one), lever
    arm error ~ R span / 2n (next to a junction, of both arcs)."""
    out = []
    for p in soles(walk):
        lo, hi = sole_range(p)
        theta = np.linspace(lo, hi, 4001)
        gt = geometry(lib, "tangent", theta, p)
        A = ref.arcs(p)
        errs = []
        for n in SPHERES:
            gs = geometry(lib, "spheres", theta, ref.with_values(p, n_spheres=n))
            dH, de = gt[:, 5] - gs[:, 5], np.abs(gs[:, 4] - gt[:, 4])
            assert dH.min() >= -1e-15              # a sampled point is never below the tangent point
            half = (A[:, 4] - A[:, 3]) / (2 * n)
            assert dH.max() <= np.max(A[:, 2] * (1 - np.cos(half))) + 1e-15
            # within half a sphere spacing of the tangent point; next to a junction the lowest
            # sphere may lie on the neighbouring arc, within half of its own spacing of the junction
            reach = A[:, 2] * np.sin(half)
            assert de.max() <= np.max(reach[:-1] + reach[1:]) + 1e-15
            errs.append((dH.max(), de.max()))
        errs = np.array(errs)
        order = np.log(errs[:-1] / errs[1:]) / np.log(4)
        assert np.all(np.abs(order[:, 0] - 2) < 0.2), order
        assert np.all(np.abs(order[:, 1] - 1) < 0.2), order
        out.append(errs)
    print("\nsphere geometry, preset sole: n, max ankle-height error [m], max lever-arm error [m]: "
          + "; ".join(f"{n}: {h:.2e}, {e:.2e}" for n, (h, e) in zip(SPHERES, out[0])))


@pytest.fixture(scope="module")
def walks(lib, preset):
    """The preset walk in tangent mode and in sphere mode with n = 4, 16, 64, 256."""
    out = {}
    for n in (0, *SPHERES):
        out[n] = simulation.simulate("walk", dict(preset, n_spheres=float(n)), lib).summary
    return out


def test_sphere_walk_converges_to_the_tangent_walk(walks):
    t = walks[0]
    metrics = {
        "peak force [N]": lambda s: s["peak_contact_force_N"],
        "theta2 range [deg]": lambda s: s["theta2_max_deg"] - s["theta2_min_deg"],
        "theta2 max [deg]": lambda s: s["theta2_max_deg"],
        "body displacement [mm]": lambda s: s["body_displacement_peak_mm"],
        "foot displacement [mm]": lambda s: s["foot_displacement_peak_mm"],
    }
    lines = []
    for name, f in metrics.items():
        ref_v = f(t)
        err = np.array([abs(f(walks[n]) - ref_v) for n in SPHERES])
        lines.append(f"{name}: tangent {ref_v:.4g}; |spheres - tangent| at n = 4..256: "
                     + ", ".join(f"{e:.3g}" for e in err))
        floor = 1e-3 * abs(ref_v)
        # monotonically-ish: never more than 1.5x the error before (or below 0.1 %), and 10x smaller at 256
        assert np.all(err[1:] <= 1.5 * err[:-1] + floor), (name, err)
        assert err[-1] <= max(err[0] / 10, floor), (name, err)
        assert err[-1] <= 0.01 * abs(ref_v) + 0.05, (name, err)
    print("\n" + "\n".join(lines))


# Found with random parameters near the preset's (reference.random_parameters); written out so that
# the case does not move with the preset. Only K_theta (half the preset's 738) and zeta (the
# pre-calibration 0.1) differ from the preset of commit 828b8c3.
SPHERE_ESCAPE = dict(
    m_p=2.0, M_max=54.0, M_min=0.5, g=9.81, E=3.44e6, nu=0.45, E_ground=math.inf, nu_ground=0.3,
    zeta=0.1, restitution=0.8, law=0.0, n_spheres=3.0, K_T=314000.0, K_theta=369.0,
    arc1_cx=-0.0275210009, arc1_cy=-0.020043768, arc1_R=0.04, arc1_phi_a=-2.7925268, arc1_phi_b=-1.9198622,
    arc2_cx=0.0573, arc2_cy=0.213, arc2_R=0.288, arc2_phi_a=-1.9198622, arc2_phi_b=-1.2217305,
    arc3_cx=0.145541191, arc3_cy=-0.0294406982, arc3_R=0.03, arc3_phi_a=-1.2217305, arc3_phi_b=-0.3490659,
    v0=0.172, T=0.75, dt=1e-4, theta1_start=0.3301, theta1_end=-0.3884, impact_velocity_factor=5.0, M_run=54.0,
)


def test_sphere_mode_eq6_newton_does_not_run_away(lib, preset):
    """In sphere mode the lever arm jumps from sphere to sphere, so at ~10 % of the states Eq. 6 has
    no root (test_consistency). The warm Newton step then cannot settle; what is intended: theta2
    stays bounded (within simulation.THETA2_BOUND = 1 rad, so that simulate finishes) and the
    residual left at the jumps is reported (summary eq6_residual_max_Nm, which runners/simulate.py
    warns about above RESIDUAL_WARN).

    SPHERE_ESCAPE (3 spheres per arc) sits at a jump between two spheres from t = 0.34 s, where the
    history alternates; the extrapolated guesses of stages 2 and 4 are limited to +-0.2 rad of the
    first stage's solution (derive.codegen.MAX_EXTRAPOLATION), every Newton step to +-0.05 rad, so
    theta2 stays bounded (it ran away to 4.8e3 rad before that limit existed). The same with 4
    spheres and E doubled; the tangent mode with the same parameters stays within 10 deg."""
    from footsim.errors import DivergenceError
    values = {**preset, **SPHERE_ESCAPE}
    if "rolling" in values:
        values["rolling"] = 0.0              # exact
    tangent = simulation.simulate("walk", dict(values, n_spheres=0.0), lib).summary
    assert max(abs(tangent["theta2_max_deg"]), abs(tangent["theta2_min_deg"])) < 10
    theta2 = lib.manifest.outputs.index("theta2_rad")
    residual = lib.manifest.outputs.index("eq6_residual_Nm")
    found, summaries = {}, {}
    for n, E in ((3, values["E"]), (4, 2 * values["E"])):
        v, inp = simulation.case_setup("walk", dict(values, n_spheres=float(n), E=E))
        steps = simulation.steps(v)
        p = simulation.parameter_vector(v, float(inp.theta1[0]), lib)
        x0 = np.array([0.0, 0.0, v["v0"], v["v0"]])
        _, Y, done = lib.run(x0, p, inp.stages(v["dt"], steps), v["dt"], simulation.BOUND, "spheres")
        th = np.abs(Y[:done, theta2])
        first = int(np.argmax(th > simulation.THETA2_BOUND)) if (th > simulation.THETA2_BOUND).any() else None
        found[n] = dict(steps_done=f"{done}/{steps}", max_theta2_rad=float(th.max()),
                        first_step_beyond_1_rad=None if first is None else first + 1,
                        max_residual_Nm=float(np.abs(Y[:done, residual]).max()))
        try:
            summaries[n] = simulation.simulate("walk", dict(values, n_spheres=float(n), E=E), lib).summary
        except DivergenceError as e:
            summaries[n] = str(e)
    print(f"\nsphere-mode walk (raw run): {found}; simulate: {summaries}; tangent max |theta2| "
          f"{max(abs(tangent['theta2_max_deg']), abs(tangent['theta2_min_deg'])):.3g} deg")
    for n, f in found.items():
        assert f["max_theta2_rad"] <= simulation.THETA2_BOUND, (n, f)
        assert isinstance(summaries[n], dict), summaries[n]
        # the residual left at the jumps is reported
        assert summaries[n]["eq6_residual_max_Nm"] == pytest.approx(f["max_residual_Nm"], rel=1e-12)


# ----------------------------------------------------------------------------------------------
# check_sole
# ----------------------------------------------------------------------------------------------

def sole_values(preset):
    return {k: v for k, v in preset.items() if k.startswith("arc")}


def test_check_sole_accepts_valid_soles(preset, walk):
    assert sole_checks.check_sole(sole_values(preset)) == []
    assert sole_checks.check_sole(ref.concentric_sole()) == []
    for p in soles(walk):
        assert sole_checks.check_sole({k: float(p[ref.IDX[k]]) for k in ref.IDX if k.startswith("arc")}) == []


@pytest.mark.parametrize("change,message", [
    ({"arc3_cx": +1e-3}, "do not meet: gap"),
    ({"arc3_phi_a": +math.radians(5)}, "not tangent-continuous (a kink of 5 deg)"),
    ({"arc1_R": None}, "the radius must be positive"),
    ({"arc2_R": -1.0}, "the radius must be positive"),
], ids=["gap", "kink", "zero-radius", "negative-radius"])
def test_check_sole_refuses(preset, change, message):
    v = sole_values(preset)
    for k, d in change.items():
        if d is None:
            v[k] = 0.0
        elif k.endswith("_R") and d < 0:
            v[k] = -v[k]
        else:
            v[k] += d
    problems = sole_checks.check_sole(v)
    assert any(message in q for q in problems), problems


def test_check_sole_refuses_a_reversed_span(preset):
    v = sole_values(preset)
    v["arc2_phi_a"], v["arc2_phi_b"] = v["arc2_phi_b"], v["arc2_phi_a"]
    problems = sole_checks.check_sole(v)
    assert any("arc2_phi_b must exceed arc2_phi_a" in q for q in problems), problems


def test_params_load_refuses_a_bad_sole():
    from footsim.errors import InputError
    with pytest.raises(InputError, match="sole: arc2_R = 0.0 m: the radius must be positive"):
        params.load(overrides=["arc2_R=0"])
    with pytest.raises(InputError, match="sole: arcs 2 and 3 do not meet"):
        params.load(overrides=["arc3_cy=0.0"])
