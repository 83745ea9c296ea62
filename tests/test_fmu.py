"""footsim.embed.fmu: valid FMI 2.0, and the walk through fmpy equals footsim's walk."""
from __future__ import annotations

import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from footsim.embed import fmu
from footsim.errors import InputError
from footsim.model import params, simulation
from footsim.model.library import load

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    return fmu.build(tmp_path_factory.mktemp("fmu") / "footsim.fmu")


VARIANTS = {"preset": {}, "spheres": {"n_spheres": 16, "law": 1}, "incremental": {"rolling": 1, "law": 2}}
"""Parameter overrides (Integer and Enumeration): the preset; sphere mode with Hunt-Crossley; the
incremental rolling with Lankarani-Nikravesh."""


@cache
def walk(variant: str = "preset") -> dict:
    """The walk case with a variant's parameters, its inputs sampled on the RK4 grid, its result."""
    values = {**params.load(), **VARIANTS[variant]}
    v, inp = simulation.case_setup("walk", values)
    n, dt = simulation.steps(v), v["dt"]
    t = np.arange(n + 1) * dt
    w, theta1 = inp.at(t)
    return {"values": v, "overrides": VARIANTS[variant], "n": n, "dt": dt, "t": t,
            "u": np.stack([w, theta1], axis=1), "result": simulation.simulate("walk", values)}


def _footsim(case: dict, stages: np.ndarray) -> np.ndarray:
    """footsim's outputs (n, ny) for the walk with the given RK4 stage inputs."""
    lib, v = load(), case["values"]
    p = simulation.parameter_vector(v, float(stages[0, 1]), lib)
    _, Y, done = lib.run(simulation.initial_state(v["v0"]), p, stages, case["dt"], simulation.BOUND,
                         simulation.mode(v), lib.manifest.rolling[int(v["rolling"])])
    assert done == len(stages)
    return Y


def _master(path: Path, tmp: Path, case: dict, derivatives: bool) -> np.ndarray:
    """Drive the FMU as a co-simulation master does for direct feedthrough: at each communication
    point set the inputs (and their slopes), read the outputs, do one step of dt."""
    md = read_model_description(path)
    var = {v.name: v for v in md.modelVariables}
    inputs, outputs = [var["w"].valueReference, var["theta1"].valueReference], \
        [var[name].valueReference for name in load().manifest.outputs]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, tmp), modelIdentifier="footsim",
                      instanceName="walk")
    u, dt = case["u"], case["dt"]
    slope = np.diff(u, axis=0) / dt
    Y = np.zeros((case["n"], len(outputs)))
    slave.instantiate()
    for name, value in case["overrides"].items():
        slave.setInteger([var[name].valueReference], [value])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setReal(inputs, list(u[0]))
    slave.exitInitializationMode()
    for k in range(case["n"]):
        slave.setReal(inputs, list(u[k]))
        if derivatives:
            slave.setRealInputDerivatives(inputs, [1, 1], list(slope[k]))
        Y[k] = slave.getReal(outputs)
        slave.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
    slave.terminate()
    slave.freeInstance()
    return Y


def test_the_fmu_is_valid_fmi_2(built):
    assert validate_fmu(str(built)) == []
    md = read_model_description(built)
    names = {v.name: v for v in md.modelVariables}
    assert md.coSimulation.modelIdentifier == "footsim" and md.modelExchange is None
    for name in params.MODEL_PARAMETERS:
        if name["name"] != "H_ref":
            assert names[name["name"]].causality == "parameter"
    assert names["H_ref"].causality == "calculatedParameter"
    assert names["w"].causality == names["theta1"].causality == "input"
    assert names["theta2_rad"].unit == "rad" and names["contact_force_N"].unit == "N"
    assert names["law"].type == "Enumeration" and names["n_spheres"].type == "Integer"
    assert float(names["K_T"].start) == params.load()["K_T"]


def test_walk_through_simulate_fmu_matches_the_walk(built):
    """Inputs held over each step of dt (and fmpy reads the outputs before it sets the next inputs)."""
    case = walk()
    u = case["u"][:-1]
    signals = np.array(list(zip(case["t"][:-1], u[:, 0], u[:, 1])),
                       dtype=[("time", float), ("w", float), ("theta1", float)])
    res = simulate_fmu(built, input=signals, output=["contact_force_N"], output_interval=case["dt"],
                       stop_time=case["t"][-2])
    force = case["result"].channels["contact_force_N"]
    assert len(res) == len(force)
    assert np.max(np.abs(res["contact_force_N"] - force)) < 5e-3 * force.max()


@pytest.mark.parametrize("variant, derivatives", [("preset", False), ("preset", True), ("spheres", False),
                                                 ("incremental", True)],
                         ids=["held", "interpolated", "spheres-held", "incremental-interpolated"])
def test_fmu_equals_footsim_given_the_same_inputs(built, tmp_path, variant, derivatives):
    """Held: the half-step and end-of-step inputs are the step's; interpolated: linear between the
    communication points, as fmi2SetRealInputDerivatives tells the FMU."""
    case = walk(variant)
    u = case["u"]
    half, end = ((u[:-1] + u[1:]) / 2, u[1:]) if derivatives else (u[:-1], u[:-1])
    Y = _footsim(case, np.hstack([u[:-1], half, end]))
    Y_fmu = _master(built, tmp_path, case, derivatives)
    force = load().manifest.outputs.index("contact_force_N")
    peak = Y[:, force].max()
    assert np.max(np.abs(Y_fmu[:, force] - Y[:, force])) <= 1e-9 * peak
    assert np.allclose(Y_fmu, Y, rtol=0, atol=1e-12 * np.abs(Y).max())
    if derivatives:   # the walk's own stages interpolate the same table linearly
        assert np.max(np.abs(Y_fmu[:, force] - case["result"].channels["contact_force_N"])) <= 1e-9 * peak


def test_a_communication_step_of_ten_dt_is_ten_rk4_steps(built):
    """Inputs held over 10 dt; the states (outputs without feedthrough) equal footsim's."""
    case, every = walk(), 10
    u = case["u"][:-1:every]
    signals = np.array(list(zip(case["t"][:-1:every], u[:, 0], u[:, 1])),
                       dtype=[("time", float), ("w", float), ("theta1", float)])
    state = list(load().manifest.state)
    res = simulate_fmu(built, input=signals, output=state, output_interval=every * case["dt"],
                       stop_time=case["t"][-2])
    held = np.repeat(u, every, axis=0)[:case["n"]]
    Y = _footsim(case, np.hstack([held, held, held]))[::every]
    outputs = list(load().manifest.outputs)
    for name in state:
        assert np.max(np.abs(res[name] - Y[:, outputs.index(name)])) <= 1e-12 * np.abs(Y[:, outputs.index(name)]).max()


def test_a_step_that_is_not_a_multiple_of_dt_is_refused(built):
    messages = []
    with pytest.raises(FMICallException):
        simulate_fmu(built, output_interval=1.5 * walk()["dt"], stop_time=0.01,
                     logger=lambda env, name, status, category, message: messages.append(message.decode()))
    assert any("not a positive multiple of dt" in m for m in messages)


def test_bad_parameter_is_refused_at_initialization(built):
    messages = []
    with pytest.raises(FMICallException):
        simulate_fmu(built, start_values={"dt": -1e-4}, stop_time=0.01,
                     logger=lambda env, name, status, category, message: messages.append(message.decode()))
    assert any("dt = -0.0001 is out of its range" in m for m in messages)


def test_stale_generated_is_one_line(tmp_path):
    (tmp_path / "manifest.json").write_text("{}")
    with pytest.raises(InputError, match="make derive"):
        fmu.build(tmp_path / "footsim.fmu", generated=tmp_path)


def test_cli_bad_preset_is_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "footsim.cli", "fmu", "--params", str(tmp_path / "none.toml"),
                           "--out", str(tmp_path / "f.fmu")], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "no such parameter file" in proc.stderr


def test_the_sources_compile_on_their_own(built, tmp_path):
    """sources/ holds every C file and header but FMI's own (gcc checks them, without code generation)."""
    root = Path(extract(built, tmp_path))
    (config,) = read_model_description(built).buildConfigurations   # from CoSimulation/SourceFiles
    files = [str(root / "sources" / f) for f in config.sourceFileSets[0].sourceFiles]
    assert sorted(files) == sorted(map(str, (root / "sources").glob("*.c")))
    subprocess.run(["gcc", "-std=c99", "-fsyntax-only", f"-I{root / 'sources'}", f"-I{fmu.fmi_headers()}", *files],
                   check=True)
