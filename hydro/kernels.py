"""Radiation retardation kernels, the Ogilvie relations, and the encounter frequency.

At zero speed (docs/model.md, Radiation), with B∞ = 0 and C∞ = 0,

    K(t) = (2/π) ∫₀^∞ B(ω) cos(ωt) dω,
    A(ω) = A∞ − (1/ω) ∫₀^∞ K(t) sin(ωt) dt,   B(ω) = ∫₀^∞ K(t) cos(ωt) dt.

How B(ω) is completed before the transform
------------------------------------------
- Below the first BEM frequency ω₁: linear from B(0) = 0 (a surface-piercing
  body in deep water radiates no energy at ω → 0).
- From ω₁ to the last BEM frequency ω_c: PCHIP through the BEM values (shape
  preserving: no overshoot between the points).
- Above ω_c (the mesh resolution cap, docs/model.md, BEM data) up to ``omega_ext_max``:
  ``B(ω) = B(ω_c) (ω_c/ω)^n``. The default n = 3 sits between the two
  asymptotic families: B ~ ω⁻² when K has a finite slope at t = 0⁺, and B ~ ω⁻⁴
  when it starts flat. It is a stated assumption, not a BEM result: the share
  of the kernel it carries is reported (``extension_fraction_K0`` and
  ``extension_fraction_L2``), and the Ogilvie check shows whether it matters.

Transform
---------
B is resampled on a fine uniform grid (step ``d_omega``, by default ≤ π/(8 t_max)
so that the 2π/Δω periodicity of any sampled transform is far outside the
window) and integrated exactly as a piecewise-linear function times cos(ωt)
(Filon-type weights: the trapezoid sum times sinc²(Δω t/2), plus exact end
panels). The cosine sum over two uniform grids is evaluated as a chirp-z
transform, so 12,000 time samples over thousands of frequencies cost
milliseconds.

Truncation
----------
The window ends at t_cut = t_s[-1]. A cosine taper from ``taper_start_s``
(default 0.8 t_cut) to t_cut brings K smoothly to 0. Before tapering, the
decay ratio max|K| over the last 10 % of the window / max|K| is checked
against ``decay_threshold``: a kernel that has not decayed by t_cut is bad
input (a gap resonance, an irregular frequency, or too short a window).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.interpolate import PchipInterpolator

from .dataset import MATRIX_DIMS, pair_units
from .encounter import encounter_frequency  # noqa: F401  (part of this module's interface)

#: Default exponent n of the damping tail B(ω_c)(ω_c/ω)^n.
DEFAULT_TAIL_POWER = 3.0
#: Default omega_ext_max as a multiple of the last BEM frequency.
DEFAULT_EXTENSION_FACTOR = 5.0
#: Off-diagonal pairs are judged against at least this fraction of the
#: geometric mean of the two diagonal peaks (see ``pair_scales``).
OFF_DIAGONAL_FLOOR = 1e-2
#: Largest fine frequency grid (points) the kernels are computed on by default:
#: the damping of every pair is held there, and the default step follows the
#: smallest BEM spacing, so near-duplicate frequencies would ask for billions.
MAX_FINE_POINTS = 1_000_000


def pair_scales(peaks: xr.DataArray) -> xr.DataArray:
    """Scale each DOF pair is measured against, from per-pair peaks.

    Diagonal pairs use their own peak. Off-diagonal pairs use
    max(own peak, OFF_DIAGONAL_FLOOR · sqrt(peak_ii · peak_jj)), so that a
    coupling that vanishes by symmetry is not judged on its round-off.

    Parameters
    ----------
    peaks : xarray.DataArray
        Non-negative peaks with dims (influenced_dof, radiating_dof).

    Returns
    -------
    xarray.DataArray
        Scales, same dims.
    """
    p = peaks.transpose(*MATRIX_DIMS).values
    diag = np.diag(p)
    floor = OFF_DIAGONAL_FLOOR * np.sqrt(np.outer(diag, diag))
    s = np.maximum(p, floor)
    s[np.diag_indices_from(s)] = diag
    return peaks.transpose(*MATRIX_DIMS).copy(data=s)


def _filon_end(x: np.ndarray, h: float) -> np.ndarray:
    """∫₀^h (1 − s/h) e^{i s t} ds with x = h t, robust at small x."""
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    re = np.where(small, 0.5 - x**2 / 24, (1 - np.cos(xs)) / xs**2)
    im = np.where(small, x / 6 - x**3 / 120, (xs - np.sin(xs)) / xs**2)
    return h * (re + 1j * im)


def cosine_transform(omega: np.ndarray, f: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(2/π) ∫ f(ω) cos(ωt) dω for piecewise-linear f, exactly.

    Parameters
    ----------
    omega : (n,) array
        Uniform grid from 0 [rad/s].
    f : (n, m) array
        Values at the grid points (m independent columns).
    t : (nt,) array
        Uniform times from 0 [s].

    Returns
    -------
    (nt, m) array

    Notes
    -----
    Hat function j integrates to h cos(ω_j t) sinc²(ht/2); the two half hats at
    the ends are integrated in closed form. The sum Σ_j f_j cos(j h k Δt) over
    both uniform grids is a chirp-z transform (Bluestein FFT), O((n + nt) log)
    instead of an n × nt cosine matrix.
    """
    h = omega[1] - omega[0]
    dt = t[1] - t[0]
    x = h * t
    # imported here: scipy.signal costs a run that never makes a kernel ~0.3 s of start-up
    from scipy.signal import czt

    # czt gives Σ_{n>=0} f_{n+1} e^{i n k h dt}; shift by one step for ω_j = j h.
    sums = czt(f[1:-1], m=t.size, w=np.exp(1j * h * dt), a=1.0, axis=0)
    body = np.real(sums * np.exp(1j * x)[:, None]) * (h * np.sinc(x / (2 * np.pi)) ** 2)[:, None]
    left = np.real(_filon_end(x, h))                              # ω_0 = 0
    right = np.real(np.exp(1j * omega[-1] * t) * _filon_end(-x, h))
    return (2.0 / np.pi) * (body + left[:, None] * f[0] + right[:, None] * f[-1])


def complete_damping(omega_bem: np.ndarray, b_bem: np.ndarray, omega_fine: np.ndarray,
                     tail_power: float) -> np.ndarray:
    """Complete a function known at the BEM frequencies over a fine grid from 0.

    Parameters
    ----------
    omega_bem : (n,) array
        BEM frequencies [rad/s], ascending, first > 0.
    b_bem : (n, m) array
        Values at ``omega_bem`` (m independent columns).
    omega_fine : (nf,) array
        Frequencies to evaluate at [rad/s].
    tail_power : float
        Exponent n of the tail ``b(ω_c)(ω_c/ω)^n`` above the last BEM frequency.

    Returns
    -------
    (nf, m) array
        Linear from 0 below the first BEM frequency, PCHIP over the BEM range,
        power-law tail above it (module docstring).
    """
    w1, wc = omega_bem[0], omega_bem[-1]
    out = np.empty((omega_fine.size, b_bem.shape[1]))
    low = omega_fine < w1
    mid = (omega_fine >= w1) & (omega_fine <= wc)
    high = omega_fine > wc
    out[low] = omega_fine[low, None] / w1 * b_bem[0]
    out[mid] = PchipInterpolator(omega_bem, b_bem, axis=0)(omega_fine[mid])
    out[high] = b_bem[-1] * (wc / omega_fine[high, None]) ** tail_power
    return out


def trapezoid_weights(t: np.ndarray) -> np.ndarray:
    """Trapezoid-rule weights on the (not necessarily uniform) grid ``t``."""
    w = np.zeros_like(t)
    dt = np.diff(t)
    w[:-1] += dt / 2
    w[1:] += dt / 2
    return w


def check_time_grid(t_s: np.ndarray) -> np.ndarray:
    """``t_s`` as a float array; ValueError unless uniform, ascending, from 0 s, ≥ 3 points."""
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or t.size < 3 or t[0] != 0.0 or np.any(np.diff(t) <= 0):
        raise ValueError("t_s must be an ascending 1-D time grid starting at 0 s")
    dt = np.diff(t)
    if np.ptp(dt) > 1e-9 * dt[0]:
        raise ValueError("t_s must be uniformly spaced (the kernel grid of the convolution)")
    return t


def fine_frequency_grid(omega_bem: np.ndarray, t: np.ndarray, omega_ext_max: float | None = None,
                        d_omega: float | None = None,
                        max_points: int = MAX_FINE_POINTS) -> tuple[np.ndarray, float, float]:
    """Uniform frequency grid from 0 on which the damping is completed and transformed.

    Parameters
    ----------
    omega_bem : array
        BEM frequencies [rad/s], strictly ascending.
    t : array
        Kernel time grid [s] (:func:`check_time_grid`).
    omega_ext_max, d_omega : float, optional
        As in :func:`retardation_kernels` (defaults there).
    max_points : int, optional
        Largest allowed number of grid points.

    Returns
    -------
    omega_fine : array
        ``linspace(0, omega_ext_max, ceil(omega_ext_max / d_omega) + 1)``.
    omega_ext_max : float
        The upper end used (never below the last BEM frequency).
    d_omega : float
        The step asked for (default or given).

    Raises
    ------
    ValueError
        If the BEM frequencies repeat or are not ascending, or if the grid
        would exceed ``max_points``: by default the step is a tenth of the
        smallest BEM spacing, so two near-duplicate frequencies (e.g. from
        merged BEM runs) would ask for an enormous grid; the message names them.
    """
    omega_bem = np.asarray(omega_bem, dtype=float)
    spacing = np.diff(omega_bem)
    closest = int(np.argmin(spacing)) if spacing.size else 0
    pair = (f"{omega_bem[closest]:.12g} and {omega_bem[closest + 1]:.12g} rad/s"
            if spacing.size else "")
    if np.any(spacing <= 0):
        raise ValueError(f"BEM frequencies must be strictly ascending without repeats: {pair} "
                         "are out of order or duplicated")
    t_cut = float(t[-1])
    wc = float(omega_bem[-1])
    if omega_ext_max is None:
        omega_ext_max = min(DEFAULT_EXTENSION_FACTOR * wc, np.pi / float(t[1] - t[0]))
    omega_ext_max = max(float(omega_ext_max), wc)
    by_spacing = False
    if d_omega is None:
        base = min(0.01, np.pi / (8 * t_cut))
        d_omega = min(base, float(np.min(spacing)) / 10)
        by_spacing = d_omega < base
    d_omega = float(d_omega)
    if not d_omega > 0:
        raise ValueError(f"d_omega must be > 0 rad/s, got {d_omega}")
    n_steps = np.ceil(omega_ext_max / d_omega)
    if not n_steps + 1 <= max_points:
        if by_spacing:
            raise ValueError(
                f"BEM frequencies {pair} are only {float(spacing[closest]):.3g} rad/s apart "
                f"(near-duplicates?): the default d_omega = smallest BEM spacing / 10 = "
                f"{d_omega:.3g} rad/s would need {n_steps + 1:.3g} fine-grid points up to "
                f"{omega_ext_max:g} rad/s (limit {max_points}); drop or merge one of them, "
                "or pass a coarser d_omega")
        raise ValueError(
            f"d_omega = {d_omega:.3g} rad/s would need {n_steps + 1:.3g} fine-grid points up to "
            f"{omega_ext_max:g} rad/s (limit {max_points}); pass a coarser d_omega or a lower "
            "omega_ext_max")
    return np.linspace(0.0, omega_ext_max, int(n_steps) + 1), omega_ext_max, d_omega


def tapered_kernels(omega_fine: np.ndarray, b_fine: np.ndarray, t: np.ndarray,
                    dofs_i: list[str], dofs_r: list[str], omega_cut: float,
                    taper_start_s: float | None = None, decay_threshold: float = 0.05,
                    k0_norm: str = "signed", label: str = "", long_names: dict | None = None,
                    attrs: dict | None = None) -> xr.Dataset:
    """Tapered, decay-checked kernels of a damping already completed on a fine grid.

    The shared back end of :func:`retardation_kernels` and
    :func:`ses_sim.hydro.forward_speed.forward_speed_kernels`: cosine transform,
    extension shares, decay check and cosine taper (module docstring).

    Parameters
    ----------
    omega_fine : (n,) array
        Uniform grid from 0 [rad/s] (:func:`fine_frequency_grid`).
    b_fine : (n, n_i, n_r) array
        Completed memory damping B(ω) − B∞ on ``omega_fine``.
    t : (nt,) array
        Kernel time grid [s] (:func:`check_time_grid`); its last value is t_cut.
    dofs_i, dofs_r : list of str
        Influenced and radiating DOF names.
    omega_cut : float
        Last BEM frequency [rad/s]: ``b_fine`` above it is the extension.
    taper_start_s, decay_threshold : float, optional
        As in :func:`retardation_kernels`.
    k0_norm : {"signed", "absolute"}, optional
        Divisor of ``extension_fraction_K0``: ``|∫B dω|`` (i.e. |K(0)|) or
        ``∫|B| dω`` (for parts that integrate to zero).
    label : str, optional
        Put after the pair name in the decay error (e.g. ``" at U = 25 m/s"``).
    long_names : dict, optional
        Replacement ``long_name`` per output variable.
    attrs : dict, optional
        Dataset attrs added to (or replacing) the ones set here.

    Returns
    -------
    xarray.Dataset
        ``K``, ``decay_ratio``, ``extension_fraction_K0``,
        ``extension_fraction_L2`` as in :func:`retardation_kernels`; attrs
        ``omega_cut``, ``t_cut``, ``taper_start_s``, ``taper``,
        ``decay_threshold`` and ``attrs``.

    Raises
    ------
    ValueError
        If a kernel has not decayed: decay ratio above ``decay_threshold``.
    """
    if k0_norm not in ("signed", "absolute"):
        raise ValueError(f"k0_norm must be 'signed' or 'absolute', got {k0_norm!r}")
    t_cut = float(t[-1])
    n_i, n_r = len(dofs_i), len(dofs_r)
    b_flat = np.asarray(b_fine).reshape(omega_fine.size, n_i * n_r)
    k_raw = cosine_transform(omega_fine, b_flat, t)

    # Share of the kernel carried by the extension (trapezoid on the fine grid).
    wq = trapezoid_weights(omega_fine)
    ext = omega_fine > omega_cut
    tot_k0 = np.abs(wq @ b_flat) if k0_norm == "signed" else wq @ np.abs(b_flat)
    frac_k0 = np.abs((wq * ext) @ b_flat) / np.where(tot_k0 == 0, 1.0, tot_k0)
    tot_l2 = wq @ b_flat**2
    frac_l2 = np.sqrt(((wq * ext) @ b_flat**2) / np.where(tot_l2 == 0, 1.0, tot_l2))

    coords = {"influenced_dof": dofs_i, "radiating_dof": dofs_r}
    peak = xr.DataArray(np.abs(k_raw).max(axis=0).reshape(n_i, n_r), dims=MATRIX_DIMS, coords=coords)
    scale = pair_scales(peak).values
    tail_peak = np.abs(k_raw[t >= 0.9 * t_cut]).max(axis=0).reshape(n_i, n_r)
    ratio = tail_peak / np.where(scale == 0, 1.0, scale)
    worst = np.unravel_index(np.argmax(ratio), ratio.shape)
    if ratio[worst] > decay_threshold:
        raise ValueError(
            f"kernel {dofs_i[worst[0]]}-{dofs_r[worst[1]]}{label} has not decayed: max|K| over the "
            f"last 10 % of the {t_cut:g} s window is {ratio[worst]:.3f} of its peak "
            f"(threshold {decay_threshold}); check B(omega) for resonances or lengthen t_s")

    if taper_start_s is None:
        taper_start_s = 0.8 * t_cut
    taper = np.ones_like(t)
    if taper_start_s < t_cut:
        in_taper = t > taper_start_s
        taper[in_taper] = 0.5 * (1 + np.cos(np.pi * (t[in_taper] - taper_start_s)
                                            / (t_cut - taper_start_s)))
    k = (k_raw * taper[:, None]).reshape(t.size, n_i, n_r)

    names = {
        "K": "radiation retardation kernel (zero speed), tapered",
        "decay_ratio": "max|K| over last 10 % of window / pair scale",
        "extension_fraction_K0": "share of K(0) from B above omega_cut",
        "extension_fraction_L2": "share of L2 norm of K from B above omega_cut",
        **(long_names or {}),
    }
    units = "; ".join(f"{i}-{r}: {pair_units('kernel', i, r)}" for i in dofs_i for r in dofs_r)
    return xr.Dataset(
        {
            "K": (("time", *MATRIX_DIMS), k, {"units": units, "long_name": names["K"]}),
            "decay_ratio": (MATRIX_DIMS, ratio, {"units": "1", "long_name": names["decay_ratio"]}),
            "extension_fraction_K0": (MATRIX_DIMS, frac_k0.reshape(n_i, n_r),
                                      {"units": "1", "long_name": names["extension_fraction_K0"]}),
            "extension_fraction_L2": (MATRIX_DIMS, frac_l2.reshape(n_i, n_r),
                                      {"units": "1", "long_name": names["extension_fraction_L2"]}),
        },
        coords={"time": ("time", t, {"units": "s"}), **coords},
        attrs={"omega_cut": float(omega_cut), "t_cut": t_cut, "taper_start_s": float(taper_start_s),
               "taper": "cosine from taper_start_s to t_cut", "decay_threshold": decay_threshold,
               **(attrs or {})},
    )


def retardation_kernels(ds: xr.Dataset, t_s: np.ndarray, omega_ext_max: float | None = None,
                        tail_power: float = DEFAULT_TAIL_POWER,
                        taper_start_s: float | None = None, d_omega: float | None = None,
                        decay_threshold: float = 0.05,
                        max_fine_points: int = MAX_FINE_POINTS) -> xr.Dataset:
    """Zero-speed retardation kernels K(t) of every DOF pair.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydro dataset with ``radiation_damping`` (omega, influenced_dof,
        radiating_dof) [N s/m, N s/rad, N m s/m, N m s/rad].
    t_s : array
        Uniform kernel time grid [s] from 0; its last value is t_cut.
    omega_ext_max : float, optional
        Upper end of the damping extension [rad/s]. Default: 5 × the last BEM
        frequency, capped at the Nyquist frequency π/Δt of ``t_s``.
    tail_power : float, optional
        Exponent n of the tail B(ω_c)(ω_c/ω)^n above the last BEM frequency ω_c.
    taper_start_s : float, optional
        Start of the cosine taper [s]. Default 0.8 t_cut.
    d_omega : float, optional
        Step of the fine frequency grid [rad/s]. Default
        min(0.01, π/(8 t_cut), BEM step/10).
    decay_threshold : float, optional
        Largest allowed decay ratio (see module docstring).
    max_fine_points : int, optional
        Largest allowed fine frequency grid (see :func:`fine_frequency_grid`).

    Returns
    -------
    xarray.Dataset
        ``K`` (time, influenced_dof, radiating_dof) [N/(m/s)/s ... per pair, in
        attrs ``units``], tapered; ``decay_ratio``, ``extension_fraction_K0``
        (share of K(0) = (2/π)∫B dω from above ω_c) and
        ``extension_fraction_L2`` (share of ‖K‖₂ from above ω_c, by
        Parseval: sqrt(∫_ext B² dω / ∫ B² dω)), each (influenced_dof,
        radiating_dof). attrs record the grid, tail and taper choices.

    Raises
    ------
    ValueError
        If a kernel has not decayed: decay ratio above ``decay_threshold``;
        if the BEM frequencies repeat, or the fine grid would exceed
        ``max_fine_points`` (near-duplicate BEM frequencies with the default
        ``d_omega``).
    """
    t = check_time_grid(t_s)
    b = ds["radiation_damping"].transpose("omega", *MATRIX_DIMS)
    omega_bem = np.asarray(b.omega.values, dtype=float)
    dofs_i = [str(v) for v in b.influenced_dof.values]
    dofs_r = [str(v) for v in b.radiating_dof.values]
    omega_fine, omega_ext_max, d_omega = fine_frequency_grid(omega_bem, t, omega_ext_max, d_omega,
                                                             max_fine_points)
    b_fine = complete_damping(omega_bem, b.values.reshape(omega_bem.size, -1), omega_fine, tail_power)
    return tapered_kernels(
        omega_fine, b_fine, t, dofs_i, dofs_r, float(omega_bem[-1]), taper_start_s, decay_threshold,
        attrs={
            "omega_ext_max": omega_ext_max, "tail_power": float(tail_power),
            "tail_law": "B(omega) = B(omega_cut) (omega_cut/omega)^tail_power above omega_cut",
            "low_frequency_law": "B linear from B(0) = 0 to the first BEM frequency",
            "d_omega": d_omega, "forward_speed": 0.0,
        })


def _time_integral(k_ds: xr.Dataset, omega: np.ndarray, fn) -> np.ndarray:
    """∫₀^T K(t) fn(ωt) dt by the trapezoid rule on the kernel's time grid."""
    t = np.asarray(k_ds.time.values, dtype=float)
    k = k_ds["K"].transpose("time", *MATRIX_DIMS).values
    wk = trapezoid_weights(t)[:, None, None] * k
    return np.tensordot(fn(np.outer(omega, t)), wk, axes=(1, 0))


def damping_from_kernel(k_ds: xr.Dataset, omega: np.ndarray) -> xr.DataArray:
    """B(ω) = ∫₀^T K(t) cos(ωt) dt (zero speed, B∞ = 0).

    Parameters
    ----------
    k_ds : xarray.Dataset
        Output of :func:`retardation_kernels`.
    omega : array
        Frequencies [rad/s].

    Returns
    -------
    xarray.DataArray
        (omega, influenced_dof, radiating_dof) [N s/m ... per pair].
    """
    omega = np.asarray(omega, dtype=float)
    return xr.DataArray(_time_integral(k_ds, omega, np.cos), dims=("omega", *MATRIX_DIMS),
                        coords={"omega": omega, "influenced_dof": k_ds.influenced_dof.values,
                                "radiating_dof": k_ds.radiating_dof.values},
                        name="radiation_damping")


def added_mass_from_kernel(k_ds: xr.Dataset, a_inf: xr.DataArray | np.ndarray,
                           omega: np.ndarray) -> xr.DataArray:
    """A(ω) = A∞ − (1/ω) ∫₀^T K(t) sin(ωt) dt (zero speed, C∞ = 0).

    Parameters
    ----------
    k_ds : xarray.Dataset
        Output of :func:`retardation_kernels`.
    a_inf : (influenced_dof, radiating_dof) DataArray or array
        Infinite-frequency added mass [kg, kg m, kg m^2].
    omega : array
        Frequencies [rad/s], > 0.

    Returns
    -------
    xarray.DataArray
        (omega, influenced_dof, radiating_dof).
    """
    omega = np.asarray(omega, dtype=float)
    if isinstance(a_inf, xr.DataArray):
        a_inf = a_inf.sel(influenced_dof=k_ds.influenced_dof,
                          radiating_dof=k_ds.radiating_dof).transpose(*MATRIX_DIMS).values
    a = np.asarray(a_inf)[None] - _time_integral(k_ds, omega, np.sin) / omega[:, None, None]
    return xr.DataArray(a, dims=("omega", *MATRIX_DIMS),
                        coords={"omega": omega, "influenced_dof": k_ds.influenced_dof.values,
                                "radiating_dof": k_ds.radiating_dof.values},
                        name="added_mass")


def ogilvie_check(ds: xr.Dataset, k_ds: xr.Dataset) -> xr.Dataset:
    """Compare A and B rebuilt from the kernel (and the direct A∞) with the BEM.

    The error of a pair is max over the BEM frequencies up to ``omega_cut`` of
    |rebuilt − BEM|, divided by that pair's scale: max|A_BEM(ω)| (or
    max|B_BEM(ω)|) over the same range, with the off-diagonal floor of
    :func:`pair_scales`.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydro dataset (our data model).
    k_ds : xarray.Dataset
        Its kernels from :func:`retardation_kernels`.

    Returns
    -------
    xarray.Dataset
        ``added_mass_error``, ``damping_error`` (relative, per pair),
        ``added_mass_scale``, ``damping_scale`` (the divisors), the rebuilt
        ``added_mass_rebuilt`` and ``damping_rebuilt``, and the kernels'
        extension fractions; attrs ``max_added_mass_error``,
        ``max_damping_error``.
    """
    sel = ds.sel(omega=ds.omega[ds.omega <= k_ds.attrs["omega_cut"] * (1 + 1e-12)])
    omega = sel.omega.values
    a_bem = sel["added_mass"].transpose("omega", *MATRIX_DIMS)
    b_bem = sel["radiation_damping"].transpose("omega", *MATRIX_DIMS)
    a_rb = added_mass_from_kernel(k_ds, ds["added_mass_inf"], omega)
    b_rb = damping_from_kernel(k_ds, omega)
    a_scale = pair_scales(np.abs(a_bem).max("omega"))
    b_scale = pair_scales(np.abs(b_bem).max("omega"))
    a_err = np.abs(a_rb - a_bem.values).max("omega") / a_scale
    b_err = np.abs(b_rb - b_bem.values).max("omega") / b_scale
    out = xr.Dataset({
        "added_mass_error": a_err.assign_attrs(units="1", long_name="max|A_rebuilt - A_BEM| / added_mass_scale"),
        "damping_error": b_err.assign_attrs(units="1", long_name="max|B_rebuilt - B_BEM| / damping_scale"),
        "added_mass_scale": a_scale.assign_attrs(long_name="max|A_BEM| over the range (off-diagonal floor)"),
        "damping_scale": b_scale.assign_attrs(long_name="max|B_BEM| over the range (off-diagonal floor)"),
        "added_mass_rebuilt": a_rb,
        "damping_rebuilt": b_rb,
        "extension_fraction_K0": k_ds["extension_fraction_K0"],
        "extension_fraction_L2": k_ds["extension_fraction_L2"],
    })
    out.attrs.update(max_added_mass_error=float(a_err.max()), max_damping_error=float(b_err.max()),
                     omega_min=float(omega[0]), omega_max=float(omega[-1]))
    return out
