"""Kernel-quality report: decay, Ogilvie consistency, irregular-frequency spikes,
and what the B(ω) extension carries (docs/model.md, Radiation and BEM data).

Irregular frequencies: use a lid first (``ses_sim.hydro.bem.solve_demihull(lid=True)``)
and check it here; :func:`clean_irregular` (dropping the flagged frequencies)
is the second resort, for data that cannot be solved again. Dropping points
leaves a gap that the kernel's PCHIP bridges, which is only as good as the
neighbouring points.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import xarray as xr

from .dataset import MATRIX_DIMS, MIN_FREQUENCIES
from .forward_speed import apply_forward_speed, forward_speed_kernels, ogilvie_check_speed
from .kernels import DEFAULT_TAIL_POWER, pair_scales

#: A point deviating from the local fit of its neighbours by more than this
#: fraction of the pair's peak is a spike.
DEFAULT_SPIKE_THRESHOLD = 0.03
#: Neighbours on each side in the local quadratic fit.
SPIKE_HALF_WIDTH = 2
#: A spike must also stand out from the local fit's own misfit by this factor.
SPIKE_CONTRAST = 5.0
#: Relative half-width of the band flagged around the first irregular frequency.
IRREGULAR_BAND = 0.1


def box_irregular_frequency(length_m: float, beam_m: float, draft_m: float, g: float = 9.81) -> float:
    """First irregular frequency of a box demi-hull [rad/s] (docs/model.md, BEM data).

    Parameters
    ----------
    length_m, beam_m, draft_m : float
        Box length, beam and draft [m].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        ω with ω² = g k coth(kT), k = π sqrt(L⁻² + B⁻²): the lowest sloshing
        mode of the interior "tank" bounded by the waterplane.
    """
    k = np.pi * np.sqrt(length_m**-2 + beam_m**-2)
    return float(np.sqrt(g * k / np.tanh(k * draft_m)))


def _lid_used(ds: xr.Dataset) -> bool | None:
    """Whether the BEM used a lid: attrs ``lid``, else ``lid=...`` in ``source``."""
    if "lid" in ds.attrs:
        return bool(ds.attrs["lid"])
    match = re.search(r"lid=(True|False)", str(ds.attrs.get("source", "")))
    return None if match is None else match.group(1) == "True"


def _check_input(ds: xr.Dataset) -> np.ndarray:
    for name in ("added_mass", "radiation_damping", "added_mass_inf"):
        if name not in ds:
            raise ValueError(f"hydro dataset is missing variable '{name}'")
        n_bad = int(np.sum(~np.isfinite(ds[name].values)))
        if n_bad:
            raise ValueError(f"hydro variable '{name}' has {n_bad} NaN/inf value(s); re-run the BEM "
                             "at those frequencies or drop them before the quality report")
    omega = np.asarray(ds.omega.values, dtype=float)
    if omega.size < MIN_FREQUENCIES:
        raise ValueError(f"hydro dataset has only {omega.size} frequencies; the kernel and the "
                         f"spike test need at least {MIN_FREQUENCIES} (step about 0.1 rad/s)")
    if np.any(np.diff(omega) <= 0) or omega[0] <= 0:
        raise ValueError("hydro coordinate 'omega' must be positive and strictly ascending")
    return omega


def _local_residual(omega: np.ndarray, y: np.ndarray, keep: np.ndarray, i: int,
                    half_width: int) -> tuple[float, float]:
    """Deviation of y_i from q(ω_i), q the least-squares quadratic through the
    2·half_width kept points nearest ω_i (i itself excluded, so a spike cannot
    fit itself), and the RMS misfit of q at those points."""
    idx = np.flatnonzero(keep)
    idx = idx[idx != i]
    near = idx[np.argsort(np.abs(omega[idx] - omega[i]), kind="stable")[:2 * half_width]]
    x = omega[near] - omega[i]
    coef = np.polyfit(x, y[near], 2)
    misfit = float(np.sqrt(np.mean((np.polyval(coef, x) - y[near]) ** 2)))
    return float(abs(y[i] - coef[-1])), misfit


def _spikes(omega: np.ndarray, y: np.ndarray, scale: float, threshold: float,
            half_width: int) -> tuple[np.ndarray, np.ndarray]:
    """Flag spikes one at a time, worst first, refitting without the flagged
    points: a large spike also spoils its neighbours' fits, and flagging it
    first keeps them from being flagged with it.

    A point is a spike when its deviation exceeds ``threshold · scale`` and
    also SPIKE_CONTRAST times the fit's misfit at the neighbours: a curve the
    neighbours themselves do not fit (real oscillations, a gap left by
    cleaning) is not evidence of an outlier.
    """
    keep = np.ones(omega.size, dtype=bool)
    scale = scale if scale > 0 else 1.0
    max_flags = omega.size // 4  # beyond this it is not a spike problem
    while True:
        fits = np.array([_local_residual(omega, y, keep, i, half_width) for i in range(omega.size)])
        res = fits[:, 0] / scale
        spiky = keep & (res > threshold) & (fits[:, 0] > SPIKE_CONTRAST * fits[:, 1])
        if not spiky.any() or (~keep).sum() >= max_flags:
            return ~keep, res
        keep[np.argmax(np.where(spiky, res, -np.inf))] = False


def detect_irregular(ds: xr.Dataset, spike_threshold: float = DEFAULT_SPIKE_THRESHOLD,
                     half_width: int = SPIKE_HALF_WIDTH,
                     irregular_band: float = IRREGULAR_BAND) -> xr.Dataset:
    """Irregular-frequency suspects in A(ω) and B(ω).

    Parameters
    ----------
    ds : xarray.Dataset
        Hydro dataset (zero speed: that is where the BEM's irregular
        frequencies live).
    spike_threshold : float, optional
        A point deviating from the quadratic fit of its 2·``half_width``
        nearest neighbours by more than this fraction of the pair's peak
        (:func:`ses_sim.hydro.kernels.pair_scales`) is a spike.
    half_width : int, optional
        Neighbours on each side of the local fit.
    irregular_band : float, optional
        When the data says no lid was used, frequencies within
        ``irregular_band · ω_irr`` of the box's first irregular frequency
        ω_irr are flagged too (needs attrs ``length_m``, ``beam_m``,
        ``draft_m``).

    Returns
    -------
    xarray.Dataset
        ``damping_spike``, ``added_mass_spike`` (omega, influenced_dof,
        radiating_dof) bool with their ``*_residual`` (relative to the pair
        peak); ``irregular_band`` (omega) bool; ``flagged`` (omega) bool, any
        of these; attrs ``omega_irregular`` [rad/s] (NaN if the geometry is
        unknown), ``lid_used`` ("yes", "no", "unknown"), ``spike_threshold``.
    """
    omega = _check_input(ds)
    out = {}
    for name, var in (("damping", "radiation_damping"), ("added_mass", "added_mass")):
        da = ds[var].transpose("omega", *MATRIX_DIMS)
        values = da.values
        scales = pair_scales(np.abs(da).max("omega")).values
        flags = np.zeros(values.shape, dtype=bool)
        res = np.zeros(values.shape)
        for i in range(values.shape[1]):
            for j in range(values.shape[2]):
                flags[:, i, j], res[:, i, j] = _spikes(omega, values[:, i, j], scales[i, j],
                                                       spike_threshold, half_width)
        out[f"{name}_spike"] = da.copy(data=flags).assign_attrs(
            units="1", long_name=f"{var} deviates from the local fit by > spike_threshold of the pair peak")
        out[f"{name}_spike_residual"] = da.copy(data=res).assign_attrs(
            units="1", long_name=f"|{var} - local quadratic fit of neighbours| / pair peak")
    geometry = [ds.attrs.get(k) for k in ("length_m", "beam_m", "draft_m")]
    g = float(ds.attrs.get("g", 9.81))
    w_irr = box_irregular_frequency(*map(float, geometry), g) if all(
        v is not None and np.isfinite(float(v)) for v in geometry) else float("nan")
    lid = _lid_used(ds)
    band = np.zeros(omega.size, dtype=bool)
    if lid is False and np.isfinite(w_irr):
        band = np.abs(omega - w_irr) <= irregular_band * w_irr
    out["irregular_band"] = xr.DataArray(band, dims="omega", attrs={
        "units": "1", "long_name": "within irregular_band of the first box irregular frequency, no lid"})
    spike_any = (out["damping_spike"] | out["added_mass_spike"]).any(MATRIX_DIMS).values
    out["flagged"] = xr.DataArray(spike_any | band, dims="omega", attrs={
        "units": "1", "long_name": "irregular-frequency suspect (spike in any pair, or no-lid band)"})
    return xr.Dataset(out, coords={"omega": omega}).assign_attrs(
        omega_irregular=w_irr, lid_used={True: "yes", False: "no", None: "unknown"}[lid],
        spike_threshold=spike_threshold, spike_half_width=half_width, irregular_band=irregular_band)


def clean_irregular(ds: xr.Dataset, **detect_kwargs) -> xr.Dataset:
    """Drop the frequencies :func:`detect_irregular` flags.

    Second resort: solve with a lid first, clean second. Every variable on the
    ``omega`` axis (A, B, excitation) loses those frequencies, in every pair.
    The gap widens the local fit of the neighbours, so a steep or oscillating
    pair (B55 of a long hull) may show a new, milder suspect next to a
    removed point when checked again: judge it on a plot before removing more.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydro dataset.
    **detect_kwargs
        Passed to :func:`detect_irregular`.

    Returns
    -------
    xarray.Dataset
        ``ds`` without the flagged frequencies; attrs ``removed_omega`` lists
        them [rad/s].
    """
    flags = detect_irregular(ds, **detect_kwargs)["flagged"].values
    cleaned = ds.isel(omega=np.flatnonzero(~flags))
    if cleaned.omega.size < MIN_FREQUENCIES:
        raise ValueError(f"cleaning would leave {cleaned.omega.size} frequencies (< {MIN_FREQUENCIES}); "
                         "the data needs a new BEM solve (with a lid), not cleaning")
    return cleaned.assign_attrs(removed_omega=[float(w) for w in ds.omega.values[flags]])


def kernel_quality_report(ds: xr.Dataset, kernel_duration_s: float, dt_s: float = 0.01, *,
                          speed_m_s: float = 0.0, decay_threshold: float = 0.05,
                          on_not_decayed: str = "raise", ogilvie_threshold: float = 0.05,
                          tail_power: float = DEFAULT_TAIL_POWER,
                          omega_ext_max: float | None = None,
                          spike_threshold: float = DEFAULT_SPIKE_THRESHOLD) -> xr.Dataset:
    """Quality of the retardation kernels of every DOF pair.

    Parameters
    ----------
    ds : xarray.Dataset
        ZERO-speed hydro dataset (speed terms are added here, at ``speed_m_s``).
    kernel_duration_s : float
        Kernel window t_cut [s].
    dt_s : float, optional
        Kernel time step [s].
    speed_m_s : float, optional
        Forward speed U [m/s]; the kernels and the Ogilvie check are those of
        B(ω;U) - B∞(U) (:mod:`ses_sim.hydro.forward_speed`).
    decay_threshold : float, optional
        Largest allowed decay ratio: max|K| over the last 10 % of the window /
        the pair's peak |K|.
    on_not_decayed : {"raise", "warn"}, optional
        A kernel above ``decay_threshold`` raises ValueError, or warns
        (RuntimeWarning) and is reported with ``decay_ok`` False.
    ogilvie_threshold : float, optional
        Largest allowed relative Ogilvie misfit of A and B.
    tail_power, omega_ext_max : optional
        The B(ω) extension (see :func:`ses_sim.hydro.kernels.retardation_kernels`).
    spike_threshold : float, optional
        See :func:`detect_irregular`.

    Returns
    -------
    xarray.Dataset
        Per pair (influenced_dof, radiating_dof): ``decay_ratio``,
        ``decay_ok``, ``added_mass_error``, ``damping_error``, ``ogilvie_ok``,
        ``extension_fraction_K0``, ``extension_fraction_L2``, ``n_spikes``;
        per frequency the :func:`detect_irregular` variables. attrs: the
        thresholds, ``omega_cut`` (last BEM frequency), ``omega_ext_max``,
        ``tail_law``, window and speed.

    Raises
    ------
    ValueError
        NaN in the data, too few frequencies, or (``on_not_decayed="raise"``)
        a kernel that has not decayed.
    """
    if on_not_decayed not in ("raise", "warn"):
        raise ValueError(f"on_not_decayed must be 'raise' or 'warn', not {on_not_decayed!r}")
    _check_input(ds)
    spikes = detect_irregular(ds, spike_threshold=spike_threshold)
    t = np.arange(int(round(kernel_duration_s / dt_s)) + 1) * dt_s
    # Judge the decay here, after the kernel exists, so that "warn" can report it.
    k_ds = forward_speed_kernels(ds, speed_m_s, t, omega_ext_max=omega_ext_max,
                                 tail_power=tail_power, decay_threshold=np.inf)
    ratio = k_ds["decay_ratio"]
    bad = [f"{i}-{r}: {float(ratio.sel(influenced_dof=i, radiating_dof=r)):.3f}"
           for i in ratio.influenced_dof.values for r in ratio.radiating_dof.values
           if float(ratio.sel(influenced_dof=i, radiating_dof=r)) > decay_threshold]
    if bad:
        msg = (f"kernel(s) not decayed within {t[-1]:g} s (max|K| over the last 10 % of the window / "
               f"peak, threshold {decay_threshold}): {', '.join(bad)}; check B(omega) for resonances "
               "or lengthen the window")
        if on_not_decayed == "raise":
            raise ValueError(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=2)
    check = ogilvie_check_speed(apply_forward_speed(ds, speed_m_s, tail_power), k_ds)
    n_spikes = (spikes["damping_spike"] | spikes["added_mass_spike"]).sum("omega")
    report = xr.Dataset({
        "decay_ratio": ratio,
        "decay_ok": ratio <= decay_threshold,
        "added_mass_error": check["added_mass_error"],
        "damping_error": check["damping_error"],
        "ogilvie_ok": (check["added_mass_error"] <= ogilvie_threshold)
                      & (check["damping_error"] <= ogilvie_threshold),
        "extension_fraction_K0": k_ds["extension_fraction_K0"],
        "extension_fraction_L2": k_ds["extension_fraction_L2"],
        "n_spikes": n_spikes.assign_attrs(units="1", long_name="frequencies flagged as spikes in A or B"),
        **{name: spikes[name] for name in spikes.data_vars},
    })
    report.attrs.update(spikes.attrs)
    report.attrs.update(
        kernel_duration_s=float(t[-1]), dt_s=float(dt_s), forward_speed=float(speed_m_s),
        decay_threshold=decay_threshold, ogilvie_threshold=ogilvie_threshold,
        omega_cut=k_ds.attrs["omega_cut"], omega_ext_max=k_ds.attrs["omega_ext_max"],
        tail_power=k_ds.attrs["tail_power"], tail_law=k_ds.attrs["tail_law"],
        low_frequency_law=k_ds.attrs["low_frequency_law"],
        ogilvie_range=f"{check.attrs['omega_min']:g}-{check.attrs['omega_max']:g} rad/s",
        vessel=str(ds.attrs.get("vessel", "")),
    )
    return report


def format_report(report: xr.Dataset) -> str:
    """A readable text table of :func:`kernel_quality_report`.

    Parameters
    ----------
    report : xarray.Dataset
        Output of :func:`kernel_quality_report`.

    Returns
    -------
    str
        Header (window, speed, extension law, irregular frequency), one line
        per DOF pair, and the flagged frequencies.
    """
    a = report.attrs
    w_irr = a["omega_irregular"]
    lines = [
        f"Kernel quality{' - ' + a['vessel'] if a.get('vessel') else ''}: window {a['kernel_duration_s']:g} s, "
        f"dt {a['dt_s']:g} s, U = {a['forward_speed']:g} m/s (pitch positive bow down)",
        f"B(omega) extension above the last BEM frequency {a['omega_cut']:g} rad/s up to "
        f"{a['omega_ext_max']:g} rad/s: {a['tail_law']}",
        f"Below the first BEM frequency: {a['low_frequency_law']}",
        f"First irregular frequency (as for a box of the file's L, B, T): "
        f"{'unknown geometry' if not np.isfinite(w_irr) else f'{w_irr:.2f} rad/s'}; lid used: {a['lid_used']}",
        f"Thresholds: decay <= {a['decay_threshold']:g}, Ogilvie <= {a['ogilvie_threshold']:g} "
        f"(over {a['ogilvie_range']}), spike > {a['spike_threshold']:g} of pair peak",
        "",
        f"{'pair':<14}{'decay':>9}{'':>5}{'A err':>9}{'B err':>9}{'':>5}{'ext K(0)':>10}"
        f"{'ext |K|2':>10}{'spikes':>8}",
    ]
    for i in report.influenced_dof.values:
        for r in report.radiating_dof.values:
            p = report.sel(influenced_dof=i, radiating_dof=r)
            lines.append(
                f"{f'{i}-{r}':<14}{float(p.decay_ratio):>9.2e}{'ok' if p.decay_ok else 'BAD':>5}"
                f"{float(p.added_mass_error):>9.2%}{float(p.damping_error):>9.2%}"
                f"{'ok' if p.ogilvie_ok else 'BAD':>5}{float(p.extension_fraction_K0):>10.1%}"
                f"{float(p.extension_fraction_L2):>10.1%}{int(p.n_spikes):>8d}")
    flagged = report.omega.values[report.flagged.values]
    lines.append("")
    lines.append("Flagged frequencies: " + (", ".join(f"{w:g}" for w in flagged) + " rad/s "
                                            "(lid first; clean_irregular drops them)"
                                            if flagged.size else "none"))
    return "\n".join(lines)
