"""Radiation memory benchmark: direct convolution against the fitted state-space model on ses35.

The ``hydro.radiation`` setting of a vessel chooses how the Cummins memory
``∫ K(t−τ) η̇(τ) dτ`` is integrated: a trapezoid sum over the whole kernel window at
every Runge–Kutta stage (``"convolution"``), or extra states fitted to the BEM
A(ω), B(ω) (``"state-space"``, :func:`ses_sim.hydro.state_space.fit_radiation`). This
script measures, on ses35 (RK4, dt = 0.005 s, logged at 100 Hz):

1. the per-step cost and the integration time of the same JONSWAP run (Hs 0.5 m,
   Tp 6 s, seed 1, 50 kn, 600 s) with each model, in one process with the numba
   cache warm (a subprocess fills it; each model runs once before it is timed), and
   how far the two traces differ;
2. what each model costs to set up: the kernel at half-step lags
   (``kernel_at_half_steps``) and the state-space fit (``radiation_system_matrix``,
   which calls ``fit_radiation``), at 0 and 50 kn, with the fitted order per DOF pair;
3. the heave and pitch RAOs (amplitude per wave amplitude and phase against the wave
   at the CG) from regular-wave runs (H = 0.1 m, wave periods 2.5–10 s) at 50 kn and
   at 0 kn with each model: least-squares fit at the encounter frequency over the
   last whole encounter cycles, and the largest difference relative to the peak RAO;
4. a 3-hour sea state with the state-space model in a fresh single-threaded subprocess
   (setup phase by phase, integration, peak memory) against the project's goal
   of under 10 s on one core; the convolution's 3 hours are extrapolated from its
   step cost.

Absolute times on this shared 2-core machine are noise (best of repeats quoted);
the ratios are the result. Results are printed and written to
``benchmarks/results/bench_radiation.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_radiation.py            # about 2 minutes
    PYTHONPATH=. python benchmarks/bench_radiation.py --quick    # about 1 minute
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import resource
import tempfile
import time
import tomllib
import warnings
from importlib import resources
from pathlib import Path

import numpy as np

# benchmarks/ is on sys.path: Python puts a script's directory there, here and in the --child runs
import common
from common import best_of, child_env

VESSEL = "ses35"
MODELS = ("convolution", "state-space")
SPECTRUM, HS_M, TP_S, SEED = "jonswap", 0.5, 6.0, 1
SPEED_KN = 50.0
DT_S = 0.005
LOG_RATE_HZ = 100.0
RUN_S = 600.0  #: length of the irregular run timed with each model
THREE_HOURS_S = 10800.0
GOAL_WALL_S = 10.0  #: the project's goal for a 3-hour sea state on one core
WARMUP_S = 10.0  #: length of the runs that load the machine code before anything is timed
COMPARE_FROM_S = 20.0  #: traces are compared after the ramp and one kernel window

RAO_HEIGHT_M = 0.1
RAO_SPEEDS_KN = (50.0, 0.0)
RAO_RAMP_S = 10.0
#: time after the ramp before the two fitted windows [s]: the first, then longer ones until the
#: last two windows agree within RAO_STEADY_TOL (a lightly damped pitch resonance needs minutes)
RAO_SETTLE_S = (30.0, 150.0, 300.0)
RAO_STEADY_TOL = 5e-3
RAO_MIN_WINDOW_S = 10.0  #: a fitted window holds at least this long, in whole encounter cycles
RAO_MIN_CYCLES = 5


# --------------------------------------------------------------------------- helpers
def _vessel(radiation: str, speed_kn: float = SPEED_KN):
    """ses35 with ``hydro.radiation`` and ``operation.speed_kn`` set (as tests/conftest.py does)."""
    from ses_sim.config import vessel_from_dict

    d = tomllib.loads((resources.files("ses_sim.vessels") / f"{VESSEL}.toml").read_text())
    d = copy.deepcopy(d)
    d["hydro"]["radiation"] = radiation
    d["operation"]["speed_kn"] = speed_kn
    # the linear hull model's keel leaves the water at t = 1610 s in the default sea, which stops
    # a run by default; the benchmark measures the cost of whole records (as bench_long)
    d["hull"]["keel_emergence"] = "report"
    path = str(resources.files("ses_sim.vessels") / f"{VESSEL}.toml")
    return vessel_from_dict(d, source=f"{VESSEL}-{radiation}-{speed_kn:g}kn", source_path=path)


def _sea(vessel, duration_s: float):
    """The benchmark's irregular head sea, cut to the step and BEM range as the CLI does."""
    from ses_sim.run import irregular_head_sea

    return irregular_head_sea(vessel, SPECTRUM, HS_M, TP_S, seed=SEED, options=_options(duration_s))


def _options(duration_s: float, ramp_s: float = 10.0):
    from ses_sim.run import RunOptions

    return RunOptions(duration_s=duration_s, dt_s=DT_S, log_rate_hz=LOG_RATE_HZ, ramp_s=ramp_s, progress=False)


def _run_child(mode: str, env: dict[str, str], *args: str) -> None:
    """Run this script in ``--child mode`` and fail loudly if the child fails."""
    common.run_child(__file__, mode, env, *args)


def _rss_mb() -> float:
    """Peak resident set size of this process so far [MB] (Linux: ru_maxrss in kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# --------------------------------------------------------------------------- 0. warm cache
def child_warm() -> None:
    """Subprocess: one short run per model, so that the numba cache holds all the machine code.

    The timed process then loads the code from the cache, as every run after the first
    does (bench_run.py: code compiled in-process ran ×1.5 slower than the cached code).
    """
    from ses_sim.run import simulate

    for model in MODELS:
        v = _vessel(model)
        simulate(v, _sea(v, WARMUP_S), _options(WARMUP_S))


# --------------------------------------------------------------------------- 1. the irregular run
def measure_runs(duration_s: float, repeats: int) -> dict:
    """Setup, integration and µs per step of the same run with each model, in this process."""
    from ses_sim.run import simulate

    vessels = {m: _vessel(m) for m in MODELS}
    sea = _sea(vessels["convolution"], duration_s)  # the components do not depend on the radiation model
    opts = _options(duration_s)
    n_steps = opts.steps()[0]
    for m in MODELS:  # load the cached machine code and warm the allocator
        simulate(vessels[m], sea, _options(WARMUP_S))
    best = {m: None for m in MODELS}
    traces = {}
    for _ in range(repeats):
        for m in MODELS:  # alternate, so that a burst of load on the machine hits both
            r = simulate(vessels[m], sea, opts)
            if best[m] is None or r.timings["integration"] < best[m]["integration"]:
                best[m] = dict(r.timings)
            traces[m] = r.traces
    out = {"duration_s": duration_s, "n_steps": n_steps, "n_wave_components": int(sea.n_components),
           "sea_method": sea.parameters["method"], "omega_max_rad_s": float(sea.omega.max())}
    for m in MODELS:
        b = best[m]
        out[m] = {"setup_s": b["setup"], "integration_s": b["integration"],
                  "us_per_step": 1e6 * b["integration"] / n_steps, "rtf": duration_s / b["integration"]}
    out["integration_ratio"] = out["convolution"]["integration_s"] / out["state-space"]["integration_s"]
    out["total_ratio"] = ((out["convolution"]["integration_s"] + out["convolution"]["setup_s"])
                          / (out["state-space"]["integration_s"] + out["state-space"]["setup_s"]))
    # how far the two runs of the same sea differ
    cmp = {}
    for name in ("heave", "pitch", "p_cushion", "acc_bow"):
        a = traces["convolution"][name].sel(time=slice(COMPARE_FROM_S, None)).values
        b = traces["state-space"][name].sel(time=slice(COMPARE_FROM_S, None)).values
        sd_a, sd_b = float(np.std(a)), float(np.std(b))
        cmp[name] = {"std_convolution": sd_a, "std_state_space": sd_b, "std_ratio": sd_b / sd_a,
                     "rms_difference_over_std": float(np.sqrt(np.mean((b - a) ** 2)) / sd_a)}
    out["trace_comparison"] = cmp
    return out


# --------------------------------------------------------------------------- 2. build and fit
def measure_build(speeds_kn: tuple[float, ...], repeats: int) -> dict:
    """Kernel-build and state-space fit times at each speed, and what the fit chose."""
    from ses_sim.hydro.forward_speed import apply_forward_speed
    from ses_sim.hydro.state_space import fit_radiation
    from ses_sim.equilibrium import solve_equilibrium
    from ses_sim.hull import (
        DOFS,
        FIT_MAX_ORDER,
        kernel_at_half_steps,
        load_hull_hydrodynamics,
        radiation_system_matrix,
    )
    from ses_sim.model import assemble

    out = {}
    for kn in speeds_kn:
        v = _vessel("state-space", kn)
        eq = solve_equilibrium(assemble(v))
        hydro = load_hull_hydrodynamics(v, eq)
        u = v.speed_m_s
        tol = v.hydro.state_space_tolerance
        # the lambdas are called at once, inside this iteration; the defaults make that explicit
        t_fs, data = best_of(lambda h=hydro, u=u: apply_forward_speed(h.data, u) if u > 0 else h.data, repeats)
        t_kernel, kernel = best_of(lambda h=hydro, u=u: kernel_at_half_steps(h, DT_S, u), repeats)
        t_fit, matrix = best_of(lambda d=data, tol=tol: radiation_system_matrix(d, tol), repeats)
        with warnings.catch_warnings():  # radiation_system_matrix silences the same warning
            warnings.simplefilter("ignore", RuntimeWarning)
            fit = fit_radiation(data, dofs=DOFS, tolerance=tol, max_order=FIT_MAX_ORDER)  # as the run fits it
        err = fit.errors()
        p = fit.passivity
        out[f"{kn:g}"] = {
            "speed_kn": kn, "kernel_duration_s": hydro.kernel_duration_s,
            "forward_speed_terms_s": t_fs, "kernel_build_s": t_kernel, "kernel_lags": int(kernel.shape[0]),
            "history_terms_per_step": 3 * ((kernel.shape[0] - 1) // 2 + 1),
            "fit_s": t_fit, "tolerance": tol, "n_states": int(fit.n_states),
            "system_matrix_shape": list(matrix.shape),
            "orders": {f"{i}-{j}": int(o) for (i, j), o in fit.orders.items()},
            "max_damping_error": float(err["damping_error"].max()),
            "max_added_mass_error": float(err["added_mass_error"].max()),
            "passive": None if p is None else bool(p.passive),
            "min_eigenvalue_ratio": None if p is None else float(p.min_eigenvalue_ratio),
            "omega_at_min_rad_s": None if p is None else float(p.omega_at_min),
        }
    return out


# --------------------------------------------------------------------------- 3. RAOs
def _harmonic(t: np.ndarray, x: np.ndarray, omega: float) -> tuple[complex, float]:
    """Complex amplitude X of ``x ≈ c + Re(X e^{iωt})`` by least squares, and the residual RMS / |X|."""
    m = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    c, *_ = np.linalg.lstsq(m, x, rcond=None)
    amp = complex(c[1], -c[2])
    resid = float(np.sqrt(np.mean((x - m @ c) ** 2)))
    return amp, resid / max(abs(amp), 1e-300)


def rao_run(model: str, speed_kn: float, period_s: float, settle_s: float) -> dict:
    """One regular-wave run; heave and pitch per wave amplitude at the CG over the last cycles."""
    from ses_sim import waves
    from ses_sim.run import simulate

    v = _vessel(model, speed_kn)
    sea = waves.regular(RAO_HEIGHT_M, period_s, g=v.environment.g_m_s2)
    we = float(waves.encounter_frequency(sea, v.speed_m_s)[0])
    te = 2.0 * math.pi / we
    window = te * max(RAO_MIN_CYCLES, math.ceil(RAO_MIN_WINDOW_S / te))
    duration = RAO_RAMP_S + settle_s + 2.0 * window
    t0 = time.perf_counter()
    r = simulate(v, sea, _options(duration, ramp_s=RAO_RAMP_S))
    wall = time.perf_counter() - t0
    tr = r.traces
    t = tr.time.values
    last = t >= t[-1] - window - 1e-9
    before = (t >= t[-1] - 2.0 * window - 1e-9) & ~last
    out = {"model": model, "speed_kn": speed_kn, "period_s": period_s, "omega_e_rad_s": we,
           "settle_s": settle_s, "duration_s": duration, "window_s": window, "wall_s": wall}
    wave, _ = _harmonic(t[last], tr["wave_cg"].values[last], we)
    out["wave_amplitude_m"] = abs(wave)
    for name, scale in (("heave", 1.0), ("pitch", 180.0 / math.pi)):  # heave m/m, pitch deg/m
        x = tr[name].values
        amp, resid = _harmonic(t[last], x[last], we)
        amp_before, _ = _harmonic(t[before], x[before], we)
        rao = scale * amp / wave
        out[name] = {"re": rao.real, "im": rao.imag, "amplitude": abs(rao),
                     "phase_deg": math.degrees(math.atan2(rao.imag, rao.real)),
                     "residual_over_amplitude": resid,
                     # steady state: the window before the last one gives the same amplitude
                     "change_from_previous_window": abs(abs(amp) - abs(amp_before)) / max(abs(amp), 1e-300)}
    return out


def measure_raos(periods_s: np.ndarray) -> dict:
    runs = []
    for kn in RAO_SPEEDS_KN:
        for p in periods_s:
            # settle with the cheap model, then run the convolution over the identical record
            for settle in RAO_SETTLE_S:
                ss = rao_run("state-space", kn, float(p), settle)
                if max(ss[d]["change_from_previous_window"] for d in ("heave", "pitch")) < RAO_STEADY_TOL:
                    break
            runs += [rao_run("convolution", kn, float(p), settle), ss]
    summary = {}
    for kn in RAO_SPEEDS_KN:
        for dof in ("heave", "pitch"):
            conv = [r[dof] for r in runs if r["speed_kn"] == kn and r["model"] == "convolution"]
            ss = [r[dof] for r in runs if r["speed_kn"] == kn and r["model"] == "state-space"]
            zc = np.array([complex(c["re"], c["im"]) for c in conv])
            zs = np.array([complex(s["re"], s["im"]) for s in ss])
            peak = float(np.max(np.abs(zc)))
            phase = np.degrees(np.abs(np.angle(zs / zc)))
            rel_amp = np.abs(np.abs(zs) - np.abs(zc)) / peak
            i_amp = int(np.argmax(rel_amp))
            # the phase difference where the RAO is at least 10 % of its peak (elsewhere it means little)
            big = np.abs(zc) >= 0.1 * peak
            summary[f"{kn:g}/{dof}"] = {
                "speed_kn": kn, "dof": dof, "peak_rao": peak,
                "period_at_peak_s": float(periods_s[int(np.argmax(np.abs(zc)))]),
                "max_amplitude_diff_over_peak": float(rel_amp[i_amp]),
                "period_at_max_amplitude_diff_s": float(periods_s[i_amp]),
                "max_complex_diff_over_peak": float(np.max(np.abs(zs - zc)) / peak),
                "max_phase_diff_deg": float(np.max(phase[big])),
                "max_phase_diff_deg_all": float(np.max(phase)),
            }
    worst_steady = max(r[d]["change_from_previous_window"] for r in runs for d in ("heave", "pitch"))
    worst_resid = max(r[d]["residual_over_amplitude"] for r in runs for d in ("heave", "pitch"))
    extended = sorted({(r["speed_kn"], r["period_s"], r["settle_s"]) for r in runs if r["settle_s"] > RAO_SETTLE_S[0]})
    return {"periods_s": [float(p) for p in periods_s], "height_m": RAO_HEIGHT_M, "runs": runs,
            "extended_settle": [list(e) for e in extended],
            "summary": summary, "max_change_between_last_two_windows": worst_steady,
            "max_residual_over_amplitude": worst_resid,
            "wall_s": {m: sum(r["wall_s"] for r in runs if r["model"] == m) for m in MODELS}}


# --------------------------------------------------------------------------- 4. three hours
def child_long(out_path: str, duration: str, repeats: str) -> None:
    """Subprocess, one thread: import, a warm-up run, then state-space runs of ``duration`` s (best of ``repeats``).

    The phases of ``simulate``'s setup are timed by wrapping the functions it calls
    (in ``ses_sim.run``'s namespace, this process only), so nothing is built twice.
    numba's code is single-threaded; the BLAS of the fit is held to one thread by the
    environment the parent sets. The process is not pinned to a CPU: on a shared
    machine a pinned process waits whenever another job holds that CPU.
    """
    t0 = time.perf_counter()
    import ses_sim.run as run_mod
    from ses_sim.model import assemble

    t_import = time.perf_counter() - t0
    duration_s = float(duration)
    v = _vessel("state-space")
    t0 = time.perf_counter()
    run_mod.simulate(v, _sea(v, WARMUP_S), _options(WARMUP_S))
    t_first = time.perf_counter() - t0
    rss_before = _rss_mb()

    phases: dict[str, float] = {}
    table_bytes = []

    def timed(name, fn):
        def wrapper(*a, **k):
            t = time.perf_counter()
            r = fn(*a, **k)
            phases[name] = phases.get(name, 0.0) + time.perf_counter() - t
            if name == "wave_table":
                table_bytes.append(r.columns.nbytes)
            return r
        return wrapper

    for name in ("equilibrium_of", "load_hull_hydrodynamics", "attach_hydrodynamics", "wave_table"):
        setattr(run_mod, name, timed(name, getattr(run_mod, name)))
    t0 = time.perf_counter()
    sea = _sea(v, duration_s)
    t_sea = time.perf_counter() - t0
    opts = _options(duration_s)
    n_steps, log_every = opts.steps()
    best = None
    for _ in range(int(repeats)):
        phases.clear()
        t0 = time.perf_counter()
        r = run_mod.simulate(v, sea, opts)
        wall = time.perf_counter() - t0
        if r.status != "completed":
            raise RuntimeError(f"the long run did not complete: {r.message}")
        run = {"simulate_wall_s": wall, "setup_s": r.timings["setup"], "integration_s": r.timings["integration"],
               "logging_s": r.timings["logging"], "phases_s": dict(phases),
               "setup_other_s": r.timings["setup"] - sum(phases.values())}
        del r
        if best is None or wall < best["simulate_wall_s"]:
            best = run
    peak = _rss_mb()
    # the fit alone on one BLAS thread, to compare with section 2 (default threads)
    from ses_sim.hydro.forward_speed import apply_forward_speed
    from ses_sim.hull import load_hull_hydrodynamics, radiation_system_matrix

    eq = run_mod.equilibrium_of(v)
    data = apply_forward_speed(load_hull_hydrodynamics(v, eq).data, v.speed_m_s)
    fit_1, _ = best_of(lambda: radiation_system_matrix(data, v.hydro.state_space_tolerance), 3)
    Path(out_path).write_text(json.dumps({
        "duration_s": duration_s, "repeats": int(repeats), "n_steps": n_steps,
        "n_wave_components": int(sea.n_components),
        "import_s": t_import, "first_call_s": t_first, "sea_components_s": t_sea, **best,
        "wave_table_mb": table_bytes[0] / 1e6, "velocity_mb": (n_steps + 1) * 2 * 8 / 1e6,
        "log_rows_mb": (n_steps // log_every + 1) * assemble(v).layout.n_out * 8 / 1e6,
        "rss_after_warmup_mb": rss_before, "peak_rss_mb": peak,
        "us_per_step": 1e6 * best["integration_s"] / n_steps, "fit_one_thread_s": fit_1,
    }))


def measure_long(duration_s: float, repeats: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_radiation_") as tmp:
        path = Path(tmp) / "long.json"
        one = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")}
        _run_child("long", child_env(**one), str(path), repr(duration_s), str(repeats))
        r = json.loads(path.read_text())
    # scale to 3 hours: integration, the wave table and the array sizes grow with the
    # number of steps (the sea has the same component count); the fit does not
    f = THREE_HOURS_S / duration_s
    ph = r["phases_s"]
    scaled_setup = (ph["equilibrium_of"] + ph["load_hull_hydrodynamics"] + ph["attach_hydrodynamics"]
                    + f * ph["wave_table"] + f * r["setup_other_s"])
    r["three_hours"] = {
        "measured": duration_s >= THREE_HOURS_S,
        "factor": f,
        "integration_s": f * r["integration_s"],
        "setup_s": scaled_setup,
        "wave_table_s": f * ph["wave_table"],
        "wave_table_mb": f * r["wave_table_mb"],
        "fit_s": ph["attach_hydrodynamics"],
        "total_s": f * r["integration_s"] + scaled_setup,
    }
    return r


# --------------------------------------------------------------------------- report
def render(res: dict) -> str:
    m, ru, bu, ra, lo = (res[k] for k in ("machine", "runs", "build", "rao", "long"))
    c, s = ru["convolution"], ru["state-space"]
    b50 = bu[f"{SPEED_KN:g}"]
    th = lo["three_hours"]
    conv_3h = THREE_HOURS_S / DT_S * 1e-6 * c["us_per_step"]
    lines = [
        "# ses-sim radiation benchmark: convolution against state-space",
        "",
        (f"ses35, RK4 dt {DT_S} s, log {LOG_RATE_HZ:.0f} Hz. Machine: {m['cpus']} CPUs shared with other jobs; "
        f"Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}; commit {m['git_commit'][:10]}"
        f"{' (dirty tree)' if m['git_dirty'] else ''}. Absolute times are noise on this machine (best of "
        "repeats quoted); the ratios are the result."),
        "",
        "## 1. The same irregular run with each model",
        "",
        (f"JONSWAP Hs {HS_M} m, Tp {TP_S} s (seed {SEED}, {ru['n_wave_components']} components, "
        f"{ru['sea_method']} bins, ω ≤ {ru['omega_max_rad_s']:.2f} rad/s), {SPEED_KN:.0f} kn, "
        f"{ru['duration_s']:.0f} s ({ru['n_steps']} steps), whole `simulate` calls in one process with the "
        f"numba cache warm, best of {res['repeats']}:"),
        "",
        "| radiation | setup [s] | integration [s] | µs/step | RTF |",
        "|---|---|---|---|---|",
        f"| convolution | {c['setup_s']:.2f} | {c['integration_s']:.2f} | {c['us_per_step']:.2f} | {c['rtf']:.0f} |",
        f"| state-space | {s['setup_s']:.2f} | {s['integration_s']:.2f} | {s['us_per_step']:.2f} | {s['rtf']:.0f} |",
        "",
        (f"Integration: state-space **×{ru['integration_ratio']:.1f}** faster; setup + integration "
        f"×{ru['total_ratio']:.1f}. (µs/step is the run's average: the convolution's window fills over the "
        f"first {b50['kernel_duration_s']:.0f} s; the state-space setup includes its fit, section 2.)"),
        "",
        f"The two traces of the same sea after t = {COMPARE_FROM_S:.0f} s:",
        "",
        "| channel | std, convolution | std, state-space | ratio | RMS difference / std |",
        "|---|---|---|---|---|",
    ]
    for name, r in ru["trace_comparison"].items():
        lines.append(f"| {name} | {r['std_convolution']:.4g} | {r['std_state_space']:.4g} | "
                     f"{r['std_ratio']:.4f} | {r['rms_difference_over_std']:.2%} |")
    lines += [
        "",
        "## 2. Kernel build and state-space fit",
        "",
        ("| speed | STF terms [s] | `kernel_at_half_steps` [s] | lags | `radiation_system_matrix` fit [s] | "
        "states | orders HH / HP / PH / PP | max B / A error | passive |"),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in bu.values():
        o = r["orders"]
        passive = "yes" if r["passive"] else f"no (min eig ratio {r['min_eigenvalue_ratio']:.3g} at {r['omega_at_min_rad_s']:.2g} rad/s)"
        lines.append(f"| {r['speed_kn']:.0f} kn | {r['forward_speed_terms_s']:.3f} | {r['kernel_build_s']:.3f} | "
                     f"{r['kernel_lags']} | {r['fit_s']:.2f} | {r['n_states']} | "
                     f"{o['Heave-Heave']} / {o['Heave-Pitch']} / {o['Pitch-Heave']} / {o['Pitch-Pitch']} | "
                     f"{r['max_damping_error']:.2%} / {r['max_added_mass_error']:.2%} | {passive} |")
    lines += [
        "",
        (f"Tolerance {b50['tolerance']} (`hydro.state_space_tolerance`); the fit is ×"
         f"{b50['fit_s'] / b50['kernel_build_s']:.0f} the kernel build at {SPEED_KN:.0f} kn and "
         f"{b50['fit_s'] / s['setup_s']:.0%} of the state-space setup of section 1 (the {ru['duration_s']:.0f} s "
         f"wave table is most of the rest). The kernel is {b50['kernel_duration_s']:.0f} s at dt/2 "
         f"({b50['history_terms_per_step']} history terms per step); the state-space model adds "
         f"{b50['n_states']} states to the 6 of the craft. With one BLAS thread (the subprocess of section 4) "
         f"the {SPEED_KN:.0f} kn fit took {res['long']['fit_one_thread_s']:.2f} s, against {b50['fit_s']:.2f} s "
         "here with the default BLAS threads"
         + (" (the fit's small dense solves lose to thread contention on this shared 2-core machine)."
            if b50["fit_s"] > 1.2 * res["long"]["fit_one_thread_s"] else ".")),
        "",
        "## 3. RAOs from regular waves",
        "",
        (f"H = {ra['height_m']} m, wave periods {', '.join(f'{p:.2f}' for p in ra['periods_s'])} s, ramp "
        f"{RAO_RAMP_S:.0f} s, then {RAO_SETTLE_S[0]:.0f} s to settle (longer, up to {RAO_SETTLE_S[-1]:.0f} s, "
        f"until the state-space run's last two windows agree within {RAO_STEADY_TOL:.1%}; the convolution then "
        "runs the identical record) and two windows of whole encounter cycles "
        f"(≥ {RAO_MIN_CYCLES} cycles and ≥ {RAO_MIN_WINDOW_S:.0f} s each). The complex amplitude at the encounter "
        "frequency is fitted by least squares (mean + cos + sin) over the last window; heave in m per m of wave "
        "amplitude, pitch (bow down positive) in deg per m, phase against the wave elevation at the CG "
        "(fitted the same way). The last column: settle time, the largest amplitude change between the "
        "last two windows and the largest residual RMS / amplitude of the fit (harmonics, transients), "
        f"over both DOFs and models. Over all runs: change {ra['max_change_between_last_two_windows']:.1e}, "
        f"residual {ra['max_residual_over_amplitude']:.1e}."),
        "",
    ]
    for kn in RAO_SPEEDS_KN:
        lines += [f"**{kn:.0f} kn**", "",
                  ("| T [s] | ω_e [rad/s] | heave conv. | heave s-s | phase conv. / s-s [°] | "
                  "pitch conv. [°/m] | pitch s-s [°/m] | phase conv. / s-s [°] | settle [s]; change; residual |"),
                  "|---|---|---|---|---|---|---|---|---|"]
        for p in ra["periods_s"]:
            rc = next(r for r in ra["runs"] if r["speed_kn"] == kn and r["period_s"] == p and r["model"] == "convolution")
            rs = next(r for r in ra["runs"] if r["speed_kn"] == kn and r["period_s"] == p and r["model"] == "state-space")
            lines.append(
                f"| {p:.2f} | {rc['omega_e_rad_s']:.2f} | {rc['heave']['amplitude']:.4f} | {rs['heave']['amplitude']:.4f} | "
                f"{rc['heave']['phase_deg']:.1f} / {rs['heave']['phase_deg']:.1f} | "
                f"{rc['pitch']['amplitude']:.4f} | {rs['pitch']['amplitude']:.4f} | "
                f"{rc['pitch']['phase_deg']:.1f} / {rs['pitch']['phase_deg']:.1f} | {rs['settle_s']:.0f}; "
                f"{max(r[d]['change_from_previous_window'] for r in (rc, rs) for d in ('heave', 'pitch')):.0e}; "
                f"{max(r[d]['residual_over_amplitude'] for r in (rc, rs) for d in ('heave', 'pitch')):.0e} |")
        lines.append("")
    lines += [
        "Difference state-space − convolution, relative to the peak RAO of the convolution over these periods:",
        "",
        ("| speed | DOF | peak RAO (at T) | max abs amplitude diff / peak (at T) | max complex diff / peak | "
        "max phase diff [°] (RAO ≥ 10 % of peak; all) |"),
        "|---|---|---|---|---|---|",
    ]
    for r in ra["summary"].values():
        unit = "m/m" if r["dof"] == "heave" else "°/m"
        lines.append(f"| {r['speed_kn']:.0f} kn | {r['dof']} | {r['peak_rao']:.4f} {unit} ({r['period_at_peak_s']:.2f} s) | "
                     f"{r['max_amplitude_diff_over_peak']:.2%} ({r['period_at_max_amplitude_diff_s']:.2f} s) | "
                     f"{r['max_complex_diff_over_peak']:.2%} | {r['max_phase_diff_deg']:.2f}; {r['max_phase_diff_deg_all']:.2f} |")
    worst = max(r["max_complex_diff_over_peak"] for r in ra["summary"].values())
    rough = sorted({(r["speed_kn"], r["period_s"], d) for r in ra["runs"] for d in ("heave", "pitch")
                    if r[d]["residual_over_amplitude"] > 0.05})
    if rough:
        lines += ["", "Not a clean sinusoid (fit residual > 5 % of the amplitude, both models alike): "
                  + ", ".join(f"{d} at {kn:.0f} kn, T = {p:.2f} s" for kn, p, d in rough)
                  + ". The first-harmonic RAO is still compared over the identical record."]
    lines += [
        "",
        (f"Largest difference over both speeds and DOFs: **{worst:.2%} of the peak RAO** (complex, i.e. "
        f"amplitude and phase together). The {len(ra['runs'])} runs took {ra['wall_s']['convolution']:.1f} s "
        f"(convolution) and {ra['wall_s']['state-space']:.1f} s (state-space, each run refits) of wall time."),
        "",
        "## 4. A 3-hour sea state",
        "",
        f"State-space, the sea of section 1 sampled for {lo['duration_s']:.0f} s ({lo['n_wave_components']} "
        f"components), in a fresh process with one thread (numba's code is serial; BLAS held to one thread), "
        f"after a {WARMUP_S:.0f} s warm-up run, best of {lo['repeats']}; "
        + ("**measured** in full." if th["measured"] else
           f"**extrapolated** ×{th['factor']:.1f} from a {lo['duration_s']:.0f} s run (integration, wave table "
           "and arrays scale with the steps; the fit does not).")
        ,
        "",
        "| phase | wall [s] |",
        "|---|---|",
        f"| equilibrium | {lo['phases_s']['equilibrium_of']:.3f} |",
        f"| hydro file | {lo['phases_s']['load_hull_hydrodynamics']:.3f} |",
        f"| hydrodynamics + state-space fit (`attach_hydrodynamics`) | {th['fit_s']:.2f} |",
        f"| wave table ({th['wave_table_mb']:.0f} MB) | {th['wave_table_s']:.2f} |",
        f"| rest of setup (arrays) | {th['setup_s'] - th['fit_s'] - th['wave_table_s'] - lo['phases_s']['equilibrium_of'] - lo['phases_s']['load_hull_hydrodynamics']:.2f} |",
        f"| **setup** | **{th['setup_s']:.2f}** |",
        f"| **integration** ({lo['us_per_step']:.2f} µs/step) | **{th['integration_s']:.2f}** |",
        f"| **setup + integration** | **{th['total_s']:.2f}** |",
        "",
        (f"Outside `simulate`: import {lo['import_s']:.2f} s, first (warm-cache) call {lo['first_call_s']:.2f} s, "
        f"sampling the sea {lo['sea_components_s']:.3f} s. Peak RSS of the {lo['duration_s']:.0f} s run "
        f"{lo['peak_rss_mb']:.0f} MB "
        f"({lo['rss_after_warmup_mb']:.0f} MB after the warm-up; the run holds the wave table, the velocity "
        f"history {lo['velocity_mb']:.0f} MB and the log rows {lo['log_rows_mb']:.0f} MB, and `traces` wraps them)."),
        "",
    ]
    integ, setup, total = th["integration_s"], th["setup_s"], th["total_s"]
    if total <= GOAL_WALL_S:
        verdict = f"meets the {GOAL_WALL_S:.0f} s goal ({total:.1f} s)."
    elif integ <= GOAL_WALL_S:
        verdict = (f"misses the {GOAL_WALL_S:.0f} s goal by {total - GOAL_WALL_S:.1f} s ({total:.1f} s), and the "
                   f"integration alone ({integ:.1f} s) is within it: **the setup misses the goal**, "
                   f"{setup:.1f} s of which the wave table is {th['wave_table_s']:.1f} s and the fit "
                   f"{th['fit_s']:.1f} s.")
    else:
        verdict = (f"misses the {GOAL_WALL_S:.0f} s goal ({total:.1f} s): the integration alone takes {integ:.1f} s "
                   f"(×{integ / GOAL_WALL_S:.1f}), the setup {setup:.1f} s more.")
    fresh = total + lo["import_s"] + lo["first_call_s"]
    lines += [
        (f"Against the goal: the state-space 3-hour run {verdict} Of that, the setup is {setup / total:.0%} and "
        f"the wave table alone {th['wave_table_s'] / total:.0%}, against {integ / total:.0%} for the "
        "integration: the table is by far the largest phase of the setup. A fresh process also pays the import and the warm-cache first "
        f"call: {fresh:.1f} s from start to end ({'within' if fresh <= GOAL_WALL_S else 'over'} the goal). "
        "The convolution would take "
        f"{conv_3h:.0f} s to integrate the same 3 hours at its section-1 step cost "
        f"(×{conv_3h / GOAL_WALL_S:.1f} the goal)."),
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="300 s irregular run, 4 wave periods, 3 hours extrapolated from 1800 s (about 1 minute)")
    ap.add_argument("--long-duration", type=float, default=None,
                    help=f"length of the state-space long run [s] (default {THREE_HOURS_S:.0f}, quick 1800)")
    ap.add_argument("--child", choices=("warm", "long"), help=argparse.SUPPRESS)
    ap.add_argument("child_args", nargs="*", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child == "warm":
        child_warm()
        return
    if args.child == "long":
        child_long(*args.child_args)
        return

    repeats = 2 if args.quick else 3
    run_s = 300.0 if args.quick else RUN_S
    periods = np.linspace(2.5, 10.0, 4 if args.quick else 8)
    long_s = args.long_duration or (1800.0 if args.quick else THREE_HOURS_S)
    t_start = time.perf_counter()

    print("0/4 filling the numba cache (subprocess) ...", flush=True)
    _run_child("warm", child_env())
    res = {"machine": common.machine_info(untracked=False), "repeats": repeats,
           "case": {"vessel": VESSEL, "speed_kn": SPEED_KN, "spectrum": SPECTRUM, "hs_m": HS_M, "tp_s": TP_S,
                    "seed": SEED, "dt_s": DT_S, "log_rate_hz": LOG_RATE_HZ}}
    print(f"1/4 the same {run_s:.0f} s run with each model ...", flush=True)
    res["runs"] = measure_runs(run_s, repeats)
    print("2/4 kernel build and state-space fit ...", flush=True)
    res["build"] = measure_build((SPEED_KN, 0.0), repeats)
    print(f"3/4 RAOs ({len(periods)} periods x {len(RAO_SPEEDS_KN)} speeds x 2 models) ...", flush=True)
    res["rao"] = measure_raos(periods)
    print(f"4/4 state-space {long_s:.0f} s run (subprocess, one thread) ...", flush=True)
    res["long"] = measure_long(long_s, 1 if args.quick else 2)
    res["benchmark_wall_s"] = time.perf_counter() - t_start

    report = render(res)
    print("\n" + report)
    print(f"(benchmark wall time {res['benchmark_wall_s']:.0f} s)")
    common.write_results("bench_radiation", res, report)


if __name__ == "__main__":
    main()
