"""Inspection of a hydro file: the quality report, the state-space fit and the figure.

What ``ses-sim hydro inspect FILE.nc`` prints and draws: for a ship's side hulls
(:func:`inspect_hydro`), and for the coupled walls-and-lid data of an air-cushion
supported barge (:func:`inspect_cushion_modes`, chosen by the file's content).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from .acss_barge import HEAD_SEAS, barge_of, natural_frequencies, response, without_modes
from .dataset import load_hydro, read_hydro
from .forward_speed import apply_forward_speed, forward_speed_kernels
from .kernels import ogilvie_check, retardation_kernels
from .plots import plot_hydro
from .quality import format_report, kernel_quality_report
from .state_space import added_mass_damping, fit_radiation


def inspect_hydro(path: str | os.PathLike, png_path: str | os.PathLike, speed_m_s: float = 0.0,
                  kernel_duration_s: float = 20.0, tolerance: float = 0.01) -> str:
    """Check a hydro NetCDF file; write the figure; return the text report.

    Parameters
    ----------
    path : hydro file (our data model, e.g. from ``ses-sim hydro build``).
    png_path : the figure to write: A(ω), B(ω), excitation, K(t) and the state-space fit per DOF pair.
    speed_m_s : forward speed [m/s] for the Salvesen–Tuck–Faltinsen terms (0: zero speed).
    kernel_duration_s : kernel window [s].
    tolerance : state-space fit tolerance, a fraction of each pair's peak.

    Raises
    ------
    FileNotFoundError, ValueError
        A missing or invalid file, or data whose kernels or fit fail the checks
        (one-line messages).
    """
    if "air_volume_change" in read_hydro(path):
        return inspect_cushion_modes(path, png_path, kernel_duration_s=kernel_duration_s, tolerance=tolerance)
    ds = load_hydro(path)
    dt = 0.01
    report = kernel_quality_report(ds, kernel_duration_s, dt_s=dt, speed_m_s=speed_m_s, on_not_decayed="warn")
    data = apply_forward_speed(ds, speed_m_s) if speed_m_s > 0 else ds
    t = np.arange(0.0, kernel_duration_s + 0.5 * dt, dt)
    kernels = forward_speed_kernels(ds, speed_m_s, t) if speed_m_s > 0 else retardation_kernels(ds, t)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        fit = fit_radiation(data, tolerance=tolerance)
    lines = [f"hydro file: {Path(path)}  (speed {speed_m_s:g} m/s)", format_report(report), "",
             f"state-space radiation fit ({fit.method}, tolerance {tolerance:.1%} of each pair's peak): "
             f"{fit.n_states} states, fitted in {fit.fit_time_s:.2f} s"]
    for p in fit.pairs:
        lines.append(f"  {p.influenced:6s} <- {p.radiating:6s} order {p.order:2d}   "
                     f"B error {p.damping_error:.2%}   A error {p.added_mass_error:.2%}")
    lines.append(f"  passive: {fit.passivity.passive} (min eigenvalue of the Hermitian part / max: "
                 f"{fit.passivity.min_eigenvalue_ratio:.2e} at {fit.passivity.omega_at_min:.3g} rad/s)")
    lines += [f"  warning: {w.message}" for w in caught]

    def state_space_curves(omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b = added_mass_damping(fit, data["added_mass_inf"], omega)
        return a.values, b.values

    plot_hydro(data, png_path, kernel_ds=kernels, state_space=state_space_curves)
    lines.append(f"figure written: {png_path}")
    return "\n".join(lines)


def inspect_cushion_modes(path: str | os.PathLike, png_path: str | os.PathLike, kernel_duration_s: float = 10.0,
                          tolerance: float = 0.01) -> str:
    """Check the coupled data of a barge and its cushion modes; write the figure; return the text report.

    The same pipeline as a ship's hull data, on every rigid and mode DOF: the kernels of
    the coupled ``B(ω)`` and their Ogilvie check, and whether the pair state-space fits
    reach ``tolerance``; the natural frequencies with the modes and without them (a rigid
    inner surface). The figure: A and B of the rigid DOFs and of each cushion's piston,
    BEM against the kernels' rebuild, and the head-sea heave, pitch and cushion-pressure RAOs.
    """
    ds = read_hydro(path)
    barge = barge_of(ds)
    dofs = [str(d) for d in ds.radiating_dof.values]
    rigid = [d for d in ("Heave", "Roll", "Pitch") if d in dofs]
    dt = 0.01
    kernels = retardation_kernels(ds, np.arange(0.0, kernel_duration_s + 0.5 * dt, dt))
    og = ogilvie_check(ds, kernels)
    worst = og.added_mass_error.where(og.added_mass_error == og.added_mass_error.max(), drop=True)
    lines = [f"coupled BEM data: {Path(path)}",
             f"  barge {barge.length_m:g} x {barge.beam_m:g} m, draft {barge.draft_m:g} m, {barge.n_cushions} "
             f"cushion(s); {ds.attrs['n_wall_panels']} wall + {ds.attrs['n_lid_panels']} lid panels "
             f"({ds.attrs['panel_size_m']:g} m); {ds.sizes['omega']} frequencies "
             f"{float(ds.omega[0]):.3g}-{float(ds.omega[-1]):.3g} rad/s",
             f"  DOFs ({len(dofs)}): {', '.join(dofs)}"]
    nf = natural_frequencies(ds, rigid)
    rigid_surface = natural_frequencies(without_modes(ds), rigid)
    lines.append("  natural frequencies [rad/s] with the modes / with a rigid inner surface: " + ", ".join(
        f"{d} {float(nf.omega_n.sel(rigid_dof=d)):.3f} / {float(rigid_surface.omega_n.sel(rigid_dof=d)):.3f}"
        for d in rigid))
    lines.append(f"  kernels ({kernel_duration_s:g} s): Ogilvie added-mass error "
                 f"{og.attrs['max_added_mass_error']:.3f} "
                 f"(worst {worst.influenced_dof.values[0]} <- {worst.radiating_dof.values[0]}), damping error "
                 f"{og.attrs['max_damping_error']:.3f}, of each pair's scale")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        try:
            fit = fit_radiation(ds, dofs=dofs, tolerance=tolerance)
            lines.append(f"  state-space fit (tolerance {tolerance:.1%}): {fit.n_states} states, passive: "
                         f"{fit.passivity.passive}")
        except ValueError as err:
            lines.append(f"  state-space fit (tolerance {tolerance:.1%}): not reached ({str(err).splitlines()[0]}); "
                         "the time loop uses the direct convolution")
    lines += [f"  warning: {w.message}" for w in caught]
    _plot_cushion_modes(ds, kernels, png_path)
    lines.append(f"figure written: {png_path}")
    return "\n".join(lines)


def _plot_cushion_modes(ds, kernels, png_path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .kernels import added_mass_from_kernel, damping_from_kernel

    w = ds.omega.values
    a_rb = added_mass_from_kernel(kernels, ds["added_mass_inf"], w)
    b_rb = damping_from_kernel(kernels, w)
    pistons = [str(m) for m in ds.mode.values if str(m).endswith("_piston")] if "mode" in ds.dims else []
    pairs = [d for d in ("Heave", "Roll", "Pitch") if d in ds.radiating_dof.values] + pistons
    fig = Figure(figsize=(11, 3 * len(pairs) // 2 + 5))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(len(pairs) + 1, 2)
    for row, d in enumerate(pairs):
        for col, (name, rebuilt, label) in enumerate((("added_mass", a_rb, "A"), ("radiation_damping", b_rb, "B"))):
            ax = fig.add_subplot(grid[row, col])
            ax.plot(w, ds[name].sel(influenced_dof=d, radiating_dof=d).transpose("omega").values, "o", ms=3,
                    label="BEM")
            ax.plot(w, rebuilt.sel(influenced_dof=d, radiating_dof=d).transpose("omega").values, "-",
                    label="from the kernel")
            ax.set(ylabel=f"{label} {d}-{d}")
            ax.grid(alpha=0.3)
    fig.axes[0].legend(fontsize=8)
    r = response(ds).sel(wave_direction=HEAD_SEAS)
    ax = fig.add_subplot(grid[len(pairs), 0])
    for d in ("Heave", "Pitch"):
        ax.plot(w, np.abs(r.rao.sel(dof=d).values), label=f"|{d}| per wave amplitude")
    ax.set(xlabel="ω [rad/s]", ylabel="head-sea RAO")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(grid[len(pairs), 1])
    for c in ds.cushion.values:
        ax.plot(w, r.cushion_pressure_nondim.sel(cushion=c).values, label=str(c))
    ax.set(xlabel="ω [rad/s]", ylabel="|p_c| / (ρ g) per wave amplitude")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle(f"coupled walls-and-lid data: {ds.attrs.get('n_dofs')} DOFs")
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)
