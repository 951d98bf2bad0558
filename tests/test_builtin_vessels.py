"""The built-in vessels: each shipped hydro file belongs to its hull and equilibrium, and ses35w (the ses35 craft
on Wigley side hulls) against the Wigley's closed forms and against ses35."""

from __future__ import annotations

import numpy as np
import pytest

from ses_sim.config import builtin_vessels, load_vessel
from ses_sim.equilibrium import equilibrium_of
from ses_sim.hull import load_hull_hydrodynamics, read_hull_data
from ses_sim.hull_geometry import section_table
from ses_sim.hydro.geometry import hydrostatics


@pytest.fixture(scope="module")
def ses35w():
    return load_vessel("ses35w")


def test_ses35w_is_built_in():
    assert {"ses35", "ses35w"} <= set(builtin_vessels())


@pytest.mark.parametrize("name", builtin_vessels())
def test_shipped_hydro_file_matches_hull_and_equilibrium(name):
    """The file is of this vessel's hull (kind, length, beam; volume and waterplane within 2 % of the geometry's)
    and was built at its solved equilibrium (draft within hydro.draft_tolerance_m): a run would load it."""
    vessel = load_vessel(name)
    eq = equilibrium_of(vessel)
    hull = load_hull_hydrodynamics(vessel, eq)           # raises HydroDataError on any mismatch
    attrs = hull.data.attrs
    assert attrs["vessel"] == name
    assert attrs.get("hull_kind", attrs.get("hull_shape", "box")) == vessel.hull.kind
    assert attrs["length_m"] == pytest.approx(vessel.hull.length_m, rel=1e-12)
    assert attrs["beam_m"] == pytest.approx(vessel.hull.beam_m, rel=1e-12)
    assert abs(attrs["draft_m"] - eq.draft_m) <= vessel.hydro.draft_tolerance_m
    print(f"{name}: file draft {attrs['draft_m']:.4f} m, equilibrium {eq.draft_m:.4f} m")


def test_ses35w_is_ses35_but_for_its_hulls(ses35, ses35w):
    """Mass, cushion, seals, fans, ride control and speed are ses35's; only the hull (and its hydro file) differ."""
    skip = {"name", "description", "provenance", "hull", "hydro"}
    a, b = (v.model_dump(exclude=skip) for v in (ses35, ses35w))
    assert a == b
    assert ses35w.hydro.model_dump(exclude={"file"}) == ses35.hydro.model_dump(exclude={"file"})
    h = ses35w.hull
    assert h.kind == "wigley" and h.length_m == ses35.hull.length_m
    assert h.x_aft_m == -0.5 * h.length_m                # centred on the CG, like ses35's boxes
    assert h.spacing_m - h.beam_m >= ses35w.cushion.beam_m   # the cushion fits between the inner sides
    for key in ("source", "from_source", "side_hulls", "spacing", "hydro"):
        assert ses35w.provenance.get(key), key


def test_ses35w_displaces_what_the_ses35_boxes_do(ses35, ses35w):
    """(4/9) L B T of the Wigley equals L B T of the box, and (2/3) L B the box's waterplane L B."""
    w, box = ses35w.hull, ses35.hull
    assert 2 * 4 / 9 * w.length_m * w.beam_m * w.draft_m == pytest.approx(
        2 * box.length_m * box.beam_m * box.draft_m, rel=1e-3)
    assert 2 / 3 * w.length_m * w.beam_m == pytest.approx(box.length_m * box.beam_m, rel=1e-3)


def wigley_waterplane(length_m, beam_m, draft_m, at_draft_m):
    """Waterplane area of one design Wigley hull (wall-sided above its waterline) floating at ``at_draft_m``."""
    below = max(draft_m - at_draft_m, 0.0) / draft_m     # how far the water lies below the design waterline, / T
    return 2.0 / 3.0 * length_m * beam_m * (1.0 - below**2)


def test_ses35w_file_stiffness_and_volume_are_the_wigley_closed_forms(ses35w):
    """At the file's draft d: C33 = ρ g 2 (2/3) L B (the waterline beam of the Wigley meshed at d is B, and the
    design hull is wall-sided above its waterline, so either way the waterplane is (2/3) L B), within 1 %; the
    displaced volume 2 (4/9) L B d within 1 % (the mesh's six panels down the sections lose (Δz/T)²/4 = 0.7 %
    of it, as chords of the parabola); C55 = ρ g 2 (B L³/30 − (4/9) L B d · 3d/8) within 1 %. The geometry's
    own hydrostatics at that draft (the table the equilibrium and the file check read) agrees too."""
    ds, _ = read_hull_data(ses35w)
    env, h = ses35w.environment, ses35w.hull
    rho_g = env.rho_water_kg_m3 * env.g_m_s2
    d = float(ds.attrs["draft_m"])
    stiffness = ds["hydrostatic_stiffness"]
    c33 = float(stiffness.sel(influenced_dof="Heave", radiating_dof="Heave"))
    c55 = float(stiffness.sel(influenced_dof="Pitch", radiating_dof="Pitch"))
    volume = float(ds["displaced_volume"])
    L, B = h.length_m, h.beam_m
    waterplane = 2 * wigley_waterplane(L, B, h.draft_m, d)
    print(f"file draft {d:.4f} m: C33/(rho g) {c33 / rho_g:.3f} m2 against {waterplane:.3f}; "
          f"volume {volume:.3f} m3 against {2 * 4 / 9 * L * B * d:.3f}")
    assert c33 == pytest.approx(rho_g * waterplane, rel=0.01)
    assert volume == pytest.approx(2 * 4 / 9 * L * B * d, rel=0.01)
    assert c55 == pytest.approx(rho_g * 2 * (B * L**3 / 30 - 4 / 9 * L * B * d * 3 * d / 8), rel=0.01)
    geometry = hydrostatics(section_table(ses35w), h.draft_m - d, 0.0, env.rho_water_kg_m3, env.g_m_s2)
    assert geometry["waterplane_area"] == pytest.approx(waterplane, rel=0.01)
    assert geometry["stiffness"][0, 0] == pytest.approx(c33, rel=0.01)


def test_ses35w_carries_the_weight_share_of_ses35(ses35, ses35w):
    """Same craft, same cushion, same fans and seals: the cushion pressure is where the fans' air escapes under
    the seals, the gaps follow the sinkage, and the Wigley hulls have the box's volume at the design waterline and
    its waterplane area, so the same buoyancy at any small sinkage. So the same sinkage, pressure and share of
    the weight on the cushion (about 80 %) within 2 %; only the draft differs, by the hulls' 0.35 m."""
    box, wig = equilibrium_of(ses35), equilibrium_of(ses35w)
    share = {n: e.output("f_cushion_heave") / e.model.param("rigid_body.weight") for n, e in (("box", box),
                                                                                            ("wigley", wig))}
    print(f"weight on the cushion: box {share['box']:.4f}, Wigley {share['wigley']:.4f}; pressure "
          f"{box.p_cushion_pa:.1f} / {wig.p_cushion_pa:.1f} Pa; draft {box.draft_m:.4f} / {wig.draft_m:.4f} m")
    assert 0.7 < share["box"] < 0.9
    assert share["wigley"] == pytest.approx(share["box"], rel=0.02)
    assert wig.p_cushion_pa == pytest.approx(box.p_cushion_pa, rel=0.02)
    assert abs(wig.heave_m - box.heave_m) < 1e-3
    assert wig.draft_m - box.draft_m == pytest.approx(ses35w.hull.draft_m - ses35.hull.draft_m, abs=1e-3)
    assert abs(wig.trim_rad) < 1e-6


def test_ses35w_regular_wave_run_uses_its_hull_data(ses35w):
    """20 s in a 0.5 m, 4 s head wave at 50 kn: the run completes, and its hull buoyancy moves with the shipped
    file's C33 and C55 (linear restoring), with radiation and excitation acting."""
    from ses_sim.run import RunOptions, simulate
    from ses_sim.waves import regular

    assert ses35w.hydro.enabled
    result = simulate(ses35w, regular(0.5, 4.0), RunOptions(duration_s=20.0, ramp_s=5.0, progress=False))
    assert result.status == "completed", result.message
    tr = result.traces
    settled = tr.time.values > 10.0
    assert np.ptp(tr.heave.values[settled]) > 0.05
    ds, _ = read_hull_data(ses35w)
    stiffness = ds["hydrostatic_stiffness"]
    c33 = float(stiffness.sel(influenced_dof="Heave", radiating_dof="Heave"))
    c55 = float(stiffness.sel(influenced_dof="Pitch", radiating_dof="Pitch"))
    f3 = tr.f_hydrostatic_heave.values
    np.testing.assert_allclose(f3 - f3[0], -c33 * (tr.heave.values - tr.heave.values[0]), atol=1e-6 * np.ptp(f3))
    f5 = tr.f_hydrostatic_pitch.values
    np.testing.assert_allclose(f5 - f5[0], -c55 * (tr.pitch.values - tr.pitch.values[0]), atol=1e-6 * np.ptp(f5))
    for channel in ("f_radiation_heave", "f_radiation_pitch", "f_excitation_heave", "f_excitation_pitch"):
        assert np.ptp(tr[channel].values[settled]) > 0.0, channel
