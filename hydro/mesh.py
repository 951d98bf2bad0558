"""Panel meshes of a side hull (demi-hull) and of its interior lid.

A box or Wigley hull has its own mesher (:func:`demihull_mesh`, :func:`demihull_lid`,
:func:`offset_demihull` off the CG). Any other hull is a surface in hull axes, lofted
from an offset table (:func:`sections_hull_mesh`) or read from a closed mesh file
(:func:`port_starboard_half` finds its symmetry), then placed at the heave and trim and
clipped at the water (:func:`immersed_hull`), with a lid under its waterline
(:func:`waterline_lid`).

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


def _grid_faces(shape: tuple[int, int]) -> np.ndarray:
    """Quads (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1) of a structured vertex grid of ``shape``."""
    idx = np.arange(shape[0] * shape[1]).reshape(shape)
    return np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(),
                            idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])


def _starboard_sheet(X: np.ndarray, Y: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and quads of the starboard side ``y = -Y(x, z)`` on an (x, z) grid (index i along x, j along z).

    The order (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1) gives e_x x e_z = -e_y: the
    normal points out of the starboard side, into the fluid.
    """
    return np.column_stack([X.ravel(), -Y.ravel(), Z.ravel()]), _grid_faces(X.shape)


def _wigley_sheet(xs: np.ndarray, zs: np.ndarray, length_m: float, beam_m: float,
                  depth_m: float) -> cpt.Mesh:
    """Starboard side (y <= 0) of a Wigley hull on stations ``xs`` and levels ``zs``."""
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    vertices, faces = _starboard_sheet(X, wigley_half_breadth(X, Z, length_m, beam_m, depth_m), Z)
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


# --- any hull: offset tables, closed surfaces, placed at a heave and trim ------------
def _offset_grid(x_m: np.ndarray, z_m: np.ndarray, half_breadth_m: np.ndarray,
                 panel_size_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stations, levels and half-breadths (n_x, n_z) of an offset table refined to a panel size.

    Each interval between two stations (two waterlines) is cut into equal parts so
    that every panel edge, the slope across the hull included, is at most
    ``panel_size_m``: on the bilinear surface an edge along x at fixed z changes y
    by at most the largest change between the two stations at a waterline, and
    likewise along z, so one count per interval is exact.
    """
    dy_x = np.abs(np.diff(half_breadth_m, axis=0)).max(axis=1)        # per station interval
    dy_z = np.abs(np.diff(half_breadth_m, axis=1)).max(axis=0)        # per waterline interval

    def refined(values: np.ndarray, dy: np.ndarray) -> np.ndarray:
        parts = [np.linspace(a, b, _n_panels(np.hypot(b - a, d), panel_size_m, even=False) + 1)[:-1]
                 for a, b, d in zip(values[:-1], values[1:], dy)]
        return np.concatenate(parts + [values[-1:]])

    xs, zs = refined(x_m, dy_x), refined(z_m, dy_z)
    at_x = np.stack([np.interp(xs, x_m, half_breadth_m[:, k]) for k in range(z_m.size)], axis=1)
    return xs, zs, np.stack([np.interp(zs, z_m, row) for row in at_x])


def _check_offsets(x_m, z_m, half_breadth_m, panel_size_m: float):
    xs, zs, y = (np.asarray(a, dtype=float) for a in (x_m, z_m, half_breadth_m))
    for name, v in (("x_m", xs), ("z_m", zs)):
        if v.ndim != 1 or v.size < 2 or not np.all(np.isfinite(v)) or np.any(np.diff(v) <= 0):
            raise ValueError(f"{name} must hold at least two finite, strictly increasing values")
    if y.shape != (xs.size, zs.size) or not np.all(np.isfinite(y)) or np.any(y < 0) or not np.any(y > 0):
        raise ValueError(f"half_breadth_m must be ({xs.size}, {zs.size}) finite values >= 0, not all zero")
    if not np.isfinite(panel_size_m) or panel_size_m <= 0.0:
        raise ValueError(f"panel_size_m must be a positive finite number, got {panel_size_m!r}")
    return xs, zs, y


def sections_hull_mesh(x_m, z_m, half_breadth_m, panel_size_m: float,
                       level_m: float | None = None) -> AbstractMesh:
    """Panel surface of one side hull lofted from an offset table, in hull axes.

    The half-breadth is linear between stations and between waterlines (the
    bilinear surface that :func:`ses_sim.hydro.geometry.sections_table` integrates);
    the panels' vertices lie on it, refined until no edge is longer than
    ``panel_size_m``.

    Parameters
    ----------
    x_m : (n_x,) array
        Stations [m], x forward, increasing; the hull ends at the first and last.
    z_m : (n_z,) array
        Waterlines [m], z up, increasing.
    half_breadth_m : (n_x, n_z) array
        Half-breadth [m] from the hull's own centreplane at each station and waterline.
    panel_size_m : float
        Largest allowed panel edge [m].
    level_m : float, optional
        A height [m] to put a row of vertices at, between the lowest and highest
        waterline: the waterline ``-heave`` of an untrimmed hull, so that the
        clip at the water cuts no panel (Capytaine 3.0 splits a cut quad into
        two triangles, whose diagonal becomes the mesh's longest edge).

    Returns
    -------
    capytaine.meshes.abstract_meshes.ReflectionSymmetricMesh
        About y = 0 (the starboard half stored): the side sheets ``y = ±b(x, z)``,
        a flat bottom at the lowest waterline where its half-breadth is > 0, and
        flat end faces at the first and last station where their sections have area,
        all with outward normals. It is open at the top waterline ``z_m[-1]``
        (no deck): immerse it (:func:`immersed_hull`) with its top above the water.
        Where the breadth is zero the two sheets meet in the centreplane; panels
        that lie in it (a keel or stem of zero breadth over an area) are left out.
    """
    x_m, z_m, half_breadth_m = _check_offsets(x_m, z_m, half_breadth_m, panel_size_m)
    if level_m is not None and z_m[0] < level_m < z_m[-1] and not np.any(np.isclose(z_m, level_m, rtol=0, atol=1e-9)):
        k = int(np.searchsorted(z_m, level_m))
        at_level = [np.interp(level_m, z_m, row) for row in half_breadth_m]
        z_m, half_breadth_m = np.insert(z_m, k, level_m), np.insert(half_breadth_m, k, at_level, axis=1)
    xs, zs, Y = _offset_grid(x_m, z_m, half_breadth_m, panel_size_m)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    parts = [_starboard_sheet(X, Y, Z)]
    # One count across the hull for the bottom and both ends, so that their corners meet.
    ny = _n_panels(float(Y.max()), panel_size_m, even=False)
    frac = np.linspace(1.0, 0.0, ny + 1)[None, :]                 # from y = -b (j = 0) to y = 0
    if np.any(Y[:, 0] > 0.0):
        # bottom at z_m[0], normal -z: i along x, j from -b to 0 towards +y (as _grid_down)
        Xb = np.repeat(xs[:, None], ny + 1, axis=1)
        vertices = np.column_stack([Xb.ravel(), (-Y[:, :1] * frac).ravel(), np.full(Xb.size, zs[0])])
        parts.append((vertices, _grid_faces(Xb.shape)[:, ::-1]))
    for end, outward in ((0, -1.0), (-1, 1.0)):
        if np.trapezoid(Y[end], zs) > 0.0:
            # end face at x = xs[end]: j along z, m from -b to 0; (j,m) -> (j+1,m) -> ... has
            # normal e_z x e_y = -e_x (aft); reversed for the forward end
            Ze = np.repeat(zs[:, None], ny + 1, axis=1)
            vertices = np.column_stack([np.full(Ze.size, xs[end]), (-Y[end][:, None] * frac).ravel(), Ze.ravel()])
            faces = _grid_faces(Ze.shape)
            parts.append((vertices, faces if outward < 0 else faces[:, ::-1]))
    offsets = np.cumsum([0] + [v.shape[0] for v, _ in parts[:-1]])
    vertices = np.concatenate([v for v, _ in parts])
    faces = np.concatenate([f + o for (_, f), o in zip(parts, offsets)])
    # drop the panels in the centreplane (their mirror images would coincide) and the
    # collapsed ones; Capytaine's cleaning merges the shared vertices and makes the
    # cells with one collapsed edge triangles
    corners = vertices[faces]
    in_plane = np.all(corners[:, :, 1] == 0.0, axis=1)
    area = np.linalg.norm(np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1]), axis=1)
    keep = ~in_plane & (area > 1e-12 * panel_size_m**2)
    half = cpt.Mesh(vertices, faces[keep], auto_check=False, name="sections_half")
    return cpt.ReflectionSymmetricMesh(half, plane="xOz", name="sections_hull")


def _surface_moments(mesh: AbstractMesh) -> np.ndarray:
    """Area, first and second moments of the area, and vector area of a surface (panel-centre rule)."""
    merged = mesh.merged()
    a = np.asarray(merged.faces_areas)[:, None]
    c = np.asarray(merged.faces_centers)
    n = np.asarray(merged.faces_normals)
    return np.concatenate([[a.sum()], (a * c).sum(axis=0), (a * c * c).sum(axis=0), (a * n).sum(axis=0)])


def port_starboard_half(mesh: AbstractMesh, rel_tol: float = 1e-6) -> AbstractMesh:
    """A hull surface as a ``ReflectionSymmetricMesh`` about y = 0, if it is symmetric.

    Parameters
    ----------
    mesh : AbstractMesh
        Hull surface, y from the hull's own centreplane.
    rel_tol : float, optional
        Tolerance of the symmetry, as a fraction of the mesh's largest dimension
        (of its area, for the moments).

    Returns
    -------
    AbstractMesh
        If every vertex has its mirror image about y = 0 within the tolerance and
        the parts at y <= 0 and at y >= 0 (cut at y = 0) have the same area, the
        same first and second moments of area and the same vector area once
        mirrored: the part at y <= 0 wrapped in a ``ReflectionSymmetricMesh``,
        which Capytaine solves at about half the cost. (The moments, not the
        faces, are compared: a quad mesh split into triangles has its diagonals
        mirrored the other way.) Otherwise the merged mesh unchanged (an
        asymmetric demi-hull).
    """
    from scipy.spatial import cKDTree

    if isinstance(mesh, cpt.ReflectionSymmetricMesh) and mesh.plane == "xOz":
        return mesh
    merged = mesh.merged()
    vertices = np.asarray(merged.vertices)
    size = max(float(np.ptp(vertices, axis=0).max()), 1e-12)
    distance, _ = cKDTree(vertices).query(vertices * np.array([1.0, -1.0, 1.0]))
    if distance.max() > rel_tol * size:
        return merged
    starboard = merged.clipped(origin=(0.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0))
    port = merged.clipped(origin=(0.0, 0.0, 0.0), normal=(0.0, -1.0, 0.0)).mirrored("xOz")
    m_s, m_p = _surface_moments(starboard), _surface_moments(port)
    scale = m_s[0] * np.array([1.0] + [size] * 3 + [size**2] * 3 + [1.0] * 3)
    if not np.all(np.abs(m_s - m_p) <= rel_tol * scale):
        return merged
    return cpt.ReflectionSymmetricMesh(starboard, plane="xOz", name=merged.name)


def _placed(hull: AbstractMesh, heave_m: float, trim_rad: float) -> AbstractMesh:
    """The hull rotated by the trim about the origin (bow down positive), then raised by the heave.

    Keeps the port-starboard symmetry (rotating its half) and, untrimmed, every symmetry.
    """
    if trim_rad == 0.0:
        return hull.translated_z(heave_m)
    if isinstance(hull, cpt.ReflectionSymmetricMesh) and hull.plane == "xOz":
        half = hull.half.merged().rotated_y(trim_rad).translated_z(heave_m)
        return cpt.ReflectionSymmetricMesh(half, plane="xOz", name=hull.name)
    return hull.merged().rotated_y(trim_rad).translated_z(heave_m)


def _closure_volumes(mesh: AbstractMesh) -> tuple[float, float]:
    """Volume [m^3] enclosed by a surface and the plane z = 0, as ∮ z n_z dS and as ∮ x n_x dS.

    For a surface closed by the waterplane (and, for a symmetric half, the plane
    y = 0) the two are equal: neither closing plane adds to either integral.
    """
    from .hydrostatics import _triangles

    tris = _triangles(mesh)
    n_area = 0.5 * np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    centre = tris.mean(axis=1)
    return float(np.sum(centre[:, 2] * n_area[:, 2])), float(np.sum(centre[:, 0] * n_area[:, 0]))


def immersed_hull(hull: AbstractMesh, heave_m: float, trim_rad: float) -> AbstractMesh:
    """The wetted part of a hull surface at a heave and trim.

    Parameters
    ----------
    hull : AbstractMesh
        Hull surface in hull axes (x forward, z up from the design waterline),
        outward normals, closed below its top (a closed mesh, or a lofted one open
        only at a top that stays out of the water).
    heave_m : float
        Heave [m], up positive, from the design waterline.
    trim_rad : float
        Trim [rad], bow down positive: a rotation about +y through the origin,
        made before the heave (``rotated_y``). A hull point at (x, z) then lies
        at ``z cos θ - x sin θ + heave``: the small-angle ``z + heave - x θ`` of the
        section table to first order in the trim.

    Returns
    -------
    AbstractMesh
        The part below z = 0 (``immersed_part()``), open at the waterline,
        normals into the fluid; a ``ReflectionSymmetricMesh`` about y = 0 if the
        hull was one (the fore-aft symmetry too when untrimmed).

    Raises
    ------
    ValueError
        If no part of the hull is in the water, or the wetted surface is not
        closed by the waterplane (a hole, or a lofted hull's open top, under
        the water).
    """
    for name, value in (("heave_m", heave_m), ("trim_rad", trim_rad)):
        if not np.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
    wet = _placed(hull, heave_m, trim_rad).immersed_part()
    if wet.nb_faces == 0:
        raise ValueError(f"the hull is clear of the water at heave {heave_m:.3f} m, trim {trim_rad:.4f} rad")
    by_z, by_x = _closure_volumes(wet)
    if not abs(by_z - by_x) <= 1e-6 * max(abs(by_z), abs(by_x)):
        raise ValueError(
            f"the wetted hull is not closed by the waterline (volume {by_z:.4g} m3 from z n_z, {by_x:.4g} m3 "
            f"from x n_x) at heave {heave_m:.3f} m, trim {trim_rad:.4f} rad: the hull's top or an opening "
            "is under the water; extend the hull above the waterline or close the mesh")
    return wet


def _station_span(segments: np.ndarray, xs: np.ndarray, side: int) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest y [m] where each station x = xs crosses a waterline's (x, y) segments.

    ``side`` -1 (1) for the half of a hull at y <= 0 (y >= 0), whose span then ends
    at y = 0; 0 for a whole hull.
    """
    (x0, y0), (x1, y1) = segments[:, 0].T, segments[:, 1].T
    dx = np.where(x1 != x0, x1 - x0, 1.0)
    crosses = ((x0 - xs[:, None]) * (x1 - xs[:, None]) <= 0.0) & (x1 != x0)
    y = y0 + (xs[:, None] - x0) / dx * (y1 - y0)
    lo = np.where(crosses, y, np.inf).min(axis=1)
    hi = np.where(crosses, y, -np.inf).max(axis=1)
    if side < 0:
        hi = np.zeros_like(lo)
    elif side > 0:
        lo = np.zeros_like(hi)
    lo, hi = np.where(np.isfinite(lo), lo, hi), np.where(np.isfinite(hi), hi, lo)
    lo, hi = np.where(np.isfinite(lo), lo, 0.0), np.where(np.isfinite(hi), hi, 0.0)
    return np.minimum(lo, hi), np.maximum(lo, hi)


def waterline_lid(wetted: AbstractMesh, panel_size_m: float,
                  lid_depth_m: float | None = None) -> AbstractMesh:
    """Irregular-frequency lid of a wetted hull surface, just below its waterline.

    Not Capytaine's ``generate_lid``: it keeps only the squares of a grid over
    1.1 times the waterplane's span whose corners all fall inside the hull, so
    for a slender hull with panels near half its beam it returns no lid at all
    (every square touches the border), and otherwise a lid with a stepped edge
    well inside the waterline.

    Parameters
    ----------
    wetted : AbstractMesh
        Wetted hull surface (:func:`immersed_hull`), one waterline loop whose
        stations each cross it once (the lid spans, at each station, from its
        lowest to its highest crossing).
    panel_size_m : float
        Largest panel edge wanted in the lid [m]; the stations are refined until
        the edges along the waterline are no longer, at most eight times over.
    lid_depth_m : float, optional
        Depth of the lid below the waterline [m]. Default: 1 % of the wetted
        hull's depth.

    Returns
    -------
    AbstractMesh
        A horizontal mesh at z = -lid_depth_m, normals pointing down, its edge
        on the hull's panels at every station (where the waterline is hollow
        between two stations the lid's straight edge stands out of the hull by
        that hollow), with the hull's nesting of reflection symmetries (built on
        the stored half or quarter).
    """
    from .geometry import cut_segments, triangles_of

    if not np.isfinite(panel_size_m) or panel_size_m <= 0.0:
        raise ValueError(f"panel_size_m must be a positive finite number, got {panel_size_m!r}")
    planes, surface = [], wetted
    while isinstance(surface, cpt.ReflectionSymmetricMesh) and surface.plane not in planes:
        planes.append(surface.plane)
        surface = surface.half
    surface = surface.merged()
    vertices = np.asarray(surface.vertices)
    y_side = int(np.sign(vertices[:, 1].mean())) if "xOz" in planes else 0
    z = _lid_height(-float(vertices[:, 2].min()), lid_depth_m)
    v = vertices[triangles_of(vertices, np.asarray(surface.faces))][:, :, [2, 0, 1]]   # (z, x, y)
    side = v[:, :, 0] >= z
    cut = side.any(axis=1) & ~side.all(axis=1)
    if not cut.any():
        raise ValueError(f"the wetted hull has no waterline at z = {z:.4f} m to put a lid on")
    segments = cut_segments(v[cut], side[cut], z)                 # (n, 2, (x, y))
    x_lo, x_hi = float(segments[..., 0].min()), float(segments[..., 0].max())
    inset = 1e-6 * (x_hi - x_lo)                                 # off an end wall lying in a station's plane
    nx = _n_panels(x_hi - x_lo, panel_size_m, even=False)
    for _ in range(4):
        xs = np.linspace(x_lo + inset, x_hi - inset, nx + 1)
        lo, hi = _station_span(segments, xs, y_side)
        edge = max(np.hypot(np.diff(xs), np.diff(lo)).max(), np.hypot(np.diff(xs), np.diff(hi)).max())
        if edge <= panel_size_m * (1 + 1e-9):
            break
        nx = min(max(nx + 1, int(np.ceil(nx * edge / panel_size_m))), 8 * _n_panels(x_hi - x_lo, panel_size_m, False))
    ny = _n_panels(float((hi - lo).max()), panel_size_m, even=False)
    frac = np.linspace(0.0, 1.0, ny + 1)[None, :]
    X = np.repeat(xs[:, None], ny + 1, axis=1)
    lid = _grid_down(X, lo[:, None] + (hi - lo)[:, None] * frac, z)
    for plane in reversed(planes):
        lid = cpt.ReflectionSymmetricMesh(lid, plane=plane, name="waterline_lid")
    return lid


def offset_demihull(length_m: float, beam_m: float, draft_m: float, panel_size_m: float,
                    trim_rad: float = 0.0, x_mid_m: float = 0.0, shape: HullShape = "box",
                    lid: bool = True) -> tuple[AbstractMesh, AbstractMesh | None]:
    """Wetted mesh and lid of a box or Wigley side hull whose midship lies at ``x_mid_m``.

    Built at the hull's own midship with :func:`demihull_mesh` and
    :func:`demihull_lid`, then moved along x.

    Parameters
    ----------
    length_m, beam_m, panel_size_m, shape
        As for :func:`demihull_mesh`.
    draft_m : float
        Keel depth [m] below the waterline at x = 0 (the craft's CG).
    trim_rad : float, optional
        Trim [rad], positive bow down.
    x_mid_m : float, optional
        x of the hull's midship [m] (``x_aft_m + length_m / 2``).
    lid : bool, optional
        Also build the lid (else None).

    Returns
    -------
    (AbstractMesh, AbstractMesh or None)
        Hull mesh and lid, symmetric about y = 0 (and about x = 0 only when
        ``x_mid_m == 0`` and untrimmed). Untrimmed this is the exact hull. At a
        trim θ it is built with the draft ``draft + x_mid tan θ`` at its midship
        and rotated about its own midship on the waterline: its keel is then
        exactly that of the hull rotated about the CG with ``draft`` at x = 0 (as
        :func:`demihull_mesh` places a centred hull), but the hull lies
        ``|x_mid| (1 - cos θ)`` nearer the CG along the keel, an O(x_mid θ²)
        error (0.8 mm for x_mid = 5 m at 1 deg).
    """
    if not np.isfinite(x_mid_m):
        raise ValueError(f"x_mid_m must be finite, got {x_mid_m!r}")
    draft_mid = draft_m + x_mid_m * np.tan(trim_rad)
    mesh = demihull_mesh(length_m, beam_m, draft_mid, panel_size_m, trim_rad, shape=shape)
    lid_mesh = demihull_lid(length_m, beam_m, draft_mid, panel_size_m, trim_rad, shape=shape) if lid else None
    if x_mid_m == 0.0:
        return mesh, lid_mesh
    return mesh.translated_x(x_mid_m), (lid_mesh.translated_x(x_mid_m) if lid_mesh is not None else None)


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
