"""A 1,000-case Sobol' study of 300 s ses35 runs in the default sea: wall time, parallel
efficiency, the dask LocalCluster's overhead, and where a case's time goes.

* The whole study (3 parameters, Saltelli N = 200: 200 (3 + 2) = 1,000 distinct cases;
  a Morris design would repeat grid points, which the store runs once) on the local
  pool with 2 workers (goal: ≤ 90 s on 2 cores).
* On its first 200 cases, run side by side: 1 worker (in this process, one BLAS thread),
  2 workers, and a dask ``LocalCluster`` of 2 single-threaded worker processes:
  the parallel efficiency ``t(1) / (2 t(2))`` (goal ≥ 90 %) and the dask/pool ratio.
* Per case, from the rows: setup (equilibrium, fit from the caches, wave table),
  integration, analysis (statistics, ISO 2631) and the rest of the case (its vessel
  resolved, the sea's components, the traces); and the wall time a case takes a
  worker, the driver's share (keys, Parquet rows) and the pool's traffic included.

Results go to ``benchmarks/results/bench_sweep.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_sweep.py        # about 5 min on 2 cores
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).parent))
from common import machine_info, write_results  # noqa: E402

from ses_sim.sweeps.report import indices  # noqa: E402
from ses_sim.sweeps.runner import run_study  # noqa: E402
from ses_sim.sweeps.study import Design, Output, Parameter, RunSpec, SeaSpec, Study, design_matrix  # noqa: E402

SUBSET = 200


def study(n_base: int) -> Study:
    return Study(
        name="bench", vessel="ses35", overrides={"hydro.draft_tolerance_m": 0.05},
        sea=SeaSpec(kind="jonswap", hs_m=0.5, tp_s=6.0, seed=1),
        run=RunSpec(duration_s=300.0, log_rate_hz=20.0, ramp_s=10.0, analyse_after_s=20.0),
        design=Design(method="sobol", n=n_base, seed=2),
        parameters=[Parameter(path="fans.0.dq_dp_m3_s_pa", range=[-0.02, -0.008]),
                    Parameter(path="stern_seal.c_d", range=[0.8, 1.0]),
                    Parameter(path="sea.hs_m", range=[0.3, 0.6])],
        outputs=[Output(name="rms_acc_cg", statistic="rms", channel="acc_cg"),
                 Output(name="wk_cg", statistic="iso_wk_rms", channel="acc_cg"),
                 Output(name="sinkage", statistic="mean", channel="heave"),
                 Output(name="status", statistic="status")])


def timed(s: Study, store: Path, **kw) -> tuple[float, object]:
    t0 = time.perf_counter()
    table = run_study(s, store, progress=False, **kw)
    return time.perf_counter() - t0, table


def main() -> None:
    whole = study(200)
    subset = study(SUBSET // 5)
    n_whole, n_subset = len(design_matrix(whole)), len(design_matrix(subset))
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        timed(study(1), tmp / "warm", workers=1)  # fills the fit and compile caches on disk
        t_whole, table = timed(whole, tmp / "whole", workers=2)
        with threadpool_limits(1):
            t1, _ = timed(subset, tmp / "one", workers=1)
        t2, _ = timed(subset, tmp / "two", workers=2)
        t_dask, _ = timed(subset, tmp / "dask", workers=2, scheduler="local")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    split = {k: float(table[f"time_{k}_s"].mean()) for k in ("setup", "integration", "analysis")}
    split["case"] = float(table["time_case_s"].mean())
    # in the case but in none of the three: the vessel resolved, the sea's components, the traces
    split["other"] = split["case"] - split["setup"] - split["integration"] - split["analysis"]
    per_worker = 2.0 * t_whole / n_whole  # wall time a case takes a worker, the driver and the pool included
    status = {str(k): int(v) for k, v in table["status"].value_counts().items()}
    result = indices(whole, table)["rms_acc_cg"]
    efficiency = t1 / (2.0 * t2)
    res = {"machine": machine_info(), "cases": n_whole, "wall_2_workers_s": t_whole, "status": status,
           "subset_cases": n_subset, "subset_1_worker_s": t1, "subset_2_workers_s": t2, "subset_dask_s": t_dask,
           "efficiency": efficiency, "dask_over_pool": t_dask / t2, "per_case_s": split,
           "wall_per_case_per_worker_s": per_worker,
           "indices_rms_acc_cg": result}
    lines = [
        "# A 1,000-case Sobol' study of 300 s ses35 runs", "",
        f"3 parameters (lift-fan slope, stern-seal c_d, Hs), Saltelli N = 200: {n_whole} distinct cases "
        f"of 300 s in the default JONSWAP sea (Hs 0.3–0.6 m, Tp 6 s) at 50 kn, log 20 Hz, outputs RMS and "
        f"W_k RMS of the CG acceleration and the sinkage. Machine: {res['machine']['cpus']} CPUs (shared), commit "
        f"{res['machine']['git_commit'][:10]}{' (dirty tree)' if res['machine']['git_dirty'] else ''}.", "",
        "| measure | value | goal |", "|---|---|---|",
        f"| whole study, 2 workers | **{t_whole:.0f} s** ({n_whole / t_whole:.1f} cases/s) | ≤ 90 s: "
        f"{'met' if t_whole <= 90 else 'not met'} |",
        f"| first {n_subset} cases: 1 worker / 2 workers / dask LocalCluster (2) | {t1:.1f} / {t2:.1f} / "
        f"{t_dask:.1f} s | |",
        f"| parallel efficiency 1 → 2 workers | **{efficiency:.0%}** | ≥ 90 %: "
        f"{'met' if efficiency >= 0.9 else 'not met'} |",
        f"| dask LocalCluster / local pool | ×{t_dask / t2:.2f} | |", "",
        f"Case status: {status}. Sobol' indices of the RMS CG acceleration: "
        + ", ".join(f"{p.path} S1 {a:.2f} ± {b:.2f}, ST {c:.2f} ± {d:.2f}" for p, a, b, c, d in zip(
            whole.parameters, result.get("S1", []), result.get("S1_conf", []), result.get("ST", []),
            result.get("ST_conf", []))) + ".", "",
        "Time per case (mean over the whole study, in the workers):", "",
        "| setup | integration | analysis | other | whole case | wall a case a worker |", "|---|---|---|---|---|---|",
        f"| {split['setup'] * 1e3:.0f} ms | {split['integration'] * 1e3:.0f} ms | {split['analysis'] * 1e3:.0f} ms | "
        f"{split['other'] * 1e3:.0f} ms | {split['case'] * 1e3:.0f} ms | {per_worker * 1e3:.0f} ms |", "",
        "Setup is the run's: the equilibrium (solved once per configuration), the radiation fit and the compiled "
        "code (from the caches), and the wave table (made once per sea in a worker: the cases that share a sea run "
        "one after the other in one worker, and the others read it from its cache); analysis is the statistics, "
        "ISO 2631 and the outputs; other is the rest of the case (its vessel resolved, the sea's components, the "
        "traces). The wall time a case takes a worker (2 x wall / cases) adds the driver's share (the case keys, "
        "the Parquet row, the final read of the store) and the pool's traffic.",
    ]
    report = "\n".join(lines) + "\n"
    write_results("bench_sweep", res, report)
    print(report)


if __name__ == "__main__":
    main()
