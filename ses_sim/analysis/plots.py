"""Figures of the analyses (matplotlib's object API on the Agg canvas: no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: the RAO panels (after Moulijn's Figs. 4–9): variable, how it is shown, label
RAO_PANELS = (
    ("heave", "first", 1.0, "heave / ζa [m/m]"),
    ("pitch", "first", np.degrees(1.0), "pitch / ζa [deg/m]"),
    ("p_cushion", "first", 1e-3, "cushion excess pressure / ζa [kPa/m]"),
    ("p_bag", "first", 1e-3, "bag excess pressure / ζa [kPa/m]"),
    ("acc_bow", "peak", 1.0, "bow acceleration, peak level / ζa [m/s²/m]"),
    ("heave", "mean", 1.0, "sinkage (mean heave, up +) [m]"),
)


def barge_rao_panels(cushions) -> tuple:
    """:data:`RAO_PANELS` for a barge: heave, pitch, each cushion's pressure, the heave acceleration's peak
    level and the mean heave."""
    return (RAO_PANELS[:2] + tuple((f"p_{c}", "first", 1e-3, f"{c} excess pressure / ζa [kPa/m]") for c in cushions)
            + (("heave_acceleration", "peak", 1.0, "heave acceleration, peak level / ζa [m/s²/m]"), RAO_PANELS[-1]))


def plot_raos(td: xr.Dataset | None, linear: xr.Dataset | None, path: str | Path, title: str,
              panels=RAO_PANELS) -> Path:
    """RAO panels against the encounter frequency: one curve per steepness kA, the linear model dashed.

    ``td`` and ``linear`` are :func:`ses_sim.analysis.rao.rao_set` and
    :func:`ses_sim.analysis.linear.linear_rao` (or :func:`ses_sim.acss.acss_linear_rao`) with
    complex values merged; ``panels`` (at most 6) are (channel, "first" | "peak" | "mean",
    scale, axis label).
    """
    fig = Figure(figsize=(11, 9), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 2).ravel()
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    for ax, (name, kind, scale, label) in zip(axes, panels):
        if td is not None and name in td:
            for ka in td.steepness.values:
                case = td.sel(steepness=ka)
                if kind == "first":
                    y = np.abs(case[name].values)
                elif kind == "peak":  # half the peak-to-peak level per unit amplitude
                    y = 0.5 * case[f"{name}_peak_to_peak"].values / case.amplitude.values
                else:
                    y = case[f"{name}_mean"].values
                ax.plot(td.omega_e.values, scale * y, "o-", ms=3, label=f"kA = {ka:g}")
        if linear is not None and name in linear:
            if kind == "mean":
                y = np.full(linear.omega.size, linear[name].attrs.get("mean", 0.0))
            else:
                y = np.abs(linear[name].values)
            ax.plot(linear.omega_e.values, scale * y, "k--", lw=1.2, label="linear model")
            edge = linear.attrs.get("bem_omega_e_max", np.inf)
            if edge < float(linear.omega_e.max()):
                # above this the linear model's hull coefficients are their assumed tails
                ax.axvline(edge, color="0.6", lw=0.8, ls=":", label="end of the BEM data")
        ax.set_xlabel("encounter frequency ω_e [rad/s]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def rao_table(td: xr.Dataset | None, linear: xr.Dataset | None, channels):
    """A pandas table, one row per case (and per frequency of the linear model): magnitudes, phases [deg], means."""
    import pandas as pd

    rows = []
    for model, ds in (("time domain", td), ("linear", linear)):
        if ds is None:
            continue
        steepness = ds.steepness.values if "steepness" in ds.dims else [np.nan]
        for i, w in enumerate(ds.omega.values):
            for j, ka in enumerate(steepness):
                case = ds.isel(omega=i, steepness=j) if "steepness" in ds.dims else ds.isel(omega=i)
                row = {"model": model, "omega_rad_s": w, "omega_e_rad_s": float(ds.omega_e.values[i]),
                       "steepness": ka}
                if "steepness" in ds.dims:
                    row.update(amplitude_m=float(case.amplitude), status=str(case.status.values),
                               settled=bool(case.settled))
                    row.update({n: float(case[n]) for n in ds.data_vars if str(n).startswith("closed_share_")})
                for name in channels:
                    if name not in ds:
                        continue
                    value = complex(case[name].values)
                    units = ds[name].attrs.get("units", "")
                    row[f"{name}_abs [{units}]"] = abs(value)
                    row[f"{name}_phase [deg]"] = float(np.degrees(np.angle(value)))
                    mean = case[f"{name}_mean"].values if f"{name}_mean" in ds else ds[name].attrs.get("mean", np.nan)
                    row[f"{name}_mean"] = float(mean)
                    if f"{name}_peak_to_peak" in ds:
                        row[f"{name}_peak_to_peak"] = float(case[f"{name}_peak_to_peak"])
                        row[f"{name}_higher"] = float(case[f"{name}_higher"])
                rows.append(row)
    return pd.DataFrame(rows)


def plot_spectra(stats: xr.Dataset, path: str | Path, title: str, units: dict[str, str]) -> Path:
    """One panel per channel: the run's Welch spectrum with its confidence band, and the linear prediction."""
    names = list(stats.channel.values)
    n_cols = 2
    n_rows = -(-len(names) // n_cols)
    fig = Figure(figsize=(11, 2.6 * n_rows + 0.6), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols)).ravel()
    w = stats.omega_e.values
    for ax, name in zip(axes, names):
        ch = stats.sel(channel=name)
        ax.fill_between(w, ch.spectrum_lower.values, ch.spectrum_upper.values, color="C0", alpha=0.25,
                        label=f"{stats.attrs['confidence']:.0%} band")
        ax.plot(w, ch.spectrum.values, "C0", lw=1.2, label="time domain (Welch)")
        if np.isfinite(ch.linear_spectrum.values).any():
            ax.plot(w, ch.linear_spectrum.values, "k--", lw=1.0, label="linear |RAO|² S")
        ax.set_ylabel(f"S [({units.get(name, '')})² s/rad]")
        ax.set_title(f"{name}: σ = {float(ch.rms):.3g}, Tz = {float(ch.tz_s):.2f} s", fontsize=9)
        ax.set_xlabel("encounter frequency ω_e [rad/s]")
        top = np.nanmax(ch.spectrum_upper.values)
        energetic = np.flatnonzero(ch.spectrum.values > 1e-3 * np.nanmax(ch.spectrum.values))
        if energetic.size:  # a channel that does not move (the wave in calm water) keeps the full range
            ax.set_xlim(0.0, float(w[energetic[-1]]) * 1.1)
        ax.set_ylim(0.0, top * 1.05 if np.isfinite(top) and top > 0 else 1.0)
        ax.grid(True, alpha=0.3)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path
