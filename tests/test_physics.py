"""Physics of the compiled model: RK4's order, energy conservation without damping, static balance,
and the restitution of the hysteresis contact laws."""
from __future__ import annotations

import numpy as np
import pytest
import reference as ref

G_PRESET = 9.81


def constant_stages(n, w, theta1):
    return np.tile([w, theta1, w, theta1, w, theta1], (n, 1)).astype(float)


def with_h_ref(lib, p, theta):
    """p with H_ref the ankle height at the foot angle theta (Delta q2 = 0 there)."""
    q = ref.with_values(p, H_ref=0.0)
    q[ref.IDX["H_ref"]] = float(lib.evaluate("geometry_tangent", theta, q)[5][0, 0])
    return q


# ----------------------------------------------------------------------------------------------
# RK4 order
# ----------------------------------------------------------------------------------------------

# the smooth sub-case: full constant mass, constant leg angle on the mid-foot arc, damping, the foot
# pressed 2 mm into the ground and moving (the contact stays closed: F_C 300-2800 N)
W_SMOOTH, THETA1_SMOOTH, T_SMOOTH = 1.0, 0.05, 2e-3
X0_SMOOTH = np.array([2.0e-3, 2.2e-2, 0.05, 0.0])


def smooth_parameters(lib, walk):
    return with_h_ref(lib, ref.with_values(walk.p, zeta=0.73), THETA1_SMOOTH)


def compiled_end(lib, p, dt):
    n = int(round(T_SMOOTH / dt))
    X, Y, done = lib.run(X0_SMOOTH, p, constant_stages(n, W_SMOOTH, THETA1_SMOOTH), dt, 10.0)
    assert done == n
    assert Y[:, 7].min() > 100.0          # in contact throughout
    assert np.all(Y[:, 10] == 2)          # on the mid-foot arc throughout
    return X[-1]


def orders(ends, reference):
    """Observed order per component from the ends at dt, dt/2, dt/4 against the reference."""
    err = np.abs(np.array(ends) - reference)
    return np.log2(err[:-1] / err[1:]), err


def test_rk4_is_fourth_order_with_eq6_solved_exactly(lib, walk, symbolic):
    """Classical RK4 over the SymPy rhs with Eq. 6 solved to convergence at every stage: the smooth
    sub-case is smooth, every state component converges with order 4 (within 0.2) at the preset's
    dt = 1e-4 s. The order from the differences of the ends at dt, dt/2, dt/4, dt/8 (an error
    C dt^p makes |x(dt) - x(dt/2)| / |x(dt/2) - x(dt/4)| = 2^p; measured 4.01-4.09, as against
    dt/16 as the reference: 4.02-4.09, with no reference's own error in them). A wrong RK4 fails:
    weights (1, 3, 1, 1) / 6 give orders 2.0-2.2; (1, 2.001, 1.999, 1) / 6 2.3-3.8; the last stage
    at 0.9 dt, or the third at 0.55 dt, 0.9-1.1. The four integrations run side by side as rows."""
    sym = symbolic("tangent")
    dts = 1e-4 / np.array([1.0, 2.0, 4.0, 8.0])
    n = np.round(T_SMOOTH / dts).astype(int)
    P = np.tile(smooth_parameters(lib, walk), (len(dts), 1))
    U = np.tile([W_SMOOTH, THETA1_SMOOTH], (len(dts), 1))

    def solve(x, t):
        for _ in range(8):
            residual, slope = sym.newton(*x.T, *U.T, t, *P.T)      # Eq. 6 and its derivative, one call
            step = residual / slope
            t = t - step
            if np.abs(step).max() < 1e-16:
                break
        return t

    x, t = np.tile(X0_SMOOTH, (len(dts), 1)), np.zeros(len(dts))
    h = dts[:, None]
    for k in range(n.max()):
        t = solve(x, t)
        k1 = sym.rhs(x, U, t, P)
        t = solve(x + h / 2 * k1, t)
        k2 = sym.rhs(x + h / 2 * k1, U, t, P)
        t = solve(x + h / 2 * k2, t)
        k3 = sym.rhs(x + h / 2 * k2, U, t, P)
        t = solve(x + h * k3, t)
        k4 = sym.rhs(x + h * k3, U, t, P)
        x = np.where((k < n)[:, None], x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), x)
    differences = np.abs(np.diff(x, axis=0))
    o = np.log2(differences[:-1] / differences[1:])
    print(f"\nRK4 with exact Eq. 6, dt = 1e-4/1,2,4,8: differences of successive ends {differences.tolist()}, "
          f"orders per component {o.round(3).tolist()}")
    assert np.all(np.abs(o - 4) < 0.2), o


def test_compiled_rk4_order_where_its_own_error_dominates(lib, walk):
    """The compiled runner at dt = 4e-4, 2e-4, 1e-4 s against 1.25e-5 s: the error (each component
    relative to its largest value) falls with order 4 (within 0.2)."""
    p = smooth_parameters(lib, walk)
    dt = 4e-4
    ends = [compiled_end(lib, p, dt / k) for k in (1, 2, 4)]
    reference = compiled_end(lib, p, dt / 32)
    scale = np.abs(reference) + np.abs(X0_SMOOTH)
    err = (np.abs(np.array(ends) - reference) / scale).max(axis=1)
    o = np.log2(err[:-1] / err[1:])
    print(f"\ncompiled RK4, dt = 4e-4/1,2,4: max relative errors {err.tolist()}, observed orders {o.round(3).tolist()}")
    assert np.all(np.abs(o - 4) < 0.2), o


def test_compiled_rk4_is_fourth_order_below_the_preset_step(lib, walk):
    """The compiled runner at dt = 5e-5 s (dt, dt/2, dt/4 against dt/32), per component: order 4
    within 0.2 (measured 4.005-4.043; at 2.5e-5 s 4.006-4.087).

    Not at the preset's dt = 1e-4 s: there the orders of (q1, q3, u1, u3) are [3.88, 3.67, 4.00,
    4.65] (dt -> dt/2), then [4.02, 4.01, 4.02, 4.04] (dt/2 -> dt/4). The single Newton step per RK4
    stage (codegen.WARM_NEWTON_STEPS = (1, 1, 1, 1), from guesses with an O(dt^2) error) leaves an
    error that at 1e-4 s is comparable to RK4's own and falls off faster than dt^4: the compiled
    errors at 1e-4 s are 1.63e-9 m in q1 and 1.44e-8 m/s in u3 where RK4 with Eq. 6 solved exactly
    (test_rk4_is_fourth_order_with_eq6_solved_exactly) has 1.82e-9 and 9.7e-9; at 5e-5 s the two
    agree within 0.5 % (1.107e-10 vs 1.108e-10, 5.71e-10 vs 5.69e-10). Where RK4's error dominates
    (4e-4 to 1e-4 s, test_compiled_rk4_order_where_its_own_error_dominates) the order is 4 too."""
    p = smooth_parameters(lib, walk)
    dt = 5e-5
    o, err = orders([compiled_end(lib, p, dt / k) for k in (1, 2, 4)], compiled_end(lib, p, dt / 32))
    o1, _ = orders([compiled_end(lib, p, 1e-4 / k) for k in (1, 2, 4)], compiled_end(lib, p, 1e-4 / 32))
    print(f"\ncompiled RK4, dt = 5e-5/1,2,4: errors {err.tolist()}, orders per component {o.round(3).tolist()}; "
          f"at dt = 1e-4/1,2,4: {o1.round(3).tolist()}")
    assert np.all(np.abs(o - 4) < 0.2), o


# ----------------------------------------------------------------------------------------------
# energy
# ----------------------------------------------------------------------------------------------

def undamped_concentric(lib, walk):
    """zeta = 0, viscous law (no damping at all), the concentric sole of radius 0.075 m: e = 0, so
    theta2 = 0 and Delta q2 = 0 (H_ref = 0.075 m)."""
    p = ref.with_values(walk.p, zeta=0.0, law=0.0, **ref.concentric_sole(0.075))
    return with_h_ref(lib, p, 0.3)


def equilibrium_energy(p, w):
    m_p, M, g, K_T = (ref.get(p, k) for k in ("m_p", "M_max", "g", "K_T"))
    M = float(ref.effective_mass(w, p))
    d = ((M + m_p) * g / ref.hertz_K(ref.get(p, "arc1_R"), p)) ** (2 / 3)
    X = np.array([[d, d + M * g / K_T, 0.0, 0.0]])
    return float(ref.energy(X, w, p)[0]), X[0]


@pytest.mark.parametrize("start", ["heel-strike", "in-contact"])
def test_energy_is_conserved_without_damping(lib, walk, start):
    """Kinetic + gravity + ankle spring 1/2 K_T (q3 - q2)^2 + Hertz 2/5 K_H delta^(5/2) over a
    stance (0.75 s at the preset's dt, the walk's leg angle, constant mass M = M_max): the drift
    stays below 1e-6 of the energy above the static equilibrium. From heel strike the foot bounces
    (the contact opens and closes again); in contact it oscillates about the equilibrium (started
    with both masses moving at 0.1 m/s). RK4's own energy error is ~(omega dt)^6 / 72 per step for
    a mode of frequency omega: 1.5e-10 per step, 1e-6 per stance for the foot's ~470 rad/s mode
    (foot on K_T and the contact) if that mode carried all the energy."""
    p = undamped_concentric(lib, walk)
    assert ref.get(p, "H_ref") == pytest.approx(0.075, abs=1e-15)
    w, dt = 1.0, walk.dt
    n = int(round(0.75 / dt))
    theta = np.linspace(walk.values["theta1_start"], walk.values["theta1_end"], n + 1)
    stages = np.stack([np.full(n, w), theta[:-1], np.full(n, w), 0.5 * (theta[:-1] + theta[1:]),
                       np.full(n, w), theta[1:]], axis=1)
    E_eq, X_eq = equilibrium_energy(p, w)
    if start == "heel-strike":
        x0 = walk.x0
    else:
        x0 = X_eq + np.array([0.0, 0.0, 0.1, 0.1])
    X, Y, done = lib.run(x0, p, stages, dt, 10.0)
    assert done == n
    names = lib.manifest.outputs
    # e = x cos(theta) - y sin(theta) = -R sin cos + R cos sin: zero but for rounding
    assert np.abs(Y[:, names.index("theta2_rad")]).max() <= 1e-16
    assert np.abs(Y[:, names.index("delta_q2_m")]).max() <= 1e-15
    assert np.abs(Y[:, names.index("lever_arm_m")]).max() <= 1e-17
    E = ref.energy(X, w, p)
    drift = np.abs(E - E[0]).max() / (E[0] - E_eq)
    opened = bool(X[:, 0].min() < 0)
    print(f"\nenergy drift ({start}, contact opened: {opened}): {drift:.2e} of E0 - E_eq = {E[0] - E_eq:.4g} J")
    assert drift < 1e-6
    assert opened == (start == "heel-strike")


# ----------------------------------------------------------------------------------------------
# static balance
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("theta1", [0.0, 0.25, -0.3])
def test_contact_force_settles_to_the_weight(lib, walk, theta1):
    """Constant mass M = M_max, fixed leg angle, damping zeta = 0.7: after 12 s the contact force is
    (M + m_p) g within 1e-6, the ankle spring carries M g, and Eq. 6 holds."""
    p = with_h_ref(lib, ref.with_values(walk.p, zeta=0.7), theta1)
    dt, T = 2e-4, 12.0
    n = int(round(T / dt))
    X, Y, done = lib.run(walk.x0, p, constant_stages(n, 1.0, theta1), dt, 10.0)
    assert done == n
    names = lib.manifest.outputs
    y = dict(zip(names, Y[-1]))
    M, m_p, g = ref.get(p, "M_max"), ref.get(p, "m_p"), ref.get(p, "g")
    weight = (M + m_p) * g
    err = abs(y["contact_force_N"] - weight) / weight
    print(f"\nsettled at theta1 = {theta1}: |F_C - (M + m_p) g| / (M + m_p) g = {err:.1e}, theta2 = {y['theta2_rad']:.4f}")
    assert err < 1e-6
    assert ref.get(p, "K_T") * (y["q3_m"] - y["q2_m"]) == pytest.approx(M * g, rel=1e-6)
    assert abs(y["u1_m_s"]) < 1e-6 and abs(y["u3_m_s"]) < 1e-6
    assert ref.get(p, "K_theta") * y["theta2_rad"] == pytest.approx(y["contact_force_N"] * y["lever_arm_m"], rel=1e-9)


# ----------------------------------------------------------------------------------------------
# restitution of the hysteresis laws
# ----------------------------------------------------------------------------------------------

RESTITUTION = np.array([0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.99])
LAWS = {1: "hunt-crossley", 2: "lankarani-nikravesh", 3: "flores"}


@pytest.fixture(scope="module")
def drops(lib, walk):
    """A sphere (m = 2 kg, R = 0.04 m, the preset's E) dropped onto the ground, m x'' = -F_C(x, x')
    with the generated contact_force, entering at v_impact (0.1 and 1 m/s) for every law and
    restitution; RK4 with 2000 steps per Hertz contact time. Returns exit / entry velocity,
    indexed [law, v_impact, restitution]."""
    m, R = 2.0, 0.04
    rows = [(law, v, e) for law in LAWS for v in (0.1, 1.0) for e in RESTITUTION]
    P = np.tile(walk.p, (len(rows), 1))
    for k, name in enumerate(("law", "v_impact", "restitution")):
        P[:, ref.IDX[name]] = [r[k] for r in rows]
    v0 = P[:, ref.IDX["v_impact"]]
    K = ref.hertz_K(R, walk.p)
    t_hertz = 2.94 * (1.25 * m / (K * np.sqrt(v0))) ** 0.4        # elastic Hertz contact time
    dt = t_hertz / 2000
    radius = np.full(len(rows), R)

    def acc(x, v):
        return -lib.evaluate("contact_force", x, v, radius, P)[0].ravel() / m

    x, v = np.zeros(len(rows)), v0.copy()
    exit_v = np.full(len(rows), np.nan)
    for _ in range(4 * 2000):
        a1 = acc(x, v)
        a2 = acc(x + dt / 2 * v, v + dt / 2 * a1)
        a3 = acc(x + dt / 2 * (v + dt / 2 * a1), v + dt / 2 * a2)
        a4 = acc(x + dt * (v + dt / 2 * a2), v + dt * a3)
        xn = x + dt / 6 * (v + 2 * (v + dt / 2 * a1) + 2 * (v + dt / 2 * a2) + (v + dt * a3))
        vn = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        left = (x > 0) & (xn <= 0) & np.isnan(exit_v)
        exit_v[left] = (vn * x - v * xn)[left] / (x - xn)[left]    # velocity where x crosses 0
        x, v = xn, vn
        if not np.isnan(exit_v).any():
            break
    assert not np.isnan(exit_v).any()
    return (-exit_v / v0).reshape(len(LAWS), 2, len(RESTITUTION))


def test_restitution_of_the_hysteresis_laws(drops):
    """Exit over entry velocity against the restitution each law was given. Literature (Flores et al.
    2011, Nonlinear Dyn. 63: Hunt-Crossley's 3(1-e)/2 and Lankarani-Nikravesh's 3(1-e^2)/4 hold for
    e near 1; Flores's 8(1-e)/(5e) over the whole range, for soft materials); measured here:
    HC 0.58 / 0.66 / 0.77 / 0.83 / 0.909 / 0.952 / 0.990, LN 0.68 / 0.73 / 0.80 / 0.85 / 0.913 /
    0.954 / 0.990, Flores 0.256 / 0.470 / 0.683 / 0.789 / 0.894 / 0.947 / 0.989 for e = 0.3 / 0.5 /
    0.7 / 0.8 / 0.9 / 0.95 / 0.99. Tolerances set from these: Flores within 0.05 everywhere (within
    0.01 for e >= 0.9), LN within 0.05 for e >= 0.8 and 0.015 for e >= 0.9, HC within 0.035 for
    e >= 0.8, 0.01 for e >= 0.9 and 0.003 for e >= 0.95."""
    got = drops
    # the restitution of these laws does not depend on the impact velocity (they scale with it)
    np.testing.assert_allclose(got[:, 0], got[:, 1], rtol=1e-6)
    got = got[:, 0]
    print("\nrestitution given: " + " ".join(f"{e:.2f}" for e in RESTITUTION))
    for i, name in enumerate(LAWS.values()):
        print(f"{name:>20}: " + " ".join(f"{v:.3f}" for v in got[i]))
    err = np.abs(got - RESTITUTION)
    e = RESTITUTION
    hc, ln, fl = err
    assert np.all(fl <= 0.05) and np.all(fl[e >= 0.9] <= 0.01)
    assert np.all(ln[e >= 0.8] <= 0.05) and np.all(ln[e >= 0.9] <= 0.015)
    assert np.all(hc[e >= 0.8] <= 0.035) and np.all(hc[e >= 0.9] <= 0.01) and np.all(hc[e >= 0.95] <= 0.003)
    # every law: the restitution grows with the given one and tends to it as e -> 1
    assert np.all(np.diff(got, axis=1) > 0)
    assert np.all(np.abs(got[:, -1] - 0.99) <= 0.002)
    # the known shapes: HC and LN lose too little energy at low e, Flores slightly too much
    assert np.all(got[0, e < 0.9] > e[e < 0.9]) and np.all(got[1, e < 0.9] > e[e < 0.9])
    assert np.all(got[2] < e)


def test_hysteresis_damping_adds_on_compression_and_relieves_on_restitution(lib, walk):
    """F_C = K_H delta^(3/2) (1 + chi ddelta / v_impact) >= 0: above Hertz while the penetration
    grows, below it while it shrinks, never pulling; the viscous law adds c_H ddelta."""
    def cf(delta, ddelta, R, p):
        return float(lib.evaluate("contact_force", delta, ddelta, R, p)[0][0, 0])

    R, d = 0.05, 2e-3
    for law in (1, 2, 3):
        p = ref.with_values(walk.p, law=float(law), restitution=0.5, v_impact=0.2)
        hertz = (cf(d, 0.0, R, p))
        assert hertz == pytest.approx(float(ref.hertz_K(R, p)) * d**1.5, rel=1e-13)
        assert (cf(d, 0.1, R, p)) > hertz > (cf(d, -0.05, R, p)) >= 0.0
        assert (cf(d, -10.0, R, p)) == 0.0
        assert (cf(-1e-3, 1.0, R, p)) == 0.0
    p = ref.with_values(walk.p, law=0.0)
    c_H = 2 * walk.values["zeta"] * np.sqrt(walk.values["m_p"] * 1.5 * float(ref.hertz_K(R, p))) * d**0.25
    assert (cf(d, 0.1, R, p)) - (cf(d, 0.0, R, p)) == pytest.approx(c_H * 0.1, rel=1e-5)


@pytest.mark.parametrize("overrides", [["law=flores", "v0=0"], ["law=hunt-crossley", "v_impact=0"],
                                       ["law=lankarani-nikravesh", "v_impact=-0.1"]],
                         ids=["v0=0", "v_impact=0", "v_impact<0"])
def test_hysteresis_laws_refuse_a_non_positive_impact_velocity(overrides):
    """The hysteresis laws divide by v_impact (which defaults to the case's v0): footsim/model/params.py
    refuses a non-positive one (v_impact is POSITIVE; v0 must be positive for these laws when
    v_impact is not given). Accepted, v_impact = 0 would make F_C infinite while the penetration
    grows, and v_impact = -0.1 would reverse the damping (the contact pumping energy in)."""
    from footsim.errors import InputError
    from footsim.model import params
    with pytest.raises(InputError, match="v_impact|v0"):
        params.load(overrides=overrides)
