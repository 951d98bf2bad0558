"""STF forward-speed terms on the shipped ses35 data: U = 0 limit, antisymmetry,
the Cummins-form Ogilvie pair with B∞ and C∞, and the pitch excitation term."""

from importlib import resources

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import cumulative_trapezoid

from ses_sim.hydro.dataset import load_hydro, validate_hydro
from ses_sim.hydro.forward_speed import (apply_forward_speed, forward_speed_kernels, ogilvie_check_speed,
                                        zero_speed_radiation)
from ses_sim.hydro.kernels import encounter_frequency, retardation_kernels

U = 50 * 1852 / 3600  # 50 kn [m/s]
HP = dict(influenced_dof="Heave", radiating_dof="Pitch")
PH = dict(influenced_dof="Pitch", radiating_dof="Heave")


@pytest.fixture(scope="module")
def ds0():
    return load_hydro(resources.files("ses_sim.vessels") / "ses35.hydro.nc")


@pytest.fixture(scope="module")
def ds_u(ds0):
    return apply_forward_speed(ds0, U)


def test_zero_speed_reproduces_input_exactly(ds0):
    d = apply_forward_speed(ds0, 0.0)
    for name in ds0.data_vars:
        np.testing.assert_array_equal(d[name].values, ds0[name].values)
    assert np.all(d.damping_inf.values == 0) and np.all(d.stiffness_inf.values == 0)
    t = np.arange(0, 20.0, 0.01)
    np.testing.assert_array_equal(forward_speed_kernels(ds0, 0.0, t).K.values,
                                  retardation_kernels(ds0, t).K.values)


def test_speed_terms_are_antisymmetric(ds0, ds_u):
    # The U-linear parts of the couplings are opposite; A33, B33 are untouched.
    for var in ("added_mass", "radiation_damping"):
        d35 = ds_u[var].sel(HP) - ds0[var].sel(HP)
        d53 = ds_u[var].sel(PH) - ds0[var].sel(PH)
        assert float(np.abs(d35).max()) > 0
        np.testing.assert_allclose(d35.values, -d53.values, rtol=1e-12)
    b33 = ds0.radiation_damping.sel(influenced_dof="Heave", radiating_dof="Heave").values
    np.testing.assert_allclose((ds_u.added_mass.sel(HP) - ds0.added_mass.sel(HP)).values,
                               -U * b33 / ds0.omega.values**2)
    np.testing.assert_allclose(ds_u.damping_inf.sel(HP), U * ds0.added_mass_inf.sel(
        influenced_dof="Heave", radiating_dof="Heave"))
    np.testing.assert_allclose(ds_u.damping_inf.sel(PH), -ds_u.damping_inf.sel(HP))
    # The speed stiffness in pitch is destabilizing: -U^2 A33(0), A33(0) near the BEM's lowest value.
    c55 = float(ds_u.stiffness_inf.sel(influenced_dof="Pitch", radiating_dof="Pitch"))
    assert c55 == pytest.approx(-U**2 * ds_u.attrs["a33_zero_frequency"])
    assert ds_u.attrs["a33_zero_frequency"] == pytest.approx(ds_u.attrs["a33_lowest_bem"], rel=0.03)
    validate_hydro(ds_u)


def test_ogilvie_pair_holds_at_speed_with_c_inf(ds0, ds_u):
    k = forward_speed_kernels(ds0, U, np.arange(0, 80.0, 0.01))
    check = ogilvie_check_speed(ds_u, k)
    # Worst at the first frequency (0.1 rad/s), where 1/omega^2 amplifies the
    # zero-speed Kramers-Kronig residual of A33.
    assert check.attrs["max_added_mass_error"] < 0.04
    assert check.attrs["max_damping_error"] < 5e-3
    # The textbook C55 = -U^2 A33_inf leaves U^2 (A33(0) - A33_inf)/omega^2 unexplained.
    a_inf33 = float(ds0.added_mass_inf.sel(influenced_dof="Heave", radiating_dof="Heave"))
    wrong = ds_u.copy()
    wrong["stiffness_inf"] = ds_u.stiffness_inf * a_inf33 / ds_u.attrs["a33_zero_frequency"]
    bad = ogilvie_check_speed(wrong, k)
    assert float(bad.added_mass_error.sel(influenced_dof="Pitch", radiating_dof="Pitch")) > 0.5


def test_coupling_kernel_speed_part_is_running_integral_of_k33(ds0):
    # U (A33 - A33_inf) in B35 <-> U * int_0^t K33: an independent route to the same kernel.
    t = np.arange(0, 40.0, 0.01)
    k_u = forward_speed_kernels(ds0, U, t).K
    k_0 = forward_speed_kernels(ds0, 0.0, t).K
    part = (k_u.sel(HP) - k_0.sel(HP)).values
    ref = U * cumulative_trapezoid(k_0.sel(influenced_dof="Heave", radiating_dof="Heave").values,
                                   t, initial=0.0)
    window = (t >= 1.0) & (t <= 30.0)  # the first second carries the differing tail laws
    assert np.abs(part - ref)[window].max() < 0.02 * np.abs(ref).max()


def test_pitch_excitation_speed_term_phase(ds0, ds_u):
    # X5(U) - X5(0) = -(U/(i omega_e)) X3_diffraction: leads X3_diffraction by +90 deg.
    x3d = (ds0.excitation.sel(influenced_dof="Heave") - ds0.froude_krylov.sel(influenced_dof="Heave")).values
    dx5 = (ds_u.excitation.sel(influenced_dof="Pitch") - ds0.excitation.sel(influenced_dof="Pitch")).values
    omega_e = encounter_frequency(ds0.omega.values, U, ds0.attrs["g"])
    ratio = dx5 / x3d
    np.testing.assert_allclose(np.angle(ratio), np.pi / 2, atol=1e-9)
    np.testing.assert_allclose(np.abs(ratio), U / omega_e, rtol=1e-9)
    np.testing.assert_array_equal(ds_u.excitation.sel(influenced_dof="Heave"),
                                  ds0.excitation.sel(influenced_dof="Heave"))
    np.testing.assert_allclose(ds_u.omega_encounter, omega_e)


def test_keeps_the_zero_speed_radiation_it_was_made_from(ds0, ds_u):
    # The state-space fit realizes these and adds the speed terms itself: exact, not undone.
    z = zero_speed_radiation(ds_u)
    for name in ("added_mass", "radiation_damping", "added_mass_inf"):
        np.testing.assert_array_equal(z[name].values, ds0[name].values)
    assert "forward_speed" not in z.attrs
    with pytest.raises(ValueError, match="apply_forward_speed"):
        zero_speed_radiation(ds_u.drop_vars("added_mass_zero_speed"))


def test_rejects_data_already_at_speed(ds_u):
    with pytest.raises(ValueError, match="zero-speed"):
        apply_forward_speed(ds_u, U)


def test_near_duplicate_frequencies_refused_at_speed(ds0):
    # Same fine-grid guard as retardation_kernels (shared grid builder).
    extra = ds0.isel(omega=[5]).assign_coords(omega=ds0.omega.values[[5]] + 1e-9)
    dup = xr.concat([ds0, extra], dim="omega", data_vars="minimal").sortby("omega")
    with pytest.raises(ValueError, match="near-duplicates"):
        forward_speed_kernels(dup, U, np.arange(0, 20.0, 0.01))
