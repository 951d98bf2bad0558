"""Setup cached for studies: a case that differs from the last only in the sea pays no fit and no equilibrium.

The state-space fit (about half a second) is kept per hydro file, speed and
tolerance, in the process and on disk; the equilibrium per resolved vessel and
layout. A cached case must give the same traces, bit for bit, as the same case
set up from scratch.
"""

from __future__ import annotations

import numpy as np
import pytest

from ses_sim import equilibrium, hull, waves
from ses_sim.config import load_vessel
from ses_sim.run import RunOptions, irregular_head_sea, simulate

OPTIONS = RunOptions(duration_s=15.0, ramp_s=3.0, progress=False)


@pytest.fixture
def empty_caches(monkeypatch, tmp_path):
    monkeypatch.setattr(hull, "_FITS", {})
    monkeypatch.setattr(hull, "_READ", {})
    monkeypatch.setattr(equilibrium, "_SOLVED", {})
    monkeypatch.setattr(hull, "fit_cache_dir", lambda: tmp_path / "fits")
    return tmp_path / "fits"


def _forbid(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the cached setup was computed again")

    monkeypatch.setattr(hull, "radiation_system_matrix", refuse)
    monkeypatch.setattr(equilibrium, "solve_equilibrium", refuse)
    monkeypatch.setattr(hull, "load_hydro", refuse)


def test_second_case_pays_no_fit_and_no_equilibrium(empty_caches, monkeypatch):
    vessel = load_vessel("ses35")
    sea_a = irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=1, options=OPTIONS)
    sea_b = waves.regular(0.3, 4.5)
    reference = simulate(vessel, sea_b, OPTIONS).traces  # set up from scratch (cold caches)
    monkeypatch.setattr(hull, "_FITS", {})
    monkeypatch.setattr(equilibrium, "_SOLVED", {})
    monkeypatch.setattr(hull, "_READ", {})
    for f in empty_caches.glob("*.npy"):
        f.unlink()
    simulate(vessel, sea_a, OPTIONS)  # fills the caches
    assert len(list(empty_caches.glob("*.npy"))) == 1
    with monkeypatch.context() as m:
        _forbid(m)
        cached = simulate(vessel, sea_b, OPTIONS).traces
    for name in reference.data_vars:
        assert np.array_equal(cached[name].values, reference[name].values), name
    # a new process keeps the fit from disk: clear the in-process caches, forbid the fit
    monkeypatch.setattr(hull, "_FITS", {})
    with monkeypatch.context() as m:
        m.setattr(hull, "radiation_system_matrix", lambda *a, **k: (_ for _ in ()).throw(AssertionError("refit")))
        again = simulate(vessel, sea_b, OPTIONS).traces
    assert np.array_equal(again.heave.values, reference.heave.values)


def test_cache_keys_see_what_changes_the_setup(empty_caches):
    vessel = load_vessel("ses35")
    simulate(vessel, waves.regular(0.3, 4.5), OPTIONS)
    slower = vessel.model_copy(update={"operation": vessel.operation.model_copy(update={"speed_kn": 30.0})})
    tighter = vessel.model_copy(update={"hydro": vessel.hydro.model_copy(update={"state_space_tolerance": 0.01})})
    heavier = vessel.model_copy(update={"mass": vessel.mass.model_copy(update={"mass_kg": 140500.0})})
    for v in (slower, tighter, heavier):
        simulate(v, waves.regular(0.3, 4.5), OPTIONS)
    # a fit per speed and tolerance (the heavier craft shares the first one), an equilibrium per vessel
    assert len(hull._FITS) == 3 and len(list(empty_caches.glob("*.npy"))) == 3
    assert len(equilibrium._SOLVED) == 4


def test_cached_setup_is_not_shared_with_the_caller(empty_caches):
    """What one case does to its result must not reach the next case through the caches."""
    vessel = load_vessel("ses35")
    sea = waves.regular(0.3, 4.5)
    first = simulate(vessel, sea, OPTIONS)
    first.equilibrium.model.params[:] = np.nan  # a caller scribbling on its result
    first.equilibrium.rest_state[:] = np.nan
    second = simulate(vessel, sea, OPTIONS)
    assert second.status == "completed"
    assert np.array_equal(second.traces.heave.values, first.traces.heave.values)


def test_equilibrium_of_another_vessel_is_refused():
    from ses_sim.equilibrium import equilibrium_of
    from ses_sim.errors import ConfigError

    vessel = load_vessel("ses35")
    slower = vessel.model_copy(update={"operation": vessel.operation.model_copy(update={"speed_kn": 30.0})})
    with pytest.raises(ConfigError, match="another configuration"):
        simulate(vessel, waves.calm(), OPTIONS, equilibrium=equilibrium_of(slower))
