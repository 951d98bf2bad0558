"""Buoyancy-only hydrostatics of an immersed hull mesh, integrated exactly.

Capytaine's own hydrostatics evaluate the waterplane moments with one point
per panel (a midpoint rule: about 0.25 % low on C55 for a coarse box) and add
the gravity term ``-m g z_G`` of the body's own mass. Neither suits a side hull
whose weight is mostly carried by the cushion (docs/model.md, Rigid body and hull), so the integrals
are done here exactly on the planar panels.

Every panel is split into triangles; a 3-point edge-midpoint rule is exact for
polynomials of degree 2 on a triangle, which covers 1, x, x², z and z² on
planar panels.
"""

from __future__ import annotations

import numpy as np
from capytaine.meshes.abstract_meshes import AbstractMesh


def _triangles(mesh: AbstractMesh) -> np.ndarray:
    """Fan triangulation of all faces into two triangles each, shape (2 n_faces, 3, 3)."""
    # Symmetric meshes index their mirrored half into its own vertex array:
    # only the merged mesh has consistent (vertices, faces).
    merged = mesh.merged()
    v = np.asarray(merged.vertices)[np.asarray(merged.faces)]   # (n_faces, 4, 3)
    # Triangles stored as quads repeat their last vertex: their second triangle
    # is degenerate and carries zero projected area.
    return np.concatenate([v[:, [0, 1, 2]], v[:, [0, 2, 3]]])


def _projected_integral(tris: np.ndarray, f) -> float:
    """Sum over triangles of the integral of f(x, y, z) n_z dS (exact to degree 2)."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    nz_area = 0.5 * np.cross(b - a, c - a)[:, 2]            # n_z dS of each triangle
    mids = [(a + b) / 2, (b + c) / 2, (c + a) / 2]
    mean_f = sum(f(m[:, 0], m[:, 1], m[:, 2]) for m in mids) / 3.0
    return float(np.sum(mean_f * nz_area))


def hull_hydrostatics(mesh: AbstractMesh, rho: float = 1025.0, g: float = 9.81) -> dict:
    """Buoyancy stiffness in (Heave, Pitch) about the origin, and displaced volume.

    Parameters
    ----------
    mesh : AbstractMesh
        Immersed hull surface, open at z = 0, normals pointing into the fluid.
    rho : float
        Water density [kg/m^3].
    g : float
        Gravity [m/s^2].

    Returns
    -------
    dict
        ``stiffness`` (2x2 array: C33 [N/m], C35 = C53 [N/rad], C55 [N m/rad]),
        ``displaced_volume`` [m^3], ``waterplane_area`` [m^2],
        ``waterplane_x_moment`` (∫x dA) [m^3], ``waterplane_x2_moment`` (∫x² dA)
        [m^4], ``center_of_buoyancy_z`` [m].

    Notes
    -----
    With pitch positive bow down, a hull point at x moves by ``η3 - x η5``:
    C33 = ρ g A_wp, C35 = C53 = -ρ g ∫x dA, C55 = ρ g (∫x² dA + V z_B).
    No ``-m g z_G`` term: the craft's mass belongs to the craft, not the hull.
    """
    tris = _triangles(mesh)
    # Waterplane integrals: minus the projection of the wetted surface onto z = 0.
    area = -_projected_integral(tris, lambda x, y, z: np.ones_like(x))
    mx = -_projected_integral(tris, lambda x, y, z: x)
    mxx = -_projected_integral(tris, lambda x, y, z: x * x)
    # Divergence theorem over the body closed by the waterplane (z = 0 there,
    # so the closing face adds nothing): V = ∮ z n_z dS, V z_B = ∮ z²/2 n_z dS.
    volume = _projected_integral(tris, lambda x, y, z: z)
    v_zb = _projected_integral(tris, lambda x, y, z: z * z / 2.0)
    c = rho * g * np.array([[area, -mx], [-mx, mxx + v_zb]])
    return {
        "stiffness": c,
        "displaced_volume": volume,
        "waterplane_area": area,
        "waterplane_x_moment": mx,
        "waterplane_x2_moment": mxx,
        "center_of_buoyancy_z": v_zb / volume,
    }
