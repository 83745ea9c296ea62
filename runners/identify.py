"""Identify the foot's stiffness and damping from measured vertical ground reaction forces.

    python runners/identify.py FILE [FILE ...] [--mass [FILE=]KG] [--side [FILE=]left|right]
                               [--stance [FILE=]K|all] [--time-col [FILE=]C] [--force-col [FILE=]C]
                               [--contra-col [FILE=]C] [--params TOML] [--fit NAMES]
                               [--bounds NAME=LO:HI] [--end-fraction F] [--intervals auto|profile|wald]
                               [--out DIR]

Reads CSV (with or without header) and OpenSim .mot/.sto ground-reaction files, detects the
stance phases of the prosthetic side, fits the simulated contact force to the measured one with
the exact Jacobian of the compiled model (footsim.identification), prints a table and writes
``identified.json``, ``fit.csv`` and ``fit.png`` to ``--out`` (default ``out/identify``).

Several files are trials of one subject and foot: fitted jointly (shared parameters, each
stance with its own heel-strike shift, duration change and touchdown velocity) and reported per
file and per stance. The per-file options take a plain value for every file, or FILE=VALUE for
one (FILE as given on the command line, or its name); both may be repeated, e.g.
``a.mot b.csv --mass 72.6 --side a.mot=left``.

Bad input is one line on stderr naming the file and line or column, exit status 2, and no output
folder left behind.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim import cli  # noqa: E402
from footsim.errors import InputError  # noqa: E402

DEFAULT_OUT = "out/identify"
PER_FILE = ("mass", "side", "stance", "time_col", "force_col", "contra_col")


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one-line InputErrors (exit 2 through footsim.cli)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"identify.py: {message} (see --help)")


def parser() -> argparse.ArgumentParser:
    p = _Parser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n", 2)[2],
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("data", nargs="+", help="CSV or OpenSim .mot/.sto files with time [s] and vertical GRF [N]")
    each = " (repeatable; VALUE for every file or FILE=VALUE for one)"
    p.add_argument("--mass", action="append", default=[], metavar="[FILE=]KG",
                   help="body mass [kg]; without it estimated from whole strides" + each)
    p.add_argument("--side", action="append", default=[], metavar="[FILE=]SIDE",
                   help="prosthetic side, left or right (default: right / first plate)" + each)
    p.add_argument("--stance", action="append", default=[], metavar="[FILE=]K",
                   help="stance number (1-based) or 'all' (default)" + each)
    p.add_argument("--time-col", action="append", default=[], metavar="[FILE=]C",
                   help="time column (name or 0-based index)" + each)
    p.add_argument("--force-col", action="append", default=[], metavar="[FILE=]C",
                   help="vertical force column of the prosthetic side" + each)
    p.add_argument("--contra-col", action="append", default=[], metavar="[FILE=]C",
                   help="vertical force column of the other side" + each)
    p.add_argument("--params", help="preset TOML (default: the paper's)")
    p.add_argument("--fit", default="E,K_T,K_theta,zeta", help="comma-separated parameters to fit")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="search range of a fitted parameter, SI units (repeatable; defaults in "
                        "footsim/coordinates.py)")
    p.add_argument("--end-fraction", type=float, default=None,
                   help="fit the stance up to this fraction (default 0.9: the toe roll-off, where even the "
                        "smoothed contact differs from the paper's by up to 9 %% of the peak, is left out)")
    p.add_argument("--intervals", choices=("auto", "profile", "wald"), default="auto",
                   help="95 %% intervals: Wald where the chi-square is quadratic enough, else profile "
                        "likelihood (auto, default), always profile, or always Wald")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    return p


def _out_dir(argv: list[str]) -> Path:
    """The output folder named on the command line (before full parsing, for the cleanup)."""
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
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--mass {text!r}: not a number (kilograms)") from None
    if not math.isfinite(value):
        raise InputError(f"--mass {text}: not a finite number")
    return value


def _options(args: argparse.Namespace) -> dict[str, dict[str, str | None]]:
    """Per-file options checked before any file is read."""
    files = list(args.data)
    if len(set(files)) != len(files):
        raise InputError(f"{', '.join(files)}: a recording is given twice")
    opts = {f: {} for f in files}
    for name in PER_FILE:
        values = per_file("--" + name.replace("_", "-"), getattr(args, name), files)
        for f, value in values.items():
            opts[f][name] = value
    for f, o in opts.items():
        o["mass"] = _mass(o["mass"])
        if o["side"] is not None and o["side"] not in ("left", "right"):
            raise InputError(f"--side {o['side']!r}: invalid choice: {o['side']!r} (left or right)")
        stance = o["stance"] or "all"
        if stance != "all" and not (stance.isdigit() and int(stance) >= 1):
            raise InputError(f"--stance {stance!r}: give a stance number (1, 2, ...) or 'all'")
        o["stance"] = stance
    return opts


def run(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    opts = _options(args)
    from footsim import coordinates, readers   # the files first: a bad one is refused before the heavy imports
    bounds = coordinates.with_overrides(coordinates.parse_bounds(args.bounds))
    recs = {f: readers.read_recording(f, o["time_col"], o["force_col"], o["contra_col"], o["side"])
            for f, o in opts.items()}
    from footsim import fit_inputs, identification, params
    values = params.load(Path(args.params) if args.params else None)
    names = [n.strip() for n in args.fit.split(",") if n.strip()]
    identification.coordinates(names, dict(values, v_impact=values.get("v_impact", values["v0"])), bounds)
    end = fit_inputs.END_FRACTION if args.end_fraction is None else args.end_fraction
    files, stances = [], []
    for f, rec in recs.items():
        mass, mass_source = fit_inputs.body_mass(rec, opts[f]["mass"], values["g"])
        fit_inputs.effective_mass_max(mass, values, f)
        found, skipped = fit_inputs.build(rec, values, mass, opts[f]["stance"], len(names), end)
        stances += found
        files.append(_file_report(rec, opts[f], mass, mass_source, found, skipped))
    values["M_max"] = files[0]["body_mass_kg"] - values["m_p"]

    from footsim.library import load
    lib = load()
    for f in files:
        print(f"{f['recording']}: force {f['force_column']!r}"
              + (f", contralateral {f['contra_column']!r}" if f["contra_column"] else ", no contralateral force")
              + f"; body mass {f['body_mass_kg']:.1f} kg ({f['body_mass_source']})")
        print(f"  stance{'s' * (len(f['stances']) != 1)} {', '.join(map(str, f['stances']))}; effective mass "
              f"from the {f['effective_mass_from']}"
              + (f"; skipped {', '.join(_skip(s) for s in f['skipped_stances'])}" if f["skipped_stances"] else ""))
    result = identification.identify(stances, values, names, lib, bounds=bounds, intervals=args.intervals)
    print(result.table())
    sm = result.smoothing
    if sm.get("smoothed"):
        print(f"contact law smoothed (smooth maxima): force within "
              f"{sm['max_abs_difference_N']:.3g} N ({sm['max_difference_pct_of_peak']:.2g} % of peak) of the sharp model")
    for warning in result.warnings:
        print(f"warning: {warning}")
    report = _report(args, files, result, values, names, end, bounds)
    from footsim.output import staged
    from footsim.results import json_safe
    with staged(out) as tmp:
        (tmp / "identified.json").write_text(json.dumps(json_safe(report), indent=2, allow_nan=False) + "\n")
        _write_csv(tmp / "fit.csv", result)
        _plot(tmp / "fit.png", result)
    print(f"wrote {out / 'identified.json'}, {out / 'fit.csv'}, {out / 'fit.png'}")
    return 0


def _skip(s: dict) -> str:
    return f"{s['stance']} ({s['reason']})" if s["stance"] else f"a fragment ({s['reason']})"


def _file_report(rec, o: dict, mass: float, mass_source: str, stances, skipped) -> dict:
    """What identified.json says about one recording before the fit."""
    contra = rec.contra is not None
    return {
        "recording": rec.path, "force_column": rec.force_label, "contra_column": rec.contra_label,
        "side": o["side"] or "right (default)", "body_mass_kg": mass, "body_mass_source": mass_source,
        "stances": [s.number for s in stances], "skipped_stances": skipped,
        "effective_mass_from": ("contralateral force" if contra else "walking template")
        + (" (completed from the walking template where the other plate missed the foot)"
           if any(s.completion for s in stances) else ""),
        "effective_mass": ("M(t) = max(M_max w(t), M_min), M_max = body mass - m_p; w = clip(1 - contra / "
                           "(body mass g), 0, 1), completed from the walking template where the other plate reads "
                           "nothing although walking puts the other foot on the ground" if contra else
                           "M(t) = max(M_max w(t), M_min), M_max = body mass - m_p; w: walking template "
                           "scaled to the stance"),
    }


def _report(args, files: list[dict], result, values: dict, names: list[str], end: float, bounds) -> dict:
    """identified.json."""
    fits = {f["recording"]: f for f in result.per_file()}
    recordings = [dict(f, r_squared=fits[f["recording"]]["r_squared"], rmse_N=fits[f["recording"]]["rmse_N"],
                       samples=fits[f["recording"]]["samples"]) for f in files]
    single = {k: files[0][k] for k in ("recording", "force_column", "contra_column", "side", "body_mass_kg",
                                       "body_mass_source", "effective_mass")} if len(files) == 1 else {}
    ident = result.to_json()
    ident.pop("recordings", None)
    return {
        **single,
        "recordings": recordings,
        "preset": args.params or "paper (embedded)",
        "search_ranges": {n: {"bounds": list(bounds[n][:2]), "space": "log" if bounds[n][2] else "linear",
                              "source": "--bounds" if any(b.startswith(n + "=") for b in args.bounds) else "default"}
                          for n in names},
        "leg_angle": "theta1 linear from theta1_start at heel strike to theta1_end at toe-off",
        "touchdown": ("each stance starts at its heel strike with foot and body at its own fitted touchdown "
                      "velocity v0 (touchdown_velocity_m_s)" if "v0" not in names else
                      "every stance starts with the fitted v0"),
        "sampling": "each sample is compared with the mean of the model force over the sample's interval "
                    "(the RK4 grid's piecewise-linear force integrated)",
        "fit_window": f"from the heel strike (less the shift bound) to {end:g} of the stance",
        **ident,
        "fixed_parameters": {k: v for k, v in values.items() if k not in names and math.isfinite(v)},
    }


def _write_csv(path: Path, result) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "measured_N", "simulated_N", "residual_N", "stance", "recording"])
        for s, sl in zip(result.stances, result.slices()):
            for k, (sim, meas) in enumerate(zip(result.simulated[sl], result.measured[sl])):
                w.writerow([f"{s.heel_strike_s + s.tau[k]:.6f}", f"{meas:.4f}", f"{sim:.4f}",
                            f"{sim - meas:.4f}", s.number, s.source])


def _plot(path: Path, result) -> None:
    """One panel pair (force, residual) per recording, its stances overlaid."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = result.files()
    fig = plt.figure(figsize=(9, 5.2 * len(files) + 1.0))
    grid = fig.add_gridspec(3 * len(files) - 1, 1, height_ratios=([3, 1.3, 0.5] * len(files))[:-1], hspace=0.3)
    per = {f["recording"]: f for f in result.per_file()}
    for row, name in enumerate(files):
        top = fig.add_subplot(grid[3 * row])
        bottom = fig.add_subplot(grid[3 * row + 1], sharex=top)
        members = [k for k, s in enumerate(result.stances) if s.source == name]
        for j, k in enumerate(members):
            s, sl = result.stances[k], result.slices()[k]
            color = f"C{j % 10}"
            t_dense, f_dense = result.dense[k]
            top.plot(s.tau, result.measured[sl], ".", ms=2.5, color="0.5", alpha=0.6)
            top.plot(t_dense - s.heel_strike_s, f_dense, "-", lw=1.0, color=color, label=f"stance {s.number}")
            bottom.plot(s.tau, result.simulated[sl] - result.measured[sl], ".", ms=2, color=color)
        top.plot([], [], ".", color="0.5", label="measured")
        q = per[name]
        top.set_title(f"{Path(name).name}: R$^2$ = {q['r_squared']:.3f}, RMSE = {q['rmse_N']:.1f} N, "
                      f"{len(members)} stance{'s' * (len(members) != 1)}", fontsize=10)
        top.set_ylabel("vertical GRF [N]")
        top.legend(loc="upper right", fontsize=8)
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_ylabel("residual [N]")
        bottom.set_xlabel("time after heel strike [s]")
    fig.suptitle(f"R$^2$ = {result.r_squared:.3f} over {len(files)} recording{'s' * (len(files) != 1)}",
                 fontsize=10)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    argv = sys.argv[1:]
    cli.run(lambda: run(argv), _out_dir(argv))


if __name__ == "__main__":
    main()
