"""Panel meshes of a side hull (demi-hull, box or Wigley) and of its interior lid.

Frame (docs/model.md, Conventions): x forward, y to port, z up, origin on the calm waterline
at the longitudinal position of the craft's centre of gravity. Trim is a
rotation about +y through the origin, positive bow down.

Reflection symmetries are kept wherever the geometry allows them, because
Capytaine solves a ``ReflectionSymmetricMesh`` at a fraction of the cost of
the full mesh (docs/model.md, BEM data):

- port–starboard (plane ``xOz``) always;
- fore–aft (plane ``yOz``) as well for the untrimmed hull.

The hull mesh and its lid use the same nesting of symmetries; Capytaine joins
them into one mesh and silently drops the symmetry if they differ. A twin-hull
pair (:func:`twin_hull_mesh`) keeps the craft's port–starboard plane and the
fore–aft plane; each hull's own centreplane is no symmetry plane of Capytaine's.

Resolution: a mesh resolves a deep-water wave of length ``λ = 2 π g / ω²`` when
its longest panel edge is at most ``λ / 8`` (:func:`resolution_report`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import xarray as xr
import capytaine as cpt
from capytaine.meshes.abstract_meshes import AbstractMesh

from .geometry import wigley_half_breadth  # noqa: F401  (one Wigley form, for the meshes and the sections)

#: Panels per wavelength used for the resolution criterion (panel <= lambda/8).
PANELS_PER_WAVELENGTH = 8.0

#: Hull shapes known to :func:`demihull_mesh` and :func:`demihull_lid`.
HullShape = Literal["box", "wigley"]
SHAPES: tuple[str, ...] = ("box", "wigley")


def _n_panels(extent_m: float, panel_size_m: float, even: bool) -> int:
    """Number of panels so that each panel edge is at most ``panel_size_m``."""
    n = max(1, int(np.ceil(extent_m / panel_size_m - 1e-9)))
    if even and n % 2:
        n += 1
    return n


def _check_dimensions(length_m: float, beam_m: float, draft_m: float,
                      panel_size_m: float, trim_rad: float) -> None:
    for name, value in (("length_m", length_m), ("beam_m", beam_m),
                        ("draft_m", draft_m), ("panel_size_m", panel_size_m)):
        if not np.isfinite(value) or value <= 0.0:
            raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    # The keel must stay below the waterline at both ends, or the hull is not
    # one connected immersed box.
    if abs(np.tan(trim_rad)) * length_m / 2.0 >= draft_m:
        raise ValueError(
            f"trim_rad={trim_rad} lifts an end of the keel out of the water "
            f"(|tan(trim)|*L/2 = {abs(np.tan(trim_rad)) * length_m / 2:.3f} m "
            f">= draft {draft_m} m); reduce the trim or increase the draft")


def _grid_down(X: np.ndarray, Y: np.ndarray, z: float) -> cpt.Mesh:
    """Horizontal structured mesh at height ``z`` with normals pointing down.

    ``X`` and ``Y`` are (n_i + 1, n_j + 1) vertex grids whose index ``i`` runs
    towards +x and ``j`` towards +y. Capytaine expects lid normals pointing
    down (out of the fluid inside the hull); building them that way avoids its
    automatic flip and warning. Cells that collapse to a triangle (a station
    of zero breadth) become triangles when Capytaine cleans the mesh.
    """
    vertices = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    idx = np.arange(X.size).reshape(X.shape)
    # Vertex order (i,j) -> (i,j+1) -> (i+1,j+1) -> (i+1,j) is clockwise seen
    # from above, so the right-hand normal points to -z.
    faces = np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(),
                             idx[1:, 1:].ravel(), idx[1:, :-1].ravel()])
    return cpt.Mesh(vertices, faces)


def _grid_rectangle_down(x0: float, x1: float, y0: float, y1: float, z: float,
                         nx: int, ny: int) -> cpt.Mesh:
    """Horizontal rectangle of ``nx`` x ``ny`` quads with normals pointing down."""
    X, Y = np.meshgrid(np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1), indexing="ij")
    return _grid_down(X, Y, z)


def box_demihull_mesh(length_m: float, beam_m: float, draft_m: float,
                      panel_size_m: float, trim_rad: float = 0.0) -> AbstractMesh:
    """Immersed panel mesh of one box side hull.

    Parameters
    ----------
    length_m, beam_m, draft_m : float
        Box length [m], beam [m] and draft at x = 0 [m].
    panel_size_m : float
        Largest allowed panel edge [m].
    trim_rad : float, optional
        Trim [rad], positive bow down, a rotation about +y through the origin.
        The keel passes through z = -draft at x = 0.

    Returns
    -------
    capytaine.meshes.abstract_meshes.AbstractMesh
        The wetted surface (open at the waterline, normals into the fluid).
        A ``ReflectionSymmetricMesh``: about y = 0 always, and also about
        x = 0 when ``trim_rad == 0``.
    """
    _check_dimensions(length_m, beam_m, draft_m, panel_size_m, trim_rad)
    nx = _n_panels(length_m, panel_size_m, even=True)
    ny = _n_panels(beam_m, panel_size_m, even=True)
    if trim_rad == 0.0:
        nz = _n_panels(draft_m, panel_size_m, even=False)
        return cpt.mesh_parallelepiped(
            size=(length_m, beam_m, draft_m), center=(0.0, 0.0, -draft_m / 2),
            resolution=(nx, ny, nz), missing_sides={"top"},
            reflection_symmetry=True, name="demihull")
    # Trimmed: build the starboard half (y <= 0) in hull axes with freeboard so
    # that no end emerges after rotation, rotate, then clip at the waterline.
    # A keel depth of draft*cos(trim) in hull axes puts the keel at z = -draft
    # at x = 0 after the rotation.
    depth_h = draft_m * np.cos(trim_rad)
    freeboard_h = length_m / 2 * abs(np.tan(trim_rad)) + panel_size_m
    height_h = depth_h + freeboard_h
    nz = _n_panels(height_h, panel_size_m, even=False)
    half = cpt.mesh_parallelepiped(
        size=(length_m, beam_m / 2, height_h),
        center=(0.0, -beam_m / 4, (freeboard_h - depth_h) / 2),
        resolution=(nx, ny // 2, nz), missing_sides={"top", "back"})
    half = half.rotated_y(trim_rad)
    mesh = cpt.ReflectionSymmetricMesh(half, plane="xOz", name="demihull")
    return mesh.immersed_part()


def _lid_height(draft_m: float, lid_depth_m: float | None) -> float:
    """Height z of a lid [m]: default 1 % of the draft below the waterline."""
    z = -(0.01 * draft_m if lid_depth_m is None else lid_depth_m)
    if not -draft_m < z < 0.0:
        raise ValueError(f"lid_depth_m={-z} must lie strictly between 0 and the draft {draft_m} m")
    return z


def _check_shape(shape: str) -> None:
    if shape not in SHAPES:
        raise ValueError(f"shape={shape!r} is not a known hull shape; use one of {list(SHAPES)}")


def demihull_lid(length_m: float, beam_m: float, draft_m: float,
                 panel_size_m: float, trim_rad: float = 0.0,
                 lid_depth_m: float | None = None, shape: HullShape = "box") -> AbstractMesh:
    """Irregular-frequency lid inside the waterplane of one side hull.

    Generated here rather than by Capytaine's ``generate_lid`` (which returns
    an empty lid for a clipped box, and spans the cushion gap on a twin-hull
    mesh, docs/model.md, BEM data).

    Parameters
    ----------
    length_m, beam_m, draft_m, panel_size_m, trim_rad
        As for :func:`box_demihull_mesh`.
    lid_depth_m : float, optional
        Depth of the lid below the waterline [m]. Default: 1 % of the draft,
        just below z = 0 so that the lid does not sit on the free surface.
    shape : {"box", "wigley"}, optional
        Hull shape; ``"wigley"`` returns :func:`wigley_lid`.

    Returns
    -------
    capytaine.meshes.abstract_meshes.AbstractMesh
        A horizontal mesh at z = -lid_depth_m spanning the hull section there
        (for the box: x between the two end walls, |y| <= beam/2), normals
        pointing down, with the same reflection symmetries as the hull mesh.
    """
    _check_shape(shape)
    if shape == "wigley":
        return wigley_lid(length_m, beam_m, draft_m, panel_size_m, trim_rad, lid_depth_m)
    _check_dimensions(length_m, beam_m, draft_m, panel_size_m, trim_rad)
    z = _lid_height(draft_m, lid_depth_m)
    nx = _n_panels(length_m, panel_size_m, even=True)
    ny = _n_panels(beam_m, panel_size_m, even=True)
    # The end walls are the planes x_hull = +-L/2 rotated by the trim; at
    # height z they sit at x = +-L/(2 cos(trim)) + z tan(trim).
    half_len = length_m / (2 * np.cos(trim_rad))
    x_shift = z * np.tan(trim_rad)
    if trim_rad == 0.0:
        quarter = _grid_rectangle_down(-half_len, 0.0, -beam_m / 2, 0.0, z, nx // 2, ny // 2)
        half = cpt.ReflectionSymmetricMesh(quarter, plane="yOz")
    else:
        half = _grid_rectangle_down(x_shift - half_len, x_shift + half_len,
                                    -beam_m / 2, 0.0, z, nx, ny // 2)
    return cpt.ReflectionSymmetricMesh(half, plane="xOz", name="demihull_lid")


def _wigley_grid(length_m: float, beam_m: float, depth_m: float, freeboard_m: float,
                 panel_size_m: float) -> tuple[int, np.ndarray]:
    """Panel count along the hull and z levels (hull axes) of a Wigley mesh.

    Starts from the flat-plate counts and refines until every panel edge,
    including its slope in y, is at most ``panel_size_m``; the count along x
    is even so that the fore–aft half of the mesh has whole panels.
    """
    tol = panel_size_m * (1 + 1e-9)
    nx = _n_panels(length_m, panel_size_m, even=True)
    nz = _n_panels(depth_m, panel_size_m, even=False)
    n_fb = _n_panels(freeboard_m, panel_size_m, even=False) if freeboard_m > 0 else 0
    # Above the waterline the hull is wall-sided, so z edges there are dz only.
    z_fb = np.linspace(0.0, freeboard_m, n_fb + 1)[1:]
    while True:
        xs = np.linspace(-length_m / 2, length_m / 2, nx + 1)
        zs = np.concatenate([np.linspace(-depth_m, 0.0, nz + 1), z_fb])
        Y = wigley_half_breadth(xs[:, None], zs[None, :], length_m, beam_m, depth_m)
        edge_x = np.hypot(np.diff(xs)[:, None], np.diff(Y, axis=0)).max()
        edge_z = np.hypot(np.diff(zs)[None, :], np.diff(Y, axis=1)).max()
        if edge_x <= tol and edge_z <= tol:
            return nx, zs
        # Edges shrink about as 1/n: rescale the count, by at least one step.
        if edge_x > tol:
            nx = max(nx + 2, 2 * int(np.ceil(nx * edge_x / panel_size_m / 2)))
        if edge_z > tol:
            nz = max(nz + 1, int(np.ceil(nz * edge_z / panel_size_m)))


def _wigley_sheet(xs: np.ndarray, zs: np.ndarray, length_m: float, beam_m: float,
                  depth_m: float) -> cpt.Mesh:
    """Starboard side (y <= 0) of a Wigley hull on stations ``xs`` and levels ``zs``."""
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    Y = -wigley_half_breadth(X, Z, length_m, beam_m, depth_m)
    vertices = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(X.size).reshape(X.shape)
    # (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1): e_x x e_z = -e_y, so the
    # normal points out of the starboard side, into the fluid.
    faces = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(),
                             idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    # A quad on a doubly curved hull is slightly warped (see the test on the
    # warp); Capytaine's quality check would warn about every such panel.
    return cpt.Mesh(vertices, faces, auto_check=False)


def _wigley_hull_axes(length_m: float, draft_m: float, panel_size_m: float,
                      trim_rad: float) -> tuple[float, float]:
    """Draft parameter and freeboard in hull axes [m] (as for the trimmed box).

    A keel depth of draft*cos(trim) in hull axes puts the keel at z = -draft
    at x = 0 after the rotation; the freeboard keeps the bow (or stern) from
    emerging before the mesh is clipped at the waterline.
    """
    if trim_rad == 0.0:
        return draft_m, 0.0
    return draft_m * np.cos(trim_rad), length_m / 2 * abs(np.tan(trim_rad)) + panel_size_m


def wigley_demihull_mesh(length_m: float, beam_m: float, draft_m: float,
                         panel_size_m: float, trim_rad: float = 0.0) -> AbstractMesh:
    """Immersed panel mesh of one Wigley side hull (see :func:`wigley_half_breadth`).

    Parameters
    ----------
    length_m, beam_m, draft_m : float
        Waterline length L [m], waterline beam B [m] and draft T at x = 0 [m].
    panel_size_m : float
        Largest allowed panel edge [m]; the mesh is refined until every edge,
        slope across the hull included, is no longer.
    trim_rad : float, optional
        Trim [rad], positive bow down, a rotation about +y through the origin.
        The hull is defined in its own axes with draft parameter
        ``draft*cos(trim)`` so that the keel passes through z = -draft at
        x = 0, as for the box; above its design waterline it is wall-sided.

    Returns
    -------
    capytaine.meshes.abstract_meshes.AbstractMesh
        The wetted surface (open at the waterline, normals into the fluid),
        structured on stations of constant x and levels of constant z in hull
        axes. A ``ReflectionSymmetricMesh``: about y = 0 always, and also
        about x = 0 when ``trim_rad == 0``.
    """
    _check_dimensions(length_m, beam_m, draft_m, panel_size_m, trim_rad)
    depth_h, freeboard_h = _wigley_hull_axes(length_m, draft_m, panel_size_m, trim_rad)
    nx, zs = _wigley_grid(length_m, beam_m, depth_h, freeboard_h, panel_size_m)
    if trim_rad == 0.0:
        quarter = _wigley_sheet(np.linspace(-length_m / 2, 0.0, nx // 2 + 1), zs,
                                length_m, beam_m, depth_h)
        half = cpt.ReflectionSymmetricMesh(quarter, plane="yOz")
        return cpt.ReflectionSymmetricMesh(half, plane="xOz", name="demihull")
    half = _wigley_sheet(np.linspace(-length_m / 2, length_m / 2, nx + 1), zs,
                         length_m, beam_m, depth_h).rotated_y(trim_rad)
    return cpt.ReflectionSymmetricMesh(half, plane="xOz", name="demihull").immersed_part()


def wigley_lid(length_m: float, beam_m: float, draft_m: float, panel_size_m: float,
               trim_rad: float = 0.0, lid_depth_m: float | None = None) -> AbstractMesh:
    """Irregular-frequency lid inside the waterplane of one Wigley side hull.

    Parameters
    ----------
    length_m, beam_m, draft_m, panel_size_m, trim_rad
        As for :func:`wigley_demihull_mesh`.
    lid_depth_m : float, optional
        Depth of the lid below the waterline [m]. Default: 1 % of the draft.

    Returns
    -------
    capytaine.meshes.abstract_meshes.AbstractMesh
        A horizontal mesh at z = -lid_depth_m, normals pointing down, with the
        hull's reflection symmetries. Its vertices sit on the hull mesh's
        stations, where they meet the panelled hull surface (interpolated
        along each station's panel edges, not on the exact curved surface,
        which lies slightly outside the panels), so the lid never pokes out of
        the mesh. The end stations have zero breadth: the end cells are
        triangles.
    """
    _check_dimensions(length_m, beam_m, draft_m, panel_size_m, trim_rad)
    z = _lid_height(draft_m, lid_depth_m)
    depth_h, freeboard_h = _wigley_hull_axes(length_m, draft_m, panel_size_m, trim_rad)
    nx, zs = _wigley_grid(length_m, beam_m, depth_h, freeboard_h, panel_size_m)
    if trim_rad == 0.0:
        x_h = np.linspace(-length_m / 2, 0.0, nx // 2 + 1)
    else:
        x_h = np.linspace(-length_m / 2, length_m / 2, nx + 1)
    # Where the plane z meets station x_h, in hull axes (inverse of the trim rotation).
    z_h = (z + x_h * np.sin(trim_rad)) / np.cos(trim_rad)
    station_y = wigley_half_breadth(x_h[:, None], zs[None, :], length_m, beam_m, depth_h)
    y_edge = np.array([np.interp(zh, zs, ys) for zh, ys in zip(z_h, station_y)])
    x = x_h * np.cos(trim_rad) + z_h * np.sin(trim_rad)
    ny = _n_panels(y_edge.max(), panel_size_m, even=False)
    frac = np.linspace(1.0, 0.0, ny + 1)                    # from -y_edge (j = 0) to y = 0
    X = np.repeat(x[:, None], ny + 1, axis=1)
    half = _grid_down(X, -y_edge[:, None] * frac[None, :], z)
    if trim_rad == 0.0:
        half = cpt.ReflectionSymmetricMesh(half, plane="yOz")
    return cpt.ReflectionSymmetricMesh(half, plane="xOz", name="demihull_lid")


def demihull_mesh(length_m: float, beam_m: float, draft_m: float, panel_size_m: float,
                  trim_rad: float = 0.0, shape: HullShape = "box") -> AbstractMesh:
    """Immersed mesh of one side hull of the given shape.

    Parameters
    ----------
    length_m, beam_m, draft_m, panel_size_m, trim_rad
        As for :func:`box_demihull_mesh` and :func:`wigley_demihull_mesh`.
    shape : {"box", "wigley"}, optional
        Hull shape.

    Returns
    -------
    capytaine.meshes.abstract_meshes.AbstractMesh
        :func:`box_demihull_mesh` or :func:`wigley_demihull_mesh`.
    """
    _check_shape(shape)
    build = wigley_demihull_mesh if shape == "wigley" else box_demihull_mesh
    return build(length_m, beam_m, draft_m, panel_size_m, trim_rad)


def twin_hull_mesh(mesh: AbstractMesh, spacing_m: float) -> AbstractMesh:
    """Two copies of a demi-hull mesh (or lid), centreplanes at y = ±spacing/2.

    Use it on the hull and on its lid alike: the pair of lids then stays inside
    each hull's waterplane and leaves the cushion gap between the hulls free
    (docs/model.md, BEM data), and both meshes keep the same symmetry nesting.

    Parameters
    ----------
    mesh : AbstractMesh
        Demi-hull mesh or lid centred on y = 0, as built by this module.
    spacing_m : float
        Distance between the hull centreplanes [m]; must exceed the mesh's
        full width, so that the hulls do not touch.

    Returns
    -------
    capytaine.meshes.abstract_meshes.ReflectionSymmetricMesh
        Symmetric about the craft's centreplane y = 0, and about x = 0 too if
        ``mesh`` was (the starboard hull is then stored as its aft half).
    """
    merged = mesh.merged()
    half_width = float(np.abs(np.asarray(merged.vertices)[:, 1]).max())
    if not np.isfinite(spacing_m) or spacing_m / 2 <= half_width:
        raise ValueError(f"spacing_m={spacing_m!r} must exceed the hull width "
                         f"{2 * half_width:.3f} m (centreplane to centreplane)")
    shift = (0.0, -spacing_m / 2, 0.0)
    fore_aft = (isinstance(mesh, cpt.ReflectionSymmetricMesh) and mesh.plane == "xOz"
                and isinstance(mesh.half, cpt.ReflectionSymmetricMesh) and mesh.half.plane == "yOz")
    if fore_aft:
        # The quarter's own port-starboard mirror gives the hull's whole aft
        # (or fore) half, which can move off y = 0 and still mirror about x = 0.
        quarter = mesh.half.half.merged()
        aft = cpt.Mesh.join_meshes(quarter, quarter.mirrored("xOz")).translated(shift)
        starboard = cpt.ReflectionSymmetricMesh(aft, plane="yOz")
    else:
        starboard = merged.translated(shift)
    return cpt.ReflectionSymmetricMesh(starboard, plane="xOz", name=f"twin_{mesh.name}")


def max_panel_size(mesh: AbstractMesh) -> float:
    """Longest panel edge of a mesh [m].

    The edge length is used rather than Capytaine's panel radius (centre to
    farthest vertex, about 0.7 edge for a square), so the lambda/8 criterion
    here is the stricter one.
    """
    # Symmetric meshes index their mirrored half into its own vertex array:
    # only the merged mesh has consistent (vertices, faces).
    merged = mesh.merged()
    corners = np.asarray(merged.vertices)[np.asarray(merged.faces)]                     # (n_faces, 4, 3); triangles repeat a vertex
    edges = corners - np.roll(corners, -1, axis=1)
    return float(np.linalg.norm(edges, axis=-1).max())


def resolved_omega_max(panel_size_m: float, g: float = 9.81) -> float:
    """Highest deep-water frequency a mesh resolves with panel <= lambda/8 [rad/s].

    Parameters
    ----------
    panel_size_m : float
        Largest panel edge [m].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        omega_max = sqrt(2 pi g / (8 panel)), from lambda = 2 pi g / omega^2.
    """
    return float(np.sqrt(2.0 * np.pi * g / (PANELS_PER_WAVELENGTH * panel_size_m)))



def resolution_report(mesh: AbstractMesh, omega_rad_s: np.ndarray, g: float = 9.81, *,
                      lid_mesh: AbstractMesh | None = None) -> xr.Dataset:
    """Which frequencies a mesh resolves (longest panel edge <= λ/8, deep water).

    Parameters
    ----------
    mesh : AbstractMesh
        Hull mesh.
    omega_rad_s : array
        Finite positive frequencies [rad/s].
    g : float, optional
        Gravity [m/s^2].
    lid_mesh : AbstractMesh, optional
        Lid mesh; its panels count too, since its matrix entries also carry
        the wave.

    Returns
    -------
    xarray.Dataset
        Over ``omega`` [rad/s]: ``wavelength`` λ = 2πg/ω² [m],
        ``panel_limit`` λ/8 [m] and ``resolved`` (bool); the scalar
        ``max_panel_size`` [m]. Attrs: ``omega_max_resolved`` [rad/s] (the
        cap, :func:`resolved_omega_max`), ``n_panels`` (hull + lid) and a
        one-line ``summary``.
    """
    omega = np.asarray(omega_rad_s, dtype=float).ravel()
    if omega.size and not (np.all(np.isfinite(omega)) and np.all(omega > 0)):
        raise ValueError("omega_rad_s must hold finite positive frequencies")
    panel = max(max_panel_size(mesh), max_panel_size(lid_mesh) if lid_mesh is not None else 0.0)
    w_max = resolved_omega_max(panel, g)
    wavelength = 2.0 * np.pi * g / omega**2
    # Same tolerance as the refusal in ses_sim.hydro.bem, so that a frequency exactly
    # at the cap counts as resolved in both places.
    resolved = omega <= w_max * (1 + 1e-9)
    n_panels = mesh.nb_faces + (lid_mesh.nb_faces if lid_mesh is not None else 0)
    summary = (f"{n_panels} panels ({mesh.nb_faces} hull + "
               f"{lid_mesh.nb_faces if lid_mesh is not None else 0} lid), longest edge "
               f"{panel:.4f} m: resolves omega <= {w_max:.3f} rad/s (panel <= lambda/8); "
               f"{int(resolved.sum())} of {omega.size} frequencies resolved")
    return xr.Dataset(
        {"wavelength": ("omega", wavelength, {"units": "m", "long_name": "deep-water wavelength"}),
         "panel_limit": ("omega", wavelength / PANELS_PER_WAVELENGTH,
                         {"units": "m", "long_name": "largest panel edge that resolves the wave"}),
         "resolved": ("omega", resolved, {"long_name": "longest panel edge <= lambda/8"}),
         "max_panel_size": ((), panel, {"units": "m", "long_name": "longest panel edge"})},
        coords={"omega": ("omega", omega, {"units": "rad/s"})},
        attrs={"omega_max_resolved": w_max, "n_panels": int(n_panels), "summary": summary})


def resolved_frequencies(mesh: AbstractMesh, omega_rad_s: np.ndarray, g: float = 9.81, *,
                         lid_mesh: AbstractMesh | None = None) -> np.ndarray:
    """The frequencies of ``omega_rad_s`` that the mesh resolves, in their order [rad/s].

    Parameters
    ----------
    mesh, omega_rad_s, g, lid_mesh
        As for :func:`resolution_report`.

    Returns
    -------
    numpy.ndarray
        Subset of ``omega_rad_s`` with the longest panel edge <= λ/8.
    """
    report = resolution_report(mesh, omega_rad_s, g, lid_mesh=lid_mesh)
    return report.omega.values[report.resolved.values]
