"""What the identification fits to: stance windows, measured samples, noise level and model inputs.

    stances, skipped = stance_windows.build(rec, values, body_mass_kg, "all", n_fitted)

From a :class:`~footsim.recordings.readers.Recording` it builds, for each selected stance, a :class:`StanceWindow`:
the samples of the prosthetic side from heel strike to ``end_fraction`` of the stance, their noise
level, the interval each sample stands for, the model's inputs on the stance (weight share and leg
angle, :class:`~footsim.model.prescribed.Inputs`) and what was assumed (a cropped start or end, a weight
share completed where the other plate missed the foot). The definitions and their reasons are in
docs/identification.md ("Stance windows and inputs").
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from footsim.errors import InputError
from footsim.fitting import com as com_mod
from footsim.model import prescribed
from footsim.recordings import contralateral
from footsim.recordings import stances as stances_mod
from footsim.recordings.readers import Recording

ONSET_FRACTION = 0.02
"""Onset level for heel strike and toe-off, as a fraction of the stance's peak force."""
ONSET_MIN_N = 10.0
ONSET_MEDIAN_S = 0.01
"""[s] width of the running median that locates the onset (not the extrapolation)."""
ONSET_QUIET_S = 0.02
"""[s] the foot counts as in the air when the running median stays below the onset level this long."""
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
"""The change of the stance duration is fitted within +-max(3 sample intervals, 5 ms)."""
CROPPED_START_MAX_FRACTION = 0.15
"""A recording that starts inside a stance is used when its first sample is below 15 % of the
stance's peak (still in the loading's first milliseconds); the heel strike is extrapolated."""
CROPPED_EXTRAPOLATION_MAX_S = 0.03
"""[s] the extrapolated heel strike lies at most this far before the first sample."""
CROPPED_END_MAX_FRACTION = 0.5
"""A recording that ends inside a stance is used when its last sample is below half the stance's
peak (the unloading has begun)."""
CROPPED_END_EXTRA_FRACTION = 0.15
"""A stance cut off by the recording's end may have lasted up to 15 % longer than recorded: its
duration change is fitted within [-bound, +bound + 15 % of T]."""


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
    source: str = ""                # the recording's path
    body_mass_kg: float | None = None  # the recording's body mass (None: M_max of the values)
    assumptions: tuple[str, ...] = ()  # what was assumed about a cropped start or end
    completion: tuple[dict, ...] = field(default=())  # weight-share spans completed from the template
    share_completed: np.ndarray | None = None  # where in share_time the template stands in (scaled to T)
    share_unclipped: np.ndarray | None = None  # 1 - F_contra / BW at share_time, not clipped at 0 (the
                                               # centre-of-mass extension's static share)

    @property
    def mass_source(self) -> str:
        if self.share is None:
            return "walking template"
        if self.completion:
            where = " and ".join(c["where"] for c in self.completion)
            return f"contralateral force, completed from the walking template at the {where}"
        return "contralateral force"

    @property
    def label(self) -> str:
        """'stance 2' or 'walk.mot stance 2'."""
        return f"{Path(self.source).name} stance {self.number}" if self.source else f"stance {self.number}"

    def weight_share(self, T: float, shift: float = 0.0, unclipped: bool = False
                     ) -> tuple[np.ndarray, np.ndarray]:
        """The share table (t after the model's start [s], w [-]) for a stance duration T: from the
        other plate on the recording's clock (``unclipped``: 1 - F_contra / BW, negative where the
        other foot carries more than the body weight), else the walking template scaled to T."""
        if self.share is None:
            s_t, w_t = prescribed.walk_weight_share()
            return s_t * T, w_t
        t = self.share_time - shift
        w = self.share_unclipped if unclipped and self.share_unclipped is not None else self.share
        if self.share_completed is not None and self.share_completed.any():
            s_t, w_t = prescribed.walk_weight_share()
            w = np.where(self.share_completed, np.interp(t / T, s_t, w_t), w)
        return t, w

    def inputs(self, T: float, theta1_start: float, theta1_end: float, shift: float = 0.0,
               com: np.ndarray | None = None, g: float = 9.81) -> prescribed.Inputs:
        """w(t) and theta1(t) of this stance for a stance duration T [s], t after the model's start,
        which lies ``shift`` after the estimated heel strike: a weight share from the other plate
        keeps to the recording's clock, the template (also where it completes one) and the leg angle
        to the model's. ``com``: the amplitudes [m/s^2] of the centre-of-mass extension
        (:mod:`footsim.fitting.com`), which adds a(t) / g to the unclipped share on the model's clock."""
        if self.share is None:
            inp = prescribed.walk(T, theta1_start, theta1_end)
        else:
            t, w = self.weight_share(T, shift)
            inp = prescribed.Inputs(t, w, prescribed.linear_theta1(t, T, theta1_start, theta1_end))
        if com is None or not np.any(com):
            return inp
        t, w = self.weight_share(T, shift, unclipped=True)
        return prescribed.Inputs(inp.time, com_mod.effective_share(w, t, T, com, g), inp.theta1)


@dataclass(frozen=True)
class _Edges:
    """Heel strike and toe-off of one stance and what they assume."""

    heel_strike: float
    toe_off: float
    assumptions: tuple[str, ...] = ()
    extrapolated_s: float = 0.0     # how far the heel strike lies before the first sample
    cut_end: bool = False           # the recording ends before the force returns to zero


def noise_sigma(force: np.ndarray) -> float:
    """Robust white-noise level [N] from second differences (docs/identification.md)."""
    force = np.asarray(force, dtype=float)
    d2 = np.diff(force, 2)
    mad = float(np.median(np.abs(d2 - np.median(d2)))) if d2.size else 0.0
    floor = NOISE_FLOOR_FRACTION * max(float(np.max(np.abs(force))), 1.0)
    return max(1.4826 * mad / np.sqrt(6.0), floor)


def _zero_crossing(t: np.ndarray, f: np.ndarray, a: int, b: int) -> float:
    """Where the line through samples a and b reaches zero force, clamped to [t_a, t_b]."""
    lo, hi = sorted((a, b))
    if f[b] == f[a]:
        return float(t[a])
    tz = t[a] - f[a] * (t[b] - t[a]) / (f[b] - f[a])
    return float(np.clip(tz, t[lo], t[hi]))


def _edges(time: np.ndarray, force: np.ndarray, median: np.ndarray, i0: int, i1: int, lo: int, hi: int
           ) -> _Edges | str:
    """Heel strike and toe-off of the stance [i0, i1) between the previous stance's end ``lo`` and
    the next one's start ``hi``, or why the stance cannot be used (``median``: the force's
    :func:`running_median`).

    Outwards from the stance, the onset is the first sample above the level ``L`` after a quiet
    stretch of :data:`ONSET_QUIET_S` (the swing), judged on a running median; the extrapolation to
    zero force uses the raw samples. Where the recording begins or ends first, the stance is
    cropped (docs/identification.md, "Cropped recordings")."""
    peak = float(np.max(force[i0:i1]))
    level = max(ONSET_FRACTION * peak, ONSET_MIN_N)
    quiet = median <= level
    step = float(np.median(np.diff(time)))
    width = max(2, int(round(ONSET_QUIET_S / step)))
    n = len(force)
    notes: list[str] = []
    a = i0
    while a - width >= lo and not np.all(quiet[a - width:a]):
        a -= 1
    extrapolated = 0.0
    if a - width >= lo:
        while quiet[a] and a < i0:
            a += 1
        hs = _zero_crossing(time, force, a - 1, a)
    elif lo > 0:
        return f"not preceded by {ONSET_QUIET_S * 1e3:.0f} ms of swing"
    else:
        start = _cropped_start(time, force, i0, level, peak, quiet)
        if isinstance(start, str):
            return start
        hs, note = start
        extrapolated = max(float(time[0]) - hs, 0.0)
        notes.append(note)
    b = i1 - 1
    while b + 1 + width <= hi and not np.all(quiet[b + 1:b + 1 + width]):
        b += 1
    cut_end = False
    if b + 1 + width <= hi:
        while quiet[b] and b > i1 - 1:
            b -= 1
        to = _zero_crossing(time, force, b + 1, b)
    elif hi < n:
        return f"not followed by {ONSET_QUIET_S * 1e3:.0f} ms of swing"
    else:
        end = _cropped_end(time, force, i1, level, peak, quiet)
        if isinstance(end, str):
            return end
        to, note, cut_end = end
        notes.append(note)
    return _Edges(hs, to, tuple(notes), extrapolated, cut_end)


def _cropped_start(time, force, i0, level, peak, quiet) -> tuple[float, str] | str:
    """Heel strike of a stance the recording starts in (or just before), and the assumption: the
    rise after the last quiet sample (running median), else the line through the first two
    samples extrapolated to zero force."""
    below = np.flatnonzero(quiet[:i0 + 1])
    if below.size:
        j = min(int(below[-1]), i0 - 1)
        hs = _zero_crossing(time, force, j, j + 1)
        return hs, (f"the recording starts {1e3 * (hs - time[0]):.0f} ms before the heel strike (less than "
                    f"{ONSET_QUIET_S * 1e3:.0f} ms of swing): heel strike where the rise through "
                    f"{level:.0f} N extrapolates to zero force")
    f0 = float(force[0])
    if f0 > CROPPED_START_MAX_FRACTION * peak:
        return (f"cut off by the recording's start in mid-stance (first sample {f0:.0f} N, "
                f"{100 * f0 / peak:.0f} % of its peak; at most {100 * CROPPED_START_MAX_FRACTION:.0f} % is used)")
    slope = float((force[1] - force[0]) / (time[1] - time[0]))
    if not slope > 0:
        return f"cut off by the recording's start at {f0:.0f} N with the force not rising"
    back = min(f0 / slope, CROPPED_EXTRAPOLATION_MAX_S)
    return float(time[0]) - back, (
        f"the recording starts in the loading at {f0:.0f} N ({100 * f0 / peak:.0f} % of the peak): heel strike "
        f"assumed {1e3 * back:.1f} ms before the first sample, where the initial rise "
        f"({slope / 1e3:.1f} N/ms) extrapolates to zero force; the heel-strike shift is fitted at least as widely")


def _cropped_end(time, force, i1, level, peak, quiet) -> tuple[float, str, bool] | str:
    """Toe-off of a stance the recording ends in (or just after), the assumption, and whether the
    force was still on at the end."""
    n = len(force)
    below = np.flatnonzero(quiet[i1:])
    if below.size:
        j = i1 + int(below[0])
        to = _zero_crossing(time, force, j, j - 1)
        return to, (f"the recording ends {1e3 * (time[-1] - to):.0f} ms after the toe-off (less than "
                    f"{ONSET_QUIET_S * 1e3:.0f} ms of swing)"), False
    f_end = float(force[n - 1])
    if f_end > CROPPED_END_MAX_FRACTION * peak:
        return (f"cut off by the recording's end in mid-stance (last sample {f_end:.0f} N, "
                f"{100 * f_end / peak:.0f} % of its peak; at most {100 * CROPPED_END_MAX_FRACTION:.0f} % is used)")
    return float(time[-1]), (
        f"the recording ends before the force returns to zero ({f_end:.0f} N, {100 * f_end / peak:.0f} % of the "
        f"peak): toe-off assumed at the last sample ({time[-1]:.4f} s); the stance duration is fitted up to "
        f"{100 * CROPPED_END_EXTRA_FRACTION:.0f} % longer"), True


def share_from_contra(contra: np.ndarray, weight_N: float) -> np.ndarray:
    """``w = max(1 - F_contra / BW, 0)``: :func:`footsim.recordings.stances.weight_share` without its upper clip,
    so that the other plate's noise in its swing (w about 1) averages out instead of pulling w
    below 1 (a clip at 1 biases w by -0.4 sigma / BW, the fitted stiffnesses by up to 3 standard
    errors in round trips with 0.5 % plate noise); M(t) = max(M_max w, M_min) bounds it below."""
    if not weight_N > 0:
        raise InputError(f"body weight must be positive, got {weight_N} N")
    return np.maximum(1.0 - contra / weight_N, 0.0)


def running_median(time: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Running median of ``force`` over about ONSET_MEDIAN_S (an odd number of samples, >= 1)."""
    step = float(np.median(np.diff(time))) if len(time) > 1 else 1.0
    half = int(round(ONSET_MEDIAN_S / step / 2))
    if half < 1:
        return np.asarray(force, dtype=float)
    padded = np.pad(np.asarray(force, dtype=float), half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
    return np.median(windows, axis=1)


def select(count: int, which: str, source: str, cropped: int = 0) -> list[int]:
    """0-based indices of the stances chosen by ``--stance K|all`` (K is 1-based)."""
    if which == "all":
        return list(range(count))
    try:
        k = int(which)
    except ValueError:
        raise InputError(f"--stance {which!r}: give a stance number (1-{count}) or 'all'") from None
    if not 1 <= k <= count:
        what = (f"{count} complete stance{'s' * (count != 1)}" if not cropped
                else f"{count} stance{'s' * (count != 1)} ({cropped} cropped)")
        raise InputError(f"--stance {k}: {source} has {what} (1-{count})")
    return [k - 1]


def body_mass(rec: Recording, mass: float | None, g: float) -> tuple[float, str]:
    """The body mass [kg] and where it came from: --mass, or estimated from whole strides."""
    if mass is not None:
        if not (np.isfinite(mass) and 10.0 <= mass <= 400.0):
            raise InputError(f"--mass {mass:g}: a body mass in kilograms lies between 10 and 400")
        return float(mass), "given (--mass)"
    try:
        estimate, method = stances_mod.estimate_body_mass(rec.time, rec.force, rec.contra, g, source=rec.path)
    except InputError as exc:
        raise InputError(f"{exc}; give the body mass with --mass KG") from None
    if not 10.0 <= estimate <= 400.0:
        raise InputError(f"{rec.path}: estimated body mass {estimate:.3g} kg is implausible; "
                         "give it with --mass KG")
    return float(estimate), f"estimated: {method}"


def effective_mass_max(mass_kg: float, values: dict[str, float], source: str) -> float:
    """M_max = body mass - m_p [kg] of a recording, refused where it leaves nothing above M_min."""
    m_max = mass_kg - values["m_p"]
    if not m_max > values["M_min"]:
        raise InputError(f"{source}: body mass {mass_kg:g} kg leaves no effective mass above M_min with m_p = "
                         f"{values['m_p']:g} kg")
    return m_max


def _merged(time: np.ndarray, force: np.ndarray, median: np.ndarray, runs: list) -> list:
    """Stance runs joined where the force between them never goes quiet (a stance whose force
    hovers about the detection threshold, e.g. after an impact transient or before toe-off);
    ``median``: the force's :func:`running_median`."""
    if not runs:
        return runs
    width = max(2, int(round(ONSET_QUIET_S / float(np.median(np.diff(time))))))
    out = [list(runs[0])]
    for i0, i1, cut0, cut1 in runs[1:]:
        a = out[-1][1]
        level = max(ONSET_FRACTION * float(max(np.max(force[out[-1][0]:a]), np.max(force[i0:i1]))), ONSET_MIN_N)
        quiet = median[a:i0] <= level
        stretch = np.lib.stride_tricks.sliding_window_view(quiet, width).all(axis=1).any() if quiet.size >= width else False
        if stretch:
            out.append([i0, i1, cut0, cut1])
        else:
            out[-1][1], out[-1][3] = i1, cut1
    return [tuple(r) for r in out]


def _candidates(rec: Recording, source: str) -> tuple[list[tuple[int, int, _Edges | str]], list[dict]]:
    """The recording's stances in order with their edges (or why not usable), and the fragments
    cut off in mid-stance by its start or end, which get no number."""
    median = running_median(rec.time, rec.force)
    runs = _merged(rec.time, rec.force, median, stances_mod.stance_runs(rec.time, rec.force))
    out, fragments = [], []
    for k, (i0, i1, cut0, cut1) in enumerate(runs):
        lo = runs[k - 1][1] if k > 0 else 0
        hi = runs[k + 1][0] if k + 1 < len(runs) else len(rec.force)
        edges = _edges(rec.time, rec.force, median, i0, i1, lo, hi)
        if (cut0 or cut1) and isinstance(edges, str):
            fragments.append({"stance": None, "time_s": [float(rec.time[i0]), float(rec.time[i1 - 1])],
                              "reason": edges})
            continue
        out.append((i0, i1, edges))
    if not out:
        threshold = stances_mod.contact_threshold(np.asarray(rec.force, dtype=float))
        extra = f"; {fragments[0]['reason']}" if fragments else ""
        raise InputError(f"{source}: no complete stance (force above {threshold:.0f} N for at least "
                         f"{stances_mod.MIN_STANCE_S:g} s, not cut off by the start or end){extra}")
    return out, fragments


def build(rec: Recording, values: dict[str, float], mass_kg: float, which: str = "all",
          n_fitted: int = 4, end_fraction: float = END_FRACTION) -> tuple[list[StanceWindow], list[dict]]:
    """The stances of ``rec`` chosen by ``which`` ('all' or a 1-based number), ready for fitting
    (the samples from the heel strike, less the shift bound, to ``end_fraction`` of the stance),
    and those left out, with the reason (``{"stance": number or None, "reason": ...}``)."""
    if not 0.5 <= end_fraction <= 1.0:
        raise InputError(f"--end-fraction {end_fraction:g}: fit at least half of the stance (0.5-1)")
    source = f"{rec.path}, column {rec.force_label!r}"
    found, skipped = _candidates(rec, source)
    cropped = sum(1 for *_, e in found if isinstance(e, _Edges) and e.assumptions)
    chosen = select(len(found), which, rec.path, cropped)
    if which != "all" and isinstance(found[chosen[0]][2], str):
        raise InputError(f"{source}: stance {chosen[0] + 1} is {found[chosen[0]][2]} (cut off by the recording?)")
    skipped += [{"stance": k + 1, "reason": found[k][2]} for k in chosen if isinstance(found[k][2], str)]
    chosen = [k for k in chosen if not isinstance(found[k][2], str)]
    if not chosen:
        raise InputError(f"{source}: no stance is preceded and followed by {ONSET_QUIET_S * 1e3:.0f} ms "
                         "of swing (the foot in the air) or cropped near its heel strike")
    weight = mass_kg * values["g"]
    g = contralateral.gait(rec.time, rec.force, rec.contra, weight) if rec.contra is not None else None
    return [_stance(rec, k + 1, found[k][2], weight, g, source, n_fitted, end_fraction, mass_kg)
            for k in chosen], skipped


def _stance(rec: Recording, number: int, e: _Edges, weight: float, g, source: str, n_fitted: int,
            end_fraction: float, mass_kg: float) -> StanceWindow:
    """One StanceWindow from its edges: samples, noise, bounds of the nuisances, weight share."""
    hs, to = e.heel_strike, e.toe_off
    step = float(np.median(np.diff(rec.time)))
    shift = max(SHIFT_SAMPLES * step, SHIFT_MIN_S, e.extrapolated_s)
    inside = np.flatnonzero((rec.time >= hs) & (rec.time <= to))
    need = max(MIN_STANCE_SAMPLES, SAMPLES_PER_PARAMETER * n_fitted)
    if inside.size < need:
        raise InputError(f"{source}: stance {number} ({hs:.3f}-{to:.3f} s) has only {inside.size} samples "
                         f"({1 / step:.0f} Hz), need at least {need}")
    T = to - hs
    index = np.flatnonzero((rec.time >= hs - shift) & (rec.time <= hs + end_fraction * T))
    stretch = max(DURATION_SAMPLES * step, DURATION_MIN_S)
    upper = stretch + CROPPED_END_EXTRA_FRACTION * T if e.cut_end else None
    share_time = share = mask = unclipped = None
    completion: list[dict] = []
    if rec.contra is not None:
        near = (rec.time >= hs - shift) & (rec.time <= to + stretch)
        share_time = np.unique(np.concatenate(([-shift], rec.time[near] - hs, [T + (upper or stretch)])))
        w = share_from_contra(np.asarray(rec.contra, dtype=float), weight)
        share = np.interp(share_time + hs, rec.time, w)
        contra = np.interp(share_time + hs, rec.time, rec.contra)
        unclipped = 1.0 - contra / weight
        share, completion, mask = contralateral.complete(share_time, share, contra, T, g, weight, not e.cut_end)
        for c in completion:
            t0, t1 = c["span_after_heel_strike_s"]
            c["span_s"] = [hs + t0, hs + t1]
            c["fitted_samples"] = int(np.count_nonzero((rec.time[index] - hs >= t0) & (rec.time[index] - hs <= t1)))
    force = np.array(rec.force[index], dtype=float)
    sigma = noise_sigma(np.array(rec.force[inside], dtype=float))
    return StanceWindow(number, hs, T, index, rec.time[index] - hs, force, sigma, share_time, share, shift, stretch,
                  upper, step, rec.path, mass_kg, e.assumptions, tuple(completion), mask, unclipped)
