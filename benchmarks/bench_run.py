"""Run-time benchmark of one ses35 run: compile time, real-time factor, where a step goes.

The case is the ses35 craft as shipped (two ride-control vent valves, held shut) at its
design speed (50 kn) in the CLI default sea (JONSWAP Hs 0.5 m, Tp 6 s, seed 1), RK4 at
dt = 0.005 s, logged at 100 Hz, with the default state-space radiation unless a section
says otherwise. The right-hand side is generated from the subsystem declarations
(:mod:`ses_sim.assembly`); ``model.code`` holds the compiled ``evaluate`` and
``integrate_steps`` of a layout. The script measures

1. numba compile time: the first ``simulate`` call in a fresh process minus a
   second identical call, in a subprocess with empty ``NUMBA_CACHE_DIR`` and
   ``SES_SIM_CACHE_DIR`` (cold cache: generation and compilation) and again in a
   subprocess reusing them (warm cache: what every later run pays);
2. the real-time factor (simulated s per wall s of integration) of whole runs with the
   state-space radiation, the direct convolution and no radiation memory;
3. the cost of one step and its parts: ``integrate_steps`` with each radiation model
   over the same record (the differences are the memory's cost), a jitted loop of
   bare right-hand sides (``model.code.evaluate`` and three ``rates`` per step), a jitted loop of the three
   ``memory_history_sum`` calls per step of the convolution, the setup phases and the
   MCAP log;
4. the speed-up against the same equations stepped without numba: a subprocess with
   ``NUMBA_DISABLE_JIT=1`` (the generated ``evaluate`` and every kernel and helper it
   calls run as plain Python) steps RK4 in a Python loop with the convolution as
   ``np.einsum``, from the same state over the same record; it must reproduce the
   numba trajectory;
5. what a 3-hour sea state costs at the steady step cost, against the goal of under
   10 s on one core;
6. the step cost against the pre-refactor code (``--baseline REV``, default 99d1b7c,
   the last commit with the hand-written ``ses_sim/rhs.py``): the commit is exported
   with ``git archive`` and the same measurement runs in child processes, alternating
   baseline and current tree (the current one as shipped, with the two shut valves'
   six states, and without valves, the baseline's state count), minimum of the rounds;
7. the step against a dense LTI RK4 step ``ẏ = A y + B u(t)`` of the same state count
   (u a row of the same wave table, four stage evaluations, rows at half steps), timed
   alternately in this process;
8. ride control on against off: the step cost ratio, timed alternately in this process.

Absolute times on this shared 2-core machine are noise; the ratios of runs made side by
side are the result. Results are printed and written to
``benchmarks/results/bench_run.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_run.py                  # about 2 minutes
    PYTHONPATH=. python benchmarks/bench_run.py --quick          # shorter records, fewer rounds
    PYTHONPATH=. python benchmarks/bench_run.py --baseline REV   # another reference commit

(Most of the time goes to fixed costs: the compile-time children and, in section 6,
the first child of each tree, which compiles its code. ``--quick`` still writes the
results files.)
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import io
import json
import shutil
import subprocess
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

# benchmarks/ is on sys.path: Python puts a script's directory there, here and in the
# --child runs. Nothing of ses_sim is imported at module level: the --child steps runs
# of section 6 import the pre-refactor tree, whose API differs.
import common
from common import best_time, best_times_interleaved, child_env, machine_lines

VESSEL = "ses35"
SPECTRUM, HS_M, TP_S, SEED = "jonswap", 0.5, 6.0, 1  # the CLI default sea
DT_S = 0.005
LOG_RATE_HZ = 100.0
THREE_HOURS_S = 10800.0
GOAL_WALL_S = 10.0  #: the project's goal for a 3-hour sea state on one core
GOAL_LTI_RATIO = 1.5  #: the issue's goal: a step at most 1.5x a dense LTI RK4 step of the same size
DEFAULT_BASELINE = "99d1b7c"  #: last commit with the hand-written right-hand side
COMPILE_PROBE_S = 10.0  #: simulated length of the calls that measure the compile time
#: simulated length of the timed records: the state-space step is ~15x cheaper than the
#: convolution's, so it gets a longer record for the same timing resolution
SEGMENT_S = {"state-space": 60.0, "convolution": 20.0, "off": 60.0}
RADIATIONS = ("state-space", "convolution", "off")


def steady_start(kernel_duration_s: float) -> int:
    """First step of the timed records: 2 s after the kernel window has filled (used for every model)."""
    return int(round((kernel_duration_s + 2.0) / DT_S))


def old_api() -> bool:
    """True if the ``ses_sim`` imported is the pre-refactor tree (hand-written ``ses_sim/rhs.py``)."""
    return importlib.util.find_spec("ses_sim.rhs") is not None


# --------------------------------------------------------------------------- helpers
def _run_child(mode: str, env: dict[str, str], *args: object) -> None:
    """Run this script in ``--child mode`` and fail loudly if the child fails."""
    common.run_child(__file__, mode, env, *args)


def case_vessel(radiation: str = "state-space", valves: bool = True, ride_control: bool = False):
    """ses35 with ``hydro.radiation`` set, and its vent valves kept or removed, ride control on or off.

    ``radiation`` "off" keeps the default model: the memory is switched off at
    :func:`build_inputs` (``memory=False``). The pre-refactor tree has no ride control:
    there ``valves`` is ignored (it never had any) and ``ride_control`` must be false.
    """
    from ses_sim.config import load_vessel

    v = load_vessel(VESSEL)
    update: dict[str, Any] = {}
    # the fit tolerance of the pre-refactor code (its default then), so that both trees fit
    # the same realisation; the default is now 0.005 (21 states at 50 kn instead of 16)
    hydro = {"state_space_tolerance": 0.01}
    if radiation != "off":
        hydro["radiation"] = radiation
    update["hydro"] = v.hydro.model_copy(update=hydro)
    if hasattr(v, "ride_control"):
        rc: dict[str, Any] = {"enabled": ride_control}
        if not valves:
            rc["valves"] = []
        update["ride_control"] = v.ride_control.model_copy(update=rc)
    elif ride_control:
        raise ValueError("this ses_sim tree has no ride control")
    return v.model_copy(update=update)


def _sea(vessel, duration_s: float):
    """The benchmark's sea at the vessel's speed, sampled for a run of ``duration_s``."""
    from ses_sim import waves
    from ses_sim.run import default_omega_max

    return waves.irregular(SPECTRUM, HS_M, TP_S, seed=SEED, duration_s=duration_s,
                           omega_max=default_omega_max(DT_S, vessel.speed_m_s), speed_m_s=vessel.speed_m_s)


def source_fingerprint() -> str:
    """Hash of the package sources (``ses_sim``, ``seals``, ``hydro``): did they change during the run?"""
    import hashlib

    h = hashlib.sha256()
    for f in sorted(p for d in ("ses_sim", "seals", "hydro") for p in (common.REPO / d).rglob("*.py")):
        h.update(str(f.relative_to(common.REPO)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _cache_stats(dispatcher) -> dict:
    """numba cache hits and misses of a dispatcher: whether its machine code was loaded or compiled here."""
    s = dispatcher.stats
    return {"cache_hits": int(sum(s.cache_hits.values())), "cache_misses": int(sum(s.cache_misses.values()))}


# --------------------------------------------------------------------------- run inputs
@dataclass
class Inputs:
    """Everything ``integrate_steps`` needs for one run, built as :func:`ses_sim.run.simulate` does.

    ``fans`` is the pre-refactor tree's packed fan table (None for the current tree,
    whose fans are parameters); ``stepper`` and ``evaluate`` are the compiled functions
    of the layout (``model.code``) or, pre-refactor, of ``ses_sim.integrator`` and
    ``ses_sim.rhs``.
    """

    radiation: str
    n_steps: int
    log_every: int
    waves: np.ndarray
    kernel: np.ndarray
    radiation_ss: np.ndarray
    params: np.ndarray
    fans: np.ndarray | None
    y0: np.ndarray
    n_dof: int
    n_out: int
    n_fixed_states: int
    state_names: tuple[str, ...]
    stepper: Callable
    evaluate: Callable
    model: Any
    timings: dict
    #: ``integrate_steps`` reads the table from row 0 at step ``n_first`` (a chunk of the
    #: run's table, as ``simulate`` passes it) instead of at step 0
    waves_from_n_first: bool = False

    @property
    def n_states(self) -> int:
        return int(self.y0.size)


def build_inputs(duration_s: float, radiation: str = "state-space", valves: bool = True,
                 ride_control: bool = False) -> Inputs:
    """Assemble a run like ``simulate`` and time each setup phase (either tree's API).

    ``radiation``: "state-space", "convolution" or "off" (no radiation memory).
    """
    from ses_sim.equilibrium import solve_equilibrium
    from ses_sim.hull import attach_hydrodynamics, load_hull_hydrodynamics
    from ses_sim.model import assemble
    from ses_sim.run import RunOptions
    from ses_sim.waves import wave_table

    old = old_api()
    t = {}
    vessel = case_vessel(radiation, valves, ride_control)
    t0 = time.perf_counter()
    sea = _sea(vessel, duration_s)
    t["sea_components_s"] = time.perf_counter() - t0
    opts = RunOptions(duration_s=duration_s, dt_s=DT_S, log_rate_hz=LOG_RATE_HZ)
    n_steps, log_every = opts.steps()
    t0 = time.perf_counter()
    eq = solve_equilibrium(assemble(vessel))
    t["equilibrium_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    hydro = load_hull_hydrodynamics(vessel, eq)
    t["hydro_file_s"] = time.perf_counter() - t0
    # the kernel (convolution) or the state-space fit is built inside
    t0 = time.perf_counter()
    model, kernel, radiation_ss, excitation = attach_hydrodynamics(eq.model, hydro, sea, DT_S,
                                                                   memory=radiation != "off")
    t["attach_hydrodynamics_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if old:
        from ses_sim import rhs
        from ses_sim.integrator import integrate_steps

        c = vessel.cushion
        table = wave_table(sea, vessel.speed_m_s, DT_S, n_steps,
                           {"cg": 0.0, "bow_seal": c.x_fwd_m, "stern_seal": c.x_aft_m},
                           (c.x_aft_m, c.x_fwd_m, c.beam_m), excitation, opts.ramp_s)
        n_dof, n_out, n_fixed = rhs.N_DOF, rhs.N_OUT, rhs.N_CRAFT_STATE
        names = ("heave", "pitch", "heave_velocity", "pitch_rate", "air_mass_cushion", "air_mass_bag")
        stepper, evaluate, fans = integrate_steps, rhs.evaluate, model.fans
        relative = False
    else:
        layout = model.layout
        table = wave_table(sea, vessel.speed_m_s, DT_S, n_steps, layout.wave_terms, excitation, opts.ramp_s)
        n_dof, n_out, n_fixed = layout.n_dof, layout.n_out, layout.n_fixed_states
        names = tuple(st.name for st in layout.states)
        stepper, evaluate, fans = model.code.integrate_steps, model.code.evaluate, None
        # the loop this tree generates says how it indexes the table
        relative = "n - n_first" in inspect.getsource(getattr(stepper, "py_func", stepper))
    t["wave_table_s"] = time.perf_counter() - t0
    t["n_wave_components"] = sea.n_components
    y0 = np.concatenate([eq.state(), np.zeros(radiation_ss.shape[0] - n_dof)])
    names = names + tuple(f"radiation_{k}" for k in range(y0.size - n_fixed))
    return Inputs(radiation, n_steps, log_every, table.columns, kernel, radiation_ss, model.params, fans, y0,
                  n_dof, n_out, n_fixed, names, stepper, evaluate, model, t, relative)


def integrate(inp: Inputs, y: np.ndarray, velocity: np.ndarray, n_first: int, n_last: int,
              log_every: int | None = None, log_end: bool = False) -> tuple[int, int, np.ndarray]:
    """One ``integrate_steps`` call on ``y`` and ``velocity`` in place: (status, steps, logged rows)."""
    every = inp.log_every if log_every is None else log_every
    rows = np.empty(((n_last - n_first) // every + 2, inp.n_out))
    waves = inp.waves[2 * n_first :] if inp.waves_from_n_first else inp.waves  # a view: no copy
    if inp.fans is None:
        status, steps, logged = inp.stepper(y, n_first, n_last, DT_S, waves, inp.kernel, velocity,
                                            inp.radiation_ss, inp.params, every, rows, log_end)
    else:  # the pre-refactor signature: the fan table after P
        status, steps, logged = inp.stepper(y, n_first, n_last, DT_S, waves, inp.kernel, velocity,
                                            inp.radiation_ss, inp.params, inp.fans, every, rows, log_end)
    return int(status), int(steps), rows[:logged]


def warm_start(inp: Inputs, n_start: int) -> tuple[np.ndarray, np.ndarray, int]:
    """State and velocity history at step ``n_start`` (the kernel window full), and the status."""
    y = inp.y0.copy()
    velocity = np.zeros((inp.n_steps + 1, inp.n_dof))
    status, _, _ = integrate(inp, y, velocity, 0, n_start)
    return y, velocity, status


def timed_segment(inp: Inputs, n_start: int, n_seg: int) -> tuple[Callable[[], None], list, np.ndarray]:
    """A call that integrates steps ``n_start .. n_start + n_seg`` from the warm state, its log, the start state.

    Every call starts from the same state. The velocity history is shared between the
    calls: a call only rewrites rows after ``n_start`` with the same values before
    reading them, so no copy (outside the timed code) is needed. The list collects
    ``(status, steps, final state)`` of each call.
    """
    y_start, velocity, status = warm_start(inp, n_start)
    if status != 0:
        raise RuntimeError(f"the run stopped before the timed segment (status {status})")
    done: list = []

    def run() -> None:
        y = y_start.copy()
        status, steps, _ = integrate(inp, y, velocity, n_start, n_start + n_seg)
        done.append((status, steps, y))

    return run, done, y_start


def steady_step_us(inp: Inputs, n_start: int, n_seg: int, repeats: int) -> tuple[float, int]:
    """µs per ``integrate_steps`` step over ``n_start .. n_start + n_seg`` (best of ``repeats``), and the status.

    A run that stops inside the segment (status not 0) is timed over the steps it made.
    """
    run, done, _ = timed_segment(inp, n_start, n_seg)
    wall = best_time(run, repeats)
    status, steps, _ = done[-1]
    return 1e6 * wall / max(steps, 1), status


def _n_seg(radiation: str, quick: bool = False) -> int:
    return int(round(SEGMENT_S[radiation] * (0.5 if quick else 1.0) / DT_S))


def _record_s(n_start: int, quick: bool = False) -> float:
    """Simulated length a run's inputs must cover for every timed record."""
    return n_start * DT_S + max(SEGMENT_S.values()) * (0.5 if quick else 1.0) + 1.0


# --------------------------------------------------------------------------- 0. warm the cache
def child_warm() -> None:
    """Subprocess: compile the layouts the main process uses into the default cache.

    The main process then loads machine code from the cache, as every run after the
    first does, instead of timing code compiled in the process.
    """
    for valves in (True, False):
        inp = build_inputs(1.0, "state-space", valves=valves)
        integrate(inp, inp.y0.copy(), np.zeros((inp.n_steps + 1, inp.n_dof)), 0, 0)


# --------------------------------------------------------------------------- 1. compile time
def child_compile(out_path: Path) -> None:
    """Subprocess: import, two identical short ``simulate`` calls, then the steady step cost.

    The step cost is measured here too because it depends on where the machine code
    came from: compiled in this process (cold cache) or loaded from the cache.
    """
    t0 = time.perf_counter()
    from ses_sim.run import RunOptions, simulate

    t_import = time.perf_counter() - t0
    vessel = case_vessel()
    sea = _sea(vessel, COMPILE_PROBE_S)
    calls = []
    for _ in range(2):
        t0 = time.perf_counter()
        r = simulate(vessel, sea, RunOptions(duration_s=COMPILE_PROBE_S, progress=False), log_path=None)
        calls.append({"wall_s": time.perf_counter() - t0, **r.timings})
    n_start = steady_start(vessel.hydro.kernel_duration_s)
    inp = build_inputs(_record_s(n_start), "state-space")
    step_us, _ = steady_step_us(inp, n_start, _n_seg("state-space"), repeats=5)
    out_path.write_text(json.dumps({"import_s": t_import, "first": calls[0], "second": calls[1],
                                    "step_us": step_us, "cache": _cache_stats(inp.stepper)}))


def measure_compile() -> dict:
    """Cold-cache and warm-cache first-call costs, each from a fresh subprocess."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="bench_numba_cache_") as cache:
        # same cache directories twice: the first process fills them, the second loads them
        env = child_env(NUMBA_CACHE_DIR=str(Path(cache) / "numba"), SES_SIM_CACHE_DIR=str(Path(cache) / "ses"))
        for label in ("cold_cache", "warm_cache"):
            path = Path(cache) / f"{label}.json"
            _run_child("compile", env, path)
            r = json.loads(path.read_text())
            first, second = r["first"], r["second"]
            out[label] = {
                "import_s": r["import_s"],
                "first_call_s": first["wall_s"],
                "second_call_s": second["wall_s"],
                "first_minus_second_s": first["wall_s"] - second["wall_s"],
                # setup generates and compiles the layout's module (the equilibrium
                # solver calls its evaluate; simulate calls integrate_steps for zero
                # steps) and the wave table's phasor sums
                "setup_first_minus_second_s": first["setup"] - second["setup"],
                "integration_first_minus_second_s": first["integration"] - second["integration"],
                # the wave table made chunk by chunk as the run goes, where simulate times it apart
                "waves_first_minus_second_s": (first["waves"] - second["waves"]) if "waves" in first else None,
                "step_us": r["step_us"],
                "stepper_cache": r["cache"],
            }
    out["compile_only_s"] = out["cold_cache"]["first_minus_second_s"] - out["warm_cache"]["first_minus_second_s"]
    return out


# --------------------------------------------------------------------------- 2. real-time factor
def measure_rtf(duration_s: float, radiation: str, repeats: int) -> dict:
    """RTF of whole ``simulate`` runs (best of ``repeats``), or where the run diverged."""
    from ses_sim.run import RunOptions, simulate

    vessel = case_vessel(radiation)
    sea = _sea(vessel, duration_s)
    opts = RunOptions(duration_s=duration_s, dt_s=DT_S, log_rate_hz=LOG_RATE_HZ,
                      radiation_memory=radiation != "off", progress=False)
    best = None
    for _ in range(repeats):
        r = simulate(vessel, sea, opts, log_path=None)
        if r.status != "completed":
            return {"duration_s": duration_s, "radiation": radiation, "diverged": f"{r.status}: {r.message}"}
        if best is None or r.timings["integration"] < best["integration"]:
            best = r.timings
    return {"duration_s": duration_s, "radiation": radiation, "diverged": None,
            "setup_s": best["setup"], "integration_s": best["integration"],
            "rtf": duration_s / best["integration"]}


# --------------------------------------------------------------------------- 3. step cost
def _evaluate_loop(inp: Inputs):
    """A jitted loop of the four right-hand-side calls of each RK4 step, without the Runge–Kutta algebra.

    Compiled in the calling process (not cached), for either tree's signature.
    """
    from numba import njit

    evaluate = inp.evaluate
    if inp.fans is not None:
        from ses_sim.rhs import N_SCRATCH

        @njit(error_model="numpy")
        def loop_old(y, waves, n_first, n_last, dt, ss, P, fans, n_out, n_dof):
            dy = np.empty(y.size)
            o = np.empty(n_out)
            mem = np.zeros(n_dof)
            scratch = np.zeros(N_SCRATCH)
            checksum = 0.0  # returned, so that no call can be optimised away
            for n in range(n_first, n_last):
                evaluate(y, waves[2 * n], mem, 0.0, ss, P, fans, scratch, dy, o)
                checksum += dy[2]
                evaluate(y, waves[2 * n + 1], mem, 0.25 * dt, ss, P, fans, scratch, dy, o)
                checksum += dy[2]
                evaluate(y, waves[2 * n + 1], mem, 0.25 * dt, ss, P, fans, scratch, dy, o)
                checksum += dy[2]
                evaluate(y, waves[2 * n + 2], mem, 0.5 * dt, ss, P, fans, scratch, dy, o)
                checksum += dy[2]
            return checksum

        return lambda inp, y, n0, n1: loop_old(y, inp.waves, n0, n1, DT_S, inp.radiation_ss, inp.params,
                                               inp.fans, inp.n_out, inp.n_dof)

    # as in the step: the first stage makes the output row, the three others only the rates
    rates = inp.model.code.rates

    @njit(error_model="numpy")
    def loop(y, waves, n_first, n_last, dt, ss, P, n_out, n_dof):
        dy = np.empty(y.size)
        o = np.empty(n_out)
        mem = np.zeros(n_dof)
        checksum = 0.0
        for n in range(n_first, n_last):
            evaluate(y, waves[2 * n], mem, 0.0, ss, P, dy, o)
            checksum += dy[2]
            rates(y, waves[2 * n + 1], mem, 0.25 * dt, ss, P, dy)
            checksum += dy[2]
            rates(y, waves[2 * n + 1], mem, 0.25 * dt, ss, P, dy)
            checksum += dy[2]
            rates(y, waves[2 * n + 2], mem, 0.5 * dt, ss, P, dy)
            checksum += dy[2]
        return checksum

    return lambda inp, y, n0, n1: loop(y, inp.waves, n0, n1, DT_S, inp.radiation_ss, inp.params,
                                       inp.n_out, inp.n_dof)


def evaluate_x4_fn(inp: Inputs, n_start: int, n_seg: int) -> Callable[[], float]:
    """A call of the four bare right-hand sides of each step over ``n_seg`` steps at the warm state (compiled, warmed)."""
    loop = _evaluate_loop(inp)
    y, _, _ = warm_start(inp, n_start)
    loop(inp, y, n_start, n_start + 10)
    return lambda: loop(inp, y, n_start, n_start + n_seg)


def evaluate_x4_us(inp: Inputs, n_start: int, n_seg: int, repeats: int) -> float:
    """µs per step of the four bare right-hand sides at the warm state (jitted loop compiled here)."""
    return 1e6 * best_time(evaluate_x4_fn(inp, n_start, n_seg), repeats) / n_seg


def _history_loop():
    from numba import njit

    from ses_sim.integrator import memory_history_sum

    @njit(error_model="numpy")
    def history_loop(kernel, velocity, n_first, n_last, dt):
        """The three ``memory_history_sum`` calls of each RK4 step, as ``integrate_steps`` makes them."""
        n_dof = velocity.shape[1]
        s0 = np.empty(n_dof)
        s_half = np.empty(n_dof)
        s1 = np.empty(n_dof)
        checksum = 0.0
        for n in range(n_first, n_last):
            memory_history_sum(kernel, velocity, n, 0, dt, s0)
            memory_history_sum(kernel, velocity, n, 1, dt, s_half)
            memory_history_sum(kernel, velocity, n, 2, dt, s1)
            checksum += s0[0] + s_half[0] + s1[0]
        return checksum

    return history_loop


def measure_step_cost(inputs: dict[str, Inputs], n_start: int, repeats: int, quick: bool) -> dict:
    """Per-step cost [µs] of the parts of a step, each model over its record from ``n_start``."""
    conv = inputs["convolution"]
    out = {"segment_t0_s": n_start * DT_S,
           "segment_steps": {r: _n_seg(r, quick) for r in RADIATIONS},
           "kernel_lags": int(conv.kernel.shape[0]),
           "history_terms_per_step": 3 * ((conv.kernel.shape[0] - 1) // 2 + 1),
           "n_states": {r: inputs[r].n_states for r in RADIATIONS},
           "n_radiation_states": inputs["state-space"].n_states - inputs["state-space"].n_fixed_states,
           "n_fixed_states": inputs["state-space"].n_fixed_states,
           "n_out": inputs["state-space"].n_out,
           "cache": _cache_stats(inputs["state-space"].stepper)}
    # every part is timed in the same rounds (interleaved), so that a spell of load on
    # the machine does not fall on one part only
    fns, done = {}, {}
    for r in RADIATIONS:
        fns[r], done[r], _ = timed_segment(inputs[r], n_start, _n_seg(r, quick))
    fns["evaluate_x4"] = evaluate_x4_fn(inputs["state-space"], n_start, _n_seg("state-space", quick))
    fns["evaluate_x4_off"] = evaluate_x4_fn(inputs["off"], n_start, _n_seg("off", quick))
    # the history sums at step n read velocity rows up to n: integrate the segment
    # first so that the rows after the warm start are filled
    n_conv = _n_seg("convolution", quick)
    y, velocity, _ = warm_start(conv, n_start)
    integrate(conv, y, velocity, n_start, n_start + n_conv)
    history_loop = _history_loop()
    history_loop(conv.kernel, velocity, n_start, n_start + 10, DT_S)
    fns["history_sums_x3"] = lambda: history_loop(conv.kernel, velocity, n_start, n_start + n_conv, DT_S)
    for fn in fns.values():
        fn()  # once untimed
    best = best_times_interleaved(fns, 2 * repeats + 1)
    for r in RADIATIONS:
        status, steps, _ = done[r][-1]
        out[f"{r}_us"], out[f"{r}_status"] = 1e6 * best[r] / max(steps, 1), status
    out["evaluate_x4_us"] = 1e6 * best["evaluate_x4"] / _n_seg("state-space", quick)
    out["evaluate_x4_off_us"] = 1e6 * best["evaluate_x4_off"] / _n_seg("off", quick)
    out["history_sums_x3_us"] = 1e6 * best["history_sums_x3"] / n_conv
    ss = inputs["state-space"].radiation_ss
    out["radiation_ss_shape"] = list(ss.shape)
    out["radiation_ss_nonzeros"] = int(np.count_nonzero(ss))

    out["convolution_memory_us"] = out["convolution_us"] - out["off_us"]
    out["state_space_memory_us"] = out["state-space_us"] - out["off_us"]
    out["rk4_bookkeeping_us"] = out["state-space_us"] - out["evaluate_x4_us"]
    out["ns_per_history_term"] = 1e3 * out["convolution_memory_us"] / out["history_terms_per_step"]
    return out


def child_setup(out_path: Path, duration_s: str, repeats: str) -> None:
    """Subprocess: the setup phases of a fresh process's first run, then of repeated ones (best of)."""
    duration, reps = float(duration_s), int(repeats)
    first = build_inputs(duration, "state-space").timings
    best: dict = {}
    for _ in range(reps):
        for k, v in build_inputs(duration, "state-space").timings.items():
            best[k] = v if k not in best else min(best[k], v)
    kernel = min(build_inputs(duration, "convolution").timings["attach_hydrodynamics_s"] for _ in range(reps))
    out_path.write_text(json.dumps({"first": first, "repeat": best, "kernel_build_s": kernel}))


def measure_setup(duration_s: float, repeats: int) -> dict:
    """Setup phases of a run of ``duration_s`` for the state-space default, in a fresh subprocess.

    The first build in a process pays for reading the hydro file and fitting the
    state-space model (and loading the machine code); a process may keep those for
    its later runs, so the repeated builds are reported apart.
    """
    with tempfile.TemporaryDirectory(prefix="bench_setup_") as tmp:
        path = Path(tmp) / "setup.json"
        _run_child("setup", child_env(), path, duration_s, repeats)
        r = json.loads(path.read_text())
    return {"duration_s": duration_s, **r["repeat"], "first": r["first"], "kernel_build_s": r["kernel_build_s"],
            "n_wave_components": r["first"]["n_wave_components"]}


def measure_logging(duration_s: float) -> dict:
    """One run with an MCAP log file against one without."""
    from ses_sim.run import RunOptions, simulate

    vessel = case_vessel()
    sea = _sea(vessel, duration_s)
    opts = RunOptions(duration_s=duration_s, dt_s=DT_S, log_rate_hz=LOG_RATE_HZ, progress=False)
    with tempfile.TemporaryDirectory(prefix="bench_log_") as tmp:
        path = Path(tmp) / "run.mcap"
        t0 = time.perf_counter()
        with_log = simulate(vessel, sea, opts, log_path=path)
        wall_log = time.perf_counter() - t0
        size = path.stat().st_size
    t0 = time.perf_counter()
    without = simulate(vessel, sea, opts, log_path=None)
    wall_none = time.perf_counter() - t0
    n_steps, log_every = opts.steps()
    n_samples = n_steps // log_every + 1
    return {"duration_s": duration_s, "samples": n_samples, "file_bytes": size,
            "log_write_s": with_log.timings["logging"], "no_log_logging_s": without.timings["logging"],
            "wall_with_log_s": wall_log, "wall_without_log_s": wall_none,
            "us_per_sample": 1e6 * with_log.timings["logging"] / n_samples}


# --------------------------------------------------------------------------- 4. NumPy baseline
def child_numpy(in_path: Path, out_path: Path) -> None:
    """Subprocess under ``NUMBA_DISABLE_JIT=1``: RK4 in a Python loop, convolution in NumPy.

    The stages, weights and operation order follow ``integrate_steps`` and
    ``memory_history_sum``, so the trajectory must agree with numba's to rounding.
    """
    from ses_sim import plenum
    from ses_sim.model import assemble

    model = assemble(case_vessel("convolution"))
    code, layout = model.code, model.layout
    kernels = [st.kernel for sub in layout.subsystems for st in sub.stages()]
    jitted = [f for f in (code.evaluate, code.integrate_steps, plenum.fan_flow, plenum.orifice_flow,
                          plenum.excess_pressure, *kernels) if hasattr(f, "py_func")]
    if jitted:
        raise RuntimeError(f"NUMBA_DISABLE_JIT did not take effect: {jitted}")
    d = np.load(in_path)
    y, velocity, W, K, P = d["y"].copy(), d["velocity"].copy(), d["waves"], d["kernel"], d["params"]
    n_start, n_seg, dt = int(d["n_start"]), int(d["n_seg"]), float(d["dt"])
    n_lag = K.shape[0]
    dof = [layout.state(s) for s in layout.dof_velocity_states]
    i_heave = layout.state("heave")

    def history_sum(n: int, q: int) -> np.ndarray:
        """``memory_history_sum`` over the window as one einsum.

        The trapezoid weights go onto the velocities first: a two-operand einsum is
        about 4× faster than the three-operand one, so the baseline is not slowed by
        a poor NumPy formulation.
        """
        j_first = max(0, n - (n_lag - 1 - q) // 2)
        m = n - j_first + 1
        w = np.full(m, dt)
        w[0] = 0.5 * dt if m > 1 else 0.0
        w[-1] = w[0] + 0.25 * q * dt  # j = n: end of the last whole interval, plus the partial one
        wv = velocity[j_first : n + 1] * w[:, None]
        lags = K[q : q + 2 * (n - j_first) + 1 : 2][::-1]  # K at lag 2(n − j) + q, j ascending
        return np.einsum("jik,jk->i", lags, wv)

    o = np.empty(layout.n_out)
    k1, k2, k3, k4 = (np.empty(y.size) for _ in range(4))
    no_ss = np.zeros((layout.n_dof, layout.n_dof))
    evaluate = code.evaluate
    heave = np.empty(n_seg + 1)
    t_conv = 0.0
    t0 = time.perf_counter()
    for n in range(n_start, n_start + n_seg):
        heave[n - n_start] = y[i_heave]
        tc = time.perf_counter()
        s0, s_half, s1 = history_sum(n, 0), history_sum(n, 1), history_sum(n, 2)
        t_conv += time.perf_counter() - tc
        evaluate(y, W[2 * n], s0, 0.0, no_ss, P, k1, o)
        evaluate(y + 0.5 * dt * k1, W[2 * n + 1], s_half, 0.25 * dt, no_ss, P, k2, o)
        evaluate(y + 0.5 * dt * k2, W[2 * n + 1], s_half, 0.25 * dt, no_ss, P, k3, o)
        evaluate(y + dt * k3, W[2 * n + 2], s1, 0.5 * dt, no_ss, P, k4, o)
        y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        velocity[n + 1] = y[dof]
        if not np.all(np.isfinite(y)):
            raise RuntimeError(f"baseline state not finite at step {n}")
    wall = time.perf_counter() - t0
    heave[n_seg] = y[i_heave]
    np.savez(out_path, heave=heave, y=y, wall_s=wall, convolution_s=t_conv)


def measure_numpy(inp: Inputs, n_start: int, n_seg: int, repeats: int) -> dict:
    """NumPy-baseline per-step cost against numba's on the same record, and the trajectory check."""
    i_heave = inp.model.layout.out("heave")
    y_start, vel_start, status = warm_start(inp, n_start)
    if status != 0:
        raise RuntimeError(f"the run stopped before the NumPy record (status {status})")
    n_end = n_start + n_seg
    # numba reference: heave at every step start and the final state, same record and state
    y_ref = y_start.copy()
    _, _, rows = integrate(inp, y_ref, vel_start.copy(), n_start, n_end, log_every=1, log_end=True)
    ref_heave = rows[:, i_heave]
    wall_numba = best_time(lambda: integrate(inp, y_start.copy(), vel_start.copy(), n_start, n_end), repeats)

    with tempfile.TemporaryDirectory(prefix="bench_numpy_") as tmp:
        src, dst = Path(tmp) / "in.npz", Path(tmp) / "out.npz"
        np.savez(src, y=y_start, velocity=vel_start[: n_end + 1], waves=inp.waves[: 2 * n_end + 1],
                 kernel=inp.kernel, params=inp.params, n_start=n_start, n_seg=n_seg, dt=DT_S)
        _run_child("numpy", child_env(NUMBA_DISABLE_JIT="1"), src, dst)
        r = np.load(dst)
        base_heave, base_y = r["heave"], r["y"]
        base_wall, base_conv = float(r["wall_s"]), float(r["convolution_s"])
    numba_us = 1e6 * wall_numba / n_seg
    base_us = 1e6 * base_wall / n_seg
    return {"record_t0_s": n_start * DT_S, "record_s": n_seg * DT_S, "steps": n_seg,
            "numba_us_per_step": numba_us, "numpy_us_per_step": base_us,
            "numpy_convolution_us_per_step": 1e6 * base_conv / n_seg,
            "numpy_rest_us_per_step": 1e6 * (base_wall - base_conv) / n_seg,
            "speedup": base_us / numba_us,
            "max_abs_heave_diff_m": float(np.max(np.abs(base_heave - ref_heave))),
            # every state at the end, each relative to its own size (air masses are ~1e3 kg)
            "final_state_max_rel_diff": float(np.max(np.abs(base_y - y_ref) / np.maximum(np.abs(y_ref), 1e-12)))}


# --------------------------------------------------------------------------- 6. pre-refactor code
def child_steps(out_path: Path, valves_flag: str, quick_flag: str) -> None:
    """Subprocess of section 6, run on either tree: the steady step cost of each radiation model.

    Works with the pre-refactor API (``ses_sim.rhs``, fans packed apart) and the
    current one (``model.code``); ``valves_flag`` "no_valves" removes the vent valves
    (the current tree only: the old one has none).
    """
    import sys

    quick = quick_flag == "quick"
    old = old_api()
    res: dict[str, Any] = {"old_api": old, "cases": {}}
    kernel_s = case_vessel().hydro.kernel_duration_s
    n_start = steady_start(kernel_s)
    valves = valves_flag == "valves"
    # a state-space record takes ~20 ms: many repeats are cheap and steady the minimum
    for radiation, repeats in (("state-space", 15), ("convolution", 3)):
        inp = build_inputs(_record_s(n_start, quick), radiation, valves=valves)
        n_seg = _n_seg(radiation, quick)
        run, done, _ = timed_segment(inp, n_start, n_seg)
        run()  # once untimed: first-call costs (and a compile) stay out of the figure
        wall = best_time(run, repeats)
        status, steps, y_end = done[-1]
        case = {"us_per_step": 1e6 * wall / max(steps, 1), "status": status, "steps": steps,
                "n_states": inp.n_states, "n_fixed_states": inp.n_fixed_states,
                "state_names": list(inp.state_names), "y_end": y_end.tolist(),
                "cache": _cache_stats(inp.stepper),
                "module": getattr(inp.stepper, "py_func", inp.stepper).__module__}
        if radiation == "state-space":
            case["evaluate_x4_us"] = evaluate_x4_us(inp, n_start, n_seg, repeats)
        res["cases"][radiation] = case
    # where the packages came from (the parent checks they are the tree it meant)
    res["files"] = {name: getattr(sys.modules[name], "__file__", None)
                    for name in ("ses_sim", "seals", "hydro", "ses_sim.seals", "ses_sim.hydro")
                    if name in sys.modules}
    out_path.write_text(json.dumps(res))


def _export_tree(rev: str, dest: Path) -> str:
    """``git archive rev`` unpacked into ``dest``; returns the full commit hash."""
    commit = subprocess.run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=common.REPO,
                            capture_output=True, text=True, check=True).stdout.strip()
    tar = subprocess.run(["git", "archive", "--format=tar", commit], cwd=common.REPO,
                         capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(tar), mode="r:") as tf:
        tf.extractall(dest, filter="data")
    return commit


VARIANTS = ("baseline", "current_valves", "current_no_valves")


def measure_pre_refactor(rev: str, rounds: int, quick: bool) -> dict:
    """Steady step cost of the baseline tree against the current one, in alternating child processes.

    Each variant first runs once untimed in a child (it fills that tree's cache), then
    ``rounds`` rounds run baseline, current with valves, current without valves back to
    back; the minimum over the rounds is quoted. Every child loads its machine code
    from the cache, as a run after the first does.
    """
    if shutil.which("git") is None:
        return {"skipped": "git is not on PATH: the baseline tree cannot be exported"}
    if not (common.REPO / ".git").exists():
        return {"skipped": f"{common.REPO} is not a git checkout: the baseline tree cannot be exported"}
    out: dict[str, Any] = {"baseline_rev": rev, "rounds": rounds}
    with tempfile.TemporaryDirectory(prefix="bench_baseline_") as tmp:
        tree = Path(tmp) / "tree"
        tree.mkdir()
        try:
            out["baseline_commit"] = _export_tree(rev, tree)
        except subprocess.CalledProcessError as err:
            msg = (err.stderr.decode() if isinstance(err.stderr, bytes) else err.stderr or "").strip()
            return {"skipped": f"git could not export {rev!r}: {msg.splitlines()[0] if msg else err}"}
        base_env = child_env(NUMBA_CACHE_DIR=str(Path(tmp) / "numba_baseline"))
        base_env["PYTHONPATH"] = str(tree)  # the exported tree only, never the working tree
        cur_env = child_env(NUMBA_CACHE_DIR=str(Path(tmp) / "numba_current"),
                            SES_SIM_CACHE_DIR=str(Path(tmp) / "ses_current"))
        setup = {"baseline": (base_env, "valves"), "current_valves": (cur_env, "valves"),
                 "current_no_valves": (cur_env, "no_valves")}

        def child(variant: str, k: int) -> dict:
            env, flag = setup[variant]
            path = Path(tmp) / f"{variant}_{k}.json"
            _run_child("steps", env, path, flag, "quick" if quick else "full")
            r = json.loads(path.read_text())
            root = tree if variant == "baseline" else common.REPO
            for name, f in r["files"].items():
                if f is not None and not Path(f).resolve().is_relative_to(root.resolve()):
                    raise RuntimeError(f"{variant}: the child imported {name} from {f}, not from {root}")
            if r["old_api"] != (variant == "baseline"):
                raise RuntimeError(f"{variant}: the child saw the {'old' if r['old_api'] else 'new'} API")
            return r

        warm = {v: child(v, -1) for v in VARIANTS}
        runs: dict[str, list] = {v: [] for v in VARIANTS}
        for k in range(rounds):
            for v in VARIANTS:
                runs[v].append(child(v, k))

    models = ("state-space", "convolution")
    out["first_child_us"] = {v: {m: warm[v]["cases"][m]["us_per_step"] for m in models} for v in VARIANTS}
    out["first_child_cache"] = {v: warm[v]["cases"]["state-space"]["cache"] for v in VARIANTS}
    out["cache"] = {v: [r["cases"]["state-space"]["cache"] for r in runs[v]] for v in VARIANTS}
    out["modules"] = {v: sorted({r["cases"][m]["module"] for r in runs[v] + [warm[v]] for m in models})
                      for v in VARIANTS}
    out["n_states"] = {v: {m: runs[v][0]["cases"][m]["n_states"] for m in models} for v in VARIANTS}
    out["us_per_round"] = {v: {m: [r["cases"][m]["us_per_step"] for r in runs[v]] for m in models}
                           for v in VARIANTS}
    out["evaluate_x4_per_round"] = {v: [r["cases"]["state-space"]["evaluate_x4_us"] for r in runs[v]]
                                    for v in VARIANTS}
    out["us"] = {v: {m: min(out["us_per_round"][v][m]) for m in models} for v in VARIANTS}
    out["evaluate_x4_us"] = {v: min(out["evaluate_x4_per_round"][v]) for v in VARIANTS}
    out["status"] = {v: sorted({r["cases"][m]["status"] for r in runs[v] for m in models}) for v in VARIANTS}
    out["ratio"], out["round_ratios"] = {}, {}
    for v in ("current_valves", "current_no_valves"):
        out["ratio"][v] = {m: out["us"][v][m] / out["us"]["baseline"][m] for m in models}
        out["ratio"][v]["evaluate_x4"] = out["evaluate_x4_us"][v] / out["evaluate_x4_us"]["baseline"]
        # ratio of the two children of each round: their spread shows the noise
        out["round_ratios"][v] = {m: [a / b for a, b in zip(out["us_per_round"][v][m],
                                                            out["us_per_round"]["baseline"][m])]
                                  for m in models}

    # same physics: the valve-less current run must end where the baseline ends; with
    # the shut valves, the states the baseline has must too (valves shut = valve-less)
    def final(variant: str, model: str) -> np.ndarray:
        c = runs[variant][0]["cases"][model]
        keep = [i for i, n in enumerate(c["state_names"]) if not n.startswith("vent_valve")]
        return np.asarray(c["y_end"])[keep]

    out["final_state_max_rel_diff"] = {}
    for v in ("current_valves", "current_no_valves"):
        out["final_state_max_rel_diff"][v] = {}
        for m in models:
            a, b = final(v, m), final("baseline", m)
            out["final_state_max_rel_diff"][v][m] = (
                float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12))) if a.shape == b.shape else None)
    return out


# --------------------------------------------------------------------------- 7. dense LTI RK4
def stable_lti(n: int, m: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A dense, stable random ``A`` (n × n) and ``B`` (n × m).

    ``A = ω M − (ω ρ(M) + α) I`` with M Gaussian: the eigenvalues lie in a disc of
    radius ω ρ(M) about −(ω ρ(M) + α), so every real part is at most −α; with ω = 20
    rad/s, α = 1 /s every |λ dt| is below 0.25 at dt = 0.005 s (RK4 stable).
    """
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n)) / np.sqrt(n)
    rho = float(np.max(np.abs(np.linalg.eigvals(M))))
    omega, alpha = 20.0, 1.0
    A = omega * M - (omega * rho + alpha) * np.eye(n)
    if np.max(np.linalg.eigvals(A).real) >= 0.0:
        raise RuntimeError("the random LTI system is not stable")
    B = rng.standard_normal((n, m))
    return np.ascontiguousarray(A), np.ascontiguousarray(B)


def _lti_steppers() -> dict[str, Callable]:
    """Two jitted RK4 loops of ẏ = A y + B u(t), differing only in how ``A y + B u`` is formed.

    * "rows": one dot product per row of A (and B), the loop order of the state-space
      radiation kernel (:func:`ses_sim.subsystems.radiation.radiation_force`); under
      numba's strict floating point a reduction is not vectorised;
    * "columns": the same sums in the same order, accumulated column by column
      (``dy += A[:, j] y[j]``) from A and B stored transposed, so that the inner loop
      runs over independent rows and vectorises. Both give bit-identical results.
    """
    from numba import njit

    @njit(error_model="numpy")
    def rhs_rows(y, u, A, B, dy):
        n, m = B.shape
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * y[j]
            for k in range(m):
                acc += B[i, k] * u[k]
            dy[i] = acc

    @njit(error_model="numpy")
    def rhs_columns(y, u, At, Bt, dy):
        m, n = Bt.shape
        for i in range(n):
            dy[i] = 0.0
        for j in range(n):
            yj = y[j]
            for i in range(n):
                dy[i] += At[j, i] * yj
        for k in range(m):
            uk = u[k]
            for i in range(n):
                dy[i] += Bt[k, i] * uk

    def make(rhs):
        @njit(error_model="numpy")
        def lti_steps(y, n_first, n_last, dt, A, B, U):
            """RK4 of ẏ = A y + B u(t) with u at the half-step rows of ``U``, as ``integrate_steps`` steps."""
            n = y.shape[0]
            k1 = np.empty(n)
            k2 = np.empty(n)
            k3 = np.empty(n)
            k4 = np.empty(n)
            ys = np.empty(n)
            for step in range(n_first, n_last):
                rhs(y, U[2 * step], A, B, k1)
                for i in range(n):
                    ys[i] = y[i] + 0.5 * dt * k1[i]
                rhs(ys, U[2 * step + 1], A, B, k2)
                for i in range(n):
                    ys[i] = y[i] + 0.5 * dt * k2[i]
                rhs(ys, U[2 * step + 1], A, B, k3)
                for i in range(n):
                    ys[i] = y[i] + dt * k3[i]
                rhs(ys, U[2 * step + 2], A, B, k4)
                for i in range(n):
                    y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                for i in range(n):
                    if not np.isfinite(y[i]):
                        return 1, step + 1 - n_first
            return 0, n_last - n_first

        return lti_steps

    return {"rows": make(rhs_rows), "columns": make(rhs_columns)}


LTI_FORMS = ("rows", "columns")


def measure_lti(cases: dict[str, Inputs], n_start: int, n_seg: int, repeats: int) -> dict:
    """ses35 step (state-space) against dense LTI RK4 steps of its state count, all timed alternately.

    The goal is judged against the faster of the two LTI formulations.
    """
    steppers = _lti_steppers()
    out: dict[str, Any] = {"segment_steps": n_seg, "repeats": repeats}
    fns: dict[str, Callable[[], None]] = {}
    for label, inp in cases.items():
        n, m = inp.n_states, inp.waves.shape[1]
        A, B = stable_lti(n, m)
        mats = {"rows": (A, B), "columns": (np.ascontiguousarray(A.T), np.ascontiguousarray(B.T))}
        y0 = np.random.default_rng(1).standard_normal(n) * 1e-2
        ends = {}
        for form in LTI_FORMS:
            f, (a, b) = steppers[form], mats[form]
            f(y0.copy(), 0, 10, DT_S, a, b, inp.waves)  # compile
            y = y0.copy()
            status, _ = f(y, n_start, n_start + n_seg, DT_S, a, b, inp.waves)
            if status != 0:
                raise RuntimeError(f"the LTI reference ({form}) diverged")
            ends[form] = y
            fns[f"{label}_lti_{form}"] = lambda f=f, a=a, b=b, y0=y0, W=inp.waves: f(
                y0.copy(), n_start, n_start + n_seg, DT_S, a, b, W)
        run, done, _ = timed_segment(inp, n_start, n_seg)
        fns[f"{label}_ses35"] = run
        out[label] = {"n_states": n, "n_inputs": m, "_done": done, "cache": _cache_stats(inp.stepper),
                      "forms_agree": bool(np.array_equal(ends["rows"], ends["columns"]))}
    best = best_times_interleaved(fns, repeats)
    for label in cases:
        c = out[label]
        done = c.pop("_done")
        if done[-1][0] != 0:
            raise RuntimeError(f"ses35 ({label}) stopped in the LTI comparison (status {done[-1][0]})")
        c["ses35_us"] = 1e6 * best[f"{label}_ses35"] / n_seg
        for form in LTI_FORMS:
            c[f"lti_{form}_us"] = 1e6 * best[f"{label}_lti_{form}"] / n_seg
            c[f"ratio_{form}"] = c["ses35_us"] / c[f"lti_{form}_us"]
        c["lti_us"] = min(c[f"lti_{form}_us"] for form in LTI_FORMS)
        c["ratio"] = c["ses35_us"] / c["lti_us"]
        c["goal_met"] = c["ratio"] <= GOAL_LTI_RATIO
    return out


# --------------------------------------------------------------------------- 8. ride control
def measure_ride_control(off: Inputs, on: Inputs, n_start: int, n_seg: int, repeats: int) -> dict:
    """Step cost with ride control on against off (the same layout and machine code), timed alternately."""
    modules = {k: getattr(inp.stepper, "py_func", inp.stepper).__module__ for k, inp in (("off", off), ("on", on))}
    run_off, done_off, _ = timed_segment(off, n_start, n_seg)
    run_on, done_on, _ = timed_segment(on, n_start, n_seg)
    run_off(), run_on()
    best = best_times_interleaved({"off": run_off, "on": run_on}, repeats)
    status = {"off": done_off[-1][0], "on": done_on[-1][0]}
    if any(status.values()):
        raise RuntimeError(f"a ride-control run stopped in the timed record: {status}")
    i = {k: [j for j, nm in enumerate(inp.state_names) if nm.endswith("area_state")]
         for k, inp in (("off", off), ("on", on))}
    return {"segment_steps": n_seg, "repeats": repeats, "n_states": on.n_states,
            # one module unless the sources changed between the two builds (a new hash)
            "modules": modules, "same_module": modules["off"] == modules["on"],
            "cache": {"off": _cache_stats(off.stepper), "on": _cache_stats(on.stepper)},
            "off_us": 1e6 * best["off"] / n_seg, "on_us": 1e6 * best["on"] / n_seg,
            "ratio": best["on"] / best["off"],
            # proof that the valves moved (on) and stayed shut (off) in the record
            "valve_area_end_m2": {"off": [float(done_off[-1][2][j]) for j in i["off"]],
                                  "on": [float(done_on[-1][2][j]) for j in i["on"]]}}


# --------------------------------------------------------------------------- report
def _met(ok: bool) -> str:
    return "**met**" if ok else "**not met**"


def _rng(xs: list[float]) -> str:
    return f"{min(xs):.2f}–{max(xs):.2f}"


def render(res: dict) -> str:
    """The Markdown report of the results."""
    m, c, s, b, st, lg = (res[k] for k in ("machine", "compile", "step_cost", "numpy", "setup", "logging"))
    three, pre, lti, rc = res["three_hours"], res["pre_refactor"], res["lti"], res["ride_control"]
    ss_us = s["state-space_us"]
    has_waves = c["cold_cache"]["waves_first_minus_second_s"] is not None
    lines = [
        "# ses-sim run benchmark",
        "",
        f"ses35 as shipped (two ride-control vent valves, off: held shut) at {res['case']['speed_kn']:.0f} kn, "
        f"JONSWAP Hs {HS_M} m Tp {TP_S} s (seed {SEED}, {st['n_wave_components']} components), RK4 dt {DT_S} s, "
        f"log {LOG_RATE_HZ:.0f} Hz; default radiation: state-space ({s['n_radiation_states']} states, "
        f"{s['n_states']['state-space']} states in all: {s['n_fixed_states']} fixed, of which 6 are the "
        f"valves'); convolution kernel {res['case']['kernel_duration_s']:.0f} s ({s['kernel_lags']} half-step "
        "lags). The right-hand side is generated from the subsystem declarations (`model.code`).",
        "",
    ]
    lines += machine_lines(res, "minimum of repeats quoted")
    lines += [
        "## Goals",
        "",
        "| goal | measured | |",
        "|---|---|---|",
    ]
    if "skipped" in pre:
        lines.append(f"| no slower than before the refactor | skipped: {pre['skipped']} | — |")
    else:
        for v, what in (("current_valves", "as shipped, 6 more states: the shut valves'"),
                        ("current_no_valves", "valves removed, the same states")):
            r, rc_ = pre["ratio"][v]["state-space"], pre["ratio"][v]["convolution"]
            lines.append(f"| no slower than before the refactor ({what}), state-space step | "
                         f"×{r:.2f} of {pre['baseline_rev']} (convolution step ×{rc_:.2f}) | {_met(r <= 1.0)} |")
    lt = lti["shipped"]
    lines += [
        f"| step ≤ {GOAL_LTI_RATIO}× a dense LTI RK4 step of the same state count ({lt['n_states']}; the "
        f"faster of two formulations) | ×{lt['ratio']:.2f} (against the row-wise one ×{lt['ratio_rows']:.2f}) | "
        f"{_met(lt['goal_met'])} |",
        f"| ride control on against off (reported, no bound) | ×{rc['ratio']:.2f} | — |",
        f"| 3-hour sea state under {GOAL_WALL_S:.0f} s of integration on one core (state-space) | "
        f"{three['integration_s']['state-space']:.1f} s | {_met(three['integration_s']['state-space'] < GOAL_WALL_S)} |",
        "",
        "## 1. numba compile time",
        "",
        f"First minus second identical `simulate` call ({COMPILE_PROBE_S:.0f} s run, state-space) in a fresh "
        "process, with empty `NUMBA_CACHE_DIR` and `SES_SIM_CACHE_DIR` (cold) and again reusing them (warm):",
        "",
        "| cache | import [s] | first call [s] | second call [s] | first − second [s] | "
        f"of which setup / {'wave table / ' if has_waves else ''}integration [s] | step afterwards [µs] |",
        "|---|---|---|---|---|---|---|",
    ]
    for label in ("cold_cache", "warm_cache"):
        r = c[label]
        waves = f"{r['waves_first_minus_second_s']:.2f} / " if has_waves else ""
        lines.append(f"| {label.replace('_', ' ')} | {r['import_s']:.2f} | {r['first_call_s']:.2f} | "
                     f"{r['second_call_s']:.2f} | {r['first_minus_second_s']:.2f} | "
                     f"{r['setup_first_minus_second_s']:.2f} / {waves}{r['integration_first_minus_second_s']:.2f} | "
                     f"{r['step_us']:.2f} |")
    lines += [
        "",
        f"Generation and compilation proper (cold − warm): **{c['compile_only_s']:.1f} s**, paid once per "
        "machine and per source change (the generated module is named by a hash of its text and of every "
        "source it calls); every later process pays the warm-cache first-call cost. The setup pays it: the "
        "equilibrium solver calls the generated `evaluate`, and `simulate` calls `integrate_steps` for zero "
        "steps before the integration is timed.",
        "",
        f"The last column is the steady state-space step in that same process: machine code compiled in the "
        f"process ran ×{c['cold_cache']['step_us'] / c['warm_cache']['step_us']:.2f} the time of the same code "
        "loaded from the cache (two single processes: noise-prone). Sections 2, 3, 5, 7 and 8 run in a process "
        "that loads the layouts' modules from the cache, filled by a child first; the jitted micro-benchmark "
        "loops (section 3) and the LTI reference (section 7) are compiled in the process.",
        "",
        "## 2. Real-time factor (simulated s per wall s of integration)",
        "",
        "| run | radiation memory | integration [s] | setup [s] | RTF |",
        "|---|---|---|---|---|",
    ]
    for r in res["rtf"]:
        if r["diverged"]:
            lines.append(f"| {r['duration_s']:.0f} s | {r['radiation']} | diverged (below) | | |")
        else:
            lines.append(f"| {r['duration_s']:.0f} s | {r['radiation']} | {r['integration_s']:.2f} | "
                         f"{r['setup_s']:.2f} | {r['rtf']:.0f} |")
    lines += [f"\nDiverged, {r['radiation']}: {r['diverged']}" for r in res["rtf"] if r["diverged"]]
    rtf = {k: DT_S / (1e-6 * s[f"{k}_us"]) for k in RADIATIONS}
    lines += [
        "",
        f"Steady state (from the step costs below): RTF {rtf['state-space']:.0f} with the state-space "
        f"radiation, {rtf['convolution']:.0f} with the convolution, {rtf['off']:.0f} without memory. The "
        "setup of a state-space run includes the fit of the realisation, unless the process has fitted it "
        "before (section 3).",
        "",
        "## 3. Cost per step and where it goes",
        "",
        f"Records from t = {s['segment_t0_s']:.0f} s (the {res['case']['kernel_duration_s']:.0f} s kernel "
        f"window is full): {s['segment_steps']['state-space']} steps for the state-space and no-memory runs, "
        f"{s['segment_steps']['convolution']} for the convolution; best of repeats. `integrate_steps` loaded "
        f"from the cache ({s['cache']['cache_hits']} hits, {s['cache']['cache_misses']} misses).",
        "",
        "| part | µs/step | share of the state-space step |",
        "|---|---|---|",
    ]
    for r in RADIATIONS:
        if s[f"{r}_status"] != 0:
            lines.insert(-3, f"({r} stopped inside the record, status {s[f'{r}_status']}: timed over the "
                             "steps it made.)\n")
    for name, key in (("whole step, state-space radiation (`integrate_steps`)", "state-space_us"),
                      ("whole step, no radiation memory", "off_us"),
                      ("state-space memory (state-space − off)", "state_space_memory_us"),
                      ("`evaluate` + 3 × `rates` alone, state-space (jitted loop, compiled here)", "evaluate_x4_us"),
                      ("`evaluate` + 3 × `rates` alone, no memory (jitted loop, compiled here)", "evaluate_x4_off_us"),
                      ("RK4 algebra, logging copy, checks (state-space − the 4 right-hand sides)", "rk4_bookkeeping_us"),
                      ("whole step, direct convolution", "convolution_us"),
                      ("convolution memory (convolution − off)", "convolution_memory_us"),
                      ("3 × `memory_history_sum` alone (jitted loop, compiled here)", "history_sums_x3_us")):
        lines.append(f"| {name} | {s[key]:.2f} | {s[key] / ss_us:.0%} |")
    lines += [
        "",
        f"The convolution's history sums cover {s['history_terms_per_step']} kernel terms a step: "
        f"{s['ns_per_history_term']:.2f} ns per term from the convolution − off difference. The state-space "
        f"memory adds {s['n_radiation_states']} states and the product of its {s['n_radiation_states'] + 2} × "
        f"{s['n_radiation_states'] + 2} system matrix per evaluation, of which "
        f"{s['radiation_ss_nonzeros']} entries are non-zero (A_r is block-diagonal with 1 × 1 and 2 × 2 blocks, "
        "and is visited only within its bandwidth). "
        "All parts were timed in the same interleaved rounds; the bare right-hand-side loops run at one fixed "
        "state and are compiled in this process, so their difference from the whole step is only indicative"
        f"{' (here it comes out negative)' if s['rk4_bookkeeping_us'] < 0 else ''}.",
        "",
        f"Setup of a {st['duration_s']:.0f} s run (state-space) in a fresh subprocess [s]:",
        "",
        "| phase | first run of the process | later runs (best) |",
        "|---|---|---|",
        *(f"| {name} | {st['first'][key]:.3f} | {st[key]:.3f} |"
          for name, key in (("sea components", "sea_components_s"),
                            ("equilibrium (loads the generated module first)", "equilibrium_s"),
                            ("hydro file", "hydro_file_s"),
                            ("`attach_hydrodynamics` (the state-space fit)", "attach_hydrodynamics_s"),
                            ("wave table", "wave_table_s"))),
        "",
        f"With the convolution, `attach_hydrodynamics` builds the kernel instead: {st['kernel_build_s']:.3f} s. "
        f"The wave table costs {1e6 * st['wave_table_s'] / (2 * st['duration_s'] / DT_S + 1):.2f} µs per half-step "
        "row. Where the later runs are much cheaper, the process kept what the first one read or fitted.",
        "",
        f"MCAP log of a {lg['duration_s']:.0f} s run: {lg['log_write_s']:.3f} s for {lg['samples']} samples "
        f"({lg['us_per_sample']:.2f} µs per sample, {lg['file_bytes'] / 1e6:.1f} MB); whole `simulate` "
        f"{lg['wall_with_log_s']:.2f} s with the log, {lg['wall_without_log_s']:.2f} s without.",
        "",
        "## 4. Against the same equations without numba",
        "",
        "A subprocess with `NUMBA_DISABLE_JIT=1` (the generated `evaluate` and every kernel and helper it "
        "calls run as plain Python) steps RK4 in a Python loop with the convolution as `np.einsum` over the "
        "history window; the two processes run back to back on the same machine. Direct convolution (it has "
        f"a part of each kind). Record: {b['steps']} steps ({b['record_s']:.0f} s) from "
        f"t = {b['record_t0_s']:.0f} s, same state and history as numba's.",
        "",
        "| stepper | µs/step |",
        "|---|---|",
        f"| numba `integrate_steps` | {b['numba_us_per_step']:.1f} |",
        f"| Python RK4 + NumPy convolution | {b['numpy_us_per_step']:.0f} |",
        "",
        f"Speed-up of numba: **×{b['speedup']:.0f}**. Trajectory check: max |heave difference| = "
        f"{b['max_abs_heave_diff_m']:.1e} m over the record "
        f"({'passes' if b['max_abs_heave_diff_m'] < 1e-9 else 'FAILS'} the 1e-9 m bound); largest relative "
        f"difference of the final states {b['final_state_max_rel_diff']:.1e}.",
        "",
        "| part | numba [µs/step] | NumPy / Python [µs/step] | ratio |",
        "|---|---|---|---|",
        f"| convolution (3 history sums) | {s['convolution_memory_us']:.2f} | "
        f"{b['numpy_convolution_us_per_step']:.0f} "
        f"| ×{b['numpy_convolution_us_per_step'] / s['convolution_memory_us']:.0f} |",
        f"| `evaluate` + 3 × `rates` + RK4 algebra | {s['off_us']:.2f} | {b['numpy_rest_us_per_step']:.0f} "
        f"| ×{b['numpy_rest_us_per_step'] / s['off_us']:.0f} |",
        "",
        f"(The numba parts are those of section 3; the whole-step figures above are on the identical record.)",
        "",
        "## 5. A 3-hour sea state",
        "",
        f"Integration at the steady-state step cost: **{three['integration_s']['state-space']:.1f} s** with the "
        f"state-space radiation (RTF {rtf['state-space']:.0f}) against the goal of {GOAL_WALL_S:.0f} s "
        f"({_met(three['integration_s']['state-space'] < GOAL_WALL_S).strip('*')}); "
        f"{three['integration_s']['convolution']:.0f} s with the direct convolution, "
        f"{three['integration_s']['off']:.1f} s without memory. The setup grows with the length: the wave "
        f"table alone takes ~{three['wave_table_s']:.0f} s and {three['wave_table_mb']:.0f} MB, the in-memory "
        f"log rows {three['log_rows_mb']:.0f} MB ({s['n_out']} channels). `bench_radiation.py` runs the "
        "3 hours for real.",
        "",
        "## 6. Step cost against the pre-refactor code",
        "",
    ]
    if "skipped" in pre:
        lines += [f"Skipped: {pre['skipped']}.", ""]
    else:
        n = pre["n_states"]
        lines += [
            f"Baseline: commit {pre['baseline_commit'][:10]} (`--baseline {pre['baseline_rev']}`), exported "
            "with `git archive` and imported through `PYTHONPATH` with its own numba cache; current: this "
            "tree. Each child process builds the run, integrates to "
            f"t = {s['segment_t0_s']:.0f} s and times the record of section 3 (best of 15 state-space, 3 "
            "convolution) after one untimed pass. Each variant ran once to fill its cache, then "
            f"{pre['rounds']} rounds of baseline, current, current without valves back to back; minimum over "
            "the rounds.",
            "",
            "| tree | states (state-space / convolution) | state-space [µs/step] | convolution [µs/step] | "
            "4 right-hand sides, state-space [µs/step] |",
            "|---|---|---|---|---|",
        ]
        for v, name in (("baseline", f"pre-refactor {pre['baseline_rev']}"),
                        ("current_valves", "current, as shipped (valves shut)"),
                        ("current_no_valves", "current, valves removed")):
            lines.append(f"| {name} | {n[v]['state-space']} / {n[v]['convolution']} | "
                         f"{pre['us'][v]['state-space']:.2f} | {pre['us'][v]['convolution']:.2f} | "
                         f"{pre['evaluate_x4_us'][v]:.2f} |")
        lines += [
            "",
            "| current / baseline | state-space step | convolution step | 4 right-hand sides | per-round ratios, "
            "state-space | per-round, convolution |",
            "|---|---|---|---|---|---|",
        ]
        for v, name in (("current_valves", "as shipped"), ("current_no_valves", "without valves")):
            r, rr = pre["ratio"][v], pre["round_ratios"][v]
            lines.append(f"| {name} | **×{r['state-space']:.2f}** | ×{r['convolution']:.2f} | "
                         f"×{r['evaluate_x4']:.2f} | {_rng(rr['state-space'])} | {_rng(rr['convolution'])} |")
        d = pre["final_state_max_rel_diff"]
        first = ", ".join(f"{v} {pre['first_child_us'][v]['state-space']:.2f} µs" for v in VARIANTS)
        hits = ", ".join(f"{v} {[x['cache_hits'] for x in pre['cache'][v]]}" for v in VARIANTS)
        mods = ", ".join(f"{v} {pre['modules'][v]}" for v in VARIANTS[1:])
        lines += [
            "",
            "Same physics: the largest relative difference of the final states (the valves' own states "
            f"left out) against the baseline is {d['current_no_valves']['state-space']:.1e} (state-space) and "
            f"{d['current_no_valves']['convolution']:.1e} (convolution) without valves, "
            f"{d['current_valves']['state-space']:.1e} and {d['current_valves']['convolution']:.1e} with the "
            "valves shut.",
            "",
            f"Where the machine code came from: the first child of each variant compiled it (state-space step "
            f"there: {first}); the timed children loaded it from the cache (hits per child: {hits}). "
            f"Generated modules used: {mods}.",
            "",
        ]
    lines += [
        "## 7. Against a dense LTI RK4 step of the same state count",
        "",
        "`ẏ = A y + B u(t)`, A dense n × n (random, stable: every eigenvalue's real part ≤ −1 /s, |λ dt| < "
        "0.25), B n × m with u a row of the run's own wave table (m = its columns), four stage evaluations "
        "per step with the rows at half steps, the same RK4 algebra and finiteness check as "
        "`integrate_steps`; jitted in this process with numba's default (strict) floating point, like the "
        "project's code. Two formulations of `A y + B u`, bit-identical results: *rows* (a dot product per "
        "row, the loop order of the state-space radiation kernel; a strict-FP reduction does not vectorise) "
        "and *columns* (`dy += A[:, j] y[j]` from Aᵀ, whose inner loop vectorises). The goal is judged "
        f"against the faster. {lti['segment_steps']} steps from t = {s['segment_t0_s']:.0f} s, the three "
        f"loops of each case timed alternately, best of {lti['repeats']}.",
        "",
        "| case | n | ses35 [µs/step] | LTI rows [µs/step] | LTI columns [µs/step] | ses35 / rows | "
        f"ses35 / faster LTI | goal ≤ {GOAL_LTI_RATIO} |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, name in (("shipped", "ses35 as shipped"), ("no_valves", "ses35 without valves")):
        r = lti[label]
        lines.append(f"| {name} | {r['n_states']} | {r['ses35_us']:.2f} | {r['lti_rows_us']:.2f} | "
                     f"{r['lti_columns_us']:.2f} | ×{r['ratio_rows']:.2f} | **×{r['ratio']:.2f}** | "
                     f"{_met(r['goal_met'])} |")
    lt = lti["shipped"]
    lines += [
        "",
        f"Where the ses35 step goes (section 3): {s['off_us']:.2f} µs is the step without radiation memory (the "
        f"nonlinear subsystems, four evaluations, and the RK4 algebra) and {s['state_space_memory_us']:.2f} µs "
        f"the state-space memory, the product of the {s['radiation_ss_shape'][0]} × "
        f"{s['radiation_ss_shape'][1]} system matrix (A_r within its bandwidth; "
        f"{s['radiation_ss_nonzeros']} non-zero entries in all). "
        "The first of the four evaluations makes the output row that is logged and checked against the "
        "limits; the three inner stages call `rates`, the same code without the row, from which the "
        "compiler drops what only the row reads. "
        f"The no-memory step alone is ×{s['off_us'] / lt['lti_us']:.2f} of the faster {lt['n_states']}-state "
        "LTI step.",
        "",
        "## 8. Ride control on against off",
        "",
        f"The same layout and machine code (`ride_control.enabled` is a parameter): {rc['n_states']} states, "
        f"state-space radiation, {rc['segment_steps']} steps from t = {s['segment_t0_s']:.0f} s, timed "
        f"alternately, best of {rc['repeats']}.",
        "",
        "| ride control | µs/step |",
        "|---|---|",
        f"| off (valves shut) | {rc['off_us']:.2f} |",
        f"| on | {rc['on_us']:.2f} |",
        "",
        f"On / off: **×{rc['ratio']:.2f}**. Valve areas at the end of the record: off "
        f"{rc['valve_area_end_m2']['off']}, on {[round(a, 4) for a in rc['valve_area_end_m2']['on']]} m².",
        "",
    ]
    if not rc["same_module"]:
        lines += [f"(The sources changed between the two builds: off ran {rc['modules']['off']}, on "
                  f"{rc['modules']['on']}; cache {rc['cache']}.)", ""]
    lines += [
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="simulated length of the RTF runs [s] (300)")
    ap.add_argument("--long-duration", type=float, default=1800.0,
                    help="also time one state-space run of this length [s]; 0 skips it (1800)")
    ap.add_argument("--baseline", default=DEFAULT_BASELINE, metavar="REV",
                    help=f"commit to compare the step cost with (section 6; default {DEFAULT_BASELINE}, "
                         "the last one with the hand-written right-hand side)")
    ap.add_argument("--rounds", type=int, default=None,
                    help="baseline/current rounds of section 6 (4, --quick 2)")
    ap.add_argument("--quick", action="store_true",
                    help="fewer repeats, shorter records, no long run")
    ap.add_argument("--child", choices=("warm", "compile", "setup", "numpy", "steps"), help=argparse.SUPPRESS)
    ap.add_argument("child_args", nargs="*", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child == "warm":
        child_warm()
        return
    if args.child == "compile":
        child_compile(Path(args.child_args[0]))
        return
    if args.child == "setup":
        child_setup(Path(args.child_args[0]), *args.child_args[1:])
        return
    if args.child == "numpy":
        child_numpy(*map(Path, args.child_args))
        return
    if args.child == "steps":
        child_steps(Path(args.child_args[0]), *args.child_args[1:])
        return

    t_start = time.perf_counter()
    fingerprint = source_fingerprint()
    if old_api():
        raise SystemExit("run this benchmark on the current tree (ses_sim.rhs is the pre-refactor API)")
    quick = args.quick
    repeats = 2 if quick else 3
    rounds = args.rounds if args.rounds is not None else (2 if quick else 4)
    numpy_s = 5.0 if quick else 10.0
    long_s = 0.0 if quick else args.long_duration
    vessel = case_vessel()
    kernel_s = vessel.hydro.kernel_duration_s
    n_start = steady_start(kernel_s)
    setup_s = max(args.duration, _record_s(n_start, quick), n_start * DT_S + numpy_s + 1.0)

    print("0/8 filling the default cache (subprocess) ...", flush=True)
    _run_child("warm", child_env())

    print("1/8 compile time (two subprocesses) ...", flush=True)
    res: dict[str, Any] = {
        "case": {"vessel": VESSEL, "speed_kn": vessel.speed_m_s / 0.514444, "spectrum": SPECTRUM, "hs_m": HS_M,
                 "tp_s": TP_S, "seed": SEED, "dt_s": DT_S, "log_rate_hz": LOG_RATE_HZ,
                 "kernel_duration_s": kernel_s, "default_radiation": vessel.hydro.radiation,
                 "ride_control_enabled": vessel.ride_control.enabled,
                 "n_valves": len(vessel.ride_control.valves)},
        "machine": common.machine_info(processor=True), "quick": quick, "compile": measure_compile()}

    print("2/8 real-time factor ...", flush=True)
    res["rtf"] = [measure_rtf(args.duration, "state-space", repeats), measure_rtf(args.duration, "convolution", 1),
                  measure_rtf(args.duration, "off", repeats)]
    if long_s > 0:
        res["rtf"].append(measure_rtf(long_s, "state-space", 1))

    print("3/8 step cost, setup, log ...", flush=True)
    inputs = {r: build_inputs(setup_s, r) for r in RADIATIONS}
    res["step_cost"] = measure_step_cost(inputs, n_start, repeats, quick)
    res["setup"] = measure_setup(args.duration, repeats)
    res["logging"] = measure_logging(args.duration)

    print("4/8 NumPy baseline (subprocess, NUMBA_DISABLE_JIT=1) ...", flush=True)
    res["numpy"] = measure_numpy(inputs["convolution"], n_start, int(round(numpy_s / DT_S)), repeats)

    s, st = res["step_cost"], res["setup"]
    n_3h = THREE_HOURS_S / DT_S
    inp = inputs["state-space"]
    res["three_hours"] = {
        "integration_s": {r: n_3h * 1e-6 * s[f"{r}_us"] for r in RADIATIONS},
        "goal_s": GOAL_WALL_S,
        # the table and the log rows scale with the number of steps
        "wave_table_s": st["wave_table_s"] * THREE_HOURS_S / st["duration_s"],
        "wave_table_mb": (2 * n_3h + 1) * inp.waves.shape[1] * 8 / 1e6,
        "log_rows_mb": (n_3h / inp.log_every + 1) * inp.n_out * 8 / 1e6,
    }

    print(f"5/8 pre-refactor code ({args.baseline}, {rounds} rounds of child processes) ...", flush=True)
    res["pre_refactor"] = measure_pre_refactor(args.baseline, rounds, quick)

    print("6/8 dense LTI RK4 reference ...", flush=True)
    n_seg = _n_seg("state-space", quick)
    no_valves = build_inputs(setup_s, "state-space", valves=False)
    res["lti"] = measure_lti({"shipped": inp, "no_valves": no_valves}, n_start, n_seg, 2 * repeats + 1)

    print("7/8 ride control on against off ...", flush=True)
    rc_off, rc_on = (build_inputs(setup_s, "state-space", ride_control=on) for on in (False, True))
    res["ride_control"] = measure_ride_control(rc_off, rc_on, n_start, n_seg, 2 * repeats + 1)

    res["total_wall_s"] = time.perf_counter() - t_start
    res["sources"] = {"at_start": fingerprint, "at_end": source_fingerprint()}
    res["sources"]["changed_during_run"] = res["sources"]["at_start"] != res["sources"]["at_end"]
    print("8/8 report\n", flush=True)
    report = render(res)
    print(report)
    common.write_results("bench_run", res, report)


if __name__ == "__main__":
    main()
