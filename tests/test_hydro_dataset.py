"""Capytaine -> internal data model conversion, validation and NetCDF I/O."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from ses_sim.hydro.dataset import from_capytaine, load_hydro, read_hydro, validate_hydro, write_hydro

DOFS = ["Heave", "Pitch"]


def synthetic_capytaine(order="3.x", n_omega=12):
    """A Capytaine-like dataset with NON-symmetric matrices (A35 != A53)."""
    rng = np.random.default_rng(0)
    omega = np.concatenate([np.linspace(0.2, 3.0, n_omega)[::-1], [np.inf]])  # unsorted on purpose
    a = rng.uniform(1.0, 2.0, (omega.size, 2, 2))      # [omega, influenced, radiating]
    a[:, 0, 1], a[:, 1, 0] = 10.0, -20.0
    b = a * 0.1
    b[-1] = 0.0
    exc = rng.normal(size=(omega.size, 1, 2)) + 1j * rng.normal(size=(omega.size, 1, 2))
    if order == "3.x":
        am = (("omega", "influenced_dof", "radiating_dof"), a)
        bd = (("omega", "influenced_dof", "radiating_dof"), b)
    else:  # 2.x: same physics stored as (omega, radiating_dof, influenced_dof)
        am = (("omega", "radiating_dof", "influenced_dof"), a.transpose(0, 2, 1))
        bd = (("omega", "radiating_dof", "influenced_dof"), b.transpose(0, 2, 1))
    dofs = pd.Categorical(DOFS)  # Capytaine stores DOF names as categoricals
    return xr.Dataset(
        {"added_mass": am, "radiation_damping": bd,
         "excitation_force": (("omega", "wave_direction", "influenced_dof"), exc),
         "hydrostatic_stiffness": (("influenced_dof", "radiating_dof"), np.array([[3.0, 1.0], [2.0, 4.0]])),
         "disp_mass": ((), 1025.0 * 2.0), "draught": ((), 0.7)},
        coords={"omega": omega, "influenced_dof": dofs, "radiating_dof": dofs,
                "wave_direction": [np.pi], "rho": 1025.0, "g": 9.81, "water_depth": np.inf,
                "forward_speed": 0.0},
        attrs={"capytaine_version": "test"},
    ), a, exc


def test_dimension_order_2x_and_3x_agree():
    ds3, a, _ = synthetic_capytaine("3.x")
    ds2, _, _ = synthetic_capytaine("2.x")
    ours3 = from_capytaine(ds3)
    ours2 = from_capytaine(ds2)
    xr.testing.assert_identical(ours2, ours3)
    # The labels carry the meaning: A[influenced=Heave, radiating=Pitch] = 10.
    assert np.all(ours3.added_mass.sel(influenced_dof="Heave", radiating_dof="Pitch") == 10.0)
    assert np.all(ours3.added_mass.sel(influenced_dof="Pitch", radiating_dof="Heave") == -20.0)
    assert ours3.added_mass.dims == ("omega", "influenced_dof", "radiating_dof")
    np.testing.assert_array_equal(ours3.added_mass_inf.values, a[-1])


def test_conversion_sorts_conjugates_and_scales():
    ds3, a, exc = synthetic_capytaine()
    ours = from_capytaine(ds3, n_hulls=2)
    assert np.all(np.diff(ours.omega.values) > 0) and np.all(np.isfinite(ours.omega.values))
    # omega was stored descending: the first finite entry is the last sorted one.
    np.testing.assert_allclose(ours.added_mass.values[-1], 2 * a[0])
    np.testing.assert_allclose(ours.excitation.values[-1], 2 * np.conj(exc[0, 0]))
    assert ours.excitation.dtype == np.complex128
    assert ours.displaced_volume.item() == pytest.approx(4.0)
    for name in ours.data_vars:
        assert ours[name].attrs["units"] and ours[name].attrs["long_name"]
    assert ours.attrs["n_hulls"] == 2 and ours.attrs["water_depth"] == "inf"
    assert ours.attrs["draft_m"] == 0.7


def good_dataset():
    return from_capytaine(synthetic_capytaine()[0])


def test_validate_accepts_good_and_rejects_bad():
    validate_hydro(good_dataset())
    ds = good_dataset()
    ds["radiation_damping"][3, 0, 0] = np.nan
    with pytest.raises(ValueError, match="radiation_damping.*NaN"):
        validate_hydro(ds)
    with pytest.raises(ValueError, match="added_mass_inf"):
        validate_hydro(good_dataset().drop_vars("added_mass_inf"))
    with pytest.raises(ValueError, match="only 5 frequencies"):
        validate_hydro(good_dataset().isel(omega=slice(0, 5)))
    with pytest.raises(ValueError, match="ascending"):
        validate_hydro(good_dataset().isel(omega=slice(None, None, -1)))
    with pytest.raises(ValueError, match="Pitch"):
        validate_hydro(good_dataset().sel(influenced_dof=["Heave"], radiating_dof=["Heave"]))


def test_netcdf_round_trip_exact(tmp_path):
    ds = good_dataset()
    path = tmp_path / "hydro.nc"
    write_hydro(ds, path)
    xr.testing.assert_identical(read_hydro(path), ds)
    xr.testing.assert_identical(load_hydro(path), ds)


def test_load_missing_and_corrupt_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        load_hydro(tmp_path / "nope.nc")
    junk = tmp_path / "junk.nc"
    junk.write_text("not a netcdf file")
    with pytest.raises(ValueError, match="not a readable NetCDF") as err:
        load_hydro(junk)
    assert "\n" not in str(err.value)
    partial = tmp_path / "partial.nc"
    write_hydro(good_dataset().drop_vars("excitation"), partial)
    with pytest.raises(ValueError, match="missing variable 'excitation'"):
        load_hydro(partial)
