"""Forward-speed terms on zero-speed BEM data (Salvesen, Tuck & Faltinsen 1970).

The zero-speed coefficients are taken at the encounter frequency ω and the STF
strip-theory speed terms are added (heave and pitch only; our axes, pitch positive
bow down and ``e^{+iωt}``, in which STF's signs hold unchanged)::

    A35 = A35⁰ - U B33⁰/ω²      B35 = B35⁰ + U A33⁰
    A53 = A53⁰ + U B33⁰/ω²      B53 = B53⁰ - U A33⁰
    A55 = A55⁰ + U² A33⁰/ω²     B55 = B55⁰ + U² B33⁰/ω²

and the heave diffraction force adds ``-(U/(iω_e)) X3ᴰ`` to the pitch excitation.
In the Cummins form ``B∞,35 = -B∞,53 = U A33∞`` and ``C∞,55 = -U² A33(0)`` (the
zero-frequency added mass from the sum rule, so that the kernel decays). The
derivation, the approximation's limits and the split are in docs/model.md
(Radiation, "Forward speed" and "Split into the Cummins form").
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.interpolate import PchipInterpolator

from .dataset import MATRIX_DIMS, pair_units
from .kernels import (DEFAULT_TAIL_POWER, MAX_FINE_POINTS, check_time_grid, complete_damping,
                      encounter_frequency, fine_frequency_grid, ogilvie_check, tapered_kernels)

HEAVE, PITCH = "Heave", "Pitch"
#: Tail exponent of A33⁰ - A33∞ above the last BEM frequency: -K33(0)/ω².
ADDED_MASS_TAIL_POWER = 2.0
#: Where :func:`apply_forward_speed` keeps each zero-speed radiation coefficient it
#: corrected: the shared-states fit (ses_sim.hydro.state_space) realizes the zero-speed
#: memory and adds the speed terms itself.
ZERO_SPEED_NAMES = {"added_mass": "added_mass_zero_speed",
                    "radiation_damping": "radiation_damping_zero_speed"}


def _check_zero_speed(ds: xr.Dataset) -> None:
    speed = float(ds.attrs.get("forward_speed", 0.0))
    if speed != 0.0:
        raise ValueError(f"hydro dataset already holds forward_speed={speed} m/s; speed terms "
                         "are added to zero-speed data only (pass the zero-speed dataset)")
    dofs = {str(d) for d in ds.influenced_dof.values} | {str(d) for d in ds.radiating_dof.values}
    if dofs != {HEAVE, PITCH}:
        raise ValueError(f"forward-speed terms are implemented for DOFs Heave and Pitch only, "
                         f"dataset has {sorted(dofs)}")


def _pair(da: xr.DataArray, i: str, j: str) -> np.ndarray:
    return np.asarray(da.sel(influenced_dof=i, radiating_dof=j).values)


def _b33_over_omega2(ds: xr.Dataset, omega_fine: np.ndarray, tail_power: float) -> np.ndarray:
    """B33⁰(ω)/ω² on ``omega_fine`` [kg]: linear from 0 below the first BEM
    frequency (B33 ∝ ω³ there, as the data shows), PCHIP over the BEM range,
    ``(ω_c/ω)^(tail_power+2)`` above (the B33 tail divided by ω²)."""
    omega = np.asarray(ds.omega.values, dtype=float)
    f = _pair(ds["radiation_damping"], HEAVE, HEAVE) / omega**2
    return complete_damping(omega, f[:, None], omega_fine, tail_power + 2.0)[:, 0]


def _a33_minus_inf(ds: xr.Dataset, omega_fine: np.ndarray, tail_power: float) -> np.ndarray:
    """A33⁰(ω) - A33∞ on ``omega_fine`` [kg]: linear from the sum-rule A33(0)
    (finite in 3-D deep water) to the first BEM frequency, PCHIP over the BEM
    range, ``(ω_c/ω)²`` above (A - A∞ → -K(0)/ω²). A constant below ω₁ would
    put a kink there whose Hilbert partner is a spurious B at low frequency."""
    omega = np.asarray(ds.omega.values, dtype=float)
    a33_inf = float(_pair(ds["added_mass_inf"], HEAVE, HEAVE))
    g = _pair(ds["added_mass"], HEAVE, HEAVE) - a33_inf
    out = complete_damping(omega, g[:, None], omega_fine, ADDED_MASS_TAIL_POWER)[:, 0]
    low = omega_fine < omega[0]
    g0 = zero_frequency_heave_added_mass(ds, tail_power) - a33_inf
    out[low] = g0 + (g[0] - g0) * omega_fine[low] / omega[0]
    return out


def zero_frequency_heave_added_mass(ds: xr.Dataset, tail_power: float = DEFAULT_TAIL_POWER) -> float:
    """A33(0) = A33∞ + (2/π) ∫₀^∞ B33⁰(ω)/ω² dω [kg] (Kramers-Kronig sum rule).

    Parameters
    ----------
    ds : xarray.Dataset
        Zero-speed hydro dataset.
    tail_power : float, optional
        Exponent n of the B33 tail above the last BEM frequency.

    Returns
    -------
    float
        Integrated exactly over the completion of :func:`forward_speed_kernels`
        (linear part, PCHIP, and the tail to infinity in closed form).
    """
    omega = np.asarray(ds.omega.values, dtype=float)
    f = _pair(ds["radiation_damping"], HEAVE, HEAVE) / omega**2
    w1, wc = omega[0], omega[-1]
    low = 0.5 * f[0] * w1
    mid = float(PchipInterpolator(omega, f).integrate(w1, wc))
    tail = f[-1] * wc / (tail_power + 1.0)
    return float(_pair(ds["added_mass_inf"], HEAVE, HEAVE)) + (2.0 / np.pi) * (low + mid + tail)


def _matrix_attrs(kind: str, dofs: list[str], long_name: str) -> dict:
    units = "; ".join(f"{i}-{r}: {pair_units(kind, i, r)}" for i in dofs for r in dofs)
    return {"units": units, "long_name": long_name}


def apply_forward_speed(ds: xr.Dataset, speed_m_s: float,
                        tail_power: float = DEFAULT_TAIL_POWER) -> xr.Dataset:
    """Add the STF forward-speed terms to zero-speed heave-pitch data.

    An approximation (see the module docstring), and what most practical codes
    do with zero-speed panel results.

    Parameters
    ----------
    ds : xarray.Dataset
        Zero-speed dataset in our data model (``ses_sim.hydro.dataset``), DOFs Heave
        and Pitch, with ``froude_krylov`` (the speed term acts on the
        diffraction part of the excitation only).
    speed_m_s : float
        Forward speed U [m/s], > 0 ahead, head seas.
    tail_power : float, optional
        Exponent of the B33 tail used for A33(0) (the C∞,55 term); use the same
        value for the kernels.

    Returns
    -------
    xarray.Dataset
        Same data model, plus:

        - ``added_mass``, ``radiation_damping``: A(ω;U), B(ω;U) with ``omega``
          now read as the **encounter** frequency;
        - ``excitation``: X(ω;U) with ``omega`` still the **wave** frequency
          (per unit wave amplitude, phase at x = 0), applied at
          ``omega_encounter`` (ω + ω²U/g, head seas, deep water);
          ``froude_krylov`` unchanged;
        - ``damping_inf`` B∞(U) and ``stiffness_inf`` C∞(U) (influenced_dof,
          radiating_dof); ``added_mass_inf`` is A∞(U) = A∞⁰;
        - ``added_mass_zero_speed``, ``radiation_damping_zero_speed``: A⁰(ω) and
          B⁰(ω) unchanged (:data:`ZERO_SPEED_NAMES`, :func:`zero_speed_radiation`);
        - attrs ``forward_speed`` [m/s], ``a33_zero_frequency`` (the A33(0) in
          C∞,55) and ``a33_lowest_bem`` (A33⁰ at the first BEM frequency) [kg].
    """
    _check_zero_speed(ds)
    if "froude_krylov" not in ds:
        raise ValueError("hydro dataset has no 'froude_krylov': the pitch excitation speed term "
                         "needs the heave diffraction part (excitation minus Froude-Krylov)")
    u = float(speed_m_s)
    omega = np.asarray(ds.omega.values, dtype=float)
    g = float(ds.attrs.get("g", 9.81))
    a33 = _pair(ds["added_mass"], HEAVE, HEAVE)
    b33 = _pair(ds["radiation_damping"], HEAVE, HEAVE)
    a33_inf = float(_pair(ds["added_mass_inf"], HEAVE, HEAVE))
    a33_zero = zero_frequency_heave_added_mass(ds, tail_power)

    out = ds.copy(deep=True)
    for name, kept in ZERO_SPEED_NAMES.items():
        out[kept] = ds[name].copy(deep=True).assign_attrs(
            long_name=ds[name].attrs.get("long_name", name) + "; zero speed, before the STF terms")
    am = out["added_mass"]
    bd = out["radiation_damping"]
    hp = dict(influenced_dof=HEAVE, radiating_dof=PITCH)
    ph = dict(influenced_dof=PITCH, radiating_dof=HEAVE)
    pp = dict(influenced_dof=PITCH, radiating_dof=PITCH)
    am.loc[hp] = _pair(ds["added_mass"], HEAVE, PITCH) - u * b33 / omega**2
    am.loc[ph] = _pair(ds["added_mass"], PITCH, HEAVE) + u * b33 / omega**2
    am.loc[pp] = _pair(ds["added_mass"], PITCH, PITCH) + u**2 * a33 / omega**2
    bd.loc[hp] = _pair(ds["radiation_damping"], HEAVE, PITCH) + u * a33
    bd.loc[ph] = _pair(ds["radiation_damping"], PITCH, HEAVE) - u * a33
    bd.loc[pp] = _pair(ds["radiation_damping"], PITCH, PITCH) + u**2 * b33 / omega**2

    dofs = [str(d) for d in ds.influenced_dof.values]
    zeros = xr.zeros_like(ds["added_mass_inf"], dtype=float)
    b_inf = zeros.copy()
    b_inf.loc[hp] = u * a33_inf
    b_inf.loc[ph] = -u * a33_inf
    c_inf = zeros.copy()
    c_inf.loc[pp] = -u**2 * a33_zero
    out["damping_inf"] = b_inf.assign_attrs(_matrix_attrs(
        "radiation_damping", dofs, "infinite-frequency damping B_inf(U) of the Cummins form "
        "(pitch positive bow down)"))
    out["stiffness_inf"] = c_inf.assign_attrs(_matrix_attrs(
        "hydrostatic_stiffness", dofs, "speed stiffness C_inf(U) of the Cummins form, "
        "C55 = -U^2 A33(0) (pitch positive bow down)"))

    omega_e = encounter_frequency(omega, u, g)
    x = ds["excitation"]
    x3_diffraction = x.sel(influenced_dof=HEAVE).values - ds["froude_krylov"].sel(influenced_dof=HEAVE).values
    out["excitation"].loc[dict(influenced_dof=PITCH)] = (
        x.sel(influenced_dof=PITCH).values - u / (1j * omega_e) * x3_diffraction)
    out["excitation"].attrs["long_name"] = (
        x.attrs.get("long_name", "wave excitation") + "; STF speed term -(U/(i omega_e)) X3_diffraction "
        "in pitch; omega is the wave frequency, applied at omega_encounter")
    out["omega_encounter"] = xr.DataArray(omega_e, dims="omega", attrs={
        "units": "rad/s", "long_name": "encounter frequency of each wave frequency, head seas"})
    for name in ("added_mass", "radiation_damping"):
        out[name].attrs["long_name"] = (ds[name].attrs.get("long_name", name)
                                        + f"; STF speed terms at U = {u:g} m/s; omega is the "
                                          "encounter frequency")
    out.attrs.update(
        forward_speed=u, a33_zero_frequency=a33_zero, a33_lowest_bem=float(a33[0]),
        speed_terms="Salvesen-Tuck-Faltinsen (1970) strip-theory terms on zero-speed 3-D BEM data "
                    "(an approximation); radiation omega = encounter frequency, excitation omega = "
                    "wave frequency",
    )
    return out


def zero_speed_radiation(ds_u: xr.Dataset) -> xr.Dataset:
    """The zero-speed radiation coefficients :func:`apply_forward_speed` made ``ds_u`` from.

    Parameters
    ----------
    ds_u : xarray.Dataset
        Output of :func:`apply_forward_speed`.

    Returns
    -------
    xarray.Dataset
        ``added_mass`` A⁰(ω) [kg, kg m, kg m²], ``radiation_damping`` B⁰(ω)
        [N s/m, ...] and ``added_mass_inf``, with the attrs of ``ds_u`` but
        ``forward_speed``.

    Raises
    ------
    ValueError
        If ``ds_u`` does not keep them (not made by :func:`apply_forward_speed`).
    """
    missing = [kept for kept in ZERO_SPEED_NAMES.values() if kept not in ds_u]
    if missing:
        raise ValueError(f"speed-corrected hydro dataset has no {missing}: make it with "
                         "apply_forward_speed from the zero-speed data")
    out = xr.Dataset({name: ds_u[kept] for name, kept in ZERO_SPEED_NAMES.items()}
                     | {"added_mass_inf": ds_u["added_mass_inf"]})
    out.attrs = {k: v for k, v in ds_u.attrs.items() if k != "forward_speed"}
    return out


def forward_speed_kernels(ds: xr.Dataset, speed_m_s: float, t_s: np.ndarray,
                          omega_ext_max: float | None = None,
                          tail_power: float = DEFAULT_TAIL_POWER,
                          taper_start_s: float | None = None, d_omega: float | None = None,
                          decay_threshold: float = 0.05,
                          max_fine_points: int = MAX_FINE_POINTS) -> xr.Dataset:
    """Retardation kernels K(t) at speed, from B(ω;U) - B∞(U).

    Each ingredient of B - B∞ is completed beyond the BEM range by its own law,
    then the sum is cosine-transformed as in
    :func:`ses_sim.hydro.kernels.retardation_kernels` (whose completion, grid and taper
    rules are kept for the zero-speed parts):

    - B_ij⁰: linear from B(0) = 0, PCHIP, tail ``B(ω_c)(ω_c/ω)^n``;
    - U(A33⁰ - A33∞) in pairs Heave-Pitch (+) and Pitch-Heave (-): linear from
      the sum-rule A33(0) below ω₁, PCHIP, tail ``(ω_c/ω)²``;
    - U² B33⁰/ω² in Pitch-Pitch: linear from 0, PCHIP, tail ``(ω_c/ω)^(n+2)``.

    At U = 0 the result equals ``retardation_kernels`` with the same arguments.

    Parameters
    ----------
    ds : xarray.Dataset
        ZERO-speed dataset (the ingredients need the zero-speed coefficients).
    speed_m_s : float
        Forward speed U [m/s].
    t_s : array
        Uniform kernel time grid [s] from 0; its last value is t_cut.
    omega_ext_max, tail_power, taper_start_s, d_omega, decay_threshold, max_fine_points
        As in :func:`ses_sim.hydro.kernels.retardation_kernels`.

    Returns
    -------
    xarray.Dataset
        As :func:`ses_sim.hydro.kernels.retardation_kernels` (``K``, ``decay_ratio``,
        ``extension_fraction_K0``, ``extension_fraction_L2``, same attrs;
        ``extension_fraction_K0`` is relative to (2/π)∫|B - B∞| dω, which is
        |K(0)| for a non-negative B), plus
        ``damping_completed`` (omega_ext, influenced_dof, radiating_dof): the
        completed B(ω;U) = B∞ + (B - B∞) the kernel was built from, on a
        display grid, and attrs ``forward_speed``.

    Raises
    ------
    ValueError
        If a kernel has not decayed (decay ratio above ``decay_threshold``), or
        the fine frequency grid is refused as in
        :func:`ses_sim.hydro.kernels.retardation_kernels`.
    """
    _check_zero_speed(ds)
    u = float(speed_m_s)
    t = check_time_grid(t_s)
    b = ds["radiation_damping"].transpose("omega", *MATRIX_DIMS)
    omega_bem = np.asarray(b.omega.values, dtype=float)
    dofs_i = [str(v) for v in b.influenced_dof.values]
    dofs_r = [str(v) for v in b.radiating_dof.values]
    n_i, n_r = len(dofs_i), len(dofs_r)
    omega_fine, omega_ext_max, _ = fine_frequency_grid(omega_bem, t, omega_ext_max, d_omega,
                                                       max_fine_points)

    b_fine = complete_damping(omega_bem, b.values.reshape(omega_bem.size, n_i * n_r),
                              omega_fine, tail_power).reshape(-1, n_i, n_r)
    ih, ip = dofs_i.index(HEAVE), dofs_i.index(PITCH)
    rh, rp = dofs_r.index(HEAVE), dofs_r.index(PITCH)
    if u != 0.0:
        g = _a33_minus_inf(ds, omega_fine, tail_power)
        b_fine[:, ih, rp] += u * g
        b_fine[:, ip, rh] -= u * g
        b_fine[:, ip, rp] += u**2 * _b33_over_omega2(ds, omega_fine, tail_power)

    # extension_fraction_K0 is measured against (2/π)∫|B - B∞| dω, not |K(0)|:
    # the speed part U(A33 - A33∞) integrates to zero (its kernel U∫₀ᵗK33
    # starts at 0), so a ratio to K(0) would be meaningless for the couplings.
    out = tapered_kernels(
        omega_fine, b_fine, t, dofs_i, dofs_r, float(omega_bem[-1]), taper_start_s,
        decay_threshold, k0_norm="absolute", label=f" at U = {u:g} m/s",
        long_names={"K": f"radiation retardation kernel at U = {u:g} m/s from B - B_inf, tapered",
                    "extension_fraction_K0": "|K(0) from B above omega_cut| / "
                                             "(2/pi) int |B - B_inf| d omega"},
        attrs={
            "omega_ext_max": omega_ext_max, "tail_power": float(tail_power),
            "tail_law": "B0(omega) = B0(omega_cut) (omega_cut/omega)^tail_power above omega_cut; "
                        "speed parts: A33 - A33_inf ~ omega^-2, B33/omega^2 ~ omega^-(tail_power+2)",
            "low_frequency_law": "B0 linear from B(0) = 0 to the first BEM frequency; "
                                 "A33 linear from the sum-rule A33(0) there",
            "d_omega": float(omega_fine[1] - omega_fine[0]), "forward_speed": u,
        })

    # The completed B(ω;U) on a display grid (every ~0.02 rad/s): what the
    # kernel was built from, tail included, for plots and reports.
    step = max(1, int(round(0.02 / (omega_fine[1] - omega_fine[0]))))
    b_inf = np.zeros((n_i, n_r))
    if u != 0.0:
        a33_inf = float(_pair(ds["added_mass_inf"], HEAVE, HEAVE))
        b_inf[ih, rp], b_inf[ip, rh] = u * a33_inf, -u * a33_inf
    b_show = b_fine[::step] + b_inf

    b_units = "; ".join(f"{i}-{r}: {pair_units('radiation_damping', i, r)}"
                        for i in dofs_i for r in dofs_r)
    out["damping_completed"] = xr.DataArray(
        b_show, dims=("omega_ext", *MATRIX_DIMS),
        coords={"omega_ext": ("omega_ext", omega_fine[::step], {"units": "rad/s"})},
        attrs={"units": b_units, "long_name": "completed B(omega;U) the kernel was built from "
                                              "(B_inf included)"})
    return out


def ogilvie_check_speed(ds_u: xr.Dataset, k_ds: xr.Dataset) -> xr.Dataset:
    """Ogilvie check of speed-corrected data in the Cummins form, C∞ and B∞ included.

    Checks ``A(ω) + C∞/ω² - A∞ = -(1/ω)∫K sin ωt dt`` and
    ``B(ω) - B∞ = ∫K cos ωt dt`` with :func:`ses_sim.hydro.kernels.ogilvie_check` on
    these memory parts. Errors are relative to the memory parts' own peaks:
    the ``U²A33/ω²`` growth of A55 at low frequency would otherwise hide them.

    Parameters
    ----------
    ds_u : xarray.Dataset
        Output of :func:`apply_forward_speed` (zero-speed data also work:
        missing ``damping_inf``/``stiffness_inf`` count as 0).
    k_ds : xarray.Dataset
        Kernels at the same speed (:func:`forward_speed_kernels`).

    Returns
    -------
    xarray.Dataset
        As :func:`ses_sim.hydro.kernels.ogilvie_check`, with ``added_mass_rebuilt``
        and ``damping_rebuilt`` the full coefficients
        ``A∞ - C∞/ω² - (1/ω)∫K sin`` and ``B∞ + ∫K cos``.
    """
    zeros = xr.zeros_like(ds_u["added_mass_inf"], dtype=float)
    b_inf = ds_u["damping_inf"] if "damping_inf" in ds_u else zeros
    c_inf = ds_u["stiffness_inf"] if "stiffness_inf" in ds_u else zeros
    w2 = ds_u.omega**2
    memory = ds_u.assign(added_mass=ds_u["added_mass"] + c_inf / w2,
                         radiation_damping=ds_u["radiation_damping"] - b_inf)
    check = ogilvie_check(memory, k_ds)
    w2_sel = check.added_mass_rebuilt.omega**2
    check["added_mass_rebuilt"] = (check["added_mass_rebuilt"] - c_inf / w2_sel).transpose(
        "omega", *MATRIX_DIMS)
    check["damping_rebuilt"] = (check["damping_rebuilt"] + b_inf).transpose("omega", *MATRIX_DIMS)
    check.attrs["forward_speed"] = float(ds_u.attrs.get("forward_speed", 0.0))
    return check
