"""What ses35's ride control does to the vertical accelerations at the bow, the CG and the stern.

Two seas at 50 kn, each run with the vent valves held shut (ride control off, the
shipped default) and with the controller on (the shipped gains):

* the default sea of ``ses-sim run`` (JONSWAP Hs 0.5 m, Tp 6 s, seed 1, 300 s);
* a regular head wave met at the cushion's heave resonance (1.42 Hz, 8.9 rad/s at
  50 kn: wave period 3.78 s), 0.1 m high, 120 s.

The statistics skip the first 20 s (ramp and start-up). Besides the RMS
accelerations (standard deviation about the mean) the report gives the cushion
pressure's RMS, the equilibrium sinkage with the bias opening, and the valves' mean
share of the fan flow. Results go to ``benchmarks/results/bench_ride_control.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_ride_control.py      # about 10 s
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ses_sim import waves
from ses_sim.config import load_vessel
from ses_sim.run import RunOptions, irregular_head_sea, simulate

SKIP_S = 20.0
CHANNELS = ("acc_bow", "acc_cg", "acc_stern", "p_cushion")
RESONANCE_PERIOD_S = 3.78  #: met at 8.9 rad/s (1.42 Hz, the heave free decay) at 50 kn
RESULTS = Path(__file__).parent / "results"


def _ride_control(vessel, enabled: bool):
    return vessel.model_copy(update={"ride_control": vessel.ride_control.model_copy(update={"enabled": enabled})})


def _statistics(vessel, sea, duration_s: float) -> dict:
    r = simulate(vessel, sea, RunOptions(duration_s=duration_s, progress=False))
    tr = r.traces.where(r.traces.time > SKIP_S, drop=True)
    out = {c: float(np.std(tr[c].values)) for c in CHANNELS}
    q_valves = sum(tr[f"q_vent_valve_{i}"].values for i in range(len(vessel.ride_control.valves)))
    out["valve_share_of_fan_flow"] = float(np.mean(q_valves) / np.mean(tr.q_fan_cushion.values))
    out["sinkage_m"] = -r.equilibrium.heave_m
    return out


def main() -> None:
    base = load_vessel("ses35")
    seas = {
        "default sea (JONSWAP Hs 0.5 m, Tp 6 s)": (irregular_head_sea(base, "jonswap", 0.5, 6.0, seed=1,
                                                                      options=RunOptions(duration_s=300.0)), 300.0),
        f"regular 0.1 m, T {RESONANCE_PERIOD_S} s (cushion resonance)": (waves.regular(0.1, RESONANCE_PERIOD_S),
                                                                         120.0),
    }
    results = {}
    for name, (sea, duration) in seas.items():
        results[name] = {state: _statistics(_ride_control(base, state == "on"), sea, duration)
                         for state in ("off", "on")}
        print(name, json.dumps(results[name], indent=1), flush=True)
    valves = [v.model_dump() for v in base.ride_control.valves]
    lines = [
        "# ses35 ride control: vertical accelerations with the vent valves off and on",
        "",
        f"ses35 at 50 kn, {len(valves)} vent valves at x = "
        + ", ".join(f"{v['x_m']:g} m" for v in valves)
        + f" (max {valves[0]['max_area_m2']} m², bias {valves[0]['bias_area_m2']} m², "
          f"K_p {valves[0]['pressure_gain_m2_pa']:g} m²/Pa, K_a {valves[0]['acceleration_gain_m2_s2_m']:g} m²/(m/s²)). "
          f"RMS about the mean after the first {SKIP_S:.0f} s.",
        "",
        "| sea | channel | off | on | change |",
        "|---|---|---|---|---|",
    ]
    for name, r in results.items():
        for c in CHANNELS:
            unit = "Pa" if c == "p_cushion" else "m/s²"
            lines.append(f"| {name} | RMS {c} [{unit}] | {r['off'][c]:.3g} | {r['on'][c]:.3g} | "
                         f"{r['on'][c] / r['off'][c] - 1:+.0%} |")
        lines.append(f"| {name} | valve outflow / fan flow | {r['off']['valve_share_of_fan_flow']:.1%} | "
                     f"{r['on']['valve_share_of_fan_flow']:.1%} | |")
    any_sea = next(iter(results.values()))
    lines += ["", f"Equilibrium sinkage: {any_sea['off']['sinkage_m'] * 1e3:.1f} mm with the valves shut, "
              f"{any_sea['on']['sinkage_m'] * 1e3:.1f} mm with the bias opening (the fans' air leaves through "
              "the valves too, so the seal gaps close a little)."]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_ride_control.json").write_text(json.dumps({"valves": valves, "results": results}, indent=1))
    (RESULTS / "bench_ride_control.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
