"""``footsim bench``: the benchmark of the checkout footsim runs from (runners/benchmark.py, ``make bench``).

    footsim bench [--json FILE] [--repeats N] [--skip SECTION ...]   # runners/benchmark.py's options

The benchmark compares the compiled model with the SymPy one (derive/), so it needs the checkout:
an installed wheel holds the runtime only and says so (one line, exit status 2).
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from footsim.errors import InputError

CHECKOUT = Path(__file__).resolve().parents[2]
"""The folder above the footsim package: the checkout, or site-packages in an installed wheel."""
BENCHMARK = CHECKOUT / "runners" / "benchmark.py"


def main(argv: list[str] | None = None) -> int:
    """Run runners/benchmark.py ARGV with this interpreter; its exit status."""
    if not BENCHMARK.is_file():
        raise InputError(f"footsim bench: the benchmark needs a checkout of footsim (make bench there); "
                         f"{BENCHMARK} does not exist")
    argv = sys.argv[1:] if argv is None else list(argv)
    return subprocess.run([sys.executable, str(BENCHMARK), *argv]).returncode
