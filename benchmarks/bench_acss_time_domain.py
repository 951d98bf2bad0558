"""Time-domain cost of the air-cushion supported barge against its number of cushion modes.

``PYTHONPATH=. python benchmarks/bench_acss_time_domain.py [--quick]``

For 1, 5 and 15 lid modes (a piston; a piston and cosines to the 4th order along x;
and those times three across) of the one-cushion barge of Pinkster et al. (1998),
``ses_sim.acss``:

1. the cost of an RK4 step with the coupled radiation memory (direct convolution over
   a 10 s kernel), without it (a zero-lag kernel: the rest of the right-hand side), and
   a dense LTI RK4 step ``ẏ = A y + B u`` of the same state count, and the step with the
   memory as the states of the common-pole fit of the memory matrix
   (``memory="state-space"``, ``ses_sim.hydro.matrix_fit``), all timed alternately in this
   process (``bench_run.py``'s LTI steppers);
2. the real-time factor of a 60 s run in a regular head wave, the setup (kernels,
   layout) apart from the integration;
3. the heave, pitch and roll natural frequencies from free decays (convergence in the
   number of modes, in the time domain), with the convolution and with the state space.

Writes ``benchmarks/results/bench_acss_time_domain.{json,md}``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import bench_run
from common import best_times_interleaved, machine_info, machine_lines, versions, write_results
from ses_sim.acss import acss_model, decay_fit, simulate_acss, static_deflection
from ses_sim.assembly import compile_layout
from ses_sim.hydro import cushion_modes as cm
from ses_sim.waves import regular

OMEGA = np.concatenate([[0.25, 0.5, 0.75, 1.0, 1.5], np.arange(2.0, 7.801, 0.2)])
PANEL = 0.125
DT = 0.01
#: number of lid modes -> cosine orders (n_x, n_y)
MODES = {1: (0, 0), 5: (4, 0), 15: (4, 2)}
#: the state-space fit's B and A tolerances per set: the defaults where they are reached (1 mode), else
#: what is (5 and 15 modes: the lid modes' damping peaks at the top of the BEM range, docs/model.md;
#: with the damping tail's rows at weight 0.1, ``fit_memory_matrix(tail_weight=0.1)``, 5 modes reach the
#: defaults, 15 modes B 0.08 and A 0.2, not through ``acss_model``)
FIT_TOLERANCES = {1: (0.06, 0.10), 5: (0.2, 0.2), 15: (0.2, 0.2)}


def state_space_model(data, n_modes: int):
    tol, tol_a = FIT_TOLERANCES[n_modes]
    return acss_model(data, DT, memory="state-space", fit_tolerance=tol, fit_added_mass_tolerance=tol_a)


def step_costs(n_modes: int, n_steps: int, repeats: int) -> dict:
    n_x, n_y = MODES[n_modes]
    data = cm.solve_cushion_modes(cm.AcssBarge.pinkster_1998(1), OMEGA, PANEL, cache=True, n_x=n_x, n_y=n_y)
    t0 = time.perf_counter()
    model = acss_model(data, DT)
    setup = time.perf_counter() - t0
    layout = model.layout
    code = compile_layout(layout)
    n_dof, n_state = layout.n_dof, layout.n_fixed_states
    waves = np.zeros((2 * n_steps + 1, max(len(layout.wave_terms), 1)))
    y0 = model.rest_state()
    y0[layout.state("heave")] = 1e-3
    no_memory = np.zeros((1, n_dof, n_dof))
    t0 = time.perf_counter()
    ss_model = state_space_model(data, n_modes)
    ss_setup = time.perf_counter() - t0
    fit = ss_model.realization
    ss_code = ss_model.code
    ss_y0 = np.concatenate([y0, np.zeros(ss_model.n_memory_states)])

    def run(kernel):
        velocity = np.zeros((n_steps + 1, n_dof))
        log = np.empty((n_steps + 1, layout.n_out))
        status, _, _ = code.integrate_steps(y0.copy(), 0, n_steps, DT, waves, kernel, velocity, np.zeros((1, 1)),
                                            model.params, n_steps, log, True)
        assert status == 0

    def run_ss():
        velocity = np.zeros((n_steps + 1, n_dof))
        log = np.empty((n_steps + 1, layout.n_out))
        status, _, _ = ss_code.integrate_steps(ss_y0.copy(), 0, n_steps, DT, waves, ss_model.kernel_half, velocity,
                                               ss_model.radiation_ss, ss_model.params, n_steps, log, True)
        assert status == 0

    A, B = bench_run.stable_lti(n_state, waves.shape[1])
    lti = bench_run._lti_steppers()["columns"]
    At, Bt = np.ascontiguousarray(A.T), np.ascontiguousarray(B.T)
    lti(np.zeros(n_state), 0, 2, DT, At, Bt, waves)
    fns = {"memory": lambda: run(model.kernel_half), "no_memory": lambda: run(no_memory), "state_space": run_ss,
           "lti": lambda: lti(np.full(n_state, 1e-3), 0, n_steps, DT, At, Bt, waves)}
    best = best_times_interleaved(fns, repeats)
    us = {k: 1e6 * v / n_steps for k, v in best.items()}
    return {"n_modes": n_modes, "n_dof": n_dof, "n_states": n_state, "kernel_lags": model.kernel_half.shape[0],
            "setup_s": setup, "step_us": us["memory"], "step_no_memory_us": us["no_memory"],
            "lti_us": us["lti"], "ratio_lti": us["memory"] / us["lti"],
            "ratio_lti_no_memory": us["no_memory"] / us["lti"],
            "step_state_space_us": us["state_space"], "ratio_convolution_state_space": us["memory"] / us["state_space"],
            "ratio_state_space_no_memory": us["state_space"] / us["no_memory"],
            "fit_order": fit.order, "fit_states": fit.n_states, "fit_setup_s": ss_setup,
            "fit_damping_error": float(fit.damping_error.max()), "fit_added_mass_error": float(fit.added_mass_error.max()),
            "fit_tolerances": FIT_TOLERANCES[n_modes], "fit_passivity_ratio": fit.passivity_ratio,
            "ogilvie_added_mass": model.ogilvie.attrs["max_added_mass_error"]}


def decays(n_modes: int) -> dict:
    """Heave, pitch and roll natural frequencies from free decays with this many lid modes (time domain)."""
    n_x, n_y = MODES[n_modes]
    data = cm.solve_cushion_modes(cm.AcssBarge.pinkster_1998(1), OMEGA, PANEL, cache=True, n_x=n_x, n_y=n_y)
    models = {"": acss_model(data, DT), "ss_": state_space_model(data, n_modes)}
    out = {"n_modes": n_modes}
    for prefix, model in models.items():
        for dof, state, value in (("Heave", "heave", 0.005), ("Pitch", "pitch", 0.005), ("Roll", "roll", 0.01)):
            run = simulate_acss(model, 20.0, initial=static_deflection(data, dof, value))
            out[prefix + dof] = decay_fit(run.traces.time.values, run.traces[state].values)[0]
    return out


def real_time(n_modes: int) -> dict:
    n_x, n_y = MODES[n_modes]
    data = cm.solve_cushion_modes(cm.AcssBarge.pinkster_1998(1), OMEGA, PANEL, cache=True, n_x=n_x, n_y=n_y)
    t0 = time.perf_counter()
    model = acss_model(data, DT)
    setup = time.perf_counter() - t0
    sea = regular(0.02, 2 * np.pi / 4.3)
    simulate_acss(model, 1.0, sea=sea)                  # compile
    t0 = time.perf_counter()
    run = simulate_acss(model, 60.0, sea=sea, ramp_s=10.0)
    wall = time.perf_counter() - t0
    assert run.status == "completed", run.message
    return {"n_modes": n_modes, "setup_s": setup, "run_s": wall, "real_time_factor": 60.0 / wall}


def report(res: dict) -> str:
    lines = ["# The barge in the time domain: step cost against the number of cushion modes", "",
             "One-cushion barge of Pinkster et al. (1998), CI mesh (0.125 m lid panels), heave, roll and pitch with "
             "the lid modes, dt = 0.01 s, a 10 s kernel (direct convolution). Minimum of interleaved repeats of "
             f"{res['n_steps']} steps from rest: the convolution's sum lengthens over the first 1000 steps "
             "(the kernel's 10 s) and then stays at its full length.", ""]
    lines += machine_lines(res, "minimum of interleaved repeats")
    lines += ["| lid modes | DOFs | states | step [µs] | without memory [µs] | dense LTI RK4 [µs] | "
              "step / LTI | without memory / LTI | kernels' Ogilvie A error |", "|---|---|---|---|---|---|---|---|---|"]
    for c in res["steps"]:
        lines.append(f"| {c['n_modes']} | {c['n_dof']} | {c['n_states']} | {c['step_us']:.1f} | "
                     f"{c['step_no_memory_us']:.2f} | {c['lti_us']:.2f} | ×{c['ratio_lti']:.1f} | "
                     f"×{c['ratio_lti_no_memory']:.2f} | {c['ogilvie_added_mass']:.3f} |")
    lines += ["", "With the memory as the states of the common-pole fit of the memory matrix (`memory=\"state-space\"`, "
              "`ses_sim.hydro.matrix_fit`; B and A errors the worst entry's over its pair scale), timed in the same "
              "interleaved repeats:", "",
              "| lid modes | poles | memory states | fit B error | fit A error | tolerances (B, A) | "
              "Hermitian min/max | fit [s] | state-space step [µs] | convolution / state space | "
              "state space / without memory |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in res["steps"]:
        lines.append(f"| {c['n_modes']} | {c['fit_order']} | {c['fit_states']} | {c['fit_damping_error']:.3f} | "
                     f"{c['fit_added_mass_error']:.3f} | {c['fit_tolerances'][0]:g}, {c['fit_tolerances'][1]:g} | "
                     f"{c['fit_passivity_ratio']:+.3f} | {c['fit_setup_s']:.2f} | {c['step_state_space_us']:.2f} | "
                     f"×{c['ratio_convolution_state_space']:.1f} | ×{c['ratio_state_space_no_memory']:.2f} |")
    ratios = [c["ratio_lti_no_memory"] for c in res["steps"]]
    lines += ["", "The convolution's cost grows as the kernel lags times the square of the DOFs. Without it the "
              f"step costs ×{min(ratios):.1f}-{max(ratios):.1f} a dense LTI step of the same state count; most of "
              "that is the check of the gaps under the walls, one row of the gap matrix (every DOF) per lid "
              "panel along a wall at every stage. A state-space fit of the coupled memory (as the ship's "
              "radiation has) removes most of the rest: the pair fits of the lid modes did not reach "
              "the fit tolerance on this mesh, the common-pole matrix fit above reaches its default tolerances (B 0.06, A 0.10) with 1 mode and 0.2 with 5 and 15, the Hermitian part not passive. Not timed here (`fit_memory_matrix` alone, not through `acss_model`): with the damping tail's rows at weight 0.1 (`tail_weight=0.1`) 5 modes reach B 0.054 / A 0.086 at 12 poles and 15 modes B 0.066-0.082 / A 0.20 (A − A∞ of the y2 modes' pairs off by a near-constant 0.16-0.20 from 0.25 rad/s up); `passive=True` makes the Hermitian part PSD within 1e-3 (1 mode B 0.058 / A 0.072 at 8 poles, 5 modes B 0.065 / A 0.085 at 22). Decays against the convolution's below (docs/model.md, Cushion modes).",
              "", "Free-decay natural frequencies [rad/s] against the number of lid modes (Table I: heave 5.00, "
              "pitch 4.33, roll 2.96), and against the 15-mode set:", "",
              "| lid modes | heave | pitch | roll |", "|---|---|---|---|"]
    last = res["decays"][-1]
    for c in res["decays"]:
        lines.append(f"| {c['n_modes']} | " + " | ".join(
            f"{c[d]:.3f} ({100 * (c[d] / last[d] - 1):+.1f} %)" for d in ("Heave", "Pitch", "Roll")) + " |")
    lines += ["", "The same decays with the state-space memory, against the convolution's of the same set:", "",
              "| lid modes | heave | pitch | roll |", "|---|---|---|---|"]
    for c in res["decays"]:
        lines.append(f"| {c['n_modes']} | " + " | ".join(
            f"{c['ss_' + d]:.3f} ({100 * (c['ss_' + d] / c[d] - 1):+.2f} %)" for d in ("Heave", "Pitch", "Roll")) + " |")
    lines += ["", "| lid modes | setup [s] | 60 s regular wave [s] | real-time factor |", "|---|---|---|---|"]
    for c in res["real_time"]:
        lines.append(f"| {c['n_modes']} | {c['setup_s']:.2f} | {c['run_s']:.2f} | ×{c['real_time_factor']:.0f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    args = parser.parse_args()
    t_start = time.perf_counter()
    n_steps, repeats = (500, 3) if args.quick else (2000, 5)
    res = {"machine": machine_info(), "versions": versions(), "quick": args.quick, "n_steps": n_steps}
    res["steps"] = [step_costs(n, n_steps, repeats) for n in MODES]
    res["real_time"] = [real_time(n) for n in MODES]
    res["decays"] = [decays(n) for n in MODES]
    res["sources"] = {"changed_during_run": machine_info() != res["machine"]}
    res["total_wall_s"] = time.perf_counter() - t_start
    text = report(res)
    print(text)
    write_results("bench_acss_time_domain", res, text)


if __name__ == "__main__":
    main()
