"""``footsim fmu``: build the model as an FMI 2.0 Co-Simulation FMU (footsim.embed.fmu.build).

    footsim fmu [--params FILE] [--out PATH]          # default build/footsim.fmu (make fmu)

The FMU holds modelDescription.xml (the parameters with the preset's start values, SI units; the
inputs w [-] and theta1 [rad]; the output channels), binaries/linux64/footsim.so and sources/ with
the same C. It needs gcc and the FMI 2.0 headers of the installed fmpy.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from footsim.cli.common import Parser, flags


def parser() -> argparse.ArgumentParser:
    from footsim.embed.fmu import DEFAULT_OUT
    ap = Parser(prog="footsim fmu", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, metavar="FILE",
                    help="preset of the start values (TOML, SI units); default: the embedded paper.toml")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="PATH",
                    help=f"the FMU to write (default: {DEFAULT_OUT})")
    return ap


def main(argv: list[str] | None = None) -> int:
    """``footsim fmu ARGV``: 0 when the FMU is written; bad input raises InputError naming the flags."""
    with flags():
        args = parser().parse_args(argv)
        from footsim.embed.fmu import build
        print(f"fmu: {build(args.out, args.params)}")
    return 0
