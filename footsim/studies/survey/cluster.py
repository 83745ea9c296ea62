"""Where the chunks run: in this process on threads, or on a Dask cluster (distributed).

    executor = cluster.Local(threads=2)    # or cluster.Dask(workers=2), cluster.Dask(scheduler="tcp://h:8786")
    try:
        for job, results in executor.run(jobs):       # in any order: each chunk as it finishes
            ...
    finally:
        executor.close()

A Dask task is one chunk (chunks.evaluate on one thread: a worker runs as many at once as it has
threads, the C code releases the GIL). Workers need footsim installed, and build the same model
library: :class:`Dask` refuses workers whose library differs from this process's (their rows would
not be the local run's), and a scheduler not reached within :data:`CONNECT_TIMEOUT` seconds.
"""
from __future__ import annotations

from typing import Iterable, Iterator

from footsim.errors import InputError
from footsim.studies.survey.chunks import Chunk, evaluate

CONNECT_TIMEOUT = 3.0
"""[s] to reach a scheduler, and again for a first worker to be there."""


class Local:
    """The chunks one after the other in this process, each on ``threads`` threads (None: every core)."""

    def __init__(self, threads: int | None = None):
        self.threads = threads

    def run(self, jobs: Iterable[Chunk]) -> Iterator[tuple[Chunk, list[dict]]]:
        for job in jobs:
            yield job, evaluate(job, self.threads)

    def close(self) -> None:
        pass


def library_name() -> str:
    """The model library a process runs (the file's name holds the hash of its C and flags)."""
    from footsim.model.library import load
    return load().path.name


class Dask:
    """A LocalCluster of ``workers`` processes with one thread each, or the cluster of ``scheduler``."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None):
        import distributed
        self.cluster = None
        if workers:
            import logging
            self.cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                    dashboard_address=None, silence_logs=logging.ERROR)
            self.client = distributed.Client(self.cluster)
        else:
            self.client = _connect(distributed, scheduler)
        try:
            self._check_workers(f"$scheduler {scheduler}" if scheduler else f"$workers {workers}")
        except BaseException:
            self.close()
            raise

    def _check_workers(self, where: str) -> None:
        try:
            self.client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
        except TimeoutError:
            raise InputError(f"{where}: no worker joined within {CONNECT_TIMEOUT:g} s") from None
        here = library_name()
        try:
            theirs = self.client.run(library_name)
        except Exception as exc:
            reason = str(exc).splitlines()[0] if str(exc) else ""
            raise InputError(f"{where}: a worker cannot run footsim ({type(exc).__name__}: {reason})") from None
        for worker, name in theirs.items():
            if name != here:
                raise InputError(f"{where}: worker {worker} runs {name}, this process {here}: install the same "
                                 "footsim there (its rows would differ)")

    def run(self, jobs: Iterable[Chunk]) -> Iterator[tuple[Chunk, list[dict]]]:
        from distributed import as_completed
        futures = {self.client.submit(evaluate, job, 1, pure=False): job for job in jobs}
        for future in as_completed(futures):
            yield futures.pop(future), future.result()

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _connect(distributed, address: str):
    """A client of the scheduler at ``address``; InputError (one line) if it is not reached in time."""
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"$scheduler {address}: cannot reach the scheduler ({reason})") from None
