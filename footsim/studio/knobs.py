"""The parameters the studio's page shows: each continuous one with its unit, description and
physical range, the discrete choices, and the sole's design variables.

    for knob in knobs.continuous():      # Knob(name, unit, description, lower, upper, log)
        knob.lower, knob.upper            # the slider's span [SI]
    knobs.CHOICES                         # law, rolling, junction: their names

The ranges are those of the design (footsim.studies.design_space.BOUNDS: feet that exist) and,
for the parameters it does not vary, of the identification (footsim.fitting.coordinates.BOUNDS);
:data:`GAIT` gives the rest (the stance settings). A number typed beyond a range is simulated if
the model accepts it (footsim.model.params.check): the range spans the slider, it is not a limit.
"""
from __future__ import annotations

from dataclasses import dataclass

from footsim.fitting import coordinates
from footsim.model import params
from footsim.studies import design_space

GAIT: dict[str, tuple[float, float, bool]] = {
    # name: (lower, upper, log), SI. Stance settings neither the design nor the identification varies.
    "T": (0.3, 1.5, False),                      # [s] running stances (0.3 s) to slow walking (1.2-1.5 s)
    "dt": (1e-5, 5e-4, True),                    # [s] the RK4 step; the stiffest mode's period is 8 ms
    "impact_velocity_factor": (1.0, 10.0, False),  # [-] the impact case: the paper's 5 within the span
    "M_run": (10.0, 300.0, True),                # [kg] the run case's body mass, as M_max
}
SOLE = design_space.DEFAULT[:4]
"""The sole's design variables (radii, the mid-foot arc's offset): dragged or typed, re-joined."""
CHOICES: dict[str, tuple[str, ...]] = {name: params.CHOICES[name] for name in ("law", "rolling", "junction")}
HIDDEN = {"n_spheres", "H_ref", "v_impact"}
"""Not a slider: a whole number (n_spheres, a number field), derived (H_ref), optional (v_impact)."""


@dataclass(frozen=True)
class Knob:
    """A continuous parameter: unit, description, the slider's span [SI] and whether it is logarithmic."""

    name: str
    unit: str
    description: str
    lower: float
    upper: float
    log: bool


def _descriptions() -> dict[str, str]:
    out = {q["name"]: q["description"] for q in params.MODEL_PARAMETERS}
    out.update({k: v[1] for k, v in params.STANCE.items()})
    return out


def bounds(name: str) -> tuple[float, float, bool]:
    """The physical range of a parameter (lower, upper, log) from the design, the identification or :data:`GAIT`."""
    if name in design_space.BOUNDS:
        lo, hi = design_space.BOUNDS[name]
        return lo, hi, name in design_space.LOG
    if name in coordinates.BOUNDS:
        return coordinates.BOUNDS[name]
    return GAIT[name]


def knob(name: str) -> Knob:
    """The :class:`Knob` of one parameter."""
    return Knob(name, params.units()[name], _descriptions().get(name, ""), *bounds(name))


def continuous(names: list[str]) -> list[Knob]:
    """The knobs of the preset's continuous parameters ``names`` (arcs, choices and :data:`HIDDEN` left out)."""
    return [knob(n) for n in names if n not in CHOICES and n not in HIDDEN and not n.startswith("arc")
            and n in params.units()]
