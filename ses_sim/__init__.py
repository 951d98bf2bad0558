"""ses-sim: nonlinear time-domain simulation of surface effect ships in head seas.

The main entry points::

    from ses_sim import load_vessel, irregular_head_sea, simulate, RunOptions, read_log
    vessel = load_vessel("ses35")
    options = RunOptions(duration_s=300)
    sea = irregular_head_sea(vessel, "jonswap", hs_m=0.5, tp_s=6.0, seed=1, options=options)
    result = simulate(vessel, sea, options, log_path="ses35.mcap")
    result.traces.p_cushion      # xarray, time in s
"""

import importlib.util as _importlib_util
import sys as _sys
from pathlib import Path as _Path


def _source_tree_subpackages() -> None:
    """Make ``ses_sim.hydro`` and ``ses_sim.seals`` importable from a source tree.

    The repository keeps ``hydro/`` and ``seals/`` at its root, beside this package
    (the project's layout); an installed ``ses_sim`` has them inside, where setuptools'
    ``package-dir`` puts them, and only ``ses_sim`` is a top-level name. Run from the
    source tree, the two are loaded from the root folders under the same names.
    """
    here = _Path(__file__).resolve().parent
    for name in ("hydro", "seals"):
        full = f"{__name__}.{name}"
        init = here.parent / name / "__init__.py"
        if full in _sys.modules or (here / name).is_dir() or not init.is_file():
            continue
        spec = _importlib_util.spec_from_file_location(full, init, submodule_search_locations=[str(init.parent)])
        module = _importlib_util.module_from_spec(spec)
        _sys.modules[full] = module
        spec.loader.exec_module(module)
        globals()[name] = module


_source_tree_subpackages()


def _numba_cache_outside_an_installed_package() -> None:
    """Send numba's ``cache=True`` files to the user cache when the package is installed.

    numba writes them beside the sources by default, i.e. into ``site-packages/ses_sim``;
    no command may write into the installed package. A source tree (a ``pyproject.toml``
    beside the package) keeps numba's default, and ``NUMBA_CACHE_DIR`` set by the user wins.
    """
    import os

    from .paths import cache_dir

    if "NUMBA_CACHE_DIR" in os.environ or (_Path(__file__).resolve().parent.parent / "pyproject.toml").is_file():
        return
    os.environ["NUMBA_CACHE_DIR"] = str(cache_dir() / "numba")
    if "numba" in _sys.modules:  # imported before us: it has read its config already
        _sys.modules["numba"].core.config.reload_config()


_numba_cache_outside_an_installed_package()

# the entry points are imported on first use, so that ``ses-sim vessels`` or a
# module of the package alone does not pay for numba, xarray and SciPy
_ENTRY_POINTS = {
    "load_vessel": ("ses_sim.config", "load_vessel"),
    "solve_equilibrium": ("ses_sim.equilibrium", "solve_equilibrium"),
    "read_log": ("ses_sim.mcap_log", "read_log"),
    "RunOptions": ("ses_sim.run", "RunOptions"),
    "RunResult": ("ses_sim.run", "RunResult"),
    "irregular_head_sea": ("ses_sim.run", "irregular_head_sea"),
    "simulate": ("ses_sim.run", "simulate"),
}
__all__ = list(_ENTRY_POINTS)


def __getattr__(name: str):
    if name not in _ENTRY_POINTS:
        raise AttributeError(f"module 'ses_sim' has no attribute {name!r}")
    import importlib

    module_name, attribute = _ENTRY_POINTS[name]
    value = getattr(importlib.import_module(module_name), attribute)
    globals()[name] = value
    return value
