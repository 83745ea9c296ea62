"""``python -m derive``: write generated/ (C and manifest) and compile the shared library.

Skips what is up to date: the derivation hash in the manifest, then the library's file name.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from footsim.model import artifacts


def generate(out: Path) -> None:
    """Write ``footsim_model.c``, ``footsim_model.h`` and ``manifest.json`` into ``out``."""
    from derive import c_printer, codegen, contact, dynamics, parameters, sole

    functions, output_names = codegen.all_functions()
    printers = [c_printer.Printer(f, codegen.invariant_inputs(f)) for f in functions]
    source, header = c_printer.module(printers, artifacts.C_NAME)
    lanes = [p for f, p in zip(functions, printers) if f.name() in codegen.LANES_FUNCTIONS]
    lanes_source, lanes_header = c_printer.lanes_module(lanes, artifacts.LANES_NAME)
    out.mkdir(parents=True, exist_ok=True)
    for name, text in ((f"{artifacts.C_NAME}.c", source), (f"{artifacts.C_NAME}.h", header),
                       (f"{artifacts.LANES_NAME}.c", lanes_source), (f"{artifacts.LANES_NAME}.h", lanes_header)):
        (out / name).write_text(text)
    manifest = {
        "derive_sources_sha256": artifacts.sources_hash(),
        "versions": artifacts.tool_versions(),
        "newton_steps": codegen.NEWTON_STEPS,
        "state": ["q1_m", "q3_m", "u1_m_s", "u3_m_s"],
        "stages": ["w_t", "theta1_t_rad", "w_half", "theta1_half_rad", "w_next", "theta1_next_rad"],
        "outputs": output_names,
        "parameters": [{"name": q.name, "unit": q.unit, "description": q.description,
                        "differentiable": q.differentiable} for q in parameters.PARAMETERS],
        "sensitivity_parameters": [parameters.NAMES[i] for i in codegen.differentiable_indices()],
        "modes": list(sole.MODES),
        "rolling": list(dynamics.ROLLING),
        "sensitivity_modes": list(codegen.SENSITIVITY_MODES),
        "incremental_modes": list(codegen.INCREMENTAL_MODES),
        "choices": {"law": list(parameters.DAMPING_LAWS), "junction": list(parameters.JUNCTIONS),
                    "rolling": list(dynamics.ROLLING)},
        "n_arcs": parameters.N_ARCS,
        "lanes_functions": list(codegen.LANES_FUNCTIONS),
        "smooth_maxima": {"eps_penetration_m": float(contact.SMOOTH_DELTA), "eps_force_N": float(contact.SMOOTH_FORCE)},
        "functions": {f.name(): {"inputs": [[f.name_in(i), f.size1_in(i), f.size2_in(i)] for i in range(f.n_in())],
                                 "outputs": [[f.name_out(i), f.size1_out(i), f.size2_out(i)] for i in range(f.n_out())],
                                 "invariant": list(pr.invariant), "derived": len(pr.derived())}
                      for f, pr in zip(functions, printers)},
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")


def is_current(generated: Path) -> bool:
    return artifacts.stale_reason(generated) is None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    ap.add_argument("--out", type=Path, default=artifacts.GENERATED_DIR, help="folder for the generated C")
    ap.add_argument("--force", action="store_true", help="regenerate even when up to date")
    ap.add_argument("--no-compile", action="store_true", help="write the C only")
    args = ap.parse_args(argv)
    if args.force or not is_current(args.out):
        generate(args.out)
        print(f"derive: wrote {args.out}")
    else:
        print(f"derive: {args.out} is up to date")
    if not args.no_compile:
        build = artifacts.BUILD_DIR if args.out.resolve() == artifacts.GENERATED_DIR else args.out / "build"
        lib = artifacts.compile_library(args.out, build, quiet=True)
        for old in build.glob("libfootsim-*.so"):
            if old != lib:
                old.unlink()
        print(f"derive: library {lib.relative_to(artifacts.ROOT) if lib.is_relative_to(artifacts.ROOT) else lib}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
