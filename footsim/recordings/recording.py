"""The vertical-GRF recording both readers (CSV/OpenSim and C3D) return, and what they share.

    rec = Recording(path, frozen(time), frozen(force), frozen(contra), force_label, contra_label)
    force, label = oriented(force, "Fz")          # loading positive: '-Fz' where negated
    check_unit(path, "column 'Fz'", force)        # an InputError unless the size is that of newtons
    leg = LegAngle(time, theta1, "column 'theta1_deg'")   # a measured leg angle, on its own time base
    t, theta1 = leg.over(0.40, 1.05, "walk.csv, stance 2")  # its table; an InputError across a gap

:mod:`footsim.recordings.readers` and :mod:`footsim.recordings.c3d` import this module, never each other's
types.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from footsim.errors import InputError

MIN_SAMPLES = 10
MIN_PEAK_N = 50.0  # below: kN or body-weight-normalised
MAX_PEAK_N = 20000.0  # above: mN, grams-force or raw amplifier counts


@dataclass(frozen=True)
class Recording:
    """A vertical-GRF recording; arrays are read-only and share the time base."""

    path: str
    time: np.ndarray  # [s]
    force: np.ndarray  # vertical GRF of prosthetic side [N]
    contra: np.ndarray | None  # contralateral vertical GRF [N]
    force_label: str
    contra_label: str | None
    stored_mass_kg: float | None = None  # the body mass the file stores (C3D), if any
    stored_mass_source: str | None = None  # where: 'SUBJECT:WEIGHT' ...
    notes: tuple[str, ...] = ()  # warnings about what was done to it (footsim.recordings.conditioning)
    conditioning: dict = field(default_factory=dict)  # what was done to it (identified.json's "conditioning")
    leg: LegAngle | None = None  # the measured leg angle theta1 (RecordingOptions.leg_angle_col, shank_markers)


@dataclass(frozen=True)
class LegAngle:
    """A measured leg angle theta1 [rad] (the shank to the vertical, the model's sign: positive with
    the ankle ahead of the knee, as at heel strike) on its own time base [s], the recording's clock.

    ``source`` says where it comes from ("column 'theta1_deg'", "markers LKNE, LANK"), ``argument``
    the option that asked for it (``leg_angle_col``, ``shank_markers``: errors name it), ``gaps`` the
    spans (start, end) [s] where it is not known (markers missing for longer than bridged), ``notes``
    what was done to it (bridged gaps).
    """

    time: np.ndarray
    theta1: np.ndarray
    source: str
    argument: str = "leg_angle_col"
    gaps: tuple[tuple[float, float], ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def kind(self) -> str:
        """'markers' (a C3D file's shank markers) or 'column' (a CSV / OpenSim column)."""
        return "markers" if self.argument == "shank_markers" else "column"

    def over(self, start: float, end: float, what: str) -> tuple[np.ndarray, np.ndarray]:
        """The table (time [s], theta1 [rad]) for the span ``start``-``end`` [s] of ``what`` (e.g.
        'walk.c3d, stance 2'): an InputError where the span runs past the table or across a gap."""
        first, last = float(self.time[0]), float(self.time[-1])
        step = float(np.median(np.diff(self.time))) if self.time.size > 1 else 0.0
        if start < first - step / 2 or end > last + step / 2:
            raise InputError(f"{what} ({start:.3f}-{end:.3f} s): the leg angle (${self.argument}, {self.source}) "
                             f"covers only {first:.3f}-{last:.3f} s")
        for g0, g1 in self.gaps:
            if g0 < end and g1 > start:
                raise InputError(f"{what} ({start:.3f}-{end:.3f} s): the leg angle (${self.argument}, "
                                 f"{self.source}) is missing from {g0:.3f} to {g1:.3f} s")
        return self.time, self.theta1


def oriented(force: np.ndarray, label: str) -> tuple[np.ndarray, str]:
    """Negate a mostly negative force (force on the plate) so that loading is positive."""
    if -np.percentile(force, 1) > np.percentile(force, 99):
        return -force, f"-{label}"
    return force, label


def check_unit(path: str, where: str, force: np.ndarray) -> None:
    """Refuse forces whose size is not that of newtons for a walking person; ``where`` names the
    column or platform in the message."""
    peak = float(np.max(np.abs(force)))
    if peak < MIN_PEAK_N:
        unit = "kN or body-weight-normalised force"
    elif peak > MAX_PEAK_N:
        unit = "mN, grams-force or raw amplifier counts"
    else:
        return
    raise InputError(
        f"{path}, {where}: peak |force| {peak:.3g}; expected newtons, this looks like {unit}"
    )


def frozen(values: np.ndarray | None) -> np.ndarray | None:
    """Make an array read-only (the Recording is immutable)."""
    if values is not None:
        values.setflags(write=False)
    return values
