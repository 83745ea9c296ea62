"""Parameter files: the embedded preset, ``--params FILE`` and ``--set NAME=VALUE``, checked.

A preset is TOML; its tables only group the names, which are unique: the model's parameters (listed
with units in ``generated/manifest.json``) and the stance settings of :data:`STANCE`.
"""
from __future__ import annotations

import functools
import math
import tomllib
from pathlib import Path

from footsim.errors import InputError
from footsim.model import artifacts
from footsim.model.sole import check_sole

PRESET = Path(__file__).parent.parent / "presets" / "paper.toml"

STANCE: dict[str, tuple[str, str]] = {
    "v0": ("m/s", "initial downward velocity of the foot and the body at heel strike"),
    "T": ("s", "stance duration"),
    "dt": ("s", "RK4 time step"),
    "theta1_start": ("rad", "leg angle at heel strike"),
    "theta1_end": ("rad", "leg angle at toe-off"),
    "impact_velocity_factor": ("-", "impact case: factor on v0 (Sec. 5, first case)"),
    "M_run": ("kg", "run case: constant effective mass (Sec. 5, second case)"),
    "rolling": ("-", "ankle drop Delta q2: 0 exact (support function), 1 the paper's incremental Eqs. 10-12"),
    "junction": ("-", "Hertz stiffness at an arc junction: 0 patch (blended while the contact patch spans "
                      "both arcs), 1 sharp (switched with the arc, the paper's)"),
}
OPTIONAL = {"v_impact": "defaults to the case's initial velocity"}
DERIVED = {"H_ref": "the ankle height at heel strike, computed from the sole and theta1_start"}
"""Model parameters the runners compute; a preset may not set them."""
DEFAULTS = {"junction": 0.0}
"""Filled in by :func:`load` when a preset does not give them (presets older than the parameter)."""
MAX_STEPS = 2_000_000
"""Longest stance in RK4 steps (200 s at dt = 1e-4 s; its 14 outputs take 224 MB)."""
POSITIVE = ("m_p", "M_max", "M_min", "E", "E_ground", "K_T", "K_theta", "T", "dt", "M_run",
            "impact_velocity_factor", "v_impact")
NON_NEGATIVE = ("zeta", "n_spheres", "g", "v0")


_MANIFEST = artifacts.manifest()
MODEL_PARAMETERS: tuple[dict, ...] = tuple(_MANIFEST["parameters"])
"""The model's parameters (name, unit, description), in the order of the generated ``p``."""
CHOICES: dict[str, tuple[str, ...]] = {k: tuple(v) for k, v in _MANIFEST["choices"].items()}
"""Parameters given by name in a preset or --set; stored as the index of the name."""


@functools.cache
def units() -> dict[str, str]:
    """Every parameter's unit, the model's and the stance settings' (one dict, to be read only)."""
    out = {q["name"]: q["unit"] for q in MODEL_PARAMETERS}
    out.update({k: v[0] for k, v in STANCE.items()})
    return out


def load(path: Path | None = None, overrides: list[str] = ()) -> dict[str, float]:
    """Read a preset (default: the embedded one), apply ``NAME=VALUE`` overrides, and check it."""
    source = Path(path) if path else PRESET
    return apply(_read(source), overrides, str(source))


def apply(values: dict[str, float | str], overrides: list[str] = (), source: str = "the parameters") -> dict[str, float]:
    """``values`` (a preset's, read or given as a dict; choices by name or index) with the
    ``NAME=VALUE`` overrides of ``--set`` applied, checked; ``source`` names them in errors."""
    values = {name: _number(v, name, source) for name, v in values.items()}
    origin = dict.fromkeys(values, source)
    for name, default in DEFAULTS.items():
        if name not in values:
            values[name], origin[name] = default, f"{source} (default of {name})"
    for item in overrides:
        name, value = _parse_override(item)
        values[name] = value
        origin[name] = f"$set {name}"
    check(values, origin, source)
    return values


def _read(path: Path) -> dict[str, float]:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such parameter file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a valid TOML file: {exc}") from None
    flat: dict[str, float] = {}
    for key, value in data.items():
        for name, v in (value.items() if isinstance(value, dict) else [(key, value)]):
            if name in flat:
                raise InputError(f"{path}: parameter {name} is given twice")
            flat[name] = _number(v, name, str(path))
    return flat


def _number(value: object, name: str, where: str) -> float:
    if name in CHOICES and isinstance(value, str):
        if value not in CHOICES[name]:
            raise InputError(f"{where}: {name} = {value!r}: choose one of {', '.join(CHOICES[name])}")
        return float(CHOICES[name].index(value))
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: parameter {name} = {value!r} is not a number")
    return float(value)


def _parse_override(item: str) -> tuple[str, float]:
    name, sep, text = item.partition("=")
    name = name.strip()
    if not sep or not name:
        raise InputError(f"$set {item!r}: expected NAME=VALUE")
    try:
        value: object = float(text)
    except ValueError:
        value = text.strip()
    return name, _number(value, name, f"$set {name}")


def check(values: dict[str, float], origin: dict[str, str] | str, source: str = "") -> None:
    """Refuse unknown, missing or impossible parameters, naming the first one and where it came from
    (``origin``: per parameter, or one place for all)."""
    if isinstance(origin, str):
        origin, source = dict.fromkeys(values, origin), origin
    known = set(units()) - set(DERIVED)
    for name in set(values) & set(DERIVED):
        raise InputError(f"{origin.get(name, source)}: parameter {name} is not set by hand: it is {DERIVED[name]}")
    for name in values:
        if name not in known:
            raise InputError(f"{origin[name]}: unknown parameter {name} (known: {', '.join(sorted(known))})")
    for name in sorted(known - set(values) - set(OPTIONAL)):
        raise InputError(f"{source}: parameter {name} [{units()[name]}] is missing")
    _check_values(values, lambda name: origin.get(name, source))


def _check_values(values: dict[str, float], where) -> None:
    for name, v in values.items():
        if math.isnan(v) or (math.isinf(v) and name != "E_ground"):
            raise InputError(f"{where(name)}: parameter {name} = {v} must be finite")
    for name in (n for n in POSITIVE if n in values):
        if not values[name] > 0:
            raise InputError(f"{where(name)}: parameter {name} = {values[name]:g} {units()[name]} must be positive")
    for name in NON_NEGATIVE:
        if values[name] < 0:
            raise InputError(f"{where(name)}: parameter {name} = {values[name]:g} must not be negative")
    for name in ("nu", "nu_ground"):
        if not -1 < values[name] < 0.5:
            raise InputError(f"{where(name)}: parameter {name} = {values[name]:g}: a Poisson ratio lies in (-1, 0.5)")
    if not 0 < values["restitution"] <= 1:
        raise InputError(f"{where('restitution')}: parameter restitution = {values['restitution']:g} must lie in (0, 1]")
    for name, names in CHOICES.items():
        if values[name] not in range(len(names)):
            raise InputError(f"{where(name)}: parameter {name} = {values[name]:g}: use 0-{len(names) - 1} or a name "
                             f"({', '.join(names)})")
    if values["law"] > 0 and "v_impact" not in values and not values["v0"] > 0:
        raise InputError(f"{where('v0')}: parameter v0 = {values['v0']:g} m/s: the hysteresis laws need a "
                         "positive impact velocity (set v0 or v_impact)")
    if values["n_spheres"] != int(values["n_spheres"]):
        raise InputError(f"{where('n_spheres')}: parameter n_spheres = {values['n_spheres']:g} must be a whole number")
    if values["M_min"] >= values["M_max"]:
        raise InputError(f"{where('M_min')}: parameter M_min = {values['M_min']:g} kg must be below M_max")
    if values["dt"] >= values["T"]:
        raise InputError(f"{where('dt')}: parameter dt = {values['dt']:g} s must be below T = {values['T']:g} s")
    steps = values["T"] / values["dt"]
    if steps > MAX_STEPS:
        culprit = next((n for n in ("dt", "T") if where(n).startswith("$set")), "dt")
        raise InputError(f"{where(culprit)}: T / dt = {values['T']:g} s / {values['dt']:g} s asks for {steps:.3g} "
                         f"RK4 steps, at most {MAX_STEPS:.0e} (every step's outputs are kept)")
    problems = check_sole(values)
    if problems:
        arcs = sorted(n for n in values if n.startswith("arc"))
        culprit = next((n for n in arcs if where(n).startswith("$set")), "arc1_cx")
        raise InputError(f"{where(culprit)}: sole: {problems[0]}")

