"""`python runners/survey.py ARGS` is `footsim survey ARGS` (footsim/cli/survey.py) with this checkout's
footsim first on sys.path."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim.cli import main  # noqa: E402

if __name__ == "__main__":
    main(["survey", *sys.argv[1:]])
