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
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Callable, Sequence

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


def run_cases(function: Callable[[Any], Any], cases: Sequence[Any], workers: int | None = None,
              progress: bool = True, description: str = "cases",
              on_result: Callable[[int, Any], None] | None = None,
              warm: Callable[[], None] | None = None,
              cost: Callable[[Any], float] | None = None, scheduler: str | None = None) -> list[Any]:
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
        if scheduler is not None:
            _run_on_dask(scheduler, workers, function, cases, order, done)
            return results
        if workers == 1:
            for i, case in enumerate(cases):
                done(i, _guarded(function, i, case))
            return results
        context = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods()
                                              else "spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                 initializer=_one_thread_per_worker) as pool:
            pending: dict[Future, int] = {pool.submit(_guarded, function, i, cases[i]): i for i in order}
            try:
                while pending:
                    finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for future in finished:
                        done(pending.pop(future), future.result())
            except BaseException:
                for future in pending:
                    future.cancel()
                raise
        return results
    finally:
        if bar is not None:
            bar.close()


def _run_on_dask(scheduler: str, workers: int, function, cases, order, done) -> None:
    """The cases as dask futures, each result handed to ``done`` as it arrives."""
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        client.run(_one_thread_per_worker)
        futures = {client.submit(_guarded, function, i, cases[i], pure=False): i for i in order}
        try:
            for future in as_completed(futures):
                done(futures[future], future.result())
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

