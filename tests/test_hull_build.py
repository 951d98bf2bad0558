"""`hydro build` for every hull kind and for hulls off the CG: the meshes at the equilibrium, and coarse solves.

The box is the reference: lofted from an offset table, read from a closed mesh file or
moved off the CG, it must keep the box mesher's (and the section table's) hydrostatics
exactly, and its added mass within the discretisation error stated at each test. The
BEM runs are coarse (panels of about 1 m on the 35 m hull, two or three frequencies).
"""

from __future__ import annotations

import copy

import capytaine as cpt
import meshio
import numpy as np
import pytest

from ses_sim.config import vessel_from_dict
from ses_sim.equilibrium import solve_equilibrium
from ses_sim.errors import HydroDataError
from ses_sim.hull import build_hull_hydrodynamics, check_hydro_matches
from ses_sim.hull_geometry import section_table
from ses_sim.hydro import geometry as geo
from ses_sim.hydro import mesh as hm
from ses_sim.hydro.bem import solve_hull_mesh
from ses_sim.hydro.dataset import read_hydro
from ses_sim.hydro.hydrostatics import hull_hydrostatics
from ses_sim.model import assemble

from conftest import ses35_dict

RHO, G = 1025.0, 9.81
L, B, T, X_AFT, TOP = 35.0, 0.56, 0.70, -17.5, 1.5       # the ses35 box
BOX_OFFSETS = dict(x_m=[X_AFT, X_AFT + L], z_m=[-T, TOP], half_breadth_m=[[B / 2, B / 2]] * 2)
#: coarse BEM: panels of about 1 m resolve up to 2.8 rad/s; frequencies 1.0, 1.8, 2.6 rad/s
COARSE = dict(panel_size_m=1.0, omega_min_rad_s=1.0, d_omega_rad_s=0.8)


@pytest.fixture(autouse=True)
def own_bem_cache(tmp_path, monkeypatch):
    """Every build solves afresh (hydro build caches its BEM runs)."""
    monkeypatch.setenv("SES_SIM_CACHE", str(tmp_path / "bem-cache"))


@pytest.fixture(scope="module")
def box_data(tmp_path_factory):
    """The ses35 box through hydro build (kind "box"), once for the tests that compare with it."""
    where = tmp_path_factory.mktemp("box")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SES_SIM_CACHE", str(where / "bem-cache"))
        return build(vessel(), where, "box.nc")


def vessel(hull: dict | None = None, **hull_changes):
    d = copy.deepcopy(ses35_dict())
    if hull is not None:
        d["hull"] = dict(hull, spacing_m=d["hull"]["spacing_m"])
    d["hull"].update(hull_changes)
    d["hydro"].update(COARSE)
    return vessel_from_dict(d, source="test-hull-build")


def build(v, tmp_path, name="x.nc"):
    return read_hydro(build_hull_hydrodynamics(v, tmp_path / name, progress=False))


def pair(ds, name, i="Heave", j="Heave"):
    return ds[name].sel(influenced_dof=i, radiating_dof=j).values


def lofted_box(heave, trim=0.0, panel=1.0):
    surface = hm.sections_hull_mesh(**BOX_OFFSETS, panel_size_m=panel, level_m=-heave)
    return hm.immersed_hull(surface, heave, trim)


@pytest.mark.parametrize("heave", [-0.05, 0.02])
def test_lofted_box_has_the_box_meshers_and_the_section_tables_hydrostatics(heave):
    """Untrimmed, all three are exact for a box: volume, C33 and C55 agree to round-off. (The table's
    ∫x² dA is its midpoint sum over n stations, low by exactly 1/n² for a box, and its V z_B is taken
    about the CG, the mesh's about the calm waterline: they differ by V heave.)"""
    lofted = hull_hydrostatics(lofted_box(heave))
    mesher = hull_hydrostatics(hm.demihull_mesh(L, B, T - heave, 1.0))
    n = 40
    table = geo.hydrostatics(geo.sections_table(**BOX_OFFSETS, n_stations=n), heave, 0.0, RHO, G)
    assert lofted["displaced_volume"] == pytest.approx(L * B * (T - heave), rel=1e-12)
    for key in ("displaced_volume", "waterplane_area"):
        assert lofted[key] == pytest.approx(mesher[key], rel=1e-12)
        assert 2 * lofted[key] == pytest.approx(table[key], rel=1e-12)     # the table holds both hulls
    np.testing.assert_allclose(lofted["stiffness"], mesher["stiffness"], rtol=1e-12, atol=1e-6)
    assert 2 * lofted["waterplane_x2_moment"] * (1 - 1 / n**2) == pytest.approx(table["waterplane_x2_moment"],
                                                                              rel=1e-12)
    assert 2 * lofted["center_of_buoyancy_z"] * lofted["displaced_volume"] == pytest.approx(
        table["volume_z_moment"] + heave * table["displaced_volume"], rel=1e-12)


@pytest.mark.parametrize("trim", [0.01, -0.02])
def test_immersed_part_at_a_trim_has_its_keel_where_the_trim_says(trim):
    """Rotated bow down (positive trim) about the CG, then heaved: the keel's ends lie at
    z cos θ - x sin θ + heave exactly, the small-angle depth T - heave + x θ to O(θ²)."""
    heave = -0.03
    v = lofted_box(heave, trim).merged().vertices
    assert v[:, 2].max() <= 1e-12
    x_bow, x_stern = X_AFT + L, X_AFT
    keel = {x: -T * np.cos(trim) - x * np.sin(trim) + heave for x in (x_bow, x_stern)}
    deepest = v[np.argmin(v[:, 2])]
    assert deepest[2] == pytest.approx(min(keel.values()), abs=1e-12)
    assert np.sign(deepest[0]) == np.sign(trim)                     # bow down: the bow is deepest
    for x, z in keel.items():
        assert -z == pytest.approx(T - heave + x * trim, abs=T * trim**2)
    # the table at the same heave and trim: the same volume, to the small angle
    table = geo.hydrostatics(geo.sections_table(**BOX_OFFSETS), heave, trim, RHO, G)
    wet = hull_hydrostatics(lofted_box(heave, trim))
    assert 2 * wet["displaced_volume"] == pytest.approx(table["displaced_volume"], rel=trim**2)


def test_offset_box_follows_the_parallel_axis_theorem():
    """A box moved to x0: C35 = -ρ g A x0, C55 gains ρ g A x0²; and (a rigid translation of the
    same panels) A35 = -x0 A33, A55 gains x0² A33, B alike."""
    ls, bs, ts, p, x0 = 6.0, 0.5, 0.4, 0.5, 2.5
    centred, lid0 = hm.offset_demihull(ls, bs, ts, p)
    moved, lid1 = hm.offset_demihull(ls, bs, ts, p, x_mid_m=x0)
    c0, c1 = hull_hydrostatics(centred)["stiffness"], hull_hydrostatics(moved)["stiffness"]
    area = ls * bs
    assert c1[0, 0] == pytest.approx(c0[0, 0], rel=1e-12)
    assert c1[0, 1] == pytest.approx(-RHO * G * area * x0, rel=1e-12)
    assert c1[1, 1] == pytest.approx(c0[1, 1] + RHO * G * area * x0**2, rel=1e-12)
    # only the port-starboard symmetry survives the move
    assert isinstance(moved, cpt.ReflectionSymmetricMesh) and not isinstance(moved.half, cpt.ReflectionSymmetricMesh)
    assert isinstance(lid1, cpt.ReflectionSymmetricMesh) and not isinstance(lid1.half, cpt.ReflectionSymmetricMesh)
    omega = np.array([1.0, 2.5])
    kw = dict(draft_m=ts, trim_rad=0.0, hull_kind="box", n_hulls=1, progress=False)
    a, b = solve_hull_mesh(centred, lid0, omega, **kw), solve_hull_mesh(moved, lid1, omega, **kw)
    for name in ("added_mass", "radiation_damping"):
        m33 = pair(a, name)
        np.testing.assert_allclose(pair(b, name), m33, rtol=1e-6)
        np.testing.assert_allclose(pair(b, name, "Heave", "Pitch"), -x0 * m33, rtol=1e-6)
        np.testing.assert_allclose(pair(b, name, "Pitch", "Pitch"), pair(a, name, "Pitch", "Pitch") + x0**2 * m33,
                                   rtol=1e-6)


def test_box_as_sections_through_hydro_build_matches_the_box_kind(tmp_path, box_data):
    """The same box as kind "box" (its mesher, both symmetries: the trim of round-off is meshed as none)
    and as "sections" (lofted: 35 panels along where the mesher has 36): hydrostatics to round-off,
    A and B within 0.5 % (the discretisation; 0.05 % here)."""
    box = box_data
    sec = build(vessel(dict(kind="sections", sections=BOX_OFFSETS)), tmp_path, "sec.nc")
    assert box.attrs["trim_rad"] == 0.0 and sec.attrs["trim_rad"] == 0.0
    assert box.attrs["panel_size_m"] == pytest.approx(L / 36)             # unclipped: the untrimmed mesher
    assert (box.attrs["hull_kind"], sec.attrs["hull_kind"]) == ("box", "sections")
    assert sec.attrs["draft_m"] == pytest.approx(box.attrs["draft_m"], abs=1e-9)
    np.testing.assert_allclose(sec.hydrostatic_stiffness, box.hydrostatic_stiffness, rtol=1e-9, atol=1e-3)
    assert float(sec.displaced_volume) == pytest.approx(2 * L * B * box.attrs["draft_m"], rel=1e-9)
    np.testing.assert_array_equal(sec.omega, box.omega)
    for name in ("added_mass", "radiation_damping"):
        for dof in ("Heave", "Pitch"):
            np.testing.assert_allclose(pair(sec, name, dof, dof), pair(box, name, dof, dof), rtol=5e-3)


def closed_box_file(path, heave, nx=36, ny=2, quads=False):
    """The ses35 box hull as a closed mesh file, with a row of vertices on the waterline ``-heave``."""
    w = -heave
    m = cpt.mesh_parallelepiped(size=(L, B, 2 * (w + T)), center=(X_AFT + L / 2, 0.0, w),
                                resolution=(nx, ny, 2)).merged()
    q = np.asarray(m.faces)
    cells = [("quad", q)] if quads else [("triangle", np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))]
    meshio.write(str(path), meshio.Mesh(np.asarray(m.vertices), cells))
    return path


@pytest.mark.parametrize("suffix, tolerance", [(".stl", 0.05), (".obj", 1e-5)])
def test_closed_mesh_file_of_the_box_through_hydro_build_matches_the_box_kind(tmp_path, box_data, suffix,
                                                                              tolerance):
    """A closed mesh file of the box, on the box mesher's vertices: hydrostatics to round-off, found
    port-starboard symmetric, and A, B within the stated tolerance: 5 % for an STL (its triangles against
    the mesher's quads: 3.9 % at most here), 1e-5 for the same quads in an OBJ (the same panels and the same
    lid grid, but for the lid's ends, inset by 1e-6 of the length: 1.5e-7 here)."""
    box = box_data
    heave = T - box.attrs["draft_m"]
    path = closed_box_file(tmp_path / f"box{suffix}", heave, quads=suffix == ".obj")
    ds = build(vessel(dict(kind="mesh", mesh_file=str(path))), tmp_path)
    assert ds.attrs["hull_kind"] == "mesh" and ds.attrs["draft_m"] == pytest.approx(box.attrs["draft_m"], abs=1e-9)
    np.testing.assert_allclose(ds.hydrostatic_stiffness, box.hydrostatic_stiffness, rtol=1e-9, atol=1e-3)
    assert float(ds.displaced_volume) == pytest.approx(float(box.displaced_volume), rel=1e-9)
    # the file's own panels, not cut at the waterline: an STL's longest edge is its triangles' diagonal
    own = np.hypot(L / 36, T - heave) if suffix == ".stl" else L / 36
    assert ds.attrs["panel_size_m"] == pytest.approx(own, rel=1e-9)
    assert ds.omega.size >= 2
    box = box.sel(omega=ds.omega)                      # the triangles' diagonals resolve a shorter range
    for name in ("added_mass", "radiation_damping"):
        for dof in ("Heave", "Pitch"):
            np.testing.assert_allclose(pair(ds, name, dof, dof), pair(box, name, dof, dof), rtol=tolerance)


@pytest.mark.parametrize("kind", ["box", "sections"])
def test_a_hull_off_the_cg_is_built_at_its_trimmed_equilibrium(tmp_path, kind):
    """The hulls 2 m forward of centre: the craft trims (bow up) and the file is built at that draft and
    trim, with the pitch coupling of a hull off the CG (a mesh centred on the CG has C35 = 0 and a C55 4 %
    lower): the table's C35 within 0.1 %, C55 within 0.2 % (the table's midpoint sum over 40 stations, its
    moment about the CG rather than the waterline, and its small angle), and the hydro-file check passes."""
    shift = 2.0
    if kind == "box":
        v = vessel(x_aft_m=X_AFT + shift)
    else:
        v = vessel(dict(kind="sections", sections=dict(BOX_OFFSETS, x_m=[X_AFT + shift, X_AFT + L + shift])))
    eq = solve_equilibrium(assemble(v))
    assert eq.trim_rad < -0.005
    ds = build(v, tmp_path)
    assert (ds.attrs["draft_m"], ds.attrs["trim_rad"]) == (eq.draft_m, eq.trim_rad)
    table = geo.hydrostatics(section_table(v), eq.heave_m, eq.trim_rad, RHO, G)
    c, ct = ds.hydrostatic_stiffness.values, table["stiffness"]
    assert c[0, 1] == pytest.approx(ct[0, 1], rel=1e-3) and c[0, 1] == pytest.approx(-RHO * G * 2 * L * B * shift,
                                                                                       rel=0.01)
    assert c[1, 1] == pytest.approx(ct[1, 1], rel=2e-3)
    check_hydro_matches(ds, v, eq, "built")


def test_bad_hull_input_is_a_one_line_hydro_data_error(tmp_path):
    # an offset table that stops below the waterline at the stern once the craft trims
    low = dict(BOX_OFFSETS, x_m=[X_AFT + 2.0, X_AFT + L + 2.0], z_m=[-T, 0.1])
    with pytest.raises(HydroDataError) as err:
        build_hull_hydrodynamics(vessel(dict(kind="sections", sections=low)), tmp_path / "x.nc", progress=False)
    assert "\n" not in str(err.value) and "not closed by the waterline" in str(err.value)
    # a closed mesh with panels far too large for any frequency asked for
    coarse = closed_box_file(tmp_path / "coarse.stl", 0.0, nx=2, ny=1)
    with pytest.raises(HydroDataError, match=r"hydro.omega_min_rad_s: .* resolves omega <= 0\.\d+ rad/s only") as err:
        build_hull_hydrodynamics(vessel(dict(kind="mesh", mesh_file=str(coarse))), tmp_path / "x.nc", progress=False)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "x.nc").exists()


def test_port_starboard_symmetry_is_found_only_where_it_is():
    """A triangulated symmetric box becomes its starboard half (same wetted hydrostatics); a hull whose
    centreplane is off its middle (an asymmetric demi-hull) stays whole."""
    m = cpt.mesh_parallelepiped(size=(6.0, 0.5, 1.0), center=(0.0, 0.0, 0.1), resolution=(12, 2, 4)).merged()
    q = np.asarray(m.faces)
    tri = cpt.Mesh(np.asarray(m.vertices), np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]), auto_check=False)
    half = hm.port_starboard_half(tri)
    assert isinstance(half, cpt.ReflectionSymmetricMesh) and half.plane == "xOz"
    assert np.asarray(half.half.vertices)[:, 1].max() <= 1e-12
    np.testing.assert_allclose(hull_hydrostatics(hm.immersed_hull(half, 0.0, 0.01))["stiffness"],
                               hull_hydrostatics(hm.immersed_hull(tri, 0.0, 0.01))["stiffness"], rtol=1e-9, atol=1e-6)
    lopsided = tri.translated_y(0.05)
    assert not isinstance(hm.port_starboard_half(lopsided), cpt.ReflectionSymmetricMesh)


def test_waterline_lid_lies_inside_the_waterplane_and_keeps_the_symmetry():
    """On a Wigley form lofted from offsets and trimmed: the lid covers 99 % of the waterplane and no
    more, at one depth just below the water, normals down, panels no longer than asked, and Capytaine
    keeps the symmetry when it joins hull and lid."""
    x = np.linspace(-17.5, 17.5, 11)
    z = np.linspace(-T, TOP, 12)
    y = geo.wigley_half_breadth(x[:, None], z[None, :], L, B, T)
    wet = hm.immersed_hull(hm.sections_hull_mesh(x, z, y, 0.5), -0.03, 0.01)
    lid = hm.waterline_lid(wet, 0.5)
    ratio = lid.faces_areas.sum() / hull_hydrostatics(wet)["waterplane_area"]
    assert 0.99 < ratio < 1.0
    lv = lid.merged().vertices
    assert np.ptp(lv[:, 2]) == 0.0 and -0.02 < lv[0, 2] < 0.0
    assert np.all(lid.merged().faces_normals[:, 2] == pytest.approx(-1.0))
    assert hm.max_panel_size(lid) <= 0.5 * (1 + 1e-9)
    body = cpt.FloatingBody(mesh=wet, lid_mesh=lid)
    assert isinstance(body.mesh_including_lid, cpt.ReflectionSymmetricMesh)
