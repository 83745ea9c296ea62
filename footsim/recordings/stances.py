"""The stance detector: stance phases of a vertical ground reaction force, their heel strike and toe-off,
the body mass from whole strides, and the weight share from the other plate.

    found = stances.detect(time, force)              # every Stance in order (fragments included)
    pairs = stances.detect_stances(time, force)      # [(i0, i1)] of the complete stances
    mass, how = stances.estimate_body_mass(time, force, contra)
    mass, how = stances.body_mass(rec, None, 9.81)   # a recording's: given (checked) or estimated

A stance is found where the force exceeds the contact threshold (5 % of its robust peak, at
least 20 N) for at least 0.2 s; runs split by a dip below it without a quiet stretch between them
(after an impact transient, before toe-off) are one stance. Its heel strike is the force onset:
between the last sample at or below ``L = max(2 % of the stance's peak, 10 N, 3 x the swing noise)``
(2 x at the toe-off) after the swing
(40 ms below ``L`` on a 10 ms running median; 20 ms after a toe-off) and the first above it, the line through both
samples extrapolated to zero force; the toe-off likewise. A stance the recording starts or ends
in is cropped: its edge is assumed (one line in :attr:`Stance.assumptions`) or it is a fragment
(:attr:`Stance.reason`). The definitions and their reasons are in docs/identification.md
("Stance windows and inputs", "Cropped recordings").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footsim.errors import InputError
from footsim.recordings.recording import Recording

THRESHOLD_FRACTION = 0.05  # of the robust peak force
PEAK_PERCENTILE = 99.0
MIN_THRESHOLD_N = 20.0
MIN_STANCE_S = 0.1
"""[s] the shortest stance detected: sprinting contacts last 0.1 s, running ones 0.15-0.3 s."""
ONSET_FRACTION = 0.02
"""Onset level for heel strike and toe-off, as a fraction of the stance's peak force."""
ONSET_MIN_N = 10.0
ONSET_NOISE_FACTOR = 3.0
"""... and at least 3 standard deviations of the plate's swing noise (:func:`swing_noise`) at the heel
strike: below it, a 10 ms running median of noise crosses the level by chance (at 500 Hz with 1.5 %
noise, 2 % of the peak let 6 of 20 heel strikes or toe-offs of a stance come more than 1.5 samples
early or late, one 23 ms early; 2 sigma still 2 of 40) ..."""
TOE_OFF_NOISE_FACTOR = 2.0
"""... and 2 at the toe-off, where the force may end in a tail of a few noise levels (a model stance
ending at 30-50 N lost its last 16 ms at 3 sigma; the unloading is slow, so a chance crossing moves
the toe-off by less)."""
ONSET_MEDIAN_S = 0.01
"""[s] width of the running median that locates the onset (not the extrapolation)."""
ONSET_QUIET_S = 0.04
"""[s] the foot counts as in the air when the running median stays below the onset level this long:
longer than the dip after a walking heel strike's transient (the foot's impact, then 15-20 N for
about 20 ms before the loading rises), which over 20 ms passed for the swing in 2 of 30 synthetic
walks at 1 kHz with 1.5 % noise and put the heel strike 34 ms late; shorter than a running
flight (50 ms and more)."""
TOE_OFF_QUIET_S = 0.02
"""[s] ... and after a toe-off, where no transient follows, this long: at the toe-off's lower level
(2 sigma) a 40 ms wait for a quiet running median let the noise put one walk's toe-off of 30 at
500 Hz 31 ms late."""
CROPPED_START_MAX_FRACTION = 0.15
"""A recording that starts inside a stance is used when its first sample is below 15 % of the
stance's peak (still in the loading's first milliseconds); the heel strike is extrapolated."""
CROPPED_EXTRAPOLATION_MAX_S = 0.03
"""[s] the extrapolated heel strike lies at most this far before the first sample."""
CROPPED_END_MAX_FRACTION = 0.5
"""A recording that ends inside a stance is used when its last sample is below half the stance's
peak (the unloading has begun)."""
CROPPED_END_EXTRA_FRACTION = 0.15
"""A stance cut off by the recording's end may have lasted up to 15 % longer than recorded (the
fit stretches its duration that far)."""
MASS_RANGE_KG = (10.0, 400.0)
"""A body mass in kilograms lies in this range."""
PLATEAU_SPAN = (0.2, 0.8)
"""The middle of a stance, as fractions of its samples above the contact threshold."""
PLATEAU_BODY_WEIGHTS = (0.6, 1.3)
"""A walking stance's plateau lies within these multiples of the body weight."""


@dataclass(frozen=True)
class Stance:
    """One stance: the samples above the contact threshold, and its edges or why they are not known.

    Attributes
    ----------
    start, stop : int
        The index range [start, stop) where the force exceeds the contact threshold.
    cut_start, cut_end : bool
        The range begins at the recording's first sample, ends at its last.
    heel_strike_s, toe_off_s : float or None
        The edges [s, the recording's clock]; None where not found (see ``reason``).
    heel_strike_note, toe_off_note : str or None
        What was assumed to find a cropped edge (None: found after 40 ms of swing).
    extrapolated_s : float
        [s] how far the heel strike lies before the recording's first sample.
    force_at_end : bool
        The recording ends before the force returns to zero (toe-off assumed at the last sample).
    reason : str or None
        Why the stance cannot be used (its heel strike or toe-off is not known), else None.
    """

    start: int
    stop: int
    cut_start: bool
    cut_end: bool
    heel_strike_s: float | None
    toe_off_s: float | None
    heel_strike_note: str | None = None
    toe_off_note: str | None = None
    extrapolated_s: float = 0.0
    force_at_end: bool = False
    reason: str | None = None

    @property
    def assumptions(self) -> tuple[str, ...]:
        """What was assumed about a cropped start or end, one line each."""
        return tuple(n for n in (self.heel_strike_note, self.toe_off_note) if n)

    @property
    def complete(self) -> bool:
        """Preceded and followed by swing: both edges found, nothing assumed."""
        return self.reason is None and not self.assumptions

    @property
    def fragment(self) -> bool:
        """Cut off in mid-stance by the recording's start or end: no stance number."""
        return (self.cut_start or self.cut_end) and self.reason is not None


def contact_threshold(force: np.ndarray) -> float:
    """Default contact threshold [N]: 5 % of the robust peak (99th percentile), at least 20 N."""
    return max(THRESHOLD_FRACTION * float(np.percentile(force, PEAK_PERCENTILE)), MIN_THRESHOLD_N)


def detect(
    time: np.ndarray,
    force: np.ndarray,
    threshold_N: float | None = None,
    min_duration_s: float = MIN_STANCE_S,
) -> list[Stance]:
    """Every stance of the recording in order, fragments included (module docstring).

    Parameters
    ----------
    time, force : numpy.ndarray
        Time [s], strictly increasing, and the vertical force [N] of one foot.
    threshold_N : float, optional
        Contact threshold [N]; default :func:`contact_threshold`.
    min_duration_s : float
        Stances shorter than this above the threshold are dropped (cut ones are kept whatever
        their length: their duration is not known).

    Returns
    -------
    list of Stance
    """
    time, force = _signal(time, force)
    threshold = contact_threshold(force) if threshold_N is None else float(threshold_N)
    median = running_median(time, force)
    noise = swing_noise(force, threshold)
    runs = _merged(time, force, median, _long_runs(time, force, threshold, min_duration_s), noise)
    n = len(force)
    out = []
    for k, (i0, i1) in enumerate(runs):
        lo = runs[k - 1][1] if k > 0 else 0
        hi = runs[k + 1][0] if k + 1 < len(runs) else n
        out.append(_stance(time, force, median, i0, i1, lo, hi, noise))
    return out


def swing_noise(force: np.ndarray, threshold_N: float) -> float:
    """The plate's noise [N, standard deviation] in the swing: ``1.4826 MAD(diff(F)) / sqrt(2)`` over
    the pairs of consecutive samples below the contact threshold (0 without such samples)."""
    force = np.asarray(force, dtype=float)
    low = (force[1:] <= threshold_N) & (force[:-1] <= threshold_N)
    d = np.diff(force)[low]
    if d.size < 10:
        return 0.0
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def onset_level(peak_N: float, noise_N: float = 0.0, factor: float = ONSET_NOISE_FACTOR) -> float:
    """The level ``L`` [N] of the heel strike (and, with ``factor`` :data:`TOE_OFF_NOISE_FACTOR`, of the
    toe-off): 2 % of the stance's peak, at least 10 N and ``factor`` standard deviations of the swing
    noise ``noise_N``."""
    return max(ONSET_FRACTION * peak_N, ONSET_MIN_N, factor * noise_N)


def numbered(time: np.ndarray, force: np.ndarray, source: str = "") -> tuple[list[Stance], list[Stance]]:
    """The stances that get a number (all but the fragments) and the fragments; an InputError naming
    ``source`` (the recording) when there is no numbered stance."""
    found = detect(time, force)
    stances = [s for s in found if not s.fragment]
    fragments = [s for s in found if s.fragment]
    if not stances:
        raise _none_found(source, contact_threshold(np.asarray(force, dtype=float)), MIN_STANCE_S, fragments)
    return stances, fragments


def detect_stances(
    time: np.ndarray,
    force: np.ndarray,
    threshold_N: float | None = None,
    min_duration_s: float = MIN_STANCE_S,
    source: str = "",
) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) above the threshold of the complete stances (:attr:`Stance.complete`).

    Stances cut off by either end of the recording (or without swing before or after) and
    stances shorter than ``min_duration_s`` are dropped; ``source`` names the recording in the
    error message.
    """
    found = detect(time, force, threshold_N, min_duration_s)
    pairs = [(s.start, s.stop) for s in found if s.complete]
    if not pairs:
        threshold = contact_threshold(np.asarray(force, dtype=float)) if threshold_N is None else float(threshold_N)
        raise _none_found(source, threshold, min_duration_s, [])
    return pairs


def heel_strikes(
    time: np.ndarray,
    force: np.ndarray,
    threshold_N: float | None = None,
    min_duration_s: float = MIN_STANCE_S,
) -> np.ndarray:
    """Indices of the heel strikes as sampled: the first sample above the contact threshold of each
    stance whose heel strike is found after swing, including a stance cut off by the end.

    The strides of :func:`estimate_body_mass` run from one to the next: any fixed phase of the
    stance bounds whole strides, and the rise through the threshold is the steepest one
    (footsim/data/walk_template.csv is derived with it).
    """
    found = detect(time, force, threshold_N, min_duration_s)
    return np.array([s.start for s in found if s.heel_strike_s is not None and s.heel_strike_note is None], dtype=int)


def estimate_body_mass(
    time: np.ndarray,
    force: np.ndarray,
    contra: np.ndarray | None = None,
    g: float = 9.81,
    source: str = "",
) -> tuple[float, str]:
    """Body mass [kg] from whole strides (heel strike to heel strike of ``force``), and how it was found.

    Over whole strides the mean total vertical force equals body weight. With ``contra``
    both feet are summed; without it one foot carries half of it (symmetric gait assumed).
    """
    time, force = _signal(time, force)
    strikes = heel_strikes(time, force)
    strides = len(strikes) - 1
    needed = 1 if contra is not None else 2
    if strides < needed:
        feet = "both feet" if contra is not None else "one foot"
        raise InputError(
            f"{source or 'force signal'}: {_strides(strides)} (heel strike to heel strike), "
            f"need at least {needed} to estimate the body mass from {feet}"
        )
    window = slice(strikes[0], strikes[-1] + 1)
    duration = float(time[strikes[-1]] - time[strikes[0]])
    span = f"{_strides(strides)} ({duration:.2f} s, heel strike to heel strike)"
    if contra is None:
        mean = np.trapezoid(force[window], time[window]) / duration
        method = f"Twice the mean vertical force of one foot over {span} divided by g, assuming a symmetric gait."
        return 2.0 * mean / g, method
    _, contra = _signal(time, contra)
    mean = np.trapezoid(force[window] + contra[window], time[window]) / duration
    return mean / g, f"Mean vertical force of both feet over {span} divided by g."


def body_mass(rec: Recording, mass: float | None, g: float) -> tuple[float, str]:
    """The body mass [kg] of a recording and where it came from: ``mass``, the one the file stores
    (:attr:`Recording.stored_mass_kg`), or estimated from whole strides.

    Raises
    ------
    InputError
        ``mass`` outside 10-400 kg, too few strides for an estimate, or an implausible one.
    """
    lo, hi = MASS_RANGE_KG
    if mass is not None:
        if not (np.isfinite(mass) and lo <= mass <= hi):
            raise InputError(f"$mass {mass:g}: a body mass in kilograms lies between {lo:g} and {hi:g}")
        return float(mass), "given ($mass)"
    if rec.stored_mass_kg is not None:
        if not lo <= rec.stored_mass_kg <= hi:
            raise InputError(f"{rec.path}: the body mass the file stores ({rec.stored_mass_source}) is "
                             f"{rec.stored_mass_kg:g} kg, not between {lo:g} and {hi:g}; give it with $mass KG")
        return float(rec.stored_mass_kg), f"read from the file ({rec.stored_mass_source})"
    try:
        estimate, method = estimate_body_mass(rec.time, rec.force, rec.contra, g, source=rec.path)
    except InputError as exc:
        raise InputError(f"{exc.template}; give the body mass with $mass KG") from None
    if not lo <= estimate <= hi:
        raise InputError(f"{rec.path}: estimated body mass {estimate:.3g} kg is implausible; "
                         "give it with $mass KG")
    return float(estimate), f"estimated: {method}"


def plateau_warning(rec: Recording, found: list[Stance], mass_kg: float, g: float) -> str | None:
    """A warning when the force contradicts the body mass: the median force over the middle
    (:data:`PLATEAU_SPAN`) of the usable stances outside :data:`PLATEAU_BODY_WEIGHTS` body weights."""
    inner = [rec.force[s.start + int(PLATEAU_SPAN[0] * (s.stop - s.start)):
                       s.start + int(PLATEAU_SPAN[1] * (s.stop - s.start))] for s in found if s.reason is None]
    inner = [x for x in inner if x.size]
    if not inner:
        return None
    ratio = float(np.median(np.concatenate(inner))) / (mass_kg * g)
    lo, hi = PLATEAU_BODY_WEIGHTS
    if lo <= ratio <= hi:
        return None
    return (f"{rec.path}: the stance force's plateau (median over {100 * PLATEAU_SPAN[0]:.0f}-"
            f"{100 * PLATEAU_SPAN[1]:.0f} % of the stance) is {ratio:.2f} body weights of {mass_kg:.1f} kg, "
            f"outside the {lo:g}-{hi:g} of walking: the body mass or the force's scale is wrong, or this is no walk")


def effective_mass_max(mass_kg: float, values: dict[str, float], source: str) -> float:
    """M_max = body mass - m_p [kg] of a recording (``source``), refused where it leaves nothing above M_min."""
    m_max = mass_kg - values["m_p"]
    if not m_max > values["M_min"]:
        raise InputError(f"{source}: body mass {mass_kg:g} kg leaves no effective mass above M_min with m_p = "
                         f"{values['m_p']:g} kg")
    return m_max


def select(count: int, which: str, source: str, cropped: int = 0) -> list[int]:
    """0-based indices of the stances chosen by ``which``: a 1-based number K or ``"all"``;
    ``source`` names the recording, ``cropped`` how many of its ``count`` stances are cropped."""
    if which == "all":
        return list(range(count))
    try:
        k = int(which)
    except ValueError:
        raise InputError(f"$stance {which!r}: give a stance number (1-{count}) or 'all'") from None
    if not 1 <= k <= count:
        what = (f"{count} complete stance{'s' * (count != 1)}" if not cropped
                else f"{count} stance{'s' * (count != 1)} ({cropped} cropped)")
        raise InputError(f"$stance {k}: {source} has {what} (1-{count})")
    return [k - 1]


def weight_share(force: np.ndarray, contra: np.ndarray, body_weight_N: float) -> np.ndarray:
    """Share of body weight on the prosthetic side: the share the other foot does not carry.

    ``clip(1 - contra / body_weight_N, 0, 1)``; ``force`` only fixes the expected shape.
    """
    force, contra = np.asarray(force, dtype=float), np.asarray(contra, dtype=float)
    if force.shape != contra.shape:
        raise ValueError(f"force and contra differ in shape: {force.shape} and {contra.shape}")
    if not body_weight_N > 0:
        raise InputError(f"body weight must be positive, got {body_weight_N} N")
    return np.clip(1.0 - contra / body_weight_N, 0.0, 1.0)


def median_window(time: np.ndarray) -> int:
    """The running median's window in samples: about ONSET_MEDIAN_S, odd, at least 1."""
    step = float(np.median(np.diff(time))) if len(time) > 1 else 1.0
    return 2 * max(int(round(ONSET_MEDIAN_S / step / 2)), 0) + 1


def running_median(time: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Running median of ``force`` over :func:`median_window` samples."""
    half = median_window(time) // 2
    if half < 1:
        return np.asarray(force, dtype=float)
    padded = np.pad(np.asarray(force, dtype=float), half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
    return np.median(windows, axis=1)


def none_usable(source: str) -> InputError:
    """The error for a recording (``source``) none of whose numbered stances has both edges."""
    return InputError(f"{source}: no stance is preceded by {ONSET_QUIET_S * 1e3:.0f} ms and followed by "
                      f"{TOE_OFF_QUIET_S * 1e3:.0f} ms "
                      "of swing (the foot in the air) or cropped near its heel strike")


def _none_found(source: str, threshold: float, min_duration_s: float, fragments: list[Stance]) -> InputError:
    """No usable stance: the one message, with why the first fragment cannot be used."""
    extra = f"; {fragments[0].reason}" if fragments else ""
    return InputError(f"{source or 'force signal'}: no complete stance (force above {threshold:.0f} N for at "
                      f"least {min_duration_s:g} s, not cut off by the start or end){extra}")


def _strides(count: int) -> str:
    """'1 whole stride', '3 whole strides'."""
    count = max(count, 0)
    return f"{count} whole stride{'s' * (count != 1)}"


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The index ranges [i0, i1) where ``mask`` holds, in order."""
    edges = np.flatnonzero(np.diff(np.concatenate(([False], np.asarray(mask, dtype=bool), [False])).astype(np.int8)))
    return [(int(i0), int(i1)) for i0, i1 in zip(edges[::2], edges[1::2])]


def _long_runs(time: np.ndarray, force: np.ndarray, threshold: float, min_duration_s: float
               ) -> list[tuple[int, int]]:
    """The runs above the threshold that last ``min_duration_s`` or touch an end of the recording."""
    n = len(force)
    return [(i0, i1) for i0, i1 in runs(force > threshold)
            if i0 == 0 or i1 == n or time[i1] - time[i0] >= min_duration_s]


def _quiet_width(time: np.ndarray, quiet_s: float = ONSET_QUIET_S) -> int:
    """``quiet_s`` (:data:`ONSET_QUIET_S`) in samples, at least 2."""
    return max(2, int(round(quiet_s / float(np.median(np.diff(time))))))


def _merged(time: np.ndarray, force: np.ndarray, median: np.ndarray, runs: list[tuple[int, int]],
            noise: float = 0.0) -> list[tuple[int, int]]:
    """Runs joined where the force between them never goes quiet (a stance whose force hovers about
    the threshold, e.g. after an impact transient or before toe-off); ``median``: the force's
    :func:`running_median`, ``noise``: its :func:`swing_noise`."""
    if not runs:
        return runs
    width = _quiet_width(time)
    out = [list(runs[0])]
    for i0, i1 in runs[1:]:
        a = out[-1][1]
        level = onset_level(float(max(np.max(force[out[-1][0]:a]), np.max(force[i0:i1]))), noise)
        quiet = median[a:i0] <= level
        stretch = np.lib.stride_tricks.sliding_window_view(quiet, width).all(axis=1).any() if quiet.size >= width else False
        if stretch:
            out.append([i0, i1])
        else:
            out[-1][1] = i1
    return [(i0, i1) for i0, i1 in out]


def _zero_crossing(t: np.ndarray, f: np.ndarray, a: int, b: int) -> float:
    """Where the line through samples a and b reaches zero force, clamped to [t_a, t_b]."""
    lo, hi = sorted((a, b))
    if f[b] == f[a]:
        return float(t[a])
    tz = t[a] - f[a] * (t[b] - t[a]) / (f[b] - f[a])
    return float(np.clip(tz, t[lo], t[hi]))


def _stance(time: np.ndarray, force: np.ndarray, median: np.ndarray, i0: int, i1: int, lo: int, hi: int,
            noise: float = 0.0) -> Stance:
    """The stance [i0, i1) between the previous stance's end ``lo`` and the next one's start ``hi``.

    Outwards from the stance, the onset is the first sample above the level ``L`` after a quiet
    stretch of :data:`ONSET_QUIET_S` (the swing), judged on a running median; the extrapolation to
    zero force uses the raw samples. Where the recording begins or ends first, the stance is
    cropped."""
    n = len(force)
    peak = float(np.max(force[i0:i1]))
    level = onset_level(peak, noise)
    quiet = median <= level
    level_to = onset_level(peak, noise, TOE_OFF_NOISE_FACTOR)
    quiet_to = median <= level_to
    width = _quiet_width(time)
    hs: float | None = None
    hs_note = reason = None
    extrapolated = 0.0
    a = i0
    while a - width >= lo and not np.all(quiet[a - width:a]):
        a -= 1
    if a - width >= lo:
        while quiet[a] and a < i0:
            a += 1
        hs = _zero_crossing(time, force, a - 1, a)
    elif lo > 0:
        reason = f"not preceded by {ONSET_QUIET_S * 1e3:.0f} ms of swing"
    else:
        start = _cropped_start(time, force, i0, level, peak, quiet)
        if isinstance(start, str):
            reason = start
        else:
            hs, hs_note = start
            extrapolated = max(float(time[0]) - hs, 0.0)
    to: float | None = None
    to_note = None
    force_at_end = False
    b = i1 - 1
    width_to = _quiet_width(time, TOE_OFF_QUIET_S)
    while b + 1 + width_to <= hi and not np.all(quiet_to[b + 1:b + 1 + width_to]):
        b += 1
    if b + 1 + width_to <= hi:
        while quiet_to[b] and b > i1 - 1:
            b -= 1
        to = _zero_crossing(time, force, b + 1, b)
    elif hi < n:
        reason = reason or f"not followed by {TOE_OFF_QUIET_S * 1e3:.0f} ms of swing"
    else:
        end = _cropped_end(time, force, i1, level_to, peak, quiet_to)
        if isinstance(end, str):
            reason = reason or end
        else:
            to, to_note, force_at_end = end
    return Stance(i0, i1, i0 == 0, i1 == n, hs, to, hs_note, to_note, extrapolated, force_at_end, reason)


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


def _signal(time: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both as 1-D float arrays of the same length."""
    time, force = np.asarray(time, dtype=float), np.asarray(force, dtype=float)
    if time.ndim != 1 or time.shape != force.shape:
        raise ValueError(f"time and force must be 1-D arrays of one length: {time.shape}, {force.shape}")
    return time, force
