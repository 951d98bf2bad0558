"""A 3-hour sea state from a fresh process: wall time by phase, peak memory, and a cached second case.

The case is ``ses-sim run``'s default (ses35 at 50 kn, JONSWAP Hs 0.5 m, Tp 6 s,
seed 1, the default state-space radiation, RK4 at 5 ms) for 10 800 s, with the MCAP
log written at 100 Hz, as the CLI runs it (no traces kept; the summary accumulated
as the run goes). A child process is timed from its start: imports, setup
(equilibrium, hull coefficients, state-space fit: from the disk cache, as for every
run after the first of a case), the wave table (made chunk by chunk), integration and
logging; its peak RSS and minor page faults are read from the OS. The child runs
``FRESH_RUNS`` times, each a fresh process, and the fastest is reported, as timeit does (this shared
machine's neighbours slow single runs by tens of per cent). A second case in the same
child, differing only in the sea's seed, shows what the in-process setup cache saves.

Then, side by side in one process (a third child), the run's log writer and wave
table against those of a baseline commit (``--baseline``, by default the commit before
issue 8 sped them up), loaded from git: the log the first case wrote, read back and
written again by both writers (and by the current one at other zstd levels), and
chunks of the case's wave table made by both; the outputs are compared (the logs read
back bit for bit, the tables to the sum of |a C| of each column).

Goals: 3-hour sea state end to end ≤ 5 s on one core; peak RSS ≤ 400 MB; setup of
a cached case ≤ 0.1 s. Results: ``benchmarks/results/bench_long.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_long.py        # about 2 minutes
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import inspect
import io
import json
import math
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

RESULTS = Path(__file__).parent / "results"
DURATION_S = 10800.0
GOALS = {"end_to_end_s": 5.0, "peak_rss_mb": 400.0, "cached_setup_s": 0.1}
#: the commit before issue 8's log writer and wave table changes: the side-by-side baseline
BASELINE = "e18273e"
#: zstd levels of the current writer measured beside its default
LEVELS = (1, -1, -3, -5)
ROUNDS = 3  #: interleaved rounds of the side-by-side timings (the minimum quoted)
FRESH_RUNS = 5  #: fresh processes timed end to end (the fastest quoted, as timeit does; all listed)
LOG_BLOCK = 1024  #: samples per write_block call: a 2048-step chunk at 100 Hz, as the run loop writes them
TABLE_CHUNKS = 40  #: wave-table chunks timed, spread over the run
REPO = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from ses_sim import load_vessel
from ses_sim.config import with_value
from ses_sim.run import RunOptions, irregular_head_sea, simulate
t_import = time.perf_counter() - t0
duration, out_dir, tag = float(sys.argv[1]), sys.argv[2], sys.argv[3]
# the linear hull model's keel leaves the water at t = 1610 s in this sea, which stops a
# run by default; the benchmark measures the cost of the whole record
vessel = with_value(load_vessel("ses35"), "hull.keel_emergence", "report", "bench")
options = RunOptions(duration_s=duration, progress=False, keep_traces=False)
phases = []
for seed in (1, 2):
    t1 = time.perf_counter()
    sea = irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=seed, options=options)
    t_sea = time.perf_counter() - t1
    r = simulate(vessel, sea, options, log_path=f"{out_dir}/case{seed}-{tag}.mcap")
    assert r.status == "completed", r.message
    phases.append({"sea_s": t_sea, **{k + "_s": v for k, v in r.timings.items()},
                   "total_s": time.perf_counter() - t1})
    if seed == 1:  # the process's CPU time (user and system) up to the end of the first case
        first = resource.getrusage(resource.RUSAGE_SELF)
        cpu_first = first.ru_utime + first.ru_stime
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"import_s": t_import, "cases": phases,
                  "end_to_end_first_s": time.perf_counter() - t0 - phases[1]["total_s"], "cpu_first_s": cpu_first,
                  "peak_rss_mb": usage.ru_maxrss / 1024.0, "minor_page_faults": usage.ru_minflt,
                  "imported": sorted(m for m in ("xarray", "pandas", "dask") if m in sys.modules)}))
"""


def run(duration_s: float, baseline: str) -> dict:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as tmp:
        # warm the compile cache and the fit cache first: a run after the first on a machine
        subprocess.run([sys.executable, "-c", CHILD, "20", tmp, "warm"], check=True, env=env, capture_output=True)

        def fresh(tag: str) -> dict:
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-c", CHILD, str(duration_s), tmp, tag], check=True, env=env,
                               capture_output=True, text=True)
            return {**json.loads(p.stdout.strip().splitlines()[-1]), "process_wall_s": time.perf_counter() - t0}

        # each run writes new files (as a first run of a case does), then one writes over the first's
        runs = [fresh(str(i)) for i in range(FRESH_RUNS)]
        child = min(runs, key=lambda c: c["end_to_end_first_s"])
        child["all_end_to_end_s"] = [c["end_to_end_first_s"] for c in runs]
        child["over_an_old_log"] = fresh("0")
        ab = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--side-by-side", f"{tmp}/case1-0.mcap",
                             "--baseline", baseline, "--duration", str(duration_s)], env=env, capture_output=True,
                            text=True)
        if ab.returncode != 0:
            raise RuntimeError(f"side-by-side child failed:\n{ab.stderr}")
    child["side_by_side"] = json.loads(ab.stdout.strip().splitlines()[-1])
    child["duration_s"] = duration_s
    return child


# --------------------------------------------------------------------------- side by side
def baseline_modules(commit: str, tmp: Path):
    """The baseline commit's ``ses_sim.mcap_log`` package and ``ses_sim/waves/table.py``, from git.

    The log package is imported as the top-level ``baseline_mcap_log`` (its imports are
    its own and absolute ``ses_sim`` ones); the table module as
    ``ses_sim.waves.baseline_table``, so that its relative imports find today's
    components (unchanged) and numba can cache it.
    """
    def git(*args: str) -> bytes:
        return subprocess.run(["git", *args], cwd=REPO, capture_output=True, check=True).stdout

    with tarfile.open(fileobj=io.BytesIO(git("archive", "--format=tar", commit, "ses_sim/mcap_log"))) as tar:
        tar.extractall(tmp, filter="data")
    (tmp / "ses_sim" / "mcap_log").rename(tmp / "baseline_mcap_log")
    sys.path.insert(0, str(tmp))
    mcap_log = importlib.import_module("baseline_mcap_log")
    table_path = tmp / "baseline_table.py"
    table_path.write_bytes(git("show", f"{commit}:ses_sim/waves/table.py"))
    name = "ses_sim.waves.baseline_table"
    spec = importlib.util.spec_from_file_location(name, table_path)
    table = importlib.util.module_from_spec(spec)
    sys.modules[name] = table
    spec.loader.exec_module(table)
    return mcap_log, table


@contextmanager
def log_writer_class(cls):
    """:class:`ses_sim.log_channels.RunLogWriter` writing through ``cls`` instead of today's LogWriter."""
    import ses_sim.log_channels as log_channels

    saved = log_channels.LogWriter
    log_channels.LogWriter = cls
    try:
        yield
    finally:
        log_channels.LogWriter = saved


def timed(fn) -> float:
    """Wall time [s] of one call of ``fn``."""
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def side_by_side(log_path: str, baseline: str, duration_s: float) -> dict:
    """Child: the baseline's and today's log writer and wave table on the case's own data, interleaved."""
    import numpy as np

    from ses_sim import load_vessel
    from ses_sim.config import with_value
    from ses_sim.equilibrium import equilibrium_of
    from ses_sim.hull import attach_hydrodynamics, load_hull_hydrodynamics
    from ses_sim.log_channels import RunLogWriter, SealGeometry
    from ses_sim.mcap_log import LogWriter, read_log
    from ses_sim.run import RunOptions, irregular_head_sea
    from ses_sim.summary import RunningStatistics
    from ses_sim.waves import CHUNK_STEP_MULTIPLE, column_coefficients, wave_table

    vessel = with_value(load_vessel("ses35"), "hull.keel_emergence", "report", "bench")
    options = RunOptions(duration_s=duration_s, progress=False, keep_traces=False)
    equilibrium = equilibrium_of(vessel)
    layout = equilibrium.model.layout
    out: dict = {"baseline": baseline}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        old_log, old_table = baseline_modules(baseline, tmp)

        # the log: the case's rows, written again as the run loop writes them
        logged = read_log(log_path, groups=["scalars"])
        rows = np.stack([logged[c].values for c in layout.channel_names], axis=1)
        t = logged.time.values
        seals = SealGeometry.from_vessel(vessel)

        def writer(cls, level: int, path: Path):
            def write() -> None:
                make = lambda *a, **k: cls(*a, compression_level=level, **k)  # noqa: E731
                with log_writer_class(make), RunLogWriter(path, {"run": {"bench": "bench_long"}}, seals,
                                                          layout.channels, options.log_rate_hz) as w:
                    for k in range(0, t.size, LOG_BLOCK):
                        w.write_block(t[k : k + LOG_BLOCK], rows[k : k + LOG_BLOCK])
                        w.write_diagnostics(float(t[min(k + LOG_BLOCK, t.size) - 1]), 0.003, 2 * LOG_BLOCK,
                                            LOG_BLOCK / options.log_rate_hz)
            return write

        default = inspect.signature(LogWriter).parameters["compression_level"].default
        cases = {"baseline": (old_log.LogWriter, 1)} | {
            f"current, zstd {lv}{' (default)' if lv == default else ''}": (LogWriter, lv) for lv in LEVELS}
        paths = {label: tmp / f"{i}.mcap" for i, label in enumerate(cases)}
        best = {label: math.inf for label in cases}
        for _ in range(ROUNDS):
            for label, (cls, level) in cases.items():
                best[label] = min(best[label], timed(writer(cls, level, paths[label])))
        # the run's summary statistics, which the run counts in its logging phase
        def statistics() -> None:
            accumulated = RunningStatistics(layout.channel_names, after_s=options.ramp_s)
            for k in range(0, t.size, LOG_BLOCK):
                accumulated.update(t[k : k + LOG_BLOCK], rows[k : k + LOG_BLOCK])

        out["statistics_s"] = min(timed(statistics) for _ in range(ROUNDS))

        # the floor of the logging phase on this disk: the default writer's file, its bytes
        # alone written again in the writer's 1 MB chunks, each flushed to the OS as it does
        default_file = paths[next(label for label in cases if "(default)" in label)]
        data = default_file.read_bytes()

        def raw_write() -> None:
            with open(tmp / "raw.bin", "wb") as f:
                for k in range(0, len(data), 1 << 20):
                    f.write(data[k : k + (1 << 20)])
                    f.flush()

        out["raw_write_s"] = min(timed(raw_write) for _ in range(ROUNDS))
        out["raw_write_mb"] = len(data) / 1e6
        del data

        # every channel, the seal outlines and the poses, their attributes and times, bit for bit (not the
        # diagnostics: they hold the writer's own wall time)
        def read(path: Path):
            return read_log(path, groups=["scalars", "seal_shape"], poses=True)

        reference = read(paths["baseline"])
        out["log"] = {"samples": int(t.size), "block": LOG_BLOCK, "rounds": ROUNDS, "cases": {
            label: {"write_s": best[label], "mb": paths[label].stat().st_size / 1e6,
                    "reads_back_equal": bool(read(paths[label]).identical(reference))}
            for label in cases}}

        # the wave table: chunks of the case's own (seed 1), the run's columns and excitation
        sea = irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=1, options=options)
        hydro = load_hull_hydrodynamics(vessel, equilibrium)
        _, _, _, excitation = attach_hydrodynamics(equilibrium.model, hydro, sea, options.dt_s, memory=True)
        terms = layout.wave_terms
        coef = column_coefficients(sea, terms, excitation)
        scale = np.abs(sea.amplitude * coef[: len(terms)]).sum(axis=1)
        n_steps = int(round(duration_s / options.dt_s))
        chunk = 8 * CHUNK_STEP_MULTIPLE  # the run's 10 s chunk at 5 ms
        starts = np.linspace(0, n_steps - chunk, TABLE_CHUNKS) // CHUNK_STEP_MULTIPLE * CHUNK_STEP_MULTIPLE
        makers = {"baseline": old_table.wave_table, "current": wave_table}
        args = (sea, vessel.speed_m_s, options.dt_s, chunk, terms, excitation, options.ramp_s)
        for make in makers.values():
            make(*args, first_step=0, coefficients=coef)  # compile, and the current one's basis
        spent = {label: 0.0 for label in makers}
        worst = 0.0
        for first in starts.astype(int):
            tables = {}
            for label, make in makers.items():
                t0 = time.perf_counter()
                tables[label] = make(*args, first_step=first, coefficients=coef).columns
                spent[label] += time.perf_counter() - t0  # the table is kept: not timed()
            diff = np.abs(tables["current"] - tables["baseline"])[:, : len(terms)].max(axis=0) / scale
            worst = max(worst, float(diff.max()))
        out["table"] = {"chunks": TABLE_CHUNKS, "chunk_steps": chunk, "n_components": int(sea.n_components),
                        "columns": len(terms), "worst_difference_of_sum_abs": worst,
                        **{f"{label}_ms_per_chunk": 1e3 * v / TABLE_CHUNKS for label, v in spent.items()}}
    return out


def phases(r: dict) -> list[tuple[str, float]]:
    first = r["cases"][0]
    return [("imports", r["import_s"]), ("sea components", first["sea_s"]), ("setup", first["setup_s"]),
            ("wave table (in chunks)", first["waves_s"]), ("integration", first["integration_s"]),
            ("logging (MCAP, 100 Hz)", first["logging_s"])]


def other_of(r: dict) -> float:
    """End to end less the phases: the summary, closing the log."""
    return r["end_to_end_first_s"] - sum(v for _, v in phases(r))


def render(r: dict) -> str:
    first, second = r["cases"]
    rows = phases(r)
    other = other_of(r)
    met = {"end_to_end_s": r["end_to_end_first_s"], "peak_rss_mb": r["peak_rss_mb"],
           "cached_setup_s": second["setup_s"]}
    lines = [
        "# A 3-hour sea state from a fresh process",
        "",
        f"ses35, 50 kn, JONSWAP Hs 0.5 m Tp 6 s, {r['duration_s']:.0f} s simulated, dt 5 ms, state-space "
        "radiation, MCAP log at 100 Hz, traces not kept (as `ses-sim run`). One child process, one thread, "
        "compile and setup caches warm (the equilibrium, the hull coefficients and the fit from disk, as for "
        f"any run after a case's first). The fastest of {len(r['all_end_to_end_s'])} fresh processes "
        f"(end to end {', '.join(f'{v:.2f}' for v in r['all_end_to_end_s'])} s; as timeit, the fastest is the "
        "cost, the others what the machine's neighbours added): absolute times on this shared 2-core machine "
        f"are noise within tens of per cent. The fastest process's CPU time (user and system, from its "
        f"start) to the end of the case: {r['cpu_first_s']:.2f} s.",
        "",
        "| phase | wall [s] |",
        "|---|---|",
        *[f"| {name} | {value:.2f} |" for name, value in rows],
        f"| other (summary, closing the log) | {other:.2f} |",
        f"| **end to end** | **{r['end_to_end_first_s']:.2f}** |",
        "",
        f"A run writing over the logs of an earlier one (as `ses-sim run` again with the same `--out`): "
        f"{r['over_an_old_log']['end_to_end_first_s']:.2f} s end to end, of it "
        f"{other_of(r['over_an_old_log']):.2f} s in the phase that closes the log (against {other:.2f} s): "
        "the file system frees the old file, just written, as the new one replaces it.",
        "",
        f"Peak RSS of the process: {r['peak_rss_mb']:.0f} MB (both cases); minor page faults "
        f"{r['minor_page_faults']:,}; imported of xarray, pandas and dask: "
        f"{', '.join(r['imported']) or 'none'}.",
        "",
        f"Second case (another seed, same vessel): setup {second['setup_s']:.3f} s against "
        f"{first['setup_s']:.3f} s for the first (the setup kept in the process), "
        f"{second['total_s']:.2f} s in all.",
        "",
        "| goal | target | measured | met |",
        "|---|---|---|---|",
        *[f"| {k} | ≤ {GOALS[k]:g} | {met[k]:.3g} | {'yes' if met[k] <= GOALS[k] else 'no'} |" for k in GOALS],
    ]
    ab = r["side_by_side"]
    log, table = ab["log"], ab["table"]
    base = log["cases"]["baseline"]
    lines += [
        "",
        f"## Side by side with commit {ab['baseline']} (same process, interleaved)",
        "",
        f"The first case's log ({log['samples']} samples) read back and written again as the run loop writes it "
        f"({log['block']} samples a call), by the baseline's writer and by today's at zstd levels "
        f"{', '.join(str(lv) for lv in LEVELS)}; minimum of {log['rounds']} interleaved rounds.",
        "",
        "| writer | write [s] | / baseline | file [MB] | / baseline | reads back as the baseline's, bit for bit |",
        "|---|---|---|---|---|---|",
        *[f"| {label} | {c['write_s']:.2f} | ×{c['write_s'] / base['write_s']:.2f} | {c['mb']:.0f} | "
          f"×{c['mb'] / base['mb']:.3f} | {'yes' if c['reads_back_equal'] else '**no**'} |"
          for label, c in log["cases"].items()],
        "",
        f"The run's summary statistics (`summary.RunningStatistics.update`), which the run counts in its logging "
        f"phase, take {ab['statistics_s']:.2f} s on the same rows and blocks.",
        "",
        f"The floor of the logging phase on this disk: the default writer's {ab['raw_write_mb']:.0f} MB written "
        f"again as bare bytes, in the writer's 1 MB pieces, each flushed, take {ab['raw_write_s']:.2f} s "
        "(before any record is built or compressed).",
        "",
        f"Wave table: {table['chunks']} chunks of {table['chunk_steps']} steps spread over the run "
        f"({table['n_components']} components, {table['columns']} columns, the run's excitation): "
        f"baseline {table['baseline_ms_per_chunk']:.2f} ms, current {table['current_ms_per_chunk']:.2f} ms a chunk "
        f"(**×{table['baseline_ms_per_chunk'] / table['current_ms_per_chunk']:.2f}**); the columns differ by at most "
        f"{table['worst_difference_of_sum_abs']:.1e} of each column's Σ|a C|.",
    ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=DURATION_S, help="simulated time [s]")
    ap.add_argument("--baseline", default=BASELINE, help="commit whose log writer and wave table are compared")
    ap.add_argument("--side-by-side", metavar="LOG", help=argparse.SUPPRESS)  # the third child
    args = ap.parse_args(argv)
    if args.side_by_side:
        print(json.dumps(side_by_side(args.side_by_side, args.baseline, args.duration)))
        return
    r = run(args.duration, args.baseline)
    r["goals"] = GOALS
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_long.json").write_text(json.dumps(r, indent=1))
    text = render(r)
    (RESULTS / "bench_long.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
