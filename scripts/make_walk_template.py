"""Derive footsim/data/walk_template.csv from the treadmill recording footsim/data/treadmill_vertical_grf.csv.

Ensemble mean over all complete stances, on a stance-fraction base of 101 points, in body
weights: the vertical GRF of the recorded foot, the other foot's GRF over the same stance
(the same foot half a stride later and earlier, symmetric gait assumed) and the weight share
clip(1 - contra, 0, 1). Deterministic. Run from the repository root:

    python -m scripts.make_walk_template
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from footsim.recordings.readers import Recording, read_recording
from footsim.recordings.stances import (
    contact_threshold,
    detect_stances,
    estimate_body_mass,
    weight_share,
)

DATA = Path(__file__).resolve().parents[1] / "footsim" / "data"
SOURCE = DATA / "treadmill_vertical_grf.csv"
TARGET = DATA / "walk_template.csv"
G = 9.81
FRACTION = np.linspace(0.0, 1.0, 101)
HEADER = "stance_fraction,grf_bw,contra_grf_bw,weight_share"


def crossing_time(time: np.ndarray, force: np.ndarray, i: int, threshold: float) -> float:
    """Time [s] at which force crosses the threshold between samples i-1 and i (linear interpolation)."""
    f0, f1 = force[i - 1], force[i]
    return float(time[i - 1] + (threshold - f0) / (f1 - f0) * (time[i] - time[i - 1]))


def stance_times(rec: Recording, stances: list[tuple[int, int]], threshold: float) -> np.ndarray:
    """Heel-strike and toe-off times [s] of each stance, shape (n, 2)."""
    return np.array([[crossing_time(rec.time, rec.force, i, threshold) for i in stance] for stance in stances])


def curves(rec: Recording, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Own-foot GRF [N] per stance, and other-foot GRF [N] estimates (half a stride later/earlier)."""
    bases = times[:, :1] + FRACTION * (times[:, 1:] - times[:, :1])
    own = np.array([np.interp(base, rec.time, rec.force) for base in bases])
    contra = []
    for k, stride in enumerate(np.diff(times[:, 0])):
        contra.append(np.interp(bases[k] + stride / 2, rec.time, rec.force))
        contra.append(np.interp(bases[k + 1] - stride / 2, rec.time, rec.force))
    return own, np.array(contra)


@dataclass(frozen=True)
class Summary:
    """Numbers that show whether the template makes sense."""

    stances: int
    stance_s: float  # mean stance duration [s]
    stance_sd_s: float
    stride_s: float  # mean stride time [s]
    stride_sd_s: float
    mass_kg: float
    mass_method: str


def template(rec: Recording) -> tuple[np.ndarray, Summary]:
    """Template rows (stance_fraction, grf_bw, contra_grf_bw, weight_share) and summary numbers."""
    threshold = contact_threshold(rec.force)
    stances = detect_stances(rec.time, rec.force, threshold, source=rec.path)
    times = stance_times(rec, stances, threshold)
    strides = np.diff(times[:, 0])
    if np.ptp(strides) > 0.25 * np.median(strides):
        spread = f"{strides.min():.2f}-{strides.max():.2f} s"
        raise SystemExit(f"{rec.path}: stride times {spread}; a stance is missing or irregular")
    mass, method = estimate_body_mass(rec.time, rec.force, source=rec.path)
    own, contra = curves(rec, times)
    grf = own.mean(axis=0) / (mass * G)
    contra_grf = contra.mean(axis=0) / (mass * G)
    rows = np.column_stack([FRACTION, grf, contra_grf, weight_share(grf, contra_grf, 1.0)])
    durations = times[:, 1] - times[:, 0]
    summary = Summary(
        len(stances), durations.mean(), durations.std(), strides.mean(), strides.std(), mass, method
    )
    return rows, summary


def csv_text(rows: np.ndarray) -> str:
    """The template as CSV text with a header row and fixed decimals."""
    lines = [HEADER] + [f"{s:.2f},{grf:.4f},{contra:.4f},{share:.4f}" for s, grf, contra, share in rows]
    return "\n".join(lines) + "\n"


def main() -> None:
    """Write the template and print the numbers that show whether it makes sense."""
    rows, summary = template(read_recording(SOURCE))
    TARGET.write_text(csv_text(rows))
    s, grf, share = rows[:, 0], rows[:, 1], rows[:, 3]
    early, late, middle = s <= 0.5, s >= 0.5, (s > 0.3) & (s < 0.7)
    full = s[share >= 0.999]
    print(f"body mass {summary.mass_kg:.1f} kg: {summary.mass_method}")
    print(
        f"{summary.stances} stances of {summary.stance_s:.3f} +- {summary.stance_sd_s:.3f} s, "
        f"stride {summary.stride_s:.3f} +- {summary.stride_sd_s:.3f} s"
    )
    print(
        f"GRF peaks {grf[early].max():.3f} BW at s={s[early][grf[early].argmax()]:.2f} and "
        f"{grf[late].max():.3f} BW at s={s[late][grf[late].argmax()]:.2f}, valley {grf[middle].min():.3f} BW"
    )
    print(
        f"weight share {share[0]:.3f} at s=0, reaches 1 at s={full.min():.2f}, "
        f"leaves 1 after s={full.max():.2f}, {share[-1]:.3f} at s=1"
    )
    print(f"wrote {TARGET}")


if __name__ == "__main__":
    main()
