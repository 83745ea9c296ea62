"""Tests of footsim.fitting.stance_windows and footsim.recordings.contralateral: cropped recordings, and the effective mass
where the other plate missed the other foot (walking) or did not (running)."""
from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from footsim.errors import InputError
from footsim.fitting import fixed_inputs, stance_windows, identification, synthetic
from footsim.model import params
from footsim.model.prescribed import walk_weight_share
from footsim.model.library import load
from footsim.recordings import contralateral
from footsim.recordings.recording import Recording

FACTORS = {"E": 0.5, "K_T": 0.7, "K_theta": 1.3, "zeta": 0.6}


DT = 2e-4
"""[s] the RK4 step of truth and fit alike (the preset's is 0.1 ms): half the model's cost."""


@cache
def truth() -> dict[str, float]:
    v = dict(params.load(), dt=DT)
    return dict(v, **{n: v[n] * f for n, f in FACTORS.items()})


def values() -> dict[str, float]:
    return dict(params.load(), dt=DT, M_max=truth()["M_max"])


def mass() -> float:
    return truth()["M_max"] + truth()["m_p"]


def weight() -> float:
    return mass() * truth()["g"]


@cache
def walking(seed: int = 5) -> tuple[Recording, float]:
    """One stance at 1467 Hz with the other foot's force (1 - w) body weight, and the heel strike.

    The other plate is noiseless: its noise enters the model as an input (errors in variables),
    which the intervals do not allow for (docs/identification.md)."""
    rec, strikes = synthetic.synthetic_recording(truth(), 1100, 0.005, seed, contra=True, lib=load(),
                                                      contra_noise=0.0)
    return rec, strikes[0]


def cut(rec: Recording, keep: np.ndarray) -> Recording:
    return Recording(rec.path, rec.time[keep], rec.force[keep], None if rec.contra is None else rec.contra[keep],
                     rec.force_label, rec.contra_label)


def with_contra(rec: Recording, contra: np.ndarray) -> Recording:
    return Recording(rec.path, rec.time, rec.force, contra, rec.force_label, rec.contra_label)


# --- cropped recordings ------------------------------------------------------------------------


def test_a_recording_that_starts_at_the_heel_strike() -> None:
    rec, hs = walking()
    (stance,), skipped = stance_windows.build(cut(rec, rec.time >= hs), values(), mass())
    step = float(np.median(np.diff(rec.time)))
    assert abs(stance.heel_strike_s - hs) < 1.5 * step and not skipped
    assert any("heel strike" in a for a in stance.assumptions), stance.assumptions


def test_a_recording_that_starts_in_the_loading() -> None:
    """First sample in the impact transient's rise (5 % of the peak): the line through the first two
    samples is extrapolated to zero force, and the heel-strike shift is fitted at least as widely
    as the extrapolation reaches."""
    rec, hs = walking()
    peak = float(np.max(rec.force))
    rising = np.concatenate((rec.force[1:] > rec.force[:-1], [False]))
    i = int(np.argmax((rec.time > hs) & (rec.force > 0.05 * peak) & rising))
    assert rec.time[i] - hs < 0.005
    (stance,), _ = stance_windows.build(cut(rec, np.arange(rec.time.size) >= i), values(), mass())
    assert abs(stance.heel_strike_s - hs) < 0.003 and stance.heel_strike_s < rec.time[i]
    assert stance.shift_bound_s >= rec.time[i] - stance.heel_strike_s
    assert any("heel strike assumed" in a and "extrapolates" in a for a in stance.assumptions), stance.assumptions


def test_a_recording_that_starts_in_mid_stance_is_refused() -> None:
    rec, hs = walking()
    keep = rec.time >= hs + 0.3 * truth()["T"]
    with pytest.raises(InputError, match="no complete stance.*cut off by the recording's start in mid-stance"):
        stance_windows.build(cut(rec, keep), values(), mass())


def test_a_recording_that_ends_before_the_force_returns_to_zero() -> None:
    """Ends at 95 % of the stance (a third of the peak): toe-off assumed at the last sample, the
    duration fitted up to 15 % longer; ending in mid-stance (above half the peak) is refused."""
    rec, hs = walking()
    T = truth()["T"]
    (stance,), _ = stance_windows.build(cut(rec, rec.time <= hs + 0.95 * T), values(), mass())
    assert stance.duration_s == pytest.approx(0.95 * T, abs=2e-3)
    assert stance.duration_upper_s == pytest.approx(stance.duration_bound_s + 0.15 * stance.duration_s)
    assert any("toe-off assumed at the last sample" in a for a in stance.assumptions)
    with pytest.raises(InputError, match="cut off by the recording's end in mid-stance"):
        stance_windows.build(cut(rec, rec.time <= hs + 0.5 * T), values(), mass())


def test_a_stance_that_dips_below_the_threshold_is_one_stance() -> None:
    """simulate.py's walk: an impact transient, then the force below 5 % of the peak for 30 ms."""
    rec, hs = walking()
    force = np.array(rec.force)
    dip = (rec.time > hs + 0.004) & (rec.time < hs + 0.035)
    force[dip] = 0.03 * float(np.max(force))
    stances, _ = stance_windows.build(Recording(rec.path, rec.time, force, None, "force", None), values(), mass())
    assert len(stances) == 1 and abs(stances[0].heel_strike_s - hs) < 1e-3


# --- the other foot --------------------------------------------------------------------------


def template_share(tau: np.ndarray, T: float) -> np.ndarray:
    s, w = walk_weight_share()
    return np.interp(tau / T, s, w)


def test_complete_contralateral_force_is_not_completed() -> None:
    rec, _ = walking()
    (stance,), _ = stance_windows.build(rec, values(), mass())
    assert stance.mass_source == "contralateral force" and stance.completion == ()


def test_the_other_foot_steps_off_the_plates_before_this_stance_ends(monkeypatch) -> None:
    """The other plate reads nothing from 70 % of this stance on (the other foot lands beyond it):
    the share is the template's from where its single support ends (78 % of the stance), not 1,
    said in the stance's completion record and in the warnings; the fit then agrees with the one
    of the complete recording within its uncertainty (the noise's and the completed share's,
    fixed_inputs.COMPLETION_SD), while without the completion it is far off."""
    rec, hs = walking()
    T = truth()["T"]
    contra = np.where(rec.time > hs + 0.7 * T, 0.0, rec.contra)
    (stance,), _ = stance_windows.build(with_contra(rec, contra), values(), mass())
    (c,) = stance.completion
    assert c["where"] == "end of the stance" and "walking" in c["reason"] and "template" in c["method"]
    t0, t1 = c["span_after_heel_strike_s"]
    assert 0.7 * T < t0 < 0.85 * T and t1 >= stance.duration_s
    assert c["fitted_samples"] > 0 and c["span_s"][0] == pytest.approx(stance.heel_strike_s + t0)
    inside = (stance.share_time >= t0) & (stance.share_time <= stance.duration_s)
    np.testing.assert_allclose(stance.share[inside], template_share(stance.share_time[inside], stance.duration_s),
                               atol=1e-12)
    truth_share = 1.0 - np.interp(stance.share_time[inside] + stance.heel_strike_s, rec.time, rec.contra) / weight()
    assert np.max(np.abs(stance.share[inside] - np.clip(truth_share, 0, 1))) < 0.05
    assert "completed from the walking template at the end of the stance" in stance.mass_source

    start = np.array([np.log(truth()[n] / params.load()[n]) for n in FACTORS])

    def fit(r: Recording) -> identification.FitResult:
        (st,), _ = stance_windows.build(r, values(), mass())
        share = [f for f in fixed_inputs.assumed([st], values(), True) if f.name.startswith("completed_share")]
        return identification.identify([st], values(), list(FACTORS), load(), starts=[start], threads=1,
                                       intervals="wald", fixed=share)

    full, completed = fit(rec), fit(with_contra(rec, contra))
    assert any("effective mass completed from the walking template" in w for w in completed.warnings)
    assert completed.to_json()["stances_used"][0]["effective_mass_completed"][0]["where"] == "end of the stance"
    (effect,) = completed.intervals.fixed_effects.per_sd[:4].T
    assert np.all(np.abs(completed.z[:4] - full.z[:4]) < 1.5 * np.hypot(full.std_z[:4], effect))
    monkeypatch.setattr(contralateral, "gait", lambda *a: contralateral.Gait("running", "pretended"))
    uncompleted = fit(with_contra(rec, contra))
    assert np.max(np.abs(uncompleted.z[:4] - full.z[:4]) / full.std_z[:4]) > 10
    assert uncompleted.r_squared < completed.r_squared - 0.02


def test_the_other_foot_reaches_the_plates_after_this_heel_strike() -> None:
    rec, hs = walking()
    T = truth()["T"]
    contra = np.where(rec.time < hs + 0.25 * T, 0.0, rec.contra)
    (stance,), _ = stance_windows.build(with_contra(rec, contra), values(), mass())
    (c,) = stance.completion
    t0, t1 = c["span_after_heel_strike_s"]
    assert c["where"] == "start of the stance" and t0 <= 0.0 and 0.15 * T < t1 < 0.3 * T


def running(flight: bool = True) -> Recording:
    """Two plates, half-sine stances of 0.25 s at 2.5 body weights, alternating feet with 0.12 s of
    flight between them (flight=False: the other plate never reads anything)."""
    t = np.arange(0.0, 2.0, 1e-3)
    stance, gap = 0.25, 0.12
    period = 2 * (stance + gap)
    peak = 2.5 * weight()

    def foot(offset: float) -> np.ndarray:
        phase = np.mod(t - offset, period)
        return np.where(phase < stance, peak * np.sin(np.pi * phase / stance), 0.0)

    this, other = foot(0.2), foot(0.2 + stance + gap)
    return Recording("run.csv", t, this, other if flight else np.zeros_like(t), "force_R", "force_L")


def test_a_running_recording_is_not_completed() -> None:
    rec = running()
    g = contralateral.gait(rec.time, rec.force, rec.contra, weight())
    assert g.kind == "running" and "flight phase" in g.reason
    stances, _ = stance_windows.build(rec, values(), mass())
    assert stances and all(s.completion == () for s in stances)
    assert all(np.max(s.share[(s.share_time > 0.05) & (s.share_time < 0.2)]) == 1.0 for s in stances)


def test_gait_from_the_stances_when_the_plates_show_neither() -> None:
    rec = running(flight=False)
    g = contralateral.gait(rec.time, rec.force, rec.contra, weight())
    assert g.kind == "running" and "peak 2.50 body weights" in g.reason
    rec, _ = walking()
    g = contralateral.gait(rec.time, rec.force, rec.contra, weight())
    assert g.kind == "walking" and "double support" in g.reason


# --- noise on both plates (issue 18) ------------------------------------------------------------


def noisy_lab_walk(seed: int, contra_noise: float = 0.01) -> tuple[Recording, float]:
    """A 500 Hz walk with 1.5 % noise on this plate and ``contra_noise`` x body weight on the other,
    whose foot leaves it for the last 80 ms of this stance."""
    rec, strikes = synthetic.synthetic_recording(truth(), 375, 0.015, seed, contra=True, lib=load(),
                                                 contra_noise=0.0)
    hs = strikes[0]
    contra = np.where(rec.time > hs + truth()["T"] - 0.08, 0.0, rec.contra)
    contra = contra + np.random.default_rng(seed).normal(0.0, contra_noise * weight(), contra.size)
    return with_contra(rec, contra), hs


def test_noise_on_both_plates_makes_no_flight_phase():
    """With noise on both plates the gait is still walking (their running medians, not single samples,
    read nothing) and the other plate's missing last 80 ms are completed; before, the noise made both
    plates read nothing for a moment, a flight phase, and nothing was completed."""
    for seed in range(3):
        rec, _ = noisy_lab_walk(seed)
        assert contralateral.gait(rec.time, rec.force, rec.contra, weight()).kind == "walking", seed
        (stance,), _ = stance_windows.build(rec, values(), mass())
        (c,) = stance.completion
        assert c["where"] == "end of the stance", seed


def test_the_duration_change_is_held_to_the_detected_toe_off():
    """The duration change is weakly determined by the force: with 1.5 % noise and the fit started at
    the truth, free it wanders to its bound (+8.5 ms for a stance detected at its true length) and
    K_theta with it (-5 %); held to the detected toe-off (one residual row, sqrt(2) sample intervals)
    it stays within 2 ms of the truth and K_theta within 3 %."""
    from dataclasses import replace
    rec, _ = noisy_lab_walk(0, 0.0)
    (stance,), _ = stance_windows.build(rec, values(), mass())
    assert stance.duration_sd_s == pytest.approx(np.sqrt(2.0) * stance.sample_interval_s)
    start = np.array([np.log(truth()[n] / params.load()[n]) for n in FACTORS])

    def fit(st):
        return identification.identify([st], values(), list(FACTORS), load(), starts=[start], threads=1,
                                        intervals="wald")

    held, free = fit(stance), fit(replace(stance, shift_sd_s=0.0, duration_sd_s=0.0))
    off_by_ms = 1e3 * (truth()["T"] - stance.duration_s)
    assert abs(held.duration_change_ms[0] - off_by_ms) < 2.0 and abs(held.value[2] / truth()["K_theta"] - 1) < 0.03
    assert abs(free.duration_change_ms[0] - off_by_ms) > 4.0 and abs(free.value[2] / truth()["K_theta"] - 1) > 0.03


def test_a_stance_at_another_body_mass_is_the_one_built_there() -> None:
    """A fitted body mass moves the measured weight share with it, ``1 - F_contra / (m g)``: the
    stance built at the given mass and moved to another is the stance built at that other mass
    (outside the completed spans, which are the template's; here the other foot leaves its plate
    from 70 % of the stance), and its mass sets M_max."""
    rec, hs = walking()
    contra = np.where(rec.time > hs + 0.7 * truth()["T"], 0.0, rec.contra)
    (given,), _ = stance_windows.build(with_contra(rec, contra), values(), mass())
    (there,), _ = stance_windows.build(with_contra(rec, contra), values(), 1.03 * mass())
    moved = given.at_mass(1.03 * mass())
    assert given.completion and np.array_equal(moved.share_completed, there.share_completed)
    free = ~moved.share_completed
    np.testing.assert_allclose(moved.share_unclipped[free], there.share_unclipped[free], atol=1e-12)
    np.testing.assert_allclose(moved.share, np.where(free, there.share, given.share), atol=1e-12)
    assert moved.body_mass_kg == 1.03 * mass() and given.at_mass(mass()) is given
