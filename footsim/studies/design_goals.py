"""What runners/design.py minimises and what it must respect: the objective and the constraints.

    objective = design_goals.parse_objective("walk=0.5,run=0.5")          # {case: weight}
    constraints = design_goals.parse_constraints(["theta2=-7:10", "run.foot=:6"], objective, sole_length(preset))
    c.margins(values, summaries, reference)   # <= 0 where c holds ({case: summary}: the design's, the preset's)

The objective is a weighted sum of the cases' peak contact forces [N]. ``CASE.NAME=LO:HI`` sets a
constraint on one case (a case not constrained by default gets that constraint alone), ``NAME=...``
on all of its default cases, ``NAME=off`` drops it. Ranges are ``LO:HI`` with either side open, in
the constraint's unit. On the walk and the objective's cases (the gait the foot is designed for):

- ``theta2`` [deg]: the ankle angle's range, default -7:10 (the ankle's range in walking, Perry 2005);
- ``body``, ``foot`` [mm]: the peak displacements of the body (q3) and the foot (q1), default :10 and :5.

On every case (design.json reports them all, and simulate.py warns of either):

- ``on_sole`` (on/off): the contact stays on the sole (the foot angle within the arcs' range);
- ``eq6`` [N m]: the largest Eq. 6 residual, default :1e-6: where Eq. 6 has no root the contact
  chatters, and a search left free would exploit that numerical artefact.

On the cases the objective does not weigh (impact and run by default), so that a design does not
trade one case for another unseen:

- ``peak`` [N]: the peak contact force minus the preset's, default :0 (at or below the preset's).

On the sole: ``sole_length`` [mm], its length (design_space.sole_length) minus the preset's, default -10:10.

A constraint is *active* at a design when it binds: a margin within ``Kind.near`` of its bound
(or beyond it); design.json says which were.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from footsim.errors import InputError
from footsim.model.simulation import CASES
from footsim.studies.design_space import sole_length

ROUNDING = 1e-9
"""[N] A relative constraint (``peak``) holds to this (the preset's own rounding is about 1e-13 N)."""
DESIGN_CASE = "walk"
"""Constrained in every design and always simulated: the gait the foot is made for."""


@dataclass(frozen=True)
class Kind:
    """A kind of constraint: what it bounds (summary keys, or the sole), its unit and default range."""

    unit: str
    keys: tuple[str, str]   # the quantities bounded below and above
    default: tuple[float | None, float | None]
    about: str
    near: float             # [unit] within this of a bound the constraint is active (binds)
    scope: str = "gait"     # its default cases: gait (the walk and the objective's), all, others (the
                            # cases not in the objective), or sole (none)
    relative: bool = False  # bounds the change from the preset, which sits on the bound (see margins)


KINDS: dict[str, Kind] = {
    "theta2": Kind("deg", ("theta2_min_deg", "theta2_max_deg"), (-7.0, 10.0),
                   "ankle angle within the ankle's range in walking (Perry 2005)", 0.1),
    "body": Kind("mm", ("body_displacement_peak_mm",) * 2, (None, 10.0), "peak body displacement q3", 0.1),
    "foot": Kind("mm", ("foot_displacement_peak_mm",) * 2, (None, 5.0), "peak foot displacement q1", 0.1),
    "on_sole": Kind("-", ("contact_left_sole",) * 2, (None, 0.5), "the contact stays on the sole", 0.0, "all"),
    "eq6": Kind("N m", ("eq6_residual_max_Nm",) * 2, (None, 1e-6),
                "Eq. 6 solved at every step (simulate.py warns above 1e-6 N m)", 1e-7, "all"),
    "peak": Kind("N", ("peak_contact_force_change_N",) * 2, (None, 0.0),
                 "peak contact force minus the preset's (a case the objective does not weigh)", 1.0, "others",
                 relative=True),
    "sole_length": Kind("mm", ("sole_length_change_mm",) * 2, (-10.0, 10.0),
                        "sole length (heel end to toe end along x) minus the preset's", 0.1, "sole"),
}
"""on_sole bounds contact_left_sole (0 or 1) by 0.5. ``reference`` below: the preset's summaries
{case: summary}, which ``peak`` is relative to."""


@dataclass(frozen=True)
class Constraint:
    """``lower <= quantity <= upper`` (None: open) on one case ('' for the sole's length)."""

    case: str
    name: str
    lower: float | None
    upper: float | None
    reference_length_m: float

    @property
    def kind(self) -> Kind:
        return KINDS[self.name]

    @property
    def label(self) -> str:
        return f"{self.case}.{self.name}" if self.case else self.name

    def _quantity(self, key: str, values: dict[str, float], summaries: dict[str, dict],
                  reference: dict[str, dict]) -> float:
        if key == "sole_length_change_mm":
            return 1e3 * (sole_length(values) - self.reference_length_m)
        if key == "peak_contact_force_change_N":
            return float(summaries[self.case]["peak_contact_force_N"] - reference[self.case]["peak_contact_force_N"])
        return float(summaries[self.case][key])

    def value(self, values: dict[str, float], summaries: dict[str, dict],
              reference: dict[str, dict]) -> float | list[float] | bool:
        """What is bounded: [min, max] of theta2 [deg], a number [mm, N m, N], or whether it stays on the sole."""
        low, high = (self._quantity(k, values, summaries, reference) for k in self.kind.keys)
        if self.name == "on_sole":
            return not high
        return [low, high] if self.kind.keys[0] != self.kind.keys[1] else high

    def margins(self, values: dict[str, float], summaries: dict[str, dict], reference: dict[str, dict],
                slack: float = 0.0) -> list[float]:
        """``lower - low`` and ``high - upper`` [unit] (<= 0 where it holds, NaN where the stance
        diverged); ``slack`` tightens both bounds. A ``relative`` kind's bounds are instead widened by
        ROUNDING, always: the preset sits on them, and comes back from the search's coordinates
        (exp(log(x))) with its peak 1e-13 N off."""
        low, high = (self._quantity(k, values, summaries, reference) for k in self.kind.keys)
        slack = -ROUNDING if self.kind.relative else slack
        out = []
        if self.lower is not None:
            out.append(self.lower + slack - low)
        if self.upper is not None:
            out.append(high - (self.upper - slack))
        return out

    def satisfied(self, values: dict[str, float], summaries: dict[str, dict], reference: dict[str, dict]) -> bool:
        return all(m <= 0 for m in self.margins(values, summaries, reference))

    def active(self, values: dict[str, float], summaries: dict[str, dict], reference: dict[str, dict]) -> bool:
        """Whether it binds: a margin within ``near`` of its bound, or beyond it."""
        return any(m >= -self.kind.near for m in self.margins(values, summaries, reference))

    def record(self, values: dict[str, float], summaries: dict[str, dict], reference: dict[str, dict]) -> dict:
        """For design.json: what it is, its bounds, the value, whether it holds and whether it binds."""
        bounds = (None, None) if self.name == "on_sole" else (self.lower, self.upper)
        return {"case": self.case or None, "name": self.name, "about": self.kind.about, "unit": self.kind.unit,
                "lower": bounds[0], "upper": bounds[1], "value": self.value(values, summaries, reference),
                "satisfied": self.satisfied(values, summaries, reference),
                "active": self.active(values, summaries, reference)}


def parse_objective(text: str) -> dict[str, float]:
    """``walk``, ``run`` or ``walk=0.5,run=0.5``: weights of the cases' peak contact forces."""
    out: dict[str, float] = {}
    for part in (p.strip() for p in text.split(",")):
        case, sep, w = (s.strip() for s in part.partition("="))
        if case not in CASES:
            raise InputError(f"$objective {text!r}: {case!r} is not a case (cases: {', '.join(CASES)}; "
                             "e.g. walk, run or \"walk=0.5,run=0.5\")")
        try:
            weight = float(w) if sep else 1.0
        except ValueError:
            raise InputError(f"$objective {text!r}: the weight of {case}, {w!r}, is not a number") from None
        if not (math.isfinite(weight) and weight > 0):
            raise InputError(f"$objective {text!r}: the weight of {case} must be positive and finite")
        if case in out:
            raise InputError(f"$objective {text!r}: {case} is given twice")
        out[case] = weight
    return out


def default_cases(kind: Kind, objective: dict[str, float]) -> list[str]:
    """The cases a kind of constraint holds on unless told otherwise ([''] for the sole's)."""
    if kind.scope == "sole":
        return [""]
    if kind.scope == "all":
        return list(CASES)
    if kind.scope == "others":
        return [c for c in CASES if c not in objective]
    return [DESIGN_CASE] + [c for c in objective if c != DESIGN_CASE]


def cases_to_run(objective: dict[str, float], constraints: list[Constraint]) -> list[str]:
    """Every case the objective or a constraint needs, the walk first."""
    return list(dict.fromkeys([DESIGN_CASE, *objective, *(c.case for c in constraints if c.case)]))


def parse_constraints(items: list[str], objective: dict[str, float], reference_length_m: float) -> list[Constraint]:
    """The default constraints with the ``--constraint`` items applied in order; the sole's length
    is bounded relative to ``reference_length_m`` (the preset's)."""
    table = {(c, n): k.default for n, k in KINDS.items() for c in default_cases(k, objective)}
    for item in items:
        target, sep, rng = (s.strip() for s in item.partition("="))
        case, dot, name = target.rpartition(".")
        if not sep or not name or (dot and not case):
            raise InputError(f"$constraint {item!r}: give NAME=LO:HI or CASE.NAME=LO:HI, e.g. theta2=-7:10")
        if name not in KINDS:
            raise InputError(f"$constraint {item!r}: unknown constraint {name!r} (known: {', '.join(KINDS)})")
        if dot and KINDS[name].scope == "sole":
            raise InputError(f"$constraint {item!r}: {name} is the sole's, of no case (give {name}=LO:HI)")
        if dot and case not in CASES:
            raise InputError(f"$constraint {item!r}: {case!r} is not a case (cases: {', '.join(CASES)})")
        bounds = _parse_bounds(item, name, rng)
        for c in [case] if dot else default_cases(KINDS[name], objective):
            table[(c, name)] = bounds
    return [Constraint(c, n, *b, reference_length_m) for (c, n), b in table.items() if b is not None]


def _parse_bounds(item: str, name: str, rng: str) -> tuple[float | None, float | None] | None:
    """The bounds of one item; None for ``off``; on_sole takes on or off only."""
    if rng == "off":
        return None
    if name == "on_sole":
        if rng != "on":
            raise InputError(f"$constraint {item!r}: on_sole takes on or off")
        return KINDS[name].default
    lo_s, colon, hi_s = rng.partition(":")
    if not colon:
        raise InputError(f"$constraint {item!r}: give LO:HI (either may be empty) or off, "
                         f"in {KINDS[name].unit}, e.g. {name}={_example(name)}")
    try:
        lo, hi = (float(s) if s.strip() else None for s in (lo_s, hi_s))
    except ValueError:
        raise InputError(f"$constraint {item!r}: LO and HI must be numbers or empty") from None
    if lo is None and hi is None:
        raise InputError(f"$constraint {item!r}: give LO, HI or both (or off)")
    if any(b is not None and not math.isfinite(b) for b in (lo, hi)):
        raise InputError(f"$constraint {item!r}: LO and HI must be finite")
    if lo is not None and hi is not None and lo >= hi:
        raise InputError(f"$constraint {item!r}: LO must be below HI")
    return lo, hi


def _example(name: str) -> str:
    lo, hi = KINDS[name].default
    return f"{'' if lo is None else f'{lo:g}'}:{'' if hi is None else f'{hi:g}'}"
