"""What the identification fits to: stance windows, measured samples, noise level and model inputs.

    stances, skipped = stance_windows.build(rec, values, body_mass_kg, "all", n_fitted)

From a :class:`~footsim.recordings.recording.Recording` and the stances :mod:`footsim.recordings.stances`
detects in it, it builds for each selected stance a :class:`StanceWindow`:
the samples of the prosthetic side from heel strike to ``end_fraction`` of the stance, their noise
level, the interval each sample stands for, the model's inputs on the stance (weight share and leg
angle, :class:`~footsim.model.prescribed.Inputs`) and what was assumed (a cropped start or end, a weight
share completed where the other plate missed the foot). The definitions and their reasons are in
docs/identification.md ("Stance windows and inputs").
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from footsim.errors import InputError
from footsim.fitting import com as com_mod
from footsim.model import prescribed
from footsim.recordings import contralateral
from footsim.recordings import stances as stances_mod
from footsim.recordings.recording import Recording

NOISE_FLOOR_FRACTION = 1e-3
MIN_STANCE_SAMPLES = 25
"""Fewer samples than this in one stance cannot resolve its transients (0.75 s at 33 Hz)."""
SAMPLES_PER_PARAMETER = 5
END_FRACTION = 0.9
"""Samples after this fraction of the stance (the toe roll-off) are not fitted."""
SHIFT_SAMPLES = 2
SHIFT_MIN_S = 0.005
"""The heel-strike shift is fitted within +-max(2 sample intervals, 5 ms)."""
DURATION_SAMPLES = 3
DURATION_MIN_S = 0.005
"""The change of the stance duration is fitted within +-max(3 sample intervals, 5 ms) ..."""
EDGE_SD_SAMPLES = 1.0
"""The detected heel strike and toe-off are measurements known to one sample interval (standard
uncertainty; at 500 Hz with 1.5 % noise their errors lay within -1.9 to +0.3 ms and 0.1 to 1.8 ms):
the fitted shift and duration change are held to them by that much (a residual each,
:mod:`footsim.fitting.problem`), the duration change by sqrt(2) of it (two edges) ..."""
BOUND_SDS = 3.0
"""... and both bounds are at least 3 of these standard uncertainties."""


@dataclass(frozen=True)
class StanceWindow:
    """One stance phase prepared for fitting."""

    number: int                # 1-based, in the order of its recording
    heel_strike_s: float       # estimated heel strike, absolute time of the recording [s]
    duration_s: float          # estimated T [s]
    index: np.ndarray          # indices of the fitted samples in the recording
    tau: np.ndarray            # their times after the estimated heel strike [s]
    force: np.ndarray          # measured vertical GRF [N]
    sigma: float               # noise estimate [N]
    share_time: np.ndarray | None  # weight share table from the contralateral force, time after
    share: np.ndarray | None       # the heel strike [s] and w [-]; None: the walking template
    shift_bound_s: float = 0.0     # the fitted heel-strike shift lies in [-bound, bound]
    duration_bound_s: float = 0.0  # the fitted change of T lies in [-bound, bound] ...
    duration_upper_s: float | None = None  # ... or [-bound, upper] for a stance cut off by the end
    sample_interval_s: float = 0.0  # the interval each sample stands for (0: their median spacing)
    shift_sd_s: float = 0.0         # the detected heel strike's standard uncertainty (0: no prior on the shift)
    duration_sd_s: float = 0.0      # the detected duration's (0: none, e.g. a stance cut off by the end)
    source: str = ""                # the recording's path
    body_mass_kg: float | None = None  # the recording's body mass (None: M_max of the values)
    assumptions: tuple[str, ...] = ()  # what was assumed about a cropped start or end
    completion: tuple[dict, ...] = field(default=())  # weight-share spans completed from the template
    share_completed: np.ndarray | None = None  # where in share_time the template stands in (scaled to T)
    share_unclipped: np.ndarray | None = None  # 1 - F_contra / BW at share_time, not clipped at 0 (the
                                               # centre-of-mass extension's static share)
    leg_time: np.ndarray | None = None   # the measured leg angle: time after the heel strike [s] ...
    leg_angle: np.ndarray | None = None  # ... and theta1 [rad] (None: linear, theta1_start to theta1_end)
    leg_source: str = ""                 # where the measured leg angle comes from: "given column" or "markers"
    completion_offset: float = 0.0       # [-] added to the template's share where it completes the other
                                         # plate (its uncertainty, footsim.fitting.fixed_inputs)
    mass_sd_kg: float = 0.0              # the body mass's standard uncertainty [kg]: above 0 it is fitted with
    mass_sd_source: str = ""             # it as a prior (footsim.fitting.problem); where that uncertainty comes from

    @property
    def mass_source(self) -> str:
        """Where the weight share comes from (:func:`footsim.recordings.contralateral.share_source`)."""
        return contralateral.share_source(self.share_table)

    @property
    def label(self) -> str:
        """'stance 2' or 'walk.mot stance 2'."""
        return f"{Path(self.source).name} stance {self.number}" if self.source else f"stance {self.number}"

    @property
    def share_table(self) -> contralateral.StanceShare | None:
        """The weight share from the other plate (None: the walking template)."""
        if self.share is None:
            return None
        completed = np.zeros(self.share.size, bool) if self.share_completed is None else self.share_completed
        unclipped = self.share if self.share_unclipped is None else self.share_unclipped
        return contralateral.StanceShare(self.share_time, self.share, completed, unclipped, self.completion,
                                         self.completion_offset)

    def at_mass(self, mass_kg: float) -> StanceWindow:
        """The stance with the body mass ``mass_kg`` [kg]: the effective mass follows it and so does the
        measured weight share, ``1 - F_contra / (m g) = 1 - (1 - w) m0 / m`` (clipped at 0 as measured; the
        completed spans, the walking template's, and what was detected at the given mass stay)."""
        if self.body_mass_kg is None or mass_kg == self.body_mass_kg:
            return self
        if self.share is None:
            return replace(self, body_mass_kg=mass_kg)
        measured = self.share if self.share_unclipped is None else self.share_unclipped
        unclipped = 1.0 - (1.0 - np.asarray(measured, dtype=float)) * (self.body_mass_kg / mass_kg)
        return replace(self.with_measured_share(unclipped), body_mass_kg=mass_kg)

    def with_measured_share(self, unclipped: np.ndarray) -> StanceWindow:
        """The stance with ``unclipped`` as its measured share ``1 - F_contra / BW`` (at ``share_time``):
        the share clipped at 0 from it, the completed spans (the template's) kept."""
        completed = np.zeros(self.share.size, bool) if self.share_completed is None else self.share_completed
        return replace(self, share=np.where(completed, self.share, np.maximum(unclipped, 0.0)),
                       share_unclipped=unclipped)

    def weight_share(self, T: float, shift: float = 0.0, unclipped: bool = False
                     ) -> tuple[np.ndarray, np.ndarray]:
        """The share table (t after the model's start [s], w [-]) for a stance duration T: from the
        other plate on the recording's clock (``unclipped``: 1 - F_contra / BW, negative where the
        other foot carries more than the body weight), else the walking template scaled to T
        (:func:`footsim.recordings.contralateral.weight_share_at`)."""
        return contralateral.weight_share_at(self.share_table, T, shift, unclipped)

    def inputs(self, T: float, theta1_start: float, theta1_end: float, shift: float = 0.0,
               com: np.ndarray | None = None, g: float = 9.81) -> prescribed.Inputs:
        """w(t) and theta1(t) of this stance for a stance duration T [s], t after the model's start,
        which lies ``shift`` after the estimated heel strike: a weight share from the other plate
        keeps to the recording's clock, the template (also where it completes one) and the leg angle
        to the model's. ``com``: the amplitudes [m/s^2] of the centre-of-mass extension
        (:mod:`footsim.fitting.com`), which adds a(t) / g to the unclipped share on the model's clock."""
        inp = contralateral.inputs(self.share_table, T, theta1_start, theta1_end, shift)
        if com is not None and np.any(com):
            t, w = self.weight_share(T, shift, unclipped=True)
            inp = prescribed.Inputs(inp.time, com_mod.effective_share(w, t, T, com, g), inp.theta1)
        if self.leg_time is not None:
            inp = prescribed.with_leg_angle(inp, self.leg_time - shift, self.leg_angle)
        return inp


def noise_sigma(force: np.ndarray) -> float:
    """Robust white-noise level [N] from second differences (docs/identification.md)."""
    force = np.asarray(force, dtype=float)
    d2 = np.diff(force, 2)
    mad = float(np.median(np.abs(d2 - np.median(d2)))) if d2.size else 0.0
    floor = NOISE_FLOOR_FRACTION * max(float(np.max(np.abs(force))), 1.0)
    return max(1.4826 * mad / np.sqrt(6.0), floor)


def build(rec: Recording, values: dict[str, float], mass_kg: float, which: str = "all",
          n_fitted: int = 4, end_fraction: float = END_FRACTION) -> tuple[list[StanceWindow], list[dict]]:
    """The stances of ``rec`` (:func:`footsim.recordings.stances.numbered`) chosen by ``which``
    ('all' or a 1-based number), ready for fitting (the samples from the heel strike, less the
    shift bound, to ``end_fraction`` of the stance), and those left out, with the reason
    (``{"stance": number or None, "reason": ...}``)."""
    if not 0.5 <= end_fraction <= 1.0:
        raise InputError(f"$end_fraction {end_fraction:g}: fit at least half of the stance (0.5-1)")
    source = f"{rec.path}, column {rec.force_label!r}"
    found, fragments = stances_mod.numbered(rec.time, rec.force, source)
    skipped = [{"stance": None, "time_s": [float(rec.time[f.start]), float(rec.time[f.stop - 1])], "reason": f.reason}
               for f in fragments]
    cropped = sum(1 for s in found if s.reason is None and s.assumptions)
    chosen = stances_mod.select(len(found), which, rec.path, cropped)
    if which != "all" and found[chosen[0]].reason is not None:
        raise InputError(f"{source}: stance {chosen[0] + 1} is {found[chosen[0]].reason} (cut off by the recording?)")
    skipped += [{"stance": k + 1, "reason": found[k].reason} for k in chosen if found[k].reason is not None]
    chosen = [k for k in chosen if found[k].reason is None]
    if not chosen:
        raise stances_mod.none_usable(source)
    weight = mass_kg * values["g"]
    g = contralateral.gait(rec.time, rec.force, rec.contra, weight) if rec.contra is not None else None
    return [_window(rec, k + 1, found[k], weight, g, source, n_fitted, end_fraction, mass_kg)
            for k in chosen], skipped


def _window(rec: Recording, number: int, e: stances_mod.Stance, weight: float, g: contralateral.Gait | None,
            source: str, n_fitted: int, end_fraction: float, mass_kg: float) -> StanceWindow:
    """One StanceWindow from a detected stance: samples, noise, bounds of the nuisances, weight share."""
    hs, to = e.heel_strike_s, e.toe_off_s
    step = float(np.median(np.diff(rec.time)))
    shift_sd = float(np.hypot(EDGE_SD_SAMPLES * step, e.extrapolated_s))
    duration_sd = 0.0 if e.force_at_end else float(np.sqrt(2.0) * EDGE_SD_SAMPLES * step)
    shift = max(SHIFT_SAMPLES * step, SHIFT_MIN_S, e.extrapolated_s, BOUND_SDS * shift_sd)
    inside = np.flatnonzero((rec.time >= hs) & (rec.time <= to))
    need = max(MIN_STANCE_SAMPLES, SAMPLES_PER_PARAMETER * n_fitted)
    if inside.size < need:
        raise InputError(f"{source}: stance {number} ({hs:.3f}-{to:.3f} s) has only {inside.size} samples "
                         f"({1 / step:.0f} Hz), need at least {need}")
    T = to - hs
    index = np.flatnonzero((rec.time >= hs - shift) & (rec.time <= hs + end_fraction * T))
    stretch = max(DURATION_SAMPLES * step, DURATION_MIN_S, BOUND_SDS * duration_sd)
    upper = stretch + stances_mod.CROPPED_END_EXTRA_FRACTION * T if e.force_at_end else None
    table = None
    if rec.contra is not None:
        table = contralateral.stance_share(rec, hs, T, weight, g, shift, upper or stretch, not e.force_at_end)
        for c in table.completion:
            t0, t1 = c["span_after_heel_strike_s"]
            c["fitted_samples"] = int(np.count_nonzero((rec.time[index] - hs >= t0) & (rec.time[index] - hs <= t1)))
    force = np.array(rec.force[index], dtype=float)
    sigma = noise_sigma(np.array(rec.force[inside], dtype=float))
    shares = (None,) * 5 if table is None else (table.time, table.share, table.completion, table.completed,
                                                table.unclipped)
    share_time, share, completion, completed, unclipped = shares
    return StanceWindow(number, hs, T, index, rec.time[index] - hs, force, sigma, share_time, share, shift, stretch,
                        upper, step, shift_sd, duration_sd, rec.path, mass_kg, e.assumptions, completion or (),
                        completed, unclipped)
