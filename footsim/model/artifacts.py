"""Where the generated C, its manifest and the compiled library live, and whether they are current.

Shared by ``make derive`` (which writes generated/) and :mod:`footsim.model.library` (which compiles a
missing library with gcc and refuses a stale generated/). It reads files only: neither SymPy nor
CasADi is imported, so that the runtime stands on generated/ alone.
"""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent
ROOT = PACKAGE.parent
DERIVE_DIR = ROOT / "derive"
"""The derivation's sources; absent where only the runtime is installed."""
GENERATED_DIR = ROOT / "generated" if (ROOT / "generated").is_dir() else PACKAGE / "generated"
CSRC = PACKAGE / "csrc"
C_NAME = "footsim_model"
LANES_NAME = "footsim_lanes"
CFLAGS = ("-O2", "-fPIC", "-std=c99", "-ffp-contract=off")
"""The generated model and the stance driver: portable (-O2, no -march)."""
LANES_CFLAGS = ("-O3", "-march=native", "-fno-math-errno", "-fPIC", "-std=gnu11", "-pthread", "-ffp-contract=off")
"""The lanes and their drivers: the generated lanes source twice, 4 and 8 lanes; the batch driver
at the widest vectors of this machine (8 lanes with AVX-512, else 4), the directions of sens.c on
4 (measured faster there: the directional step keeps more values live). No contraction into fused
multiply-adds, anywhere: a lane computes exactly what the scalar step does."""
TOOLS = ("sympy", "casadi")


def _default_build_dir() -> Path:
    local = ROOT / "build"
    if os.access(ROOT, os.W_OK) and (ROOT / "pyproject.toml").exists():
        return local
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return cache / "footsim"


BUILD_DIR = _default_build_dir()


def sources_hash(derive_dir: Path = DERIVE_DIR) -> str:
    """SHA-256 over the derivation's sources, derive/*.py, by name."""
    h = hashlib.sha256()
    for path in sorted(derive_dir.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def tool_versions() -> dict[str, str | None]:
    """Installed versions of SymPy and CasADi (None where not installed), without importing them."""
    from importlib import metadata   # here: it imports email and socket, which no other start-up needs
    out: dict[str, str | None] = {}
    for name in TOOLS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def manifest(generated: Path = GENERATED_DIR) -> dict:
    """generated/manifest.json, read."""
    return json.loads((generated / "manifest.json").read_text())


def stale_reason(generated: Path = GENERATED_DIR, derive_dir: Path = DERIVE_DIR) -> str | None:
    """Why generated/ does not match the derivation (None: it does): derive/*.py changed, or an
    installed SymPy/CasADi differs from the versions that wrote it. Without derive/ (a runtime
    install) nothing can have changed."""
    path = generated / "manifest.json"
    if not path.exists():
        return f"{path} is missing"
    data = manifest(generated)
    if derive_dir.is_dir() and data.get("derive_sources_sha256") != sources_hash(derive_dir):
        return "derive/ changed since generated/ was written"
    for tool, version in tool_versions().items():
        if version is not None and data.get("versions", {}).get(tool) not in (version, None):
            return f"{tool} {version} is installed, generated/ was written with {data['versions'][tool]}"
    return None


def units(generated_dir: Path) -> list[tuple[Path, tuple[str, ...]]]:
    """The C sources of the library and the flags each is compiled with."""
    return [(generated_dir / f"{C_NAME}.c", CFLAGS), (CSRC / "run.c", CFLAGS),
            (generated_dir / f"{LANES_NAME}.c", (*LANES_CFLAGS, "-DFS_LANES=4")),
            (generated_dir / f"{LANES_NAME}.c", (*LANES_CFLAGS, "-DFS_LANES=8")),
            (CSRC / "batch.c", LANES_CFLAGS), (CSRC / "sens.c", (*LANES_CFLAGS, "-DFS_LANES=4"))]


def library_path(generated_dir: Path = GENERATED_DIR, build_dir: Path = BUILD_DIR) -> Path:
    """The shared library compiled from exactly these C sources and flags (its name holds their hash)."""
    h = hashlib.sha256()
    sources = [(s, f) for s, f in units(generated_dir)]
    headers = [generated_dir / f"{C_NAME}.h", generated_dir / f"{LANES_NAME}.h", *sorted(CSRC.glob("*.h"))]
    for path, flags in sources:
        h.update(path.read_bytes() if path.exists() else b"missing")
        h.update(" ".join(flags).encode())
    for path in headers:
        h.update(path.read_bytes() if path.exists() else b"missing")
    return build_dir / f"libfootsim-{h.hexdigest()[:16]}.so"


def compile_library(generated: Path = GENERATED_DIR, build: Path = BUILD_DIR, quiet: bool = False) -> Path:
    """Compile the generated C with the drivers (gcc, the translation units side by side), unless
    that library exists; its path."""
    target = library_path(generated, build)
    if target.exists():
        return target
    build.mkdir(parents=True, exist_ok=True)
    if not quiet:
        print(f"footsim: compiling {target.name} (once, about 20 s)", file=sys.stderr)
    stem = f".{target.stem}.{os.getpid()}"   # this process's own intermediate files
    objects = [target.with_name(f"{stem}.{k}.o") for k in range(len(units(generated)))]
    tmp = target.with_name(f"{stem}.so")
    try:
        procs = [subprocess.Popen(["gcc", *flags, "-c", f"-I{generated}", f"-I{CSRC}", str(src), "-o", str(obj)])
                 for (src, flags), obj in zip(units(generated), objects)]
        if any(p.wait() != 0 for p in procs):
            raise RuntimeError(f"footsim: gcc failed on the sources in {generated} and {CSRC}")
        subprocess.run(["gcc", "-shared", "-pthread", *map(str, objects), "-o", str(tmp), "-lm"], check=True)
        tmp.replace(target)
    finally:
        for path in [*objects, tmp]:
            path.unlink(missing_ok=True)
    return target
