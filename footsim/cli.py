"""What every command-line runner shares: bad input is one line on stderr and exit status 2."""
from __future__ import annotations

import shutil
import sys
from pathlib import Path
from typing import Callable

from footsim.errors import DivergenceError, InputError


def _expected(exc: BaseException) -> bool:
    """Bad input, a diverged run, or a stale build (whose class is looked up only if the library
    was loaded: importing it pulls in SymPy, too slow for a runner that refuses a file first)."""
    if isinstance(exc, (InputError, DivergenceError)):
        return True
    library = sys.modules.get("footsim.library")
    return library is not None and isinstance(exc, library.StaleBuildError)


def run(main: Callable[[], int], out_dir: Path | None = None) -> None:
    """Call ``main``; turn the expected failures into one line and exit 2, removing ``out_dir``
    if ``main`` created it and failed (no partial output is left behind)."""
    existed = out_dir is not None and out_dir.exists()
    try:
        code = main()
    except Exception as exc:
        if not _expected(exc):
            raise
        if out_dir is not None and not existed and out_dir.exists():
            shutil.rmtree(out_dir)
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    sys.exit(code)
