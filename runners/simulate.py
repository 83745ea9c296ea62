"""Simulate the stance phase of the paper's cases with the compiled model.

    python runners/simulate.py [--case walk|impact|run|all] [--params FILE] [--set NAME=VALUE ...] [--out DIR]

Prints the table of our numbers against the paper's; with --out writes one CSV per case,
summary.json and the PNG figures of the paper (Figs. 3a, 3b, 4a, 4b, 5, 6).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim import cli, figures, output, params, simulation  # noqa: E402
from footsim.paper import PEAK_FORCES_N, TARGETS  # noqa: E402


def table(results: dict[str, simulation.Result]) -> str:
    """Ours against the paper's, for the cases that ran."""
    summaries = {c: r.summary for c, r in results.items()}
    lines = [f"{'quantity':34s} {'paper':>9s} {'ours':>9s}  unit"]
    for case, peak in PEAK_FORCES_N.items():
        if case in summaries:
            lines.append(f"{case + ' peak contact force':34s} {peak:9.1f} {summaries[case]['peak_contact_force_N']:9.1f}  N")
    for t in TARGETS:
        try:
            ours = t.ours(summaries)
        except KeyError:
            continue
        lines.append(f"{t.label:34s} {t.paper:9.2f} {ours:9.2f}  {t.unit} (tolerance {t.tolerance:g})")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default="walk", choices=[*simulation.CASES, "all"])
    ap.add_argument("--params", type=Path, help="preset file (TOML); default: the embedded paper.toml")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="override one parameter (SI units)")
    ap.add_argument("--out", type=Path, help="folder for CSV, summary.json and figures")
    args = ap.parse_args()
    values = params.load(args.params, args.set)
    cases = simulation.CASES if args.case == "all" else (args.case,)
    results = {c: simulation.simulate(c, values) for c in cases}
    for c, r in results.items():
        for line in simulation.implausible(r.summary):
            print(f"warning: case {c}: {line}", file=sys.stderr)
        if r.summary["contact_left_sole"]:
            print(f"warning: case {c}: the foot angle left the sole's range; the end arcs were extended",
                  file=sys.stderr)
        if r.summary["eq6_residual_max_Nm"] > simulation.RESIDUAL_WARN:
            print(f"warning: case {c}: Eq. 6 left a residual of {r.summary['eq6_residual_max_Nm']:.3g} N m "
                  "(it has no root where the contact stiffness or the lever arm jumps, between arcs or spheres; "
                  "the contact chatters there for a few steps)", file=sys.stderr)
    if args.out:
        with output.staged(args.out) as tmp:
            for c, r in results.items():
                output.write_csv(tmp / f"{c}.csv", r)
            output.write_summary(tmp / "summary.json", list(results.values()))
            figures.write_figures(tmp, results)
    print(table(results))
    if args.out:
        print(f"wrote {args.out}/: {', '.join(f'{c}.csv' for c in cases)}, summary.json, figures")
    return 0


if __name__ == "__main__":
    cli.run(main)
