"""docs/real_walk_fit.png: a real walk fitted by the paper's model and by the centre-of-mass
extension, and the paper's residual beside the body's inertial force m a(t) that the extension fits.

    python runners/identify.py WALK.mot --mass 72.5 ... --out out/walk
    python runners/identify.py WALK.mot --mass 72.5 ... --com 1 --out out/walk_com
    python scripts/real_walk_figure.py out/walk out/walk_com docs/real_walk_fit.png

Both folders hold one identify.py run (identified.json, fit.csv) of the same stance.
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

from footsim.fitting import com


def read_fit(folder: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """identified.json and the numeric columns of fit.csv of one identify.py run."""
    report = json.loads((folder / "identified.json").read_text())
    with open(folder / "fit.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {k: np.array([float(r[k]) for r in rows]) for k in ("time_s", "measured_N", "simulated_N", "residual_N")}
    return report, cols


def main(paper_dir: str, com_dir: str, out: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paper, a = read_fit(Path(paper_dir))
    extended, b = read_fit(Path(com_dir))
    stance = extended["stances_used"][0]
    c = stance["com_acceleration"]
    mass = extended["body_mass_kg"]
    t_model = b["time_s"] - stance["fitted_heel_strike_s"]
    inertial = np.where(t_model >= 0.0, mass * com.acceleration(t_model, c["T_s"], c["amplitudes_m_s2"]), np.nan)
    name = Path(extended["recording"]).name
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    top.plot(a["time_s"], a["measured_N"], color="0.3", lw=2.5, label="measured")
    top.plot(a["time_s"], a["simulated_N"], label=f"paper's model, R$^2$ {paper['r_squared']:.3f}")
    top.plot(b["time_s"], b["simulated_N"], label=f"with the CoM extension (--com 1), R$^2$ {extended['r_squared']:.3f}")
    top.set_ylabel("vertical force [N]")
    top.set_title(f"{name}, {mass:g} kg", fontsize=9)
    top.legend(fontsize=8)
    bottom.axhline(0.0, color="0.7", lw=0.8)
    miss = -a["residual_N"]   # fit.csv's residual is model - measured
    bottom.plot(a["time_s"], miss, label="what the paper's model misses (measured - model)")
    bottom.plot(b["time_s"], inertial, "--", label=f"m a(t), the fitted CoM acceleration x {mass:g} kg "
                f"({100 * c['excursion_peak_to_peak_m']:.1f} cm excursion)")
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("force [N]")
    bottom.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    both = np.isfinite(inertial) & (a["time_s"] == b["time_s"])
    r = np.corrcoef(miss[both], inertial[both])[0, 1]
    print(f"{name}: R^2 {paper['r_squared']:.4f} (paper's model) -> {extended['r_squared']:.4f} (--com 1); "
          f"correlation of the paper's miss with m a(t): {r:.3f}; CoM excursion "
          f"{100 * c['excursion_peak_to_peak_m']:.2f} cm, highest {c['highest_after_start_s']:.3f} s of "
          f"{c['T_s']:.3f} s; wrote {out}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
