"""Simulate the stance phase of the paper's cases, or of any stance, with the compiled model.

    footsim simulate [--case walk|impact|run|all] [--params FILE] [--set NAME=VALUE ...] [--out DIR]
    footsim simulate --inputs FILE [--stance K] [--mass KG] [--side left|right]
                     [--time-col C] [--force-col C] [--contra-col C] [--no-zero] [--lowpass HZ]
                     [--contra-lowpass HZ] [--resample HZ] [--leg-angle-col C [--leg-angle-unit deg|rad]]
                     [--shank-markers KNEE,ANKLE] [--params FILE] [--set ...] [--out DIR]

A case prints the table of our numbers against the paper's; with --out it writes one CSV per case,
summary.json and the PNG figures of the paper (Figs. 3a, 3b, 4a, 4b, 5, 6).

--inputs FILE simulates one stance: an inputs table (CSV with time_s, weight_share or
effective_mass_kg, optionally theta1_deg) or a force-plate recording as footsim identify reads it
(CSV, OpenSim .mot/.sto, C3D; --stance K when it holds several stances), its leg angle theta1 from
--leg-angle-col or --shank-markers (default: the preset's, linear). It prints the stance's
summary and where its leg angle came from; with --out it writes NAME.csv, summary.json (its
"leg_angle" says where theta1 came from) and NAME_contact_force.png, NAME_theta2.png,
NAME_body_displacement.png, NAME_foot_displacement.png (NAME: the file's stem, and _stanceK for a
recording).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from footsim.cli.common import Parser, add_recording_options, flags, recording_options
from footsim.errors import InputError, with_flags
from footsim.model import output, params, simulation
from footsim.model.paper import PEAK_FORCES_N, TARGETS

def table(results: dict[str, simulation.Result], preset: str) -> str:
    """Ours against the paper's, for the cases that ran, and whether each is within its band."""
    summaries = {c: r.summary for c, r in results.items()}
    lines = [f"preset {preset}: the paper's numbers and ours",
             f"{'quantity':34s} {'paper':>9s} {'ours':>9s}  {'unit':7s} {'band':>7s}  within"]
    for case, peak in PEAK_FORCES_N.items():
        if case in summaries:
            lines.append(f"{case + ' peak contact force':34s} {peak:9.1f} {summaries[case]['peak_contact_force_N']:9.1f}  N")
    for t in TARGETS:
        try:
            ours = t.ours(summaries)
        except KeyError:
            continue
        within = "yes" if abs(ours - t.paper) <= t.tolerance else "NO"
        lines.append(f"{t.label:34s} {t.paper:9.2f} {ours:9.2f}  {t.unit:7s} {'+-' + format(t.tolerance, 'g'):>7s}  {within}")
    return "\n".join(lines)


def stance_table(r: simulation.Result) -> str:
    """The summary of one stance (there is no paper number to compare with)."""
    lines = [f"{'quantity':34s} {'value':>9s}  unit"]
    lines += [f"{label:34s} {r.summary[key]:9{fmt}}  {unit}" for key, label, unit, fmt in simulation.SUMMARY_ROWS]
    return "\n".join(lines)


def parser() -> argparse.ArgumentParser:
    ap = Parser(prog="footsim simulate", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", choices=[*simulation.CASES, "all"], help="the paper's case (default walk)")
    ap.add_argument("--inputs", type=Path, metavar="FILE",
                    help="simulate the stance of an inputs table (time [s], weight share [-] or effective mass "
                         "[kg], theta1 [deg]) or a recording (time [s], vertical force [N])")
    ap.add_argument("--params", type=Path, metavar="FILE",
                    help="preset file (TOML, SI units); default: the embedded paper.toml")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="override one parameter (SI units)")
    ap.add_argument("--out", type=Path, metavar="DIR",
                    help="folder for the CSV (SI units, the unit in each column's name), summary.json and figures")
    add_recording_options(ap, "footsim identify and footsim survey")
    return ap


def main(argv: list[str] | None = None) -> int:
    """``footsim simulate ARGV``: 0 when done; bad input raises InputError naming the flags."""
    with flags():
        return _main(parser().parse_args(argv))


def _main(args: argparse.Namespace) -> int:
    values = params.load(args.params, args.set)
    if args.inputs is not None:
        if args.case is not None:
            raise InputError("footsim simulate: give --case or --inputs, not both")
        return stance(args, values)
    recording_options(args).refuse_without_recording("footsim simulate (a case)")
    case = args.case or "walk"
    cases = simulation.CASES if case == "all" else (case,)
    results = {c: simulation.simulate(c, values) for c in cases}
    for c, r in results.items():
        for line in simulation.warnings(r):
            print(f"warning: case {c}: {with_flags(line)}", file=sys.stderr)
    if args.out:
        from footsim.model import figures  # matplotlib: only when figures are written
        with output.staged(args.out) as tmp:
            for c, r in results.items():
                output.write_csv(tmp / f"{c}.csv", r)
            output.write_summary(tmp / "summary.json", list(results.values()))
            figures.write_figures(tmp, results)
    print(table(results, args.params.name if args.params else "paper.toml"))
    if args.out:
        print(f"wrote {args.out}/: {', '.join(f'{c}.csv' for c in cases)}, summary.json, figures")
    return 0


def stance(args: argparse.Namespace, values: dict[str, float]) -> int:
    """--inputs FILE: one stance, its summary and outputs."""
    from footsim.recordings import stance_file
    options = recording_options(args)
    st = stance_file.load(args.inputs, values, options)
    r = simulation.simulate_stance(st.name, st.values, st.inputs)
    r.summary["leg_angle"] = st.leg_angle
    for line in (*st.notes, *simulation.warnings(r)):
        print(f"warning: {st.name}: {with_flags(line)}", file=sys.stderr)
    if args.out:
        from footsim.model import figures
        with output.staged(args.out) as tmp:
            output.write_csv(tmp / f"{st.name}.csv", r)
            output.write_summary(tmp / "summary.json", [r])
            figures.write_stance_figures(tmp, r, st.label)
    print(st.description)
    print(stance_table(r))
    if args.out:
        print(f"wrote {args.out}/: {st.name}.csv, summary.json, {st.name}_*.png")
    return 0

