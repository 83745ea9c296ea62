"""The other foot's force as the model's input: the gait, a stance's weight share w(t) from the other
plate, and its completion where the plate missed the foot (the fit and simulate --inputs use it).

    g = contralateral.gait(rec.time, rec.force, rec.contra, body_weight_N)   # Gait("walking", why)
    table = contralateral.stance_share(rec, heel_strike_s, T, body_weight_N, g)  # a stance's share w(t)
    inputs = contralateral.inputs(table, T, theta1_start, theta1_end)           # prescribed.Inputs

Walking has no flight phase: while this foot loads or unloads, the other one is on the ground.
If the other plate reads nothing at this foot's heel strike or toe-off, the other foot was off the
plates, ``w = 1 - F_contra / BW`` says 1 (full body mass) where the other foot carried most of
it, and the share is completed there from the walking template (docs/identification.md,
"Effective mass").
Running (flight phases: both plates read nothing between the stances) is never completed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footsim.errors import InputError
from footsim.model import prescribed
from footsim.recordings import stances as stances_mod
from footsim.recordings.recording import Recording

ZERO_FRACTION = 0.02
ZERO_MIN_N = 10.0
"""A plate 'reads nothing' below max(2 % of body weight, 10 N)."""
LOADED_FRACTION = 0.10
DOUBLE_SUPPORT_S = 0.03
"""Double support: both plates above 10 % of body weight for 30 ms."""
FLIGHT_S = (0.02, 0.30)
"""Flight: both plates read nothing for 20-300 ms between a stance on one and a stance on the other
(walking past the plates gives longer gaps: a whole swing)."""
WALK_MIN_STANCE_S = 0.45
WALK_MAX_PEAK_BW = 1.5
"""Without double support or flight on the plates: walking stances last 0.5-0.9 s and peak at
1.0-1.3 body weights, running ones 0.15-0.35 s at 2-3."""
TEMPLATE_FULL = 0.99
"""The template's single support: weight share at or above this."""
EDGE_S = 0.01
"""[s] the other plate is judged over the first and the last 10 ms of this foot's stance."""


@dataclass(frozen=True)
class StanceShare:
    """The weight share of one stance from the other plate, on the recording's samples.

    Attributes
    ----------
    time : numpy.ndarray
        [s] after the heel strike.
    share : numpy.ndarray
        w [-] (:func:`share_from_contra`), the template where completed.
    completed : numpy.ndarray
        Where the walking template stands in (rescaled with the stance's duration).
    unclipped : numpy.ndarray
        ``1 - F_contra / BW`` [-], not clipped at 0 (the centre-of-mass extension's static share).
    completion : tuple of dict
        Each completed span: where, the span after the heel strike and on the recording's clock
        [s], the reason and the method.
    offset : float
        [-] added to the template's share where it completes (0; its uncertainty moves it).
    """

    time: np.ndarray
    share: np.ndarray
    completed: np.ndarray
    unclipped: np.ndarray
    completion: tuple[dict, ...]
    offset: float = 0.0


@dataclass(frozen=True)
class Gait:
    """Walking, running or unknown, and the evidence."""

    kind: str
    reason: str


def zero_level(weight_N: float, noise_N: float = 0.0) -> float:
    """The force [N] below which a plate reads nothing: max(2 % of body weight, 10 N) and at least
    3 standard deviations of the plate's noise ``noise_N`` (:func:`plate_noise`)."""
    return max(ZERO_FRACTION * weight_N, ZERO_MIN_N, stances_mod.ONSET_NOISE_FACTOR * noise_N)


def plate_noise(force: np.ndarray) -> float:
    """A plate's noise [N, standard deviation] where it is unloaded
    (:func:`footsim.recordings.stances.swing_noise` below its contact threshold)."""
    force = np.asarray(force, dtype=float)
    return stances_mod.swing_noise(force, stances_mod.contact_threshold(force))


def reads_nothing(time: np.ndarray, force: np.ndarray, weight_N: float) -> np.ndarray:
    """Where a plate reads nothing: its 10 ms running median below :func:`zero_level` (a single
    noisy sample neither makes nor breaks a span)."""
    level = zero_level(weight_N, plate_noise(force))
    return stances_mod.running_median(time, force) <= level


def gait(time: np.ndarray, force: np.ndarray, contra: np.ndarray, weight_N: float) -> Gait:
    """Walking when both plates carry load at once somewhere, running when both read nothing
    between a stance on one and a stance on the other; else from this foot's stances."""
    time, force, contra = (np.asarray(a, dtype=float) for a in (time, force, contra))
    loaded = LOADED_FRACTION * weight_N
    zero = max(zero_level(weight_N, plate_noise(force)), zero_level(weight_N, plate_noise(contra)))
    double = [(a, b) for a, b in stances_mod.runs((force > loaded) & (contra > loaded))
              if time[b - 1] - time[a] >= DOUBLE_SUPPORT_S]
    off_f, off_c = reads_nothing(time, force, weight_N), reads_nothing(time, contra, weight_N)
    flights = []
    for a, b in stances_mod.runs(off_f & off_c):
        if a == 0 or b == len(time) or not FLIGHT_S[0] <= time[b - 1] - time[a] <= FLIGHT_S[1]:
            continue
        before = (not off_f[a - 1], not off_c[a - 1])
        after = (not off_f[b], not off_c[b])
        if before in ((True, False), (False, True)) and after == before[::-1]:
            flights.append((a, b))
    if double and not flights:
        a, b = double[0]
        return Gait("walking", f"double support (both plates above {loaded:.0f} N) for "
                               f"{1e3 * (time[b - 1] - time[a]):.0f} ms at {time[a]:.3f} s")
    if flights and not double:
        a, b = flights[0]
        return Gait("running", f"flight phase (both plates below {zero:.0f} N between a stance on one and "
                               f"one on the other) for {1e3 * (time[b - 1] - time[a]):.0f} ms at {time[a]:.3f} s")
    if flights and double:
        return Gait("unknown", "the plates show double support and flight phases")
    return _gait_from_stances(time, force, weight_N)


def _gait_from_stances(time: np.ndarray, force: np.ndarray, weight_N: float) -> Gait:
    """This foot's complete stances: long and below 1.5 body weights is walking."""
    complete = [s for s in stances_mod.detect(time, force) if s.complete]
    if not complete:
        return Gait("unknown", "no double support or flight on the plates and no complete stance")
    duration = float(np.median([s.toe_off_s - s.heel_strike_s for s in complete]))
    peak = float(np.percentile(force, 99)) / weight_N
    kind = "walking" if duration >= WALK_MIN_STANCE_S and peak <= WALK_MAX_PEAK_BW else "running"
    return Gait(kind, f"no double support or flight on the plates; this foot's stances ({duration:.2f} s, "
                      f"peak {peak:.2f} body weights) are {kind}'s")


def complete(tau: np.ndarray, share: np.ndarray, contra: np.ndarray, T: float, g: Gait,
             weight_N: float, covers_end: bool = True, missing: np.ndarray | None = None,
             zero: float | None = None) -> tuple[np.ndarray, list[dict], np.ndarray]:
    """The weight share at the times ``tau`` after heel strike with the spans completed where the
    other plate read nothing although walking put the other foot on the ground, a description of
    each completed span, and where they are (the fit rescales the template there with the
    stance's fitted duration). ``covers_end``: the recording reaches this foot's toe-off;
    ``missing``: where the other plate reads nothing (default: ``contra`` below ``zero``, default
    :func:`zero_level`)."""
    share = np.array(share, dtype=float)
    mask = np.zeros(share.size, dtype=bool)
    if g is None or g.kind != "walking":
        return share, [], mask
    zero = zero_level(weight_N) if zero is None else zero
    s_t, w_t = prescribed.walk_weight_share()
    template = np.interp(tau / T, s_t, w_t)
    missing = np.asarray(contra, dtype=float) <= zero if missing is None else np.asarray(missing, dtype=bool)
    spans = []
    start = (tau >= 0) & (tau <= EDGE_S)
    if start.any() and np.median(contra[start]) <= zero:
        full = np.flatnonzero((s_t >= 0) & (w_t >= TEMPLATE_FULL))
        end_s = float(s_t[full[0]]) * T if full.size else T / 2
        last = _contiguous(missing, int(np.flatnonzero(start)[0]), +1)
        span = (tau <= min(end_s, float(tau[last]))) & missing
        spans.append(("start", span, f"the other plate reads below {zero:.0f} N at this foot's heel strike"))
    end = (tau >= T - EDGE_S) & (tau <= T)
    if covers_end and end.any() and np.median(contra[end]) <= zero:
        full = np.flatnonzero(w_t >= TEMPLATE_FULL)
        begin_s = float(s_t[full[-1]]) * T if full.size else T / 2
        first = _contiguous(missing, int(np.flatnonzero(end)[-1]), -1)
        span = (tau >= max(begin_s, float(tau[first]))) & missing
        spans.append(("end", span, f"the other plate reads below {zero:.0f} N at this foot's toe-off"))
    out = []
    for where, span, why in spans:
        if not span.any():
            continue
        share[span] = template[span]
        mask |= span
        t_in = tau[span]
        out.append({
            "where": f"{where} of the stance",
            "span_after_heel_strike_s": [float(t_in.min()), float(t_in.max())],
            "reason": f"{why} although walking has no flight phase ({g.reason}): the other foot was on the "
                      "ground off the plates",
            "method": "weight share of the walking template (footsim.model.prescribed.walk) scaled to the stance "
                      f"duration; the span ends where the template's single support (w >= {TEMPLATE_FULL}) "
                      "begins, so that it meets the measured share (1) there",
        })
    return share, out, mask


def _contiguous(mask: np.ndarray, i: int, step: int) -> int:
    """The last index from ``i`` in direction ``step`` over which ``mask`` stays true."""
    j = i
    while 0 <= j + step < mask.size and mask[j + step]:
        j += step
    return j


def share_from_contra(contra: np.ndarray, weight_N: float) -> np.ndarray:
    """``w = max(1 - F_contra / BW, 0)``: :func:`footsim.recordings.stances.weight_share` without its upper clip,
    so that the other plate's noise in its swing (w about 1) averages out instead of pulling w
    below 1 (a clip at 1 biases w by -0.4 sigma / BW, the fitted stiffnesses by up to 3 standard
    errors in round trips with 0.5 % plate noise); M(t) = max(M_max w, M_min) bounds it below."""
    if not weight_N > 0:
        raise InputError(f"body weight must be positive, got {weight_N} N")
    return np.maximum(1.0 - contra / weight_N, 0.0)


def stance_share(rec: Recording, heel_strike_s: float, T: float, weight_N: float, g: Gait | None,
                 before_s: float = 0.0, after_s: float = 0.0, covers_end: bool = True) -> StanceShare:
    """The weight share of the stance from ``heel_strike_s`` lasting ``T`` [s] from ``rec.contra``,
    at the recording's samples from ``before_s`` before the heel strike to ``after_s`` after the
    toe-off (and at both ends), completed from the walking template where the other plate missed
    the other foot (:func:`complete`; ``g`` the recording's :func:`gait`)."""
    hs = heel_strike_s
    near = (rec.time >= hs - before_s) & (rec.time <= hs + T + after_s)
    tau = np.unique(np.concatenate(([-before_s], rec.time[near] - hs, [T + after_s])))
    w = share_from_contra(np.asarray(rec.contra, dtype=float), weight_N)
    share = np.interp(tau + hs, rec.time, w)
    contra = np.interp(tau + hs, rec.time, rec.contra)
    unclipped = 1.0 - contra / weight_N
    off = reads_nothing(rec.time, rec.contra, weight_N)
    missing = np.interp(tau + hs, rec.time, off.astype(float)) > 0.5
    zero = zero_level(weight_N, plate_noise(rec.contra))
    share, completion, mask = complete(tau, share, contra, T, g, weight_N, covers_end, missing, zero)
    for c in completion:
        t0, t1 = c["span_after_heel_strike_s"]
        c["span_s"] = [hs + t0, hs + t1]
    return StanceShare(tau, share, mask, unclipped, tuple(completion))


def share_source(table: StanceShare | None) -> str:
    """Where a stance's weight share comes from, in words."""
    if table is None:
        return "walking template"
    if table.completion:
        where = " and ".join(c["where"] for c in table.completion)
        return f"contralateral force, completed from the walking template at the {where}"
    return "contralateral force"


def weight_share_at(table: StanceShare | None, T: float, shift: float = 0.0, unclipped: bool = False
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The share table (t after the model's start [s], w [-]) for a stance duration T whose model
    starts ``shift`` after the heel strike: from the other plate on the recording's clock
    (``unclipped``: 1 - F_contra / BW), the walking template scaled to T where completed, or
    everywhere without a ``table``."""
    s_t, w_t = prescribed.walk_weight_share()
    if table is None:
        return s_t * T, w_t
    t = table.time - shift
    w = table.unclipped if unclipped else table.share
    if table.completed.any():
        w = np.where(table.completed, np.maximum(np.interp(t / T, s_t, w_t) + table.offset, 0.0), w)
    return t, w


def inputs(table: StanceShare | None, T: float, theta1_start: float, theta1_end: float,
           shift: float = 0.0) -> prescribed.Inputs:
    """w(t) and theta1(t) of a stance lasting T [s] (:func:`weight_share_at`; no ``table``: the
    walking template), the leg angle linear on the model's clock."""
    if table is None:
        return prescribed.walk(T, theta1_start, theta1_end)
    t, w = weight_share_at(table, T, shift)
    return prescribed.Inputs(t, w, prescribed.linear_theta1(t, T, theta1_start, theta1_end))
