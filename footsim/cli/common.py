"""What every command shares: bad input is one line on stderr and exit status 2.

    ap = Parser(prog="footsim simulate", description=...)   # argparse errors as one-line InputErrors
    add_recording_options(ap, "footsim identify")            # --stance, --mass, ..., --shank-markers
    run(lambda: main(argv), out_dir)                         # InputError, DivergenceError: one line, exit 2
    with flags(): ...                                        # library errors re-raised with the flags

Imports neither NumPy nor the model: ``footsim --help`` loads this module only.
"""
from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Callable

from footsim.errors import DivergenceError, InputError, StaleBuildError


@contextmanager
def flags() -> Iterator[None]:
    """Library errors raised inside re-raised with the command line's flags for the arguments they name."""
    try:
        yield
    except InputError as exc:
        raise InputError(exc.render()) from None


class Parser(argparse.ArgumentParser):
    """argparse whose errors are one-line InputErrors naming the command (exit 2 through :func:`run`)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message} (see --help)")


def add_recording_options(ap: argparse.ArgumentParser, others: str) -> None:
    """The options that pick a stance of a force-plate recording (``--inputs``), as ``footsim identify``
    names them; ``others`` names the commands that share them, for the group's title."""
    rec = ap.add_argument_group(f"force-plate recordings (--inputs), as in {others}")
    rec.add_argument("--stance", type=int, metavar="K", help="stance number, 1-based (needed when there are several)")
    rec.add_argument("--mass", type=float, metavar="KG", help="body mass [kg]; default: estimated from whole strides")
    rec.add_argument("--side", choices=("left", "right"), help="prosthetic side (default: right / first plate)")
    rec.add_argument("--time-col", metavar="C", help="time column (name or 0-based index)")
    rec.add_argument("--force-col", metavar="C", help="vertical force of the prosthetic side (C3D: platform number)")
    rec.add_argument("--contra-col", metavar="C", help="vertical force of the other side (C3D: platform number)")
    rec.add_argument("--no-zero", dest="zero", action="store_false", default=None,
                     help="keep each plate's raw force (default: its zero offset, from its swing phases, is subtracted)")
    rec.add_argument("--lowpass", type=frequency, metavar="HZ",
                     help="zero-lag 4th-order Butterworth low-pass of the fitted force, cut-off [Hz] (default: none)")
    rec.add_argument("--contra-lowpass", type=frequency, metavar="HZ",
                     help="the same filter on the other plate's force, cut-off [Hz] (default: none)")
    rec.add_argument("--resample", type=frequency, metavar="HZ",
                     help="resample a time column with gaps or varying steps onto a uniform grid [Hz] "
                          "(linear interpolation; default: such a column is refused)")
    rec.add_argument("--leg-angle-col", metavar="C",
                     help="leg angle theta1 column, the shank to the vertical (CSV / OpenSim; default: the preset's "
                          "theta1_start to theta1_end)")
    rec.add_argument("--leg-angle-unit", choices=("deg", "rad"), help="its unit (default: by the column's name, "
                                                                      "_deg or _rad)")
    rec.add_argument("--shank-markers", metavar="KNEE,ANKLE",
                     help="leg angle theta1 from a C3D file's knee and ankle markers: the shank to the vertical in "
                          "the sagittal plane")


def recording_options(args: argparse.Namespace):
    """The RecordingOptions of :func:`add_recording_options`' flags (a 0 contra cut-off: no filter;
    other zeros are refused by the options' check)."""
    from footsim.recordings.options import RecordingOptions
    return RecordingOptions(args.stance, args.mass, args.side, args.time_col, args.force_col, args.contra_col,
                            args.zero, args.lowpass, args.contra_lowpass, args.resample,
                            leg_angle_col=args.leg_angle_col, leg_angle_unit=args.leg_angle_unit,
                            shank_markers=args.shank_markers)


def frequency(text: str) -> float:
    """A frequency [Hz] from the command line; 'off' or 'none' is 0 (no filter)."""
    if text.strip().lower() in ("off", "none"):
        return 0.0
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{text!r}: not a frequency in Hz") from None


def _expected(exc: BaseException) -> bool:
    """Bad input, a diverged run, or a stale build."""
    return isinstance(exc, (InputError, DivergenceError, StaleBuildError))


def run(main: Callable[[], int], out_dir: Path | None = None) -> None:
    """Call ``main``; turn the expected failures into one line and exit 2, and Ctrl-C into one line
    and exit 130, removing ``out_dir`` if ``main`` created it and failed (no partial output is left
    behind)."""
    existed = out_dir is not None and out_dir.exists()
    try:
        code = main()
    except KeyboardInterrupt:
        _remove_new(out_dir, existed)
        print("\ninterrupted", file=sys.stderr)
        sys.exit(130)
    except Exception as exc:
        if not _expected(exc):
            raise
        _remove_new(out_dir, existed)
        message = exc.render() if isinstance(exc, InputError) else str(exc)
        print(f"error: {message}", file=sys.stderr)
        sys.exit(2)
    sys.exit(code)


def _remove_new(out_dir: Path | None, existed: bool) -> None:
    """Remove ``out_dir`` if it did not exist before the run."""
    if out_dir is not None and not existed and out_dir.exists():
        shutil.rmtree(out_dir)
