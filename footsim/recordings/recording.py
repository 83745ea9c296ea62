"""The vertical-GRF recording both readers (CSV/OpenSim and C3D) return, and what they share.

    rec = Recording(path, frozen(time), frozen(force), frozen(contra), force_label, contra_label)
    force, label = oriented(force, "Fz")          # loading positive: '-Fz' where negated
    check_unit(path, "column 'Fz'", force)        # an InputError unless the size is that of newtons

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
