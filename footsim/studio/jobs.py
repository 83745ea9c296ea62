"""Background jobs of the studio: long studies (identify, survey, design) in their own processes,
so that they never block the live path (a slider's simulation), with progress and cancellation.

    from footsim.studio import jobs
    sessions = jobs.Sessions()                 # one per server
    mine = sessions.of(session_id)             # a browser session's jobs (two tabs: two ids)
    job = mine.start("survey", {"case": "walk", "vary": ["E=1e6:1e7:log"], "samples": 16})
    mine.status(job)        # Status(state="running", fraction=0.25, message="chunk 1 of 4: ...", error=None, ...)
    mine.cancel(job)        # the job's process is stopped (terminated, then killed)
    mine.result(job)        # the study's dict (footsim.studio.studies) once state == "done"
    sessions.drop(session_id)                  # a closed session: its running jobs are cancelled
    jobs.warm_up()          # at server start (in a thread): the first job then starts at once

Each job is one process (multiprocessing's ``forkserver``: a clean process forked from a server
that has imported the studies once, so a job starts in milliseconds and never inherits the web
server's threads or locks), at ``nice`` :data:`NICENESS`, so that the live path keeps the cores
first. The job reports progress through a pipe as the study's own work advances (the survey's
chunks, the design's generations, the identification's stages); :meth:`Jobs.status` reads what
has arrived without waiting. Cancelling terminates the process: the work stops at once, whatever
it is doing (a survey on a Dask cluster: its client goes with the process, and the scheduler
releases the survey's tasks; those already running on a worker finish there). A failed job's
error is one line (an InputError's text as the library words it).

Nothing here knows a web framework: the studio's page polls :meth:`Jobs.status` and shows
:meth:`Jobs.result`.
"""
from __future__ import annotations

import multiprocessing
import os
import threading
import time
import uuid
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any, Callable

NICENESS = 10
"""How much lower a job's process runs than the server (os.nice)."""
STOP_WAIT_S = 1.0
"""[s] After SIGTERM, how long cancel() waits before SIGKILL."""
STATES = ("running", "done", "error", "cancelled")
MAX_RUNNING = 2
"""Running jobs of one session at most (the machine's cores: the live path needs one)."""
PRELOAD = ["footsim.studio.studies", "footsim.studies.design", "footsim.studies.survey.chunks",
           "footsim.studies.survey.cluster", "footsim.studies.survey.report", "footsim.fitting.from_files",
           "footsim.fitting.identification", "SALib.analyze.sobol", "SALib.sample.sobol"]
"""Imported once by the forkserver (before any thread exists there), so that each job starts
without importing them again."""

_context_lock = threading.Lock()
_context: multiprocessing.context.BaseContext | None = None


def context() -> multiprocessing.context.BaseContext:
    """The forkserver context, its server preloading :data:`PRELOAD` (started on first use)."""
    global _context
    with _context_lock:
        if _context is None:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(PRELOAD)
            _context = ctx
        return _context


def _nothing() -> None:
    pass


def warm_up() -> None:
    """Start the forkserver now (it imports :data:`PRELOAD`: a second or two), e.g. in a thread when
    the server starts, so that the first :meth:`Jobs.start` does not wait for it."""
    process = context().Process(target=_nothing, daemon=True)
    process.start()
    process.join()


class JobError(Exception):
    """A job that failed, was cancelled or is unknown: ``str()`` is one line."""


@dataclass(frozen=True)
class Status:
    """Where a job is.

    Attributes
    ----------
    id : str
        The job's id.
    kind : str
        ``identify``, ``survey`` or ``design``.
    state : str
        ``running``, ``done``, ``error`` or ``cancelled``.
    fraction : float
        The share of the work done, 0 to 1 (1 when done), never decreasing.
    message : str
        What the work is doing (e.g. ``chunk 3 of 8: 192 of 512 stances``).
    error : str or None
        The one-line error of a failed job.
    elapsed_s : float
        [s] Since the job started (until it ended).
    alive : bool
        Whether the job's process still runs (False once cancel() has returned).
    """

    id: str
    kind: str
    state: str
    fraction: float
    message: str
    error: str | None
    elapsed_s: float
    alive: bool


@dataclass
class _Job:
    id: str
    kind: str
    process: Any
    conn: Connection
    started: float
    state: str = "running"
    fraction: float = 0.0
    message: str = "starting"
    error: str | None = None
    result: Any = None
    ended: float | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)


def one_line(exc: BaseException) -> str:
    """An exception as one line: an InputError's text, else its type and first line."""
    from footsim.errors import InputError
    text = str(exc).strip()
    first = text.splitlines()[0] if text else ""
    if isinstance(exc, InputError):
        return first
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


def _child(kind: str, arguments: dict, conn: Connection) -> None:
    """A job's process: run the study, sending ``("progress", fraction, message)`` as it goes, then
    ``("done", result)`` or ``("error", line)``."""
    try:
        os.nice(NICENESS)
    except OSError:
        pass
    try:
        from footsim.studio import studies
        study = studies.KINDS[kind]
        result = study(arguments, lambda fraction, message: conn.send(("progress", float(fraction), str(message))))
        message: tuple = ("done", result)
    except BaseException as exc:   # noqa: BLE001 (everything the study raises goes back as one line)
        message = ("error", one_line(exc))
    try:
        conn.send(message)       # pickled whole before a byte is written
    except Exception as exc:     # noqa: BLE001 (a result that does not pickle)
        conn.send(("error", f"the {kind} study's result cannot be sent back: {one_line(exc)}"))
    finally:
        conn.close()


class Jobs:
    """The jobs of one browser session.

    Parameters
    ----------
    max_running : int
        Running jobs at most (:data:`MAX_RUNNING`); :meth:`start` refuses more.

    Examples
    --------
    >>> mine = Jobs()
    >>> job = mine.start("design", {"vary": ["K_T", "E"], "maxiter": 5, "popsize": 4})   # doctest: +SKIP
    >>> while mine.status(job).state == "running":                                    # doctest: +SKIP
    ...     time.sleep(0.2)
    >>> mine.result(job)["values"]["K_T"]                                              # doctest: +SKIP
    """

    def __init__(self, max_running: int = MAX_RUNNING):
        self.max_running = max_running
        self._jobs: dict[str, _Job] = {}
        self._lock = threading.Lock()

    def start(self, kind: str, arguments: dict) -> str:
        """Start a study in its own process.

        Parameters
        ----------
        kind : str
            ``identify``, ``survey`` or ``design`` (:data:`footsim.studio.studies.KINDS`).
        arguments : dict
            The study's arguments (picklable: numbers, strings, lists, dicts; a recording as the
            path of its uploaded file), as :mod:`footsim.studio.studies` documents them.

        Returns
        -------
        str
            The job's id, for :meth:`status`, :meth:`cancel` and :meth:`result`.

        Raises
        ------
        JobError
            An unknown kind, or :attr:`max_running` jobs already running.
        """
        from footsim.studio.studies import KINDS
        if kind not in KINDS:
            raise JobError(f"unknown study {kind!r} (studies: {', '.join(KINDS)})")
        with self._lock:
            running = sum(self._poll(j).state == "running" for j in self._jobs.values())
            if running >= self.max_running:
                raise JobError(f"{running} studies of this session are running: wait for one or cancel it")
            ctx = context()
            receive, send = ctx.Pipe(duplex=False)
            process = ctx.Process(target=_child, args=(kind, dict(arguments), send), daemon=True,
                                  name=f"footsim-{kind}")
            process.start()
            send.close()
            job = _Job(uuid.uuid4().hex[:12], kind, process, receive, time.monotonic())
            self._jobs[job.id] = job
            return job.id

    def status(self, job_id: str) -> Status:
        """Where the job is (never waits for it).

        Raises
        ------
        JobError
            An id this session did not start.
        """
        job = self._poll(self._get(job_id))
        end = job.ended if job.ended is not None else time.monotonic()
        return Status(job.id, job.kind, job.state, job.fraction, job.message, job.error, end - job.started,
                      job.process.is_alive())

    def result(self, job_id: str) -> Any:
        """The finished study's result (a dict: :mod:`footsim.studio.studies`).

        Raises
        ------
        JobError
            The job is still running, was cancelled or failed (its one-line error), or is unknown.
        """
        job = self._poll(self._get(job_id))
        if job.state == "done":
            return job.result
        if job.state == "error":
            raise JobError(job.error)
        raise JobError(f"the {job.kind} study is {job.state}" + (", not finished" if job.state == "running" else ""))

    def cancel(self, job_id: str) -> Status:
        """Stop the job's process (SIGTERM, SIGKILL after :data:`STOP_WAIT_S`); a finished job is
        left as it is. Returns its status (``cancelled`` unless it had ended)."""
        job = self._poll(self._get(job_id))
        with job.lock:
            if job.state == "running":
                job.process.terminate()
                job.process.join(STOP_WAIT_S)
                if job.process.is_alive():
                    job.process.kill()
                    job.process.join()
                job.state, job.message, job.ended = "cancelled", "cancelled", time.monotonic()
                job.conn.close()
        return self.status(job_id)

    def jobs(self) -> list[Status]:
        """Every job of the session, oldest first."""
        return [self.status(i) for i in list(self._jobs)]

    def forget(self, job_id: str) -> None:
        """Cancel the job if it runs and drop it (and its result)."""
        self.cancel(job_id)
        with self._lock:
            self._jobs.pop(job_id, None)

    def close(self) -> None:
        """Cancel every running job (the session ended)."""
        for job_id in list(self._jobs):
            self.forget(job_id)

    def _get(self, job_id: str) -> _Job:
        try:
            return self._jobs[job_id]
        except KeyError:
            raise JobError(f"no job {job_id!r} in this session") from None

    def _poll(self, job: _Job) -> _Job:
        """Read what the job's process has sent; notice a process that died without a word."""
        with job.lock:
            if job.state != "running":
                return job
            try:
                while job.state == "running" and job.conn.poll():
                    self._receive(job, job.conn.recv())
            except (EOFError, OSError):
                pass
            if job.state == "running" and not job.process.is_alive():
                job.process.join()
                job.state, job.ended = "error", time.monotonic()
                job.error = f"the {job.kind} study's process ended without a result (exit code {job.process.exitcode})"
            if job.state != "running":
                job.conn.close()
                job.process.join(STOP_WAIT_S)
        return job

    @staticmethod
    def _receive(job: _Job, message: tuple) -> None:
        what = message[0]
        if what == "progress":
            job.fraction = max(job.fraction, min(1.0, max(0.0, message[1])))
            job.message = message[2]
        elif what == "done":
            job.state, job.result, job.fraction, job.ended = "done", message[1], 1.0, time.monotonic()
            job.message = "done"
        else:
            job.state, job.error, job.ended = "error", message[1], time.monotonic()
            job.message = "failed"


class Sessions:
    """Every browser session's :class:`Jobs`, by the session's id (two tabs, two ids: no shared jobs).

    Examples
    --------
    >>> sessions = Sessions()
    >>> sessions.of("tab-1") is sessions.of("tab-1") is not sessions.of("tab-2")
    True
    """

    def __init__(self, factory: Callable[[], Jobs] = Jobs):
        self._factory = factory
        self._sessions: dict[str, Jobs] = {}
        self._lock = threading.Lock()

    def of(self, session_id: str) -> Jobs:
        """The session's jobs (created on first use)."""
        with self._lock:
            if session_id not in self._sessions:
                self._sessions[session_id] = self._factory()
            return self._sessions[session_id]

    def drop(self, session_id: str) -> None:
        """The session ended: cancel its jobs and forget them."""
        with self._lock:
            jobs = self._sessions.pop(session_id, None)
        if jobs is not None:
            jobs.close()

    def close(self) -> None:
        """The server stops: cancel every session's jobs."""
        for session_id in list(self._sessions):
            self.drop(session_id)
