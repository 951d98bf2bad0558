"""BEM cache: keys, hits without Capytaine, misses on any changed input, robustness."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import capytaine as cpt

from ses_sim.hydro import cache as bem_cache
from ses_sim.hydro.bem import solve_demihull
from ses_sim.hydro.mesh import box_demihull_mesh, demihull_lid

RHO, G = 1025.0, 9.81
L, B, T, P = 2.0, 0.5, 0.4, 0.25          # 48 hull + 16 lid panels: fast solves
OMEGA = np.array([1.0, 2.0])


class SolverCalled(RuntimeError):
    pass


def _key(mesh=None, lid=None, omega=OMEGA, **overrides):
    mesh = box_demihull_mesh(L, B, T, P) if mesh is None else mesh
    args = dict(dofs=("Heave", "Pitch"), rotation_center=(0.0, 0.0, 0.0), rho=RHO, g=G,
                water_depth=np.inf, wave_directions=[np.pi], forward_speed=0.0,
                capytaine_version="3.0.0", solver_settings={"green_function": "Delhommeau"})
    args.update(overrides)
    return bem_cache.bem_cache_key(mesh, lid, np.append(omega, np.inf), **args)


def test_key_is_deterministic_and_sensitive_to_every_input():
    base = _key()
    assert base == _key(mesh=box_demihull_mesh(L, B, T, P)) and len(base) == 64
    changed = [
        _key(mesh=box_demihull_mesh(L, B, T, 0.2)),
        _key(mesh=box_demihull_mesh(L, B, T, P).translated_x(1e-9)),
        _key(lid=demihull_lid(L, B, T, P)),
        _key(omega=np.array([1.0, 2.0 + 1e-12])),
        _key(dofs=("Heave",)),
        _key(rho=1025.0 + 1e-9), _key(g=9.80665), _key(water_depth=50.0),
        _key(wave_directions=[0.0]), _key(rotation_center=(0.0, 0.0, -0.1)),
        _key(capytaine_version="3.0.1"),
        _key(solver_settings={"green_function": "XieDelhommeau"}),
        # Same faces, one symmetry plane less: same physics, other numerics.
        _key(mesh=cpt.ReflectionSymmetricMesh(box_demihull_mesh(L, B, T, P).half.merged(),
                                              plane="xOz")),
    ]
    assert len({base, *changed}) == len(changed) + 1


def test_cache_dir_resolution(monkeypatch, tmp_path):
    monkeypatch.setenv("SES_SIM_CACHE", str(tmp_path / "env"))
    assert bem_cache.cache_dir(True) == tmp_path / "env"
    assert bem_cache.cache_dir(tmp_path / "given") == tmp_path / "given"
    assert bem_cache.cache_dir(False) is None and bem_cache.cache_dir(None) is None
    monkeypatch.delenv("SES_SIM_CACHE")
    assert bem_cache.cache_dir(True) == Path.home() / ".cache" / "ses-sim" / "bem"


def test_second_identical_call_skips_capytaine(tmp_path, monkeypatch):
    monkeypatch.setenv("SES_SIM_CACHE", str(tmp_path))
    first = solve_demihull(L, B, T, 0.0, OMEGA, P, rho=RHO, g=G, progress=False, cache=True)
    files = list(tmp_path.glob("*.nc"))
    assert len(files) == 1 and len(files[0].stem) == 64
    def refuse(*args, **kwargs):
        raise SolverCalled("Capytaine was called")
    monkeypatch.setattr(cpt.BEMSolver, "solve_all", refuse)
    second = solve_demihull(L, B, T, 0.0, OMEGA, P, rho=RHO, g=G, progress=False, cache=True)
    xr.testing.assert_identical(first, second)
    # Any changed input misses: one frequency, the panel size, the shape, the lid.
    for kwargs in (dict(omega_rad_s=np.array([1.0, 2.1])), dict(panel_size_m=0.2),
                   dict(shape="wigley"), dict(lid=False)):
        call = dict(length_m=L, beam_m=B, draft_m=T, trim_rad=0.0, omega_rad_s=OMEGA,
                    panel_size_m=P, rho=RHO, g=G, progress=False, cache=True)
        with pytest.raises(SolverCalled):
            solve_demihull(**{**call, **kwargs})
    # Off means off, even with a cache entry present.
    with pytest.raises(SolverCalled):
        solve_demihull(L, B, T, 0.0, OMEGA, P, rho=RHO, g=G, progress=False, cache=False)


def test_hit_logged_and_no_cache_written_when_off(tmp_path, caplog):
    solve_demihull(L, B, T, 0.0, OMEGA, P, progress=False, cache=tmp_path)
    with caplog.at_level("INFO", logger="ses_sim.hydro.bem"):
        solve_demihull(L, B, T, 0.0, OMEGA, P, progress=False, cache=tmp_path)
    assert any("BEM cache hit" in m for m in caplog.messages)
    off = tmp_path / "off"
    off.mkdir()
    solve_demihull(L, B, T, 0.0, OMEGA, P, progress=False, cache=False)
    assert not list(off.iterdir()) and len(list(tmp_path.glob("*.nc"))) == 1


def test_corrupt_or_foreign_entry_is_a_miss_and_replaced(tmp_path):
    good = solve_demihull(L, B, T, 0.0, OMEGA, P, progress=False, cache=tmp_path)
    (path,) = tmp_path.glob("*.nc")
    path.write_bytes(b"not a netcdf file")
    again = solve_demihull(L, B, T, 0.0, OMEGA, P, progress=False, cache=tmp_path)
    xr.testing.assert_identical(good, again)
    assert bem_cache.load_cached(tmp_path, path.stem) is not None
    # A valid file under the wrong name (copied by hand) is not trusted either.
    other = tmp_path / ("0" * 64 + ".nc")
    other.write_bytes(path.read_bytes())
    assert bem_cache.load_cached(tmp_path, other.stem) is None
    assert not list(tmp_path.glob("*.tmp"))
