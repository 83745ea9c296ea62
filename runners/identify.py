"""Identify the foot's stiffness and damping from a measured vertical ground reaction force.

    python runners/identify.py data.csv [--mass KG] [--params FILE] [--fit NAMES] [--stance K|all]
                               [--out DIR] [--time-col C] [--force-col C] [--contra-col C]
                               [--side left|right] [--end-fraction F]

Reads a CSV (with or without header), an OpenSim .mot/.sto ground-reaction file or a C3D file
(the vertical force of its force platforms, chosen by number: ``--force-col 1 --contra-col 2``,
the default), detects the stance phases of the prosthetic side, fits the simulated contact force
to the measured one with the exact Jacobian of the compiled model (footsim.identification),
prints a table and writes ``identified.json``, ``fit.csv`` and ``fit.png`` to ``--out`` (default
``out/identify``).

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


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one-line InputErrors (exit 2 through footsim.cli)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"identify.py: {message} (see --help)")


def parser() -> argparse.ArgumentParser:
    p = _Parser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("data", help="CSV or OpenSim .mot/.sto file with time [s] and vertical GRF [N], or a C3D "
                                "file with force platforms")
    p.add_argument("--mass", type=float, help="body mass [kg]; without it estimated from whole strides")
    p.add_argument("--params", help="preset TOML (default: the paper's)")
    p.add_argument("--fit", default="E,K_T,K_theta,zeta", help="comma-separated parameters to fit")
    p.add_argument("--stance", default="all", help="stance number (1-based) or 'all' (default)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--time-col", help="time column (name or 0-based index); C3D: none, the analog rate is the "
                                      "time base")
    p.add_argument("--force-col", help="vertical force column of the prosthetic side; C3D: force platform "
                                       "number (1-based, default 1)")
    p.add_argument("--contra-col", help="vertical force column of the other side; C3D: force platform number "
                                        "(default: the first other platform)")
    p.add_argument("--side", choices=("left", "right"),
                   help="prosthetic side (default: right / first plate); C3D platforms have no side: use --force-col")
    p.add_argument("--end-fraction", type=float, default=None,
                   help="fit the stance up to this fraction (default 0.9: the toe roll-off, where even the "
                        "smoothed contact differs from the paper's by up to 9 %% of the peak, is left out)")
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


def run(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    if args.mass is not None and not math.isfinite(args.mass):
        raise InputError(f"--mass {args.mass}: not a finite number")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")

    if args.stance != "all" and not (args.stance.isdigit() and int(args.stance) >= 1):
        raise InputError(f"--stance {args.stance!r}: give a stance number (1, 2, ...) or 'all'")
    from footsim import readers   # the file first: a bad one is refused before the heavy imports
    rec = readers.read_recording(args.data, args.time_col, args.force_col, args.contra_col, args.side)
    from footsim import fit_inputs, identification, params
    values = params.load(Path(args.params) if args.params else None)
    names = [n.strip() for n in args.fit.split(",") if n.strip()]
    identification.coordinates(names, dict(values, v_impact=values.get("v_impact", values["v0"])))
    mass, mass_source = fit_inputs.body_mass(rec, args.mass, values["g"])
    values["M_max"] = mass - values["m_p"]
    if not values["M_max"] > values["M_min"]:
        raise InputError(f"body mass {mass:g} kg leaves no effective mass above M_min with m_p = "
                         f"{values['m_p']:g} kg")
    end = fit_inputs.END_FRACTION if args.end_fraction is None else args.end_fraction
    stances, skipped = fit_inputs.build(rec, values, mass, args.stance, len(names), end)

    from footsim.library import load
    lib = load()
    print(f"{rec.path}: force {rec.force_label!r}"
          + (f", contralateral {rec.contra_label!r}" if rec.contra_label else ", no contralateral force"))
    print(f"body mass {mass:.1f} kg ({mass_source})")
    print(f"effective mass from the {stances[0].mass_source}; {len(stances)} stance"
          f"{'s' * (len(stances) != 1)} ({', '.join(str(s.number) for s in stances)})"
          + (f"; skipped {', '.join(map(str, skipped))} (not delimited by swing)" if skipped else ""))
    result = identification.identify(stances, values, names, lib)
    print(result.table())
    sm = result.smoothing
    if sm.get("smoothed"):
        print(f"contact law smoothed (smooth maxima): force within "
              f"{sm['max_abs_difference_N']:.3g} N ({sm['max_difference_pct_of_peak']:.2g} % of peak) of the sharp model")
    for warning in result.warnings:
        print(f"warning: {warning}")

    out.mkdir(parents=True, exist_ok=True)
    report = {
        "recording": rec.path, "force_column": rec.force_label, "contra_column": rec.contra_label,
        "side": args.side or "right (default)", "preset": args.params or "paper (embedded)",
        "body_mass_kg": mass, "body_mass_source": mass_source,
        "effective_mass": ("M(t) = max(M_max w(t), M_min), M_max = body mass - m_p; w = clip(1 - contra / "
                           "(body mass g), 0, 1)" if rec.contra is not None else
                           "M(t) = max(M_max w(t), M_min), M_max = body mass - m_p; w: walking template "
                           "scaled to the stance"),
        "leg_angle": "theta1 linear from theta1_start at heel strike to theta1_end at toe-off",
        "sampling": "the model output on its RK4 grid is interpolated linearly to the measured sample times",
        "fit_window": f"from the heel strike (less the shift bound) to {end:g} of the stance",
        "skipped_stances": skipped,
        **result.to_json(),
        "fixed_parameters": {k: v for k, v in values.items() if k not in names and math.isfinite(v)},
    }
    (out / "identified.json").write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
    _write_csv(out / "fit.csv", result)
    _plot(out / "fit.png", result, rec.path)
    print(f"wrote {out / 'identified.json'}, {out / 'fit.csv'}, {out / 'fit.png'}")
    return 0


def _write_csv(path: Path, result) -> None:
    offset = 0
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "measured_N", "simulated_N", "residual_N", "stance"])
        for s in result.stances:
            for k in range(s.tau.size):
                sim, meas = result.simulated[offset + k], result.measured[offset + k]
                w.writerow([f"{s.heel_strike_s + s.tau[k]:.6f}", f"{meas:.4f}", f"{sim:.4f}",
                            f"{sim - meas:.4f}", s.number])
            offset += s.tau.size


def _plot(path: Path, result, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, height_ratios=(3, 1.4))
    offset = 0
    many = len(result.stances) > 1
    for k, s in enumerate(result.stances):
        sl = slice(offset, offset + s.tau.size)
        offset += s.tau.size
        t_dense, f_dense = result.dense[k]
        top.plot(s.tau, result.measured[sl], ".", ms=2.5, color="0.45", alpha=0.5 if many else 1.0,
                 label="measured" if k == 0 else None)
        top.plot(t_dense - s.heel_strike_s, f_dense, "-", lw=1.0, color="C0", alpha=0.6 if many else 1.0,
                 label="simulated" if k == 0 else None)
        bottom.plot(s.tau, result.simulated[sl] - result.measured[sl], ".", ms=2, color="C3",
                    alpha=0.5 if many else 1.0)
    top.set_ylabel("vertical GRF [N]")
    top.set_title(f"{Path(title).name}: R$^2$ = {result.r_squared:.3f}, RMSE = {result.rmse_N:.1f} N, "
                  f"{len(result.stances)} stance{'s' * many}", fontsize=10)
    top.legend(loc="upper right")
    bottom.axhline(0.0, color="k", lw=0.6)
    bottom.set_ylabel("residual [N]")
    bottom.set_xlabel("time after heel strike [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    argv = sys.argv[1:]
    cli.run(lambda: run(argv), _out_dir(argv))


if __name__ == "__main__":
    main()
