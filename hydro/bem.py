"""Capytaine runner for side hulls in heave and pitch.

The default, :func:`solve_demihull` (a box or Wigley hull) or :func:`solve_hull_mesh`
(any wetted hull mesh, :mod:`ses_sim.hydro.mesh`), solves one demi-hull alone and multiplies
its coefficients by the number of hulls: at speed the hulls do not interact
(docs/model.md, BEM data), and the joined zero-speed twin-hull solve has gap resonances
that spoil the kernels (§10). :func:`solve_twin_hulls` solves both hulls
jointly, each with its own lid, for low speed and zero-speed structures.

All of them refuse (or, on request, drop) frequencies the mesh does not resolve
(longest panel edge <= λ/8, :func:`ses_sim.hydro.mesh.resolution_report`), and can
reuse an earlier identical run from the cache of :mod:`ses_sim.hydro.cache`.
"""

from __future__ import annotations

import logging
import os
from typing import Literal, Sequence

import numpy as np
import xarray as xr
import capytaine as cpt
from capytaine.meshes.abstract_meshes import AbstractMesh
from tqdm.auto import tqdm

from .cache import CacheSpec, bem_cache_key, cache_dir, load_cached, store_cached
from .dataset import DEFAULT_DOFS, from_capytaine
from .hydrostatics import hull_hydrostatics
from .mesh import (HullShape, demihull_lid, demihull_mesh, resolution_report,
                   resolved_omega_max, twin_hull_mesh)

LOG = logging.getLogger(__name__)

#: Capytaine's wave direction for head seas (waves travelling towards -x).
HEAD_SEAS = np.pi
#: Rotation centre of the rigid-body DOFs [m]: the origin of docs/model.md (Conventions).
ROTATION_CENTER = (0.0, 0.0, 0.0)


def check_omega_resolved(omega_rad_s: np.ndarray, panel_size_m: float, g: float = 9.81) -> None:
    """Raise ValueError if the frequencies exceed what the mesh resolves.

    Parameters
    ----------
    omega_rad_s : array
        Frequencies to solve [rad/s].
    panel_size_m : float
        Largest panel edge of the hull and lid meshes [m].
    g : float, optional
        Gravity [m/s^2].
    """
    w_max = resolved_omega_max(panel_size_m, g)
    top = float(np.max(omega_rad_s))
    if top > w_max * (1 + 1e-9):
        raise ValueError(
            f"omega up to {top:.3f} rad/s exceeds what panels of {panel_size_m:.3f} m resolve "
            f"(panel <= lambda/8 gives omega <= {w_max:.3f} rad/s); refine the mesh or "
            f"cap the frequencies (kernels extend B above the cap)")


def solve_body(mesh: AbstractMesh, lid_mesh: AbstractMesh | None, omega_rad_s: np.ndarray, *,
               rho: float = 1025.0, g: float = 9.81, dofs: Sequence[str] = DEFAULT_DOFS,
               progress: bool = True, cache: CacheSpec = False) -> xr.Dataset:
    """Radiation, head-sea diffraction and a direct omega = inf radiation solve.

    Parameters
    ----------
    mesh : AbstractMesh
        Immersed hull mesh in the body frame (the phase reference is x = 0).
    lid_mesh : AbstractMesh or None
        Irregular-frequency lid, or None.
    omega_rad_s : array
        Finite frequencies [rad/s].
    rho, g : float
        Water density [kg/m^3] and gravity [m/s^2].
    dofs : sequence of str
        Rigid-body DOFs about the origin (0, 0, 0).
    progress : bool
        Show a progress bar over the frequencies (and a line on a cache hit).
    cache : bool or path, optional
        Reuse or store the result in the BEM cache (:mod:`ses_sim.hydro.cache`): False
        (default) for none, True for ``$SES_SIM_CACHE`` or
        ``~/.cache/ses-sim/bem``, or a directory.

    Returns
    -------
    xarray.Dataset
        Capytaine's own dataset (``e^{-iωt}``), omega = inf included; export it
        with ``capytaine.export_dataset`` if the raw result is wanted. From the
        cache, the DOF coordinates are plain strings rather than categorical.
    """
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid_mesh,
                            dofs=cpt.rigid_body_dofs(rotation_center=ROTATION_CENTER),
                            center_of_mass=ROTATION_CENTER).with_only_dofs(list(dofs))
    solver = cpt.BEMSolver()
    omegas = [float(w) for w in np.asarray(omega_rad_s, dtype=float)] + [np.inf]
    directory = cache_dir(cache)
    if directory is not None:
        key = bem_cache_key(mesh, lid_mesh, np.array(omegas), dofs=dofs,
                            rotation_center=ROTATION_CENTER, rho=rho, g=g, water_depth=np.inf,
                            wave_directions=[HEAD_SEAS], forward_speed=0.0,
                            capytaine_version=cpt.__version__,
                            solver_settings=solver.exportable_settings)
        cached = load_cached(directory, key)
        if cached is not None:
            LOG.info("BEM cache hit: %s.nc", directory / key)
            return cached
    common = dict(body=body, rho=rho, g=g)
    results = []
    for w in tqdm(omegas, desc="BEM frequencies", unit="omega", disable=not progress):
        problems = [cpt.RadiationProblem(omega=w, radiating_dof=d, **common) for d in dofs]
        if np.isfinite(w):
            problems.append(cpt.DiffractionProblem(omega=w, wave_direction=HEAD_SEAS, **common))
        results.extend(solver.solve_all(problems, progress_bar=False))
    raw = cpt.assemble_dataset(results, hydrostatics=False)
    if directory is not None:
        store_cached(directory, key, raw, description=dict(
            mesh=str(mesh.name), hull_panels=mesh.nb_faces,
            lid_panels=lid_mesh.nb_faces if lid_mesh is not None else 0,
            omega=omegas, dofs=list(dofs), rho=rho, g=g))
    return raw


def _check_omega(omega_rad_s: np.ndarray) -> np.ndarray:
    omega = np.sort(np.asarray(omega_rad_s, dtype=float))
    if omega.size == 0 or not np.all(np.isfinite(omega)) or omega[0] <= 0:
        raise ValueError("omega_rad_s must hold finite positive frequencies "
                         "(omega = inf is solved automatically for A_inf)")
    return omega


def _solve_meshes(mesh: AbstractMesh, lid_mesh: AbstractMesh | None, omega: np.ndarray, *,
                  rho: float, g: float, multiplier: int, n_hulls: int, draft_m: float,
                  trim_rad: float, unresolved: str, progress: bool, cache: CacheSpec,
                  raw_path: str | os.PathLike | None, source: str,
                  attrs: dict) -> xr.Dataset:
    """Resolution check, (cached) solve, exact hydrostatics and conversion."""
    if unresolved not in ("raise", "drop"):
        raise ValueError(f"unresolved={unresolved!r}: use 'raise' or 'drop'")
    # Check the meshes actually built: clipping a trimmed hull can make panels
    # larger than the target size.
    report = resolution_report(mesh, omega, g, lid_mesh=lid_mesh)
    summary = report.attrs["summary"]
    LOG.info("%s", summary)
    actual = float(report.max_panel_size)
    if not report.resolved.all():
        if unresolved == "raise" or not report.resolved.any():
            check_omega_resolved(omega, actual, g)
        # Above the cap the kernels extend B(omega) with their stated tail.
        omega = omega[report.resolved.values]
    raw = solve_body(mesh, lid_mesh, omega, rho=rho, g=g, progress=progress, cache=cache)
    if raw_path is not None:
        cpt.export_dataset(raw_path, raw, format="netcdf")
    hs = hull_hydrostatics(mesh, rho=rho, g=g)
    lid_panels = lid_mesh.nb_faces if lid_mesh is not None else 0
    ds = from_capytaine(raw, n_hulls=multiplier, hydrostatic_stiffness=hs["stiffness"],
                        displaced_volume=hs["displaced_volume"], draft_m=draft_m,
                        trim_rad=trim_rad,
                        source=(f"{source}, panel {actual:.4f} m, {mesh.nb_faces} hull + "
                                f"{lid_panels} lid panels, lid={lid_mesh is not None}"))
    ds.attrs.update(attrs, n_hulls=int(n_hulls), panel_size_m=actual,
                    omega_resolved_max=resolved_omega_max(actual, g),
                    resolution_summary=summary)
    return ds


def solve_hull_mesh(mesh: AbstractMesh, lid_mesh: AbstractMesh | None, omega_rad_s: np.ndarray, *,
                    draft_m: float, trim_rad: float, hull_kind: str, n_hulls: int = 2,
                    length_m: float = np.nan, beam_m: float = np.nan, rho: float = 1025.0,
                    g: float = 9.81, progress: bool = True,
                    raw_path: str | os.PathLike | None = None,
                    unresolved: Literal["raise", "drop"] = "raise", cache: CacheSpec = False,
                    source: str | None = None) -> xr.Dataset:
    """BEM coefficients of one given wetted side-hull mesh, times ``n_hulls``, in our data model.

    Parameters
    ----------
    mesh : AbstractMesh
        Wetted hull surface in the body frame, open at z = 0, normals into the
        fluid (e.g. :func:`ses_sim.hydro.mesh.immersed_hull`).
    lid_mesh : AbstractMesh or None
        Irregular-frequency lid with the hull's symmetry nesting
        (e.g. :func:`ses_sim.hydro.mesh.waterline_lid`), or None.
    omega_rad_s : array
        Finite wave frequencies [rad/s]. All must be resolved by the hull and
        the lid (longest panel edge <= lambda/8), unless ``unresolved="drop"``.
    draft_m : float
        Keel depth below the calm waterline at x = 0 [m] that the mesh was made
        at (stored for the check of the file against the equilibrium).
    trim_rad : float
        Trim of the mesh [rad], positive bow down.
    hull_kind : str
        The hull's kind (``hull.kind`` of the vessel: box, wigley, sections, mesh).
    n_hulls : int, optional
        Coefficients are multiplied by this (hull interaction neglected).
    length_m, beam_m : float, optional
        Length and largest beam of one hull [m]; the quality report estimates the
        box irregular frequency from them and the draft.
    rho, g : float, optional
        Water density [kg/m^3] and gravity [m/s^2].
    progress, raw_path, unresolved, cache
        As for :func:`solve_demihull`.
    source : str, optional
        Provenance note; the panel counts and the lid are appended.

    Returns
    -------
    xarray.Dataset
        Our data model (see ``ses_sim.hydro.dataset``), buoyancy-only hydrostatics
        integrated exactly on the mesh. Attrs: ``draft_m``, ``trim_rad``,
        ``n_hulls``, ``hull_kind``, ``hull_model``, ``length_m``, ``beam_m``,
        ``panel_size_m`` (longest edge of hull and lid), ``omega_resolved_max``
        [rad/s] and ``resolution_summary``.
    """
    omega = _check_omega(omega_rad_s)
    return _solve_meshes(
        mesh, lid_mesh, omega, rho=rho, g=g, multiplier=n_hulls, n_hulls=n_hulls,
        draft_m=float(draft_m), trim_rad=float(trim_rad), unresolved=unresolved, progress=progress,
        cache=cache, raw_path=raw_path,
        source=source or f"ses_sim.hydro.bem.solve_hull_mesh: {hull_kind} hull {mesh.name}",
        attrs=dict(length_m=float(length_m), beam_m=float(beam_m), hull_kind=str(hull_kind),
                   hull_model=f"one demi-hull solved alone, times {n_hulls} "
                              "(hull interaction neglected)"))


def solve_demihull(length_m: float, beam_m: float, draft_m: float, trim_rad: float,
                   omega_rad_s: np.ndarray, panel_size_m: float, rho: float = 1025.0,
                   g: float = 9.81, n_hulls: int = 2, lid: bool = True,
                   progress: bool = True, raw_path: str | os.PathLike | None = None, *,
                   shape: HullShape = "box", unresolved: Literal["raise", "drop"] = "raise",
                   cache: CacheSpec = False) -> xr.Dataset:
    """BEM coefficients of one side hull centred on x = 0, times ``n_hulls``, in our data model.

    Parameters
    ----------
    length_m, beam_m, draft_m : float
        Hull length, beam and draft at x = 0 [m].
    trim_rad : float
        Trim [rad], positive bow down, about the origin.
    omega_rad_s : array
        Finite wave frequencies [rad/s]. All must be resolved by the mesh
        (longest panel edge <= lambda/8), unless ``unresolved="drop"``.
    panel_size_m : float
        Target panel edge [m].
    rho, g : float, optional
        Water density [kg/m^3] and gravity [m/s^2].
    n_hulls : int, optional
        Coefficients are multiplied by this (hull interaction neglected).
    lid : bool, optional
        Add an irregular-frequency lid inside the waterplane.
    progress : bool, optional
        Print the resolution summary and show a progress bar over the
        frequencies (both on stderr).
    raw_path : path, optional
        Also write Capytaine's raw dataset (one hull) there as NetCDF.
    shape : {"box", "wigley"}, optional
        Hull shape (:func:`ses_sim.hydro.mesh.demihull_mesh`).
    unresolved : {"raise", "drop"}, optional
        For frequencies above what the mesh resolves: raise ValueError, or
        solve only the resolved ones (ValueError if none is).
    cache : bool or path, optional
        BEM cache, as for :func:`solve_body`; off by default.

    Returns
    -------
    xarray.Dataset
        As :func:`solve_hull_mesh` gives it, with ``hull_shape`` (= ``hull_kind``)
        in the attrs too.
    """
    _check_omega(omega_rad_s)
    mesh = demihull_mesh(length_m, beam_m, draft_m, panel_size_m, trim_rad, shape=shape)
    lid_mesh = demihull_lid(length_m, beam_m, draft_m, panel_size_m, trim_rad,
                            shape=shape) if lid else None
    ds = solve_hull_mesh(
        mesh, lid_mesh, omega_rad_s, draft_m=draft_m, trim_rad=trim_rad, hull_kind=shape,
        n_hulls=n_hulls, length_m=length_m, beam_m=beam_m, rho=rho, g=g, progress=progress,
        raw_path=raw_path, unresolved=unresolved, cache=cache,
        source=f"ses_sim.hydro.bem.solve_demihull: {shape} {length_m} x {beam_m} x {draft_m} m")
    ds.attrs["hull_shape"] = shape
    return ds


def solve_twin_hulls(length_m: float, beam_m: float, draft_m: float, trim_rad: float,
                     omega_rad_s: np.ndarray, panel_size_m: float, spacing_m: float,
                     rho: float = 1025.0, g: float = 9.81, lid: bool = True,
                     progress: bool = True, raw_path: str | os.PathLike | None = None, *,
                     shape: HullShape = "box", unresolved: Literal["raise", "drop"] = "raise",
                     cache: CacheSpec = False) -> xr.Dataset:
    """BEM coefficients of two side hulls solved jointly, in our data model.

    For low speed and zero-speed structures only: at speed, use
    :func:`solve_demihull`, since the joined zero-speed solve shows gap
    resonances that do not exist at speed (docs/model.md, BEM data). Each hull has
    its own lid inside its waterplane; the free surface of the gap (the
    cushion) stays free.

    Parameters
    ----------
    length_m, beam_m, draft_m, trim_rad, omega_rad_s, panel_size_m
        As for :func:`solve_demihull`.
    spacing_m : float
        Distance between the hull centreplanes [m]; the hulls lie at
        y = ±spacing_m/2 and at the same x.
    rho, g, lid, progress, raw_path, shape, unresolved, cache
        As for :func:`solve_demihull`; ``raw_path`` gets the joint result.

    Returns
    -------
    xarray.Dataset
        Our data model for both hulls together (``n_hulls = 2``, nothing
        multiplied), with attrs as for :func:`solve_demihull` plus
        ``spacing_m``.
    """
    omega = _check_omega(omega_rad_s)
    mesh = twin_hull_mesh(demihull_mesh(length_m, beam_m, draft_m, panel_size_m, trim_rad,
                                        shape=shape), spacing_m)
    # Lids per hull (docs/model.md, BEM data: generate_lid on the joined mesh spans the gap).
    lid_mesh = twin_hull_mesh(demihull_lid(length_m, beam_m, draft_m, panel_size_m, trim_rad,
                                           shape=shape), spacing_m) if lid else None
    return _solve_meshes(
        mesh, lid_mesh, omega, rho=rho, g=g, multiplier=1, n_hulls=2,
        draft_m=draft_m, trim_rad=trim_rad, unresolved=unresolved, progress=progress,
        cache=cache, raw_path=raw_path,
        source=(f"ses_sim.hydro.bem.solve_twin_hulls: 2 {shape} hulls {length_m} x {beam_m} x "
                f"{draft_m} m, spacing {spacing_m} m"),
        attrs=dict(length_m=float(length_m), beam_m=float(beam_m), hull_shape=shape,
                   spacing_m=float(spacing_m),
                   hull_model="two hulls solved jointly (interaction included)"))
