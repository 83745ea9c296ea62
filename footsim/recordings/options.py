"""How to read one force-plate recording: the stance, the body mass, the side and the columns.

    options = RecordingOptions(stance=2, mass=72.6, side="left").checked()
    options.given()          # ('stance', 'mass', 'side'): the arguments that were set

The same options serve ``footsim.simulate`` / ``simulate --inputs`` (one stance) and
``footsim.identify`` / ``identify`` (one stance or all). Errors name the arguments (``$mass``,
footsim.errors), which the command line renders as its flags.
"""
from __future__ import annotations

import math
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
    """

    stance: int | str | None = None
    mass: float | None = None
    side: str | None = None
    time_col: str | None = None
    force_col: str | None = None
    contra_col: str | None = None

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
        return RecordingOptions(stance, self.mass, self.side, self.time_col, self.force_col, self.contra_col)

    def refuse_without_recording(self, what: str) -> None:
        """``what`` (a case, an inputs table) is no recording: any option set is an InputError."""
        if self.given():
            raise InputError(f"{what}: {', '.join('$' + n for n in self.given())} apply to $source FILE "
                             "(only for a force-plate recording)")
