"""The cushion-generated waves on ses35: their effect on the RAOs, and their cost.

``PYTHONPATH=. python benchmarks/bench_cushion_waves.py [--quick]``

1. ``ses35`` at 50 kn, the linear model (``ses_sim.analysis.linear``) with
   ``cushion.water_response = "incident"`` and ``"strip2d"`` (the 2-D pressure-strip
   response of the water under the cushion, ``ses_sim.subsystems.cushion_waves``):
   heave, pitch, cushion pressure and bow acceleration RAOs over encounter frequency,
   their peaks and largest differences, and the cushion mode (``natural_modes``); a
   figure in the manner of Moulijn (1997), Figs. 10-11 (with and without the
   interaction);
2. the cost: a 300 s irregular-sea run with and without, timed alternately, and the
   real-time factor with the interaction on.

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

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

CHANNELS = {"heave": "heave [m/m]", "pitch": "pitch [rad/m]", "p_cushion": "p_cushion [Pa/m]",
            "acc_bow": "bow acceleration [m/s²/m]"}
G = 9.81


def _complex(ds, name):
    return ds[name].sel(complex="re").values + 1j * ds[name].sel(complex="im").values


def raos(vessels: dict, omega_e: np.ndarray) -> dict:
    speed = vessels["incident"].speed_m_s
    omega = (-1 + np.sqrt(1 + 4 * speed * omega_e / G)) / (2 * speed / G)
    out = {k: {ch: _complex(linear_rao(v, omega, above_data="tail"), ch) for ch in CHANNELS}
           for k, v in vessels.items()}
    summary = {}
    for ch in CHANNELS:
        a, b = np.abs(out["incident"][ch]), np.abs(out["strip2d"][ch])
        diff = np.abs(out["strip2d"][ch] - out["incident"][ch])
        summary[ch] = {"peak_incident": float(a.max()), "at_incident": float(omega_e[a.argmax()]),
                       "peak_strip2d": float(b.max()), "at_strip2d": float(omega_e[b.argmax()]),
                       "max_difference_of_peak": float(diff.max() / a.max()),
                       "at_max_difference": float(omega_e[diff.argmax()])}
    modes = {}
    for k, v in vessels.items():
        found = [lam for lam, _ in natural_modes(v) if 5 < abs(lam.imag) < 10 and -lam.real / abs(lam) < 0.3]
        modes[k] = {"omega_rad_s": abs(found[0].imag), "zeta": -found[0].real / abs(found[0])}
    return {"omega_e": omega_e.tolist(), "curves": {k: {ch: np.abs(v).tolist() for ch, v in c.items()}
                                                     for k, c in out.items()},
            "summary": summary, "cushion_mode": modes}


def figure(res: dict, path) -> None:
    w = np.array(res["omega_e"])
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, (ch, label) in zip(axes.ravel(), CHANNELS.items()):
        for k, style in (("incident", "-"), ("strip2d", "--")):
            ax.plot(w, res["curves"][k][ch], style, label={"incident": "without the water's response",
                                                          "strip2d": "with it (2-D strip)"}[k])
        ax.set(ylabel=label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set(xlabel="encounter frequency ω_e [rad/s]")
    axes[0, 0].legend()
    fig.suptitle("ses35 at 50 kn, linear model: with and without the cushion-generated waves")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cost(vessels: dict, duration_s: float, repeats: int) -> dict:
    options = RunOptions(duration_s=duration_s, dt_s=0.005, progress=False)
    sea = irregular_head_sea(vessels["incident"], "jonswap", 0.5, 6.0, seed=1, options=options)
    for v in vessels.values():                    # compile and fit outside the timing
        simulate(v, sea, RunOptions(duration_s=1.0, progress=False))
    best = best_times_interleaved({k: (lambda v=v: simulate(v, sea, options)) for k, v in vessels.items()}, repeats)
    return {"duration_s": duration_s, "wall_s": best, "ratio": best["strip2d"] / best["incident"],
            "real_time_factor_strip2d": duration_s / best["strip2d"]}


def report(res: dict) -> str:
    lines = ["# Cushion-generated waves on ses35 (50 kn): effect on the RAOs, and cost", ""]
    lines += machine_lines(res, "minimum of interleaved repeats")
    lines += ["Linear model over ω_e = 0.5-16 rad/s (the hull's coefficients continued above the BEM data), "
              "`cushion.water_response` `incident` against `strip2d`. The time loop gives the same within 1 % "
              "(tests/test_cushion_water_response.py).", "",
              "| channel | peak without [at ω_e] | peak with [at ω_e] | largest difference / peak [at ω_e] |",
              "|---|---|---|---|"]
    for ch, s in res["raos"]["summary"].items():
        lines.append(f"| {ch} | {s['peak_incident']:.4g} [{s['at_incident']:.2f}] | {s['peak_strip2d']:.4g} "
                     f"[{s['at_strip2d']:.2f}] | {s['max_difference_of_peak']:.3f} [{s['at_max_difference']:.2f}] |")
    m = res["raos"]["cushion_mode"]
    lines += ["", f"Cushion mode (natural_modes): {m['incident']['omega_rad_s']:.3f} rad/s, ζ "
              f"{m['incident']['zeta']:.3f} without; {m['strip2d']['omega_rad_s']:.3f} rad/s, ζ "
              f"{m['strip2d']['zeta']:.3f} with the water's response.", "",
              "![RAOs with and without](bench_cushion_waves.png)", "",
              f"Cost: a {res['cost']['duration_s']:g} s JONSWAP run (Hs 0.5 m, Tp 6 s) end to end takes "
              f"×{res['cost']['ratio']:.2f} with the interaction on "
              f"({res['cost']['wall_s']['strip2d']:.2f} s against {res['cost']['wall_s']['incident']:.2f} s): "
              f"×{res['cost']['real_time_factor_strip2d']:.0f} real time."]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a shorter run, fewer repeats")
    args = parser.parse_args()
    t0 = time.perf_counter()
    base = load_vessel("ses35")
    vessels = {"incident": base, "strip2d": with_value(base, "cushion.water_response", "strip2d", "bench")}
    res = {"machine": machine_info(), "versions": versions(), "quick": args.quick}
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
