"""Parameter surveys: many stances of one case (or inputs file) over ranges of parameters.

    python runners/survey.py --case walk --vary E=1e6:1e7:log --vary K_T=1e5:5e5 --samples 1024 --out out/survey

sampling (the varied parameters and their points), stance (the case or inputs file), chunks (the
unit of work: one footsim.model.batch.summaries call), cluster (this process or Dask), store (the folder:
chunks written atomically, --resume, samples.csv), report (table, figures, Sobol' indices), runner
(the command line).
"""
