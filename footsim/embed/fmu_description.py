"""The variables of footsim.fmu, as modelDescription.xml and as the C header of its wrapper.

    from footsim.embed import fmu_description
    from footsim.model import params
    variables = fmu_description.variables(params.load())
    xml = fmu_description.model_description(variables, guid, t_stop=0.75, dt=1e-4)
    header = fmu_description.c_header(variables, guid)

Everything comes from generated/manifest.json (the parameters with their units and descriptions,
the choices, the output channels) and a preset (the start values); the value reference of a
variable is its index in the wrapper's array v (footsim/csrc/fmu.c): first the model's parameters
in the order of p, then the stance settings, the inputs and the outputs.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from footsim.model import artifacts, params, simulation

FINITE = sys.float_info.max
"""A range bound that only excludes infinity."""
SETTINGS = ("v0", "dt", "rolling", "junction")
"""Stance settings of the preset that the FMU needs (T is the importer's stop time)."""
INTEGERS = ("n_spheres",)
"""Parameters that are whole numbers."""
DISCRETE = ("active",)
"""Outputs that are piecewise constant in time."""
INPUTS = (
    ("w", "-", "share of body weight on the prosthesis: M(t) = max(M_max w, M_min)"),
    ("theta1", "rad", "leg angle; the foot angle theta1 + theta2 is counter-clockwise positive (toe up)"),
)
OUTPUTS = {
    "q1_m": "foot displacement, positive downwards",
    "q2_m": "ankle displacement, q1 + Delta q2, positive downwards",
    "q3_m": "body displacement, positive downwards",
    "u1_m_s": "foot velocity, positive downwards",
    "u3_m_s": "body velocity, positive downwards",
    "theta1_rad": "leg angle (the input)",
    "theta2_rad": "ankle angle of Eq. 6, plantar flexion negative",
    "contact_force_N": "vertical contact force of the ground on the sole",
    "contact_x_m": "contact point, x in the foot frame (ankle at the origin, x forward)",
    "lever_arm_m": "lever arm e of the contact force about the ankle (Eq. 7)",
    "active": "arc in contact: 1 heel, 2 mid-foot, 3 toe (sphere mode: the sphere number)",
    "effective_mass_kg": "effective body mass M(t)",
    "eq6_residual_Nm": "residual of Eq. 6 after the Newton steps",
    "delta_q2_m": "ankle drop Delta q2 by rolling (Eq. 12)",
}
OUTPUT_UNITS = (("_m_s", "m/s"), ("_Nm", "N m"), ("_N", "N"), ("_kg", "kg"), ("_rad", "rad"), ("_m", "m"))
"""Unit of an output channel by the end of its name (the first that matches); others are "-"."""
UNITS: dict[str, tuple[str, dict[str, int]]] = {
    # unit of the manifest or the preset: FMI name, SI base-unit exponents
    "-": ("1", {}), "kg": ("kg", {"kg": 1}), "m": ("m", {"m": 1}), "s": ("s", {"s": 1}),
    "rad": ("rad", {"rad": 1}), "m/s": ("m/s", {"m": 1, "s": -1}), "m/s^2": ("m/s2", {"m": 1, "s": -2}),
    "N": ("N", {"kg": 1, "m": 1, "s": -2}), "N m": ("N.m", {"kg": 1, "m": 2, "s": -2}),
    "N/m": ("N/m", {"kg": 1, "s": -2}), "Pa": ("Pa", {"kg": 1, "m": -1, "s": -2}),
    "N m/rad": ("N.m/rad", {"kg": 1, "m": 2, "s": -2, "rad": -1}),
}
KINDS = ("FMU_REAL", "FMU_INTEGER", "FMU_CALCULATED", "FMU_INPUT", "FMU_OUTPUT")


@dataclass(frozen=True)
class ScalarVariable:
    """One ScalarVariable; ``vr`` is its index in the wrapper's v."""

    name: str
    vr: int
    kind: str            # one of KINDS without the prefix, lower case
    unit: str            # as in the manifest ("-" for none)
    description: str
    start: float | None  # None: calculated
    choices: tuple[str, ...] = ()   # an Enumeration's item names (value = index)
    lo: float = -FINITE
    hi: float = FINITE
    open: int = 0        # 1: lo excluded, 2: hi excluded

    @property
    def type(self) -> str:
        if self.choices:
            return "Enumeration"
        return "Integer" if self.kind == "integer" else "Real"


def _range(name: str) -> dict:
    """The range footsim.model.params checks, as bounds."""
    if name in params.CHOICES:
        return {"lo": 0.0, "hi": float(len(params.CHOICES[name]) - 1)}
    if name in ("nu", "nu_ground"):
        return {"lo": -1.0, "hi": 0.5, "open": 3}
    if name == "restitution":
        return {"lo": 0.0, "hi": 1.0, "open": 1}
    if name == "v_impact" or name in params.NON_NEGATIVE:
        return {"lo": 0.0}
    if name in params.POSITIVE:
        return {"lo": 0.0, "hi": math.inf if name == "E_ground" else FINITE, "open": 1}
    return {}


def _parameter(name: str, vr: int, unit: str, description: str, start: float) -> ScalarVariable:
    choices = params.CHOICES.get(name, ())
    kind = "integer" if choices or name in INTEGERS else "real"
    return ScalarVariable(name, vr, kind, unit, description, start, choices, **_range(name))


def variables(values: dict[str, float]) -> list[ScalarVariable]:
    """Every variable of the FMU, by value reference; start values from ``values`` (a preset)."""
    manifest = artifacts.manifest()
    out: list[ScalarVariable] = []
    for q in manifest["parameters"]:
        name, vr = q["name"], len(out)
        if name in params.DERIVED:
            out.append(ScalarVariable(name, vr, "calculated", q["unit"], q["description"] + "; computed at the first "
                                "step from the sole and the input theta1", None))
        elif name == "v_impact":
            out.append(_parameter(name, vr, q["unit"], q["description"] + "; 0: v0 (the default)",
                                  values.get(name, 0.0)))
        else:
            out.append(_parameter(name, vr, q["unit"], q["description"], values[name]))
    for name in SETTINGS:
        unit, description = params.STANCE[name]
        out.append(_parameter(name, len(out), unit, description, values[name]))
    w0, theta0 = simulation.case_setup("walk", values)[1].at(0.0)
    for (name, unit, description), start in zip(INPUTS, (float(w0), float(theta0))):
        out.append(ScalarVariable(name, len(out), "input", unit, description, start))
    for name in manifest["outputs"]:
        unit = next((u for suffix, u in OUTPUT_UNITS if name.endswith(suffix)), "-")
        out.append(ScalarVariable(name, len(out), "output", unit, OUTPUTS.get(name, ""), None))
    return out


def _number(x: float) -> str:
    return "INF" if x == math.inf else "-INF" if x == -math.inf else repr(float(x))


def _scalar(v: ScalarVariable) -> str:
    causality = {"calculated": "calculatedParameter", "input": "input", "output": "output"}.get(v.kind, "parameter")
    variability = "discrete" if v.name in DISCRETE else "continuous" if v.kind in ("input", "output") else "fixed"
    head = (f'<ScalarVariable name={quoteattr(v.name)} valueReference="{v.vr}" causality="{causality}" '
            f'variability="{variability}"')
    if v.start is None:
        head += ' initial="calculated"'
    if v.description:
        head += f" description={quoteattr(v.description)}"
    attrs = ""
    if v.type == "Enumeration":
        attrs += f' declaredType="{v.name}"'
    if v.type == "Real":
        attrs += f' unit="{UNITS[v.unit][0]}"'
    if v.type != "Enumeration":
        if v.lo > -FINITE:
            attrs += f' min="{_number(v.lo) if v.type == "Real" else int(v.lo)}"'
        if v.hi < FINITE:
            attrs += f' max="{_number(v.hi) if v.type == "Real" else int(v.hi)}"'
    if v.start is not None:
        attrs += f' start="{_number(v.start) if v.type == "Real" else int(v.start)}"'
    return f"    {head}>\n      <{v.type}{attrs}/>\n    </ScalarVariable>"


def _unit(name: str, exponents: dict[str, int]) -> str:
    base = "".join(f' {k}="{e}"' for k, e in exponents.items())
    return f'    <Unit name="{name}"><BaseUnit{base}/></Unit>'


def model_description(variables: list[ScalarVariable], guid: str, t_stop: float, dt: float,
                      sources: tuple[str, ...]) -> str:
    """modelDescription.xml of FMI 2.0 Co-Simulation, model identifier ``footsim``."""
    units = sorted(dict(UNITS[v.unit] for v in variables if v.type == "Real").items())
    enums = [v for v in variables if v.choices]
    index = {v.name: i for i, v in enumerate(variables, start=1)}
    outputs = [v for v in variables if v.kind == "output"]
    initial = [v for v in variables if v.kind in ("output", "calculated")]
    files = "".join(f'\n      <File name="{f}"/>' for f in sources)
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="2.0" modelName="footsim" guid="{guid}"',
        '  description="Transtibial prosthetic foot in stance: two vertical masses, an ankle with vertical and '
        'rotational springs, a sole of circular arcs rolling on the ground through a Hertz contact (RK4 steps of dt)"',
        '  generationTool="footsim (footsim/embed/fmu.py)" variableNamingConvention="flat" numberOfEventIndicators="0">',
        '  <CoSimulation modelIdentifier="footsim" canHandleVariableCommunicationStepSize="true" '
        'canInterpolateInputs="true" maxOutputDerivativeOrder="0" canNotUseMemoryManagementFunctions="true" '
        'canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false">',
        f"    <SourceFiles>{files}\n    </SourceFiles>",
        "  </CoSimulation>",
        "  <UnitDefinitions>", *(_unit(n, e) for n, e in units), "  </UnitDefinitions>",
        "  <TypeDefinitions>",
        *(f'    <SimpleType name="{v.name}"><Enumeration>'
          + "".join(f'<Item name={quoteattr(c)} value="{i}"/>' for i, c in enumerate(v.choices))
          + "</Enumeration></SimpleType>" for v in enums),
        "  </TypeDefinitions>",
        "  <LogCategories>",
        '    <Category name="logStatusError" description="errors: a refused step size, a value out of range"/>',
        '    <Category name="logStatusWarning" description="warnings: input derivatives above the first"/>',
        "  </LogCategories>",
        f'  <DefaultExperiment startTime="0" stopTime="{_number(t_stop)}" stepSize="{_number(dt)}"/>',
        "  <ModelVariables>", *(_scalar(v) for v in variables), "  </ModelVariables>",
        "  <ModelStructure>",
        "    <Outputs>", *(f'      <Unknown index="{index[v.name]}"/>' for v in outputs), "    </Outputs>",
        "    <InitialUnknowns>", *(f'      <Unknown index="{index[v.name]}"/>' for v in initial),
        "    </InitialUnknowns>",
        "  </ModelStructure>",
        "</fmiModelDescription>",
    ]
    return "\n".join(lines) + "\n"


def _c_number(x: float) -> str:
    return "INFINITY" if x == math.inf else "-INFINITY" if x == -math.inf else repr(float(x))


def c_header(variables: list[ScalarVariable], guid: str) -> str:
    """footsim_fmu.h: value references, names, start values and ranges for footsim/csrc/fmu.c."""
    vr = {v.name: v.vr for v in variables}
    outputs = [v.name for v in variables if v.kind == "output"]
    n_p = len(artifacts.manifest()["parameters"])
    lines = [
        "/* The variables of footsim.fmu, written by footsim/embed/fmu.py from generated/manifest.json and a preset. */",
        "#ifndef FOOTSIM_FMU_H", "#define FOOTSIM_FMU_H", "#include <math.h>", "",
        f'#define FMU_GUID "{guid}"',
        f"#define FMU_NV {len(variables)}  /* variables v[0 .. FMU_NV - 1], by value reference */",
        f"#define FMU_NP {n_p}  /* v[0 .. FMU_NP - 1]: the model's p */",
        *(f"#define FMU_{n.upper()} {vr[n]}" for n in ("H_ref", "v_impact", "n_spheres", *SETTINGS)),
        f"#define FMU_W {vr['w']}  /* inputs w, theta1: FMU_W, FMU_W + 1 */",
        f"#define FMU_Y {vr[outputs[0]]}  /* outputs: the step's y, FMU_Y .. FMU_Y + FMU_NY - 1 */",
        f"#define FMU_NY {len(outputs)}",
        f"#define FMU_Y_THETA2 {outputs.index('theta2_rad')}",
        f"#define FMU_STATE_BOUND {simulation.BOUND!r}  /* [m, m/s] a state beyond it has diverged */",
        f"#define FMU_THETA2_BOUND {simulation.THETA2_BOUND!r}  /* [rad] */", "",
        f"enum {{ {', '.join(KINDS)} }};",
        "/* per variable: name, kind, start value, range lo, hi, and which ends are excluded (1: lo, 2: hi);",
        "   hi = INFINITY admits inf */",
        "static const struct { const char *name; int kind; double start, lo, hi; int open; } FMU_VAR[FMU_NV] = {",
        *(f'    {{"{v.name}", FMU_{v.kind.upper()}, {_c_number(0.0 if v.start is None else v.start)}, '
          f"{_c_number(v.lo)}, {_c_number(v.hi)}, {v.open}}}," for v in variables),
        "};",
        "", "#endif",
    ]
    return "\n".join(lines) + "\n"
