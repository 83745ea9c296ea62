"""Survey a stance over ranges of parameters, optionally on a Dask cluster, with Sobol' indices.

    python runners/survey.py --case walk --vary E=1e6:1e7:log --vary K_T=1e5:5e5 --samples 1024 --out out/survey
    python runners/survey.py --vary E=1e6:1e7:log --vary zeta=0.2:1 --samples 256 --sensitivity --out out/sobol
    python runners/survey.py ... --workers 4                      # a Dask LocalCluster of 4 processes
    python runners/survey.py ... --scheduler tcp://10.0.0.5:8786  # a running Dask cluster
    python runners/survey.py ... --resume                         # continue an interrupted survey

Writes DIR/samples.csv (one row per sample), survey_scatter.png and, with --sensitivity,
sensitivity.json and sensitivity.png; prints the summary table (footsim/studies/survey/, README).
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim import cli  # noqa: E402
from footsim.studies.survey import runner  # noqa: E402

if __name__ == "__main__":
    cli.run(lambda: runner.main(sys.argv[1:]))
