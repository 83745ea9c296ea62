"""The stance a survey repeats: one of the paper's cases, or the stance of a file (simulate.py --inputs).

    stance = stance_mod.of_case("walk")
    stance, values = stance_mod.of_file(Path("my_stance.csv"), values)    # values["T"]: the stance's
    stance_mod.check_variable("E", stance)                                # InputError if it cannot vary

A file is read by footsim.recordings.stance_file, as simulate.py --inputs reads it: an inputs table (CSV:
time_s, weight_share or effective_mass_kg, optionally theta1_deg) or a force-plate recording's
stance (RecordingOptions, with its measured leg angle where they name one: ``leg_angle_col``,
``shank_markers``; ``SurveyStance.leg_angle`` says where theta1 comes from). Its inputs are
tabulated once for the whole survey, so what they were made from (the span, the leg angle, M_max
where the share came from a mass) cannot vary.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from footsim.errors import InputError
from footsim.model import params, simulation
from footsim.model.prescribed import MAX_STEP_ROTATION_RAD, Inputs, check_stages
from footsim.recordings import stance_file
from footsim.recordings.options import RecordingOptions

DISCRETE = ("n_spheres", *params.CHOICES)
"""Parameters that are choices or whole numbers: set them with --set, not --vary."""
CASE_ONLY = {"M_run": "run", "impact_velocity_factor": "impact"}
"""Parameters that act on one case only."""


@dataclass(frozen=True)
class SurveyStance:
    """What footsim.model.batch.summaries needs besides the parameters, and what may not vary."""

    case: str | None                  # walk, impact, run; None: a file's stance
    name: str                         # the case, or the file's stance (stance_file' name)
    T: float | None                   # a file's span [s]; None for a case (T is a parameter)
    inputs: Inputs | None = None      # a file's inputs
    fixed: dict[str, str] = field(default_factory=dict)   # name: why it cannot vary here
    sha256: str = ""                  # of the file
    leg_angle: str = stance_file.PRESET_LEG_ANGLE  # where theta1(t) comes from (stance_file.FileStance.leg_angle)

    def leg_angle_rate(self, values: dict[str, float]) -> float:
        """Fastest change of theta1 [rad/s] (linear between the table's points)."""
        if self.case is not None:
            return abs(values["theta1_end"] - values["theta1_start"]) / values["T"]
        return float(np.max(np.abs(np.diff(self.inputs.theta1) / np.diff(self.inputs.time))))

    def check(self, values: dict[str, float]) -> None:
        """What simulate.py refuses besides params.check: a file's stance shorter than
        stance_file.MIN_SPAN_STEPS steps, a leg angle that turns too fast within an RK4 step
        (checked on the stages only where the rate allows it)."""
        dt = values["dt"]
        if self.case is None and self.T < stance_file.MIN_SPAN_STEPS * dt:
            raise InputError(f"{self.name}: the stance spans {self.T:g} s, less than {stance_file.MIN_SPAN_STEPS} "
                             f"RK4 steps (dt = {dt:g} s)")
        if self.leg_angle_rate(values) * dt <= MAX_STEP_ROTATION_RAD:
            return
        inp = self.inputs if self.case is None else simulation.case_setup(self.case, values)[1]
        check_stages(inp.stages(dt, simulation.steps(values)), dt, self.name)


def of_case(case: str) -> SurveyStance:
    """A case of the paper (footsim.model.simulation.CASES)."""
    fixed = {n: f"it acts on the {c} case only" for n, c in CASE_ONLY.items() if c != case}
    return SurveyStance(case, case, None, fixed=fixed)


def of_file(path: Path, values: dict[str, float],
            options: RecordingOptions | None = None) -> tuple[SurveyStance, dict[str, float]]:
    """The stance of an inputs table or recording, and ``values`` with its T (and a recording's M_max)."""
    st = stance_file.load(path, values, options)
    table = stance_file.is_inputs_table(path)
    leg = ("the leg angle is tabulated once from the file" if table else
           "the leg angle is tabulated once" + ("" if st.leg_angle == stance_file.PRESET_LEG_ANGLE
                                                 else f", from the {st.leg_angle}"))
    fixed = {"T": "the stance lasts the file's span", "theta1_start": leg, "theta1_end": leg,
             **{n: "it acts on a case of the paper only" for n in CASE_ONLY}}
    if not table:
        fixed["M_max"] = "the recording's body mass gives it"
    elif stance_file.MASS in stance_file.header(path):
        fixed["M_max"] = f"the weight share is {stance_file.MASS} / M_max, tabulated once"
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return SurveyStance(None, st.name, st.values["T"], st.inputs, fixed, digest, st.leg_angle), st.values


def check_variable(name: str, stance: SurveyStance) -> None:
    """Refuse a name ``--vary`` cannot take: unknown, discrete, derived, or fixed by the stance."""
    names = set(params.units()) - set(params.DERIVED) - set(DISCRETE)
    if name in DISCRETE:
        raise InputError(f"$vary {name}: cannot be varied (a discrete choice; set it with $set)")
    if name in params.DERIVED:
        raise InputError(f"$vary {name}: cannot be varied (it is {params.DERIVED[name]})")
    if name not in names:
        raise InputError(f"$vary {name}: unknown parameter (variable: {', '.join(sorted(names))})")
    if name in stance.fixed:
        raise InputError(f"$vary {name}: cannot be varied in this survey ({stance.fixed[name]})")
