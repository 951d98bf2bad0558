"""Statistics of a run and the tables the CLI prints."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from .equilibrium import Equilibrium

if TYPE_CHECKING:
    import xarray as xr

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


#: the statistics :class:`RunningStatistics` keeps of each channel, in the order of ``_Moments.result``
STATS = ("mean", "rms", "max_abs", "min", "share_nonpositive")


class RunningStatistics:
    """Mean, RMS about the mean and max |x| of every channel, accumulated block by block.

    Samples before ``after_s`` (the ramp) are left out, unless the run ends before
    it, in which case the whole run is used. Heave and pitch are measured from the
    equilibrium; pressures fluctuate about their mean. The sums
    are shifted by the first sample of each channel, so that the variance of a
    channel with a large mean (the pressures) keeps its digits.
    """

    def __init__(self, names, after_s: float = 0.0) -> None:
        self.names = tuple(names)
        self.after_s = after_s
        self._all = _Moments(len(self.names))
        self._after = _Moments(len(self.names))
        self.t_end = 0.0

    def update(self, time_s: np.ndarray, rows: np.ndarray) -> None:
        if time_s.size == 0:
            return
        self.t_end = float(time_s[-1])
        self._all.add(rows, 0)
        self._after.add(rows, int(np.searchsorted(time_s, self.after_s)))  # the times ascend

    @property
    def span_after_s(self) -> float:
        """Start of the window the statistics cover [s] (0 if the run ended before the ramp did)."""
        return self.after_s if self._after.n > 0 else 0.0

    def values(self, whole_run: bool = False) -> dict[str, dict[str, float]]:
        """The statistics by channel and ``STATS`` name (plain floats: the CLI's table needs no xarray).
        After the ramp, or over the ``whole_run``."""
        m = self._after if self._after.n > 0 and not whole_run else self._all
        columns = m.result()
        return {name: {stat: float(c[i]) for stat, c in zip(STATS, columns)} for i, name in enumerate(self.names)}

    def dataset(self, whole_run: bool = False) -> xr.Dataset:
        """The statistics as a dataset: one variable per channel along ``stat`` = mean, rms,
        max_abs, min and share_nonpositive (the share of samples at or below zero: a closed
        seal gap, a keel out of the water). After the ramp, or over the ``whole_run``."""
        import xarray as xr

        data = {name: ("stat", list(by_stat.values())) for name, by_stat in self.values(whole_run).items()}
        return xr.Dataset(data, coords={"stat": list(STATS)})


class _Moments:
    def __init__(self, n: int) -> None:
        self.n = 0
        self.shift = np.zeros(n)
        self.s1 = np.zeros(n)
        self.s2 = np.zeros(n)
        self.max_abs = np.zeros(n)
        self.min = np.full(n, np.inf)
        self.nonpositive = np.zeros(n)

    def add(self, rows: np.ndarray, first: int) -> None:
        """Add ``rows[first:]``."""
        if rows.shape[0] <= first:
            return
        if self.n == 0:
            self.shift = rows[first].copy()
        self.n += rows.shape[0] - first
        _accumulate(np.ascontiguousarray(rows), first, self.shift, self.s1, self.s2, self.max_abs, self.min,
                    self.nonpositive)

    def result(self) -> tuple[np.ndarray, ...]:
        n = max(self.n, 1)
        mean_d = self.s1 / n
        var = np.maximum(self.s2 / n - mean_d * mean_d, 0.0)
        return self.shift + mean_d, np.sqrt(var), self.max_abs, self.min, self.nonpositive / n


@njit(cache=True)
def _accumulate(rows, first, shift, s1, s2, max_abs, minimum, nonpositive):
    """The moments of ``rows[first:]`` added in place, in one pass (numpy's reductions took six, a
    sixth of a 3-hour run's logging time). The block's sums are formed apart and then added, so
    that the totals of a long run keep their digits."""
    b1 = np.zeros(rows.shape[1])
    b2 = np.zeros(rows.shape[1])
    for r in range(first, rows.shape[0]):
        for c in range(rows.shape[1]):
            x = rows[r, c]
            d = x - shift[c]
            b1[c] += d
            b2[c] += d * d
            max_abs[c] = max(max_abs[c], abs(x))
            minimum[c] = min(minimum[c], x)
            if x <= 0.0:
                nonpositive[c] += 1.0
    s1 += b1
    s2 += b2


def equilibrium_table(eq: Equilibrium) -> str:
    rows = [
        ("sinkage (down +)", -eq.heave_m, "m"),
        ("trim (bow down +)", np.degrees(eq.trim_rad), "deg"),
        ("side hulls", f"{eq.model.vessel.hull.kind}, {eq.model.vessel.hull.restoring}", "restoring"),
        ("water under the cushion", eq.model.vessel.cushion.water_response, "(cushion.water_response)"),
        ("water at the seals", eq.model.vessel.cushion.seal_water, "(cushion.seal_water)"),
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


#: the nonlinear hull force may depart from its linearisation by this share of the buoyancy at rest
#: before the summary says the motion left the linear hull model's range
LINEAR_RANGE_SHARE = 0.1


def linear_range_line(departure_n: float, buoyancy_n: float, keel_out_share: float) -> str:
    """The summary's line on how far the nonlinear hull restoring went beyond its linearisation.

    The motion left the linear hull model's range when the heave force departed from its
    linearisation by more than :data:`LINEAR_RANGE_SHARE` of the buoyancy at rest, or a keel
    left the water at a hull end or a seal station (``keel_out_share`` of the time).
    """
    share = departure_n / buoyancy_n if buoyancy_n > 0.0 else float("inf")
    if share > LINEAR_RANGE_SHARE or keel_out_share > 0.0:
        why = [f"beyond {LINEAR_RANGE_SHARE:.0%}"] if share > LINEAR_RANGE_SHARE else []
        why += [f"a keel out of the water {keel_out_share:.1%} of the time"] if keel_out_share > 0.0 else []
        verdict = f"{' and '.join(why)}: the motion left the range where the linear hull model holds"
    else:
        verdict = f"within {LINEAR_RANGE_SHARE:.0%}, keels immersed: the linear hull model would be close"
    return (f"  {'hull force beyond linear':26s} up to {departure_n / 1e3:.3g} kN over the run, {share:.1%} of "
            f"the hulls' buoyancy at rest ({verdict})")


def summary_table(result) -> str:
    """The short table ``ses-sim run`` prints: equilibrium, then RMS and max per channel.

    From the statistics the run accumulated (:class:`RunningStatistics`): the run
    need not keep its traces.
    """
    t_end = result.statistics.t_end
    after = result.statistics.span_after_s
    stats = result.statistics.values()
    span = f"after the {after:g} s ramp" if after > 0 else "over the whole run"
    lines = [equilibrium_table(result.equilibrium), "",
             f"response {span} ({result.sea.kind} sea, {result.equilibrium.model.vessel.operation.speed_kn:g} kn):",
             f"  {'channel':26s} {'mean':>11s} {'RMS':>11s} {'max |x|':>11s}"]
    for name, label, scale, unit in SUMMARY_ROWS:
        m, r, x = (stats[name][s] * scale for s in ("mean", "rms", "max_abs"))
        lines.append(f"  {label:26s} {m:11.4g} {r:11.4g} {x:11.4g} {unit}")
    def stat(name: str, what: str) -> float:
        return stats[name][what] if name in stats else float("nan")

    lines.append(f"  {'seals closed (no gap)':26s} bow {stat('gap_bow', 'share_nonpositive'):.1%}, "
                 f"stern {stat('gap_stern', 'share_nonpositive'):.1%} of the time")
    if "keel_immersion_fwd" in stats and result.equilibrium.model.vessel.hydro.enabled:
        lines.append(f"  {'keel out of the water':26s} at the bow end {stat('keel_immersion_fwd', 'share_nonpositive'):.1%}, "
                     f"at the stern end {stat('keel_immersion_aft', 'share_nonpositive'):.1%}, at any station "
                     f"checked {stat('keel_immersion_least', 'share_nonpositive'):.1%} of the time")
    if "f_hydrostatic_nonlinear" in stats:
        # over the whole run: a free decay's largest excursion comes before the ramp ends
        whole = result.statistics.values(whole_run=True)
        lines.append(linear_range_line(
            whole["f_hydrostatic_nonlinear"]["max_abs"], result.equilibrium.output("f_hydrostatic_heave"),
            whole["keel_immersion_least"]["share_nonpositive"]))
    lines.append(f"  {'wet-deck clearance':26s} least {stat('wet_deck_clearance', 'min'):.3g} m")
    par = result.sea.parameters
    if "spectrum" in par and "hs_m" in par:
        from .waves import sea_statistics, spectrum_statistics

        made = sea_statistics(result.sea)
        asked = spectrum_statistics(par["spectrum"], float(par["hs_m"]), float(par["tp_s"]), float(par["gamma"]))
        lines.append(f"  {'sea as made / asked':26s} Hs {made['hs_m']:.3g} / {asked['hs_m']:.3g} m "
                     f"({made['hs_m'] / asked['hs_m'] - 1.0:+.0%}), Tz {made['tz_s']:.3g} / {asked['tz_s']:.3g} s, "
                     f"Tp {made['tp_s']:.3g} / {float(par['tp_s']):.3g} s "
                     f"(the spectrum is cut where the step and the hydro data carry it)")
        # and the record the run met: a statistic that wants some peak periods of it
        if t_end - after >= 5.0 * float(par["tp_s"]):
            lines.append(f"  {'wave height 4σ at the CG':26s} {4.0 * stat('wave_cg', 'rms'):.3g} m over the record")
    t = result.timings
    if t.get("integration", 0) > 0:
        lines.append(f"\n  integration {t['integration']:.2f} s wall for {t_end:g} s simulated "
                     f"(real-time factor {t_end / t['integration']:.0f}); logging {t['logging']:.2f} s")
    return "\n".join(lines)
