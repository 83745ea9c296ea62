"""footsim.studio.jobs and footsim.studio.studies: the studio's studies in background processes:
progress from the work, cancellation that stops the process, one-line errors, sessions apart, and a
small survey and a short design run to the end (their results checked against the library)."""
from __future__ import annotations

import time

import numpy as np
import pytest

from footsim.studio import jobs, studies

SURVEY = {"case": "walk", "vary": ["E=1e6:1e7:log", "K_T=1e5:5e5"], "samples": 8, "threads": 1}
LONG_SURVEY = {"case": "walk", "vary": ["E=1e6:1e7:log", "K_T=1e5:5e5"], "samples": 8192, "method": "sobol",
               "threads": 1}
DESIGN = {"vary": ["K_T", "E"], "maxiter": 3, "popsize": 3}


def wait(mine: jobs.Jobs, job: str, until=lambda s: s.state != "running", polls: int = 6000) -> list[jobs.Status]:
    """The statuses seen, polling until ``until`` holds (at most ``polls`` times, 10 ms apart)."""
    seen = [mine.status(job)]
    for _ in range(polls):
        if until(seen[-1]):
            return seen
        time.sleep(0.01)
        seen.append(mine.status(job))
    raise AssertionError(f"the job did not get there: {seen[-1]}")


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> tuple[dict, str]:
    """A synthetic two-plate walk (one stance, 250 Hz) of a foot with K_T = 400 kN/m."""
    from footsim.fitting import synthetic
    from footsim.model import params
    truth = params.load(overrides=["K_T=4e5"])
    rec, _ = synthetic.two_plate_recording(truth, "walk", rate_hz=250.0, stances=1, seed=1)
    return truth, str(synthetic.write_csv(rec, tmp_path_factory.mktemp("upload") / "walk.csv"))


@pytest.fixture(scope="module")
def finished(recording) -> dict:
    """A small survey, a short design and a one-parameter identification, run to the end in one
    session's jobs (at once)."""
    truth, path = recording
    mine = jobs.Jobs(max_running=3)
    identify = {"recording": path, "fit": ["K_T"], "leg_angle": "preset", "intervals": "wald",
                "mass": truth["M_max"] + truth["m_p"], "mass_sd": 0.0,
                "uncertain": {"theta1_start": [truth["theta1_start"], 0.0], "theta1_end": [truth["theta1_end"], 0.0]}}
    ids = {"survey": mine.start("survey", SURVEY), "design": mine.start("design", DESIGN),
           "identify": mine.start("identify", identify)}
    seen = {kind: wait(mine, job) for kind, job in ids.items()}
    yield {"jobs": mine, "ids": ids, "seen": seen}
    mine.close()


def test_progress_increases_to_the_end(finished):
    for kind, seen in finished["seen"].items():
        fractions = [s.fraction for s in seen]
        assert seen[-1].state == "done", seen[-1]
        assert fractions == sorted(fractions) and fractions[-1] == 1.0
    # the design reports each generation (a message per generation, from the optimizer's callback)
    design = finished["jobs"].status(finished["ids"]["design"])
    assert design.message == "done" and not design.alive


def test_survey_result_is_the_library_s(finished):
    """The job's indices are SALib's on its own rows (not S1 and ST swapped), its points the survey's."""
    from SALib.analyze import sobol

    from footsim.studies.survey import sampling
    out = finished["jobs"].result(finished["ids"]["survey"])
    assert out["runs"] == 8 * (2 * 2 + 2) and out["counts"] == {"ok": 48, "diverged": 0, "refused": 0}
    X = sampling.points("saltelli", sampling.parse_vary(SURVEY["vary"]), 8, 0)
    assert np.array_equal(np.column_stack([out["X"][n] for n in out["names"]]), X)
    y = np.array(out["metrics"]["peak_contact_force_N"])
    direct = sobol.analyze(sampling.unit_problem(2, out["names"]), y, calc_second_order=True, seed=2**32)
    for key in ("S1", "ST"):
        assert [out["indices"]["peak_contact_force_N"][key][n] for n in out["names"]] == pytest.approx(direct[key],
                                                                                                       rel=1e-12)


def test_design_result_is_a_candidate_within_its_constraints(finished):
    from footsim.model import simulation
    out = finished["jobs"].result(finished["ids"]["design"])
    values, report = out["values"], out["report"]
    assert out["feasible"] is True and out["generations"] == 3
    assert set(report["variables"]) == {"K_T", "E"}
    after = {c: simulation.simulate(c, values).summary for c in simulation.CASES}
    assert after == report["after"]
    for case in ("impact", "run"):
        assert after[case]["peak_contact_force_N"] <= report["before"][case]["peak_contact_force_N"] + 1e-9
    assert set(out["active_constraints"]) <= {c["case"] + "." + c["name"] for c in report["constraints"] if c["case"]}


def test_identification_result_is_the_fit_s(finished, recording):
    truth, _ = recording
    out = finished["jobs"].result(finished["ids"]["identify"])
    lo, hi = out["intervals"]["K_T"]
    assert set(out["values"]) == {"K_T"} and lo < out["values"]["K_T"] < hi and lo < truth["K_T"] < hi
    assert out["candidate"]["K_T"] == out["values"]["K_T"] and out["candidate"]["E"] == truth["E"]
    assert out["units"] == {"K_T": "N/m"} and 0.9 < out["r2"] <= 1
    curve, = out["fit"]
    assert len(curve["time_s"]) == len(curve["measured_N"]) == len(curve["simulated_N"]) > 100
    assert len(curve["model_time_s"]) == len(curve["model_N"]) > 0
    assert out["report"]["parameters"]["K_T"]["value"] == out["values"]["K_T"]
    fixed = out["report"]["fixed_inputs"]["inputs"]          # the page's mass_sd and uncertain reached the fit
    assert {"body_mass", "theta1_start", "theta1_end"} <= set(fixed)
    assert fixed["body_mass"]["standard_uncertainty"] == 0.0 and fixed["body_mass"]["source"] == "given"
    assert fixed["theta1_end"]["value"] == truth["theta1_end"] and fixed["theta1_end"]["standard_uncertainty"] == 0.0


def test_cancel_stops_the_process():
    mine = jobs.Jobs()
    job = mine.start("survey", LONG_SURVEY)
    wait(mine, job, until=lambda s: s.message != "starting" or s.state != "running")   # the survey is under way
    assert mine.status(job).state == "running" and mine.status(job).alive
    status = mine.cancel(job)
    assert status.state == "cancelled" and not status.alive and status.fraction < 1
    with pytest.raises(jobs.JobError, match="cancelled"):
        mine.result(job)
    assert mine.status(job).fraction == status.fraction      # nothing more arrives


@pytest.mark.parametrize("kind, arguments, fragment", [
    ("survey", {"case": "walk", "vary": ["E=1e7:1e6"], "samples": 8}, "vary"),
    ("survey", {"case": "jog", "vary": ["E=1e6:1e7"], "samples": 8}, "case"),
    ("design", {"vary": ["M_max"], "maxiter": 2}, "not a design variable"),
    ("identify", {"recording": "/nonexistent/trial.csv"}, "trial.csv"),
])
def test_a_failed_job_has_a_one_line_error(kind, arguments, fragment):
    mine = jobs.Jobs()
    job = mine.start(kind, arguments)
    status = wait(mine, job)[-1]
    assert status.state == "error" and fragment in status.error and "\n" not in status.error, status
    assert "Traceback" not in status.error
    with pytest.raises(jobs.JobError) as exc:
        mine.result(job)
    assert str(exc.value) == status.error


def test_sessions_do_not_share_jobs():
    sessions = jobs.Sessions()
    a, b = sessions.of("tab-a"), sessions.of("tab-b")
    assert sessions.of("tab-a") is a and a is not b
    job = a.start("survey", LONG_SURVEY)
    with pytest.raises(jobs.JobError, match="no job"):
        b.status(job)
    assert b.jobs() == [] and [s.id for s in a.jobs()] == [job]
    sessions.drop("tab-a")
    with pytest.raises(jobs.JobError, match="no job"):
        sessions.of("tab-a").status(job)
    assert sessions.of("tab-a") is not a


def test_unknown_kind_and_too_many_jobs():
    mine = jobs.Jobs(max_running=1)
    with pytest.raises(jobs.JobError, match="unknown study"):
        mine.start("optimise", {})
    job = mine.start("survey", LONG_SURVEY)
    with pytest.raises(jobs.JobError, match="running"):
        mine.start("survey", SURVEY)
    mine.cancel(job)


def test_studies_refuse_unknown_arguments():
    from footsim.errors import InputError
    with pytest.raises(InputError, match="samplez"):
        studies.survey({"samplez": 8}, lambda f, m: None)
    with pytest.raises(InputError, match="maxiter"):
        studies.design({"maxiter": 0}, lambda f, m: None)


def test_the_identify_forms_uncertainties_are_read_or_refused_in_one_line():
    from footsim.errors import InputError
    assert studies.mass_sd(" 0.7 ") == 0.7 and studies.mass_sd("") is None
    assert studies.uncertain(["m_p=1.2:0.2", "theta1_end = 0.3:0.01"]) == {"m_p": [1.2, 0.2], "theta1_end": [0.3, 0.01]}
    for text, fragment in (("heavy", "mass_sd 'heavy': not a number"), ("-1", "mass_sd -1: give a standard")):
        with pytest.raises(InputError, match=fragment):
            studies.mass_sd(text)
    for items, fragment in ((["m_p=1.2"], "NAME=VALUE:SD"), (["m_p=1.2:-1"], "SD >= 0"),
                            (["m_p=1:0.1", "m_p=2:0.1"], "given twice")):
        with pytest.raises(InputError, match=fragment):
            studies.uncertain(items)
