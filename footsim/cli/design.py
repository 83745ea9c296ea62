"""Optimise a foot: the sole's arcs and the stiffnesses that minimise the peak contact force.

    footsim design [--params FILE] [--set NAME=VALUE ...] [--vary NAME[=LO:HI] ...]
                   [--objective walk|run|"walk=0.5,run=0.5"] [--constraint [CASE.]NAME=LO:HI|off ...]
                   [--maxiter N] [--popsize N] [--seed S] [--out DIR]

Default: vary arc1_R, arc2_R, arc3_R (the radii), arc2_cx (the mid-foot arc's offset) and E, K_T,
K_theta; minimise the walk's peak contact force; constraints theta2=-7:10 [deg], body=:10 and
foot=:5 [mm] on the walk (and the objective's cases), on_sole and eq6=:1e-6 [N m] on every case,
peak=:0 [N] (the peak contact force at or below the preset's) on the cases the objective does not
weigh (impact and run), sole_length=-10:10 [mm]. Writes DIR/design.toml (a preset for footsim simulate --params), design.json (before and after),
design_sole.png and design_force.png. Exit status 1 if no design met the constraints.
"""
from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

from footsim.cli.common import Parser, flags
from footsim.errors import InputError
from footsim.model import output, params, preset_file
from footsim.studies import design_goals, design_space

PROG = "footsim design"


def arguments(argv: list[str] | None) -> argparse.Namespace:
    ap = Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, metavar="FILE",
                    help="preset to start from (TOML, SI units; default: the embedded paper.toml)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="override one parameter (SI)")
    ap.add_argument("--vary", action="append", default=[], metavar="NAME[=LO:HI]",
                    help=f"a design variable (repeatable; replaces the default {','.join(design_space.DEFAULT)}); "
                         f"LO:HI replaces its bounds (SI units)")
    ap.add_argument("--objective", default="walk", help='walk, run, impact or weights, e.g. "walk=0.5,run=0.5"')
    ap.add_argument("--constraint", action="append", default=[], metavar="[CASE.]NAME=LO:HI",
                    help=f"replace or drop (=off) a constraint: {', '.join(design_goals.KINDS)}")
    ap.add_argument("--maxiter", type=int, default=300, help="generations of differential evolution at most")
    ap.add_argument("--popsize", type=int, default=15, help="population per design variable")
    ap.add_argument("--seed", type=int, default=1, help="seed of the differential evolution (default 1)")
    ap.add_argument("--out", type=Path, default=Path("out/design"), metavar="DIR",
                    help="folder for the results (default out/design)")
    args = ap.parse_args(argv)
    for name in ("maxiter", "popsize"):
        if getattr(args, name) < 1:
            raise InputError(f"--{name} {getattr(args, name)}: must be at least 1")
    return args


def main(argv: list[str] | None = None) -> int:
    """``footsim design ARGV``: 0 when a design met every constraint, 1 if none did; bad input raises
    InputError naming the flags."""
    argv = sys.argv[1:] if argv is None else list(argv)
    with flags():
        return _main(argv)


def _main(argv: list[str]) -> int:
    start = time.perf_counter()
    args = arguments(argv)
    base = params.load(args.params, args.set)
    objective = design_goals.parse_objective(args.objective)
    space = design_space.parse_vary(args.vary, base)
    constraints = design_goals.parse_constraints(args.constraint, objective, design_space.sole_length(base))
    from footsim.studies import (  # (the compiled model: after the input is checked)
        design,
        design_figures,
    )
    before = design.simulate_all(base)
    problem = design.DesignProblem(space, objective, constraints)
    outcome = design.optimise(problem, args.maxiter, args.popsize, args.seed)
    command = shlex.join([*PROG.split(), *argv])
    with output.staged(args.out) as tmp:
        (tmp / "design.toml").write_text(preset_file.dumps(outcome.values, [
            f"footsim preset designed by {command}",
            f"from {args.params or 'the embedded preset (paper.toml)'}; design variables {', '.join(space.names)}; "
            f"objective {args.objective}; constraints met: {'yes' if outcome.feasible else 'NO'}",
            f"re-simulate: footsim simulate --case all --params {args.out / 'design.toml'}"]))
        after_values = params.load(tmp / "design.toml")   # what footsim simulate --params reads
        after = design.simulate_all(after_values)
        settings = {"maxiter": args.maxiter, "popsize": args.popsize, "seed": args.seed, "tol": design.TOL}
        report = design.report(problem, outcome, {"before": base, "after": after_values},
                               {"before": before, "after": after}, settings)
        design_figures.write_sole(tmp / "design_sole.png", {"before": base, "after": after_values})
        design_figures.write_force(tmp / "design_force.png", {"before": before["walk"], "after": after["walk"]})
        report["command"] = command
        report["wall_time_s"] = time.perf_counter() - start
        (tmp / "design.json").write_text(json.dumps(report, indent=2) + "\n")
    print(summary(report))
    print(f"wrote {args.out}/: design.toml, design.json, design_sole.png, design_force.png")
    for line in unwatched(report, constraints):
        print(f"warning: {line}", file=sys.stderr)
    if not outcome.feasible:
        print("warning: no design met every constraint; design.toml is the least violating one", file=sys.stderr)
        return 1
    return 0


def unwatched(report: dict, constraints: list[design_goals.Constraint]) -> list[str]:
    """The design's numerical problems (as footsim simulate warns of them) in cases no constraint watches."""
    from footsim.model.simulation import RESIDUAL_WARN
    watched = {(c.case, c.name) for c in constraints}
    out = []
    for case, s in report["after"].items():
        if s["eq6_residual_max_Nm"] > RESIDUAL_WARN and (case, "eq6") not in watched:
            out.append(f"case {case}: Eq. 6 left a residual of {s['eq6_residual_max_Nm']:.3g} N m, not constrained "
                       f"(--constraint {case}.eq6=:{RESIDUAL_WARN:g} would)")
        if s["contact_left_sole"] and (case, "on_sole") not in watched:
            out.append(f"case {case}: the contact left the sole, not constrained (--constraint {case}.on_sole=on would)")
    return out


def summary(report: dict) -> str:
    """The objective, the variables and the constraints, before and after; what the search cost."""
    o = report["objective"]
    lines = [f"objective {'+'.join(f'{w:g} x {c}' for c, w in o['cases'].items())} peak contact force: "
             f"{o['before']:.1f} N -> {o['after']:.1f} N ({100 * (o['after'] / o['before'] - 1):+.1f} %)"]
    for name, v in report["variables"].items():
        flag = "  (at a bound)" if v["at_bound"] else ""
        lines.append(f"  {name:10s} {v['before']:12.5g} -> {v['after']:12.5g} {v['unit']:7s} "
                     f"[{v['lower']:g}, {v['upper']:g}]{flag}")
    for c in report["constraints"]:
        label = f"{c['case']}.{c['name']}" if c["case"] else c["name"]
        value = c["after"]["value"]
        shown = "" if isinstance(value, dict) else f" {json.dumps(value)}"
        state = ("ok" if c["after"]["satisfied"] else "VIOLATED") + (", active" if c["after"].get("active") else "")
        lines.append(f"  {label:18s} {state}{shown}")
    lines.append(f"active (binding) constraints: {', '.join(report['active_constraints']) or 'none'}")
    lines.append(f"{report['iterations']} generations, {report['evaluations']['stances']} stances in "
                 f"{report['evaluations']['batch_calls']} batch calls; search {report['search_wall_time_s']:.1f} s, "
                 f"all {report['wall_time_s']:.1f} s")
    return "\n".join(lines)

