"""Rerun replay of a run: the hull moving over the waves, and the channels by subsystem.

``ses-sim replay RUN.mcap`` turns a run log (:func:`ses_sim.mcap_log.read_log`) into a
Rerun recording and opens it in the viewer, saves it as an ``.rrd`` or serves it;
``ses-sim run --rerun`` sends the same recording while the run goes
(:class:`LiveRerun`). Rerun's own MCAP importer shows the log's
``Float64MultiArray`` messages as unnamed series; this module gives every channel
its name and unit and adds the 3-D scene (docs/model.md, Logs).

Recording layout (timeline ``sim_time``, a duration [s] from the run start):

* ``world`` — right-handed, z up; x forward, y to port. It is the body frame of
  docs/model.md (Conventions) at rest: it moves with the craft at the run speed, its origin is at
  the CG's longitudinal position on the outer calm waterline of the equilibrium.
* ``world/hull`` — ``Transform3D`` of the motions: translation ``(0, 0, η3)`` and a
  rotation ``η5`` about +y (right-handed, so positive pitch is bow down and a hull
  point at x moves up by ``η3 − x sin η5``).
* ``world/hull/demihull_port``, ``world/hull/demihull_starboard``,
  ``world/hull/wet_deck`` — static meshes in the hull frame; the equilibrium
  sinkage and trim are built into their vertices, so that zero motion is the
  equilibrium pose. Each side hull is drawn in its own shape, whatever its kind,
  from its section table (:func:`ses_sim.hull_geometry.section_table`, the table
  its buoyancy is computed from; :func:`hull_outline`): every station's outline,
  port and starboard of the hull's centreplane at ``±spacing/2``, joined station to
  station, with end caps, keel and deck (a box hull is its box). The wet deck spans
  between the hulls' inner sides at its underside, station by station; its
  thickness is for display only.
* ``world/hull/bow_seal``, ``world/hull/bag`` — the seal outlines of the log's
  ``seal_shape`` group, per scene frame: :meth:`ses_sim.log_channels.SealGeometry.points`
  of the logged ``bow_immersion`` and ``bag_contact_length`` (the function the log
  writer uses, so the drawn outline is the logged one, at the scene rate instead of
  10 Hz), repeated across the cushion beam and given the same equilibrium pose as
  the meshes. The finger line runs from the wet deck to the water and, where the
  fingers are immersed, aft along it; one strip joins the lines across the beam at
  their tips and at the wet deck. The bag hangs from the wet deck at the aft cushion
  edge, lies on the water over its contact length and rises to the transom.
* ``world/water`` — the incident wave surface along the hulls, a ``Mesh3D`` strip
  across the craft (long-crested head seas do not vary across it).
* ``world/bow_gap``, ``world/stern_gap`` — the logged leakage gaps, as vertical
  segments from the seal edges down by ``gap_bow`` / ``gap_stern``.
* ``plots/<subsystem>/<channel>`` — ``Scalars``, named ``"<channel> [<unit>]"``. The
  subsystem is the log's own, ``ds[channel].attrs["subsystem"]`` (the ``subsystems``
  channel metadata, the panel each subsystem declares for its channel); the panels
  are titled and ordered by :data:`ses_sim.log_channels.PANEL_TITLES`, a panel not
  in it (one a subsystem adds) gets its own name, a channel in none goes to ``other``.

The wave surface is rebuilt exactly: the log's ``sea`` record holds every wave
component (:func:`ses_sim.waves.sea_record`), evaluated on a grid along the hulls
with the ramp of the ``run`` record. The rebuilt surface is checked against the
logged ``wave_stern_seal`` / ``wave_cg`` / ``wave_bow_seal``. If it does not match
(with a ``RuntimeWarning``), or the log has no components, the water is drawn as the
piecewise-linear line through those three logged elevations instead.

Per-sample data goes with ``send_columns`` (one call per entity, never one
``log`` per sample): a one-hour 100 Hz log (41 channels, 400 wave components)
becomes a 340 MB ``.rrd`` in about 2.5-3 s on a 2-core machine, reading the MCAP
included.
The 3-D scene is sent at the log rate up to ``max_scene_frames`` frames, and at
every n-th sample beyond (a one-hour 100 Hz log: 10 Hz), because the wave surface
costs ``n_frames × n_grid × n_components`` and the viewer needs no more for a
picture; the plots always get every sample.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time as _time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal, Mapping

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import xarray as xr

from . import waves
from .config import Vessel, vessel_from_toml
from .equilibrium import Equilibrium
from .hull_geometry import hull_extent, section_table
from .hydro.geometry import SectionTable
from .log_channels import FINGER_POINTS, PANEL_TITLES, SCALARS, SealGeometry, hull_pose
from .mcap_log import read_log

__all__ = [
    "APPLICATION_ID",
    "TIMELINE",
    "LiveRerun",
    "build_recording",
    "default_blueprint",
    "default_mode",
    "replay",
    "replay_to_rrd",
]

APPLICATION_ID = "ses-sim"
TIMELINE = "sim_time"

# A channel without a panel (no attrs["subsystem"]) is plotted here, so that
# nothing logged is hidden.
OTHER = "other"

MAX_SCENE_FRAMES = 36_000
FINGER_STATIONS = 9  #: finger lines drawn across the cushion beam
BAG_STATIONS = 3  #: bag outlines drawn across the cushion beam
WAVE_GRID_SPACING_M = 1.0
DECK_THICKNESS_M = 0.3  # display only: the config has the wet-deck height, not a structure
_WAVE_CHECK_TOL_M = 1e-6

_HULL_RGBA = (205, 205, 215, 255)
_DECK_RGBA = (150, 160, 175, 255)
_WATER_RGBA = (40, 110, 190, 255)
_BAG_RGB = (240, 140, 30)
_FINGER_RGB = (250, 200, 40)
_GAP_RGB = (230, 30, 30)


# ------------------------------------------------------------------------ geometry

def _rotate_y(points: np.ndarray, angle_rad: np.ndarray | float) -> np.ndarray:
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


def _lofted(x: np.ndarray, z: np.ndarray, half: np.ndarray, y_centre: float = 0.0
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
    return _rotate_y(np.asarray(points, dtype=float), trim_eq_rad) + (0.0, 0.0, heave_eq_m)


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
            v, n, t = _lofted(x, z, half, side * 0.5 * h.spacing_m)
            meshes[name] = (pose(v), _rotate_y(n, trim_eq_rad), t, _HULL_RGBA)
        # the deck spans between the hulls' inner sides at its underside, station by station
        inner = 0.5 * h.spacing_m - np.array([np.interp(c.wet_deck_height_m, z, row) for row in half])
        deck = np.repeat(np.maximum(inner, 0.0)[:, None], 2, axis=1)
        v, n, t = _lofted(x, np.array([c.wet_deck_height_m, z_top]), deck)
        meshes["wet_deck"] = (pose(v), _rotate_y(n, trim_eq_rad), t, _DECK_RGBA)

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


# ------------------------------------------------------------------------ waves

@dataclass(frozen=True)
class WaterSurface:
    """How the wave surface is drawn: rebuilt sea components, or the logged points.

    Attributes
    ----------
    x_logged : tuple of float
        Body x [m] of the logged wave_stern_seal, wave_cg and wave_bow_seal.
    sea : WaveComponents or None
        The run's sea; None draws the piecewise-linear line through the three logged
        elevations (constant beyond the seals).
    speed_m_s : float
        Forward speed [m/s] (encounter frequencies).
    ramp_s : float
        Start-up ramp of the run [s].
    """

    x_logged: tuple[float, float, float]
    sea: waves.WaveComponents | None = None
    speed_m_s: float = 0.0
    ramp_s: float = 0.0

    def elevations(self, x_m: np.ndarray, t_s: np.ndarray, logged: np.ndarray) -> np.ndarray:
        """ζ [m] at body x ``x_m`` (g,) and times ``t_s`` (n,), shape (n, g).

        ``logged`` (n, 3) holds the logged elevations at ``x_logged`` [m].
        """
        if self.sea is None:
            return logged @ _hat_weights(np.asarray(self.x_logged), x_m).T
        return waves.elevation_grid(self.sea, x_m, t_s, self.speed_m_s, self.ramp_s)


def _hat_weights(nodes: np.ndarray, x_m: np.ndarray) -> np.ndarray:
    """(g, len(nodes)) weights of linear interpolation between increasing ``nodes``.

    Constant outside the nodes. One matrix then interpolates every frame in one
    product instead of an ``np.interp`` per frame.
    """
    x = np.clip(x_m, nodes[0], nodes[-1])
    j = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, nodes.size - 2)
    u = (x - nodes[j]) / (nodes[j + 1] - nodes[j])
    weights = np.zeros((x.size, nodes.size))
    weights[np.arange(x.size), j] = 1.0 - u
    weights[np.arange(x.size), j + 1] = u
    return weights


def _water(surface: WaterSurface, geometry: SceneGeometry, t_s: np.ndarray, logged: np.ndarray
           ) -> tuple[WaterSurface, np.ndarray]:
    """The wave surface on the water grid, (n, g) [m], and the surface drawn.

    A rebuilt sea is evaluated at the three logged points in the same product; if it
    does not reproduce them, the logged-points line is used instead (with a
    warning), and returned so that later blocks use it too.
    """
    if surface.sea is None:
        return surface, surface.elevations(geometry.water_x, t_s, logged)
    zeta = surface.elevations(np.concatenate([geometry.x_seals, geometry.water_x]), t_s, logged)
    error = float(np.max(np.abs(zeta[:, :3] - logged), initial=0.0))
    if error <= _WAVE_CHECK_TOL_M * (1.0 + float(np.max(np.abs(logged), initial=0.0))):
        return surface, zeta[:, 3:]
    warnings.warn(f"the rebuilt sea differs from the logged wave elevations by {error:.3g} m; "
                  "drawing the water through the three logged points instead",
                  RuntimeWarning, stacklevel=4)
    line = replace(surface, sea=None)
    return line, line.elevations(geometry.water_x, t_s, logged)


# ------------------------------------------------------------------------ sending

def _label(name: str, units: str, description: str) -> str:
    """Series name with unit, and the sign convention where it matters (pitch bow down +)."""
    sign = " (bow down +)" if "bow down positive" in description else ""
    return f"{name} [{units}]{sign}"


def _send_static(rec: rr.RecordingStream, geometry: SceneGeometry,
                 channels: list[tuple[str, str, str, str]]) -> None:
    """Everything that does not change in time: axes, meshes, styles, series names.

    ``channels`` holds (name, units, panel, description) of each plotted channel.
    """
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for name, (vertices, normals, triangles, rgba) in geometry.meshes.items():
        rec.log(f"world/hull/{name}", rr.Mesh3D(vertex_positions=vertices, vertex_normals=normals,
                                                triangle_indices=triangles, albedo_factor=rgba),
                static=True)
    rec.log("world/hull/bow_seal", rr.LineStrips3D.from_fields(colors=_FINGER_RGB, radii=0.03),
            static=True)
    rec.log("world/hull/bag", rr.LineStrips3D.from_fields(colors=_BAG_RGB, radii=0.04), static=True)
    # The water strip's triangles never change; only its vertices are sent per frame.
    g = geometry.water_x.size
    i = 2 * np.arange(g - 1)
    triangles = np.concatenate([np.column_stack([i, i + 1, i + 2]),
                                np.column_stack([i + 1, i + 3, i + 2])]).astype(np.uint32)
    rec.log("world/water", rr.Mesh3D.from_fields(triangle_indices=triangles, albedo_factor=_WATER_RGBA),
            static=True)
    for gap in ("bow_gap", "stern_gap"):
        rec.log(f"world/{gap}", rr.LineStrips3D.from_fields(colors=_GAP_RGB, radii=0.08), static=True)
    for name, units, subsystem, description in channels:
        rec.log(_plot_path(name, subsystem), rr.SeriesLines(names=_label(name, units, description)), static=True)


def _plot_path(name: str, subsystem: str) -> str:
    return f"plots/{subsystem}/{name}"


def _send_block(rec: rr.RecordingStream, geometry: SceneGeometry, surface: WaterSurface,
                t_s: np.ndarray, data: Mapping[str, np.ndarray], subsystems: Mapping[str, str],
                scene_stride: int) -> WaterSurface:
    """Send one block of samples: every channel as a plot, every n-th as the 3-D scene.

    Parameters
    ----------
    t_s : numpy.ndarray
        (n,) sim times [s].
    data : mapping of str to numpy.ndarray
        Channel name -> (n,) values; must hold heave, pitch, the three wave
        elevations, the two gaps, bow_immersion and bag_contact_length.
    subsystems : mapping of str to str
        Channel name -> subsystem (plot panel), for every channel of ``data``.
    scene_stride : int
        Send the 3-D scene at samples 0, stride, 2·stride, ... of this block.

    Returns
    -------
    WaterSurface
        The surface drawn: ``surface``, or the logged-points line if the rebuilt
        sea did not match the log (see :func:`_water`).
    """
    time = rr.TimeColumn(TIMELINE, duration=t_s)
    for name, values in data.items():
        rec.send_columns(_plot_path(name, subsystems[name]), indexes=[time],
                         columns=rr.Scalars.columns(scalars=values))

    k = slice(None, None, scene_stride)
    t = t_s[k]
    heave, pitch = np.asarray(data["heave"])[k], np.asarray(data["pitch"])[k]
    scene_time = rr.TimeColumn(TIMELINE, duration=t)
    n = t.size
    translation, quaternion = hull_pose(heave, pitch)  # the log's hull -> world transform
    rec.send_columns("world/hull", indexes=[scene_time],
                     columns=rr.Transform3D.columns(translation=translation, quaternion=quaternion))
    for entity, strips in zip(("world/hull/bow_seal", "world/hull/bag"),
                              geometry.seal_strips(np.asarray(data["bow_immersion"])[k],
                                                   np.asarray(data["bag_contact_length"])[k])):
        rec.send_columns(entity, indexes=[scene_time],
                         columns=rr.LineStrips3D.columns(strips=strips.astype(np.float32)))

    logged = np.column_stack([np.asarray(data[c])[k] for c in
                              ("wave_stern_seal", "wave_cg", "wave_bow_seal")])
    surface, zeta = _water(surface, geometry, t, logged)
    g = geometry.water_x.size
    vertices = np.empty((n, g, 2, 3), dtype=np.float32)
    vertices[..., 0] = geometry.water_x[None, :, None]
    vertices[..., 1] = (-geometry.water_half_width, geometry.water_half_width)
    vertices[..., 2] = zeta[:, :, None]
    rec.send_columns("world/water", indexes=[scene_time],
                     columns=rr.Mesh3D.columns(vertex_positions=vertices.reshape(-1, 3)
                                               ).partition(np.full(n, 2 * g)))

    # Seal edges in the world frame: rotate with the pitch, lift with the heave.
    for entity, edge, gap in (("world/bow_gap", geometry.bow_edge, "gap_bow"),
                              ("world/stern_gap", geometry.stern_edge, "gap_stern")):
        top = _rotate_y(np.broadcast_to(edge, (n, 3)), pitch) + translation
        strips = np.stack([top, top], axis=1)
        strips[:, 1, 2] -= np.asarray(data[gap])[k]
        rec.send_columns(entity, indexes=[scene_time], columns=rr.LineStrips3D.columns(strips=strips))
    return surface


# ------------------------------------------------------------------------ public API

def default_blueprint(subsystems: list[str] | None = None, titles: Mapping[str, str] | None = None) -> rrb.Blueprint:
    """The layout: the 3-D scene and the motions on the left, the other panels right.

    Parameters
    ----------
    subsystems : list of str, optional
        Panels to give a time-series view, in this order; all of
        :data:`ses_sim.log_channels.PANEL_TITLES` by default.
    titles : mapping, optional
        Titles of panels beyond :data:`ses_sim.log_channels.PANEL_TITLES`; a panel
        with none is titled by its name.

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    names = list(PANEL_TITLES) if subsystems is None else list(subsystems)
    all_titles = {**PANEL_TITLES, **(titles or {})}
    views = {s: rrb.TimeSeriesView(origin=f"plots/{s}", name=all_titles.get(s, s.replace("_", " ")))
             for s in names}
    scene = rrb.Spatial3DView(
        origin="world", name="hull over the waves (heave, pitch bow down +)",
        # Low, from astern and a little to port, looking forward along the cushion
        # (below the wet deck, which hides the bag from any eye above it): the
        # transoms and the inner faces of both hulls, the water in and beside the
        # tunnel, the bag's three outlines with the stern gap under them, and, at the
        # far end of the tunnel, the bow fingers. The eye stays inboard of the port
        # hull (y < 4 m): from outside it the hull hides part of the finger row.
        eye_controls=rrb.EyeControls3D(position=(-26.0, 2.5, 1.1), look_target=(0.0, -1.2, 0.45),
                                       eye_up=(0.0, 0.0, 1.0)),
    )
    return scene_beside_panels(scene, views, grid_columns=3)


def scene_beside_panels(scene: rrb.Spatial3DView, views: dict[str, rrb.TimeSeriesView],
                        grid_columns: int) -> rrb.Blueprint:
    """The 3-D scene with the ``motions`` view under it on the left, the other views in a grid on the right."""
    views = dict(views)
    left = [scene] + ([views.pop("motions")] if "motions" in views else [])
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*left, row_shares=[3, 2][: len(left)]),
            rrb.Grid(*views.values(), grid_columns=grid_columns),
            column_shares=[1, 1],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
    )


def _metadata(ds: xr.Dataset, name: str) -> dict[str, str]:
    """A metadata record of a log (a JSON object string in ``ds.attrs``), or {}."""
    try:
        value = json.loads(ds.attrs.get(name, "{}"))
    except (TypeError, json.JSONDecodeError):
        return {}
    return value if isinstance(value, dict) else {}


def _vessel_of(ds: xr.Dataset) -> Vessel:
    meta = _metadata(ds, "vessel")
    if "toml" not in meta:
        raise ValueError("the dataset has no vessel TOML in attrs['vessel']: pass the vessel")
    return vessel_from_toml(meta["toml"], source=f"the log's vessel record ({meta.get('name', '?')})")


def _plotted(ds: xr.Dataset) -> tuple[str, dict[str, str]]:
    """The time dimension of the per-sample channels, and channel -> subsystem of each.

    The per-sample channels share heave's time coordinate ("time" for the first group
    read); channels of other groups (other sample times) are not plotted. The
    panel is the log's ``attrs["subsystem"]``, else ``other``.
    """
    dim = ds["heave"].dims[0]
    return dim, {str(v): str(ds[v].attrs.get("subsystem") or OTHER)
                 for v in ds.data_vars if ds[v].dims == (dim,)}


def _panels(subsystems: Mapping[str, str]) -> list[str]:
    """The panels of channel -> panel ``subsystems``: those of
    :data:`ses_sim.log_channels.PANEL_TITLES` in its order, then any others in
    order of appearance, ``other`` last."""
    present = dict.fromkeys(subsystems.values())
    return ([s for s in PANEL_TITLES if s in present]
            + [s for s in present if s not in PANEL_TITLES and s != OTHER]
            + ([OTHER] if OTHER in present else []))


def _scene_stride(n: int, max_scene_frames: int) -> int:
    return max(1, -(-n // max_scene_frames))


def build_recording(ds: xr.Dataset, vessel: Vessel | None, recording: rr.RecordingStream,
                    max_scene_frames: int = MAX_SCENE_FRAMES) -> None:
    """Send a run log to a recording, columnar.

    Parameters
    ----------
    ds : xarray.Dataset
        A run log as :func:`ses_sim.mcap_log.read_log` gives it: a ``time`` coordinate
        [s] and one variable per channel with ``attrs["units"]`` and (optional)
        ``attrs["subsystem"]``, its plot panel; ``attrs`` with the ``vessel``, ``sea``,
        ``run`` and ``equilibrium`` records (JSON strings). It must hold heave, pitch,
        the three wave elevations, both gaps, bow_immersion and bag_contact_length.
    vessel : Vessel or None
        The craft; None reads it from ``ds.attrs["vessel"]``.
    recording : rerun.RecordingStream
        Where to send; its sinks (file, viewer, server) are set by the caller.
    max_scene_frames : int
        Most 3-D frames to send; above it the scene takes every n-th sample.
    """
    vessel = _vessel_of(ds) if vessel is None else vessel
    eq = _metadata(ds, "equilibrium")
    geometry = SceneGeometry.from_vessel(vessel, float(eq.get("heave_m", 0.0)),
                                         float(eq.get("trim_rad", 0.0)))
    dim, subsystems = _plotted(ds)
    t_s = np.asarray(ds[dim].values, dtype=np.float64)
    data = {name: np.asarray(ds[name].values, dtype=np.float64) for name in subsystems}
    stride = _scene_stride(t_s.size, max_scene_frames)
    sea = _metadata(ds, "sea")
    surface = WaterSurface(geometry.x_seals, waves.sea_from_record(sea),
                           float(sea.get("speed_m_s", vessel.speed_m_s)),
                           float(_metadata(ds, "run").get("ramp_s", 0.0)))
    _send_static(recording, geometry,
                 [(n, str(ds[n].attrs.get("units", "")), sub, str(ds[n].attrs.get("long_name", "")))
                  for n, sub in subsystems.items()])
    _send_block(recording, geometry, surface, t_s, data, subsystems, stride)


def default_mode() -> Literal["spawn", "save"]:
    """``"spawn"`` where a viewer window can open (a display, or macOS/Windows), else ``"save"``."""
    if sys.platform in ("darwin", "win32") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return "spawn"
    return "save"


def replay(mcap_path: str | os.PathLike, mode: Literal["spawn", "save", "serve"] = "spawn",
           save_path: str | os.PathLike | None = None) -> Path | None:
    """Replay a run log in Rerun.

    Parameters
    ----------
    mcap_path : str or os.PathLike
        The run's MCAP log.
    mode : {"spawn", "save", "serve"}
        ``"spawn"`` starts a viewer (or uses one already listening) and sends the
        recording; ``"save"`` writes an ``.rrd`` (no display needed); ``"serve"``
        hosts the recording on a gRPC server plus a web viewer, prints their
        addresses and blocks until interrupted (Ctrl-C), since the data lives in
        this process.
    save_path : str or os.PathLike, optional
        ``"save"`` only: the ``.rrd`` to write; default the log's path with suffix
        ``.rrd``.

    Returns
    -------
    pathlib.Path or None
        The ``.rrd`` written in ``"save"`` mode, else None.
    """
    mcap_path = Path(mcap_path)
    if mode == "save":
        return replay_to_rrd(mcap_path, mcap_path.with_suffix(".rrd") if save_path is None else save_path)
    if mode not in ("spawn", "serve"):
        raise ValueError(f"mode must be 'spawn', 'save' or 'serve', got {mode!r}")
    ds = read_log(mcap_path, groups=[SCALARS])
    rec = _named_recording(mcap_path.stem)
    blueprint = default_blueprint(_subsystems_of(ds))
    if mode == "spawn":
        rec.spawn(default_blueprint=blueprint)
        build_recording(ds, None, rec)
        rec.flush()
        return None
    url = rec.serve_grpc(default_blueprint=blueprint)
    build_recording(ds, None, rec)
    rr.serve_web_viewer(open_browser=False, connect_to=url)
    print(f"serving {mcap_path.name}: `rerun --connect {url}`, or the web viewer at "
          f"http://localhost:9090/?url={url}; Ctrl-C to stop")
    try:
        while True:
            _time.sleep(3600)
    except KeyboardInterrupt:
        return None


def _subsystems_of(ds: xr.Dataset) -> list[str]:
    """The plot panels of a run log (see :func:`_plotted` and :func:`_panels`)."""
    return _panels(_plotted(ds)[1])


def _named_recording(name: str) -> rr.RecordingStream:
    """A new recording of this application, named (e.g. after the log file) in the viewer."""
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.send_recording_name(name)
    return rec


def replay_to_rrd(mcap_path: str | os.PathLike, rrd_path: str | os.PathLike) -> Path:
    """Write the Rerun recording of a run log to an ``.rrd``, with its default blueprint.

    Parameters
    ----------
    mcap_path : str or os.PathLike
        The run's MCAP log.
    rrd_path : str or os.PathLike
        The ``.rrd`` to write; overwritten.

    Returns
    -------
    pathlib.Path
        ``rrd_path``, complete (flushed and closed) on return.
    """
    mcap_path, rrd_path = Path(mcap_path), Path(rrd_path)
    ds = read_log(mcap_path, groups=[SCALARS])
    rec = _named_recording(mcap_path.stem)
    rec.save(rrd_path, default_blueprint=default_blueprint(_subsystems_of(ds)))
    build_recording(ds, None, rec)
    rec.flush()
    rec.disconnect()
    return rrd_path


class LiveRerun:
    """Stream a run to Rerun while it goes (``ses-sim run --rerun``).

    Parameters
    ----------
    vessel : Vessel
        The craft.
    equilibrium : Equilibrium
        The static equilibrium the motions are measured from (pose of the meshes).
    sea : WaveComponents or None
        The run's sea, for the exact wave surface; None draws the water through the
        logged seal and CG elevations.
    ramp_s : float
        Start-up ramp of the waves [s].
    save_path : str or os.PathLike, optional
        Write an ``.rrd`` here (e.g. beside the MCAP); None spawns a viewer instead.
    max_scene_rate_hz : float
        Most 3-D frames per simulated second [Hz]; the plots get every row.

    Notes
    -----
    Call :meth:`send` once per integration chunk with the rows just logged, in the
    column order of the craft's channels (``equilibrium.model.layout.channels``),
    then :meth:`close`. Also a context manager.
    """

    def __init__(self, vessel: Vessel, equilibrium: Equilibrium, sea: waves.WaveComponents | None,
                 ramp_s: float, save_path: str | os.PathLike | None = None,
                 max_scene_rate_hz: float = 50.0) -> None:
        self.save_path = None if save_path is None else Path(save_path)
        self._rec = _named_recording(vessel.name)
        layout = equilibrium.model.layout
        self._channels = layout.channels
        self._subsystems = {ch.name: ch.panel for ch in self._channels}
        blueprint = default_blueprint(_panels(self._subsystems), layout.panel_titles)
        if self.save_path is None:
            self._rec.spawn(default_blueprint=blueprint)
        else:
            self._rec.save(self.save_path, default_blueprint=blueprint)
        self._geometry = SceneGeometry.from_vessel(vessel, equilibrium.heave_m, equilibrium.trim_rad)
        self._surface = WaterSurface(self._geometry.x_seals, sea, vessel.speed_m_s, ramp_s)
        self._max_rate = max_scene_rate_hz
        _send_static(self._rec, self._geometry,
                     [(ch.name, ch.units, ch.panel, ch.description) for ch in self._channels])

    def send(self, time_s: np.ndarray, rows: np.ndarray) -> None:
        """Send one block of logged rows.

        Parameters
        ----------
        time_s : numpy.ndarray
            (n,) sim times [s], increasing.
        rows : numpy.ndarray
            (n, n_channels) values in the order and units of the craft's channels.
        """
        time_s = np.asarray(time_s, dtype=np.float64).reshape(-1)
        rows = np.asarray(rows, dtype=np.float64)
        n_out = len(self._channels)
        if rows.shape != (time_s.size, n_out):
            raise ValueError(f"rows of shape {rows.shape}, expected ({time_s.size}, {n_out})")
        if time_s.size == 0:
            return
        data = {ch.name: rows[:, i] for i, ch in enumerate(self._channels)}
        dt = float(np.median(np.diff(time_s))) if time_s.size > 1 else 1.0
        stride = max(1, int(round(1.0 / (dt * self._max_rate))))
        self._surface = _send_block(self._rec, self._geometry, self._surface, time_s, data,
                                    self._subsystems, stride)

    def close(self) -> None:
        """Flush everything; an ``.rrd`` is complete on return. Calling it again does nothing."""
        if self._rec is None:
            return
        # a viewer that never came up (no display) must not hang the run at its end
        try:
            self._rec.flush(timeout_sec=10.0)
        except Exception as err:  # the SDK raises its own error types on a failed flush
            warnings.warn(f"rerun: could not deliver the recording to the viewer ({err})", RuntimeWarning,
                          stacklevel=2)
        self._rec.disconnect()
        self._rec = None

    def __enter__(self) -> LiveRerun:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
