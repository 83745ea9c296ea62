"""The layers run one way: pyproject.toml's import-linter contracts hold, and nothing below the
command line imports it.

    cli > studies | embed > fitting > recordings > model > errors; no sympy, casadi or derive
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "footsim"
CLI = PACKAGE / "cli"


def _imported(path: Path) -> set[str]:
    """The modules a source file imports, anywhere in it (functions included), as absolute names."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, base] if base else parent)
            out.add(base)
            out.update(f"{base}.{alias.name}" for alias in node.names)
    return out


def test_import_linter_contracts_are_kept() -> None:
    lint = Path(sys.executable).with_name("lint-imports")
    res = subprocess.run([str(lint), "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "0 broken" in res.stdout, res.stdout


def test_nothing_below_the_command_line_imports_it() -> None:
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.is_relative_to(CLI):
            continue
        names = _imported(path)
        if any(n == "footsim.cli" or n.startswith("footsim.cli.") for n in names):
            offenders.append(str(path.relative_to(ROOT)))
    assert not offenders, f"import footsim.cli below the command line: {', '.join(offenders)}"
