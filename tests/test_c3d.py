"""C3D files (footsim.recordings.c3d through footsim.recordings.readers.read_recording and footsim identify).

The files are written here with ezc3d: a marker at 100 Hz and force platforms sampled at 1000 Hz,
their vertical channels holding the force on the plate (negative while loaded).
"""
from __future__ import annotations

import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import ezc3d
import numpy as np
import pytest

from footsim.errors import InputError
from footsim.fitting.synthetic import synthetic_recording
from footsim.model import params
from footsim.model.library import load
from footsim.recordings.readers import read_recording
from footsim.recordings.recording import Recording

RATE = 1000.0  # analog rate [Hz]
POINT_RATE = 100.0  # marker rate [Hz]
AXES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


@cache
def synthetic() -> tuple[Recording, float]:
    """One stance and the other foot's force at 1000 Hz (T = 0.75 s, 750 samples), and the body mass."""
    v = params.load()
    truth = dict(v, K_T=v["K_T"] * 0.7, zeta=v["zeta"] * 0.6)
    rec, _ = synthetic_recording(truth, 750, 0.01, 5, 1, contra=True, lib=load())
    assert np.allclose(np.diff(rec.time), 1.0 / RATE)
    return rec, truth["M_max"] + truth["m_p"]


def write_c3d(path: Path, channels: dict[str, np.ndarray], platforms: list[tuple[int, list[int]]],
              units: str = "N", scale: float = 1.0, gen_scale: float = 1.0, group: bool = True,
              markers: dict[str, np.ndarray] | None = None, first_frame: int = 1) -> Path:
    """A C3D file with these analog channels (physical values, stored as value / (scale gen_scale))
    and force platforms given as (TYPE, 1-based channel numbers); without ``group`` no FORCE_PLATFORM
    parameters at all. ``markers``: label to (frames, 3) positions [mm] (default one marker HEEL at
    (1, 1, 1)); ``first_frame``: the header's first frame (1-based)."""
    c3d = ezc3d.c3d()
    p = c3d["parameters"]
    samples = len(next(iter(channels.values())))
    frames = samples // int(RATE / POINT_RATE)
    markers = markers or {"HEEL": np.ones((frames, 3))}
    p["POINT"]["RATE"]["value"] = np.array([POINT_RATE])
    p["POINT"]["LABELS"]["value"] = list(markers)
    p["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, len(markers), frames))
    points[:3] = np.stack([m.T for m in markers.values()], 1)
    c3d["data"]["points"] = points
    c3d["header"]["points"]["first_frame"] = first_frame - 1  # ezc3d counts from 0
    p["ANALOG"]["RATE"]["value"] = np.array([RATE])
    p["ANALOG"]["LABELS"]["value"] = list(channels)
    p["ANALOG"]["SCALE"]["value"] = np.full(len(channels), scale)
    p["ANALOG"]["GEN_SCALE"]["value"] = np.array([gen_scale])
    p["ANALOG"]["UNITS"]["value"] = [units if name.startswith("F") else f"{units}mm" for name in channels]
    c3d["data"]["analogs"] = np.array(list(channels.values()))[None]
    if not group:
        del p["FORCE_PLATFORM"]
    elif platforms:
        fp = p["FORCE_PLATFORM"]
        fp["USED"]["value"] = np.array([len(platforms)])
        fp["TYPE"]["value"] = np.array([kind for kind, _ in platforms])
        fp["CHANNEL"]["value"] = np.array([numbers for _, numbers in platforms]).T
        corners = np.array([[600.0, 400.0, 0.0], [0.0, 400.0, 0.0], [0.0, 0.0, 0.0], [600.0, 0.0, 0.0]]).T
        fp["CORNERS"]["value"] = np.stack([corners + [[0.0], [500.0 * k], [0.0]] for k in range(len(platforms))], 2)
        fp["ORIGIN"]["value"] = np.tile([[0.0], [0.0], [-40.0]], len(platforms))
    c3d.write(str(path))
    return path


def plate_channels(force: np.ndarray, plate: int, unit: float = 1.0) -> dict[str, np.ndarray]:
    """Type-2 channels of a platform under a vertical load ``force`` [N]: Fz is the force on the plate
    (negative), with some shear and moments; in units of ``unit`` N."""
    values = (0.08 * force, -0.03 * force, -force, 40.0 * force, -90.0 * force, 2.0 * force)
    return {f"{axis}{plate}": value / unit for axis, value in zip(AXES, values)}


def two_plates(path: Path, rec: Recording, unit_name: str = "N", unit: float = 1.0, **kw: float) -> Path:
    """The prosthetic side's force on platform 1 and the other foot's on platform 2, both type 2."""
    channels = plate_channels(rec.force, 1, unit) | plate_channels(rec.contra, 2, unit)
    return write_c3d(path, channels, [(2, [1, 2, 3, 4, 5, 6]), (2, [7, 8, 9, 10, 11, 12])], unit_name, **kw)


def write_mot(path: Path, rec: Recording) -> Path:
    """The same data as an OpenSim .mot (force on the body, positive), 6 decimals."""
    zero = np.zeros_like(rec.time)
    names = ["time", "ground_force_vx", "ground_force_vy", "ground_force_vz",
             "1_ground_force_vx", "1_ground_force_vy", "1_ground_force_vz"]
    columns = [rec.time, zero, rec.force, zero, zero, rec.contra, zero]
    head = ["walk_grf.mot", "version=1", f"nRows={len(rec.time)}", f"nColumns={len(names)}",
            "inDegrees=yes", "endheader", "\t".join(names)]
    rows = ["\t".join(f"{c[i]:.6f}" for c in columns) for i in range(len(rec.time))]
    path.write_text("\n".join(head + rows) + "\n")
    return path


def error(path: Path, **options: str) -> str:
    """The one-line InputError of read_recording; it names the file."""
    with pytest.raises(InputError) as info:
        read_recording(path, **options)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    return message


# --- reading -----------------------------------------------------------------------------------


def test_c3d_equals_mot(tmp_path: Path) -> None:
    rec, _ = synthetic()
    c3d = read_recording(two_plates(tmp_path / "walk.c3d", rec))
    mot = read_recording(write_mot(tmp_path / "walk.mot", rec))
    assert (c3d.force_label, c3d.contra_label) == ("-platform 1", "-platform 2")
    np.testing.assert_allclose(c3d.time, mot.time, rtol=0, atol=5e-7)  # .mot: 6 decimals
    for a, b in ((c3d.force, mot.force), (c3d.contra, mot.contra)):  # C3D: float32, 4e-5 N at 700 N
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-4)


def test_time_base_is_the_analog_rate(tmp_path: Path) -> None:
    rec, _ = synthetic()
    got = read_recording(two_plates(tmp_path / "walk.c3d", rec))
    assert got.time.size == rec.time.size == 1350
    assert got.time[0] == 0.0 and got.time[-1] == pytest.approx(1349 / RATE, abs=1e-12)


def test_platform_choice_by_number(tmp_path: Path) -> None:
    rec, _ = synthetic()
    path = two_plates(tmp_path / "walk.c3d", rec)
    swapped = read_recording(path, force_col="2")
    assert (swapped.force_label, swapped.contra_label) == ("-platform 2", "-platform 1")
    np.testing.assert_allclose(swapped.force, rec.contra, atol=1e-3)
    explicit = read_recording(path, force_col="2", contra_col="1")
    np.testing.assert_array_equal(explicit.contra, swapped.contra)


def test_force_on_the_body_is_kept(tmp_path: Path) -> None:
    """A platform already storing the force on the foot (positive) is not negated."""
    rec, _ = synthetic()
    channels = {k: -v for k, v in plate_channels(rec.force, 1).items()}
    got = read_recording(write_c3d(tmp_path / "up.c3d", channels, [(2, [1, 2, 3, 4, 5, 6])]))
    assert (got.force_label, got.contra) == ("platform 1", None)
    np.testing.assert_allclose(got.force, rec.force, atol=1e-3)


@pytest.mark.parametrize(("unit_name", "unit", "scale", "gen_scale"),
                         [("N", 1.0, 0.25, 2.0), ("kN", 1000.0, 1.0, 1.0), ("daN", 10.0, 1.0, 1.0),
                          ("lbf", 4.4482216152605, 1.0, 1.0)])
def test_scales_and_units(tmp_path: Path, unit_name: str, unit: float, scale: float, gen_scale: float) -> None:
    rec, _ = synthetic()
    path = two_plates(tmp_path / "walk.c3d", rec, unit_name, unit, scale=scale, gen_scale=gen_scale)
    got = read_recording(path)
    np.testing.assert_allclose(got.force, rec.force, rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(got.contra, rec.contra, rtol=1e-6, atol=1e-3)


def test_kistler_type_3_sums_the_four_vertical_channels(tmp_path: Path) -> None:
    rec, _ = synthetic()
    shares = (0.1, 0.2, 0.3, 0.4)
    channels = {"Fx12": 0.05 * rec.force, "Fx34": 0.03 * rec.force, "Fy14": -0.02 * rec.force,
                "Fy23": 0.01 * rec.force} | {f"Fz{k + 1}": -s * rec.force for k, s in enumerate(shares)}
    got = read_recording(write_c3d(tmp_path / "kistler.c3d", channels, [(3, list(range(1, 9)))]))
    np.testing.assert_allclose(got.force, rec.force, atol=1e-3)


# --- refused in the reader -----------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    assert "file not found" in error(tmp_path / "none.c3d")


@pytest.mark.parametrize("content", [b"", b"time,force\n0,700\n", bytes(range(256)) * 8])
def test_not_a_c3d_file(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "bad.c3d"
    path.write_bytes(content)
    assert "not a C3D file, or a damaged one" in error(path)


def test_no_force_platforms(tmp_path: Path) -> None:
    rec, _ = synthetic()
    for group in (True, False):  # without the group, ezc3d supplies USED = 0
        path = write_c3d(tmp_path / f"{group}.c3d", plate_channels(rec.force, 1), [], group=group)
        assert "no force platforms (FORCE_PLATFORM:USED is 0)" in error(path)


@pytest.mark.parametrize(("options", "message"), [
    ({"force_col": "3"}, "no force platform 3; the file has 2 platforms (1-2)"),
    ({"contra_col": "0"}, "no force platform 0; the file has 2 platforms (1-2)"),
    ({"force_col": "Fz1"}, "force platform 'Fz1': C3D platforms are chosen by number (1-2)"),
    ({"force_col": "1", "contra_col": "1"}, "platform 1 chosen as both force and contra"),
    ({"side": "left"}, "C3D force platforms have no side"),
    ({"time_col": "time"}, "time base is its analog rate"),
])
def test_bad_options(tmp_path: Path, options: dict[str, str], message: str) -> None:
    rec, _ = synthetic()
    assert message in error(two_plates(tmp_path / "walk.c3d", rec), **options)


def test_unknown_type_and_unit(tmp_path: Path) -> None:
    rec, _ = synthetic()
    six = [1, 2, 3, 4, 5, 6]
    path = write_c3d(tmp_path / "t4.c3d", plate_channels(rec.force, 1), [(4, six)])
    assert "force platform 1 is of TYPE 4; types 1, 2 and 3 are read" in error(path)
    path = write_c3d(tmp_path / "volt.c3d", plate_channels(rec.force, 1), [(2, six)], units="V")
    assert "platform 1: force in 'V' (ANALOG:UNITS); expected N, daN, kN or lbf" in error(path)


def test_force_not_finite(tmp_path: Path) -> None:
    rec, _ = synthetic()
    channels = plate_channels(rec.force, 1)
    channels["Fz1"] = channels["Fz1"].copy()
    channels["Fz1"][120] = np.nan
    path = write_c3d(tmp_path / "nan.c3d", channels, [(2, [1, 2, 3, 4, 5, 6])])
    assert "platform 1: not a finite force at 0.12 s" in error(path)


# --- footsim identify (in this process, as runners/identify.py runs it: conftest's command) -----------


def test_identify_c3d_equals_mot(tmp_path: Path, command) -> None:
    """The body mass known exactly (KG:0): not fitted, which is not the point here."""
    rec, mass = synthetic()
    reports = {}
    for path in (two_plates(tmp_path / "walk.c3d", rec), write_mot(tmp_path / "walk.mot", rec)):
        out = tmp_path / path.suffix[1:]
        run = command("identify", path, "--mass", f"{mass:.3f}:0", "--fit", "K_T,zeta", "--leg-angle", "preset",
                      "--out", out)
        assert run.returncode == 0, run.stderr
        reports[path.suffix] = json.loads((out / "identified.json").read_text())
    c3d, mot = reports[".c3d"], reports[".mot"]
    assert (c3d["force_column"], c3d["contra_column"]) == ("-platform 1", "-platform 2")
    assert c3d["converged"] and c3d["samples_used"] == mot["samples_used"]
    for name in ("K_T", "zeta"):
        assert c3d["parameters"][name]["value"] == pytest.approx(mot["parameters"][name]["value"], rel=1e-6)
    assert c3d["rmse_N"] == pytest.approx(mot["rmse_N"], rel=1e-6)


@pytest.mark.parametrize(("case", "message"), [
    ("no platforms", "no force platforms (FORCE_PLATFORM:USED is 0)"),
    ("platform 3", "no force platform 3; the file has 2 platforms (1-2)"),
    ("not c3d", "not a C3D file, or a damaged one (File must be a valid c3d file)"),
])
def test_identify_refuses_bad_c3d(tmp_path: Path, command, case: str, message: str) -> None:
    rec, _ = synthetic()
    path, extra = tmp_path / "bad.c3d", []
    if case == "no platforms":
        write_c3d(path, plate_channels(rec.force, 1), [])
    elif case == "platform 3":
        two_plates(path, rec)
        extra = ["--force-col", "3"]
    else:
        path.write_text("time,force\n" + "".join(f"{0.001 * i:.3f},700\n" for i in range(20)))
    out = tmp_path / "out"
    run = command("identify", path, "--mass", "70", "--out", out, *extra)
    assert run.returncode == 2, run.stdout + run.stderr
    assert "Traceback" not in run.stderr
    line = run.stderr.strip()
    assert "\n" not in line and line.startswith(f"error: {path}: ") and message in line
    assert not out.exists()


def test_reading_imports_no_symbolic_modules(tmp_path: Path) -> None:
    rec, _ = synthetic()
    path = two_plates(tmp_path / "walk.c3d", rec)
    code = ("import sys; from footsim.recordings.readers import read_recording; read_recording(sys.argv[1]); "
            "print(sorted(m for m in ('sympy', 'casadi', 'derive') if m in sys.modules))")
    run = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"


# --- files as labs record them: newtons as 'nt', a stored body mass, zero offsets, an untouched plate -------


def with_parameter(path: Path, group: str, name: str, value: float) -> Path:
    """``path`` rewritten with the parameter GROUP:NAME = value (e.g. SUBJECT:WEIGHT)."""
    c3d = ezc3d.c3d(str(path))
    c3d.add_parameter(group, name, [value])
    c3d.write(str(path))
    return path


@pytest.mark.parametrize("unit_name", ["nt", "NT", "Newton", "newtons", "n"])
def test_newtons_as_real_files_label_them(tmp_path: Path, unit_name: str) -> None:
    rec, _ = synthetic()
    read = read_recording(two_plates(tmp_path / "walk.c3d", rec, unit_name))
    np.testing.assert_allclose(read.force, rec.force, rtol=0, atol=1e-4)


@pytest.mark.parametrize(("group", "name"), [("SUBJECT", "WEIGHT"), ("PROCESSING", "Bodymass")])
def test_the_body_mass_the_file_stores(tmp_path: Path, group: str, name: str) -> None:
    from footsim.recordings.stances import body_mass
    rec, _ = synthetic()
    path = with_parameter(two_plates(tmp_path / "walk.c3d", rec, "nt"), group, name, 82.7)
    read = read_recording(path)
    assert read.stored_mass_kg == pytest.approx(82.7) and read.stored_mass_source == f"{group}:{name}"
    assert body_mass(read, None, 9.81) == (pytest.approx(82.7), f"read from the file ({group}:{name})")
    assert body_mass(read, 70.0, 9.81) == (70.0, "given ($mass)")
    assert read_recording(two_plates(tmp_path / "none.c3d", rec)).stored_mass_kg is None


def test_offsets_and_an_untouched_plate(tmp_path: Path) -> None:
    """Plate 1 reads 45 N with nobody on it, plate 2 (no foot on it) 25 N and noise: the issue's walk."""
    from footsim.fitting import from_files
    from footsim.recordings.options import RecordingOptions
    rec, mass = synthetic()
    noise = np.random.default_rng(2).normal(0.0, 1.0, rec.time.size)
    channels = plate_channels(rec.force + 45.0, 1) | plate_channels(25.0 + noise, 2)
    path = write_c3d(tmp_path / "walk.c3d", channels, [(2, [1, 2, 3, 4, 5, 6]), (2, [7, 8, 9, 10, 11, 12])], "nt")
    path = with_parameter(path, "SUBJECT", "WEIGHT", mass)
    job = from_files.prepare({str(path): RecordingOptions()}, fit=["zeta"])
    (f,) = job.files
    assert f["conditioning"]["offsets"]["force"]["value_N"] == pytest.approx(45.0, abs=1.0)
    assert f["conditioning"]["offsets"]["contra"]["untouched"]
    assert f["contra_column"] is None and f["effective_mass_from"] == "walking template"
    assert f["body_mass_source"] == "read from the file (SUBJECT:WEIGHT)"
    assert any("platform 2 carries no foot" in w for w in f["warnings"])
    assert f["stances"] == [1] and job.stances[0].duration_s == pytest.approx(0.75, abs=0.01)
    from footsim.recordings import conditioning
    raw = conditioning.read(str(path), RecordingOptions(zero=False))
    zeroed = conditioning.read(str(path), RecordingOptions())
    assert not raw.conditioning["offsets"]["force"]["subtracted"]
    np.testing.assert_allclose(raw.force - zeroed.force, f["conditioning"]["offsets"]["force"]["value_N"])


# --- the first frame (issue 17) ---------------------------------------------------------------------


def test_a_first_frame_other_than_1_starts_the_clock_there(tmp_path: Path) -> None:
    """Frame 101 at 100 Hz starts at 1.0 s (frame f at (f - 1) / rate): the times, the stances' edges
    and the markers' times all move by 1.0 s, the forces not at all."""
    from footsim.recordings.stances import numbered
    rec, _ = synthetic()
    first = read_recording(two_plates(tmp_path / "first.c3d", rec))
    late = read_recording(two_plates(tmp_path / "late.c3d", rec, first_frame=101))
    assert first.time[0] == 0.0 and late.time[0] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(late.time, first.time + 1.0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(late.force, first.force)
    edges = [[(s.heel_strike_s, s.toe_off_s) for s in numbered(r.time, r.force)[0]] for r in (first, late)]
    assert len(edges[1]) == len(edges[0]) >= 1
    np.testing.assert_allclose(np.array(edges[1]), np.array(edges[0]) + 1.0, rtol=0, atol=1e-9)
    from footsim.fitting import from_files
    from footsim.recordings.options import RecordingOptions
    jobs = [from_files.prepare({str(shank_file(tmp_path / f"shank{k}.c3d", rec, first_frame=k)): RecordingOptions(
        mass=82.0, shank_markers="KNEE,ANKLE")}, fit=["zeta"]) for k in (1, 101)]
    for a, b in zip(*(job.stances for job in jobs)):  # the markers on the force's clock
        assert b.heel_strike_s == pytest.approx(a.heel_strike_s + 1.0, abs=1e-9)
        np.testing.assert_allclose(b.leg_time, a.leg_time, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(b.leg_angle, a.leg_angle)


def test_a_first_frame_beyond_16_bits_from_trial_actual_start_field(tmp_path: Path) -> None:
    """The header holds 16 bits; TRIAL:ACTUAL_START_FIELD (low, high word) holds frame 70001: 700 s at 100 Hz."""
    rec, _ = synthetic()
    path = two_plates(tmp_path / "long.c3d", rec)
    c3d = ezc3d.c3d(str(path))
    c3d.add_parameter("TRIAL", "ACTUAL_START_FIELD", [70001 % 65536, 70001 // 65536])
    c3d.write(str(path))
    assert read_recording(path).time[0] == pytest.approx(700.0, abs=1e-9)


# --- the shank markers: the leg angle theta1 (issue 18) ---------------------------------------------

SHANK_MM = 420.0


def shank_theta(time: np.ndarray) -> np.ndarray:
    """The known leg angle [rad] at the times [s] from the first frame: +20 deg (the ankle ahead of the
    knee) falling by 33 deg/s, to -25 deg at the recording's end."""
    return np.radians(20.0 - 33.0 * time)


def shank_file(path: Path, rec: Recording, forward: tuple[float, float] = (1.0, 0.0), first_frame: int = 1,
               gap: slice | None = None, gap_value: float = np.nan) -> Path:
    """Two plates and markers KNEE, ANKLE at the point rate: the ankle 80 mm above the floor walking at
    1.2 m/s along ``forward`` (horizontal), the shank at :func:`shank_theta` to the vertical, some
    lateral lean; ``gap``: frames where the knee marker is ``gap_value`` (NaN or 0: missing)."""
    frames = rec.time.size // int(RATE / POINT_RATE)
    t = np.arange(frames) / POINT_RATE
    f = np.array([*forward, 0.0]) / np.hypot(*forward)
    side = np.cross([0.0, 0.0, 1.0], f)
    theta = shank_theta(t)
    ankle = np.array([300.0, 200.0, 80.0]) + np.outer(1200.0 * t, f)
    knee = ankle + SHANK_MM * (np.outer(-np.sin(theta), f) + np.outer(np.cos(theta), [0.0, 0.0, 1.0])) + 30 * side
    if gap is not None:
        knee[gap] = gap_value
    channels = plate_channels(rec.force, 1) | plate_channels(rec.contra, 2)
    return write_c3d(path, channels, [(2, [1, 2, 3, 4, 5, 6]), (2, [7, 8, 9, 10, 11, 12])],
                     markers={"HEEL": ankle - 50.0 * f, "KNEE": knee, "ANKLE": ankle}, first_frame=first_frame)


@pytest.mark.parametrize("forward", [(1.0, 0.0), (-1.0, 0.0), (0.0, -1.0)])
def test_the_shank_markers_give_the_known_angle_in_either_walking_direction(tmp_path: Path, forward) -> None:
    from footsim.recordings.c3d import read_shank
    rec, _ = synthetic()
    leg = read_shank(str(shank_file(tmp_path / "walk.c3d", rec, forward)), "knee,Ankle")
    assert leg.source == "markers KNEE, ANKLE" and leg.kind == "markers" and leg.gaps == () and leg.notes == ()
    assert leg.time.size == rec.time.size // 10
    np.testing.assert_allclose(leg.theta1, shank_theta(leg.time), rtol=0, atol=1e-5)  # float32 positions
    assert leg.theta1[0] > 0 > leg.theta1[-1]  # heel strike: the ankle ahead of the knee, as the preset's +18.9 deg


def test_marker_gaps_bridged_up_to_50_ms_and_longer_ones_refused_in_a_stance(tmp_path: Path) -> None:
    """30 ms of NaN (3 frames) and 40 ms of zeros are bridged (the angle is linear, so exactly); 150 ms
    of NaN in the stance is a gap: identify's stance across it is refused naming the argument."""
    from footsim.fitting import from_files
    from footsim.recordings.c3d import read_shank
    from footsim.recordings.options import RecordingOptions
    rec, mass = synthetic()
    short = shank_file(tmp_path / "short.c3d", rec, gap=slice(40, 43))
    zeros = shank_file(tmp_path / "zeros.c3d", rec, gap=slice(60, 64), gap_value=0.0)
    for path in (short, zeros):
        leg = read_shank(str(path), "KNEE,ANKLE")
        assert leg.gaps == () and leg.time.size == rec.time.size // 10 and len(leg.notes) == 1
        np.testing.assert_allclose(leg.theta1, shank_theta(leg.time), rtol=0, atol=1e-5)
    job = from_files.prepare({str(short): RecordingOptions(mass=mass, shank_markers="KNEE,ANKLE")}, fit=["zeta"])
    assert any("1 gap of at most 50 ms bridged" in w for w in job.files[0]["warnings"])
    long = shank_file(tmp_path / "long.c3d", rec, gap=slice(40, 55))
    leg = read_shank(str(long), "KNEE,ANKLE")
    assert leg.gaps == (pytest.approx((0.39, 0.55)),) and leg.time.size == rec.time.size // 10 - 15
    with pytest.raises(InputError) as info:
        from_files.prepare({str(long): RecordingOptions(mass=mass, shank_markers="KNEE,ANKLE")}, fit=["zeta"])
    assert "shank_markers" in str(info.value) and "missing from 0.390 to 0.550 s" in str(info.value)


def test_identify_takes_the_leg_angle_from_the_shank_markers(tmp_path: Path) -> None:
    from footsim.fitting import from_files
    from footsim.recordings.options import RecordingOptions
    rec, mass = synthetic()
    path = str(shank_file(tmp_path / "walk.c3d", rec, (-1.0, 0.0)))
    job = from_files.prepare({path: RecordingOptions(mass=mass, shank_markers="KNEE,ANKLE")}, fit=["zeta"])
    assert job.leg_angle == "markers" and job.files[0]["leg_angle_from"] == "markers KNEE, ANKLE"
    for s in job.stances:
        inputs = s.inputs(s.duration_s, 0.0, 0.0)
        np.testing.assert_allclose(inputs.theta1, shank_theta(inputs.time + s.heel_strike_s), rtol=0, atol=1e-5)


def test_the_identify_command_passes_shank_markers_per_file(tmp_path: Path) -> None:
    from footsim.cli import identify
    a, b = str(tmp_path / "a.c3d"), str(tmp_path / "b.c3d")
    opts = identify._options(identify.parser().parse_args([a, b, "--shank-markers", "LKNE,LANK",
                                                           "--shank-markers", f"{b}=RKNE,RANK"]))
    assert (opts[a].shank_markers, opts[b].shank_markers) == ("LKNE,LANK", "RKNE,RANK")
    with pytest.raises(InputError) as info:
        identify._options(identify.parser().parse_args([a, "--shank-markers", "K,A", "--leg-angle-col", "leg"]))
    assert info.value.render({}) == "--shank-markers and --leg-angle-col both give the leg angle: give one"


def test_simulate_and_the_survey_take_theta1_from_the_shank_markers(tmp_path: Path) -> None:
    from footsim.recordings import stance_file
    from footsim.recordings.options import RecordingOptions
    from footsim.recordings.stances import numbered
    rec, mass = synthetic()
    path = shank_file(tmp_path / "walk.c3d", rec, (0.0, 1.0))
    st = stance_file.load(path, params.load(), RecordingOptions(mass=mass, shank_markers="KNEE,ANKLE"))
    hs = numbered(rec.time, rec.force)[0][0].heel_strike_s
    assert st.leg_angle == "markers KNEE, ANKLE" and "leg angle from the markers KNEE, ANKLE" in st.description
    np.testing.assert_allclose(st.inputs.theta1, shank_theta(st.inputs.time + hs), rtol=0, atol=1e-4)
    with pytest.raises(InputError, match=r"shank_markers names markers of a C3D file"):
        stance_file.load(write_mot(tmp_path / "walk.mot", rec), params.load(),
                         RecordingOptions(mass=mass, shank_markers="KNEE,ANKLE"))


def test_on_a_treadmill_too_and_no_rotation_or_no_floor_is_refused(tmp_path: Path) -> None:
    """Markers that do not progress (a treadmill: every marker carried back with the ankle) give the same
    angle: the walking direction is the way the knee moves forward of the ankle in the stance. A shank
    that does not rotate gives none; a file without the platforms' corners no vertical."""
    from footsim.recordings.c3d import read_shank
    rec, _ = synthetic()
    path = shank_file(tmp_path / "walk.c3d", rec, (-1.0, 0.0))
    c3d = ezc3d.c3d(str(path))
    points = c3d["data"]["points"]
    points[:3] -= points[:3, 2:3, :] - points[:3, 2:3, :1]
    c3d["data"]["points"] = points
    c3d.write(str(tmp_path / "treadmill.c3d"))
    leg = read_shank(str(tmp_path / "treadmill.c3d"), "KNEE,ANKLE")
    np.testing.assert_allclose(leg.theta1, shank_theta(leg.time), rtol=0, atol=1e-5)
    points[:3, 1] = points[:3, 2] + np.array([[0.0], [30.0], [420.0]])  # the knee straight above the ankle
    c3d["data"]["points"] = points
    c3d.write(str(tmp_path / "stiff.c3d"))
    with pytest.raises(InputError, match=r"shank_markers KNEE,ANKLE: the knee moves 0 m forward of the ankle while "
                                         r"platform 1 carries the foot"):
        read_shank(str(tmp_path / "stiff.c3d"), "KNEE,ANKLE")
    c3d = ezc3d.c3d(str(path))
    c3d["parameters"]["FORCE_PLATFORM"]["CORNERS"]["value"] = np.zeros((3, 4, 2))
    c3d.write(str(tmp_path / "flat.c3d"))
    with pytest.raises(InputError, match=r"the corners of platform 1 \(FORCE_PLATFORM:CORNERS\) span no plane"):
        read_shank(str(tmp_path / "flat.c3d"), "KNEE,ANKLE")


@pytest.mark.parametrize(("markers", "message"), [
    ("KNEE,HIP", "shank_markers KNEE,HIP: no marker 'HIP'; markers: HEEL, KNEE, ANKLE"),
    ("KNEE", "shank_markers 'KNEE': give the knee and the ankle marker, KNEE,ANKLE"),
    ("ANKLE,KNEE", "shank_markers ANKLE,KNEE: ANKLE is below KNEE; give the knee marker first, KNEE,ANKLE"),
])
def test_bad_shank_markers_are_one_line_naming_the_argument(tmp_path: Path, markers: str, message: str) -> None:
    from footsim.recordings.c3d import read_shank
    rec, _ = synthetic()
    path = shank_file(tmp_path / "walk.c3d", rec)
    with pytest.raises(InputError) as info:
        read_shank(str(path), markers)
    assert "\n" not in str(info.value) and str(info.value) == f"{path}: {message}"
    assert info.value.render({}).startswith(f"{path}: --shank-markers ")
