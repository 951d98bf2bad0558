"""Meshes, lids, twin pairs, resolution and exact buoyancy hydrostatics of the demi-hulls."""

import numpy as np
import pytest
import capytaine as cpt

from ses_sim.hydro.hydrostatics import hull_hydrostatics
from ses_sim.hydro.mesh import (box_demihull_mesh, demihull_lid, demihull_mesh, max_panel_size,
                        resolution_report, resolved_frequencies, resolved_omega_max,
                        twin_hull_mesh, wigley_demihull_mesh, wigley_half_breadth, wigley_lid)

RHO, G = 1025.0, 9.81
L, B, T, P = 6.0, 0.5, 0.4, 0.25


def test_box_mesh_faces_extent_and_symmetry():
    mesh = box_demihull_mesh(L, B, T, P)
    # 24 x 2 bottom, 2 sides of 24 x 2, 2 ends of 2 x 2; no top (open waterplane).
    assert mesh.nb_faces == 48 + 96 + 8
    v = mesh.merged().vertices
    np.testing.assert_allclose(v.min(axis=0), [-L / 2, -B / 2, -T])
    np.testing.assert_allclose(v.max(axis=0), [L / 2, B / 2, 0.0], atol=1e-12)
    # Both reflection symmetries: Capytaine solves a quarter.
    assert isinstance(mesh, cpt.ReflectionSymmetricMesh) and mesh.plane == "xOz"
    assert isinstance(mesh.half, cpt.ReflectionSymmetricMesh) and mesh.half.plane == "yOz"
    assert max_panel_size(mesh) == pytest.approx(P)


def test_trimmed_mesh_keel_at_draft_and_bow_down():
    trim = 0.02
    v = box_demihull_mesh(L, B, T, P, trim).merged().vertices
    assert v[:, 2].max() <= 1e-12
    bottom = v[np.isclose(v[:, 2], v[:, 2].min())]
    # Positive trim is bow down: the deepest point is at the bow.
    assert bottom[:, 0].mean() > 0
    assert v[:, 2].min() == pytest.approx(-T - L / 2 * np.tan(trim), rel=1e-3)


def test_lid_faces_extent_inside_waterplane():
    lid = demihull_lid(L, B, T, P)
    assert lid.nb_faces == 24 * 2
    v = lid.merged().vertices
    np.testing.assert_allclose(v.min(axis=0), [-L / 2, -B / 2, -0.01 * T])
    np.testing.assert_allclose(v.max(axis=0), [L / 2, B / 2, -0.01 * T])
    assert np.all(lid.merged().faces_normals[:, 2] == pytest.approx(-1.0))
    # Same symmetry nesting as the hull, so Capytaine keeps the symmetry when joining.
    assert isinstance(lid.half, cpt.ReflectionSymmetricMesh) and lid.half.plane == "yOz"
    body = cpt.FloatingBody(mesh=box_demihull_mesh(L, B, T, P), lid_mesh=lid)
    assert isinstance(body.mesh_including_lid, cpt.ReflectionSymmetricMesh)


def test_trimmed_lid_follows_end_walls():
    trim, depth = 0.03, 0.05
    v = demihull_lid(L, B, T, P, trim, lid_depth_m=depth).merged().vertices
    x_shift = -depth * np.tan(trim)
    np.testing.assert_allclose([v[:, 0].min(), v[:, 0].max()],
                               [x_shift - L / (2 * np.cos(trim)), x_shift + L / (2 * np.cos(trim))])
    assert demihull_lid(L, B, T, P, trim).nb_faces == 48


def test_resolved_omega_max():
    # lambda = 8 panels = 2 m -> omega = sqrt(2 pi g / 2).
    assert resolved_omega_max(0.25, G) == pytest.approx(np.sqrt(np.pi * G))


def test_hydrostatics_box_analytic():
    hs = hull_hydrostatics(box_demihull_mesh(L, B, T, P), RHO, G)
    rg = RHO * G
    expected = rg * np.array([[L * B, 0.0], [0.0, B * L**3 / 12 - L * B * T * T / 2]])
    np.testing.assert_allclose(hs["stiffness"], expected, rtol=1e-12, atol=1e-6)
    assert hs["displaced_volume"] == pytest.approx(L * B * T, rel=1e-12)
    assert hs["center_of_buoyancy_z"] == pytest.approx(-T / 2)


def test_hydrostatics_offset_and_trimmed_box():
    x0 = 1.5
    hs = hull_hydrostatics(box_demihull_mesh(L, B, T, P).translated_x(x0), RHO, G)
    rg = RHO * G
    assert hs["stiffness"][0, 1] == pytest.approx(-rg * L * B * x0)
    assert hs["stiffness"][1, 1] == pytest.approx(rg * (B * L**3 / 12 + L * B * x0**2 - L * B * T**2 / 2))
    trim = 0.02
    hs = hull_hydrostatics(box_demihull_mesh(L, B, T, P, trim), RHO, G)
    assert hs["waterplane_area"] == pytest.approx(B * L / np.cos(trim), rel=1e-12)
    assert hs["displaced_volume"] == pytest.approx(B * L * T * np.cos(trim), rel=1e-12)


def test_hydrostatics_close_to_capytaine_without_gravity_term():
    mesh = box_demihull_mesh(L, B, T, P)
    # centre of mass at the origin: Capytaine's -m g z_G term vanishes, leaving buoyancy.
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(), center_of_mass=(0, 0, 0))
    c = body.with_only_dofs(["Heave", "Pitch"]).compute_hydrostatic_stiffness(rho=RHO, g=G)
    ours = hull_hydrostatics(mesh, RHO, G)["stiffness"]
    # Capytaine integrates x^2 with one point per panel: close, not exact.
    np.testing.assert_allclose(c.values, ours, rtol=5e-3, atol=1e-6)


def test_bad_dimensions_raise():
    with pytest.raises(ValueError, match="draft_m"):
        box_demihull_mesh(L, B, -1.0, P)
    with pytest.raises(ValueError, match="trim"):
        box_demihull_mesh(L, B, T, P, trim_rad=0.2)


# --- Wigley hull -------------------------------------------------------------------------

def _to_hull_axes(v: np.ndarray, trim: float) -> tuple[np.ndarray, np.ndarray]:
    """Earth-frame vertices back to hull axes (x_h, z_h): the inverse trim rotation."""
    c, s = np.cos(trim), np.sin(trim)
    return v[:, 0] * c - v[:, 2] * s, v[:, 0] * s + v[:, 2] * c


def test_wigley_half_breadth_is_the_classic_form():
    y = lambda x, z: float(wigley_half_breadth(x, z, L, B, T))
    assert y(0.0, 0.0) == pytest.approx(B / 2)
    assert y(L / 4, 0.0) == pytest.approx(B / 2 * 0.75)          # 1 - (2x/L)^2 at x = L/4
    assert y(0.0, -T / 2) == pytest.approx(B / 2 * 0.75)         # 1 - (z/T)^2 at z = -T/2
    assert y(L / 4, -T / 2) == pytest.approx(B / 2 * 0.75**2)    # a product, not a sum
    assert y(L / 2, -0.1) == 0.0 and y(1.0, -T) == 0.0
    assert y(L / 4, 0.3) == y(L / 4, 0.0)                        # wall-sided above the waterline
    assert y(0.6 * L, -T / 2) == 0.0 and y(0.6 * L, -1.2 * T) == 0.0 and y(0.0, -1.2 * T) == 0.0


def test_wigley_mesh_on_surface_symmetric_and_outward():
    mesh = wigley_demihull_mesh(L, B, T, P)
    # Both reflection symmetries, nested as for the box.
    assert isinstance(mesh, cpt.ReflectionSymmetricMesh) and mesh.plane == "xOz"
    assert isinstance(mesh.half, cpt.ReflectionSymmetricMesh) and mesh.half.plane == "yOz"
    merged = mesh.merged()
    v = merged.vertices
    np.testing.assert_allclose(v.min(axis=0), [-L / 2, -B / 2, -T], atol=1e-12)
    np.testing.assert_allclose(v.max(axis=0), [L / 2, B / 2, 0.0], atol=1e-12)
    np.testing.assert_allclose(np.abs(v[:, 1]), wigley_half_breadth(v[:, 0], v[:, 2], L, B, T),
                               atol=1e-12)
    assert max_panel_size(mesh) <= P * (1 + 1e-9)
    # The edge criterion counts the slope across the hull: a flat-plate count
    # (24 x 2 panels a side) would leave edges longer than P near the keel.
    assert mesh.nb_faces > 2 * 24 * 2
    c, n = merged.faces_centers, merged.faces_normals
    assert np.all(np.sign(n[:, 1]) == np.sign(c[:, 1]))             # out of each side
    assert np.all(n[:, 2] <= 1e-12)                                  # never into the hull from below
    # Quads on a doubly curved hull are warped; keep the warp a small fraction.
    corners = v[merged.faces]
    diag = np.linalg.norm(corners[:, 2] - corners[:, 0], axis=1)
    normal = np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    warp = np.abs(np.einsum("fij,fj->fi", corners - corners.mean(axis=1)[:, None], normal)).max(axis=1)
    assert np.max(warp / diag) < 0.025


def test_wigley_hydrostatics_converge_to_analytic():
    rg = RHO * G
    exact = {"displaced_volume": 4 / 9 * L * B * T, "waterplane_area": 2 / 3 * L * B,
             "center_of_buoyancy_z": -3 * T / 8, "c55": rg * (B * L**3 / 30 - B * L * T**2 / 6)}

    def errors(panel):
        hs = hull_hydrostatics(wigley_demihull_mesh(L, B, T, panel), RHO, G)
        got = {**hs, "c55": hs["stiffness"][1, 1]}
        return {k: abs(got[k] / v - 1) for k, v in exact.items()}, hs

    coarse, _ = errors(0.1)
    fine, hs = errors(0.05)
    assert fine["displaced_volume"] < 2e-3 and fine["waterplane_area"] < 1e-4
    assert fine["center_of_buoyancy_z"] < 1e-3 and fine["c55"] < 2e-3
    assert hs["stiffness"][0, 1] == pytest.approx(0.0, abs=1e-6 * rg)     # fore-aft symmetric
    # Second order in the panel size: halving it cuts the error about fourfold,
    # so the analytic values are the limit, not a coincidence at one size.
    for k in exact:
        assert coarse[k] / fine[k] > 3.0, k


def test_wigley_lid_inside_waterplane_and_filling_it():
    lid = wigley_lid(L, B, T, P)
    hull = wigley_demihull_mesh(L, B, T, P)
    assert lid.nb_faces == demihull_lid(L, B, T, P, shape="wigley").nb_faces
    merged = lid.merged()
    v = merged.vertices
    z = -0.01 * T
    np.testing.assert_allclose(v[:, 2], z)
    assert np.all(merged.faces_normals[:, 2] == pytest.approx(-1.0))
    assert np.all(np.abs(v[:, 1]) <= wigley_half_breadth(v[:, 0], z, L, B, T) + 1e-12)
    # It fills the panelled hull's section there: just under the mesh's own
    # waterplane (chords between the same stations), within the 1 % narrowing.
    area = merged.faces_areas.sum()
    waterplane = hull_hydrostatics(hull, RHO, G)["waterplane_area"]
    assert 0.99 * waterplane < area < waterplane
    assert max_panel_size(lid) <= P * (1 + 1e-9)
    assert isinstance(lid.half, cpt.ReflectionSymmetricMesh) and lid.half.plane == "yOz"
    body = cpt.FloatingBody(mesh=hull, lid_mesh=lid)
    assert isinstance(body.mesh_including_lid, cpt.ReflectionSymmetricMesh)


def test_trimmed_wigley_mesh_and_lid_stay_in_the_hull():
    trim = 0.02
    mesh = wigley_demihull_mesh(L, B, T, P, trim)
    v = mesh.merged().vertices
    assert v[:, 2].max() <= 1e-12
    x_h, z_h = _to_hull_axes(v, trim)
    # Same hull, rotated: draft parameter T cos(trim), wall-sided above z_h = 0.
    # The vertices made by clipping at z = 0 lie on panel edges, i.e. on chords.
    surface = wigley_half_breadth(x_h, z_h, L, B, T * np.cos(trim))
    below = v[:, 2] < -1e-9
    np.testing.assert_allclose(np.abs(v[below, 1]), surface[below], atol=1e-9)
    assert np.all(np.abs(v[:, 1]) <= surface + 1e-12)
    keel = v[np.abs(v[:, 1]) < 1e-12]
    mid = keel[np.abs(keel[:, 0]) < 0.3]
    assert np.interp(0.0, mid[np.argsort(mid[:, 0]), 0], mid[np.argsort(mid[:, 0]), 2]) \
        == pytest.approx(-T, rel=1e-6)
    assert v[np.argmin(v[:, 2]), 0] > 0                                # bow down
    lid = wigley_lid(L, B, T, P, trim).merged().vertices
    lx, lz = _to_hull_axes(lid, trim)
    assert np.all(np.abs(lid[:, 1]) <= wigley_half_breadth(lx, lz, L, B, T * np.cos(trim)) + 1e-12)
    assert np.abs(lid[:, 1]).max() > 0.95 * B / 2


def test_demihull_mesh_dispatch_and_unknown_shape():
    assert demihull_mesh(L, B, T, P, shape="wigley").nb_faces == wigley_demihull_mesh(L, B, T, P).nb_faces
    assert demihull_mesh(L, B, T, P).nb_faces == box_demihull_mesh(L, B, T, P).nb_faces
    with pytest.raises(ValueError, match="shape='catamaran'"):
        demihull_mesh(L, B, T, P, shape="catamaran")
    with pytest.raises(ValueError, match="shape"):
        demihull_lid(L, B, T, P, shape="catamaran")


# --- twin hulls ------------------------------------------------------------------------------

@pytest.mark.parametrize("shape, trim", [("box", 0.0), ("wigley", 0.0), ("box", 0.02)])
def test_twin_lids_per_hull_leave_the_gap_free(shape, trim):
    spacing = 3.0
    hull = demihull_mesh(L, B, T, P, trim, shape=shape)
    lid = demihull_lid(L, B, T, P, trim, shape=shape)
    twin, twin_lid = twin_hull_mesh(hull, spacing), twin_hull_mesh(lid, spacing)
    assert twin.nb_faces == 2 * hull.nb_faces and twin_lid.nb_faces == 2 * lid.nb_faces
    y = twin_lid.merged().vertices[:, 1]
    yc = twin_lid.merged().faces_centers[:, 1]
    # Inside each hull's waterplane, none in the cushion gap |y| < s/2 - B/2.
    for values in (y, yc):
        assert np.all(np.abs(np.abs(values) - spacing / 2) <= B / 2 + 1e-12)
    assert (yc > 0).sum() == (yc < 0).sum() == lid.nb_faces
    assert np.abs(y).max() > spacing / 2 + 0.99 * B / 2             # reaches the outer side
    # The craft's centreplane stays a symmetry plane, and fore-aft too when the hull had it.
    body = cpt.FloatingBody(mesh=twin, lid_mesh=twin_lid)
    joined = body.mesh_including_lid
    assert isinstance(joined, cpt.ReflectionSymmetricMesh) and joined.plane == "xOz"
    assert isinstance(joined.half, cpt.ReflectionSymmetricMesh) == (trim == 0.0)
    one = hull_hydrostatics(hull, RHO, G)
    two = hull_hydrostatics(twin, RHO, G)
    np.testing.assert_allclose(two["stiffness"], 2 * one["stiffness"], rtol=1e-12, atol=1e-6)
    assert two["displaced_volume"] == pytest.approx(2 * one["displaced_volume"], rel=1e-12)


def test_twin_spacing_must_clear_the_hulls():
    with pytest.raises(ValueError, match="spacing_m=0.4"):
        twin_hull_mesh(box_demihull_mesh(L, B, T, P), 0.4)


# --- resolution ------------------------------------------------------------------------------

def test_resolution_report_per_frequency():
    mesh = box_demihull_mesh(L, B, T, P)
    w_max = resolved_omega_max(P, G)                       # 5.551 rad/s for 0.25 m panels
    omega = np.array([1.0, 0.999 * w_max, 1.001 * w_max, 8.0])
    rep = resolution_report(mesh, omega, G)
    np.testing.assert_allclose(rep.wavelength, 2 * np.pi * G / omega**2)
    np.testing.assert_allclose(rep.panel_limit, rep.wavelength / 8)
    assert rep.resolved.values.tolist() == [True, True, False, False]
    assert float(rep.max_panel_size) == pytest.approx(P)
    assert rep.attrs["omega_max_resolved"] == pytest.approx(w_max)
    assert "2 of 4 frequencies resolved" in rep.attrs["summary"]
    np.testing.assert_array_equal(resolved_frequencies(mesh, omega, G), omega[:2])
    # The lid's panels count: a coarser lid lowers the cap.
    coarse_lid = demihull_lid(L, B, T, 0.5)
    rep_lid = resolution_report(mesh, omega, G, lid_mesh=coarse_lid)
    assert float(rep_lid.max_panel_size) == pytest.approx(0.5)
    assert rep_lid.resolved.values.tolist() == [True, False, False, False]
    assert rep_lid.attrs["n_panels"] == mesh.nb_faces + coarse_lid.nb_faces
