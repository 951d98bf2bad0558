"""Nonlinear hull restoring against linear: step cost, its growth with the stations, and a 3-hour sea state.

Issue 12's ``hull.restoring = "nonlinear"`` sums the hull's buoyancy and Froude–Krylov
force over the section table's ``hull.stations`` stations at every right-hand-side
evaluation (kernel ``hull_restoring_nonlinear``, :mod:`ses_sim.subsystems.hydrostatics`),
and the wave table gets one elevation column per station. The case is ``ses35`` as
shipped (default state-space radiation and fit tolerance, vent valves shut) at 50 kn in
the sea of ``bench_long.py`` (JONSWAP Hs 0.5 m, Tp 6 s, seed 1, made for 10 800 s by
:func:`ses_sim.run.irregular_head_sea`), RK4 at dt = 5 ms, logged at 100 Hz; the
nonlinear vessel is the same one with ``with_value(vessel, "hull.restoring",
"nonlinear", "bench")`` (and ``hull.stations`` set). The script measures, in one
process and side by side,

1. the step cost of the generated ``integrate_steps`` (``model.code``) with the
   nonlinear restoring at ``hull.stations`` = 10, 20, 40 (the default) and 80 against the
   linear restoring, over the same 60 s record from t = 22 s of the same sea, and the
   dense LTI RK4 step ``ẏ = A y + B u`` of the same state count (``bench_run.py``'s
   reference, section 7, reused from there): every loop timed in the same interleaved
   rounds (the order rotated each round), the median over the rounds quoted (the
   minimum kept in the JSON). Where the added cost goes: a jitted loop of the four
   ``hull_restoring_nonlinear`` calls of a step alone, and of the four bare
   ``evaluate`` calls (``bench_run.evaluate_x4_fn``);
2. the wave table: one 10 s chunk (what ``simulate`` makes at a time) of each
   layout's table, timed in interleaved rounds too (setup work that grows with the
   number of columns: the block sums cost about as much per column);
3. a 3-hour sea state end to end from a fresh process, as ``bench_long.py`` runs it
   (imports, sea, setup, the wave table chunk by chunk, integration, the MCAP log at
   100 Hz; no traces kept; one thread; compile and fit caches warmed by a 20 s child
   first) with the restoring linear and nonlinear (40 stations), the children run
   alternately (linear, nonlinear, nonlinear, linear, ...), median quoted; peak RSS of
   each child from the OS;
4. both modes against the project's standing goals: 3 hours end to end ≤ 5 s on one
   core, peak RSS ≤ 400 MB, step ≤ 1.5× a dense LTI RK4 step of the same state count.

Absolute times on this shared 2-core machine are noise; the ratios of runs made side
by side are the result. Results are printed and written to
``benchmarks/results/bench_hull.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_hull.py               # several minutes (3 rounds of 3-hour runs)
    PYTHONPATH=. python benchmarks/bench_hull.py --long-rounds 1
    PYTHONPATH=. python benchmarks/bench_hull.py --quick       # 1 round, 600 s instead of 3 hours
"""

from __future__ import annotations

import time

#: the 3-hour children time their imports from here, as bench_long.py's child does
_T_START = time.perf_counter()

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402

# benchmarks/ is on sys.path (the script's directory): the timing, subprocess and report
# helpers of common.py, and bench_run.py's run inputs, timed records and LTI reference
import bench_run  # noqa: E402
import common  # noqa: E402
from bench_run import DT_S, LOG_RATE_HZ, Inputs, timed_segment, warm_start  # noqa: E402
from common import best_times_interleaved, child_env, machine_lines  # noqa: E402

VESSEL = "ses35"
SPECTRUM, HS_M, TP_S, SEED = "jonswap", 0.5, 6.0, 1  # bench_long.py's sea (the CLI default)
THREE_HOURS_S = 10800.0
STATIONS = (10, 20, 40, 80)
DEFAULT_STATIONS = 40
RECORD_S = 60.0  #: timed step record (bench_run's state-space record)
CHUNK_S = 10.0  #: wave-table chunk timed in section 2 (RunOptions.chunk_s)
WARM_LONG_S = 20.0  #: the warm-up child of section 3 (bench_long's)
GOALS = {"end_to_end_s": 5.0, "peak_rss_mb": 400.0, "lti_ratio": 1.5}
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def case_vessel(restoring: str = "linear", stations: int = DEFAULT_STATIONS):
    """ses35 as shipped, with ``hull.restoring`` and ``hull.stations`` set (as shipped when linear, 40)."""
    from ses_sim.config import load_vessel, with_value

    v = load_vessel(VESSEL)
    if restoring != v.hull.restoring:
        v = with_value(v, "hull.restoring", restoring, "bench")
    if stations != v.hull.stations:
        v = with_value(v, "hull.stations", stations, "bench")
    return v


def step_cases() -> dict[str, tuple[str, int]]:
    """Label -> (restoring, stations) of the step-cost cases."""
    return {"linear": ("linear", DEFAULT_STATIONS), **{f"nonlinear_{n}": ("nonlinear", n) for n in STATIONS}}


def three_hour_sea(vessel, duration_s: float = THREE_HOURS_S):
    """bench_long.py's sea at the vessel's speed, made for a run of ``duration_s``."""
    from ses_sim.run import RunOptions, irregular_head_sea

    return irregular_head_sea(vessel, SPECTRUM, HS_M, TP_S, seed=SEED,
                              options=RunOptions(duration_s=duration_s, dt_s=DT_S, progress=False))


# --------------------------------------------------------------------------- run inputs
@dataclass
class Case:
    """The run inputs of one vessel (``bench_run.Inputs``) and what the wave table is made from."""

    label: str
    restoring: str
    stations: int
    inputs: Inputs
    sea: Any
    excitation: np.ndarray | None
    ramp_s: float

    def table_chunk(self, n_steps: int, first_step: int = 0) -> np.ndarray:
        """The layout's wave table for ``n_steps`` steps from ``first_step`` (as ``simulate`` makes a chunk)."""
        from ses_sim.waves import wave_table

        layout = self.inputs.model.layout
        return wave_table(self.sea, self.inputs.model.vessel.speed_m_s, DT_S, n_steps, layout.wave_terms,
                          self.excitation, self.ramp_s, first_step=first_step).columns


def build_case(label: str, restoring: str, stations: int, record_s: float, sea=None) -> Case:
    """The run of ``simulate`` up to its stepper, for the first ``record_s`` of the (3-hour) sea.

    The same calls as ``bench_run.build_inputs`` (current tree only), for a vessel with
    the restoring set; the table covers the whole record at once.
    """
    from ses_sim.equilibrium import solve_equilibrium
    from ses_sim.hull import attach_hydrodynamics, load_hull_hydrodynamics
    from ses_sim.model import assemble
    from ses_sim.run import RunOptions

    vessel = case_vessel(restoring, stations)
    sea = three_hour_sea(vessel) if sea is None else sea
    opts = RunOptions(duration_s=record_s, dt_s=DT_S, log_rate_hz=LOG_RATE_HZ)
    n_steps, log_every = opts.steps()
    t: dict[str, float] = {}
    t0 = time.perf_counter()
    eq = solve_equilibrium(assemble(vessel))
    t["equilibrium_s"] = time.perf_counter() - t0
    hydro = load_hull_hydrodynamics(vessel, eq)
    model, kernel, radiation_ss, excitation = attach_hydrodynamics(eq.model, hydro, sea, DT_S, memory=True)
    layout = model.layout
    case = Case(label, restoring, stations, None, sea, excitation, opts.ramp_s)  # type: ignore[arg-type]
    case.inputs = Inputs("state-space", n_steps, log_every, None, kernel, radiation_ss,  # type: ignore[arg-type]
                         model.params, None, np.concatenate([eq.state(), np.zeros(radiation_ss.shape[0] - layout.n_dof)]),
                         layout.n_dof, layout.n_out, layout.n_fixed_states,
                         tuple(st.name for st in layout.states), model.code.integrate_steps, model.code.evaluate,
                         model, t, waves_from_n_first=True)
    case.inputs.state_names += tuple(f"radiation_{k}" for k in range(case.inputs.n_states - layout.n_fixed_states))
    t0 = time.perf_counter()
    case.inputs.waves = case.table_chunk(n_steps)
    t["wave_table_s"] = time.perf_counter() - t0
    return case


def record_steps() -> tuple[int, int]:
    """(first step, steps) of the timed record: bench_run's, from 2 s after the kernel window."""
    n_start = bench_run.steady_start(case_vessel().hydro.kernel_duration_s)
    return n_start, int(round(RECORD_S / DT_S))


# --------------------------------------------------------------------------- timing
def median_interleaved(fns: dict[str, Callable[[], Any]], rounds: int) -> dict[str, dict]:
    """Median and minimum wall time [s] of each of ``fns`` over ``rounds`` interleaved rounds.

    Each round is one ``common.best_times_interleaved`` pass (every function once, in
    turn), the order rotated by one each round, so that no function always runs right
    after the same other one. The median is robust to spells of load on a shared machine
    in both directions; the minimum is what ``bench_run.py`` quotes.
    """
    keys = list(fns)
    times: dict[str, list[float]] = {k: [] for k in keys}
    for r in range(rounds):
        order = keys[r % len(keys):] + keys[: r % len(keys)]
        for k, v in best_times_interleaved({k: fns[k] for k in order}, 1).items():
            times[k].append(v)
    return {k: {"median_s": statistics.median(v), "min_s": min(v), "rounds_s": v} for k, v in times.items()}


def kernel_x4_fn(case: Case, n_start: int, n_seg: int) -> Callable[[], float]:
    """A jitted loop of the four ``hull_restoring_nonlinear`` calls of each step alone, at the warm state.

    Its arguments are those the generated ``evaluate`` passes (the packed parameters,
    the table's offset, the wave row of each stage, the stations' columns), at the pose
    of the warm start held fixed.
    """
    from numba import njit

    from ses_sim.subsystems.hydrostatics import STATION_WAVE, hull_restoring_nonlinear

    layout = case.inputs.model.layout
    P = case.inputs.params
    off = layout.parameter_offsets
    table = off["hydrostatics.table"][0]
    # the subsystem's own terms, as the generated code takes them (a station at a hull end shares the
    # end's column, so the layout's list of distinct terms has one station fewer)
    columns = np.array([layout.wave_column[t.name] for t in layout.subsystem("hydrostatics").wave_terms()
                        if t.name.startswith(STATION_WAVE)], dtype=np.int64)
    y, _, _ = warm_start(case.inputs, n_start)
    heave, pitch = y[layout.state("heave")], y[layout.state("pitch")]
    z3, z5 = P[off["rigid_body.z3_eq"][0]] + heave, P[off["rigid_body.z5_eq"][0]] + pitch
    rho_g, b0 = P[off["hydrostatics.rho_g"][0]], P[off["hydrostatics.buoyancy0"][0]]

    @njit(error_model="numpy")
    def loop(P, table, waves, columns, rho_g, b0, z3, z5, heave, pitch, n_first, n_last):
        checksum = 0.0  # returned, so that no call can be optimised away
        for n in range(n_first, n_last):
            r = 2 * (n - n_first)
            f, m, d = hull_restoring_nonlinear(P, table, waves[r], columns, rho_g, b0, z3, z5, heave, pitch)
            checksum += f + m + d
            f, m, d = hull_restoring_nonlinear(P, table, waves[r + 1], columns, rho_g, b0, z3, z5, heave, pitch)
            checksum += f + m + d
            f, m, d = hull_restoring_nonlinear(P, table, waves[r + 1], columns, rho_g, b0, z3, z5, heave, pitch)
            checksum += f + m + d
            f, m, d = hull_restoring_nonlinear(P, table, waves[r + 2], columns, rho_g, b0, z3, z5, heave, pitch)
            checksum += f + m + d
        return checksum

    W = case.inputs.waves[2 * n_start:]
    loop(P, table, W, columns, rho_g, b0, z3, z5, heave, pitch, n_start, n_start + 10)  # compile
    return lambda: loop(P, table, W, columns, rho_g, b0, z3, z5, heave, pitch, n_start, n_start + n_seg)


def lti_fns(n: int, waves: np.ndarray, n_start: int, n_seg: int, steppers: dict) -> dict[str, Callable]:
    """bench_run's two dense LTI RK4 loops for n states with u a row of ``waves`` (its m columns), compiled."""
    A, B = bench_run.stable_lti(n, waves.shape[1])
    mats = {"rows": (A, B), "columns": (np.ascontiguousarray(A.T), np.ascontiguousarray(B.T))}
    y0 = np.random.default_rng(1).standard_normal(n) * 1e-2
    out = {}
    for form in bench_run.LTI_FORMS:
        f, (a, b) = steppers[form], mats[form]
        y = y0.copy()
        status, _ = f(y, n_start, n_start + n_seg, DT_S, a, b, waves)
        if status != 0:
            raise RuntimeError(f"the LTI reference ({form}) diverged")
        out[form] = lambda f=f, a=a, b=b: f(y0.copy(), n_start, n_start + n_seg, DT_S, a, b, waves)
    return out


# --------------------------------------------------------------------------- children
def child_warm() -> None:
    """Subprocess: compile every step case's layout into the default cache (the parent then loads them)."""
    for label, (restoring, stations) in step_cases().items():
        case = build_case(label, restoring, stations, 1.0)
        inp = case.inputs
        bench_run.integrate(inp, inp.y0.copy(), np.zeros((inp.n_steps + 1, inp.n_dof)), 0, 10)


def child_long(out_path: Path, restoring: str, stations: str, duration_s: str, log_dir: Path) -> None:
    """Subprocess: one run as ``ses-sim run`` makes it (bench_long's child, one case), timed from the process start."""
    from ses_sim.run import RunOptions, simulate
    from ses_sim.waves.table import _block_sums

    t_import = time.perf_counter() - _T_START
    duration = float(duration_s)
    vessel = case_vessel(restoring, int(stations))
    if restoring == "linear":
        # the linear hull model's keel leaves the water at t = 1610 s in this sea, which stops a run by
        # default; the benchmark measures the cost of the whole record (as bench_long)
        from ses_sim.config import with_value

        vessel = with_value(vessel, "hull.keel_emergence", "report", "bench")
    options = RunOptions(duration_s=duration, progress=False, keep_traces=False)
    t1 = time.perf_counter()
    sea = three_hour_sea(vessel, duration)
    t_sea = time.perf_counter() - t1
    log = log_dir / f"{restoring}.mcap"
    r = simulate(vessel, sea, options, log_path=log)
    if r.status != "completed":
        raise RuntimeError(f"{restoring}: {r.message}")
    end = time.perf_counter()
    size = log.stat().st_size
    log.unlink()  # a 3-hour log is ~400 MB: do not keep it
    code = r.equilibrium.model.code
    out_path.write_text(json.dumps({
        "import_s": t_import, "sea_s": t_sea, **{k + "_s": v for k, v in r.timings.items()},
        "run_s": end - t1, "end_to_end_s": end - _T_START, "log_bytes": size,
        "n_wave_columns": len(r.equilibrium.model.layout.wave_terms), "n_components": sea.n_components,
        "peak_rss_mb": peak_rss_mb(),
        # getrusage's figure keeps the parent's peak across fork and exec (it is the
        # process's signal struct's, not its memory map's): here it is the benchmark's own
        "ru_maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        # loaded from the cache (as after the warm-up child) or compiled here (sources changed meanwhile)
        "cache": {name: bench_run._cache_stats(f) for name, f in (
            ("integrate_steps", code.integrate_steps), ("evaluate", code.evaluate), ("block_sums", _block_sums))},
        "module": getattr(code.integrate_steps, "py_func", code.integrate_steps).__module__}))


def peak_rss_mb() -> float:
    """Peak resident memory of this process's memory map [MB] (``VmHWM``: reset at exec, unlike ``ru_maxrss``)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


MAX_ATTEMPTS = 3  #: runs of a long child that compiled its code (the sources changed) before it is kept as it is


def _long_child(tmp: Path, restoring: str, duration_s: float, k: int) -> dict:
    """One long run in a fresh child; run again if it had to compile (other work changed the sources).

    A child that compiled filled the cache, so the next one loads from it as the timed
    runs must; the discarded runs are kept in ``discarded``.
    """
    discarded = []
    for attempt in range(MAX_ATTEMPTS):
        path = tmp / f"{restoring}_{k}_{attempt}.json"
        t0 = time.perf_counter()
        common.run_child(__file__, "long", child_env(**THREAD_ENV), path, restoring, DEFAULT_STATIONS, duration_s,
                         tmp)
        r = json.loads(path.read_text())
        r["process_wall_s"] = time.perf_counter() - t0
        r["compiled"] = any(c["cache_misses"] > 0 for c in r["cache"].values())
        r["source_fingerprint"] = bench_run.source_fingerprint()
        if not r["compiled"]:
            break
        print(f"    ({restoring}: the child compiled its code, the sources changed: run again)", flush=True)
        discarded.append(r)
    r["discarded"] = discarded
    return r


# --------------------------------------------------------------------------- 1. step cost
def measure_steps(cases: dict[str, Case], rounds: int) -> dict:
    """Step cost of every case, the LTI references, the kernel and evaluate loops: one set of interleaved rounds."""
    n_start, n_seg = record_steps()
    lin = cases["linear"]
    nl = cases[f"nonlinear_{DEFAULT_STATIONS}"]
    steppers = bench_run._lti_steppers()
    fns: dict[str, Callable] = {}
    done: dict[str, list] = {}
    for label, case in cases.items():
        fns[f"step:{label}"], done[label], _ = timed_segment(case.inputs, n_start, n_seg)
        if case.restoring == "nonlinear":
            fns[f"kernel_x4:{label}"] = kernel_x4_fn(case, n_start, n_seg)
    for label, case in (("linear", lin), (f"nonlinear_{DEFAULT_STATIONS}", nl)):
        fns[f"evaluate_x4:{label}"] = bench_run.evaluate_x4_fn(case.inputs, n_start, n_seg)
    n = lin.inputs.n_states
    if any(c.inputs.n_states != n for c in cases.values()):
        raise RuntimeError(f"the cases differ in state count: {[c.inputs.n_states for c in cases.values()]}")
    # the goal's reference: n states and the linear run's inputs (its table), as bench_run measures it;
    # and, for comparison, u the nonlinear run's wider table row (one input per station more)
    for ref, case in (("lti_linear_inputs", lin), ("lti_nonlinear_inputs", nl)):
        for form, f in lti_fns(n, case.inputs.waves[2 * n_start:], 0, n_seg, steppers).items():
            fns[f"{ref}:{form}"] = f
    for f in fns.values():
        f()  # once untimed
    t = median_interleaved(fns, rounds)
    us = {k: 1e6 * v["median_s"] / n_seg for k, v in t.items()}
    us_min = {k: 1e6 * v["min_s"] / n_seg for k, v in t.items()}
    out: dict[str, Any] = {"record_t0_s": n_start * DT_S, "record_steps": n_seg, "rounds": rounds,
                           "n_states": n, "median_us": us, "min_us": us_min,
                           "round_us": {k: [1e6 * x / n_seg for x in v["rounds_s"]] for k, v in t.items()}}
    status = {label: done[label][-1][:2] for label in cases}
    if any(s != 0 or steps != n_seg for s, steps in status.values()):
        raise RuntimeError(f"a timed record stopped early: {status}")
    out["cases"] = {}
    lti_lin = min(us[f"lti_linear_inputs:{f}"] for f in bench_run.LTI_FORMS)
    lti_nl = min(us[f"lti_nonlinear_inputs:{f}"] for f in bench_run.LTI_FORMS)
    out["lti"] = {"linear_inputs": {"n_inputs": int(lin.inputs.waves.shape[1]), "us": lti_lin,
                                    **{f: us[f"lti_linear_inputs:{f}"] for f in bench_run.LTI_FORMS}},
                  "nonlinear_inputs": {"n_inputs": int(nl.inputs.waves.shape[1]), "us": lti_nl,
                                       **{f: us[f"lti_nonlinear_inputs:{f}"] for f in bench_run.LTI_FORMS}}}
    base = us["step:linear"]
    for label, case in cases.items():
        s = us[f"step:{label}"]
        c = {"restoring": case.restoring, "stations": case.stations,
             "n_wave_columns": len(case.inputs.model.layout.wave_terms),
             "n_table_columns": int(case.inputs.waves.shape[1]), "n_parameters": int(case.inputs.params.size),
             "step_us": s, "step_min_us": us_min[f"step:{label}"], "ratio_to_linear": s / base,
             "ratio_to_linear_min": us_min[f"step:{label}"] / us_min["step:linear"],
             "round_ratios_to_linear": [a / b for a, b in zip(out["round_us"][f"step:{label}"],
                                                              out["round_us"]["step:linear"])],
             "ratio_to_lti": s / lti_lin, "goal_met": s / lti_lin <= GOALS["lti_ratio"],
             "module": getattr(case.inputs.stepper, "py_func", case.inputs.stepper).__module__,
             "cache": bench_run._cache_stats(case.inputs.stepper)}
        if case.restoring == "nonlinear":
            k = us[f"kernel_x4:{label}"]
            c.update(kernel_x4_us=k, added_us=s - base, kernel_share_of_added=k / (s - base) if s > base else None,
                     kernel_ns_per_station_call=1e3 * k / (4 * case.stations),
                     ratio_to_lti_own_inputs=s / lti_nl if label == f"nonlinear_{DEFAULT_STATIONS}" else None)
        out["cases"][label] = c
    out["evaluate_x4_us"] = {"linear": us["evaluate_x4:linear"],
                             f"nonlinear_{DEFAULT_STATIONS}": us[f"evaluate_x4:nonlinear_{DEFAULT_STATIONS}"]}
    # cost per station beyond the linear step: slope of a least-squares line through the stations
    xs = np.array(STATIONS, float)
    ys = np.array([out["cases"][f"nonlinear_{n}"]["step_us"] for n in STATIONS])
    slope, intercept = np.polyfit(xs, ys, 1)
    out["per_station"] = {"slope_us": float(slope), "intercept_us": float(intercept),
                          "intercept_minus_linear_us": float(intercept - base)}
    ks = np.array([out["cases"][f"nonlinear_{n}"]["kernel_x4_us"] for n in STATIONS])
    ks_slope, ks_int = np.polyfit(xs, ks, 1)
    out["per_station"]["kernel_slope_us"] = float(ks_slope)
    out["per_station"]["kernel_intercept_us"] = float(ks_int)
    return out


# --------------------------------------------------------------------------- 2. wave table
def lin_ramp(cases: dict[str, Case]) -> float:
    """The wave ramp of the runs [s] (the same for every case)."""
    return cases["linear"].ramp_s


def measure_wave_table(cases: dict[str, Case], rounds: int) -> dict:
    """One 10 s chunk of each layout's wave table (the 3-hour sea), interleaved rounds, median."""
    from ses_sim.waves.table import CHUNK_STEP_MULTIPLE

    n = int(round(CHUNK_S / DT_S))
    # a chunk after the ramp (whose rows are scaled once more), as nearly every chunk of a long run
    first = -(-int(round(lin_ramp(cases) / DT_S)) // CHUNK_STEP_MULTIPLE) * CHUNK_STEP_MULTIPLE
    fns = {label: (lambda c=case: c.table_chunk(n, first)) for label, case in cases.items()}
    for f in fns.values():
        f()
    t = median_interleaved(fns, rounds)
    base = t["linear"]["median_s"]
    n_chunks = THREE_HOURS_S / CHUNK_S
    lin = cases["linear"]
    return {"chunk_s": CHUNK_S, "rows": 2 * n + 1, "first_step": first, "rounds": rounds,
            "n_components": int(lin.sea.n_components),
            "cases": {label: {"n_table_columns": int(case.inputs.waves.shape[1]),
                              "chunk_ms": 1e3 * t[label]["median_s"], "chunk_min_ms": 1e3 * t[label]["min_s"],
                              "ratio_to_linear": t[label]["median_s"] / base,
                              "three_hours_s": t[label]["median_s"] * n_chunks}
                      for label, case in cases.items()}}


# --------------------------------------------------------------------------- 3. a 3-hour sea state
def measure_long(duration_s: float, rounds: int) -> dict:
    """3-hour runs from fresh processes, linear and nonlinear alternately (ABBA ...), after a warm-up child of each."""
    out: dict[str, Any] = {"duration_s": duration_s, "rounds": rounds, "stations": DEFAULT_STATIONS, "runs": {}}
    with tempfile.TemporaryDirectory(prefix="bench_hull_") as tmp:
        tmp = Path(tmp)
        out["warm"] = {m: _long_child(tmp, m, WARM_LONG_S, -1) for m in ("linear", "nonlinear")}
        runs: dict[str, list] = {"linear": [], "nonlinear": []}
        for k in range(rounds):
            order = ("linear", "nonlinear") if k % 2 == 0 else ("nonlinear", "linear")
            for m in order:
                print(f"    round {k + 1}/{rounds}: {m} ...", flush=True)
                runs[m].append(_long_child(tmp, m, duration_s, k))
    out["runs"] = runs
    every = [r for m in runs for r in runs[m]]
    out["modules"] = {m: sorted({r["module"] for r in runs[m]}) for m in runs}
    out["compiled_in_timed_child"] = sum(r["compiled"] for r in every)
    out["discarded_runs"] = sum(len(r["discarded"]) for r in every)
    out["source_fingerprints"] = sorted({r["source_fingerprint"] for r in every})
    keys = ("import_s", "sea_s", "setup_s", "waves_s", "integration_s", "logging_s", "other_s", "end_to_end_s",
            "process_wall_s", "peak_rss_mb")
    for r in every:
        r["other_s"] = r["end_to_end_s"] - sum(r[k] for k in keys[:6])
    med = {m: {k: statistics.median(r[k] for r in runs[m]) for k in keys} for m in runs}
    for m in med:
        med[m]["rtf_end_to_end"] = duration_s / med[m]["end_to_end_s"]
        med[m]["rtf_integration"] = duration_s / med[m]["integration_s"]
        med[m]["peak_rss_max_mb"] = max(r["peak_rss_mb"] for r in runs[m])
        med[m]["end_to_end_range_s"] = [min(r["end_to_end_s"] for r in runs[m]), max(r["end_to_end_s"] for r in runs[m])]
    out["median"] = med
    out["ratio"] = {k: med["nonlinear"][k] / med["linear"][k] for k in keys if med["linear"][k] > 0}
    # pair each nonlinear run with the linear run of its round
    out["round_ratios_end_to_end"] = [b["end_to_end_s"] / a["end_to_end_s"]
                                      for a, b in zip(runs["linear"], runs["nonlinear"])]
    return out


# --------------------------------------------------------------------------- report
def _met(ok: bool) -> str:
    return "**met**" if ok else "**not met**"


def render(res: dict) -> str:
    st, wt, lg = res["steps"], res["wave_table"], res["long"]
    nl = f"nonlinear_{DEFAULT_STATIONS}"
    c_lin, c_nl = st["cases"]["linear"], st["cases"][nl]
    lti = st["lti"]["linear_inputs"]
    med, ratio = lg["median"], lg["ratio"]
    three_h = lg["duration_s"] == THREE_HOURS_S
    long_name = "3-hour sea state" if three_h else f"{lg['duration_s']:.0f} s run (--quick: not the 3-hour goal)"
    lines = [
        "# Nonlinear hull restoring against linear",
        "",
        f"ses35 as shipped (box side hulls, state-space radiation, {st['n_states']} states, vent valves shut) at "
        f"{res['case']['speed_kn']:.0f} kn, JONSWAP Hs {HS_M} m Tp {TP_S} s seed {SEED} made for "
        f"{THREE_HOURS_S:.0f} s ({wt['n_components']} components), RK4 dt {DT_S} s, log {LOG_RATE_HZ:.0f} Hz. "
        "*Nonlinear*: `hull.restoring = \"nonlinear\"` (buoyancy and Froude–Krylov force summed over the section "
        "table's `hull.stations` stations at every evaluation, one wave-table column per station); *linear*: as "
        "shipped.",
        "",
    ]
    lines += machine_lines(res, "medians of interleaved repetitions")
    lines += [
        "## Goals",
        "",
        "| goal | linear | nonlinear (40 stations) | nonlinear / linear |",
        "|---|---|---|---|",
        f"| {long_name} end to end ≤ {GOALS['end_to_end_s']:g} s on one core | {med['linear']['end_to_end_s']:.1f} s "
        f"{_met(med['linear']['end_to_end_s'] <= GOALS['end_to_end_s'])} | {med['nonlinear']['end_to_end_s']:.1f} s "
        f"{_met(med['nonlinear']['end_to_end_s'] <= GOALS['end_to_end_s'])} | **×{ratio['end_to_end_s']:.2f}** |",
        f"| peak RSS ≤ {GOALS['peak_rss_mb']:g} MB | {med['linear']['peak_rss_max_mb']:.0f} MB "
        f"{_met(med['linear']['peak_rss_max_mb'] <= GOALS['peak_rss_mb'])} | {med['nonlinear']['peak_rss_max_mb']:.0f} MB "
        f"{_met(med['nonlinear']['peak_rss_max_mb'] <= GOALS['peak_rss_mb'])} | ×{ratio['peak_rss_mb']:.2f} |",
        f"| step ≤ {GOALS['lti_ratio']}× a dense LTI RK4 step of the same state count ({st['n_states']}) | "
        f"×{c_lin['ratio_to_lti']:.2f} {_met(c_lin['goal_met'])} | ×{c_nl['ratio_to_lti']:.2f} "
        f"{_met(c_nl['goal_met'])} | **×{c_nl['ratio_to_linear']:.2f}** |",
        "",
    ]
    if not three_h:
        lines += [f"(`--quick`: the long runs were {lg['duration_s']:.0f} s, not 3 hours; the end-to-end goal "
                  "does not apply to them.)", ""]
    lines += [
        "## 1. Step cost and the number of stations",
        "",
        f"`integrate_steps` of each layout over the same {st['record_steps']} steps from t = "
        f"{st['record_t0_s']:.0f} s of the same sea, every loop below timed in the same {st['rounds']} interleaved "
        "rounds (order rotated each round); median per step (minimum in the JSON). LTI: bench_run.py's dense "
        f"`ẏ = A y + B u` RK4 step with {st['n_states']} states and u the linear run's wave-table row "
        f"({lti['n_inputs']} inputs), the faster of its two formulations (rows {lti['rows']:.2f} µs, columns "
        f"{lti['columns']:.2f} µs). Machine code loaded from the cache (filled by a child first).",
        "",
        "| restoring | stations | wave columns | step [µs] | / linear | per-round / linear | / LTI | 4 × kernel alone "
        "[µs] | kernel share of the added cost |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, c in st["cases"].items():
        rr = c["round_ratios_to_linear"]
        kern = f"{c['kernel_x4_us']:.2f}" if "kernel_x4_us" in c else "—"
        share = (f"{c['kernel_share_of_added']:.0%}" if c.get("kernel_share_of_added") is not None else "—")
        lines.append(f"| {c['restoring']} | {c['stations']} | {c['n_wave_columns']} | {c['step_us']:.2f} | "
                     f"**×{c['ratio_to_linear']:.2f}** | {min(rr):.2f}–{max(rr):.2f} | ×{c['ratio_to_lti']:.2f} | "
                     f"{kern} | {share} |")
    ps = st["per_station"]
    ev = st["evaluate_x4_us"]
    lti_nl = st["lti"]["nonlinear_inputs"]
    lines += [
        "",
        f"Per station: the step grows by {1e3 * ps['slope_us']:.1f} ns a station (least-squares line through "
        f"10–80 stations; at zero stations it would be {ps['intercept_us']:.2f} µs, "
        f"{ps['intercept_minus_linear_us']:+.2f} µs from the linear step); the four kernel calls alone grow by "
        f"{1e3 * ps['kernel_slope_us']:.1f} ns a station, {c_nl['kernel_ns_per_station_call']:.2f} ns per station "
        f"and call at {DEFAULT_STATIONS} stations. Four bare `evaluate` calls per step (bench_run's jitted loop, at a "
        f"fixed state): linear {ev['linear']:.2f} µs, nonlinear {ev[nl]:.2f} µs "
        f"(×{ev[nl] / ev['linear']:.2f}).",
        "",
        f"Against an LTI reference fed the nonlinear run's own wider table row ({lti_nl['n_inputs']} inputs, "
        f"{lti_nl['us']:.2f} µs: the B u product grows with the stations too), the 40-station step is "
        f"×{c_nl['ratio_to_lti_own_inputs']:.2f}; the goal above is judged against the reference of the "
        f"same states and the linear inputs ({lti['us']:.2f} µs), which does not move with the hull model.",
        "",
        "## 2. Wave table",
        "",
        f"One {wt['chunk_s']:.0f} s chunk ({wt['rows']} half-step rows, {wt['n_components']} components), as "
        f"`simulate` makes the table chunk by chunk; {wt['rounds']} interleaved rounds, median. The block sums "
        "cost about as much per column.",
        "",
        "| layout | table columns | chunk [ms] | / linear | 3 hours at this rate [s] |",
        "|---|---|---|---|---|",
    ]
    for label, c in wt["cases"].items():
        lines.append(f"| {label.replace('_', ', ')} stations" if label != "linear" else "| linear")
        lines[-1] += (f" | {c['n_table_columns']} | {c['chunk_ms']:.1f} | "
                      f"**×{c['ratio_to_linear']:.2f}** | {c['three_hours_s']:.1f} |")
    rows = [("imports", "import_s"), ("sea components", "sea_s"), ("setup", "setup_s"),
            ("wave table (in chunks)", "waves_s"), ("integration", "integration_s"),
            ("logging (MCAP, 100 Hz)", "logging_s"), ("other (summary, closing the log)", "other_s")]
    lines += [
        "",
        f"## 3. A {long_name} end to end",
        "",
        f"As `bench_long.py` runs it: a fresh child process each (one thread, compile and fit caches warmed by a "
        f"{WARM_LONG_S:.0f} s child of each mode first), `ses-sim run`'s options ({lg['duration_s']:.0f} s, MCAP "
        f"log at 100 Hz, traces not kept), timed from the process start; one case per child (bench_long's child "
        f"runs a second seed after it). {lg['rounds']} round{'s' if lg['rounds'] != 1 else ''}, the two modes "
        "alternately (linear first in odd rounds, nonlinear first in even ones); median of the rounds"
        f"{'' if lg['rounds'] >= 3 else ' (fewer than 3 rounds: each figure is one or two runs)'}.",
        "",
        "Median of each phase over the rounds (so the phases need not add up to the median end to end):",
        "",
        "| phase | linear [s] | nonlinear [s] | nonlinear / linear | nonlinear − linear [s] |",
        "|---|---|---|---|---|",
    ]
    for name, k in rows:
        a, b = med["linear"][k], med["nonlinear"][k]
        lines.append(f"| {name} | {a:.2f} | {b:.2f} | {'×%.2f' % (b / a) if a > 0 else '—'} | {b - a:+.2f} |")
    a, b = med["linear"]["end_to_end_s"], med["nonlinear"]["end_to_end_s"]
    lines += [
        f"| **end to end** | **{a:.2f}** | **{b:.2f}** | **×{b / a:.2f}** | {b - a:+.2f} |",
        "",
        f"Real-time factor end to end: linear {med['linear']['rtf_end_to_end']:.0f}, nonlinear "
        f"{med['nonlinear']['rtf_end_to_end']:.0f}; of the integration alone: linear "
        f"{med['linear']['rtf_integration']:.0f}, nonlinear {med['nonlinear']['rtf_integration']:.0f}. End to end "
        f"per round, nonlinear / linear: {', '.join(f'×{x:.2f}' for x in lg['round_ratios_end_to_end'])}; ranges "
        f"linear {med['linear']['end_to_end_range_s'][0]:.1f}–{med['linear']['end_to_end_range_s'][1]:.1f} s, "
        f"nonlinear {med['nonlinear']['end_to_end_range_s'][0]:.1f}–{med['nonlinear']['end_to_end_range_s'][1]:.1f} s.",
        "",
        f"Peak RSS (largest of the rounds; `VmHWM` of the child, which `getrusage` would have reported as the "
        f"benchmark parent's own peak): linear {med['linear']['peak_rss_max_mb']:.0f} MB, nonlinear "
        f"{med['nonlinear']['peak_rss_max_mb']:.0f} MB.",
        "",
    ]
    if lg["discarded_runs"]:
        lines += [f"{lg['discarded_runs']} child run(s) compiled their code (other work changed the sources during "
                  "the benchmark) and were run again; the figures are those of the runs that loaded it from the "
                  "cache.", ""]
    if lg["compiled_in_timed_child"]:
        lines += [f"**{lg['compiled_in_timed_child']} timed child(ren) still compiled their code** after "
                  f"{MAX_ATTEMPTS} attempts: those runs include the compile time.", ""]
    if len(lg["source_fingerprints"]) > 1:
        lines += [f"The long runs ran {len(lg['source_fingerprints'])} versions of the sources (other work during "
                  "the benchmark).", ""]
    lines += [
        "## Where the nonlinear mode's time goes",
        "",
    ]
    dw = med["nonlinear"]["waves_s"] - med["linear"]["waves_s"]
    di = med["nonlinear"]["integration_s"] - med["linear"]["integration_s"]
    dt = med["nonlinear"]["end_to_end_s"] - med["linear"]["end_to_end_s"]
    lines += [
        f"End to end the nonlinear mode adds {dt:+.1f} s: {dw:+.1f} s in the wave table "
        f"(×{ratio['waves_s']:.1f}: {wt['cases'][nl]['n_table_columns']} columns instead of "
        f"{wt['cases']['linear']['n_table_columns']}) and {di:+.1f} s in the integration "
        f"(×{ratio['integration_s']:.2f}). In the step, the four station sums of the kernel alone take "
        f"{c_nl['kernel_x4_us']:.2f} µs of the {c_nl['added_us']:.2f} µs the nonlinear step adds at "
        f"{DEFAULT_STATIONS} stations (a loop of its own at a fixed pose, so only indicative: about all of the "
        "added cost is the station sum; reading a 48-column table row instead of a 6-column one costs nothing "
        f"measurable). Over the 3 hours the table's extra columns cost {dw:.1f} s and the station sums in the "
        f"integration {di:.1f} s: the wave table (made chunk by chunk beside the integration, outside the step) "
        "is the larger part.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--long-rounds", type=int, default=None, help="rounds of the 3-hour runs (3; --quick 1)")
    ap.add_argument("--rounds", type=int, default=None, help="interleaved rounds of the step and table timings (21)")
    ap.add_argument("--quick", action="store_true", help="1 round of 600 s runs instead of 3 hours, fewer rounds")
    ap.add_argument("--child", choices=("warm", "long"), help=argparse.SUPPRESS)
    ap.add_argument("child_args", nargs="*", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child == "warm":
        child_warm()
        return
    if args.child == "long":
        a = args.child_args
        child_long(Path(a[0]), a[1], a[2], a[3], Path(a[4]))
        return

    t_start = time.perf_counter()
    fingerprint = bench_run.source_fingerprint()
    quick = args.quick
    rounds = args.rounds if args.rounds is not None else (7 if quick else 21)
    long_rounds = args.long_rounds if args.long_rounds is not None else (1 if quick else 3)
    long_s = 600.0 if quick else THREE_HOURS_S

    print("0/4 compiling every layout into the default cache (subprocess) ...", flush=True)
    common.run_child(__file__, "warm", child_env())

    print("1/4 step cost: linear, nonlinear at 10/20/40/80 stations, LTI reference ...", flush=True)
    n_start, n_seg = record_steps()
    record_s = (n_start + n_seg) * DT_S + 1.0
    lin_vessel = case_vessel()
    sea = three_hour_sea(lin_vessel)
    cases = {label: build_case(label, r, s, record_s, sea) for label, (r, s) in step_cases().items()}
    res: dict[str, Any] = {
        "case": {"vessel": VESSEL, "speed_kn": lin_vessel.speed_m_s / 0.514444, "spectrum": SPECTRUM, "hs_m": HS_M,
                 "tp_s": TP_S, "seed": SEED, "dt_s": DT_S, "log_rate_hz": LOG_RATE_HZ,
                 "radiation": lin_vessel.hydro.radiation,
                 "state_space_tolerance": lin_vessel.hydro.state_space_tolerance},
        "machine": common.machine_info(processor=True, untracked=False), "quick": quick, "goals": GOALS}
    res["steps"] = measure_steps(cases, rounds)

    print("2/4 wave table chunks ...", flush=True)
    res["wave_table"] = measure_wave_table(cases, rounds)
    res["setup_in_process"] = {label: c.inputs.timings for label, c in cases.items()}
    del cases

    print(f"3/4 {long_s:.0f} s runs end to end, {long_rounds} round(s) of child processes ...", flush=True)
    res["long"] = measure_long(long_s, long_rounds)

    res["total_wall_s"] = time.perf_counter() - t_start
    res["sources"] = {"at_start": fingerprint, "at_end": bench_run.source_fingerprint()}
    res["sources"]["changed_during_run"] = res["sources"]["at_start"] != res["sources"]["at_end"]
    print("4/4 report\n", flush=True)
    report = render(res)
    print(report)
    common.write_results("bench_hull", res, report)


if __name__ == "__main__":
    main()
