"""The ``footsim`` command: one subcommand per task, each in its own module of this package.

    footsim simulate --case walk                  # footsim/cli/simulate.py
    footsim identify trial.mot --mass 72.6        # footsim/cli/identify.py
    footsim survey --vary E=1e6:1e7:log ...       # footsim/cli/survey.py
    footsim design --maxiter 50                   # footsim/cli/design.py
    footsim fmu --out build/footsim.fmu           # footsim/cli/fmu.py
    footsim bench                                 # footsim/cli/bench.py (a checkout's runners/benchmark.py)
    footsim serve --port 8050                     # footsim/cli/serve.py (the studio, footsim.studio)

    from footsim.cli import main
    main(["simulate", "--case", "walk"])          # as the command line: exits with the status

A subcommand's module is imported only when it runs (``footsim --help`` imports neither NumPy nor
the model). Each module has ``main(argv) -> int``, which raises the library's errors with the
command line's flags (:func:`flags`), and may have ``out_dir(argv)``, the folder :func:`run`
removes when the command fails having created it. :mod:`footsim.cli.common` holds what they share.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from footsim.cli.common import Parser, add_recording_options, flags, run
from footsim.errors import InputError

__all__ = ["main", "run", "flags", "Parser", "add_recording_options", "COMMANDS"]

COMMANDS = {
    "simulate": "the paper's cases, or one stance of a file: table, CSV, figures",
    "identify": "the foot's stiffness and damping from force-plate recordings",
    "survey": "a stance over ranges of parameters, Sobol' indices, on Dask",
    "design": "the sole's arcs and stiffnesses of the lowest peak force",
    "fmu": "the model as an FMI 2.0 Co-Simulation FMU",
    "bench": "the checkout's benchmark (runners/benchmark.py, make bench)",
    "serve": "the studio: design a foot in the browser, live",
}
"""Each subcommand (the module footsim.cli.NAME) and its line in ``footsim --help``."""


class _Version(argparse.Action):
    """``--version``: the installed distribution's version, looked up only when asked for."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs) -> None:
        super().__init__(option_strings, dest, nargs=0, help="print footsim's version and exit")

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        from importlib import metadata
        print(f"footsim {metadata.version('footsim')}")
        parser.exit()


def parser() -> argparse.ArgumentParser:
    """The top-level parser: ``--help`` (the subcommands, a line each) and ``--version``."""
    ap = Parser(prog="footsim", description="The stance of a transtibial prosthetic foot: simulated by the "
                "compiled model, identified from force-plate recordings, surveyed, designed, exported.",
                epilog="`footsim COMMAND --help` shows a command's options and their units.")
    ap.add_argument("--version", action=_Version)
    commands = ap.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, text in COMMANDS.items():
        commands.add_parser(name, help=text, add_help=False)
    return ap


def main(argv: list[str] | None = None) -> None:
    """Run ``footsim ARGV`` and exit with the command's status: 0 when done, 2 on bad input (one line
    on stderr), 130 when interrupted; ``design`` and ``survey`` document their 1."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in COMMANDS:
        run(lambda: _no_command(argv))
    command = importlib.import_module(f"footsim.cli.{argv[0]}")
    out_dir = getattr(command, "out_dir", None)
    run(lambda: command.main(argv[1:]), out_dir(argv[1:]) if out_dir else None)


def _no_command(argv: list[str]) -> int:
    """``--help`` or ``--version`` (exit status 0), else a one-line error: the command comes first."""
    parser().parse_args(argv)
    raise InputError("footsim: the command comes first: footsim COMMAND [OPTIONS] (see --help)")
