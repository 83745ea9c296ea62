"""Build footsim.fmu: the model as an FMI 2.0 Co-Simulation FMU, with its linux64 binary and C sources.

    make fmu                                          # build/footsim.fmu
    footsim fmu [--params FILE] [--out PATH]          # the command line: footsim/cli/fmu.py

    from footsim.embed.fmu import build
    build(Path("footsim.fmu"))

The FMU holds modelDescription.xml (:mod:`footsim.embed.fmu_description`: the parameters of
generated/manifest.json with the preset's start values, the inputs w and theta1, the output
channels), binaries/linux64/footsim.so (gcc of generated/footsim_model.c and footsim/csrc/fmu.c)
and sources/ with the same C, for other platforms. The FMI 2.0 headers come from the installed
fmpy package. The compiled model is kept in the build folder under the hash of its C, so that a
rebuild compiles the wrapper alone. Imports neither SymPy, CasADi nor derive.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path

from footsim.embed import fmu_description
from footsim.errors import InputError
from footsim.model import artifacts, params

WRAPPER = artifacts.CSRC / "fmu.c"
NUMERICS = artifacts.CSRC / "numerics.h"
"""The sin and cos that the generated C calls."""
STEPPERS = artifacts.CSRC / "steppers.h"
"""The contact modes' step functions, shared with run.c."""
HEADER = "footsim_fmu.h"
SOURCES = ("fmu.c", f"{artifacts.C_NAME}.c")
"""The C files of sources/ that are compiled (the headers beside them are included)."""
CFLAGS = ("-O2", "-fPIC", "-std=c99", "-ffp-contract=off", "-fvisibility=hidden")
"""Only the fmi2 functions are exported (FMI2_Export)."""
DEFAULT_OUT = artifacts.BUILD_DIR / "footsim.fmu"


def fmi_headers() -> Path:
    """The folder of fmi2Functions.h in the installed fmpy (found without importing fmpy)."""
    spec = importlib.util.find_spec("fmpy")
    folder = Path(spec.origin).parent / "c-code" if spec and spec.origin else None
    if folder is None or not (folder / "fmi2Functions.h").exists():
        raise InputError("the FMI 2.0 headers (fmi2Functions.h) come with fmpy: pip install fmpy")
    return folder


def _gcc(args: list[str], source: Path) -> None:
    try:
        subprocess.run(["gcc", *args], check=True)
    except FileNotFoundError:
        raise InputError("gcc not found: the FMU's binary is compiled with gcc") from None
    except subprocess.CalledProcessError as exc:
        raise InputError(f"gcc failed (exit status {exc.returncode}) on {source}") from None


def model_object(generated: Path, build_dir: Path) -> Path:
    """generated/footsim_model.c compiled with :data:`CFLAGS`, once per version of the C."""
    h = hashlib.sha256(" ".join(CFLAGS).encode())
    for path in (generated / f"{artifacts.C_NAME}.c", generated / f"{artifacts.C_NAME}.h", NUMERICS):
        h.update(path.read_bytes())
    target = build_dir / f"fmu-{artifacts.C_NAME}-{h.hexdigest()[:16]}.o"
    if not target.exists():
        build_dir.mkdir(parents=True, exist_ok=True)
        print(f"fmu: compiling {target.name} (once, about 15 s)", file=sys.stderr)
        tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        try:
            source = generated / f"{artifacts.C_NAME}.c"
            _gcc([*CFLAGS, "-c", f"-I{generated}", f"-I{artifacts.CSRC}", "-o", str(tmp), str(source)], source)
            tmp.replace(target)
        finally:
            tmp.unlink(missing_ok=True)
    return target


def _guid(*parts: bytes) -> str:
    return "{" + str(uuid.UUID(hashlib.sha256(b"\0".join(parts)).hexdigest()[:32])) + "}"


def build(out: Path = DEFAULT_OUT, preset: Path | None = None, generated: Path = artifacts.GENERATED_DIR,
          build_dir: Path = artifacts.BUILD_DIR) -> Path:
    """Write the FMU to ``out``, start values from ``preset`` (default: the embedded one); its path."""
    reason = artifacts.stale_reason(generated)
    if reason:
        raise InputError(f"generated/ is stale ({reason}): run `make derive`")
    if sys.platform != "linux" or platform.machine() != "x86_64":
        raise InputError(f"the FMU's binary is built for linux64 (x86-64 Linux), not {sys.platform} {platform.machine()}")
    headers = fmi_headers()
    values = params.load(preset)
    variables = fmu_description.variables(values)

    def describe(guid: str) -> str:
        return fmu_description.model_description(variables, guid, values["T"], values["dt"], SOURCES)

    c_files = [generated / f"{artifacts.C_NAME}{s}" for s in (".c", ".h")] + [NUMERICS, STEPPERS, WRAPPER]
    guid = _guid(describe("").encode(), *(f.read_bytes() for f in c_files))
    obj = model_object(generated, build_dir)
    with tempfile.TemporaryDirectory(prefix="footsim-fmu-") as tmp:
        root = Path(tmp)
        sources, binary = root / "sources", root / "binaries" / "linux64" / "footsim.so"
        sources.mkdir()
        binary.parent.mkdir(parents=True)
        for f in c_files:
            shutil.copy(f, sources / f.name)
        (sources / HEADER).write_text(fmu_description.c_header(variables, guid))
        (root / "modelDescription.xml").write_text(describe(guid), encoding="utf-8")
        _gcc([*CFLAGS, "-shared", f"-I{sources}", f"-I{headers}", str(sources / "fmu.c"), str(obj),
              "-o", str(binary), "-lm"], sources / "fmu.c")
        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(f".{out.name}.{os.getpid()}.tmp")
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
                for path in sorted(root.rglob("*")):
                    if path.is_file():
                        zf.write(path, path.relative_to(root).as_posix())
            partial.replace(out)
        finally:
            partial.unlink(missing_ok=True)
    return out

