"""Ranges written ``LO:HI`` (the identification's bounds, the survey's and the design's variables).

    lo, hi = ranges.number_range("vary", "E=1e6:1e7", "1e6", "1e7")   # LO < HI, both finite, or an InputError

Errors name the library argument the item came from (``$vary``, ``$bounds``; footsim.errors).
"""
from __future__ import annotations

import math

from footsim.errors import InputError


def number_range(argument: str, item: str, lo_text: str, hi_text: str) -> tuple[float, float]:
    """LO and HI of the item ``item`` of the argument ``argument`` as finite numbers with LO < HI.

    Raises
    ------
    InputError
        One line naming the argument and the item when LO or HI is not a finite number, or LO >= HI.
    """
    try:
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise InputError(f"${argument} {item!r}: LO and HI must be numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(f"${argument} {item!r}: LO and HI must be finite")
    if lo >= hi:
        raise InputError(f"${argument} {item!r}: LO must be below HI")
    return lo, hi
