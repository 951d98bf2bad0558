"""The internal hydrodynamic data model, its validation, conversion and NetCDF I/O.

Our dataset (see :func:`from_capytaine`) holds zero-speed linear coefficients
in the body frame of docs/model.md (Conventions), with complex amplitudes in ``e^{+iωt}``.
Excitation is per unit wave amplitude of the head-sea incident wave
``ζ = Re{a e^{i(ωt + kx)}}`` (waves travelling towards -x), phase referenced
at x = 0.

Capytaine uses ``e^{-iωt}`` and, for ``wave_direction = π``, the incident wave
``Re{a e^{-i(kx + ωt)}}``, which is the complex conjugate of ours with the same
real value. So a Capytaine force ``F`` becomes ``conj(F)`` here, with no
other phase change.
"""

from __future__ import annotations

import os
from typing import Sequence

import numpy as np
import xarray as xr

DEFAULT_DOFS: tuple[str, ...] = ("Heave", "Pitch")
MATRIX_DIMS = ("influenced_dof", "radiating_dof")
MIN_FREQUENCIES = 10
_NC_ENGINE = "netcdf4"  # h5netcdf needs h5py, which is not installed here

# Units per DOF pair: influenced (force or moment) over radiating (metre or radian).
_FORCE = {"Heave": "N", "Pitch": "N m", "Surge": "N", "Sway": "N", "Roll": "N m", "Yaw": "N m"}
_MOTION = {"Heave": "m", "Pitch": "rad", "Surge": "m", "Sway": "m", "Roll": "rad", "Yaw": "rad"}
# Any other DOF is a generalized mode of the water surface (ses_sim.hydro.cushion_modes):
# a dimensionless shape times an amplitude in m, whose generalized force is in N.
_MODE_FORCE, _MODE_MOTION = "N", "m"

_LONG_NAMES = {
    "added_mass": "added mass (pitch positive bow down)",
    "radiation_damping": "radiation damping (pitch positive bow down)",
    "added_mass_inf": "infinite-frequency added mass (direct BEM solve)",
    "excitation": "wave excitation (Froude-Krylov + diffraction) per unit wave amplitude, "
                  "e^{+i omega t}, head seas, phase at x=0",
    "froude_krylov": "Froude-Krylov part of the excitation per unit wave amplitude, "
                     "e^{+i omega t}, head seas, phase at x=0",
    "hydrostatic_stiffness": "hull buoyancy stiffness about the origin (no -m g z_G term)",
    "displaced_volume": "displaced volume of all hulls",
}


def pair_units(kind: str, influenced: str, radiating: str) -> str:
    """Units of one DOF pair of a coefficient ``kind``.

    Parameters
    ----------
    kind : {"added_mass", "radiation_damping", "hydrostatic_stiffness", "kernel"}
        Coefficient kind.
    influenced, radiating : str
        DOF names.

    Returns
    -------
    str
        For example ``"N m s^2/rad"`` for the Pitch-Pitch added mass and
        ``"N/(m/s)/s"`` for the Heave-Heave kernel.
    """
    force, motion = _FORCE.get(influenced, _MODE_FORCE), _MOTION.get(radiating, _MODE_MOTION)
    if kind == "kernel":
        # K(t) multiplies a velocity inside a time integral.
        return f"{force}/({motion}/s)/s"
    time_power = {"added_mass": " s^2", "radiation_damping": " s",
                  "hydrostatic_stiffness": ""}[kind]
    return f"{force}{time_power}/{motion}"


def _matrix_units(kind: str, dofs: Sequence[str]) -> str:
    return "; ".join(f"{i}-{r}: {pair_units(kind, i, r)}" for i in dofs for r in dofs)


def _set_var_attrs(ds: xr.Dataset) -> xr.Dataset:
    dofs = [str(d) for d in ds.influenced_dof.values]
    units = {
        "added_mass": _matrix_units("added_mass", dofs),
        "added_mass_inf": _matrix_units("added_mass", dofs),
        "radiation_damping": _matrix_units("radiation_damping", dofs),
        "hydrostatic_stiffness": _matrix_units("hydrostatic_stiffness", dofs),
        "excitation": "; ".join(f"{d}: {_FORCE.get(d, _MODE_FORCE)}/m" for d in dofs),
        "froude_krylov": "; ".join(f"{d}: {_FORCE.get(d, _MODE_FORCE)}/m" for d in dofs),
        "displaced_volume": "m^3",
    }
    for name in ds.data_vars:
        ds[name].attrs.update(units=units[name], long_name=_LONG_NAMES[name])
    ds["omega"].attrs.update(units="rad/s", long_name="wave (radian) frequency")
    return ds


def _select_dofs(da: xr.DataArray, dofs: Sequence[str]) -> xr.DataArray:
    """Select DOFs by name; Capytaine may store them as categorical coordinates."""
    for dim in MATRIX_DIMS:
        if dim in da.dims:
            da = da.assign_coords({dim: [str(v) for v in da[dim].values]})
            missing = set(dofs) - set(da[dim].values)
            if missing:
                raise ValueError(f"Capytaine dataset lacks DOF(s) {sorted(missing)} in {dim}; "
                                 f"solve with dofs {list(dofs)}")
            da = da.sel({dim: list(dofs)})
    return da


def from_capytaine(cpt_ds: xr.Dataset, n_hulls: int = 1,
                   dofs: Sequence[str] = DEFAULT_DOFS, *,
                   hydrostatic_stiffness: np.ndarray | None = None,
                   displaced_volume: float | None = None,
                   draft_m: float | None = None, trim_rad: float = 0.0,
                   wave_direction: float = np.pi,
                   source: str = "capytaine") -> xr.Dataset:
    """Convert a Capytaine result dataset (2.x or 3.x layout) into our data model.

    Parameters
    ----------
    cpt_ds : xarray.Dataset
        Output of ``capytaine.assemble_dataset`` or ``BEMSolver.fill_dataset``,
        complex values in ``e^{-iωt}``. An ``omega = inf`` entry, if present,
        gives ``added_mass_inf``.
    n_hulls : int, optional
        Every coefficient is multiplied by this (identical hulls at the same x,
        interaction neglected, docs/model.md, BEM data).
    dofs : sequence of str, optional
        DOFs to keep, in this order.
    hydrostatic_stiffness : (n_dof, n_dof) array, optional
        Buoyancy stiffness of ONE hull [N/m, N/rad, N m/rad]. Default: the
        Capytaine ``hydrostatic_stiffness`` variable, which includes the
        ``-m g z_G`` term of the Capytaine body's centre of mass.
    displaced_volume : float, optional
        Displaced volume of ONE hull [m^3]. Default: ``disp_mass / rho``.
    draft_m : float, optional
        Draft at x = 0 [m]. Default: Capytaine's ``draught`` variable.
    trim_rad : float, optional
        Trim of the mesh [rad], positive bow down.
    wave_direction : float, optional
        Capytaine wave direction holding head seas [rad].
    source : str, optional
        Provenance note stored in the attrs.

    Returns
    -------
    xarray.Dataset
        Our data model; see the module docstring and ``validate_hydro``.
    """
    dofs = [str(d) for d in dofs]
    omega_all = np.asarray(cpt_ds.omega.values, dtype=float)
    finite = np.isfinite(omega_all) & (omega_all > 0)
    order = np.argsort(omega_all[finite])
    omega = omega_all[finite][order]
    rho = float(cpt_ds.rho.values)
    g = float(cpt_ds.g.values)

    def matrix(name: str) -> xr.DataArray:
        # By name, never by position: Capytaine 2.x stored (radiating, influenced).
        da = _select_dofs(cpt_ds[name], dofs).transpose("omega", *MATRIX_DIMS)
        return da

    def per_omega(da: xr.DataArray) -> np.ndarray:
        return np.asarray(da.isel(omega=np.flatnonzero(finite)[order]).values)

    data_vars = {}
    am = matrix("added_mass")
    data_vars["added_mass"] = (("omega", *MATRIX_DIMS), n_hulls * per_omega(am))
    data_vars["radiation_damping"] = (("omega", *MATRIX_DIMS),
                                      n_hulls * per_omega(matrix("radiation_damping")))
    inf_idx = np.flatnonzero(np.isinf(omega_all))
    if inf_idx.size:
        data_vars["added_mass_inf"] = (MATRIX_DIMS, n_hulls * np.asarray(am.isel(omega=inf_idx[0]).values))
    for ours, theirs in (("excitation", "excitation_force"), ("froude_krylov", "Froude_Krylov_force")):
        if theirs in cpt_ds:
            da = _select_dofs(cpt_ds[theirs], dofs)
            if "wave_direction" in da.dims:
                da = da.sel(wave_direction=wave_direction, method="nearest")
            da = da.transpose("omega", "influenced_dof")
            # e^{-iωt} -> e^{+iωt}: complex conjugate (see module docstring).
            data_vars[ours] = (("omega", "influenced_dof"),
                               n_hulls * np.conj(per_omega(da)).astype(np.complex128))
    for given, needed in ((hydrostatic_stiffness, "hydrostatic_stiffness"), (displaced_volume, "disp_mass")):
        if given is None and needed not in cpt_ds:
            raise ValueError(f"Capytaine dataset has no '{needed}'; pass it to from_capytaine "
                             "(e.g. from ses_sim.hydro.hydrostatics.hull_hydrostatics)")
    if hydrostatic_stiffness is None:
        hydrostatic_stiffness = _select_dofs(cpt_ds["hydrostatic_stiffness"], dofs) \
            .transpose(*MATRIX_DIMS).values
    data_vars["hydrostatic_stiffness"] = (MATRIX_DIMS, n_hulls * np.asarray(hydrostatic_stiffness, float))
    if displaced_volume is None:
        displaced_volume = float(cpt_ds["disp_mass"].values) / rho
    data_vars["displaced_volume"] = ((), n_hulls * float(displaced_volume))
    if draft_m is None:
        draft_m = float(cpt_ds["draught"].values) if "draught" in cpt_ds else float("nan")
    depth = float(cpt_ds.water_depth.values) if "water_depth" in cpt_ds.coords else np.inf
    speed = float(cpt_ds.forward_speed.values) if "forward_speed" in cpt_ds.coords else 0.0
    if speed != 0.0:
        raise ValueError(f"Capytaine dataset has forward_speed={speed}; the data model holds "
                         "zero-speed coefficients (speed terms are added later)")
    ds = xr.Dataset(
        data_vars,
        coords={"omega": omega, "influenced_dof": dofs, "radiating_dof": dofs},
        attrs={
            "rho": rho, "g": g,
            "water_depth": "inf" if np.isinf(depth) else depth,
            "forward_speed": 0.0,
            "draft_m": float(draft_m), "trim_rad": float(trim_rad),
            "n_hulls": int(n_hulls),
            "capytaine_version": str(cpt_ds.attrs.get("capytaine_version", "unknown")),
            "source": source,
            "complex_convention": "exp(+i omega t)",
        },
    )
    return _set_var_attrs(ds)


def validate_hydro(ds: xr.Dataset, dofs: Sequence[str] = DEFAULT_DOFS) -> xr.Dataset:
    """Check a hydro dataset; raise a one-line ValueError naming the problem.

    Parameters
    ----------
    ds : xarray.Dataset
        Dataset in our data model.
    dofs : sequence of str, optional
        DOFs that must be present.

    Returns
    -------
    xarray.Dataset
        ``ds`` itself, for chaining.
    """
    required = ("added_mass", "radiation_damping", "added_mass_inf", "excitation",
                "hydrostatic_stiffness", "displaced_volume")
    for name in required:
        if name not in ds:
            hint = (" (solve omega=inf directly, e.g. ses_sim.hydro.bem.solve_demihull)"
                    if name == "added_mass_inf" else " (rebuild the hydro file)")
            raise ValueError(f"hydro dataset is missing variable '{name}'{hint}")
    for dim in ("omega", *MATRIX_DIMS):
        if dim not in ds.coords:
            raise ValueError(f"hydro dataset has no '{dim}' coordinate (rebuild the hydro file)")
        missing = set(dofs) - {str(v) for v in ds[dim].values} if dim != "omega" else set()
        if missing:
            raise ValueError(f"hydro dataset lacks DOF(s) {sorted(missing)} in '{dim}' "
                             f"(solve the BEM with dofs {list(dofs)})")
    omega = np.asarray(ds.omega.values, dtype=float)
    if omega.size < MIN_FREQUENCIES:
        raise ValueError(f"hydro dataset has only {omega.size} frequencies in 'omega'; "
                         f"use at least {MIN_FREQUENCIES} (step about 0.1 rad/s)")
    if not np.all(np.isfinite(omega)) or np.any(omega <= 0):
        raise ValueError("hydro coordinate 'omega' must be finite and positive "
                         "(store the infinite-frequency result in 'added_mass_inf')")
    if np.any(np.diff(omega) <= 0):
        raise ValueError("hydro coordinate 'omega' is not strictly ascending; sort it "
                         "(ds.sortby('omega')) and drop duplicates")
    for name in required:
        values = np.asarray(ds[name].values)
        if not np.all(np.isfinite(values)):
            n_bad = int(np.sum(~np.isfinite(values)))
            raise ValueError(f"hydro variable '{name}' has {n_bad} NaN/inf value(s); "
                             "re-run the BEM at those frequencies or drop them")
    return ds


def write_hydro(ds: xr.Dataset, path: str | os.PathLike) -> None:
    """Write a hydro dataset to NetCDF (complex variables split into _re/_im).

    Parameters
    ----------
    ds : xarray.Dataset
        Dataset in our data model.
    path : str or path-like
        Output file.
    """
    out = ds.copy()
    for name in list(out.data_vars):
        if np.iscomplexobj(out[name].values):
            da = out[name]
            out[f"{name}_re"] = da.real.assign_attrs(da.attrs, part="real")
            out[f"{name}_im"] = da.imag.assign_attrs(da.attrs, part="imag")
            out = out.drop_vars(name)
    out.to_netcdf(path, engine=_NC_ENGINE)


def read_hydro(path: str | os.PathLike) -> xr.Dataset:
    """Read a file written by :func:`write_hydro` (no validation).

    Parameters
    ----------
    path : str or path-like
        NetCDF file.

    Returns
    -------
    xarray.Dataset
        Complex variables recombined from their _re/_im parts, loaded in memory.
    """
    with xr.open_dataset(path, engine=_NC_ENGINE) as f:
        ds = f.load()
    for name in [n for n in ds.data_vars if str(n).endswith("_re")]:
        base = str(name)[:-3]
        if f"{base}_im" in ds:
            attrs = {k: v for k, v in ds[name].attrs.items() if k != "part"}
            ds[base] = (ds[name] + 1j * ds[f"{base}_im"]).astype(np.complex128).assign_attrs(attrs)
            ds = ds.drop_vars([name, f"{base}_im"])
    return ds


def load_hydro(path: str | os.PathLike, dofs: Sequence[str] = DEFAULT_DOFS) -> xr.Dataset:
    """Read and validate a hydro NetCDF file.

    Parameters
    ----------
    path : str or path-like
        NetCDF file written by :func:`write_hydro`.
    dofs : sequence of str, optional
        DOFs that must be present.

    Returns
    -------
    xarray.Dataset
        The validated dataset.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not a readable NetCDF file or fails :func:`validate_hydro`.
    """
    if not os.path.isfile(path):
        raise FileNotFoundError(f"hydro file not found: {os.fspath(path)} "
                                "(build it with the hydro build command first)")
    try:
        ds = read_hydro(path)
    except (OSError, ValueError, TypeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"hydro file {os.fspath(path)} is not a readable NetCDF file "
                         f"({first}); rebuild it") from exc
    try:
        return validate_hydro(ds, dofs)
    except ValueError as exc:
        raise ValueError(f"hydro file {os.fspath(path)}: {exc}") from exc
