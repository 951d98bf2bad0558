"""Helpers shared by the benchmark scripts of this directory.

``bench_run.py``, ``bench_radiation.py`` and ``bench_log.py`` all time code by the
best of repeated calls, spawn themselves as subprocesses (``--child``) to measure in
a fresh process or a changed environment, record the machine and versions the
figures were taken on, and write their results as JSON plus a Markdown report. The
code for that lives here once, so that the scripts measure in the same way and
their reports stay comparable.

The scripts are run as ``PYTHONPATH=. python benchmarks/bench_X.py`` from the
repository root. Python then puts the script's own directory (this one) first on
``sys.path``, so they import this module as plain ``import common``; their
``--child`` subprocesses are started the same way (as scripts, by path), so the
import works there too. This module is not part of the ``ses_sim`` package and
imports nothing of it.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


# --------------------------------------------------------------------------- timing
def best_of(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Smallest wall time [s] of ``repeats`` calls of ``fn``, and the result of the last call.

    The minimum is the estimate least disturbed by the other jobs on a shared machine:
    load only ever adds time, so the fastest repeat is the closest to the code's cost.
    """
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def best_time(fn: Callable[[], Any], repeats: int) -> float:
    """Smallest wall time [s] of ``repeats`` calls of ``fn`` (see :func:`best_of`), without the result."""
    return best_of(fn, repeats)[0]


def best_times_interleaved(fns: dict[str, Callable[[], Any]], repeats: int) -> dict[str, float]:
    """Smallest wall time [s] of each of ``fns`` over ``repeats`` rounds that call them in turn.

    For a ratio of two codes on a shared machine: calling them alternately (A B A B ...)
    exposes both to the same spells of load, which timing all of A and then all of B
    does not.
    """
    best = {k: math.inf for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


# --------------------------------------------------------------------------- subprocesses
def child_env(**extra: str) -> dict[str, str]:
    """Environment of a benchmark subprocess: this one, the repository importable, plus ``extra``.

    The repository goes first on ``PYTHONPATH`` so that a child imports the working
    tree's ``ses_sim`` even if the parent was started without ``PYTHONPATH``; ``extra``
    sets what the child measures under (``NUMBA_CACHE_DIR``, ``NUMBA_DISABLE_JIT``,
    thread counts, ...).
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH", "")) if p)
    env.update(extra)
    return env


def run_child(script: str | Path, mode: str, env: dict[str, str], *args: object) -> None:
    """Run ``script --child mode args...`` under ``env`` and fail loudly if the child fails.

    ``script`` is the calling benchmark's ``__file__``: the child is started as a script
    by path, so its own directory (this one) is on ``sys.path`` and ``import common``
    works in it. The child's output is captured; its stderr goes into the error, since a
    failed measurement must stop the benchmark rather than leave a gap in the report.
    """
    cmd = [sys.executable, str(Path(script).resolve()), "--child", mode, *map(str, args)]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"benchmark child {mode!r} failed:\n{done.stderr}")


# --------------------------------------------------------------------------- machine
def versions() -> dict:
    """CPU count and the Python and numpy versions: the least a report must say about its machine."""
    return {"cpus": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__}


def machine_info(*, processor: bool = False, untracked: bool = True) -> dict:
    """:func:`versions` plus numba, the platform and the git commit the figures belong to.

    ``processor`` adds ``platform.processor()``. ``git_dirty`` says whether the working
    tree differs from the commit; ``untracked=False`` ignores untracked files, so that
    scratch files lying around do not mark the figures as taken on modified code.
    """
    import numba  # here, not at the top: bench_log.py does not need numba

    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=False).stdout.strip()

    v = versions()
    out = {"python": v["python"], "numpy": v["numpy"], "numba": numba.__version__,
           "platform": platform.platform(), "cpus": v["cpus"]}
    if processor:
        out["processor"] = platform.processor()
    status = ("status", "--porcelain") if untracked else ("status", "--porcelain", "--untracked-files=no")
    out["git_commit"] = git("rev-parse", "HEAD")
    out["git_dirty"] = bool(git(*status))
    return out


# --------------------------------------------------------------------------- results
def write_atomic(path: Path, text: str) -> None:
    """Write through a ``.tmp`` file so that a killed run never leaves a half-written result."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_results(name: str, res: dict, report: str) -> None:
    """Write ``res`` to ``benchmarks/results/<name>.json`` and ``report`` to ``<name>.md``.

    The JSON holds every figure (for comparing runs by machine); the Markdown is the
    report as printed. Both are written atomically (:func:`write_atomic`).
    """
    RESULTS.mkdir(parents=True, exist_ok=True)
    write_atomic(RESULTS / f"{name}.json", json.dumps(res, indent=2) + "\n")
    write_atomic(RESULTS / f"{name}.md", report)


def machine_lines(res: dict, quoted: str) -> list[str]:
    """The report's paragraph on the machine and the commit, and a warning if the sources changed meanwhile.

    ``quoted`` says which figure of the repeats is given ("minimum of repeats quoted").
    """
    m = res["machine"]
    lines = [
        f"Machine: {m['cpus']} CPUs, shared with other jobs; Python {m['python']}, numpy {m['numpy']}, "
        f"numba {m['numba']}; commit {m['git_commit'][:10]}{' (tracked files modified)' if m['git_dirty'] else ''}. "
        f"Absolute times are noise on this machine ({quoted}); the ratios of runs made side by side are the "
        f"result. Whole benchmark: {res['total_wall_s']:.0f} s wall{' (--quick)' if res['quick'] else ''}.",
        "",
    ]
    if res["sources"]["changed_during_run"]:
        lines += ["**The package sources changed while the benchmark ran** (other work on the tree): figures "
                  "from different sections may belong to different code.", ""]
    return lines
