"""The replay's 3-D scene of a ship: its hull, wet deck and seal outlines, posed at the equilibrium.

Points are [m]: vessel config coordinates (z above the design waterline) posed into the
hull frame, which is the world frame of the recording at zero motion (docs/model.md,
Logs; :mod:`ses_sim.replay` for the recording's layout).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import Vessel
from .hull_geometry import hull_extent, section_table
from .hydro.geometry import SectionTable
from .log_channels import FINGER_POINTS, SealGeometry

FINGER_STATIONS = 9  #: finger lines drawn across the cushion beam
BAG_STATIONS = 3  #: bag outlines drawn across the cushion beam
WAVE_GRID_SPACING_M = 1.0
DECK_THICKNESS_M = 0.3  # display only: the config has the wet-deck height, not a structure

_HULL_RGBA = (205, 205, 215, 255)
_DECK_RGBA = (150, 160, 175, 255)


def rotate_y(points: np.ndarray, angle_rad: np.ndarray | float) -> np.ndarray:
    """Right-handed rotation about +y: ``(x, 0, 0)`` goes to ``z = −x sin(angle)``.

    ``points`` (..., 3); a 1-D ``angle_rad`` of length n rotates ``points`` (n, 3)
    row by row.
    """
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    return np.stack([c * x + s * z, y, -s * x + c * z], axis=-1)


def _kept(rows: np.ndarray, tol: float) -> np.ndarray:
    """Mask of the rows to draw: both ends, and every row that differs from a neighbour.

    A row equal to both its neighbours (within ``tol``) lies on the straight piece
    joining them and adds nothing to the picture (a box's or a wall side's stations).
    """
    keep = np.ones(rows.shape[0], dtype=bool)
    same = np.all(np.abs(np.diff(rows, axis=0)) <= tol, axis=tuple(range(1, rows.ndim)))
    keep[1:-1] = ~(same[:-1] & same[1:])
    return keep


def _quad_grid(m: int, n: int) -> np.ndarray:
    """Triangles (2 (m − 1)(n − 1), 3) of an m × n grid of vertices numbered row by row."""
    idx = np.arange(m * n).reshape(m, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def lofted(x: np.ndarray, z: np.ndarray, half: np.ndarray, y_centre: float = 0.0
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed mesh of sections symmetric about ``y = y_centre``, joined station to station.

    ``half`` (n_x, n_z) is the half-breadth [m] at stations ``x`` (n_x,) and levels ``z``
    (n_z,); each section's outline runs through ``(y_centre ± half, z)`` level by level.
    The two sides, the bottom (level ``z[0]``), the deck (``z[-1]``) and the two end caps
    have their own vertices, so that the creases between them shade sharp (a box is 6
    flat quads, 24 vertices); within a face the normals are the area-weighted mean of
    its triangles', so that a curved side shades smooth.

    Returns vertices (n, 3) [m], outward unit normals (n, 3) and triangles (m, 3),
    counter-clockwise seen from outside.
    """
    tol = 1e-12 * max(1.0, float(np.max(half)))
    keep = _kept(half, tol)
    x, half = x[keep], half[keep]
    keep = _kept(half.T, tol)
    z, half = z[keep], half[:, keep]
    xx, zz = np.broadcast_arrays(x[:, None], z[None, :])
    port = np.stack([xx, y_centre + half, zz], axis=-1)        # (n_x, n_z, 3)
    starboard = np.stack([xx, y_centre - half, zz], axis=-1)
    faces = [(port, (0, 1, 0)), (starboard, (0, -1, 0)),
             (np.stack([starboard[:, 0], port[:, 0]], axis=1), (0, 0, -1)),
             (np.stack([starboard[:, -1], port[:, -1]], axis=1), (0, 0, 1)),
             (np.stack([starboard[0], port[0]], axis=1), (-1, 0, 0)),
             (np.stack([starboard[-1], port[-1]], axis=1), (1, 0, 0))]
    vertices, normals, triangles, offset = [], [], [], 0
    for grid, outward in faces:
        outward = np.asarray(outward, dtype=float)
        v = grid.reshape(-1, 3)
        t = _quad_grid(*grid.shape[:2])
        cross = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        if np.sum(cross @ outward) < 0.0:
            t, cross = t[:, [0, 2, 1]], -cross
        area = np.linalg.norm(cross, axis=1)
        # a section that narrows to nothing (a fine end, a keel above the lowest level) gives empty triangles
        wide = area > 1e-12 * max(1.0, float(area.max(initial=0.0)))
        t, cross = t[wide], cross[wide]
        n = np.zeros_like(v)
        for k in range(3):
            np.add.at(n, t[:, k], cross)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(length > 0.0, n / np.where(length > 0.0, length, 1.0), outward)
        vertices.append(v)
        normals.append(n)
        triangles.append(t + offset)
        offset += v.shape[0]
    return np.concatenate(vertices), np.concatenate(normals), np.concatenate(triangles).astype(np.uint32)


def hull_outline(table: SectionTable, z_top_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The drawn outline of a side hull's sections: stations x, levels z, half-breadths (n_x, n_z) [m].

    At every level of ``table`` the half-breadth is half the mean of the table's
    breadths in the cells above and below it (the one cell at the keel and the top),
    so that a box is its box and a curved section is drawn to within its level
    spacing. The stations are the table's, with the end stations' sections repeated at
    the hull's ends (the half slice the midpoint rule gives them), and the top level
    is raised to ``z_top_m`` where the hull is lower (the top cell continued
    wall-sided), so that the hull meets the top of the drawn wet deck.
    """
    half_cells = 0.5 * table.breadth_m
    levels = np.concatenate([half_cells[:, :1], 0.5 * (half_cells[:, 1:] + half_cells[:, :-1]),
                             half_cells[:, -1:]], axis=1)
    x = np.concatenate([[table.x_aft_m], table.x_m, [table.x_fwd_m]])
    z = np.array(table.z_m, dtype=float)
    z[-1] = max(z[-1], z_top_m)
    return x, z, np.concatenate([levels[:1], levels, levels[-1:]])


def _posed(points: np.ndarray, heave_eq_m: float, trim_eq_rad: float) -> np.ndarray:
    """Points (..., 3) of the vessel config (z above the design waterline) in the hull frame.

    The equilibrium pose: rotated by the trim about +y, raised by the heave.
    """
    return rotate_y(np.asarray(points, dtype=float), trim_eq_rad) + (0.0, 0.0, heave_eq_m)


@dataclass(frozen=True)
class SceneGeometry:
    """The craft's drawn geometry in the hull frame, and the water grid.

    Built by :meth:`from_vessel`. Points are [m] in the hull frame, which is the
    world frame at zero motion; the equilibrium sinkage and trim are applied.
    """

    meshes: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, int, int, int]]]
    seals: SealGeometry  #: the seal outlines, in vessel config coordinates
    finger_y: np.ndarray  #: (FINGER_STATIONS,) y of the drawn finger lines
    bag_y: np.ndarray  #: (BAG_STATIONS,) y of the drawn bag outlines
    heave_eq_m: float  #: equilibrium rise of the origin above the design waterline
    trim_eq_rad: float  #: equilibrium trim, bow down positive
    bow_edge: np.ndarray  #: (3,) a finger tip at rest on the centreplane
    stern_edge: np.ndarray  #: (3,) the bag's lower edge at rest on the centreplane
    water_x: np.ndarray  #: (n_grid,) body x of the wave surface grid
    water_half_width: float  #: half the width of the drawn water strip
    x_seals: tuple[float, float, float]  #: body x of wave_stern_seal, wave_cg, wave_bow_seal

    @classmethod
    def from_vessel(cls, vessel: Vessel, heave_eq_m: float = 0.0, trim_eq_rad: float = 0.0
                    ) -> SceneGeometry:
        """Geometry of ``vessel`` at the equilibrium pose.

        Parameters
        ----------
        vessel : Vessel
            The craft; heights are above the design waterline.
        heave_eq_m : float
            Equilibrium rise of the origin above the design waterline [m].
        trim_eq_rad : float
            Equilibrium trim, bow down positive [rad].
        """
        h, c, e = vessel.hull, vessel.cushion, hull_extent(vessel)

        def pose(p: np.ndarray) -> np.ndarray:
            return _posed(p, heave_eq_m, trim_eq_rad)

        z_top = c.wet_deck_height_m + DECK_THICKNESS_M
        x, z, half = hull_outline(section_table(vessel), z_top)
        meshes = {}
        for name, side in (("demihull_port", 1.0), ("demihull_starboard", -1.0)):
            v, n, t = lofted(x, z, half, side * 0.5 * h.spacing_m)
            meshes[name] = (pose(v), rotate_y(n, trim_eq_rad), t, _HULL_RGBA)
        # the deck spans between the hulls' inner sides at its underside, station by station
        inner = 0.5 * h.spacing_m - np.array([np.interp(c.wet_deck_height_m, z, row) for row in half])
        deck = np.repeat(np.maximum(inner, 0.0)[:, None], 2, axis=1)
        v, n, t = lofted(x, np.array([c.wet_deck_height_m, z_top]), deck)
        meshes["wet_deck"] = (pose(v), rotate_y(n, trim_eq_rad), t, _DECK_RGBA)

        seals = SealGeometry.from_vessel(vessel)
        margin = 0.1 * e.length_m
        n_grid = int(math.ceil((e.length_m + 2 * margin) / WAVE_GRID_SPACING_M)) + 1
        return cls(
            meshes=meshes,
            seals=seals,
            finger_y=np.linspace(-0.5 * c.beam_m, 0.5 * c.beam_m, FINGER_STATIONS),
            bag_y=np.linspace(-0.5 * c.beam_m, 0.5 * c.beam_m, BAG_STATIONS),
            heave_eq_m=float(heave_eq_m),
            trim_eq_rad=float(trim_eq_rad),
            bow_edge=pose([seals.x_finger_edge, 0.0, seals.z_finger_edge]),
            stern_edge=pose([seals.x_bag_edge, 0.0, seals.z_bag_edge]),
            water_x=np.linspace(e.x_aft_m - margin, e.x_fwd_m + margin, n_grid),
            water_half_width=0.5 * h.spacing_m + e.beam_m + margin,
            x_seals=(c.x_aft_m, 0.0, c.x_fwd_m),
        )

    def seal_strips(self, bow_immersion: np.ndarray, bag_contact: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """The seal outlines of :meth:`SealGeometry.points` across the beam, hull frame.

        Parameters
        ----------
        bow_immersion, bag_contact : numpy.ndarray
            (n,) logged ``bow_immersion`` and ``bag_contact_length`` [m].

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            One line strip per frame for the fingers, (n, FINGER_POINTS · FINGER_STATIONS, 3), and
            for the bag, (n, BAG_POINTS · BAG_STATIONS, 3) [m]: the outline at each station,
            every other one traversed backwards, so that the strip also draws the
            lines across the beam joining the finger tips and the attachments.
        """
        xz = self.seals.points(bow_immersion, bag_contact)
        xz = xz.reshape(xz.shape[0], -1, 2)
        return (self._across(xz[:, :FINGER_POINTS], self.finger_y),
                self._across(xz[:, FINGER_POINTS:], self.bag_y))

    def _across(self, xz: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """(n, k, 2) outlines x, z at every y of ``ys``, as (n, len(ys) · k, 3) posed points."""
        n, k, _ = xz.shape
        points = np.empty((n, ys.size, k, 3))
        points[..., 0] = xz[:, None, :, 0]
        points[..., 1] = ys[None, :, None]
        points[..., 2] = xz[:, None, :, 1]
        points[:, 1::2] = points[:, 1::2, ::-1].copy()
        return _posed(points.reshape(n, ys.size * k, 3), self.heave_eq_m, self.trim_eq_rad)
