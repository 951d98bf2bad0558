"""Run many cases: a process pool that reuses the compiled code and the cached setup.

The one way the project runs many cases (RAO sets, sweeps), on a local process pool or
on a dask.distributed cluster. Workers are forked
from a parent that has already compiled the craft's code and fitted its
radiation (``warm``), so a case pays neither; where fork is not available they
load both from the on-disk caches (:func:`ses_sim.assembly.cache_dir`).

Each worker runs one BLAS thread: the cases are the parallelism, and BLAS's own
threads in every worker would fight over the same cores (measured: 2 workers ran a
set ×0.4 the speed of one process until this was done).

A case that fails with bad input (:class:`ses_sim.errors.SesSimError`) comes back as
a :class:`CaseFailure` in its place; it does not stop the others.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Callable, Hashable, Sequence

from .errors import SesSimError

LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class CaseFailure:
    """A case that could not be run: its index and the one-line reason."""

    index: int
    message: str


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _one_thread_per_worker() -> None:
    """Worker initializer: one BLAS thread, so that N workers use N cores, not N × the BLAS pool."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def _guarded(function: Callable[[Any], Any], index: int, case: Any) -> Any:
    try:
        return function(case)
    except SesSimError as err:
        return CaseFailure(index, str(err))


def _guarded_batch(function: Callable[[Any], Any], batch: list[tuple[int, Any]]) -> list[tuple[int, Any]]:
    """The cases of one task, one after the other in this worker: (index, result) each."""
    return [(index, _guarded(function, index, case)) for index, case in batch]


def _tasks(order: Sequence[int], cases: Sequence[Any], affinity: Callable[[Any], Hashable] | None,
           batch: int) -> list[list[int]]:
    """The cases' indices in tasks: one each, or (with ``affinity``) up to ``batch`` of one key, in ``order``."""
    if affinity is None or batch <= 1:
        return [[i] for i in order]
    tasks: list[list[int]] = []
    filling: dict[Hashable, list[int]] = {}
    for i in order:
        key = affinity(cases[i])
        task = filling.get(key)
        if task is None or len(task) >= batch:
            task = filling[key] = []
            tasks.append(task)
        task.append(i)
    return tasks


def run_cases(function: Callable[[Any], Any], cases: Sequence[Any], workers: int | None = None,
              progress: bool = True, description: str = "cases",
              on_result: Callable[[int, Any], None] | None = None,
              warm: Callable[[], None] | None = None,
              cost: Callable[[Any], float] | None = None, scheduler: str | None = None,
              affinity: Callable[[Any], Hashable] | None = None) -> list[Any]:
    """``[function(case) for case in cases]``, in parallel over processes.

    Parameters
    ----------
    function : a module-level function (picklable) of one case.
    cases : the cases (picklable).
    workers : processes; None for all cores, 1 runs in this process.
    progress : show a progress bar (cases done, failed, time left).
    description : the bar's label.
    on_result : called in this process as each case finishes, with its index and result
        (e.g. to store it at once).
    warm : called once in this process before the workers start (compile, fit), so that
        forked workers inherit it.
    cost : an estimate of each case's run time (any unit): the costliest cases start first,
        so that no long case is left running alone at the end.
    scheduler : run on a dask.distributed cluster instead: a scheduler address, or
        ``"local"`` for a ``LocalCluster`` of ``workers`` processes (one thread each).
        The workers load the compiled code and the fits from the on-disk caches.
    affinity : a key of each case (e.g. its sea): cases of one key go to a worker together, a few
        (at most 4) a task, and run there one after the other, so that what the worker keeps
        from the first (the wave table of the sea they share) serves the others. Their results
        come back, and ``on_result`` is called, as the task ends. None: a task per case.

    Returns
    -------
    The results in the order of ``cases``; a failed case's entry is a :class:`CaseFailure`.
    """
    cases = list(cases)
    workers = available_cores() if workers is None else max(1, int(workers))
    workers = min(workers, max(len(cases), 1))
    results: list[Any] = [None] * len(cases)
    bar = _bar(len(cases), description) if progress else None
    failed = 0

    def done(index: int, result: Any) -> None:
        nonlocal failed
        results[index] = result
        if isinstance(result, CaseFailure):
            failed += 1
            LOG.warning("case %d failed: %s", index, result.message)
        if on_result is not None:
            on_result(index, result)
        if bar is not None:
            bar.set_postfix_str(f"{failed} failed" if failed else "", refresh=False)
            bar.update(1)

    if warm is not None:
        warm()
    try:
        order = sorted(range(len(cases)), key=lambda i: -cost(cases[i])) if cost else range(len(cases))
        # a few cases a task where they share a key, and at least 4 tasks a worker
        tasks = _tasks(order, cases, affinity, min(4, len(cases) // (4 * workers)))
        if scheduler is not None:
            _run_on_dask(scheduler, workers, function, cases, tasks, done)
            return results
        if workers == 1:
            for i in (range(len(cases)) if affinity is None else (i for task in tasks for i in task)):
                done(i, _guarded(function, i, cases[i]))
            return results
        context = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods()
                                              else "spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                 initializer=_one_thread_per_worker) as pool:
            pending = {pool.submit(_guarded_batch, function, [(i, cases[i]) for i in task]) for task in tasks}
            try:
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for future in finished:
                        for i, result in future.result():
                            done(i, result)
            except BaseException:
                for future in pending:
                    future.cancel()
                raise
        return results
    finally:
        if bar is not None:
            bar.close()


def _run_on_dask(scheduler: str, workers: int, function, cases, tasks, done) -> None:
    """The tasks as dask futures, each case's result handed to ``done`` as its task ends."""
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        client.run(_one_thread_per_worker)
        futures = [client.submit(_guarded_batch, function, [(i, cases[i]) for i in task], pure=False)
                   for task in tasks]
        try:
            for future in as_completed(futures):
                for i, result in future.result():
                    done(i, result)
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _bar(total: int, description: str):
    from tqdm import tqdm

    return tqdm(total=total, unit="case", desc=description)

