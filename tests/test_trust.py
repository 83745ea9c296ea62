"""Identification you can trust (issue 18): the leg angle as an input (fitted per stance, or a
recording's column) and the fixed inputs' uncertainty (body mass, m_p) in the intervals."""
from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import footsim
from footsim.errors import InputError
from footsim.fitting import fixed_inputs, identification, stance_windows
from footsim.fitting.fixed_inputs import NORMAL_975
from footsim.fitting.problem import FitProblem
from footsim.fitting.results import warnings_for
from footsim.fitting.stance_windows import StanceWindow
from footsim.model import params, simulation
from footsim.recordings import readers
from footsim.recordings.recording import Recording

FIT = ["E", "K_T", "K_theta", "zeta"]
TOUCHDOWN_DEG, TOE_OFF_DEG = 8.0, -22.0   # the preset's: 18.9 deg to -22.3 deg


def running(noise: float = 0.005, seed: int = 1, T: float = 0.26, rate: float = 500.0):
    """A running stance of the preset's foot (full weight from touchdown to toe-off) with the leg
    angle turning from 8 to -22 deg: time, force, the other plate (the other foot's stances 50 ms
    before and after, 1 % of body weight noise), the leg angle [rad] and the true values."""
    v = params.load(None)
    v.update(theta1_start=math.radians(TOUCHDOWN_DEG), theta1_end=math.radians(TOE_OFF_DEG))
    rng = np.random.default_rng(seed)
    step = 1.0 / rate
    t = np.arange(int((T + 0.7) / step)) * step
    hs = 0.35 + rng.uniform(0.0, step)
    inside = (t > hs - step / 2) & (t <= hs + T)
    tau = t[inside] - hs
    st = StanceWindow(1, hs, T, np.flatnonzero(inside), tau, np.zeros(tau.size), 1.0, np.array([-0.1, T + 0.1]),
                      np.ones(2), sample_interval_s=step)
    force = np.zeros_like(t)
    force[inside] = FitProblem([st], v, ["E"], nuisance=False, smooth=False).force(np.zeros(1))
    force += noise * float(np.max(force)) * rng.standard_normal(t.size)
    weight = simulation.body_weight(v)
    contra = 0.01 * weight * rng.standard_normal(t.size)
    for start in (hs - 0.05 - 0.2, hs + T + 0.05):   # the other foot's stances, 50 ms of flight between
        inside_other = (t >= start) & (t <= start + 0.2)
        contra[inside_other] += 2.0 * weight * np.sin(np.pi * (t[inside_other] - start) / 0.2)
    theta = np.radians(np.interp(t - hs, [0.0, T], [TOUCHDOWN_DEG, TOE_OFF_DEG]))
    return t, force, contra, theta, v


def _fit(t, force, contra, v, mass, leg_angles, fit_leg):
    values = dict(v)
    if leg_angles is not None:
        values.update(theta1_start=leg_angles[0], theta1_end=leg_angles[1])
    rec = Recording("running", t, force, contra, "force", "contra")
    stances, _ = stance_windows.build(rec, values, mass, "all", len(FIT))
    return identification.identify(stances, values, FIT, scan_points=4, n_starts=1, fit_leg=fit_leg)


def _inside(res, truth) -> dict[str, bool]:
    return {n: res.ci[i].determined and res.ci[i].low <= truth[n] <= res.ci[i].high for i, n in enumerate(res.names)}


def test_the_leg_angle_fitted_per_stance_recovers_a_running_foot():
    """With the preset's leg angle the running stance's stiffnesses are far off and outside their
    intervals; with the leg angle at touchdown and toe-off fitted they are close, inside, and the
    leg angle itself is found."""
    t, force, contra, _, v = running()
    mass = v["M_max"] + v["m_p"]
    truth = {n: v[n] for n in FIT}
    preset = params.load(None)
    assumed = _fit(t, force, contra, v, mass, (preset["theta1_start"], preset["theta1_end"]), False)
    err = {n: assumed.value[i] / truth[n] - 1 for i, n in enumerate(FIT)}
    assert err["E"] > 0.5 and err["K_theta"] < -0.3 and not any(_inside(assumed, truth).values())
    fitted = _fit(t, force, contra, v, mass, (preset["theta1_start"], preset["theta1_end"]), True)
    for i, n in enumerate(FIT):
        assert abs(fitted.value[i] / truth[n] - 1) < 0.15, n
    assert all(_inside(fitted, truth).values())
    td, to = fitted.leg_angle_deg[0]
    h_td, h_to = fitted.leg_angle_ci_deg[0]
    assert abs(td - TOUCHDOWN_DEG) < max(h_td, 1.0) and abs(to - TOE_OFF_DEG) < max(h_to, 1.0)
    assert fitted.leg_angle_json(0)["source"] == "fitted" and assumed.leg_angle_json(0)["source"] == "preset"
    # on an E-K_T ridge (correlation beyond 0.95) a fitted leg angle is named, with the advice to give it
    corr = np.eye(4)
    corr[0, 1] = corr[1, 0] = -0.96
    ridge = [w for w in warnings_for(replace(fitted, correlation=corr)) if "poorly determined: correlation" in w]
    assert len(ridge) == 1 and "the leg angle was fitted" in ridge[0] and "$leg_angle_col" in ridge[0]
    assert not any("the leg angle was fitted" in w
                   for w in warnings_for(replace(fitted, correlation=corr, leg_angle_deg=None)))
    # a running stance with its leg angle fitted says that its intervals may fall short, whatever the correlation
    assert sum("a running stance, and its leg angle was fitted" in w for w in fitted.warnings) == 1
    # a smooth contact law far from the sharp one at the optimum (a chattering contact) is named
    chatter = dict(fitted.smoothing, max_abs_difference_N=126.0, max_difference_pct_of_peak=16.0,
                   where={"time_after_heel_strike_s": 0.022})
    assert fitted.smoothing["max_difference_pct_of_peak"] < 1.0
    assert not any("smooth contact law" in w for w in fitted.warnings)
    assert any("differs from the paper's sharp one by 126 N (16 % of the peak) at 0.022 s" in w
               for w in warnings_for(replace(fitted, smoothing=chatter)))


def _write(path: Path, t, force, contra, theta, unit="deg") -> Path:
    legs = np.degrees(theta) if unit == "deg" else theta
    rows = [f"time,force_R,force_L,leg_{unit}"] + [f"{a:.6f},{b:.4f},{c:.4f},{d:.6f}"
                                                     for a, b, c, d in zip(t, force, contra, legs)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_a_leg_angle_column_is_the_model_input(tmp_path):
    """The recording's leg angle (degrees by its name, or radians by the option) drives the model:
    the stiffnesses come out close to the truth, and identified.json says where the angle came from
    (the body mass known exactly: its uncertainty is another test's subject)."""
    t, force, contra, theta, v = running()
    mass = v["M_max"] + v["m_p"]
    path = _write(tmp_path / "run.csv", t, force, contra, theta)
    ident = footsim.identify(path, fit=FIT, mass=(mass, 0.0), leg_angle_col="leg_deg", out=tmp_path / "o")
    for n in FIT:
        assert abs(ident.values[n] / v[n] - 1) < 0.15, n
        lo, hi = ident.intervals[n]
        assert lo <= v[n] <= hi, n
    report = json.loads((tmp_path / "o" / "identified.json").read_text())
    assert report["leg_angle_source"] == "given column"
    assert report["stances_used"][0]["leg_angle"]["source"] == "given column"
    rad = _write(tmp_path / "rad.csv", t, force, contra, theta, unit="rad")
    assert np.allclose(readers.read_leg_angle(rad, "leg_rad")[1], theta, atol=1e-6)
    with pytest.raises(InputError, match="leg_angle_unit"):   # degrees read as radians
        footsim.identify(path, fit=FIT, mass=mass, leg_angle_col="leg_deg", leg_angle_unit="rad")
    (tmp_path / "bare.csv").write_text(path.read_text().replace("leg_deg", "leg"))
    with pytest.raises(InputError, match="leg_angle_unit"):   # a name without its unit
        footsim.identify(tmp_path / "bare.csv", fit=FIT, mass=mass, leg_angle_col="leg")


def test_a_body_mass_5_percent_high_is_fitted_back_with_a_warning(tmp_path):
    """A body mass given 5 % high (58.8 kg for 56 kg, the default 1 % standard uncertainty): fitted
    with it as a prior, the data place it within 0.5 kg of the truth, a warning says the value given
    may be off, and every interval holds the truth (held fixed, the mass had carried E +398 % and
    K_theta -97 %)."""
    t, force, contra, theta, v = running()
    mass = v["M_max"] + v["m_p"]
    path = _write(tmp_path / "run.csv", t, force, contra, theta)
    ident = footsim.identify(path, fit=FIT, mass=1.05 * mass, leg_angle_col="leg_deg")
    entry = ident.to_dict()["fixed_inputs"]["inputs"]["body_mass"]
    assert entry["value"] == pytest.approx(1.05 * mass) and entry["standard_uncertainty"] == pytest.approx(0.0105 * mass)
    assert entry["estimate"] == pytest.approx(mass, abs=0.5) and entry["pull_sd"] < -fixed_inputs.PULL_SDS
    assert entry["estimate_standard_uncertainty"] < 0.5 * entry["standard_uncertainty"]
    assert any(w.startswith("the body_mass given") and "below it: the value given may be off" in w
               for w in ident.result.warnings)
    for n in FIT:
        ci = ident.intervals[n]
        assert ci is not None and ci[0] <= v[n] <= ci[1], n


def test_a_fitted_inputs_part_is_taken_from_the_joint_covariance_and_widens_nothing():
    """A body mass fitted with its prior (covariance C, its entry j): the estimates' shift per standard
    uncertainty of the value given is C[:, j] / s^2, its part of a squared half-width t^2 C[:, j]^2 / s^2,
    taken out of the noise's share (the joint fit's half-width holds it already), and it adds nothing
    to the intervals' sides."""
    from types import SimpleNamespace
    cov, s2, q = np.array([[4.0, 1.0], [1.0, 1.0]]), 1.0, 2.0
    mass = fixed_inputs.FittedInput("body_mass", 56.0, 0.56, "kg", "given", 1)
    problem = SimpleNamespace(unknowns=SimpleNamespace(n_params=1))
    e = fixed_inputs.effects(problem, np.zeros(2), np.eye(2), [mass], cov=cov, s2=s2, q=q)
    np.testing.assert_allclose(e.per_sd[:, 0], [1.0, 1.0])
    np.testing.assert_allclose(e.low[:, 0], [2.0, 2.0])
    np.testing.assert_allclose(e.sides(), np.zeros((2, 2)))
    half, share = fixed_inputs.shares(q * np.sqrt(np.diag(cov)), e)
    np.testing.assert_allclose(half, [4.0, 2.0])
    np.testing.assert_allclose(share[0], [0.75, 0.25])


def test_the_contribution_table_sums_to_one_and_widens_the_wald_half_width():
    """Per fitted parameter the shares (noise, each fixed input) of the squared half-width sum to
    1, and each side of a Wald interval in its coordinate is the noise's half-width and the input's
    reach on that side in quadrature; an input without uncertainty adds nothing. m_p's effect on a
    running stance is monotone over its range: its reach on each side is where a fit of its own
    (from the estimate, m_p 1.96 standard uncertainties off) puts the estimate, within 2 %."""
    from scipy.optimize import least_squares
    t, force, contra, _, v = running()
    mass = v["M_max"] + v["m_p"]
    rec = Recording("running", t, force, contra, "force", "contra")
    stances, _ = stance_windows.build(rec, v, mass, "all", 2)
    from footsim.fitting.fixed_inputs import FixedInput
    fixed = [FixedInput("m_p", v["m_p"], 0.2, "kg", "given", lambda d: (stances, dict(v, m_p=v["m_p"] + d))),
             FixedInput("g", v["g"], 0.0, "m/s^2", "given", lambda d: (stances, dict(v, g=v["g"] + d)))]
    res = identification.identify(stances, v, ["K_T", "zeta"], scan_points=4, n_starts=1, intervals="wald",
                                  fixed=fixed)
    iv = res.intervals
    half, share = iv.shares(2)
    assert np.allclose(share.sum(axis=1), 1.0) and np.all(share[:, 2] == 0.0) and np.all(share[:, 1] > 0)
    e = iv.fixed_effects
    assert np.all(e.low[:2, 1] == 0.0) and np.all(e.high[:2, 1] == 0.0) and np.all(e.per_sd[:2, 1] == 0.0)
    problem = identification.FitProblem(stances, v, ["K_T", "zeta"])
    ends = []
    for sign in (1.0, -1.0):
        moved = problem.moved(*fixed[0].move(sign * NORMAL_975 * 0.2))
        ends.append(least_squares(moved.residuals, res.z, jac=moved.jacobian, bounds=moved.z_bounds(),
                                  method="trf").x[:2] - res.z[:2])
    assert np.all(np.sign(ends[0]) == -np.sign(ends[1]))
    np.testing.assert_allclose(e.high[:2, 0], np.maximum(*ends), rtol=0.02)
    np.testing.assert_allclose(e.low[:2, 0], -np.minimum(*ends), rtol=0.02)
    for i, c in enumerate(res.ci):
        if c.note is None:   # not cut at a bound
            z_lo, z_hi = (math.log(x / v[res.names[i]]) if res.log[i] else x for x in (c.low, c.high))
            noise = iv.quantile * iv.std_z[i]
            assert res.z[i] - z_lo == pytest.approx(math.hypot(noise, e.low[i, 0]), rel=1e-9)
            assert z_hi - res.z[i] == pytest.approx(math.hypot(noise, e.high[i, 0]), rel=1e-9)
    json_shares = res.fixed_contributions()["by_parameter"]["K_T"]
    assert sum(v for k, v in json_shares.items() if k.startswith("share_")) == pytest.approx(1.0)


def test_a_short_running_stance_is_accepted():
    """Running contacts of 0.15 s are detected (stances down to 0.1 s)."""
    t, force, contra, theta, v = running(T=0.15)
    rec = Recording("short", t, force, contra, "force", "contra")
    stances, _ = stance_windows.build(rec, v, v["M_max"] + v["m_p"], "all", 4)
    assert len(stances) == 1 and abs(stances[0].duration_s - 0.15) < 0.01


def _running_stance(noise: float = 0.005):
    t, force, contra, _, v = running(noise)
    mass = v["M_max"] + v["m_p"]
    (stance,), _ = stance_windows.build(Recording("running", t, force, contra, "force", "contra"), v, mass, "all", 2)
    return stance, v


def test_a_nuisance_at_its_bound_says_what_it_did_to_the_fitted_parameters():
    """The detected heel strike 3 ms late with the shift held within 1 ms: the shift ends at its
    bound, and the warning (and identified.json) names how far each fitted parameter was moved by
    it against the fit with the shift free (linearised: within half of each move of the refit's, and
    the shift within 0.5 ms of the refit's)."""
    from dataclasses import replace
    stance, v = _running_stance()
    late = 0.003
    moved = replace(stance, heel_strike_s=stance.heel_strike_s + late, tau=stance.tau - late,
                    share_time=stance.share_time - late, shift_bound_s=0.001, shift_sd_s=0.0)
    names = ["K_T", "zeta"]
    start = np.zeros(2)
    res = identification.identify([moved], v, names, starts=[start], threads=1, intervals="wald")
    assert res.shift_ms[0] == pytest.approx(-1.0, abs=1e-3)
    (bound,) = [b for b in res.nuisance_bounds if b["nuisance"] == "heel-strike shift"]
    assert bound["side"] == "lower" and bound["free_ms"] < -1.5
    (warning,) = [w for w in res.warnings if "heel-strike shift ended at its lower bound" in w]
    for n in names:
        assert f"{n} by {100 * bound['parameters_moved'][n]:+.1f} %" in warning
    assert any(abs(d) > 1e-3 for d in bound["parameters_moved"].values())
    (record,) = res.to_json()["stances_used"][0]["nuisances_at_bound"]
    assert set(record["parameters_moved_by_the_bound"]) == set(names)
    free = identification.identify([replace(moved, shift_bound_s=0.006)], v, names, starts=[start], threads=1,
                                   intervals="wald")
    assert abs(bound["free_ms"] - free.shift_ms[0]) < 0.5 and not free.nuisance_bounds
    for i, n in enumerate(names):   # the linearised move against the fit with the shift free
        assert bound["parameters_moved"][n] == pytest.approx(res.value[i] / free.value[i] - 1, abs=0.5 *
                                                             abs(bound["parameters_moved"][n]) + 0.005), n


def test_the_other_plates_noise_widens_the_intervals_as_refits_scatter():
    """The other plate's noise (1 % of body weight) is measured on the stance's weight share, its
    effect on K_T and zeta matches the scatter of refits with a further draw of that noise (8 refits:
    the 95 % chi-square band of their root mean square, 0.52-1.48), scales with the noise, and widens
    each Wald half-width in quadrature with the residual noise's."""
    from scipy.optimize import least_squares

    from footsim.fitting.problem import FitProblem
    stance, v = _running_stance()
    (noise,) = [f for f in fixed_inputs.assumed([stance], v, True) if f.name == "other_plate_noise"]
    weight = simulation.body_weight(v)
    assert noise.value == pytest.approx(0.01 * weight, rel=0.15)
    names = ["K_T", "zeta"]
    res = identification.identify([stance], v, names, starts=[np.zeros(2)], threads=1, intervals="wald",
                                  fixed=[noise])
    iv = res.intervals
    effect = iv.fixed_effects.per_sd[:2, 0]
    rng = np.random.default_rng(11)
    shifts = []
    for _ in range(8):
        drawn = FitProblem([fixed_inputs.noisy_share(stance, noise.sd_share[0], rng)], v, names)
        refit = least_squares(drawn.residuals, res.z, jac=drawn.jacobian, bounds=drawn.z_bounds(), method="trf")
        shifts.append(refit.x[:2] - res.z[:2])
    ratio = np.sqrt(np.mean(np.square(shifts), axis=0)) / effect
    assert np.all((0.52 < ratio) & (ratio < 1.48)), ratio
    double = fixed_inputs.PlateNoise(noise.stances, tuple(2 * x for x in noise.sd_share), noise.weight_N)
    problem = FitProblem([stance], v, names)
    twice = fixed_inputs.effects(problem, res.z, problem.jacobian(res.z), [double]).per_sd[:2, 0]
    np.testing.assert_allclose(twice, 2 * effect, rtol=0.1)
    for i, c in enumerate(res.ci):
        if c.note is None:
            z_lo, z_hi = (math.log(x / v[names[i]]) for x in (c.low, c.high))
            assert (z_hi - z_lo) / 2 == pytest.approx(math.hypot(iv.quantile * iv.std_z[i], NORMAL_975 * effect[i]),
                                                      rel=1e-9)
    assert "share_other_plate_noise" in res.fixed_contributions()["by_parameter"]["zeta"]


def test_an_assumed_leg_angle_and_a_completed_share_have_their_stated_uncertainty(tmp_path):
    """--leg-angle preset: the preset's leg angle at touchdown and at toe-off enter the intervals with
    3 deg each; fitted, they do not; the other plate's noise is there either way."""
    from footsim.fitting import from_files
    from footsim.recordings.options import RecordingOptions
    t, force, contra, theta, v = running()
    path = _write(tmp_path / "run.csv", t, force, contra, theta)
    opts = {str(path): RecordingOptions(mass=v["M_max"] + v["m_p"], force_col="force_R", contra_col="force_L")}
    preset = {f.name: f for f in from_files.prepare(opts, fit=FIT, leg_angle="preset").fixed}
    assert preset["theta1_start"].sd == pytest.approx(math.radians(3.0))
    assert preset["theta1_end"].value == pytest.approx(params.load(None)["theta1_end"])
    assert "other_plate_noise" in preset and "body_mass" not in preset   # fitted with its prior:
    job = from_files.prepare(opts, fit=FIT, leg_angle="preset")
    assert [(s.mass_sd_kg, s.mass_sd_source) for s in job.stances] == [
        (pytest.approx(0.01 * (v["M_max"] + v["m_p"])), "default: 1 % of a given mass")]
    # with M_max fitted the mass only normalises the weight share: a fixed input, refitted over it
    free = {f.name: f for f in from_files.prepare(opts, fit=["E", "M_max"], leg_angle="preset").fixed}
    mass = free["body_mass"]
    assert mass.sd == pytest.approx(0.01 * mass.value) and "M_max is fitted" in mass.source
    (moved,), _ = mass.move(mass.sd)
    (given,) = job.stances
    np.testing.assert_allclose(1.0 - moved.share_unclipped,
                               (1.0 - given.share_unclipped) * mass.value / (mass.value + mass.sd))
    fitted = {f.name for f in from_files.prepare(opts, fit=FIT, leg_angle="fit").fixed}
    assert "theta1_start" not in fitted and "other_plate_noise" in fitted


def test_the_refits_go_as_far_as_the_shape_of_the_effect_needs(monkeypatch):
    """The refits of a fixed input, with its shift a known function of the step (no model runs):
    a linear effect is refitted at +-1 and +-1.96 standard uncertainties; one that turns back
    inside its range (a dip at +-0.5, nothing at +-1: its slope at the estimate says so) at +-0.5
    too, and its reach is the dip's; one negligible against the noise only at +-1, its ends the
    parabola's."""
    from types import SimpleNamespace

    shapes = {"linear": lambda d: np.array([0.1 * d]), "dip": lambda d: np.array([-0.5 * math.sin(math.pi * d)]),
              "tiny": lambda d: np.array([1e-4 * d + 1e-5 * d * d])}
    curvature = {"linear": 50.0, "dip": 0.0, "tiny": 3.0}
    asked: dict[str, list[float]] = {k: [] for k in shapes}

    def shift(self, problem, z, start, step):
        asked[self.name].append(round(step, 6))
        if abs(step) > 1:   # the chain: from the refit at +-1 on its side
            np.testing.assert_allclose(start, z + shapes[self.name](math.copysign(1.0, step)))
        note = "ended with E at a bound" if self.name == "dip" and step == -0.5 else None
        return shapes[self.name](step), note, 5.5 + 0.55 * curvature[self.name] * step * step + 0.55 * step

    monkeypatch.setattr(fixed_inputs.FixedInput, "shift", shift)
    monkeypatch.setattr(fixed_inputs.FixedInput, "slope",
                        lambda self, problem, z, solve: (shapes[self.name](1e-6) - shapes[self.name](-1e-6)) / 2e-6)
    fixed = [fixed_inputs.FixedInput(k, 1.0, 0.1, "-", "given", None) for k in shapes]
    # the optimum's |r|^2 is 11 over 10 degrees of freedom: s^2 1.1, cost 5.5
    problem = SimpleNamespace(unknowns=SimpleNamespace(n_params=1), fast_residuals=lambda z: np.ones(11))
    e = fixed_inputs.effects(problem, np.zeros(1), np.eye(1), fixed, threads=1, noise_half=np.array([0.1]))
    # the data's chi-square at -1 and +1 standard uncertainty: (2 cost - 11) / 1.1 = curvature -+ 1
    np.testing.assert_allclose(e.rise, [[c - 1.0, c + 1.0] for c in curvature.values()])
    z95 = round(NORMAL_975, 6)
    assert sorted(asked["linear"]) == [-z95, -1.0, 1.0, z95]
    assert sorted(asked["dip"]) == [-z95, -1.0, -0.5, 0.5, 1.0, z95]
    assert sorted(asked["tiny"]) == [-1.0, 1.0]
    np.testing.assert_allclose(e.low[0], [0.1 * NORMAL_975, 0.5, 1e-4 * NORMAL_975 - 1e-5 * NORMAL_975 ** 2])
    np.testing.assert_allclose(e.high[0], [0.1 * NORMAL_975, 0.5, 1e-4 * NORMAL_975 + 1e-5 * NORMAL_975 ** 2])
    np.testing.assert_allclose(e.per_sd[0], [0.1, 0.0, 1e-4], atol=1e-12)
    assert e.notes == ((1, "-0.50 standard uncertainties: ended with E at a bound"),)


def test_a_profile_interval_takes_each_side_of_the_fixed_inputs_on_its_own_side():
    """The fixed inputs' reach below the estimate widens the profile interval's lower end (in
    quadrature with its distance from the estimate), the reach above its upper end; an end the
    profile did not reach stays at the bound."""
    from footsim.fitting import coordinates, intervals
    (coord,) = coordinates.coordinates(["zeta"], params.load(None))
    z = 0.0
    c = intervals._from_profile(coord, {-1: (z - 0.3, True), +1: (z + 0.2, True)}, "white", z, (0.4, 0.0))
    assert math.log(c.low / coord.value(z)) == pytest.approx(-0.5) and math.log(c.high / coord.value(z)) == \
        pytest.approx(0.2)
    c = intervals._from_profile(coord, {-1: (z - 0.3, True), +1: (z + 0.2, True)}, "white", z, (0.0, 0.15))
    assert math.log(c.low / coord.value(z)) == pytest.approx(-0.3) and math.log(c.high / coord.value(z)) == \
        pytest.approx(0.25)


def test_an_uncertainty_whose_range_leaves_the_physical_one_is_refused(tmp_path):
    """m_p 0.3 +- 0.2 kg reaches below 0 kg within 1.96 standard uncertainties, a body mass of 60 +- 30 kg
    below the foot's mass: refused, naming the argument."""
    from footsim.errors import InputError
    from footsim.fitting import from_files
    from footsim.recordings.options import RecordingOptions
    t, force, contra, theta, v = running()
    path = _write(tmp_path / "run.csv", t, force, contra, theta)
    opts = {str(path): RecordingOptions(mass=v["M_max"] + v["m_p"], force_col="force_R", contra_col="force_L")}
    with pytest.raises(InputError, match=r"^uncertain m_p=0.3:0.2: its 95 % range reaches -0.092 kg"):
        from_files.prepare(opts, fit=FIT, uncertain={"m_p": (0.3, 0.2)})
    heavy = {str(path): RecordingOptions(mass=60.0, mass_sd=30.0, force_col="force_R", contra_col="force_L")}
    with pytest.raises(InputError, match=r"run.csv: mass 60:30: its 95 % range reaches"):
        from_files.prepare(heavy, fit=FIT)


def test_the_zero_offsets_error_enters_as_the_refit_moves():
    """fixed_inputs.PlateOffset: the offset's standard error (here 3 N: the median of 100 unloaded
    samples of 24 N noise) moves the estimates as a refit with the fitted force that much lower does
    (linearised: within 10 % of the refit's shift, and in its direction), its reach the same on both sides."""
    stance, v = _running_stance()
    names = ["K_T", "zeta"]
    res = identification.identify([stance], v, names, starts=[np.zeros(2)], threads=1, intervals="wald")
    problem = FitProblem([stance], v, names)
    offset = fixed_inputs.PlateOffset(stance.source, "force_offset", 0.0, 3.0 * math.sqrt(100) / 1.2533, 100)
    assert offset.sd == pytest.approx(3.0)
    eff = fixed_inputs.effects(problem, res.z, problem.jacobian(res.z), [offset])
    lowered = FitProblem([replace(stance, force=stance.force - offset.sd)], v, names)
    refit = identification._solve(lowered, res.z).x - res.z
    np.testing.assert_allclose(eff.per_sd[:2, 0], refit[:2], rtol=0.1)
    assert np.all(eff.low[:2, 0] == eff.high[:2, 0]) and np.allclose(eff.high[:2, 0], NORMAL_975 * np.abs(refit[:2]),
                                                                       rtol=0.1)
