"""The cushion-generated waves on ses35: their effect on the RAOs, and their cost.

``PYTHONPATH=. python benchmarks/bench_cushion_waves.py [--quick]``

1. ``ses35`` at 50 kn, the linear model (``ses_sim.analysis.linear``) with
   ``cushion.water_response = "incident"``, ``"strip2d"`` (the 2-D pressure-strip
   response of the water under the cushion, the deep-wall limit) and ``"patch3d"`` (the
   3-D free patch, no walls), both by ``ses_sim.subsystems.cushion_waves``, and the strip
   with its end elevations also at the seals (``cushion.seal_water = "cushion_waves"``): heave, pitch,
   cushion pressure and bow acceleration RAOs over encounter frequency, their peaks
   (over the whole range and near the cushion mode, 6-10.5 rad/s) and largest
   differences, and the cushion mode (``natural_modes``); a figure in the manner of
   Moulijn (1997), Figs. 10-11 (with and without the interaction);
2. the cost: the setup of each fit (its transfer function and vector fit, uncached),
   and a 300 s irregular-sea run with each model, timed alternately, and the
   real-time factors.

Writes ``benchmarks/results/bench_cushion_waves.{json,md,png}``.
"""

from __future__ import annotations

import argparse
import time

import matplotlib
import numpy as np

from common import RESULTS, best_times_interleaved, machine_info, machine_lines, versions, write_results
from ses_sim.analysis.linear import linear_rao, natural_modes
from ses_sim.config import load_vessel, with_value
from ses_sim.run import RunOptions, irregular_head_sea, simulate
from ses_sim.subsystems import cushion_waves

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

CHANNELS = {"heave": "heave [m/m]", "pitch": "pitch [rad/m]", "p_cushion": "p_cushion [Pa/m]",
            "acc_bow": "bow acceleration [m/s²/m]"}
G = 9.81


def _complex(ds, name):
    return ds[name].sel(complex="re").values + 1j * ds[name].sel(complex="im").values


MODELS = ("incident", "strip2d", "patch3d", "strip2d_seals")
#: each model's config entries
OVERRIDES = {"incident": {}, "strip2d": {"cushion.water_response": "strip2d"},
             "patch3d": {"cushion.water_response": "patch3d"},
             "strip2d_seals": {"cushion.water_response": "strip2d", "cushion.seal_water": "cushion_waves"}}
LABELS = {"incident": "without the water's response", "strip2d": "2-D strip (deep walls)",
          "patch3d": "3-D free patch (no walls)", "strip2d_seals": "2-D strip, also at the seals"}
#: the band of the cushion mode's peaks [rad/s]
MODE_BAND = (6.0, 10.5)


def raos(vessels: dict, omega_e: np.ndarray) -> dict:
    speed = vessels["incident"].speed_m_s
    omega = (-1 + np.sqrt(1 + 4 * speed * omega_e / G)) / (2 * speed / G)
    out = {k: {ch: _complex(linear_rao(v, omega, above_data="tail"), ch) for ch in CHANNELS}
           for k, v in vessels.items()}
    band = (omega_e >= MODE_BAND[0]) & (omega_e <= MODE_BAND[1])
    summary = {}
    for ch in CHANNELS:
        base = np.abs(out["incident"][ch])
        summary[ch] = {}
        for k in MODELS:
            a = np.abs(out[k][ch])
            diff = np.abs(out[k][ch] - out["incident"][ch])
            summary[ch][k] = {"peak": float(a.max()), "at": float(omega_e[a.argmax()]),
                              "peak_mode_band": float(a[band].max()),
                              "at_mode_band": float(omega_e[band][a[band].argmax()]),
                              "max_difference_of_peak": float(diff.max() / base.max()),
                              "at_max_difference": float(omega_e[diff.argmax()])}
    modes = {}
    for k, v in vessels.items():
        # the lightly damped eigenvalue nearest the cushion-pressure RAO's peak in the mode band
        # (a model's water states add eigenvalues of their own in the band)
        peak = summary["p_cushion"][k]["at_mode_band"]
        found = [lam for lam, _ in natural_modes(v) if 5 < abs(lam.imag) < 12 and -lam.real / abs(lam) < 0.3]
        lam = min(found, key=lambda z: abs(abs(z.imag) - peak))
        modes[k] = {"omega_rad_s": abs(lam.imag), "zeta": -lam.real / abs(lam)}
    return {"omega_e": omega_e.tolist(), "curves": {k: {ch: np.abs(v).tolist() for ch, v in c.items()}
                                                     for k, c in out.items()},
            "summary": summary, "cushion_mode": modes}


def figure(res: dict, path) -> None:
    w = np.array(res["omega_e"])
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, (ch, label) in zip(axes.ravel(), CHANNELS.items()):
        for k, style in zip(MODELS, ("-", "--", "-.", ":")):
            ax.plot(w, res["curves"][k][ch], style, label=LABELS[k])
        ax.set(ylabel=label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set(xlabel="encounter frequency ω_e [rad/s]")
    axes[0, 0].legend()
    fig.suptitle("ses35 at 50 kn, linear model: the water's response to the cushion pressure, four models")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def setup_cost(vessels: dict) -> dict:
    """Wall time of each fit from nothing (transfer function on the fit grid, vector fit), and its order and error."""
    out = {}
    for k in ("strip2d", "patch3d"):
        cushion_waves._fit.cache_clear()
        t0 = time.perf_counter()
        fit = cushion_waves.fit_for_vessel(vessels[k], k)
        out[k] = {"wall_s": time.perf_counter() - t0, "order": fit.order, "max_rel_error": fit.max_rel_error,
                  "n_omega": cushion_waves.N_OMEGA[k]}
    # the seals' share: the two end elevations' fits (the volume's is the strip's)
    cushion_waves._end_fits.cache_clear()
    t0 = time.perf_counter()
    fits = cushion_waves.end_fits_for_vessel(vessels["strip2d_seals"])
    out["strip2d_seals"] = {"wall_s": time.perf_counter() - t0, "order": sum(f.order for f in fits.values()),
                            "max_rel_error": max(f.max_rel_error for f in fits.values()),
                            "n_omega": cushion_waves.N_OMEGA["strip2d"]}
    return out


def cost(vessels: dict, duration_s: float, repeats: int) -> dict:
    options = RunOptions(duration_s=duration_s, dt_s=0.005, progress=False)
    sea = irregular_head_sea(vessels["incident"], "jonswap", 0.5, 6.0, seed=1, options=options)
    for v in vessels.values():                    # compile and fit outside the timing
        simulate(v, sea, RunOptions(duration_s=1.0, progress=False))
    best = best_times_interleaved({k: (lambda v=v: simulate(v, sea, options)) for k, v in vessels.items()}, repeats)
    return {"duration_s": duration_s, "wall_s": best,
            "ratio": {k: best[k] / best["incident"] for k in MODELS[1:]},
            "real_time_factor": {k: duration_s / best[k] for k in MODELS}}


def report(res: dict) -> str:
    lines = ["# Cushion-generated waves on ses35 (50 kn): effect on the RAOs, and cost", ""]
    lines += machine_lines(res, "minimum of interleaved repeats")
    lines += ["Linear model over ω_e = 0.5-16 rad/s (the hull's coefficients continued above the BEM data), "
              "`cushion.water_response` `incident`, `strip2d` (the 2-D strip: the limit of infinitely deep side "
              "walls), `patch3d` (the 3-D free patch, 8 m × 28 m, no walls), and `strip2d_seals` (the strip, "
              "with its end elevations also in the seal gaps and the wet-deck clearance: `cushion.seal_water = "
              "\"cushion_waves\"`). The time loop gives the linear model's within 1 % with each "
              "(tests/test_cushion_water_response.py, tests/test_cushion_wave_seals.py). Peak [at ω_e rad/s], over "
              f"the whole range and near the cushion mode ({MODE_BAND[0]:g}-{MODE_BAND[1]:g} rad/s):", "",
              "| channel | " + " | ".join(MODELS) + " | " + " | ".join(f"{k}, mode band" for k in MODELS) + " |",
              "|---|" + "---|" * (2 * len(MODELS))]
    for ch, s in res["raos"]["summary"].items():
        whole = " | ".join(f"{s[k]['peak']:.4g} [{s[k]['at']:.2f}]" for k in MODELS)
        band = " | ".join(f"{s[k]['peak_mode_band']:.4g} [{s[k]['at_mode_band']:.2f}]" for k in MODELS)
        lines.append(f"| {ch} | {whole} | {band} |")
    lines += ["", "Largest difference from `incident` / its peak [at ω_e]: " + "; ".join(
        f"{ch} " + ", ".join(f"{s[k]['max_difference_of_peak']:.3f} [{s[k]['at_max_difference']:.2f}] ({k})"
                             for k in MODELS[1:])
        for ch, s in res["raos"]["summary"].items()) + "."]
    m = res["raos"]["cushion_mode"]
    lines += ["", "Cushion mode (natural_modes, the coupled eigenvalue): " + "; ".join(
        f"{k} {m[k]['omega_rad_s']:.3f} rad/s, ζ {m[k]['zeta']:.3f}" for k in MODELS) + ".", "",
              "![RAOs, four models](bench_cushion_waves.png)", ""]
    su = res["setup"]
    lines += ["Setup (the fit from nothing, once per process and speed, then cached): " + "; ".join(
        f"{k} {su[k]['wall_s']:.2f} s ({su[k]['n_omega']} frequencies, order {su[k]['order']}, "
        f"{100 * su[k]['max_rel_error']:.2f} %)" for k in MODELS[1:])
              + " (strip2d_seals: its two end elevations' fits, beside the strip's own).", ""]
    c = res["cost"]
    lines += [f"Run cost: a {c['duration_s']:g} s JONSWAP run (Hs 0.5 m, Tp 6 s) end to end takes "
              + ", ".join(f"×{c['ratio'][k]:.2f} with {k} ({c['wall_s'][k]:.2f} s)" for k in MODELS[1:])
              + f" against {c['wall_s']['incident']:.2f} s without; real-time factors "
              + ", ".join(f"{k} ×{c['real_time_factor'][k]:.0f}" for k in MODELS) + "."]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a shorter run, fewer repeats")
    args = parser.parse_args()
    t0 = time.perf_counter()
    base = load_vessel("ses35")
    vessels = {}
    for k in MODELS:
        vessels[k] = base
        for key, value in OVERRIDES[k].items():
            vessels[k] = with_value(vessels[k], key, value, "bench")
    res = {"machine": machine_info(), "versions": versions(), "quick": args.quick}
    res["setup"] = setup_cost(vessels)
    res["raos"] = raos(vessels, np.linspace(0.5, 16.0, 311))
    figure(res["raos"], RESULTS / "bench_cushion_waves.png")
    res["cost"] = cost(vessels, 60.0 if args.quick else 300.0, 2 if args.quick else 3)
    res["sources"] = {"changed_during_run": machine_info() != res["machine"]}
    res["total_wall_s"] = time.perf_counter() - t0
    text = report(res)
    print(text)
    write_results("bench_cushion_waves", res, text)


if __name__ == "__main__":
    main()
