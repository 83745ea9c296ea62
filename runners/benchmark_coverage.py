"""Coverage of the identification's 95 % intervals (issue 18, item 4), over noise draws of known feet.

    python runners/benchmark_coverage.py [--draws N] [--processes P] [--state TEXT] [--json FILE] [--page FILE]

Each draw is a synthetic two-plate recording (footsim.fitting.synthetic.two_plate_recording) of
the preset's foot, walking (one stance of 0.75 s, the leg angle 24 deg to -18 deg) or running (one
stance of 0.26 s, 8 deg to -22 deg; the preset's is 18.9 deg to -22.3 deg), at 500 Hz in even
draws and 1 kHz in odd ones, with 1.5 % white noise and a +4 N offset on the prosthesis plate and
1 % of body weight on the other plate; in every other walk (draws 2, 3, 6, 7, ...) the other foot
steps off its plate for the last 80 ms of the stance and the true weight share is the walking
template's stretched in time by a factor drawn from 1 +- 3 % (uniform), so that the share completed
from the template is not the truth's. The body mass and m_p of the truth are drawn from their
stated uncertainties (56 kg +- 1 %, 2.0 kg +- 0.2 kg, normal) and the fit is given the nominal
values with those standard uncertainties, as a user states them (``mass=(kg, sd)``,
``uncertain={"m_p": (kg, sd)}``: the body mass fitted with its prior, m_p refitted over its
uncertainty); the leg angle is fitted (the default). The fit is what a user
gets: footsim.identify of the recording written as a CSV, E, K_T, K_theta and zeta, the robust
start, automatic intervals. RK4 step 0.2 ms for truth and fit alike (the preset's is 0.1 ms): to
stay affordable, as tests/test_intervals.py.

A further case asks for a parameter the data cannot pin down: the sole's Poisson ratio nu beside
E (the contact sees only E / (1 - nu^2)) on the running stance at 500 Hz. It must come out not
determined (or an interval that holds the truth), never a tight interval in the wrong place.

Per gait and parameter: how often the interval held the truth; the widths against the spread of
the estimates, ``mean((z_hat - z_true)^2 / sd^2)`` with ``sd`` the standard deviation each
interval stands for on the truth's side of the estimate (that side's half-width / 1.96 in the
fitting coordinate, ln for positive parameters: the intervals are not symmetric), 1 when the
widths match the spread, above the chi-square band when they are too narrow, below it when too wide; and how many draws ended a nuisance (heel-strike shift, duration
change) at its bound. ``run() -> dict`` returns the numbers and writes the table into
docs/identification.md between its markers; ``table(dict) -> str`` prints them (runners/benchmark.py's
SECTIONS; ``make bench``). Draws run in ``--processes`` worker processes (default 2), with a
progress bar.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from scipy import stats

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

PAGE = ROOT / "docs" / "identification.md"
BEGIN = "<!-- coverage table: written by runners/benchmark_coverage.py -->"
END = "<!-- end of the coverage table -->"
FIT = ("E", "K_T", "K_theta", "zeta")
UNDETERMINED_FIT = ("E", "nu", "K_T", "zeta")
"""The case with a parameter the data cannot pin down: nu beside E."""
DRAWS = 20
"""Draws per gait (the rate alternates: 500 Hz, 1 kHz)."""
UNDETERMINED_DRAWS = 6
RATES_HZ = (500.0, 1000.0)
MASS_KG, MASS_SD_KG = 56.0, 0.56
M_P_KG, M_P_SD_KG = 2.0, 0.2
DT_S = 2e-4
GAITS = {"walk": {"T": 0.75, "theta1_start": math.radians(24.0), "theta1_end": math.radians(-18.0)},
         "run": {"T": 0.26, "theta1_start": math.radians(8.0), "theta1_end": math.radians(-22.0)}}
NOISE, CONTRA_NOISE, OFFSET_N = 0.015, 0.01, 4.0
CONTRA_OFF_S, SHARE_STRETCH = 0.08, 0.03
"""The lab walks (every other pair of walks): the other foot off its plate for the last 80 ms, the
true weight share the template's stretched by a factor in 1 +- 3 %."""
ALPHA = 0.01
"""The bands below hold by chance with probability 1 - ALPHA."""
Z95 = float(stats.norm.ppf(0.975))


def _preset() -> dict[str, float]:
    from footsim.model import params
    return dict(params.load(None), dt=DT_S)


def draw(gait: str, k: int, names: tuple[str, ...] = FIT, rate_hz: float | None = None) -> dict:
    """Draw ``k`` of ``gait``: the truth, the recording, the fit, and what it reported."""
    import footsim
    from footsim.fitting import synthetic
    seed = 1000 * (1 + list(GAITS).index(gait)) + k + (500 if names != FIT else 0)
    rng = np.random.default_rng(seed)
    mass, m_p = rng.normal(MASS_KG, MASS_SD_KG), rng.normal(M_P_KG, M_P_SD_KG)
    truth = dict(_preset(), **GAITS[gait], m_p=m_p, M_max=mass - m_p)
    rate = rate_hz or RATES_HZ[k % len(RATES_HZ)]
    lab = gait == "walk" and k % 4 >= 2
    stretch = float(rng.uniform(-SHARE_STRETCH, SHARE_STRETCH)) if lab else 0.0
    rec, _ = synthetic.two_plate_recording(truth, gait, rate, 1, NOISE, CONTRA_NOISE, OFFSET_N, seed,
                                           contra_off_s=CONTRA_OFF_S if lab else 0.0, share_stretch=stretch)
    t0 = time.perf_counter()
    head = {"gait": gait, "draw": k, "rate_hz": rate, "names": list(names), "truth": {n: float(truth[n]) for n in names},
            "body_mass_kg": float(mass), "m_p_kg": float(m_p), "other_foot_off": lab, "share_stretch": stretch}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            path = synthetic.write_csv(rec, Path(tmp) / f"{gait}_{k}.csv")
            ident = footsim.identify(path, _preset(), fit=list(names), mass=(MASS_KG, MASS_SD_KG),
                                     uncertain={"m_p": (M_P_KG, M_P_SD_KG)})
    except Exception as exc:   # a failed fit is a result of the check, not the end of it
        return dict(head, error=f"{type(exc).__name__}: {exc}", wall_s=time.perf_counter() - t0)
    res = ident.result
    return {**head, "wall_s": time.perf_counter() - t0,
            "values": ident.values, "intervals": ident.intervals, "log": dict(zip(res.names, map(bool, res.log))),
            "notes": {n: c.note for n, c in zip(res.names, res.ci)}, "r2": ident.r2,
            "nuisance_at_bound": [w for w in res.warnings if "ended at its bound" in w], "warnings": list(res.warnings),
            "shares": {n: {k2: v for k2, v in row.items() if k2.startswith("share_")}
                       for n, row in ident.to_dict()["fixed_inputs"]["by_parameter"].items()},
            "effects": {n: {k2.removeprefix("effect_per_sd_"): v for k2, v in row.items() if k2.startswith("effect_per_sd_")}
                        for n, row in ident.to_dict()["fixed_inputs"]["by_parameter"].items()}}


def _z(x: float, log: bool) -> float:
    return math.log(x) if log else x


def summarize(draws: list[dict], names: tuple[str, ...]) -> dict:
    """Per parameter over ``draws``: held (truth inside), not determined, the mean squared
    standardised error with its chi-square band, the spread of the estimates against the widths,
    and the largest miss in half-widths."""
    failed = [d for d in draws if "error" in d]
    draws = [d for d in draws if "error" not in d]
    out = {}
    for n in names:
        held = undetermined = 0
        e2, err, sd, miss = [], [], [], []
        for d in draws:
            ci, log, truth = d["intervals"][n], d["log"][n], d["truth"][n]
            if ci is None:
                undetermined += 1
                continue
            held += ci[0] <= truth <= ci[1]
            e = _z(d["values"][n], log) - _z(truth, log)
            s = (_z(d["values"][n], log) - _z(ci[0], log) if e > 0 else _z(ci[1], log) - _z(d["values"][n], log)) / Z95
            err.append(e)
            sd.append(s)
            e2.append((e / s) ** 2 if s > 0 else math.inf)
            if not ci[0] <= truth <= ci[1]:
                miss.append(abs(e) / (Z95 * s) if s > 0 else math.inf)
        m = len(e2)
        lo, hi = (stats.chi2.ppf(ALPHA / 2, m) / m, stats.chi2.ppf(1 - ALPHA / 2, m) / m) if m else (math.nan,) * 2
        out[n] = {**_mass_effects(draws, n), "draws": len(draws), "failed": len(failed), "determined": m, "held": int(held), "not_determined": undetermined,
                  "held_lowest": int(stats.binom.ppf(ALPHA, m, 0.95)) if m else 0,
                  "mean_e2": float(np.mean(e2)) if m else math.nan, "band": [float(lo), float(hi)],
                  "spread_over_width": float(np.sqrt(np.mean(np.square(err))) / np.sqrt(np.mean(np.square(sd))))
                  if m else math.nan,
                  "bias_over_spread": float(np.mean(err) / np.std(err)) if m > 1 and np.std(err) > 0 else math.nan,
                  "worst_miss_half_widths": float(max(miss)) if miss else 0.0}
    return out


def _mass_effects(draws: list[dict], n: str) -> dict:
    """The body mass's and m_p's effect on ``n`` per standard uncertainty, in its fitting
    coordinate: the estimate's shift when the value given to the fit lies one standard uncertainty
    above the truth, measured (minus the slope of the errors on the drawn truth over the draws, by
    least squares) and reported (the median of the fits' linearised effects)."""
    if len(draws) < 4 or not all("effects" in d for d in draws):
        return {}
    log = draws[0]["log"][n]
    err = [_z(d["values"][n], log) - _z(d["truth"][n], log) for d in draws]
    drawn = np.column_stack([[(d["body_mass_kg"] - MASS_KG) / MASS_SD_KG for d in draws],
                             [(d["m_p_kg"] - M_P_KG) / M_P_SD_KG for d in draws], np.ones(len(draws))])
    slope = np.linalg.lstsq(drawn, np.array(err), rcond=None)[0]
    rest = np.array(err) - drawn @ slope
    se = np.sqrt(np.diag(np.linalg.inv(drawn.T @ drawn)) * float(rest @ rest) / (len(draws) - 3))
    out = {}
    for j, name in enumerate(("body_mass", "m_p")):
        reported = [d["effects"][n].get(name, math.nan) / (d["values"][n] if log else 1.0) for d in draws]
        out[f"{name}_effect_measured"] = -float(slope[j])   # the truth above the given value: the given one below it
        out[f"{name}_effect_measured_se"] = float(se[j])
        out[f"{name}_effect_reported"] = float(np.nanmedian(reported))
    return out


def _pool_map(tasks: list[tuple], processes: int, progress: bool) -> list[dict]:
    from tqdm import tqdm
    results = []
    ctx = multiprocessing.get_context("fork")   # the workers inherit this module however it was loaded
    with ProcessPoolExecutor(max_workers=processes, mp_context=ctx) as pool:
        futures = [pool.submit(draw, *t) for t in tasks]
        for f in tqdm(as_completed(futures), total=len(futures), unit="fit", file=sys.stderr, disable=not progress,
                      dynamic_ncols=True):
            results.append(f.result())
    return sorted(results, key=lambda d: (d["gait"], d["names"] != list(FIT), d["draw"]))


def run(draws: int = DRAWS, processes: int = 2, state: str | None = None, page: Path | None = PAGE,
        progress: bool = True, keep_draws: bool = False) -> dict:
    """All draws, summarised; the table written into ``page`` (None: not written); ``keep_draws``:
    every draw's truth, estimates and intervals too (``coverage_draws``). See the module docstring."""
    t0 = time.perf_counter()
    undetermined = max(UNDETERMINED_DRAWS, draws // 3)
    tasks = [(g, k) for k in range(draws) for g in GAITS]
    tasks += [("run", k, UNDETERMINED_FIT, RATES_HZ[0]) for k in range(undetermined)]
    done = _pool_map(tasks, processes, progress)
    main = [d for d in done if d["names"] == list(FIT)]
    nd = [d for d in done if d["names"] != list(FIT)]
    cases = {g: summarize([d for d in main if d["gait"] == g], FIT) for g in GAITS}
    by_rate = {f"{g} {r:g} Hz": summarize([d for d in main if d["gait"] == g and d["rate_hz"] == r], FIT)
               for g in GAITS for r in RATES_HZ}
    by_rate["walk, other foot off its plate"] = summarize([d for d in main if d.get("other_foot_off")], FIT)
    out = {"coverage_draws_per_gait": draws, "coverage_fits": len(done), "coverage_wall_s": time.perf_counter() - t0,
           "coverage_cases": cases, "coverage_by_rate": by_rate,
           "coverage_undetermined": summarize(nd, UNDETERMINED_FIT),
           "coverage_nuisance_at_bound": {g: sum(1 for d in main if d["gait"] == g and d.get("nuisance_at_bound"))
                                          for g in GAITS},
           "coverage_fit_s": {g: float(np.median([d["wall_s"] for d in main if d["gait"] == g])) for g in GAITS},
           "coverage_failed": [f"{d['gait']} draw {d['draw']}: {d['error']}" for d in done if "error" in d],
           "coverage_state": state or "", **({"coverage_draws": done} if keep_draws else {})}
    if page is not None:
        write_page(page, out)
    return out


def _row(label: str, n: str, s: dict) -> str:
    lo, hi = s["band"]
    flag = "" if s["determined"] == 0 or lo <= s["mean_e2"] <= hi else (" (too narrow)" if s["mean_e2"] > hi
                                                                          else " (too wide)")
    held = f"{s['held']}/{s['determined']}" + ("" if s["held"] >= s["held_lowest"] else " **low**")
    if not s["determined"]:
        return f"| {label} | {n} | - | {s['not_determined']} | - | - | - | - | - |"
    return (f"| {label} | {n} | {held} | {s['not_determined']} | {s['mean_e2']:.2f}{flag} | {lo:.2f}-{hi:.2f} | "
            f"{s['spread_over_width']:.2f} | {_signed(s['bias_over_spread'])} | {s['worst_miss_half_widths']:.1f} |")


def _signed(x: float) -> str:
    return "-" if math.isnan(x) else f"{x:+.2f}"


HEADER = ("| case | parameter | held the truth | not determined | mean (error / sd)^2 | band (99 %) | "
          "spread / width | bias / spread | worst miss [half-widths] |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |")


def _effects_table(r: dict) -> str:
    """The fixed inputs' effects, measured against reported (empty when the draws lack them)."""
    rows = [f"| {g} | {n} | {s['body_mass_effect_measured']:+.3f} +- {s['body_mass_effect_measured_se']:.3f} | "
            f"{s['body_mass_effect_reported']:+.3f} | {s['m_p_effect_measured']:+.3f} +- "
            f"{s['m_p_effect_measured_se']:.3f} | {s['m_p_effect_reported']:+.3f} |"
            for g, case in r["coverage_cases"].items() for n, s in case.items() if "body_mass_effect_measured" in s]
    if not rows:
        return ""
    return ("\nThe fixed inputs' effects: the estimate's shift in its fitting coordinate (ln for these parameters) "
            "when the value given to the fit lies one standard uncertainty above the truth. Measured: minus the slope "
            "of the errors on the drawn body mass and m_p over the draws (least squares, both at once; +- its standard "
            "error); reported: the median of the fits' effects (identified.json's `effect_per_sd_*`, relative: for the "
            "body mass, fitted with its prior, the joint covariance's C[:, j] / s^2; for m_p the secant of refits at -1 "
            "and +1 standard uncertainty). Alike when the propagation is right.\n\n"
            "| gait | parameter | body mass: measured | reported | m_p: measured | reported |\n"
            "| --- | --- | --- | --- | --- | --- |\n" + "\n".join(rows) + "\n")


def markdown(r: dict) -> str:
    """The table of the docs: per gait (and per gait and rate), per parameter."""
    rows = [_row(f"{g}, both rates", n, s) for g, case in r["coverage_cases"].items() for n, s in case.items()]
    rows += [_row(label, n, s) for label, case in r["coverage_by_rate"].items() for n, s in case.items()]
    rows += [_row("run 500 Hz, nu beside E", n, s) for n, s in r["coverage_undetermined"].items()]
    bounds = ", ".join(f"{g} {c} of {r['coverage_draws_per_gait']}" for g, c in r["coverage_nuisance_at_bound"].items())
    fit_s = ", ".join(f"{g} {s:.0f} s" for g, s in r["coverage_fit_s"].items())
    lowest = r["coverage_cases"]["walk"]["E"]["held_lowest"]
    state = f" Measured on {r['coverage_state']}." if r["coverage_state"] else ""
    return (f"{r['coverage_draws_per_gait']} draws per gait ({r['coverage_fits']} fits, {r['coverage_wall_s'] / 60:.0f} "
            f"min; median fit {fit_s}).{state} \"held the truth\": of the determined intervals (fewer than {lowest} "
            f"of {r['coverage_draws_per_gait']} is **low**: below the binomial 1 % quantile of 95 % coverage); "
            "\"mean (error / sd)^2\" near 1 when the widths match the spread of the estimates (sd: the half-width on "
            "the truth's side / 1.96), above the band too narrow, below it too wide; \"spread / width\" the estimates' RMS error over the RMS of the sd the "
            "intervals stand for; a nuisance ended at its bound in "
            f"{bounds} draws.\n\n{HEADER}\n" + "\n".join(rows) + "\n" + _effects_table(r))


def write_page(page: Path, r: dict) -> None:
    """Replace the text between BEGIN and END of ``page`` with :func:`markdown`."""
    text = page.read_text()
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        raise SystemExit(f"{page}: needs one line {BEGIN!r} and one line {END!r} around the coverage table")
    head, rest = text.split(BEGIN)
    page.write_text(f"{head}{BEGIN}\n{markdown(r)}{END}{rest.split(END)[1]}")


def table(r: dict) -> str:
    """The numbers as text (``make bench``)."""
    lines = [f"coverage of the 95 % intervals: {r['coverage_draws_per_gait']} draws per gait, "
             f"{r['coverage_fits']} fits, {r['coverage_wall_s']:.0f} s",
             f"{'case':<26} {'name':<8} {'held':>7} {'n.d.':>5} {'(e/sd)^2':>9} {'band':>11} {'spread/w':>9}"]
    groups = [(f"{g}", c) for g, c in r["coverage_cases"].items()] + list(r["coverage_by_rate"].items())
    groups.append(("run 500 Hz, nu beside E", r["coverage_undetermined"]))
    for label, case in groups:
        for n, s in case.items():
            lines.append(f"{label:<26} {n:<8} {s['held']:>3}/{s['determined']:<3} {s['not_determined']:>5} "
                         f"{s['mean_e2']:>9.2f} {s['band'][0]:>5.2f}-{s['band'][1]:<5.2f} {s['spread_over_width']:>9.2f}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=DRAWS, help="noise draws per gait (default %(default)s)")
    ap.add_argument("--processes", type=int, default=2, help="worker processes (default %(default)s)")
    ap.add_argument("--state", help="the commit state measured, in words, for the docs' table")
    ap.add_argument("--json", type=Path, help="also write the numbers and every draw to this JSON file")
    ap.add_argument("--page", type=Path, default=PAGE, help="the page whose coverage table is rewritten "
                    "(default docs/identification.md)")
    ap.add_argument("--no-page", action="store_true", help="rewrite no page")
    args = ap.parse_args()
    r = run(args.draws, args.processes, args.state, None if args.no_page else args.page, keep_draws=bool(args.json))
    print(table(r))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(r, indent=2, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
