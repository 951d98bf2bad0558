"""Side-hull geometry as a table of sections, and its buoyancy at any sinkage, trim and wave.

Every hull kind (a box, a Wigley form, an offset table of sections, a closed mesh)
becomes one :class:`SectionTable`: at stations along one side hull, the area of the
section below each level of a uniform grid in hull axes (docs/model.md, "Hull
geometry and nonlinear restoring"). That table is the one source of the hull's
hydrostatics: the equilibrium's buoyancy, the waterplane stiffness, the check of a
hydro file against the geometry, and the nonlinear restoring of the time loop all
read it.

Frame (docs/model.md, Conventions): x forward from the CG, z up from the design
waterline, pitch bow down positive. A section at x sees the water at the level
``w = ζ(x) − z3 + x z5`` in hull axes (vertical sections: the small-angle strip view).

Between two levels the breadth of a section is taken constant (its mean over the
cell), so the area is piecewise linear in the level and its first moment and its
integral piecewise quadratic. The buoyancy is then the exact gradient of one
potential (:func:`restoring`), which makes a free decay conserve energy. A box is
represented exactly; a curved section to second order in the level spacing.

Numpy only: nothing here imports Capytaine or knows of I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SectionTable:
    """Sections of one side hull on a uniform grid of levels.

    Attributes
    ----------
    x_m : (n_x,) stations [m], the midpoints of equal slices of the hull's length.
    slice_m : length of each slice [m] (the midpoint rule's weight).
    z_m : (n_z,) uniform levels in hull axes [m], from the lowest point of the hull
        (``z_m[0]``) to its top.
    area_m2 : (n_x, n_z) area of each section below each level [m²]; column 0 is zero.
    n_hulls : number of identical side hulls.
    kind : the hull kind it was made from.
    """

    x_m: np.ndarray
    slice_m: float
    z_m: np.ndarray
    area_m2: np.ndarray
    n_hulls: int = 2
    kind: str = ""

    def __post_init__(self) -> None:
        if self.area_m2.shape != (self.x_m.size, self.z_m.size) or self.z_m.size < 2:
            raise ValueError(f"area_m2 has shape {self.area_m2.shape}, the grid is ({self.x_m.size}, {self.z_m.size})")
        if np.any(np.diff(self.area_m2, axis=1) < -1e-12 * max(1.0, float(np.max(self.area_m2)))):
            raise ValueError("a section's area decreases with the level: the breadth is negative somewhere")

    @property
    def dz_m(self) -> float:
        return float(self.z_m[1] - self.z_m[0])

    @property
    def breadth_m(self) -> np.ndarray:
        """(n_x, n_z − 1) waterline breadth in each cell between levels [m]."""
        return np.diff(self.area_m2, axis=1) / self.dz_m

    @property
    def keel_z_m(self) -> np.ndarray:
        """(n_x,) keel level of each station [m]: the bottom of its lowest cell of positive breadth."""
        wet = self.breadth_m > 1e-9 * max(float(np.max(self.breadth_m)), 1e-300)
        return self.z_m[np.where(wet.any(axis=1), wet.argmax(axis=1), self.z_m.size - 1)]

    @property
    def moment_m3(self) -> np.ndarray:
        """(n_x, n_z) first moment ∫ z dA of each section below each level [m³] (cell-constant breadth)."""
        z = self.z_m
        cells = self.breadth_m * 0.5 * (z[1:] ** 2 - z[:-1] ** 2)
        return np.concatenate([np.zeros((self.x_m.size, 1)), np.cumsum(cells, axis=1)], axis=1)

    @property
    def integral_m3(self) -> np.ndarray:
        """(n_x, n_z) ∫ area dz from the lowest level up to each level [m³]."""
        a = self.area_m2
        cells = 0.5 * (a[:, 1:] + a[:, :-1]) * self.dz_m
        return np.concatenate([np.zeros((self.x_m.size, 1)), np.cumsum(cells, axis=1)], axis=1)

    @property
    def x_aft_m(self) -> float:
        return float(self.x_m[0] - 0.5 * self.slice_m)

    @property
    def x_fwd_m(self) -> float:
        return float(self.x_m[-1] + 0.5 * self.slice_m)

    def packed(self) -> np.ndarray:
        """The flat parameter block of the nonlinear restoring kernel (docs/model.md).

        ``[n_x, n_z, z0, dz, n_hulls · slice, x (n_x), area (n_x n_z), moment (n_x n_z)]``.
        """
        return np.concatenate([[self.x_m.size, self.z_m.size, self.z_m[0], self.dz_m, self.n_hulls * self.slice_m],
                               self.x_m, self.area_m2.ravel(), self.moment_m3.ravel()])


def _cell_values(table: SectionTable, level_m: np.ndarray):
    """Area, first moment, integral and breadth of each station's section below ``level_m`` (n_x,)."""
    z0, dz, n_z = table.z_m[0], table.dz_m, table.z_m.size
    rows = np.arange(table.x_m.size)
    u = (np.asarray(level_m, dtype=float) - z0) / dz
    j = np.clip(np.floor(u).astype(int), 0, n_z - 2)
    t = np.clip(u - j, 0.0, 1.0) * dz               # height into the cell, clipped to the hull
    above = np.maximum(u - (n_z - 1), 0.0) * dz     # how far the water stands over the top
    cell = table.breadth_m[rows, j]
    zj = table.z_m[j]
    area = table.area_m2[rows, j] + cell * t
    moment = table.moment_m3[rows, j] + cell * 0.5 * ((zj + t) ** 2 - zj ** 2)
    integral = table.integral_m3[rows, j] + table.area_m2[rows, j] * t + 0.5 * cell * t * t
    dry = u <= 0.0
    area, moment, integral = (np.where(dry, 0.0, a) for a in (area, moment, integral))
    # the breadth at the water: none below the keel or over the top
    b = np.where(dry | (u >= n_z - 1), 0.0, cell)
    return area, moment, integral + table.area_m2[:, -1] * above, b


def restoring(table: SectionTable, heave_m: float, trim_rad: float, zeta_m=0.0, rho: float = 1025.0,
              g: float = 9.81) -> tuple[float, float, float]:
    """Buoyancy force [N], its pitch moment [N m] and their potential [J] at heave and trim from the design waterline.

    ``zeta_m`` is the water's elevation at each station (a scalar for calm water, or
    the incident wave: the hydrostatic and Froude–Krylov pressure under the wave
    surface). Force and moment are ``−∂U/∂z3`` and ``−∂U/∂z5`` of

        U = ρ g n_h Δx Σ_i [G_i(w_i) + ½ z5² Q_i(w_i)],  w_i = ζ_i − z3 + x_i z5,

    with G the integral of the area over the level and Q its first moment; the z5²
    term is the shift of the buoyancy when the sections tilt (the V z_B part of C55).
    """
    x = table.x_m
    level = np.asarray(zeta_m, dtype=float) - heave_m + x * trim_rad
    area, moment, integral, b = _cell_values(table, level)
    scale = rho * g * table.n_hulls * table.slice_m
    half_t2 = 0.5 * trim_rad * trim_rad
    force = scale * float(np.sum(area + half_t2 * level * b))
    pitch = -scale * float(np.sum(x * area + trim_rad * moment + half_t2 * x * level * b))
    potential = scale * float(np.sum(integral + half_t2 * moment))
    return force, pitch, potential


def hydrostatics(table: SectionTable, heave_m: float, trim_rad: float, rho: float = 1025.0,
                 g: float = 9.81) -> dict[str, float | np.ndarray]:
    """Displaced volume, waterplane and stiffness of all hulls at a heave and trim, in calm water.

    Returns
    -------
    dict
        ``displaced_volume`` [m³], ``waterplane_area`` [m²], ``waterplane_x_moment``
        ∫x dA [m³], ``waterplane_x2_moment`` ∫x² dA [m⁴], ``volume_z_moment`` V z_B
        [m⁴] and ``stiffness`` (2×2, heave and pitch: C33 = ρ g A, C35 = C53 = −ρ g ∫x dA,
        C55 = ρ g (∫x² dA + V z_B), the linearisation at small trim, as
        :func:`ses_sim.hydro.hydrostatics.hull_hydrostatics` gives for a mesh).
    """
    x = table.x_m
    area, moment, _, b = _cell_values(table, -heave_m + x * trim_rad)
    n_dx = table.n_hulls * table.slice_m
    out = {"displaced_volume": n_dx * float(np.sum(area)), "waterplane_area": n_dx * float(np.sum(b)),
           "waterplane_x_moment": n_dx * float(np.sum(x * b)), "waterplane_x2_moment": n_dx * float(np.sum(x * x * b)),
           "volume_z_moment": n_dx * float(np.sum(moment))}
    a, mx, mxx, vzb = (out[k] for k in ("waterplane_area", "waterplane_x_moment", "waterplane_x2_moment",
                                         "volume_z_moment"))
    out["stiffness"] = rho * g * np.array([[a, -mx], [-mx, mxx + vzb]])
    return out


def waterline_breadth(table: SectionTable, heave_m: float, trim_rad: float, zeta_m=0.0) -> np.ndarray:
    """(n_x,) breadth [m] of one hull's section at the water level at each station (zero out of the water)."""
    return _cell_values(table, np.asarray(zeta_m, dtype=float) - heave_m + table.x_m * trim_rad)[3]


def froude_krylov_long_wave(table: SectionTable, heave_m: float, trim_rad: float, wavenumber: np.ndarray,
                            rho: float = 1025.0, g: float = 9.81) -> np.ndarray:
    """The linear part of the restoring's wave force per unit amplitude, (n, 2) complex (heave, pitch).

    What :func:`restoring` adds, to first order in the wave, for an elevation
    ``Re{e^{i(ω_e t + k x)}}`` (the wave table's convention, docs/model.md Waves):
    ``ρ g Σ B_i e^{i k x_i}`` and ``−ρ g Σ x_i B_i e^{i k x_i}``. The nonlinear
    restoring takes this part of the BEM excitation over, so the excitation keeps
    only the rest (diffraction, and the pressure's decay with depth).
    """
    x = table.x_m
    b = waterline_breadth(table, heave_m, trim_rad)
    phasor = np.exp(1j * np.outer(np.asarray(wavenumber, dtype=float), x)) * (b * rho * g * table.n_hulls
                                                                             * table.slice_m)
    return np.column_stack([phasor.sum(axis=1), -(phasor * x).sum(axis=1)])


# --- the hull kinds -----------------------------------------------------------------
def _stations(x_aft_m: float, length_m: float, n_stations: int) -> tuple[np.ndarray, float]:
    dx = length_m / n_stations
    return x_aft_m + dx * (np.arange(n_stations) + 0.5), dx


def _levels(z_bottom_m: float, z_top_m: float, dz_max_m: float) -> np.ndarray:
    n = max(1, int(np.ceil((z_top_m - z_bottom_m) / dz_max_m - 1e-9)))
    return np.linspace(z_bottom_m, z_top_m, n + 1)


def box_table(length_m: float, beam_m: float, draft_m: float, x_aft_m: float, top_m: float,
              n_stations: int = 40, n_hulls: int = 2) -> SectionTable:
    """A box side hull from its keel (``−draft_m``) to ``top_m``: two levels represent it exactly."""
    x, dx = _stations(x_aft_m, length_m, n_stations)
    z = np.array([-draft_m, top_m])
    area = np.outer(np.ones(n_stations), [0.0, beam_m * (top_m + draft_m)])
    return SectionTable(x, dx, z, area, n_hulls, "box")


def wigley_half_breadth(x_m: np.ndarray, z_m: np.ndarray, length_m: float, beam_m: float,
                        draft_m: float) -> np.ndarray:
    """Half-breadth of the Wigley hull in hull axes [m], x from its midship.

    ``y(x, z) = (B/2) (1 - (2x/L)^2) (1 - (z/T)^2)`` for ``|x| <= L/2`` and
    ``-T <= z <= 0`` (the classic parabolic Wigley form, with no ``z^2 x^2``
    correction terms), continued wall-sided above the waterline:
    ``y(x, z > 0) = y(x, 0)``. That continuation is smooth (``∂y/∂z = 0`` at
    ``z = 0``). Zero outside the hull. Integrals: displaced volume (4/9) L B T,
    waterplane area (2/3) L B, ∫x² dA = B L³/30, centre of buoyancy at z = -3T/8.
    """
    xi = 2.0 * np.asarray(x_m, dtype=float) / length_m
    zeta = np.minimum(np.asarray(z_m, dtype=float), 0.0) / draft_m
    inside = (np.abs(xi) <= 1.0) & (zeta >= -1.0)
    return np.where(inside, beam_m / 2 * (1.0 - xi**2) * (1.0 - zeta**2), 0.0)


def wigley_table(length_m: float, beam_m: float, draft_m: float, x_aft_m: float, top_m: float,
                 n_stations: int = 40, dz_m: float | None = None, n_hulls: int = 2) -> SectionTable:
    """A Wigley side hull (:func:`wigley_half_breadth`) up to ``top_m``; areas exact at the levels."""
    x, dx = _stations(x_aft_m, length_m, n_stations)
    z = _levels(-draft_m, top_m, draft_m / 20 if dz_m is None else dz_m)
    shape = 1.0 - (2.0 * (x - (x_aft_m + 0.5 * length_m)) / length_m) ** 2
    below = np.minimum(z, 0.0)
    # ∫_{-T}^{z} B (1 - (z'/T)²) dz', continued wall-sided above the waterline
    profile = beam_m * (below - below**3 / (3 * draft_m**2) + 2 * draft_m / 3 + np.maximum(z, 0.0))
    return SectionTable(x, dx, z, np.outer(shape, profile), n_hulls, "wigley")


def sections_table(x_m, z_m, half_breadth_m, n_stations: int = 40, dz_m: float | None = None,
                   n_hulls: int = 2) -> SectionTable:
    """An offset table: half-breadths [m] at stations ``x_m`` (vessel axes) and waterlines ``z_m`` (hull axes).

    The breadth is taken linear between waterlines and between stations (the
    hull ends at the first and last station); the areas at the levels are exact for
    that surface.
    """
    xs, zs, y = (np.asarray(a, dtype=float) for a in (x_m, z_m, half_breadth_m))
    x, dx = _stations(xs[0], xs[-1] - xs[0], n_stations)
    y_at = np.stack([np.interp(x, xs, y[:, k]) for k in range(zs.size)], axis=1)   # (n_x, n_wl)
    z = _levels(zs[0], zs[-1], (zs[-1] - zs[0]) / 40 if dz_m is None else dz_m)
    # trapezoid on the union of waterlines and levels: exact for a breadth linear between waterlines
    grid = np.union1d(zs, z)
    breadth = 2.0 * np.stack([np.interp(grid, zs, row) for row in y_at])
    cumulative = np.concatenate([np.zeros((x.size, 1)),
                                 np.cumsum(0.5 * (breadth[:, 1:] + breadth[:, :-1]) * np.diff(grid), axis=1)], axis=1)
    area = np.stack([np.interp(z, grid, row) for row in cumulative])
    return SectionTable(x, dx, z, area, n_hulls, "sections")


# --- closed meshes ------------------------------------------------------------------
def triangles_of(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(n, 3) vertex indices of the triangles of a mesh of triangles and quads (a quad -> two)."""
    faces = np.asarray(faces)
    if faces.shape[1] == 3:
        return faces
    tri = np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]])
    # a triangle stored as a quad repeats a vertex: drop the degenerate half
    return tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])]


def check_closed_mesh(vertices: np.ndarray, triangles: np.ndarray, source: str) -> None:
    """Raise ValueError (one line) unless the mesh is closed and its normals point outward."""
    if triangles.size == 0:
        raise ValueError(f"{source}: the mesh has no faces")
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    directed, counts = np.unique(edges, axis=0, return_counts=True)
    undirected, u_counts = np.unique(np.sort(edges, axis=1), axis=0, return_counts=True)
    open_edges = int(np.sum(u_counts == 1))
    if open_edges or np.any(u_counts > 2):
        raise ValueError(f"{source}: the mesh is not closed ({open_edges} edges belong to one face only, "
                         f"{int(np.sum(u_counts > 2))} to more than two): give the whole hull surface, deck and "
                         "transom included, as one watertight mesh")
    if np.any(counts > 1):
        raise ValueError(f"{source}: the faces are not consistently oriented ({int(np.sum(counts > 1))} edges run "
                         "the same way in both their faces): orient every face with its normal outward")
    v = vertices[triangles]
    volume = float(np.sum(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])))) / 6.0
    if volume <= 0.0:
        raise ValueError(f"{source}: the normals point into the hull (enclosed volume {volume:.4g} m3): flip the "
                         "faces' orientation")


def mesh_table(vertices: np.ndarray, faces: np.ndarray, n_stations: int = 40, dz_m: float | None = None,
               n_hulls: int = 2, source: str = "mesh") -> SectionTable:
    """A closed, outward-oriented mesh of one side hull, cut into sections.

    Each station's section is the intersection of the mesh with the plane x = const;
    its area below a level is ``∮ y dz`` over the cut's segments below it (Green's
    theorem; the closing line along the level adds nothing), with the segments
    oriented by the faces' outward normals.
    """
    vertices = np.asarray(vertices, dtype=float)
    tri = triangles_of(vertices, faces)
    check_closed_mesh(vertices, tri, source)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    x, dx = _stations(lo[0], hi[0] - lo[0], n_stations)
    z = _levels(lo[2], hi[2], (hi[2] - lo[2]) / 40 if dz_m is None else dz_m)
    v = vertices[tri]                                   # (n_tri, 3, 3)
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    area = np.zeros((x.size, z.size))
    for i, xc in enumerate(x):
        side = v[:, :, 0] >= xc
        cut = side.any(axis=1) & ~side.all(axis=1)
        p = cut_segments(v[cut], side[cut], xc)        # (n_cut, 2 points, (y, z))
        tangent = np.stack([-normal[cut, 2], normal[cut, 1]], axis=1)
        flip = np.einsum("ij,ij->i", p[:, 1] - p[:, 0], tangent) < 0.0
        p[flip] = p[flip][:, ::-1]
        area[i] = _area_below(p, z)
    return SectionTable(x, dx, z, np.maximum.accumulate(np.maximum(area, 0.0), axis=1), n_hulls, "mesh")


def cut_segments(v: np.ndarray, side: np.ndarray, xc: float) -> np.ndarray:
    """The end points where a plane cuts each triangle ``v`` (n, 3, 3), in the two coordinates after the first.

    ``side`` (n, 3) says which vertices lie at or past the plane ``v[..., 0] = xc``; exactly two
    edges of each triangle cross it.
    """
    points = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        crosses = side[:, a] != side[:, b]
        s = (xc - v[:, a, 0]) / np.where(crosses, v[:, b, 0] - v[:, a, 0], 1.0)
        points.append((crosses, v[:, a, 1:] + s[:, None] * (v[:, b, 1:] - v[:, a, 1:])))
    out = np.empty((v.shape[0], 2, 2))
    filled = np.zeros(v.shape[0], dtype=int)
    for crosses, pt in points:
        k = np.nonzero(crosses)[0]
        out[k, filled[k]] = pt[k]
        filled[k] += 1
    return out


def _area_below(p: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """Σ ∫ y dz over the oriented segments ``p`` clipped to z ≤ each level."""
    (y0, z0), (y1, z1) = p[:, 0].T, p[:, 1].T
    out = np.empty(levels.size)
    dz = z1 - z0
    for j, h in enumerate(levels):
        za, zb = np.minimum(z0, h), np.minimum(z1, h)
        # y on the clipped part, at its end points (linear in z along the segment)
        slope = np.divide(y1 - y0, dz, out=np.zeros_like(dz), where=np.abs(dz) > 1e-15)
        ya, yb = y0 + slope * (za - z0), y0 + slope * (zb - z0)
        out[j] = float(np.sum(0.5 * (ya + yb) * (zb - za)))
    return out
