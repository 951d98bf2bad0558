"""Statistics of a run and the tables the CLI prints."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .equilibrium import Equilibrium

MMWC_PA = 9.80665

#: (channel, label, scale, shown unit)
SUMMARY_ROWS = (
    ("heave", "heave (up +)", 1.0, "m"),
    ("pitch", "pitch (bow down +)", np.degrees(1.0), "deg"),
    ("p_cushion", "cushion pressure", 1.0, "Pa"),
    ("p_bag", "bag pressure", 1.0, "Pa"),
    ("acc_bow", "vertical acc. bow", 1.0, "m/s^2"),
    ("acc_cg", "vertical acc. CG", 1.0, "m/s^2"),
    ("acc_stern", "vertical acc. stern", 1.0, "m/s^2"),
    ("q_leak_bow", "leakage bow", 1.0, "m^3/s"),
    ("q_leak_stern", "leakage stern", 1.0, "m^3/s"),
)


def statistics(traces: xr.Dataset, after_s: float = 0.0) -> xr.Dataset:
    """Mean, standard deviation (RMS about the mean) and max |x| per channel after ``after_s``.

    Heave and pitch are measured from the equilibrium, so their RMS is about zero;
    pressures are fluctuations about their mean.
    """
    tr = traces.sel(time=slice(after_s, None))
    mean = tr.mean("time")
    return xr.concat([mean, tr.std("time"), abs(tr).max("time")], dim=xr.DataArray(["mean", "rms", "max_abs"], dims="stat"))


def equilibrium_table(eq: Equilibrium) -> str:
    rows = [
        ("sinkage (down +)", -eq.heave_m, "m"),
        ("trim (bow down +)", np.degrees(eq.trim_rad), "deg"),
        ("side-hull draft at CG", eq.draft_m, "m"),
        ("cushion pressure", eq.p_cushion_pa, f"Pa  ({eq.p_cushion_pa / MMWC_PA:.0f} mmWc)"),
        ("bag pressure", eq.p_bag_pa, f"Pa  ({eq.p_bag_pa / MMWC_PA:.0f} mmWc)"),
        ("gap bow / stern", f"{eq.output('gap_bow'):.4f} / {eq.output('gap_stern'):.4f}", "m"),
        ("fan flow cushion / bag", f"{eq.output('q_fan_cushion'):.2f} / {eq.output('q_fan_bag'):.2f}", "m^3/s"),
        ("leakage bow / stern", f"{eq.output('q_leak_bow'):.2f} / {eq.output('q_leak_stern'):.2f}", "m^3/s"),
        ("bag-to-cushion flow", eq.output("q_bag_to_cushion"), "m^3/s"),
        ("cushion air volume", eq.output("v_cushion"), "m^3"),
        ("weight on cushion", eq.output("f_cushion_heave") / eq.model.param("rigid_body.weight"), "(fraction)"),
    ]
    lines = ["static equilibrium (calm water):"]
    for label, value, unit in rows:
        if isinstance(value, float) and abs(value) < 1e-12:
            value = 0.0  # round-off of a symmetric solution, not a result
        v = f"{value:.4g}" if isinstance(value, float) else value
        lines.append(f"  {label:26s} {v:>16s} {unit}")
    return "\n".join(lines)


def summary_table(result) -> str:
    """The short table ``ses-sim run`` prints: equilibrium, then RMS and max per channel."""
    t_end = float(result.traces.time[-1])
    after = result.options.ramp_s if result.options.ramp_s < t_end else 0.0
    stats = statistics(result.traces, after_s=after)
    span = f"after the {after:g} s ramp" if after > 0 else "over the whole run"
    lines = [equilibrium_table(result.equilibrium), "",
             f"response {span} ({result.sea.kind} sea, {result.equilibrium.model.vessel.operation.speed_kn:g} kn):",
             f"  {'channel':26s} {'mean':>11s} {'RMS':>11s} {'max |x|':>11s}"]
    for name, label, scale, unit in SUMMARY_ROWS:
        m, r, x = (float(stats[name].sel(stat=s)) * scale for s in ("mean", "rms", "max_abs"))
        lines.append(f"  {label:26s} {m:11.4g} {r:11.4g} {x:11.4g} {unit}")
    t = result.timings
    if t.get("integration", 0) > 0:
        lines.append(f"\n  integration {t['integration']:.2f} s wall for {t_end:g} s simulated "
                     f"(real-time factor {t_end / t['integration']:.0f}); logging {t['logging']:.2f} s")
    return "\n".join(lines)
