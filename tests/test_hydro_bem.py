"""Capytaine runs of small coarse demi-hulls: Ogilvie, phase convention, shapes, twin, checks."""

import numpy as np
import pytest

from ses_sim.hydro.bem import solve_body, solve_demihull, solve_twin_hulls
from ses_sim.hydro.dataset import from_capytaine, validate_hydro
from ses_sim.hydro.kernels import ogilvie_check, retardation_kernels
from ses_sim.hydro.mesh import box_demihull_mesh, demihull_lid, resolved_omega_max

RHO, G = 1025.0, 9.81
L, B, T, P = 6.0, 0.5, 0.4, 0.25   # 152 hull + 48 lid panels, resolves 5.55 rad/s


@pytest.fixture(scope="module")
def small_box():
    omega = np.linspace(0.25, 5.5, 22)
    return solve_demihull(L, B, T, 0.0, omega, P, rho=RHO, g=G, n_hulls=2, progress=False,
                          cache=False)


def test_dataset_valid_and_hydrostatics_doubled(small_box):
    validate_hydro(small_box)
    rg = RHO * G
    c = small_box.hydrostatic_stiffness.values
    np.testing.assert_allclose(c, 2 * rg * np.array([[L * B, 0], [0, B * L**3 / 12 - L * B * T**2 / 2]]),
                               atol=1e-6)
    assert small_box.displaced_volume.item() == pytest.approx(2 * L * B * T)
    assert small_box.attrs["n_hulls"] == 2 and small_box.attrs["draft_m"] == T


def test_ogilvie_relations_within_2_percent(small_box):
    k_ds = retardation_kernels(small_box, np.arange(0, 20.0, 0.01))
    check = ogilvie_check(small_box, k_ds)
    for dof in ("Heave", "Pitch"):
        err = float(check.added_mass_error.sel(influenced_dof=dof, radiating_dof=dof))
        assert err < 0.02, f"{dof}: A rebuilt from K misses the BEM by {err:.2%} of peak"
        assert float(check.damping_error.sel(influenced_dof=dof, radiating_dof=dof)) < 0.01
    # The direct omega=inf solve matters: without it (A_inf := A at the cap) the check fails.
    wrong = small_box.copy()
    wrong["added_mass_inf"] = small_box.added_mass.isel(omega=-1)
    assert ogilvie_check(wrong, k_ds).attrs["max_added_mass_error"] > 0.02


def test_low_frequency_excitation_sign(small_box):
    # Our convention: zeta = Re{a e^{i(wt + kx)}}, crest at x = 0 at t = 0.
    w = small_box.omega.values[0]
    k = w**2 / G
    f3 = small_box.excitation.sel(influenced_dof="Heave").values[0]
    f5 = small_box.excitation.sel(influenced_dof="Pitch").values[0]
    assert f3.real == pytest.approx(2 * RHO * G * L * B, rel=0.02)   # buoyancy of the crest
    assert abs(f3.imag) < 0.01 * abs(f3)
    # Bow-down pitch positive: the wave rises at the bow first (phase +kx), so
    # F5 ~ -i rho g k B L^3/12 per hull.
    assert f5.imag == pytest.approx(-2 * RHO * G * k * B * L**3 / 12, rel=0.1)


def test_excitation_phase_leads_by_kx0_forward():
    omega = np.array([1.0, 1.5])
    size, x0 = 1.0, 3.0
    mesh = box_demihull_mesh(size, size, 0.5, 0.25)
    lid = demihull_lid(size, size, 0.5, 0.25)
    hs = dict(hydrostatic_stiffness=np.zeros((2, 2)), displaced_volume=0.0)
    at0 = from_capytaine(solve_body(mesh, lid, omega, rho=RHO, g=G, progress=False), **hs)
    fwd = from_capytaine(solve_body(mesh.translated_x(x0), lid.translated_x(x0), omega,
                                    rho=RHO, g=G, progress=False), **hs)
    k = omega**2 / G
    for name in ("froude_krylov", "excitation"):
        ratio = (fwd[name].sel(influenced_dof="Heave") / at0[name].sel(influenced_dof="Heave")).values
        np.testing.assert_allclose(np.angle(ratio), k * x0, atol=1e-6)
        np.testing.assert_allclose(np.abs(ratio), 1.0, rtol=1e-6)


def test_omega_beyond_mesh_resolution_raises():
    w_max = resolved_omega_max(P, G)
    with pytest.raises(ValueError, match=r"0\.250 m.*5\.551 rad/s"):
        solve_demihull(L, B, T, 0.0, np.linspace(0.5, 1.1 * w_max, 12), P, progress=False)


def test_wigley_shape_reaches_the_solver():
    ds = solve_demihull(L, B, T, 0.0, np.array([0.2, 2.0]), P, rho=RHO, g=G, shape="wigley",
                        progress=False)
    assert ds.attrs["hull_shape"] == "wigley" and "156 hull + 52 lid panels" in ds.attrs["source"]
    # Low-frequency heave excitation -> buoyancy of the waterplane, (2/3) L B per
    # hull for the Wigley form (a box would give L B).
    f3 = ds.excitation.sel(influenced_dof="Heave").values[0]
    assert f3.real == pytest.approx(2 * RHO * G * 2 / 3 * L * B, rel=0.01)
    assert ds.displaced_volume.item() == pytest.approx(2 * 4 / 9 * L * B * T, rel=0.04)


def test_unresolved_frequencies_dropped_on_request_and_summary_logged(caplog):
    w_max = resolved_omega_max(P, G)
    omega = np.array([1.0, 2.0, 1.05 * w_max, 1.2 * w_max])
    with caplog.at_level("INFO", logger="ses_sim.hydro.bem"):
        ds = solve_demihull(L, B, T, 0.0, omega, P, rho=RHO, g=G, unresolved="drop", progress=False)
    np.testing.assert_array_equal(ds.omega.values, [1.0, 2.0])
    assert "2 of 4 frequencies resolved" in ds.attrs["resolution_summary"]
    assert ds.attrs["resolution_summary"] in caplog.messages
    with pytest.raises(ValueError, match=r"exceeds what panels of 0\.250 m resolve"):
        solve_demihull(L, B, T, 0.0, 1.1 * omega[2:], P, unresolved="drop", progress=False)
    with pytest.raises(ValueError, match="unresolved='ignore'"):
        solve_demihull(L, B, T, 0.0, omega, P, unresolved="ignore", progress=False)


def test_twin_hulls_solved_jointly():
    omega = np.array([0.2, 1.0])
    spacing = 3.0
    twin = solve_twin_hulls(L, B, T, 0.0, omega, P, spacing, rho=RHO, g=G, progress=False)
    one = solve_demihull(L, B, T, 0.0, omega, P, rho=RHO, g=G, n_hulls=2, progress=False)
    assert twin.attrs["n_hulls"] == 2 and twin.attrs["spacing_m"] == spacing
    assert "304 hull + 96 lid panels" in twin.attrs["source"]    # 2 x (152 + 48): a lid per hull
    np.testing.assert_allclose(twin.hydrostatic_stiffness, one.hydrostatic_stiffness, rtol=1e-12)
    # Both hulls feel the long wave alike: twice one hull's buoyancy.
    f3 = twin.excitation.sel(influenced_dof="Heave").values[0]
    assert f3.real == pytest.approx(2 * RHO * G * L * B, rel=0.02)
    # Interaction is included: at zero speed and 3 m apart, the hulls' radiated
    # waves change the heave added mass well beyond round-off.
    a_twin = twin.added_mass.sel(influenced_dof="Heave", radiating_dof="Heave").values
    a_one = one.added_mass.sel(influenced_dof="Heave", radiating_dof="Heave").values
    assert np.max(np.abs(a_twin / a_one - 1)) > 0.05
