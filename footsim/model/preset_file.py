"""Write parameters as a complete preset (TOML) that footsim.model.params.load reads back to the same floats.

    path.write_text(preset_file.dumps(values, ["designed by runners/design.py"]))

The tables are the embedded preset's ([masses], [contact], [ankle], [sole], [stance]); every
number is written as Python's repr (the shortest text that parses back to the same float), named
choices (law, rolling, junction) by name, each with its unit and description as a comment.
"""
from __future__ import annotations

import tomllib

from footsim.model import params

_LAYOUT = tomllib.loads(params.PRESET.read_text(encoding="utf-8"))
TABLES: dict[str, str] = {name: table for table, entries in _LAYOUT.items() for name in entries}
"""The embedded preset's table of each parameter."""
ORDER = tuple(_LAYOUT)


def table_of(name: str) -> str:
    """The table a parameter goes in (one the embedded preset lacks: by its kind)."""
    if name in TABLES:
        return TABLES[name]
    if name in params.STANCE:
        return "stance"
    return "sole" if name.startswith("arc") else "contact"


def _describe(name: str) -> str:
    units = params.units()
    about = {q["name"]: q["description"] for q in params.MODEL_PARAMETERS}
    about.update({k: v[1] for k, v in params.STANCE.items()})
    return f"[{units.get(name, '-')}] {about.get(name, '')}".rstrip()


def _value(name: str, v: float) -> str:
    if name in params.CHOICES:
        return f'"{params.CHOICES[name][int(v)]}"'
    return repr(float(v))


def dumps(values: dict[str, float], header: list[str]) -> str:
    """The preset's text: the ``header`` lines as comments, then one table per group."""
    lines = [f"# {h}" for h in header]
    groups: dict[str, list[str]] = {t: [] for t in ORDER}
    for name, v in values.items():
        groups.setdefault(table_of(name), []).append(f"{name} = {_value(name, v)}   # {_describe(name)}")
    for table, entries in groups.items():
        if entries:
            lines += ["", f"[{table}]", *entries]
    return "\n".join(lines) + "\n"
