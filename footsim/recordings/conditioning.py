"""What footsim does to a recording before it detects stances and fits: the time base, zero offsets, filters.

    rec = conditioning.read("walk.c3d", RecordingOptions(lowpass=50.0))   # read, then condition()
    rec = conditioning.condition(rec, RecordingOptions(zero=False))       # a Recording already read
    rec.conditioning     # what was done (identified.json's "conditioning"); rec.notes: the warnings

In this order (docs/identification.md, "What footsim does to a recording before fitting it"):

1. **Time base.** A time column whose steps go back or repeat, jump by more than
   :data:`JUMP_FACTOR` x the median step, or whose rate varies by more than :data:`JITTER_FRACTION`
   (over :data:`RATE_WINDOW` steps) is refused by the reader (:func:`time_problem`, naming the line); ``resample`` HZ interpolates the
   recording linearly onto a uniform grid instead (a warning).
2. **Zero offsets.** Each plate's offset is the median of its unloaded samples (:func:`offset`: the
   flat stretches of the running median near its lowest level, then within a band of its noise
   about that offset on both sides: the swing phases) and is subtracted
   (``zero=False`` keeps the raw force). A plate that never unloads keeps its force (a warning). A
   plate no foot touches (its running median varies by less than :data:`UNTOUCHED_RANGE_N`) is not
   the other foot's force: the recording is used without an other plate (a warning).
3. **Low-pass filters.** A zero-lag Butterworth low-pass of order :data:`ORDER` (scipy.signal
   ``butter(output="sos")`` run forwards and backwards by ``sosfiltfilt``): ``lowpass`` HZ on the
   fitted force and ``contra_lowpass`` HZ on the other plate (0: none); by default neither
   (:data:`LOWPASS_DEFAULT_HZ`, :data:`CONTRA_LOWPASS_DEFAULT_HZ`).
"""
from __future__ import annotations

import math

import dataclasses
from dataclasses import dataclass

import numpy as np

from footsim.errors import InputError
from footsim.recordings import stances
from footsim.recordings.options import RecordingOptions
from footsim.recordings.recording import MIN_SAMPLES, Recording, frozen

JUMP_FACTOR = 5.0
"""A time step more than this many median steps is a gap in the recording."""
JITTER_FRACTION = 0.01
"""The sampling varies where the mean step over RATE_WINDOW steps is off the median step by more than
this fraction of it."""
RATE_WINDOW = 50
"""Steps a sampling rate is measured over: the jitter of single time stamps around a uniform clock
(the bundled treadmill file's steps lie within 8.7-11.2 ms of its 10 ms, its times within 1.3 ms of a
uniform grid) averages out, a change of the rate does not."""
ORDER = 4
"""Order of the Butterworth low-pass (the zero-lag pass doubles its attenuation, not its order)."""
LOWPASS_DEFAULT_HZ: float | None = None
"""The fitted force is not filtered by default: the fit's noise model wants its white noise, and the
impact's rise is where the parameters are (docs/identification.md, the measurements)."""
CONTRA_LOWPASS_DEFAULT_HZ: float | None = None
"""The other plate's force is not filtered by default either: 20-30 Hz changed the fitted values by
less than the seeds scatter, 8 Hz biased them by 10-80 %, and the filter's overshoot where the other
foot leaves its plate lifts w(t) above 1 (docs/identification.md, the measurements)."""
UNTOUCHED_RANGE_N = 50.0
"""[N] a plate whose running median varies by less than this carries no foot (only offset and noise)."""
UNLOADED_BAND_FRACTION = 0.02
UNLOADED_BAND_MIN_N = 10.0
"""The unloaded samples lie within max(2 % of the plate's range, 10 N) of its lowest running median."""
UNLOADED_BAND_SDS = 4.0
"""... and then within 4 standard deviations of the running median's noise of the offset found so far,
on both sides (:func:`_band`). A band above the lowest level alone cut off the noise's upper half
where the noise is comparable to the band, and the median of what was left lay below the offset:
with 1.5 % noise, over 30 synthetic recordings each (runners' prosthesis plate at 500 Hz and 1 kHz,
walkers' likewise), the offset came out -6.7, -1.0, -2.6 and -0.5 N on average; now -0.2, +0.0,
-0.1 and -0.1 N (standard deviations 1.2, 0.8, 0.6, 0.4 N). A bias of -6.7 N over a running stance of
130 samples with 19 N of noise weighs as much as 3 standard errors of the force's mean."""
OFFSET_PASSES = 3
"""Passes of the symmetric band (each about the previous pass's offset)."""
UNLOADED_EDGE_S = 0.02
"""[s] the ends of each unloaded stretch left out of the symmetric passes: where the running median
is still low but the force already rising or falling (a heel strike or toe-off)."""
UNLOADED_MIN_S = 0.05
"""[s] a plate is unloaded when at least this long in all, in stretches of at least ONSET_QUIET_S."""
OFFSET_MAX_FRACTION = 0.25
"""An offset is at most this fraction of the plate's robust peak: a higher floor is a load, not an offset."""


@dataclass(frozen=True)
class Offset:
    """A plate's zero offset and the samples it was estimated from."""

    value_N: float           # the median of the unloaded samples (0 where none)
    samples: int             # how many unloaded samples
    unloaded: bool           # the plate unloads (the offset can be estimated)
    untouched: bool          # no foot touches the plate

    def json(self, subtracted: bool) -> dict:
        return {"value_N": self.value_N if self.unloaded else None, "samples": self.samples,
                "subtracted": subtracted}


def time_problem(time: np.ndarray, resolution: float = 0.0) -> tuple[int, str] | None:
    """The first bad step of a time column [s]: (index of the later sample, what is wrong), or None.

    Steps that go back or repeat, a step above :data:`JUMP_FACTOR` x the median, or a sampling rate
    that varies: the mean step over :data:`RATE_WINDOW` steps off its median over the recording by more than
    :data:`JITTER_FRACTION` of it (plus 1.5 ``resolution`` [s], the rounding of the written times, over
    the window).
    """
    steps = np.diff(np.asarray(time, dtype=float))
    if steps.size == 0:
        return None
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0])
        if steps[k] == 0:
            return k + 1, f"duplicate time {time[k]:g} s (as the sample before)"
        return k + 1, f"time goes back from {time[k]:g} s to {time[k + 1]:g} s"
    median = float(np.median(steps))
    jump = np.flatnonzero(steps > JUMP_FACTOR * median)
    if jump.size:
        k = int(jump[0])
        return k + 1, (f"time jumps from {time[k]:g} s to {time[k + 1]:g} s ({steps[k] / median:.3g} x the median "
                       f"step {median:g} s): a gap in the recording")
    w = min(RATE_WINDOW, steps.size)
    mean = (time[w:] - time[:-w]) / w
    typical = float(np.median(mean))
    off = np.flatnonzero(np.abs(mean - typical) > JITTER_FRACTION * typical + 1.5 * resolution / w)
    if off.size:
        k = int(off[0])
        return k + w, (f"the sampling rate varies: the {w} steps from {time[k]:g} s to {time[k + w]:g} s average "
                       f"{mean[k]:.4g} s, {100 * abs(mean[k] - typical) / typical:.3g} % off the typical "
                       f"{typical:.4g} s (more than {100 * JITTER_FRACTION:g} %)")
    return None


def resampled(rec: Recording, rate_hz: float) -> Recording:
    """``rec`` linearly interpolated onto a uniform grid of ``rate_hz`` [Hz] over its time span, with a note."""
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"$resample {rate_hz:g}: give a positive sampling rate in Hz")
    t0, t1 = float(rec.time[0]), float(rec.time[-1])
    time = t0 + np.arange(int(np.floor((t1 - t0) * rate_hz + 1e-9)) + 1) / rate_hz
    if time.size < MIN_SAMPLES:
        raise InputError(f"{rec.path}: $resample {rate_hz:g} Hz leaves {time.size} samples over "
                         f"{t1 - t0:.3g} s, need at least {MIN_SAMPLES}")
    force = np.interp(time, rec.time, rec.force)
    contra = None if rec.contra is None else np.interp(time, rec.time, rec.contra)
    steps = np.diff(rec.time)
    note = (f"resampled to {rate_hz:g} Hz by linear interpolation ({rec.time.size} samples, steps "
            f"{steps.min():.4g}-{steps.max():.4g} s, to {time.size})")
    return dataclasses.replace(rec, time=frozen(time), force=frozen(force), contra=frozen(contra),
                               notes=(*rec.notes, note))


def offset(time: np.ndarray, force: np.ndarray) -> Offset:
    """A plate's zero offset [N] (module docstring, step 2): the median of the samples near the
    lowest level of the running median (within max(2 % of its range, :func:`_band`)) in stretches of
    at least :data:`stances.ONSET_QUIET_S`, then
    (:data:`OFFSET_PASSES` times) of those whose running median lies within :func:`_band` of that
    offset on both sides, each stretch without its :data:`UNLOADED_EDGE_S` ends."""
    time, force = np.asarray(time, dtype=float), np.asarray(force, dtype=float)
    median = stances.running_median(time, force)
    low, high = float(np.percentile(median, 1.0)), float(np.percentile(median, 99.0))
    if high - low < UNTOUCHED_RANGE_N:
        return Offset(float(np.median(force)), force.size, True, True)
    step = float(np.median(np.diff(time)))
    width = max(int(round(stances.ONSET_QUIET_S / step)), 1)
    half = _band(time, force)
    quiet = _long_stretches(median <= low + max(UNLOADED_BAND_FRACTION * (high - low), half), width)
    value = float(np.median(force[quiet])) if np.any(quiet) else 0.0
    if np.any(quiet):
        edge = int(round(UNLOADED_EDGE_S / step))
        for _ in range(OFFSET_PASSES):
            around = _eroded(_long_stretches(np.abs(median - value) <= half, width), edge)
            if not np.any(around):
                break
            quiet, value = around, float(np.median(force[around]))
    count = int(np.count_nonzero(quiet))
    unloaded = count * step >= UNLOADED_MIN_S and abs(value) <= OFFSET_MAX_FRACTION * max(high, 1.0)
    return Offset(value if unloaded else 0.0, count if unloaded else 0, unloaded, False)


def median_sd(sigma: float, samples: int) -> float:
    """The standard deviation of the median of ``samples`` values of white noise ``sigma``,
    ``1.2533 sigma / sqrt(samples)`` (1.2533: sqrt(pi / 2); 0 without samples)."""
    return 1.2533 * sigma / math.sqrt(samples) if samples > 0 else 0.0


def _band(time: np.ndarray, force: np.ndarray) -> float:
    """[N] the half-width of the unloaded samples' band about the offset: :data:`UNLOADED_BAND_SDS`
    standard deviations of the running median of the plate's noise (:func:`median_sd` over
    :func:`stances.median_window` samples, sigma the swing's noise, :func:`stances.swing_noise`), at
    least :data:`UNLOADED_BAND_MIN_N`."""
    sigma = stances.swing_noise(force, stances.contact_threshold(force))
    return max(UNLOADED_BAND_MIN_N, UNLOADED_BAND_SDS * median_sd(sigma, stances.median_window(time)))


def lowpass(time: np.ndarray, force: np.ndarray, cutoff_hz: float, name: str = "lowpass") -> np.ndarray:
    """``force`` through a zero-lag Butterworth low-pass of order :data:`ORDER` at ``cutoff_hz`` [Hz]
    (``sosfiltfilt``: no phase shift); ``name`` is the argument an error names."""
    from scipy import signal
    rate = 1.0 / float(np.median(np.diff(time)))
    if not (np.isfinite(cutoff_hz) and 0 < cutoff_hz < rate / 2):
        raise InputError(f"${name} {cutoff_hz:g}: give a cut-off in Hz between 0 and half the sampling rate "
                         f"({rate / 2:.4g} Hz)")
    sos = signal.butter(ORDER, cutoff_hz, btype="low", output="sos", fs=rate)
    padlen = min(3 * (2 * len(sos) + 1), force.size - 1)
    return signal.sosfiltfilt(sos, np.asarray(force, dtype=float), padlen=padlen)


def filter_json(cutoff_hz: float | None, default: bool) -> dict | None:
    """How one plate was filtered, for identified.json (None: not filtered)."""
    if cutoff_hz is None:
        return None
    return {"cutoff_Hz": cutoff_hz, "type": f"Butterworth low-pass, order {ORDER}, zero-lag "
            "(scipy.signal.butter output='sos', sosfiltfilt: forwards and backwards)",
            "source": "default" if default else "given"}


def condition(rec: Recording, options: RecordingOptions) -> Recording:
    """``rec`` with its time base, offsets and filters as ``options`` say (module docstring); what was
    done in ``.conditioning``, the warnings in ``.notes``."""
    o = options
    report: dict = {"time": "as recorded (uniform sampling checked)"}
    if o.resample is not None:
        rec = resampled(rec, float(o.resample))
        report["time"] = rec.notes[-1]
    notes = list(rec.notes)
    zero = o.zero is not False
    force, contra, contra_label = np.array(rec.force, dtype=float), rec.contra, rec.contra_label
    off = offset(rec.time, force)
    offsets = {"force": off.json(zero and off.unloaded)}
    if zero and off.unloaded:
        force -= off.value_N
    elif zero:
        notes.append(f"{rec.force_label} never unloads (no {1e3 * UNLOADED_MIN_S:.0f} ms of swing near its lowest "
                     "level): its offset is not known and its force is used as recorded")
    if contra is not None:
        c_off = offset(rec.time, contra)
        if c_off.untouched:
            notes.append(f"{rec.contra_label} carries no foot (its force varies by less than "
                         f"{UNTOUCHED_RANGE_N:g} N: only offset and noise): used as no other plate, M(t) from "
                         "the walking template")
            offsets["contra"] = dict(c_off.json(False), untouched=True)
            contra, contra_label = None, None
        else:
            contra = np.array(contra, dtype=float)
            offsets["contra"] = c_off.json(zero and c_off.unloaded)
            if zero and c_off.unloaded:
                contra -= c_off.value_N
            elif zero:
                notes.append(f"{rec.contra_label} never unloads: its offset is not known and its force is used "
                             "as recorded")
    report["offsets"] = offsets
    report["zeroing"] = ("each plate's offset (the median of its unloaded samples, the swing phases) subtracted"
                         if zero else "off: the raw force ($zero)")
    cut = o.lowpass if o.lowpass is not None else LOWPASS_DEFAULT_HZ
    if cut is not None:
        force = lowpass(rec.time, force, float(cut), "lowpass")
    filters = {"force": filter_json(cut, o.lowpass is None)}
    if contra is not None:
        c_cut = _contra_cutoff(rec, o, notes)
        if c_cut is not None:
            contra = lowpass(rec.time, contra, c_cut, "contra_lowpass")
        filters["contra"] = filter_json(c_cut, o.contra_lowpass is None)
    report["filters"] = filters
    report["warnings"] = list(notes)
    return dataclasses.replace(rec, force=frozen(force), contra=frozen(contra), contra_label=contra_label,
                               notes=tuple(notes), conditioning=report)


def read(path: str, options: RecordingOptions) -> Recording:
    """Read ``path`` (:func:`footsim.recordings.readers.read_recording`), with the measured leg angle
    ``options`` ask for (:func:`footsim.recordings.readers.leg_angle`: its own time base, not
    conditioned), and :func:`condition` it."""
    from footsim.recordings import readers
    o = options
    rec = readers.read_recording(path, o.time_col, o.force_col, o.contra_col, o.side,
                                 regular=o.resample is None)
    leg = readers.leg_angle(path, o)
    if leg is not None:
        rec = dataclasses.replace(rec, leg=leg, notes=(*rec.notes, *leg.notes))
    return condition(rec, o)


def _contra_cutoff(rec: Recording, o: RecordingOptions, notes: list[str]) -> float | None:
    """The other plate's cut-off [Hz]: given (0: none) or the default where the sampling allows it."""
    if o.contra_lowpass is not None:
        return float(o.contra_lowpass) or None
    if CONTRA_LOWPASS_DEFAULT_HZ is None:
        return None
    rate = 1.0 / float(np.median(np.diff(rec.time)))
    if CONTRA_LOWPASS_DEFAULT_HZ >= rate / 2:
        notes.append(f"{rec.contra_label} not filtered: the default cut-off {CONTRA_LOWPASS_DEFAULT_HZ:g} Hz is not "
                     f"below half the sampling rate ({rate / 2:.4g} Hz)")
        return None
    return CONTRA_LOWPASS_DEFAULT_HZ


def _eroded(mask: np.ndarray, edge: int) -> np.ndarray:
    """``mask`` with ``edge`` samples taken off both ends of each of its runs."""
    out = np.zeros_like(mask)
    for i0, i1 in stances.runs(mask):
        if i1 - i0 > 2 * edge:
            out[i0 + edge:i1 - edge] = True
    return out


def _long_stretches(mask: np.ndarray, width: int) -> np.ndarray:
    """``mask`` kept only in its runs of at least ``width`` samples."""
    out = np.zeros_like(mask)
    for i0, i1 in stances.runs(mask):
        if i1 - i0 >= width:
            out[i0:i1] = True
    return out
