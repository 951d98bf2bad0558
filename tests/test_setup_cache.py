"""Setup cached for studies: a case that differs from the last only in the sea pays no fit and no equilibrium.

The state-space fit (about half a second) is kept per hydro file, speed and
tolerance; the equilibrium per resolved vessel and layout; the hull's coefficients
at speed per file, vessel and equilibrium. All three are kept in the process and on
disk, so that a fresh process (a CLI run, a cluster worker) neither solves, fits nor
opens the hydro file. A cached case must give the same traces, bit for bit, as the
same case set up from scratch.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ses_sim import equilibrium, hull, waves
from ses_sim.config import load_vessel, with_value
from ses_sim.mcap_log import read_log
from ses_sim.run import RunOptions, irregular_head_sea, simulate

OPTIONS = RunOptions(duration_s=15.0, ramp_s=3.0, progress=False)


def _forget_this_process(monkeypatch) -> None:
    """As a fresh process: nothing solved, fitted or read in this one."""
    monkeypatch.setattr(hull, "_FITS", {})
    monkeypatch.setattr(hull, "_READ", {})
    monkeypatch.setattr(equilibrium, "_SOLVED", {})


@pytest.fixture
def empty_caches(fresh_setup_cache):
    return fresh_setup_cache


def _entries(root, folder: str) -> int:
    return len(list((root / folder).glob("*.npz")))


def _forbid(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the cached setup was computed again")

    monkeypatch.setattr(hull, "radiation_system_matrix", refuse)
    monkeypatch.setattr(equilibrium, "solve_equilibrium", refuse)
    monkeypatch.setattr(hull, "read_hull_data", refuse)


def test_second_case_pays_no_fit_no_equilibrium_and_no_hydro_file(empty_caches, monkeypatch):
    vessel = load_vessel("ses35")
    sea_a = irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=1, options=OPTIONS)
    sea_b = waves.regular(0.3, 4.5)
    reference = simulate(vessel, sea_b, OPTIONS).traces  # set up from scratch (empty caches)
    for folder in ("fits", "equilibria", "hull"):
        for f in (empty_caches / folder).glob("*.npz"):
            f.unlink()
    _forget_this_process(monkeypatch)
    simulate(vessel, sea_a, OPTIONS)  # fills the caches
    assert (_entries(empty_caches, "fits"), _entries(empty_caches, "equilibria")) == (1, 1)
    with monkeypatch.context() as m:
        _forbid(m)
        cached = simulate(vessel, sea_b, OPTIONS).traces
    for name in reference.data_vars:
        assert np.array_equal(cached[name].values, reference[name].values), name
    # a new process takes all of it from disk
    _forget_this_process(monkeypatch)
    with monkeypatch.context() as m:
        _forbid(m)
        again = simulate(vessel, sea_b, OPTIONS).traces
    for name in reference.data_vars:
        assert np.array_equal(again[name].values, reference[name].values), name


def test_a_fresh_process_runs_from_the_cache_without_xarray(empty_caches, tmp_path):
    """The run's setup from disk: the same log, and neither xarray (with pandas and dask) nor the
    hydro file's reader imported."""
    vessel = load_vessel("ses35")
    options = RunOptions(duration_s=5.0, ramp_s=1.0, progress=False, keep_traces=False)
    sea = irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=3, options=options)
    simulate(vessel, sea, options, log_path=tmp_path / "first.mcap")
    probe = (
        "import sys\n"
        "from ses_sim import load_vessel\n"
        "from ses_sim.run import RunOptions, irregular_head_sea, simulate\n"
        "v = load_vessel('ses35')\n"
        "o = RunOptions(duration_s=5.0, ramp_s=1.0, progress=False, keep_traces=False)\n"
        "r = simulate(v, irregular_head_sea(v, 'jonswap', 0.5, 6.0, seed=3, options=o), o, log_path=sys.argv[1])\n"
        "assert r.status == 'completed', r.message\n"
        "from ses_sim.cli import main\n"  # and the CLI's run, with its summary table
        "assert main(['run', '--duration', '5', '--ramp', '1', '--quiet', '--out', sys.argv[1] + '.cli.mcap']) == 0\n"
        "print(sorted(m for m in ('xarray', 'pandas', 'dask', 'netCDF4') if m in sys.modules))\n"
    )
    r = subprocess.run([sys.executable, "-c", probe, str(tmp_path / "second.mcap")], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"
    first, second = read_log(tmp_path / "first.mcap"), read_log(tmp_path / "second.mcap")
    assert first.sizes["time"] == 501
    for name in first.data_vars:
        if "diagnostics" not in first[name].dims[0]:  # the wall times the chunks took
            assert np.array_equal(first[name].values, second[name].values, equal_nan=True), name


def test_cache_keys_see_what_changes_the_setup(empty_caches, monkeypatch):
    vessel = load_vessel("ses35")
    simulate(vessel, waves.regular(0.3, 4.5), OPTIONS)
    slower = vessel.model_copy(update={"operation": vessel.operation.model_copy(update={"speed_kn": 30.0})})
    tighter = vessel.model_copy(update={"hydro": vessel.hydro.model_copy(update={"state_space_tolerance": 0.01})})
    heavier = vessel.model_copy(update={"mass": vessel.mass.model_copy(update={"mass_kg": 140500.0})})
    for v in (slower, tighter, heavier):
        simulate(v, waves.regular(0.3, 4.5), OPTIONS)
    # a fit per speed and tolerance (the heavier craft shares the first one), an equilibrium and
    # hull coefficients per vessel
    assert len(hull._FITS) == 3 and _entries(empty_caches, "fits") == 3
    assert len(equilibrium._SOLVED) == 4 and _entries(empty_caches, "equilibria") == 4
    # other code (an edited source, another library version) solves again
    _forget_this_process(monkeypatch)
    solved = []
    real = equilibrium.solve_equilibrium
    monkeypatch.setattr(equilibrium, "solve_equilibrium", lambda model: solved.append(1) or real(model))
    equilibrium.equilibrium_of(vessel)
    assert solved == []
    monkeypatch.setattr(equilibrium, "code_digest", lambda: "other code")
    monkeypatch.setattr(equilibrium, "_SOLVED", {})
    equilibrium.equilibrium_of(vessel)
    assert solved == [1]


def test_the_hull_key_sees_the_step_the_memory_the_file_and_the_code(empty_caches, monkeypatch):
    """A kept entry is used only for what made it: the step (for a kernel), the memory on or off, the
    hydro file's content, the code; and the fit's key sees the code too."""
    from ses_sim.hydro.dataset import read_hydro, write_hydro

    made = []
    make = hull.hull_terms
    monkeypatch.setattr(hull, "hull_terms", lambda *a, **k: made.append(a[2:]) or make(*a, **k))
    vessel = load_vessel("ses35")
    kernel = with_value(vessel, "hydro.radiation", "convolution", "test")
    eq, eq_kernel = equilibrium.equilibrium_of(vessel), equilibrium.equilibrium_of(kernel)
    cases = [(kernel, eq_kernel, 0.005, True), (kernel, eq_kernel, 0.005, True), (kernel, eq_kernel, 0.01, True),
             (kernel, eq_kernel, 0.005, False), (vessel, eq, 0.005, True), (vessel, eq, 0.01, True)]
    for v, e, dt, memory in cases:
        hull.run_hull_terms(v, e, dt, memory)
    # the repeat, and the state-space model at another step (no kernel: the step is not in the key), are kept
    assert len(made) == 4 and _entries(empty_caches, "hull") == 4
    first = hull.run_hull_terms(vessel, eq, 0.005)
    with monkeypatch.context() as m:
        m.setattr(hull, "code_digest", lambda: "other code")
        hull.run_hull_terms(vessel, eq, 0.005)
        assert len(made) == 5
    # the hydro file rewritten in place with another excitation: made again, and different
    copy = empty_caches / "ses35.hydro.nc"
    data = read_hydro(vessel.hydro_path())
    write_hydro(data, copy)
    moved = with_value(vessel, "hydro.file", str(copy), "test")
    eq_moved = equilibrium.equilibrium_of(moved)
    before = hull.run_hull_terms(moved, eq_moved, 0.005)
    data["excitation"] = data["excitation"] * 1.1
    write_hydro(data, copy)
    after = hull.run_hull_terms(moved, eq_moved, 0.005)
    assert len(made) == 7
    # heave's as scaled; pitch's speed term comes from the diffraction part, the excitation less Froude-Krylov
    np.testing.assert_allclose(after.excitation[:, 0], 1.1 * before.excitation[:, 0], rtol=1e-12)
    assert not np.allclose(after.excitation[:, 1], before.excitation[:, 1], rtol=1e-3)
    # the fit: from disk in a fresh process, fitted again by other code
    fitted = []
    fit = hull.radiation_system_matrix
    monkeypatch.setattr(hull, "radiation_system_matrix", lambda *a: fitted.append(1) or fit(*a))
    data = hull.speed_corrected(hull.load_hull_hydrodynamics(vessel, eq), vessel.speed_m_s)
    monkeypatch.setattr(hull, "_FITS", {})
    hull.cached_fit(data, vessel.hydro.state_space_tolerance)
    assert fitted == []
    monkeypatch.setattr(hull, "_FITS", {})
    monkeypatch.setattr(hull, "code_digest", lambda: "code of another day")
    hull.cached_fit(data, vessel.hydro.state_space_tolerance)
    assert fitted == [1]


def test_a_damaged_cache_entry_is_made_again(empty_caches, monkeypatch):
    vessel = load_vessel("ses35")
    sea = waves.regular(0.3, 4.5)
    reference = simulate(vessel, sea, OPTIONS).traces
    for damage in ("cut short", "other fields"):
        for folder in ("equilibria", "hull", "fits"):
            for f in (empty_caches / folder).glob("*.npz"):
                if damage == "cut short":  # as by a full disk
                    f.write_bytes(f.read_bytes()[:100])
                else:  # a readable entry that is not what this code wrote
                    np.savez(f, other=np.zeros(3))
        _forget_this_process(monkeypatch)
        again = simulate(vessel, sea, OPTIONS).traces
        assert np.array_equal(again.heave.values, reference.heave.values), damage
    _forget_this_process(monkeypatch)
    with monkeypatch.context() as m:
        _forbid(m)  # made again and kept whole
        assert np.array_equal(simulate(vessel, sea, OPTIONS).traces.heave.values, reference.heave.values)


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
