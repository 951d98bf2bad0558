"""Run a study: its cases in parallel, each row stored as it finishes, resumable (docs/model.md, Studies).

The results store is a folder: ``cases/`` holds one Parquet file per finished case
(written to a temporary name and renamed, so a killed driver or worker never leaves a
half-written row), named by the case key; ``study.toml`` is the study as it ran.
:func:`read_store` reads the rows as one table. A study run again with ``resume``
computes only the cases whose key has no row.
"""

from __future__ import annotations

import functools
import logging
import math
import os
import shutil
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ..cases import CaseFailure, run_cases
from ..errors import ConfigError, SesSimError
from .study import Study, StudyCase, base_vessel, resolve, study_cases

LOG = logging.getLogger(__name__)


def simulate_case(study: Study, case: StudyCase, log_dir: str | None = None) -> dict:
    """Run one case with the simulator and compute the study's outputs (runs in the workers)."""
    from .. import waves
    from ..analysis import iso2631
    from ..analysis.harmonics import harmonic_fits, whole_periods
    from ..analysis.rao import RaoOptions
    from ..analysis.statistics import station_acceleration
    from ..run import COMPLETED, RunOptions, head_sea, simulate

    t0 = time.perf_counter()
    vessel, sea_spec, run = resolve(study, case.value_dict(), _base_vessel(study))
    options = RunOptions(duration_s=run.duration_s, dt_s=run.dt_s, log_rate_hz=run.log_rate_hz, ramp_s=run.ramp_s,
                         progress=False)
    sea = head_sea(vessel, sea_spec.kind, options, height_m=sea_spec.height_m, period_s=sea_spec.period_s,
                   hs_m=sea_spec.hs_m, tp_s=sea_spec.tp_s, gamma=sea_spec.gamma, seed=sea_spec.seed)
    log_path = None if log_dir is None else str(Path(log_dir) / f"{case.key}.mcap")
    result = simulate(vessel, sea, options, log_path=log_path)
    t1 = time.perf_counter()
    row = {"status": result.status, "message": result.message,
           "time_setup_s": result.timings.get("setup", 0.0) + result.timings.get("waves", 0.0),
           "time_integration_s": result.timings.get("integration", 0.0)}
    if result.status == COMPLETED:
        tr = result.traces.sel(time=slice(run.analyse_after_s, None))
        fs = run.log_rate_hz
        first = {}
        if any(o.statistic == "first_harmonic" for o in study.outputs):
            omega_e = float(waves.encounter_frequency(sea, vessel.speed_m_s)[0])
            t = tr.time.values
            n = max(1, int((t[-1] - t[0]) * omega_e / (2 * math.pi)))
            span = whole_periods(t, omega_e, t[-1] + 0.5 / fs, n)
            names = list(tr.data_vars)
            fits = harmonic_fits(t[span], np.column_stack([tr[c].values[span] for c in names]), omega_e,
                                 RaoOptions().n_harmonics)
            first = {c: abs(f.first) / float(sea.amplitude[0]) for c, f in zip(names, fits)}
        for out in study.outputs:
            if out.statistic == "status":
                continue
            if out.channel.startswith("acc_at_"):
                x = station_acceleration(tr, float(out.channel.removeprefix("acc_at_")))
            else:
                x = tr[out.channel].values
            row[out.name] = _statistic(out.statistic, x, fs, first.get(out.channel), iso2631)
    for out in study.outputs:
        row.setdefault(out.name, result.status if out.statistic == "status" else math.nan)
    row["time_analysis_s"] = time.perf_counter() - t1
    row["time_case_s"] = time.perf_counter() - t0
    return row


#: the base vessels of the studies this process ran cases of (the study's vessel file and overrides,
#: read once per worker and study rather than once per case)
_BASE_VESSELS: dict[str, object] = {}


def _base_vessel(study: Study):
    key = study.model_dump_json(include={"vessel", "overrides", "source_path"})
    if key not in _BASE_VESSELS:
        _BASE_VESSELS[key] = base_vessel(study)
    return _BASE_VESSELS[key]


def _statistic(kind: str, x: np.ndarray, fs: float, first_harmonic: float | None, iso2631) -> float:
    if kind == "mean":
        return float(np.mean(x))
    if kind == "rms":
        return float(np.std(x))
    if kind == "significant":
        return 4.0 * float(np.std(x))
    if kind == "max_abs":
        return float(np.max(np.abs(x)))
    if kind == "closed_share":
        return float(np.mean(x <= 0.0))
    if kind == "iso_wk_rms":
        return iso2631.weighted_rms(x, fs, "k")
    if kind == "vdv":
        return iso2631.vdv(x, fs)
    if kind == "msdv":
        return iso2631.msdv(x, fs)
    if kind == "first_harmonic":
        return float(first_harmonic)
    raise ValueError(f"unknown statistic {kind}")


def _evaluate(model: Callable, study: Study, log_dir: str | None, case: StudyCase) -> dict:
    return model(study, case, log_dir)


def store_rows(store: Path) -> dict[str, dict]:
    """The rows in a store, by case key."""
    import pyarrow.parquet as pq

    rows = {}
    folder = Path(store) / "cases"
    if not folder.is_dir():
        return rows
    for f in sorted(folder.glob("*.parquet")):
        try:
            with pq.ParquetFile(f) as file:  # the file alone: lighter than read_table's dataset
                for row in file.read().to_pylist():
                    rows[row["key"]] = row
        except Exception as err:  # a file that is not a complete Parquet table: its case runs again
            LOG.warning("%s is not readable (%s): its case will run again", f, err)
    return rows


def read_store(store: str | Path):
    """Every row of a store (pandas), one per stored case key, by design index."""
    import pandas as pd

    rows = list(store_rows(Path(store)).values())
    table = pd.DataFrame(rows)
    return table.sort_values("index").reset_index(drop=True) if len(table) else table


def _write_row(store: Path, row: dict) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = store / "cases"
    path = folder / f"{row['key']}.parquet"
    tmp = folder / f".{row['key']}.{os.getpid()}.tmp"
    pq.write_table(pa.Table.from_pylist([row]), tmp)
    os.replace(tmp, path)


def run_study(study: Study, store: str | Path, workers: int | None = None, scheduler: str | None = None,
              resume: bool = False, progress: bool = True, model: Callable | None = None):
    """Run every case of ``study`` not yet in ``store``; return the study's table, in design order.

    A row counts as done when its key is the key of one of the study's cases: rows of
    other code or of another study stay in the store and are left out of the table.

    Parameters
    ----------
    study : the study (:func:`ses_sim.sweeps.study.load_study`).
    store : the results folder (made if missing).
    workers : local processes (None: all cores), or the dask workers of ``scheduler="local"``.
    scheduler : a dask scheduler address, ``"local"`` for a ``LocalCluster``, or None for the
        local process pool.
    resume : continue a store that already holds rows of this study (else a non-empty
        store is refused).
    model : ``model(study, case, log_dir) -> dict of outputs`` in place of the simulator
        (:func:`simulate_case`; e.g. an analytic test function); module-level, so that it pickles.
    """
    store = Path(store)
    model_name = "simulator" if model is None else f"{model.__module__}.{model.__qualname__}"
    cases = study_cases(study, model_name)
    done = store_rows(store)
    if done and not resume:
        raise ConfigError(f"--store: {store} already holds {len(done)} case rows: add --resume to continue that "
                          "study, or give another folder")
    (store / "cases").mkdir(parents=True, exist_ok=True)
    if study.source_path and not (store / "study.toml").exists():
        shutil.copyfile(study.source_path, store / "study.toml")
    log_dir = None
    if study.run.keep_logs and model is None:
        log_dir = str(store / "logs")
        Path(log_dir).mkdir(exist_ok=True)
    # a design may hold the same point twice (Morris trajectories share grid points): one run each
    todo = list({c.key: c for c in cases if c.key not in done}.values())
    LOG.info("%s: %d cases, %d already stored, %d to run", study.name, len(cases), len(cases) - len(todo), len(todo))
    names = [p.path for p in study.parameters]

    def stored(i: int, result) -> None:
        case = todo[i]
        row = {"key": case.key, "index": case.index, **dict(zip(names, (v for _, v in case.values)))}
        if isinstance(result, CaseFailure):
            row.update({o.name: ("failed" if o.statistic == "status" else math.nan) for o in study.outputs})
            row.update(status="failed", message=result.message)
        else:
            row.update(result)
        _write_row(store, row)

    def warm() -> None:
        # compile the craft's code and fit its radiation here: forked workers inherit both
        if model is None and todo:
            from ..equilibrium import equilibrium_of
            from ..hull import attach_hydrodynamics, load_hull_hydrodynamics
            from ..waves import calm

            try:
                vessel = resolve(study, todo[0].value_dict())[0]
                eq = equilibrium_of(vessel)
                hydro = load_hull_hydrodynamics(vessel, eq) if vessel.hydro.enabled else None
                attach_hydrodynamics(eq.model, hydro, calm(), study.run.dt_s)[0].code.integrate_steps
            except SesSimError:
                pass  # that case fails in its worker and is recorded there

    function = functools.partial(_evaluate, model or simulate_case, study, log_dir)
    # the longest runs first, where the duration is a parameter (else the cases cost alike)
    varied = "run.duration_s" in names and model is None
    cost = (lambda c: c.value_dict()["run.duration_s"]) if varied else None
    # cases of one sea (and run and speed) run together in a worker: its wave table is made once
    shared = [i for i, p in enumerate(study.parameters) if p.path.startswith(("sea.", "run.", "operation."))]
    affinity = (lambda c: tuple(c.values[i] for i in shared)) if model is None else None
    run_cases(function, todo, workers=workers, progress=progress, description=study.name, on_result=stored,
              scheduler=scheduler, cost=cost, warm=warm, affinity=affinity)
    return study_table(study, store, cases)


def study_table(study: Study, store: str | Path, cases: list[StudyCase] | None = None):
    """The study's table from a store: one row per case of the design, in design order.

    A point the design holds twice shares one stored row. Rows of other keys (another
    code version or study) stay in the store and are left out, with a warning.
    """
    import pandas as pd

    cases = study_cases(study) if cases is None else cases
    rows = store_rows(Path(store))
    keys = {c.key for c in cases}
    other = sum(1 for k in rows if k not in keys)
    if other:
        LOG.warning("%s: %d rows of the store belong to other cases (another code version or study): kept, "
                    "not used", store, other)
    return pd.DataFrame([{**rows[c.key], "index": c.index} for c in cases if c.key in rows])
