"""Where ses-sim keeps what it computes once, never inside the installed package, and the arrays it keeps there.

A run's setup (the static equilibrium, the hull's coefficients at speed, the
state-space fit) is the same for every case of a study with the same craft. A fresh
process (a CLI run, a worker of a cluster) loads it from the cache instead of making
it again: :func:`load_arrays` and :func:`store_arrays`, by a key of everything that
made the entry, :func:`code_digest` (the package's own sources and the libraries'
versions) among it.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import logging
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Collection, Mapping

import numpy as np

LOG = logging.getLogger(__name__)


def cache_dir() -> Path:
    """Where generated modules, fits and numba caches live (never inside the package).

    ``SES_SIM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/ses-sim`` or ``~/.cache/ses-sim``.
    """
    env = os.environ.get("SES_SIM_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ses-sim"


#: each source file's hash as this process first read it: the code it runs is the code
#: it imported, so a file edited on disk later must not rename what this process made
_FILE_HASHES: dict[Path, bytes] = {}


def file_hash(path: Path) -> bytes:
    """SHA-256 of a source file, read once per process."""
    if path not in _FILE_HASHES:
        _FILE_HASHES[path] = hashlib.sha256(path.read_bytes()).digest()
    return _FILE_HASHES[path]


#: the libraries whose numbers a cached setup holds (the equilibrium's solver, the data's reader)
_LIBRARIES = ("numpy", "scipy", "xarray", "netCDF4", "numba")


@functools.cache
def package_source_hash() -> str:
    """SHA-256 (hex) of every source file of ``ses_sim``, ``ses_sim.hydro`` and ``ses_sim.seals``, by module
    name, so that a source tree (``hydro/`` and ``seals/`` beside ``ses_sim/``) and an installed
    package (inside it) of the same code hash alike."""
    modules = {}
    for pkg in ("ses_sim", "ses_sim.hydro", "ses_sim.seals"):
        folder = Path(importlib.import_module(pkg).__file__).parent
        for f in folder.rglob("*.py"):
            modules[".".join((pkg, *f.relative_to(folder).with_suffix("").parts))] = file_hash(f)
    h = hashlib.sha256()
    for name in sorted(modules):
        h.update(name.encode())
        h.update(modules[name])
    return h.hexdigest()


@functools.cache
def code_digest() -> str:
    """:func:`package_source_hash` and the versions of the libraries the setup computes with: a cached
    entry made by other code is not used."""
    from importlib import metadata

    h = hashlib.sha256(package_source_hash().encode())
    for lib in _LIBRARIES:
        try:
            h.update(f"{lib} {metadata.version(lib)}".encode())
        except metadata.PackageNotFoundError:
            h.update(f"{lib} none".encode())
    return h.hexdigest()[:20]


#: the input files this process has hashed: (path, mtime, size) -> SHA-256
_CONTENT_HASHES: dict[tuple, str] = {}


def content_sha256(path: Path) -> str:
    """SHA-256 (hex) of a file's content, hashed again only when its modification time or size changes;
    OSError if it cannot be read."""
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    if key not in _CONTENT_HASHES:
        _CONTENT_HASHES[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return _CONTENT_HASHES[key]


def load_arrays(folder: str, key: str, fields: Collection[str]) -> dict[str, np.ndarray] | None:
    """The arrays kept under ``key`` in ``folder`` of the cache, or None: none kept, or not readable, or
    not exactly the ``fields`` asked for (cut short, or written by other code)."""
    try:
        with np.load(cache_dir() / folder / f"{key}.npz", allow_pickle=False) as f:
            if set(f.files) != set(fields):
                return None
            return {name: f[name] for name in f.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):
        return None


def store_arrays(folder: str, key: str, arrays: Mapping[str, np.ndarray]) -> None:
    """Keep ``arrays`` under ``key``: written beside the entry and renamed into place, so a reader never
    sees half of one; a cache that cannot be written costs the making in the next process, nothing else."""
    path = cache_dir() / folder / f"{key}.npz"
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # a name of its own (threads of a worker, hosts sharing the folder): no writer cuts another's file
        fd, name = tempfile.mkstemp(prefix=f"{key}.", suffix=".tmp", dir=path.parent)
        tmp = Path(name)
        os.fchmod(fd, 0o644)  # as a file opened for writing would be (mkstemp's are private)
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays)
        os.replace(tmp, path)
    except OSError as err:
        LOG.warning("%s not kept in the cache (%s)", folder, err)
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
