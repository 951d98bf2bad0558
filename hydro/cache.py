"""On-disk cache of raw Capytaine results, keyed by everything that fixes them.

A BEM run costs seconds to minutes and is rebuilt whenever a vessel's hydro
file is; with nothing changed, it should be skipped. The key is a sha256 over:

- the hull and lid meshes (merged vertices and faces as bytes, and their
  symmetry nesting, which changes the numerics at round-off level);
- the frequencies (exact bytes, ``omega = inf`` included), the DOFs and their
  rotation centre, the wave directions and the forward speed;
- rho, g and the water depth;
- the Capytaine version and the solver's exportable settings (Green function,
  tabulation, linear solver, method);
- :data:`CACHE_FORMAT`, bumped whenever the set of problems solved per
  frequency or the stored layout changes.

What is stored is Capytaine's own dataset (one body, ``e^{-iωt}``), not our
converted data model: a change in :mod:`ses_sim.hydro.dataset` then applies to cached
results too, instead of being hidden behind stale files.

Files are ``<key>.nc`` in the cache directory, written atomically (temporary
file, then rename) so that an interrupted or concurrent run never leaves a
half-written entry that a later run would trust.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import xarray as xr
from capytaine.meshes.abstract_meshes import AbstractMesh

from .dataset import read_hydro, write_hydro

LOG = logging.getLogger(__name__)

#: Version of the cached content; part of every key.
CACHE_FORMAT = "ses-sim-bem-1"
#: Environment variable naming the cache directory.
CACHE_ENV = "SES_SIM_CACHE"

CacheSpec = bool | str | os.PathLike | None


def default_cache_dir() -> Path:
    """The cache directory: ``$SES_SIM_CACHE`` if set, else ``~/.cache/ses-sim/bem``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env).expanduser() if env else Path.home() / ".cache" / "ses-sim" / "bem"


def cache_dir(cache: CacheSpec) -> Path | None:
    """Resolve a ``cache`` argument to a directory, or None when caching is off.

    Parameters
    ----------
    cache : bool, path or None
        False or None: no cache. True: :func:`default_cache_dir`. A path: that
        directory.

    Returns
    -------
    pathlib.Path or None
        The directory (not created here).
    """
    if cache is None or cache is False:
        return None
    if cache is True:
        return default_cache_dir()
    return Path(cache).expanduser()


def _symmetry_layout(mesh: AbstractMesh) -> str:
    """Nesting of reflection planes, e.g. ``"xOz(yOz(Mesh))"``."""
    half = getattr(mesh, "half", None)
    if half is None:
        return type(mesh).__name__
    return f"{mesh.plane}({_symmetry_layout(half)})"


def _hash_mesh(h: Any, label: str, mesh: AbstractMesh | None) -> None:
    h.update(label.encode())
    if mesh is None or mesh.nb_faces == 0:
        h.update(b"none")
        return
    # Symmetric meshes index their mirrored half into its own vertex array:
    # only the merged mesh has consistent (vertices, faces).
    merged = mesh.merged()
    h.update(_symmetry_layout(mesh).encode())
    for array, dtype in ((merged.vertices, np.float64), (merged.faces, np.int64)):
        a = np.ascontiguousarray(np.asarray(array, dtype=dtype))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())


def bem_cache_key(mesh: AbstractMesh, lid_mesh: AbstractMesh | None, omega_rad_s: np.ndarray, *,
                  dofs: Sequence[str], rotation_center: Sequence[float], rho: float, g: float,
                  water_depth: float, wave_directions: Sequence[float], forward_speed: float,
                  capytaine_version: str, solver_settings: dict[str, Any]) -> str:
    """sha256 hex digest identifying one BEM run.

    Parameters
    ----------
    mesh, lid_mesh : AbstractMesh, AbstractMesh or None
        Hull and lid meshes as passed to Capytaine.
    omega_rad_s : array
        All frequencies solved [rad/s], ``inf`` included if solved.
    dofs : sequence of str
        DOF names, in order.
    rotation_center : 3 floats
        Rotation centre of the rigid-body DOFs [m].
    rho, g, water_depth : float
        Water density [kg/m^3], gravity [m/s^2], depth [m] (``inf`` for deep).
    wave_directions : sequence of float
        Diffraction wave directions [rad].
    forward_speed : float
        Forward speed of the problems [m/s].
    capytaine_version : str
        ``capytaine.__version__``.
    solver_settings : dict
        ``BEMSolver.exportable_settings``.

    Returns
    -------
    str
        64 hex digits.
    """
    h = hashlib.sha256(CACHE_FORMAT.encode())
    _hash_mesh(h, "hull", mesh)
    _hash_mesh(h, "lid", lid_mesh)
    omega = np.ascontiguousarray(np.asarray(omega_rad_s, dtype=np.float64))
    h.update(b"omega" + str(omega.shape).encode() + omega.tobytes())
    # float.hex keeps every bit, so 1025.0 and 1025.0000001 never collide.
    scalars = {
        "dofs": [str(d) for d in dofs],
        "rotation_center": [float(c).hex() for c in rotation_center],
        "rho": float(rho).hex(), "g": float(g).hex(), "water_depth": float(water_depth).hex(),
        "wave_directions": [float(b).hex() for b in wave_directions],
        "forward_speed": float(forward_speed).hex(),
        "capytaine_version": str(capytaine_version),
        "solver_settings": {str(k): str(v) for k, v in solver_settings.items()},
    }
    h.update(json.dumps(scalars, sort_keys=True).encode())
    return h.hexdigest()


def _storable(ds: xr.Dataset) -> xr.Dataset:
    """Capytaine's categorical DOF coordinates as plain strings, for NetCDF."""
    return ds.assign_coords({name: [str(v) for v in ds[name].values]
                             for name in ("influenced_dof", "radiating_dof") if name in ds.coords})


def load_cached(directory: Path, key: str) -> xr.Dataset | None:
    """The cached Capytaine dataset for ``key``, or None on a miss.

    A file that cannot be read, or whose stored key differs, counts as a miss
    (with a warning) and is overwritten by the next :func:`store_cached`.

    Parameters
    ----------
    directory : pathlib.Path
        Cache directory.
    key : str
        From :func:`bem_cache_key`.

    Returns
    -------
    xarray.Dataset or None
        Loaded in memory, complex variables recombined.
    """
    path = directory / f"{key}.nc"
    if not path.is_file():
        return None
    try:
        ds = read_hydro(path)
    except (OSError, ValueError, TypeError) as exc:
        LOG.warning("BEM cache file %s is unreadable (%s); solving again", path, exc)
        return None
    if ds.attrs.get("bem_cache_key") != key:
        LOG.warning("BEM cache file %s holds another key; solving again", path)
        return None
    return ds


def store_cached(directory: Path, key: str, ds: xr.Dataset, description: dict[str, Any]) -> Path:
    """Write a Capytaine dataset to the cache, atomically.

    Parameters
    ----------
    directory : pathlib.Path
        Cache directory (created if needed).
    key : str
        From :func:`bem_cache_key`; stored in the attrs and checked on load.
    ds : xarray.Dataset
        Capytaine's result dataset.
    description : dict
        Human-readable inputs, stored as a JSON attr ``bem_cache_inputs`` so
        that a cache file can be traced back to its run.

    Returns
    -------
    pathlib.Path
        The cache file.
    """
    directory.mkdir(parents=True, exist_ok=True)
    out = _storable(ds)
    out.attrs = {**ds.attrs, "bem_cache_key": key,
                 "bem_cache_inputs": json.dumps(description, sort_keys=True, default=str)}
    path = directory / f"{key}.nc"
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{key[:16]}-", suffix=".nc.tmp")
    os.close(fd)
    try:
        write_hydro(out, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path
