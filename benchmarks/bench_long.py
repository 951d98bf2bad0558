"""A 3-hour sea state from a fresh process: wall time by phase, peak memory, and a cached second case.

The case is ``ses-sim run``'s default (ses35 at 50 kn, JONSWAP Hs 0.5 m, Tp 6 s,
seed 1, the default state-space radiation, RK4 at 5 ms) for 10 800 s, with the MCAP
log written at 100 Hz, as the CLI runs it (no traces kept; the summary accumulated
as the run goes). A child process is timed from its start: imports, setup
(equilibrium, hydro file, state-space fit), the wave table (made chunk by chunk),
integration and logging; its peak RSS is read from the OS. A second case in the same
child, differing only in the sea's seed, shows what the setup cache saves.

Goals: 3-hour sea state end to end ≤ 5 s on one core; peak RSS ≤ 400 MB; setup of
a cached case ≤ 0.1 s. Results: ``benchmarks/results/bench_long.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_long.py        # about 30 s
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).parent / "results"
DURATION_S = 10800.0
GOALS = {"end_to_end_s": 5.0, "peak_rss_mb": 400.0, "cached_setup_s": 0.1}

CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from ses_sim import load_vessel
from ses_sim.config import with_value
from ses_sim.run import RunOptions, irregular_head_sea, simulate
t_import = time.perf_counter() - t0
duration, out_dir = float(sys.argv[1]), sys.argv[2]
# the linear hull model's keel leaves the water at t = 1609 s in this sea, which stops a
# run by default; the benchmark measures the cost of the whole record
vessel = with_value(load_vessel("ses35"), "hull.keel_emergence", "report", "bench")
options = RunOptions(duration_s=duration, progress=False, keep_traces=False)
phases = []
for seed in (1, 2):
    t1 = time.perf_counter()
    sea = irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=seed, options=options)
    t_sea = time.perf_counter() - t1
    r = simulate(vessel, sea, options, log_path=f"{out_dir}/case{seed}.mcap")
    assert r.status == "completed", r.message
    phases.append({"sea_s": t_sea, **{k + "_s": v for k, v in r.timings.items()},
                   "total_s": time.perf_counter() - t1})
print(json.dumps({"import_s": t_import, "cases": phases,
                  "end_to_end_first_s": time.perf_counter() - t0 - phases[1]["total_s"],
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def run(duration_s: float) -> dict:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as tmp:
        # warm the compile cache and the fit cache first: a run after the first on a machine
        subprocess.run([sys.executable, "-c", CHILD, "20", tmp], check=True, env=env, capture_output=True)
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-c", CHILD, str(duration_s), tmp], check=True, env=env,
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
    child = json.loads(p.stdout.strip().splitlines()[-1])
    child["process_wall_s"] = wall
    child["duration_s"] = duration_s
    return child


def render(r: dict) -> str:
    first, second = r["cases"]
    rows = [("imports", r["import_s"]), ("sea components", first["sea_s"]), ("setup", first["setup_s"]),
            ("wave table (in chunks)", first["waves_s"]), ("integration", first["integration_s"]),
            ("logging (MCAP, 100 Hz)", first["logging_s"])]
    other = r["end_to_end_first_s"] - sum(v for _, v in rows)
    met = {"end_to_end_s": r["end_to_end_first_s"], "peak_rss_mb": r["peak_rss_mb"],
           "cached_setup_s": second["setup_s"]}
    lines = [
        "# A 3-hour sea state from a fresh process",
        "",
        f"ses35, 50 kn, JONSWAP Hs 0.5 m Tp 6 s, {r['duration_s']:.0f} s simulated, dt 5 ms, state-space "
        "radiation, MCAP log at 100 Hz, traces not kept (as `ses-sim run`). One child process, one thread, "
        "compile and fit caches warm. Absolute times on this shared 2-core machine are noise within tens of "
        "per cent.",
        "",
        "| phase | wall [s] |",
        "|---|---|",
        *[f"| {name} | {value:.2f} |" for name, value in rows],
        f"| other (summary, closing the log) | {other:.2f} |",
        f"| **end to end** | **{r['end_to_end_first_s']:.2f}** |",
        "",
        f"Peak RSS of the process: {r['peak_rss_mb']:.0f} MB (both cases).",
        "",
        f"Second case (another seed, same vessel): setup {second['setup_s']:.3f} s against "
        f"{first['setup_s']:.3f} s for the first (fit and equilibrium cached), "
        f"{second['total_s']:.2f} s in all.",
        "",
        "| goal | target | measured | met |",
        "|---|---|---|---|",
        *[f"| {k} | ≤ {GOALS[k]:g} | {met[k]:.3g} | {'yes' if met[k] <= GOALS[k] else 'no'} |" for k in GOALS],
    ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=DURATION_S, help="simulated time [s]")
    args = ap.parse_args(argv)
    r = run(args.duration)
    r["goals"] = GOALS
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_long.json").write_text(json.dumps(r, indent=1))
    text = render(r)
    (RESULTS / "bench_long.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
