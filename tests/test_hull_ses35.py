"""The shipped ses35 hull data: Ogilvie consistency, and the checks made when a run loads it."""

import numpy as np
import pytest

from ses_sim.hydro.kernels import ogilvie_check, retardation_kernels
from ses_sim.equilibrium import solve_equilibrium
from ses_sim.errors import HydroDataError
from ses_sim.hull import check_hydro_matches, kernel_at_half_steps, load_hull_hydrodynamics
from ses_sim.model import assemble


@pytest.fixture(scope="module")
def hull(ses35):
    return load_hull_hydrodynamics(ses35, solve_equilibrium(assemble(ses35)))


def test_ogilvie_on_shipped_data(hull, ses35):
    """A(ω) rebuilt from K(t) and the direct A∞ matches the BEM A(ω) within 2 % of its peak."""
    t = np.arange(0.0, ses35.hydro.kernel_duration_s + 1e-9, 0.0025)
    k = retardation_kernels(hull.data, t)
    check = ogilvie_check(hull.data, k)
    for dof in ("Heave", "Pitch"):
        pair = dict(influenced_dof=dof, radiating_dof=dof)
        assert float(check["added_mass_error"].sel(pair)) < 0.02
        assert float(check["damping_error"].sel(pair)) < 0.02
        # how much of the kernel comes from the stated extension of B above the BEM range
        frac = float(check["extension_fraction_K0"].sel(pair))
        print(f"{dof}: Ogilvie A error {float(check['added_mass_error'].sel(pair)):.4f}, "
              f"share of K(0) from the B extension {frac:.3f}")
        assert 0.0 < frac < 0.15
    # the check must see a wrong A∞: using A at the last BEM frequency instead fails it
    wrong = hull.data.copy()
    wrong["added_mass_inf"] = hull.data["added_mass"].isel(omega=-1)
    assert ogilvie_check(wrong, k).attrs["max_added_mass_error"] > 0.02


def test_kernel_packing_is_by_dof_name(hull):
    """The time loop's kernel comes out in (lag, influenced, radiating) order whatever the file order."""
    kh = kernel_at_half_steps(hull, 0.005)
    swapped = hull.data.transpose(*[d for d in hull.data["radiation_damping"].dims[::-1]], ...)
    from ses_sim.hull import HullHydrodynamics

    kh2 = kernel_at_half_steps(HullHydrodynamics(swapped, "", "", hull.kernel_duration_s), 0.005)
    np.testing.assert_array_equal(kh, kh2)
    assert kh[0, 0, 0] > 0 and kh[0, 1, 1] > 0  # K(0) = (2/π)∫B dω > 0 on the diagonal


def test_hydro_built_for_another_draft_is_refused(hull, ses35):
    eq = solve_equilibrium(assemble(ses35))
    other = hull.data.assign_attrs(draft_m=hull.data.attrs["draft_m"] + 0.05)
    with pytest.raises(HydroDataError, match="rebuild it"):
        check_hydro_matches(other, ses35, eq, "test.nc")


def test_non_decaying_kernel_is_a_clear_error(hull):
    from ses_sim.hull import HullHydrodynamics

    # a damping resonance so sharp that the kernel still rings after 1 s
    ds = hull.data.copy()
    b = ds["radiation_damping"].copy()
    w = ds.omega.values
    b.loc[dict(influenced_dof="Heave", radiating_dof="Heave")] = 1e5 * np.exp(-((w - 2.0) / 0.05) ** 2)
    ds["radiation_damping"] = b
    with pytest.raises(HydroDataError, match="kernel_duration_s"):
        kernel_at_half_steps(HullHydrodynamics(ds, "", "", 1.0), 0.005)


def test_hydro_built_for_another_hull_is_refused(hull, ses35):
    """The file's displaced volume and waterplane (C33 / rho g) are checked against the hull geometry, within 2 %."""
    from ses_sim.config import with_value
    from ses_sim.hull import GEOMETRY_TOLERANCE

    eq = solve_equilibrium(assemble(ses35))
    check_hydro_matches(hull.data, ses35, eq, "test.nc")           # the shipped file is of this hull
    for beam, refused in ((0.56 * (1 + 0.5 * GEOMETRY_TOLERANCE), False), (0.6, True)):
        other_hull = with_value(with_value(ses35, "hull.spacing_m", 8.0 + beam, "test"), "hull.beam_m", beam, "test")
        if refused:
            with pytest.raises(HydroDataError, match=r"displaced volume of 27.*beyond 2%"):
                check_hydro_matches(hull.data, other_hull, eq, "test.nc")
        else:
            check_hydro_matches(hull.data, other_hull, eq, "test.nc")
    # the same volume and waterplane on a longer, narrower box: the pitch stiffness tells them apart
    longer = with_value(ses35, "hull", dict(ses35.hull.model_dump(exclude_none=True), length_m=40.0, beam_m=0.49,
                                            x_aft_m=-20.0, spacing_m=8.49), "test")
    with pytest.raises(HydroDataError, match=r"pitch stiffness \(C55 / rho g\) of 3992.*5214"):
        check_hydro_matches(hull.data, longer, eq, "test.nc")
    ds = hull.data.copy(deep=True)
    ds["displaced_volume"] = ds["displaced_volume"] * np.nan      # a WAMIT file may have no volume: the waterplane
    ds["hydrostatic_stiffness"] = ds["hydrostatic_stiffness"] * 1.05
    with pytest.raises(HydroDataError, match="waterplane area"):
        check_hydro_matches(ds, ses35, eq, "test.nc")