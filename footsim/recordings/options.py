"""How to read one force-plate recording: the stance, the body mass, the side, the columns and the conditioning.

    options = RecordingOptions(stance=2, mass=72.6, side="left").checked()
    options.given()          # ('stance', 'mass', 'side'): the arguments that were set
    RecordingOptions(zero=False, lowpass=50.0, contra_lowpass=0, resample=1000.0)  # footsim.recordings.conditioning

The same options serve ``footsim.simulate`` / ``simulate --inputs`` (one stance) and
``footsim.identify`` / ``identify`` (one stance or all). Errors name the arguments (``$mass``,
footsim.errors), which the command line renders as its flags.
"""
from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass, fields

from footsim.errors import InputError

SIDES = ("left", "right")


@dataclass(frozen=True)
class RecordingOptions:
    """The options of one recording (columns as names or 0-based indices; C3D: platform numbers).

    Attributes
    ----------
    stance : int, str or None
        A 1-based stance number, ``"all"`` (identification only), or None: the caller's default
        (simulation: the recording's only stance; identification: all).
    mass : float or None
        Body mass [kg]; None: read from the file or estimated from whole strides.
    side : str or None
        Prosthetic side, ``"left"`` or ``"right"`` (None: right, or the first plate).
    time_col, force_col, contra_col : str or None
        The time column, the prosthetic side's vertical force and the other side's (names or
        0-based indices; C3D: platform numbers).
    zero : bool or None
        Subtract each plate's zero offset (None: yes; False: keep the raw force).
    lowpass : float or None
        Cut-off [Hz] of the zero-lag low-pass of the fitted force (None: the default, none).
    contra_lowpass : float or None
        Cut-off [Hz] of the other plate's low-pass (None: the default; 0: none).
    resample : float or None
        Resample onto a uniform grid of this rate [Hz] (None: the time column must be uniform).

    mass_sd : float or None
        The body mass's standard uncertainty [kg] (None: the identification's default,
        :data:`footsim.fitting.fixed_inputs.MASS_SD_FRACTION`).
    leg_angle_col : str or None
        The column of the leg angle theta1 (CSV / OpenSim; None: no measured leg angle).
    leg_angle_unit : str or None
        'deg' or 'rad' (None: by the column's name, ``_deg`` or ``_rad``).
    shank_markers : str or None
        'KNEE,ANKLE': the C3D markers whose shank gives the leg angle theta1
        (:func:`footsim.recordings.c3d.read_shank`; None: no measured leg angle).

    The conditioning and its defaults: :mod:`footsim.recordings.conditioning`.
    """

    stance: int | str | None = None
    mass: float | None = None
    side: str | None = None
    time_col: str | None = None
    force_col: str | None = None
    contra_col: str | None = None
    zero: bool | None = None
    lowpass: float | None = None
    contra_lowpass: float | None = None
    resample: float | None = None
    mass_sd: float | None = None
    leg_angle_col: str | None = None
    leg_angle_unit: str | None = None
    shank_markers: str | None = None

    def given(self) -> tuple[str, ...]:
        """The names of the options that are set."""
        return tuple(f.name for f in fields(self) if getattr(self, f.name) is not None)

    def checked(self) -> RecordingOptions:
        """These options with the stance as a number or ``"all"``; an InputError where impossible."""
        if self.mass is not None and not (isinstance(self.mass, (int, float)) and math.isfinite(self.mass)):
            raise InputError(f"$mass {self.mass}: not a finite number")
        if self.side is not None and self.side not in SIDES:
            raise InputError(f"$side {self.side!r}: invalid choice: {self.side!r} (left or right)")
        stance = self.stance
        if stance is not None and stance != "all":
            text = str(stance)
            if not (text.isdigit() and int(text) >= 1):
                raise InputError(f"$stance {text!r}: give a stance number (1, 2, ...) or 'all'")
            stance = int(text)
        for name in ("lowpass", "contra_lowpass", "resample"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)
                                          and (value > 0 or (value == 0 and name == "contra_lowpass"))):
                zero = " (0: no filter)" if name == "contra_lowpass" else ""
                raise InputError(f"${name} {value}: give a positive frequency in Hz{zero}")
        if self.mass_sd is not None and not (isinstance(self.mass_sd, (int, float)) and math.isfinite(self.mass_sd)
                                             and self.mass_sd >= 0):
            raise InputError(f"$mass uncertainty {self.mass_sd}: give a standard uncertainty >= 0 kg")
        if self.leg_angle_unit is not None and self.leg_angle_unit not in ("deg", "rad"):
            raise InputError(f"$leg_angle_unit {self.leg_angle_unit!r}: deg or rad")
        if self.shank_markers is not None and self.leg_angle_col is not None:
            raise InputError("$shank_markers and $leg_angle_col both give the leg angle: give one")
        if self.leg_angle_unit is not None and self.leg_angle_col is None:
            raise InputError(f"$leg_angle_unit {self.leg_angle_unit}: the unit of a leg-angle column; give "
                             "$leg_angle_col" + (", not $shank_markers" if self.shank_markers is not None else ""))
        if self.zero is not None and not isinstance(self.zero, bool):
            raise InputError(f"$zero {self.zero!r}: give True or False")
        return dataclasses.replace(self, stance=stance)

    def refuse_without_recording(self, what: str) -> None:
        """``what`` (a case, an inputs table) is no recording: any option set is an InputError."""
        if self.given():
            raise InputError(f"{what}: {', '.join('$' + n for n in self.given())} apply to $source FILE "
                             "(only for a force-plate recording)")
