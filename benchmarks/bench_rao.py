"""RAO sets: parallel against serial wall time, the linear model's cost, and the agreement table.

* A 30-frequency x 3-steepness time-domain RAO set of ses35 (50 kn, the CLI's
  default range and steepnesses 0.01, 0.03, 0.05) on 2 worker processes against the
  same set run serially in this process, in interleaved rounds, the medians compared
  (goal: ratio >= 1.8 on 2 cores).
* The linear frequency-domain model's time for the same 30 frequencies.
* Time domain (small amplitude, kA 0.0005) against the linear model at 0 and 50 kn on the
  BEM data, and at 50 kn above them up to 14 rad/s (the cushion resonance):
  the largest magnitude difference as a share of each channel's peak, and the largest
  phase difference where the response is above 5 % of its peak.

Results go to ``benchmarks/results/bench_rao.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_rao.py          # about 3 min on 2 cores
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).parent))
from common import machine_info, write_results  # noqa: E402

from ses_sim.hydro.complex_values import merge_complex  # noqa: E402
from ses_sim.analysis.linear import linear_rao  # noqa: E402
from ses_sim.analysis.rao import RaoOptions, default_frequencies, rao_set, wave_frequency_of  # noqa: E402
from ses_sim.config import load_vessel, with_value  # noqa: E402
from ses_sim.hull import cached_fit, load_hull_hydrodynamics, read_hull_data, speed_corrected  # noqa: E402
from ses_sim.equilibrium import equilibrium_of  # noqa: E402
from ses_sim import run as run_module  # noqa: E402

STEEPNESS = (0.01, 0.03, 0.05)
CHANNELS = ("heave", "pitch", "p_cushion", "p_bag", "acc_cg")


def _agreement(speed_kn: float, tail: bool = False, **hydro) -> dict:
    vessel = with_value(load_vessel("ses35"), "operation.speed_kn", speed_kn, "bench")
    for name, value in hydro.items():  # another fit tolerance or radiation model, for comparison
        vessel = with_value(vessel, f"hydro.{name}", value, "bench")
    g = vessel.environment.g_m_s2
    top = float(read_hull_data(vessel)[0].omega.max())
    we = np.linspace(top, 14.0, 12) if tail else np.linspace(0.4, top, 24)
    omega = wave_frequency_of(we, vessel.speed_m_s, g)
    lin = merge_complex(linear_rao(vessel, omega, above_data="tail" if tail else "refuse"))
    td = merge_complex(rao_set(vessel, omega, [0.0005], workers=2, progress=False)).isel(steepness=0)
    out = {"omega_e": [float(we[0]), float(we[-1])], "n": int(we.size)}
    for name in CHANNELS:
        a, b = lin[name].values, td[name].values
        peak = np.abs(a).max()
        err = np.abs(np.abs(b) - np.abs(a)) / peak
        big = np.abs(a) > 0.05 * peak
        out[name] = {"magnitude_share_of_peak": float(err.max()), "at_omega_e": float(we[err.argmax()]),
                     "phase_deg": float(np.abs(np.degrees(np.angle(b[big] / a[big]))).max())}
    eq = equilibrium_of(vessel)
    out["state_space_states"] = 0 if vessel.hydro.radiation == "convolution" else int(cached_fit(speed_corrected(load_hull_hydrodynamics(vessel, eq),
                                                                vessel.speed_m_s),
                                               vessel.hydro.state_space_tolerance).shape[0] - 2)
    return out


def _step_cost() -> dict:
    """Integration time per RK4 step [µs] at the old and the new default fit tolerance, side by side."""
    from ses_sim.run import RunOptions, irregular_head_sea, simulate

    options = RunOptions(duration_s=120.0, progress=False, keep_traces=False)
    vessels = {tol: with_value(load_vessel("ses35"), "hydro.state_space_tolerance", tol, "bench")
               for tol in (0.01, 0.005)}
    sea = irregular_head_sea(vessels[0.01], "jonswap", 0.5, 6.0, seed=1, options=options)
    best = {tol: np.inf for tol in vessels}
    for _ in range(8):  # the first round compiles and fits; alternate, keep the best
        for tol, v in vessels.items():
            best[tol] = min(best[tol], simulate(v, sea, options).timings["integration"] / (120.0 / 0.005))
    return {str(tol): 1e6 * t for tol, t in best.items()}


#: interleaved rounds of the serial and the parallel set
ROUNDS = 3


def main() -> None:
    vessel = load_vessel("ses35")
    omega = default_frequencies(vessel, 30)
    # warm: compile, fit, solve the equilibrium once (both timings below start warm)
    rao_set(vessel, omega[:2], [STEEPNESS[0]], workers=1, progress=False)
    # serial on one core: one BLAS thread, as each worker has (BLAS's threads gain nothing on
    # these small fits, and would let the "serial" run use both cores); ROUNDS interleaved
    # rounds, the medians compared; each run starts without the wave tables an earlier one
    # kept (the forked workers would inherit them)
    walls: dict[int, list[float]] = {1: [], 2: []}
    sets = {}
    for _ in range(ROUNDS):
        for workers in (1, 2):
            run_module._TABLES.clear()
            with threadpool_limits(1):
                t0 = time.perf_counter()
                sets[workers] = rao_set(vessel, omega, STEEPNESS, workers=workers, progress=False)
                walls[workers].append(time.perf_counter() - t0)
    serial, parallel = sets[1], sets[2]
    t_serial, t_parallel = float(np.median(walls[1])), float(np.median(walls[2]))
    same = bool(np.array_equal(serial.heave.values, parallel.heave.values, equal_nan=True))
    status = {str(s): int((parallel.status == s).sum()) for s in np.unique(parallel.status.values)}
    causes = {}  # what stopped the cases that did not complete
    for m in parallel.message.values[parallel.status.values != "completed"]:
        cause = "a keel out of the water" if "keel left" in m else "the wet deck in the water" if "wet deck" in m else m
        causes[cause] = causes.get(cause, 0) + 1
    t0 = time.perf_counter()
    linear_rao(vessel, omega, above_data="tail")
    t_linear = time.perf_counter() - t0
    agreement = {"0 kn": _agreement(0.0), "50 kn": _agreement(50.0),
                 "50 kn, above the BEM data (hull tails)": _agreement(50.0, tail=True),
                 "50 kn, the old default fit tolerance 0.01": _agreement(50.0, state_space_tolerance=0.01),
                 "50 kn, direct convolution": _agreement(50.0, radiation="convolution")}
    step_us = _step_cost()
    res = {"machine": machine_info(), "cases": int(omega.size * len(STEEPNESS)), "serial_s": t_serial,
           "parallel_2_s": t_parallel, "ratio": t_serial / t_parallel, "rounds": ROUNDS,
           "serial_rounds_s": walls[1], "parallel_2_rounds_s": walls[2],
           "round_ratios": [a / b for a, b in zip(walls[1], walls[2])], "same_results": same, "status": status,
           "stop_causes": causes, "linear_s": t_linear, "agreement": agreement, "step_us_by_tolerance": step_us, "options": repr(RaoOptions())}
    lines = [
        "# RAO sets: parallel against serial, the linear model, time domain against linear",
        "",
        f"ses35 at 50 kn, {omega.size} frequencies (encounter {float(parallel.omega_e[0]):.2g}–"
        f"{float(parallel.omega_e[-1]):.3g} rad/s, the CLI's default range) x steepnesses {', '.join(map(str, STEEPNESS))}: {res['cases']} regular-wave runs "
        f"({RaoOptions().settle_s:g} s settling + two windows of at least {RaoOptions().window_periods} periods). "
        f"Machine: {res['machine']['cpus']} CPUs (shared), commit {res['machine']['git_commit'][:10]}"
        f"{' (dirty tree)' if res['machine']['git_dirty'] else ''}.",
        "",
        f"| | wall [s], median of {ROUNDS} interleaved rounds | rounds |",
        "|---|---|---|",
        f"| serial (this process, one core: one BLAS thread) | {t_serial:.2f} | "
        f"{', '.join(f'{t:.2f}' for t in walls[1])} |",
        f"| 2 worker processes | {t_parallel:.2f} | {', '.join(f'{t:.2f}' for t in walls[2])} |",
        f"| **ratio** (goal ≥ 1.8) | **×{res['ratio']:.2f}** {'met' if res['ratio'] >= 1.8 else 'not met'} | "
        f"{', '.join(f'×{r:.2f}' for r in res['round_ratios'])} |",
        f"| linear model, same {omega.size} frequencies | {t_linear:.3f} |",
        "",
        f"Identical results serial and parallel: {same}. Case status: {status}; the stops, in the steeper waves near "
        f"the heave–pitch resonance: {causes or 'none'}.",
        "",
        "## Time domain (kA 0.0005) against the linear model",
        "",
        "| speed | ω_e [rad/s] | state-space states | channel | max magnitude error / peak | at ω_e | max phase error [deg] |",
        "|---|---|---|---|---|---|---|",
    ]
    for kn, a in agreement.items():
        for name in CHANNELS:
            c = a[name]
            lines.append(f"| {kn} | {a['omega_e'][0]:.2g}–{a['omega_e'][1]:.2g} ({a['n']}) | "
                         f"{a['state_space_states']} | {name} | {c['magnitude_share_of_peak']:.2%} | "
                         f"{c['at_omega_e']:.2f} | {c['phase_deg']:.2f} |")
    lines += ["", f"Step cost of the state-space run (integration per RK4 step, best of 8 alternating 120 s runs): "
              f"{step_us['0.01']:.2f} µs at the old tolerance 0.01, {step_us['0.005']:.2f} µs at the default 0.005 "
              f"(×{step_us['0.005'] / step_us['0.01']:.2f})."]
    lines += ["", "Criterion (issue 10): 0.5 % of the peak and 1° for heave, pitch and cushion pressure, on the "
              "BEM data. Above them the linear model continues A and B with the tails the kernels and the fit "
              "assume (B ∝ ω⁻³, A − A∞ ∝ ω⁻²); the cushion resonance of ses35 at 50 kn (8.9 rad/s) lies there."]
    report = "\n".join(lines) + "\n"
    write_results("bench_rao", res, report)
    print(report)


if __name__ == "__main__":
    main()
