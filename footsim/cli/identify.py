"""Identify the foot's stiffness and damping from measured vertical ground reaction forces.

    footsim identify FILE [FILE ...] [--mass [FILE=]KG] [--side [FILE=]left|right]
                     [--stance [FILE=]K|all] [--time-col [FILE=]C] [--force-col [FILE=]C]
                     [--contra-col [FILE=]C] [--no-zero [FILE]] [--lowpass [FILE=]HZ]
                     [--contra-lowpass [FILE=]HZ] [--resample [FILE=]HZ] [--leg-angle-col [FILE=]C]
                     [--leg-angle-unit [FILE=]deg|rad] [--shank-markers [FILE=]KNEE,ANKLE]
                     [--leg-angle fit|preset] [--uncertain NAME=VALUE:SD]
                     [--params TOML] [--fit NAMES]
                     [--bounds NAME=LO:HI] [--end-fraction F] [--intervals auto|profile|wald]
                     [--com K] [--out DIR]
                     [--each [--processes N | --workers N | --scheduler ADDR] [--resume]]

Reads CSV (with or without header) and OpenSim .mot/.sto ground-reaction files, detects the
stance phases of the prosthetic side, fits the simulated contact force to the measured one with
the exact Jacobian of the compiled model (footsim.fitting.identification), prints a table and writes
``identified.json``, ``fit.csv`` and ``fit.png`` to ``--out`` (default ``out/identify``).

Several files are trials of one subject and foot: fitted jointly (shared parameters, each
stance with its own heel-strike shift, duration change and touchdown velocity) and reported per
file and per stance. The per-file options take a plain value for every file, or FILE=VALUE for
one (FILE as given on the command line, or its name); both may be repeated, e.g.
``a.mot b.csv --mass 72.6 --side a.mot=left``.

``--each`` fits each file on its own instead (many subjects at once), in parallel: ``--processes N``
(default one per core), ``--workers N`` (a Dask LocalCluster) or ``--scheduler tcp://HOST:PORT``;
writes ``population.csv`` (a row per file and stance, a failed file a row with its error) and
``population.png`` (footsim/studies/population.py). Ctrl-C exits 130 keeping what is done;
``--resume`` continues without refitting it.

Before the stances are detected each recording is conditioned (footsim/recordings/conditioning.py):
each plate's zero offset, estimated from its swing phases, is subtracted (``--no-zero`` keeps the raw
force); the fitted force and the other plate's are low-pass filtered only with ``--lowpass`` and
``--contra-lowpass``; a time column with gaps or varying steps is refused unless ``--resample``.

The leg angle theta1 comes from the recording's column (``--leg-angle-col``) or a C3D file's knee
and ankle markers (``--shank-markers``); without one each
stance's leg angle at touchdown and at toe-off is fitted (``--leg-angle fit``, the default; theta1
linear between them) or the preset's is assumed (``--leg-angle preset``). ``--mass 72.6:0.5`` gives
the body mass's standard uncertainty (default 1 % of a given mass, 2 % of an estimated one): the
mass is fitted with it as a prior. ``--uncertain m_p=1.2:0.2`` gives that of a fixed parameter,
which widens the intervals; the table says how much of each interval each one makes. So do what
the fit assumes: the other plate's noise
(measured on it), a weight share completed from the walking template (+-0.1) and an assumed leg
angle (+-3 deg at touchdown and at toe-off).

``--com K`` (off by default: the paper's model) adds the centre-of-mass extension: the body's
vertical acceleration over each stance, K harmonics of the stance duration with amplitudes fitted
per stance, acts as an effective weight share w + a(t) / g (footsim/fitting/com.py, docs/identification.md).

Bad input is one line on stderr naming the file and line or column, exit status 2, and no output
folder left behind.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from footsim.cli.common import Parser, flags, frequency
from footsim.errors import FLAGS, InputError, with_flags
from footsim.fitting import coordinates
from footsim.recordings.options import RecordingOptions

DEFAULT_OUT = "out/identify"
PER_FILE = ("mass", "side", "stance", "time_col", "force_col", "contra_col", "lowpass", "contra_lowpass", "resample",
            "leg_angle_col", "leg_angle_unit", "shank_markers")


def parser() -> argparse.ArgumentParser:
    p = Parser(prog="footsim identify", description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n", 2)[2],
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("data", nargs="+", metavar="FILE",
                   help="CSV, OpenSim .mot/.sto or C3D files with time [s] and vertical GRF [N]")
    for flag, value, text in (
            ("--mass", "KG[:SD]", "body mass [kg] and its standard uncertainty [kg] (default 1 %% of a given "
                                  "mass), fitted with them as a prior; without it estimated from whole "
                                  "strides (2 %%)"),
            ("--side", "SIDE", "prosthetic side, left or right (default: right / first plate)"),
            ("--stance", "K", "stance number (1-based) or 'all' (default)"),
            ("--time-col", "C", "time column (name or 0-based index)"),
            ("--force-col", "C", "vertical force column of the prosthetic side"),
            ("--contra-col", "C", "vertical force column of the other side"),
            ("--lowpass", "HZ", "zero-lag 4th-order Butterworth low-pass of the fitted force, cut-off [Hz] "
                                "(default: none)"),
            ("--contra-lowpass", "HZ", "the same filter on the other plate's force, cut-off [Hz] (default: none; "
                                       "0 or off: none)"),
            ("--resample", "HZ", "resample a time column with gaps or varying steps onto a uniform grid [Hz] "
                                 "(linear interpolation; default: refused)")):
        p.add_argument(flag, action="append", default=[], metavar=f"[FILE=]{value}",
                       help=f"{text} (repeatable; VALUE for every file or FILE=VALUE for one)")
    p.add_argument("--no-zero", nargs="?", const="", action="append", default=[], metavar="FILE",
                   help="keep the raw force of every file, or of FILE (default: each plate's zero offset, from its "
                        "swing phases, is subtracted)")
    p.add_argument("--leg-angle-col", action="append", default=[], metavar="[FILE=]C",
                   help="leg angle theta1 column, the shank to the vertical (CSV / OpenSim; repeatable: VALUE for "
                        "every file or FILE=VALUE for one)")
    p.add_argument("--leg-angle-unit", action="append", default=[], metavar="[FILE=]deg|rad",
                   help="its unit (default: by the column's name, _deg or _rad)")
    p.add_argument("--shank-markers", action="append", default=[], metavar="[FILE=]KNEE,ANKLE",
                   help="leg angle theta1 from a C3D file's knee and ankle markers: the shank to the vertical in the "
                        "sagittal plane (repeatable: VALUE for every file or FILE=VALUE for one)")
    p.add_argument("--leg-angle", choices=("fit", "preset"), default="fit",
                   help="without --leg-angle-col or --shank-markers: fit each stance's leg angle at touchdown (0 to 30 deg) and at "
                        "toe-off (-35 to -10 deg) (default), or assume the preset's theta1_start to theta1_end")
    p.add_argument("--uncertain", action="append", default=[], metavar="NAME=VALUE:SD",
                   help="a fixed parameter's value and standard uncertainty, SI units (repeatable): widens the "
                        "intervals")
    p.add_argument("--params", metavar="TOML", help="preset TOML, SI units (default: the paper's)")
    p.add_argument("--fit", default=",".join(coordinates.FIT_DEFAULT), metavar="NAMES",
                   help="comma-separated parameters to fit (default %(default)s)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="search range of a fitted parameter, SI units (repeatable; defaults in "
                        "footsim/fitting/coordinates.py)")
    p.add_argument("--end-fraction", type=float, default=None, metavar="F",
                   help="fit the stance up to this fraction [-] of its duration (default 0.9: the toe roll-off, where the contact "
                        "opens and the model unloads, is left out)")
    p.add_argument("--intervals", choices=("auto", "profile", "wald"), default="auto",
                   help="95 %% intervals: Wald where the chi-square is quadratic enough, else profile "
                        "likelihood (auto, default), always profile, or always Wald")
    p.add_argument("--com", default="0", metavar="K",
                   help="centre-of-mass extension: K harmonics (1-3) of the body's vertical acceleration per "
                        "stance, added to the weight share as a(t) / g; 0 (default) is the paper's model")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help=f"output folder (default {DEFAULT_OUT})")
    each = p.add_argument_group("many subjects at once (--each: population.csv, population.png)")
    each.add_argument("--each", action="store_true",
                      help="fit each FILE on its own (not jointly), in parallel (footsim/studies/population.py)")
    where = each.add_mutually_exclusive_group()
    where.add_argument("--processes", type=int, metavar="N", help="worker processes (default: one per core)")
    where.add_argument("--workers", type=int, metavar="N", help="run on a Dask LocalCluster of N processes")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on the Dask cluster of this scheduler")
    each.add_argument("--resume", action="store_true", help="continue an interrupted --each run in --out")
    return p


def out_dir(argv: list[str]) -> Path:
    """The output folder named on the command line (before full parsing), which :func:`footsim.cli.run`
    removes if the identification fails having created it."""
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--out", default=DEFAULT_OUT)
    try:
        known, _ = pre.parse_known_args(argv)
    except SystemExit:
        return Path(DEFAULT_OUT)
    return Path(known.out)


def per_file(option: str, items: list[str], files: list[str]) -> dict[str, str]:
    """The value of a per-file option for each file: plain items apply to all, FILE=VALUE to one."""
    names = {}
    for f in files:
        names.setdefault(Path(f).name, []).append(f)
    plain, specific = None, {}
    for item in items:
        key, sep, value = item.partition("=")
        target = [key] if key in files else names.get(key, [])
        if sep and len(target) > 1:
            raise InputError(f"{option} {item!r}: {key} names several recordings; give its path as on the command line")
        if sep and target:
            if target[0] in specific:
                raise InputError(f"{option} {key}: given twice")
            specific[target[0]] = value
        elif sep and option in ("--mass", "--side", "--stance"):
            raise InputError(f"{option} {item!r}: {key} is not one of the recordings ({', '.join(files)})")
        else:
            if plain is not None:
                raise InputError(f"{option}: two values for every file ({plain!r}, {item!r}); "
                                 "give FILE=VALUE for one file")
            plain = item
    return {f: specific.get(f, plain) for f in files}


def _mass(text: str | None) -> float | None:
    """--mass KG or KG:SD: the mass [kg]."""
    if text is None:
        return None
    try:
        value = float(text.partition(":")[0])
    except ValueError:
        raise InputError(f"--mass {text!r}: not a number (kilograms, or KG:SD)") from None
    if not math.isfinite(value):
        raise InputError(f"--mass {text}: not a finite number")
    return value


def _mass_sd(text: str | None) -> float | None:
    """--mass KG:SD: the standard uncertainty [kg] (None without one)."""
    if text is None or ":" not in text:
        return None
    try:
        return float(text.partition(":")[2])
    except ValueError:
        raise InputError(f"--mass {text!r}: the uncertainty after ':' is not a number (kilograms)") from None


def uncertain(items: list[str]) -> dict[str, tuple[float, float]]:
    """--uncertain NAME=VALUE:SD items as {name: (value, sd)}."""
    out = {}
    for item in items:
        name, _, rest = item.partition("=")
        value, _, sd = rest.partition(":")
        try:
            out[name.strip()] = (float(value), float(sd))
        except ValueError:
            raise InputError(f"--uncertain {item!r}: give NAME=VALUE:SD (SI units)") from None
    return out


def _options(args: argparse.Namespace) -> dict[str, RecordingOptions]:
    """Per-file options checked before any file is read."""
    files = list(args.data)
    if len(set(files)) != len(files):
        raise InputError(f"{', '.join(files)}: a recording is given twice")
    given = {name: per_file("--" + name.replace("_", "-"), getattr(args, name), files) for name in PER_FILE}
    raw = per_file("--no-zero", [f"{item}=raw" if item else "raw" for item in args.no_zero], files)
    return {f: RecordingOptions(given["stance"][f] or "all", _mass(given["mass"][f]), given["side"][f],
                                given["time_col"][f], given["force_col"][f], given["contra_col"][f],
                                False if raw[f] else None,
                                *(_hz("--" + n.replace("_", "-"), given[n][f])
                                  for n in ("lowpass", "contra_lowpass", "resample")),
                                mass_sd=_mass_sd(given["mass"][f]), leg_angle_col=given["leg_angle_col"][f],
                                leg_angle_unit=given["leg_angle_unit"][f],
                                shank_markers=given["shank_markers"][f]).checked()
            for f in files}


def _hz(option: str, text: str | None) -> float | None:
    """A frequency [Hz] of a per-file option ('off' or 'none': 0, no filter)."""
    if text is None:
        return None
    try:
        return frequency(text)
    except InputError:
        raise InputError(f"{option} {text!r}: not a frequency in Hz") from None


def main(argv: list[str] | None = None) -> int:
    """``footsim identify ARGV``: 0 when done; bad input raises InputError naming the flags."""
    with flags():
        return _main(parser().parse_args(argv))


def _main(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    if args.each:
        return _each(args)
    for name in ("processes", "workers", "scheduler", "resume"):
        if getattr(args, name):
            raise InputError(f"--{name}: only with --each (each file fitted on its own)")
    from footsim.fitting import from_files
    job = from_files.prepare(_options(args), **_fit_arguments(args))
    from footsim.recordings.stance_file import describe
    for f in job.files:
        for warning in f["warnings"]:
            print(f"warning: {with_flags(warning)}")
        print(f"{f['recording']}: force {f['force_column']!r}"
              + (f", contralateral {f['contra_column']!r}" if f["contra_column"] else ", no contralateral force")
              + f"; body mass {f['body_mass_kg']:.1f} kg ({with_flags(f['body_mass_source'])})"
              + (f"; leg angle from the {f['leg_angle_from']}" if f.get("leg_angle_from") else ""))
        print(f"  stance{'s' * (len(f['stances']) != 1)} {', '.join(map(str, f['stances']))}; effective mass "
              f"from the {f['effective_mass_from']}"
              + (f"; skipped {', '.join(_skip(s) for s in f['skipped_stances'])}" if f["skipped_stances"] else ""))
        print(f"  {with_flags(describe(f['conditioning']))}")
    done = from_files.fit(job)
    result = done.result
    print(result.table())
    sm = result.smoothing
    if sm.get("smoothed"):
        print(f"contact law smoothed (smooth maxima): force within "
              f"{sm['max_abs_difference_N']:.3g} N ({sm['max_difference_pct_of_peak']:.2g} % of peak) of the sharp model")
    for warning in result.warnings:
        print(f"warning: {with_flags(warning)}")
    written = from_files.write(out, done)
    print(f"wrote {', '.join(map(str, written))}"
          + (f"; R^2 {done.r2:.3g} is BELOW 0: the fit is not usable" if done.r2 < 0 else ""))
    return 0


def _fit_arguments(args: argparse.Namespace) -> dict:
    """The keyword arguments of footsim.fitting.from_files.prepare (all but the files' options)."""
    return {"params": args.params, "fit": [n.strip() for n in args.fit.split(",") if n.strip()],
            "bounds": coordinates.parse_bounds(args.bounds), "end_fraction": args.end_fraction,
            "intervals": args.intervals, "com": args.com, "leg_angle": args.leg_angle,
            "uncertain": uncertain(args.uncertain)}


def _each(args: argparse.Namespace) -> int:
    """``--each``: every file fitted on its own into population.csv and population.png; 130 when interrupted."""
    from footsim.studies import population
    try:
        rows = population.identify_each(args.data, args.out, _options(args), processes=args.processes,
                                        workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                                        flags=FLAGS, **_fit_arguments(args))
    except KeyboardInterrupt:
        done = len(list((Path(args.out) / population.FITS).glob("*.json")))
        print(f"\ninterrupted: {done} of {len(args.data)} files are saved in {args.out}; run the same command "
              "with --resume to continue", file=sys.stderr)
        return 130
    failed = [r for r in rows if r["status"] == "failed"]
    for r in failed:
        print(f"failed: {r['file']}: {r['message']}")
    print(f"{len({r['file'] for r in rows}) - len(failed)} of {len(args.data)} files identified, "
          f"{len(rows) - len(failed)} stances; wrote {Path(args.out) / population.TABLE}, "
          f"{Path(args.out) / population.FIGURE}")
    return 0


def _skip(s: dict) -> str:
    return f"{s['stance']} ({s['reason']})" if s["stance"] else f"a fragment ({s['reason']})"

