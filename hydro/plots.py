"""Plots of hydro data: A(ω), B(ω) with the kernel rebuild and the extension
tail, excitation, and K(t), one row per DOF pair.

Uses matplotlib's object API with the Agg canvas (no pyplot, no display, no
global figure state), so it runs headless and in tests.
"""

from __future__ import annotations

import os
from typing import Callable, Mapping

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .dataset import MATRIX_DIMS, pair_units
from .forward_speed import ogilvie_check_speed

#: Fit callable: omega [rad/s] -> (A_fit, B_fit), each (omega, influenced, radiating).
StateSpaceCallable = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
#: Fit arrays per pair: (influenced, radiating) -> (omega, A_fit, B_fit).
StateSpaceArrays = Mapping[tuple[str, str], tuple[np.ndarray, np.ndarray, np.ndarray]]

_FORCE = {"Heave": "N", "Pitch": "N m"}


def _fit_for_pair(state_space: StateSpaceCallable | StateSpaceArrays | None, i: int, r: int,
                  names: tuple[str, str], omega: np.ndarray):
    if state_space is None:
        return None
    if callable(state_space):
        a_fit, b_fit = state_space(omega)
        return omega, np.asarray(a_fit)[:, i, r], np.asarray(b_fit)[:, i, r]
    return state_space.get(names)


def _tail(kernel_ds: xr.Dataset, b_bem: np.ndarray, i: str, r: str) -> tuple[np.ndarray, np.ndarray]:
    """The B(ω) extension above the last BEM frequency, as the kernel used it."""
    wc, w_end = kernel_ds.attrs["omega_cut"], kernel_ds.attrs["omega_ext_max"]
    w_show = min(w_end, 2.5 * wc)  # the far tail is ~0 and would squash the plot
    if "damping_completed" in kernel_ds:
        da = kernel_ds["damping_completed"].sel(influenced_dof=i, radiating_dof=r)
        w = da.omega_ext.values
        keep = (w >= wc) & (w <= w_show)
        return w[keep], da.values[keep]
    w = np.linspace(wc, w_show, 100)
    return w, b_bem[-1] * (wc / w) ** kernel_ds.attrs["tail_power"]


def plot_hydro(ds: xr.Dataset, path_png: str | os.PathLike, kernel_ds: xr.Dataset | None = None,
               state_space: StateSpaceCallable | StateSpaceArrays | None = None) -> Figure:
    """Plot A(ω), B(ω), excitation and K(t), one row per DOF pair, to a PNG.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydro dataset, zero speed or from
        :func:`ses_sim.hydro.forward_speed.apply_forward_speed` (then B∞ and C∞ enter
        the rebuild).
    path_png : str or path-like
        Output file.
    kernel_ds : xarray.Dataset, optional
        Kernels of ``ds`` (:func:`ses_sim.hydro.kernels.retardation_kernels` or
        :func:`ses_sim.hydro.forward_speed.forward_speed_kernels`): adds A and B
        rebuilt from K, the B extension tail (dashed) and a K(t) column.
    state_space : callable or mapping, optional
        A state-space fit to overlay on A and B: either ``f(omega) -> (A_fit,
        B_fit)`` with arrays (omega, influenced_dof, radiating_dof), or
        ``{(influenced, radiating): (omega, A_fit, B_fit)}``.

    Returns
    -------
    matplotlib.figure.Figure
        Columns A, B, |X|, phase of X (diagonal rows only: the excitation is
        per DOF) and, with ``kernel_ds``, K(t).
    """
    omega = np.asarray(ds.omega.values, dtype=float)
    dofs_i = [str(v) for v in ds.influenced_dof.values]
    dofs_r = [str(v) for v in ds.radiating_dof.values]
    pairs = [(a, b) for a in dofs_i for b in dofs_r]
    speed = float(ds.attrs.get("forward_speed", 0.0))
    check = ogilvie_check_speed(ds, kernel_ds) if kernel_ds is not None else None
    # At speed the radiation coefficients are read at the encounter frequency,
    # the excitation at the wave frequency (ses_sim.hydro.forward_speed).
    w_rad = "encounter frequency" if speed else "frequency"
    n_cols = 5 if kernel_ds is not None else 4
    fig = Figure(figsize=(4.0 * n_cols, 3.0 * len(pairs)), constrained_layout=True)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(len(pairs), n_cols)
    a_all = ds["added_mass"].transpose("omega", *MATRIX_DIMS).values
    b_all = ds["radiation_damping"].transpose("omega", *MATRIX_DIMS).values
    for row, (i, r) in enumerate(pairs):
        ii, rr = dofs_i.index(i), dofs_r.index(r)
        label = f"{i}-{r}"
        fit = _fit_for_pair(state_space, ii, rr, (i, r), omega)

        ax = fig.add_subplot(grid[row, 0])
        ax.plot(omega, a_all[:, ii, rr], "o-", ms=3, label="BEM" + (" + STF" if speed else ""))
        if check is not None:
            ax.plot(check.omega, check.added_mass_rebuilt.sel(influenced_dof=i, radiating_dof=r),
                    "-", label="rebuilt from K (A∞, C∞)")
        if fit is not None:
            ax.plot(fit[0], fit[1], ":", label="state-space fit")
        ax.set(xlabel=f"{w_rad} ω [rad/s]", ylabel=f"A {label} [{pair_units('added_mass', i, r)}]")
        ax.legend(fontsize=7)

        ax = fig.add_subplot(grid[row, 1])
        ax.plot(omega, b_all[:, ii, rr], "o-", ms=3, label="BEM" + (" + STF" if speed else ""))
        if kernel_ds is not None:
            ax.plot(check.omega, check.damping_rebuilt.sel(influenced_dof=i, radiating_dof=r),
                    "-", label="rebuilt from K (B∞)")
            w_tail, b_tail = _tail(kernel_ds, b_all[:, ii, rr], i, r)
            ax.plot(w_tail, b_tail, "--", label=f"extension (n = {kernel_ds.attrs['tail_power']:g})")
        if fit is not None:
            ax.plot(fit[0], fit[2], ":", label="state-space fit")
        ax.set(xlabel=f"{w_rad} ω [rad/s]",
               ylabel=f"B {label} [{pair_units('radiation_damping', i, r)}]")
        ax.legend(fontsize=7)

        if i == r and "excitation" in ds:
            x = ds["excitation"].sel(influenced_dof=i).values
            ax = fig.add_subplot(grid[row, 2])
            ax.plot(omega, np.abs(x), "o-", ms=3)
            ax.set(xlabel="wave frequency ω [rad/s]", ylabel=f"|X| {i} [{_FORCE.get(i, 'N')}/m]",
                   title="head seas, per unit wave amplitude")
            ax = fig.add_subplot(grid[row, 3])
            ax.plot(omega, np.degrees(np.unwrap(np.angle(x))), "o-", ms=3)
            ax.set(xlabel="wave frequency ω [rad/s]", ylabel=f"phase X {i} [deg]",
                   title="e^{+iωt}, wave crest at x = 0")

        if kernel_ds is not None:
            ax = fig.add_subplot(grid[row, n_cols - 1])
            k = kernel_ds["K"].sel(influenced_dof=i, radiating_dof=r)
            ax.plot(kernel_ds.time, k)
            ax.set(xlabel="t [s]", ylabel=f"K {label} [{pair_units('kernel', i, r)}]")
    fig.suptitle(f"{ds.attrs.get('vessel', 'hydro')}: U = {speed:g} m/s; pitch positive bow down "
                 "(rotation about +y), heave positive up")
    fig.savefig(path_png, dpi=80)
    return fig
