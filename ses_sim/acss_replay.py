"""Rerun replay of an air-cushion supported barge: the walls, the water inside and out, the channels.

The barge's counterpart of :mod:`ses_sim.replay`: a run log of ``ses-sim run acss-barge``
(:func:`ses_sim.acss.run_acss`, :class:`ses_sim.acss.AcssLogWriter`) becomes a Rerun
recording, opened in the viewer (:func:`acss_replay`), saved as an ``.rrd``
(:func:`acss_replay_to_rrd`) or served. The log of a ship is refused in one line.

Recording layout (timeline ``sim_time``, a duration [s] from the run start):

* ``world`` — right-handed, z up; the barge's body frame at rest: x forward, y to
  port, origin on the outer calm waterline at midship.
* ``world/barge`` — ``Transform3D`` of the logged motions: heave, roll (port side
  up) and pitch (bow down) about the rotation centre of the coupled data
  (``rotation_center_z_m``, the centre of gravity, on the z axis). The rotation is
  the one of rotation vector ``(roll, pitch, 0)``, so that a body point ``(x, y, z)``
  rises by ``heave + y roll − x pitch`` to first order, the rise of the model.
* ``world/barge/<wall>`` — static boxes of the walls in the barge frame, from the
  wall bottoms (``−draft_m``) to the deck's underside (``air_height_m −
  inner_level_m``): ``side_starboard``, ``side_port``, ``end_aft``, ``end_fore``
  and, with two cushions, ``bulkhead``. The deck is not drawn: it would hide the
  water inside.
* ``world/inner_water/<cushion>`` — the water surface inside each cushion, a
  ``Mesh3D`` per scene frame in the world frame (it does not rotate with the barge):
  ``z = −inner_level_m + w(x, y, t)`` with ``w = Σ_k q_k f_k``, the logged modes
  ``mode_<name>`` [m] times their shapes on the lid panels (``mode_shape`` of the
  coupled data). The vertices are the lid panels' centres, whose heights are
  exactly that sum, plus a rim on the cushion's edges (the walls' inner faces) at
  the height of the nearest panel, so that the surface reaches the walls.
* ``world/water`` — the incident wave outside: a ``Mesh3D`` grid from a barge length
  astern to one ahead, with a hole where the barge is (the barge's plan), rebuilt
  from the log's ``sea`` record with :func:`ses_sim.waves.elevation_grid` (zero
  speed, the run's ramp) and checked against the logged ``wave_origin``. If it
  does not match (with a ``RuntimeWarning``), or the log has no sea components, the
  water is drawn flat at the logged ``wave_origin``.
* ``plots/<panel>/<channel>`` — ``Scalars`` of every channel, named ``"<channel>
  [<unit>]"`` (with the sign of roll and pitch). The panel is the log's own: the
  channel's ``attrs["subsystem"]`` if the log has one, else its MCAP group
  (:class:`ses_sim.acss.AcssLogWriter` writes one group per panel), else ``other``.

Per-sample data go with ``send_columns``. The 3-D scene is sent at the log rate up
to ``max_scene_frames`` frames, and at every n-th sample beyond; the plots always
get every sample.
"""

from __future__ import annotations

import json
import logging
import math
import os
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Literal, Mapping

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import xarray as xr

from . import waves
from .acss import read_acss_data
from .acss_config import acss_from_toml, load_acss
from .errors import ConfigError, HydroDataError
from .hydro.acss_barge import AcssBarge, barge_of
from .mcap_log import read_log, read_metadata
from .replay_scene import lofted
from .replay_send import (MAX_SCENE_FRAMES, OTHER, TIMELINE, WATER_RGBA, check_mode, deliver, plot_path,
                          scene_beside_panels, scene_stride)
from .replay_water import rebuilt_sea_error

__all__ = [
    "ACSS_PANEL_TITLES",
    "MAX_SCENE_FRAMES",
    "AcssScene",
    "InnerSurface",
    "acss_blueprint",
    "acss_data_of_log",
    "acss_replay",
    "acss_replay_to_rrd",
    "build_acss_recording",
    "check_acss_log",
]

LOG = logging.getLogger(__name__)

#: the outer water reaches this many barge lengths past either end, and half as many past either side
WATER_MARGIN_LENGTHS = 1.0
#: grid spacing of the outer water: at most this share of the barge length ...
WATER_SPACING_LENGTHS = 1.0 / 20.0
#: ... and of the shortest wave length of the sea
WATER_SPACING_WAVELENGTHS = 1.0 / 12.0
MAX_WATER_STATIONS = 600

#: The barge's plot panels, in display order: key -> title.
ACSS_PANEL_TITLES: dict[str, str] = {
    "motions": "motions (roll port up +, pitch bow down +)",
    "modes": "water-surface modes inside the cushions",
    "pressures": "cushion pressures",
    "air": "cushion air volumes and masses",
    "flows": "air leaks under the walls",
    "waves": "incident wave",
    "accelerations": "accelerations",
}

_WALL_NAMES = ("side_starboard", "side_port", "end_aft", "end_fore", "bulkhead")  # AcssBarge.wall_plans order
_WALL_RGBA = (205, 205, 215, 255)
_INNER_RGBA = (70, 170, 230, 255)


# ------------------------------------------------------------------------ geometry

def _grid_triangles(m: int, n: int, keep: np.ndarray | None = None) -> np.ndarray:
    """Triangles (k, 3) of an m × n vertex grid numbered ``i n + j``, two per kept cell.

    Vertex ``(i, j)`` lies at the i-th x and the j-th y, both increasing, so that the
    triangles run counter-clockwise seen from above (normals up). ``keep`` (m − 1,
    n − 1) marks the cells to draw; all by default.
    """
    idx = np.arange(m * n).reshape(m, n)
    cells = np.ones((m - 1, n - 1), dtype=bool) if keep is None else np.asarray(keep, dtype=bool)
    a, b = idx[:-1, :-1][cells], idx[1:, :-1][cells]
    c, d = idx[1:, 1:][cells], idx[:-1, 1:][cells]
    return np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.uint32)


def _rotate(quaternion: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (n, 3) rotated by unit quaternions (n, 4) (x, y, z, w), row by row."""
    u, w = quaternion[:, :3], quaternion[:, 3:]
    return points + 2.0 * w * np.cross(u, points) + 2.0 * np.cross(u, np.cross(u, points))


def barge_quaternions(roll_rad: np.ndarray, pitch_rad: np.ndarray) -> np.ndarray:
    """Unit quaternions (n, 4) (x, y, z, w) of rotation vector ``(roll, pitch, 0)``.

    Parameters
    ----------
    roll_rad : numpy.ndarray
        (n,) roll [rad], right-handed about +x (port side up).
    pitch_rad : numpy.ndarray
        (n,) pitch [rad], right-handed about +y (bow down).

    Returns
    -------
    numpy.ndarray
        (n, 4); a point ``(x, y, 0)`` goes to height ``(y roll − x pitch) sin θ / θ``,
        ``θ = hypot(roll, pitch)``: the model's small-angle rise to second order.
    """
    roll = np.asarray(roll_rad, dtype=np.float64).reshape(-1)
    pitch = np.asarray(pitch_rad, dtype=np.float64).reshape(-1)
    theta = np.hypot(roll, pitch)
    s = 0.5 * np.sinc(theta / (2.0 * math.pi))        # sin(θ/2) / θ, 1/2 at θ = 0
    return np.column_stack([s * roll, s * pitch, np.zeros_like(theta), np.cos(0.5 * theta)])


@dataclass(frozen=True)
class InnerSurface:
    """The drawn water surface inside one cushion: a vertex grid on its lid panels.

    Attributes
    ----------
    cushion : str
        The cushion's name (``cushion``, or ``aft`` / ``fore``).
    x_m, y_m : numpy.ndarray
        (n_x + 2,), (n_y + 2,) vertex x and y [m]: the cushion's aft (starboard) edge,
        the lid panels' centres, its fore (port) edge.
    panel : numpy.ndarray
        (n_vertices,) the lid panel (index into ``lid_panel``) whose height each vertex
        takes: its own at a centre, the nearest one on the rim. Vertex ``(i, j)`` is
        ``i (n_y + 2) + j``.
    triangles : numpy.ndarray
        (k, 3) uint32, counter-clockwise seen from above.
    """

    cushion: str
    x_m: np.ndarray
    y_m: np.ndarray
    panel: np.ndarray
    triangles: np.ndarray

    @classmethod
    def from_lid(cls, cushion: str, plan: tuple[float, float, float, float], lid_x: np.ndarray,
                 lid_y: np.ndarray, on: np.ndarray) -> InnerSurface:
        """The grid of the lid panels ``on`` (indices) of a cushion of plan ``(x0, x1, y0, y1)`` [m].

        Raises
        ------
        ValueError
            The panels are not a uniform grid over the plan (one panel per cell, at its centre).
        """
        x0, x1, y0, y1 = (float(v) for v in plan)
        x, y = lid_x[on], lid_y[on]
        n_x, n_y = np.unique(x.round(9)).size, np.unique(y.round(9)).size
        dx, dy = (x1 - x0) / n_x, (y1 - y0) / n_y
        i = np.clip(np.floor((x - x0) / dx).astype(int), 0, n_x - 1)
        j = np.clip(np.floor((y - y0) / dy).astype(int), 0, n_y - 1)
        cx, cy = x0 + (np.arange(n_x) + 0.5) * dx, y0 + (np.arange(n_y) + 0.5) * dy
        grid = np.full((n_x, n_y), -1)
        grid[i, j] = on
        tol = 1e-6 * max(x1 - x0, y1 - y0)
        if (on.size != n_x * n_y or np.any(grid < 0) or np.abs(x - cx[i]).max() > tol
                or np.abs(y - cy[j]).max() > tol):
            raise ValueError(f"cushion {cushion}: the lid panels are not a uniform grid over the cushion")
        ii = np.concatenate([[0], np.arange(n_x), [n_x - 1]])
        jj = np.concatenate([[0], np.arange(n_y), [n_y - 1]])
        return cls(cushion=cushion, x_m=np.concatenate([[x0], cx, [x1]]), y_m=np.concatenate([[y0], cy, [y1]]),
                   panel=grid[ii][:, jj].ravel(), triangles=_grid_triangles(n_x + 2, n_y + 2))

    @classmethod
    def flat(cls, cushion: str, plan: tuple[float, float, float, float]) -> InnerSurface:
        """A cushion without lid panels (a rigid inner surface): its plan's four corners, ``panel`` −1."""
        x0, x1, y0, y1 = (float(v) for v in plan)
        return cls(cushion=cushion, x_m=np.array([x0, x1]), y_m=np.array([y0, y1]), panel=np.full(4, -1),
                   triangles=_grid_triangles(2, 2))

    @property
    def n_vertices(self) -> int:
        return self.panel.size

    def plan_xy(self) -> np.ndarray:
        """(n_vertices, 2) vertex x, y [m]."""
        xx, yy = np.meshgrid(self.x_m, self.y_m, indexing="ij")
        return np.column_stack([xx.ravel(), yy.ravel()])


@dataclass(frozen=True)
class AcssScene:
    """The barge's drawn geometry, the inner surfaces' grids and the outer water grid.

    Built by :meth:`from_data`. Lengths [m]; the walls in the barge frame, the water in
    the world frame (both the body frame at rest).

    Attributes
    ----------
    barge : AcssBarge
        The barge the coupled data was solved for.
    rotation_centre_z_m : float
        Height of the rotation centre of roll and pitch above the outer waterline [m].
    walls : dict
        Wall name -> (vertices (n, 3), outward normals (n, 3), triangles (k, 3)).
    modes : tuple of str
        The mode names (log channels ``mode_<name>``), in the order of ``mode_shape``.
    mode_shape : numpy.ndarray
        (n_modes, n_lid_panels) the modes' shapes on the lid panels [m/m].
    surfaces : tuple of InnerSurface
        One per cushion, in the data's cushion order.
    water_x, water_y : numpy.ndarray
        Vertex x and y of the outer water grid [m]; y is ``(−Y, −B/2, B/2, Y)``.
    water_triangles : numpy.ndarray
        (k, 3) uint32: the grid's cells outside the barge's plan.
    """

    barge: AcssBarge
    rotation_centre_z_m: float
    walls: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]
    modes: tuple[str, ...]
    mode_shape: np.ndarray
    surfaces: tuple[InnerSurface, ...]
    water_x: np.ndarray
    water_y: np.ndarray
    water_triangles: np.ndarray

    @classmethod
    def from_data(cls, data: xr.Dataset, sea: waves.WaveComponents | None = None) -> AcssScene:
        """The scene of a coupled dataset (:func:`ses_sim.acss.read_acss_data`).

        Parameters
        ----------
        data : xarray.Dataset
            The coupled BEM data: the ``barge_*`` attrs, ``rotation_center_z_m``, and
            (unless the modes are off) ``mode_shape``, ``lid_x``, ``lid_y``,
            ``lid_cushion``.
        sea : WaveComponents, optional
            The run's sea: the outer water grid resolves its shortest wave.
        """
        barge = barge_of(data)
        z_top = barge.air_height_m - barge.inner_level_m
        walls = {}
        for name, (x0, x1, y0, y1) in zip(_WALL_NAMES, barge.wall_plans()):
            half = np.full((2, 2), 0.5 * (y1 - y0))
            walls[name] = lofted(np.array([x0, x1]), np.array([-barge.draft_m, z_top]), half, 0.5 * (y0 + y1))
        cushions = [str(c) for c in data.cushion.values] if "cushion" in data.dims else list(barge.cushion_names)
        plans = barge.cushion_plans()
        if "mode" in data.dims and "lid_x" in data:
            modes = tuple(str(m) for m in data.mode.values)
            shape = np.asarray(data["mode_shape"].transpose("mode", "lid_panel").values, dtype=np.float64)
            lid_x, lid_y = data["lid_x"].values, data["lid_y"].values
            owner = data["lid_cushion"].values
            surfaces = tuple(InnerSurface.from_lid(c, plans[k], lid_x, lid_y, np.flatnonzero(owner == k))
                             for k, c in enumerate(cushions))
        else:                                       # a rigid inner surface: flat at the mean level
            modes, shape = (), np.zeros((0, 0))
            surfaces = tuple(InnerSurface.flat(c, plans[k]) for k, c in enumerate(cushions))
        water_x, water_y, triangles = _water_grid(barge, sea)
        return cls(barge=barge, rotation_centre_z_m=float(data.attrs.get("rotation_center_z_m", barge.z_g_m)),
                   walls=walls, modes=modes, mode_shape=shape, surfaces=surfaces,
                   water_x=water_x, water_y=water_y, water_triangles=triangles)

    def barge_pose(self, heave_m: np.ndarray, roll_rad: np.ndarray, pitch_rad: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Transform from the barge frame to the world frame, per sample.

        Parameters
        ----------
        heave_m, roll_rad, pitch_rad : numpy.ndarray
            (n,) logged heave [m, up], roll [rad, port up], pitch [rad, bow down].

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            (n, 3) translation [m] and (n, 4) quaternions (x, y, z, w): a barge point
            ``p`` is at ``R p + t`` in the world, the rotation about ``(0, 0,
            rotation_centre_z_m)`` followed by the heave, so that the rotation centre
            rises by the heave alone.
        """
        heave = np.asarray(heave_m, dtype=np.float64).reshape(-1)
        quaternion = barge_quaternions(roll_rad, pitch_rad)
        centre = np.zeros((heave.size, 3))
        centre[:, 2] = self.rotation_centre_z_m
        translation = centre - _rotate(quaternion, centre)
        translation[:, 2] += heave
        return translation, quaternion

    def inner_vertices(self, surface: InnerSurface, q_m: np.ndarray) -> np.ndarray:
        """The inner water surface's vertices (n, n_vertices, 3) [m], world frame.

        Parameters
        ----------
        surface : InnerSurface
            One of :attr:`surfaces`.
        q_m : numpy.ndarray
            (n, n_modes) the modes' amplitudes [m], in the order of :attr:`modes`.
        """
        q = np.asarray(q_m, dtype=np.float64).reshape(-1, len(self.modes))
        if surface.panel[0] < 0:
            w = np.zeros((q.shape[0], surface.n_vertices))
        else:
            w = q @ self.mode_shape[:, surface.panel]
        out = np.empty((q.shape[0], surface.n_vertices, 3))
        out[..., :2] = surface.plan_xy()
        out[..., 2] = w - self.barge.inner_level_m
        return out

    def water_vertices(self, zeta_m: np.ndarray) -> np.ndarray:
        """The outer water's vertices (n, n_x · n_y, 3) [m] of elevations ``zeta_m`` (n, n_x) on :attr:`water_x`."""
        zeta = np.asarray(zeta_m, dtype=np.float64)
        n, g, m = zeta.shape[0], self.water_x.size, self.water_y.size
        out = np.empty((n, g, m, 3))
        out[..., 0] = self.water_x[None, :, None]
        out[..., 1] = self.water_y[None, None, :]
        out[..., 2] = zeta[:, :, None]
        return out.reshape(n, g * m, 3)


def _water_grid(barge: AcssBarge, sea: waves.WaveComponents | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertex x, y [m] and triangles of the outer water: a grid around the barge with a hole in its plan.

    The x stations include the barge's ends and are at most ``WATER_SPACING_LENGTHS``
    barge lengths and ``WATER_SPACING_WAVELENGTHS`` of the sea's shortest wave apart
    (long-crested head seas: across, the grid needs only the barge's sides and the
    strip's edges), and no more than ``MAX_WATER_STATIONS``.
    """
    length, half_beam = barge.length_m, 0.5 * barge.beam_m
    margin = WATER_MARGIN_LENGTHS * length
    spacing = WATER_SPACING_LENGTHS * length
    if sea is not None and sea.n_components:
        spacing = min(spacing, WATER_SPACING_WAVELENGTHS * 2.0 * math.pi / float(np.max(sea.wavenumber)))
    spacing = max(spacing, (length + 2.0 * margin) / MAX_WATER_STATIONS)

    def stations(a: float, b: float) -> np.ndarray:
        return np.linspace(a, b, max(2, int(math.ceil((b - a) / spacing)) + 1))

    x = np.concatenate([stations(-0.5 * length - margin, -0.5 * length)[:-1], stations(-0.5 * length, 0.5 * length),
                        stations(0.5 * length, 0.5 * length + margin)[1:]])
    outer = half_beam + 0.5 * margin
    y = np.array([-outer, -half_beam, half_beam, outer])
    keep = np.ones((x.size - 1, y.size - 1), dtype=bool)
    mid = 0.5 * (x[1:] + x[:-1])
    keep[(mid > -0.5 * length) & (mid < 0.5 * length), 1] = False
    return x, y, _grid_triangles(x.size, y.size, keep)


# ------------------------------------------------------------------------ the log

def _records(ds: xr.Dataset) -> dict[str, dict[str, str]]:
    """The metadata records of a log read by :func:`ses_sim.mcap_log.read_log` (JSON strings in ``ds.attrs``)."""
    out = {}
    for name, value in ds.attrs.items():
        try:
            record = json.loads(value)
        except (TypeError, json.JSONDecodeError):
            continue
        if isinstance(record, dict):
            out[name] = record
    return out


def check_acss_log(meta: Mapping[str, Mapping[str, str]], source: str = "the log") -> None:
    """Refuse, in one line, a log that is not of an air-cushion supported structure.

    Parameters
    ----------
    meta : mapping
        The log's metadata records (:func:`ses_sim.mcap_log.read_metadata`).
    source : str
        What to name in the message (the log's path).

    Raises
    ------
    ConfigError
        The ``vessel`` record's ``kind`` is not ``"acss"`` (a ship's log has ``"ses"``
        or none).
    """
    kind = (meta.get("vessel") or {}).get("kind", "ses")
    if kind != "acss":
        name = (meta.get("vessel") or {}).get("name", "?")
        raise ConfigError(f"{source}: the log of a ship ({name}, kind {kind!r}), not of an air-cushion supported "
                          "structure: replay it with `ses-sim replay` (ses_sim.replay.replay)")


def acss_data_of_log(meta: Mapping[str, Mapping[str, str]]) -> xr.Dataset:
    """The coupled BEM data of a barge's log: its vessel file's, as the run read it.

    The vessel is the log's own TOML text (``vessel.toml``); its ``hydro.file`` is
    relative to the vessel file, looked for beside the ``vessel.source_path`` the run
    had, else beside the built-in vessel of the log's name. A data file whose sha256
    is not the log's (``hydro.sha256``) is used with a ``RuntimeWarning``.

    Parameters
    ----------
    meta : mapping
        The log's metadata records (:func:`ses_sim.mcap_log.read_metadata`).

    Returns
    -------
    xarray.Dataset
        As :func:`ses_sim.acss.read_acss_data` gives it.

    Raises
    ------
    ConfigError
        Not a barge's log, or its vessel text does not parse.
    HydroDataError
        The data file is found in neither place, or does not fit the vessel.
    """
    check_acss_log(meta)
    record = meta["vessel"]
    name, text = record.get("name", ""), record.get("toml", "")
    builtin = Path(str(resources.files("ses_sim.vessels") / f"{name}.toml")) if name else None
    candidates = [p for p in (record.get("source_path") or None, builtin) if p is not None and Path(p).is_file()]
    if not text:
        if builtin is None or not builtin.is_file():
            raise HydroDataError(f"the log's vessel record ({name or '?'}) holds no vessel file text and names "
                                 "no built-in vessel: its coupled data cannot be found")
        vessels = [load_acss(name)]
    else:
        vessels = [acss_from_toml(text, source=f"the log's vessel record ({name})", source_path=str(p))
                   for p in candidates] or [acss_from_toml(text, source=f"the log's vessel record ({name})")]
    error = None
    for vessel in vessels:
        try:
            data, sha256 = read_acss_data(vessel)
        except HydroDataError as err:
            error = error or err
            continue
        logged = (meta.get("hydro") or {}).get("sha256")
        if logged and logged != sha256:
            warnings.warn(f"{vessel.hydro_path()}: not the coupled data file the run used (sha256 differs); "
                          "the inner water is drawn with its mode shapes", RuntimeWarning, stacklevel=2)
        LOG.info("coupled data of %s: %s", name, vessel.hydro_path())
        return data
    raise error


def _channels(ds: xr.Dataset) -> dict[str, str]:
    """Channel -> panel of every per-sample channel (those over heave's time coordinate).

    The panel is ``attrs["subsystem"]`` if the log has it, else the channel's MCAP
    group (one group per panel in a barge's log), else ``other``.
    """
    dim = ds["heave"].dims[0]
    return {str(v): str(ds[v].attrs.get("subsystem") or ds[v].attrs.get("group") or OTHER)
            for v in ds.data_vars if ds[v].dims == (dim,)}


def _acss_panels(panels: Mapping[str, str]) -> list[str]:
    """The panels of channel -> panel ``panels``: those of :data:`ACSS_PANEL_TITLES` in
    its order, then any others in order of appearance, ``other`` last."""
    present = dict.fromkeys(panels.values())
    return ([p for p in ACSS_PANEL_TITLES if p in present]
            + [p for p in present if p not in ACSS_PANEL_TITLES and p != OTHER]
            + ([OTHER] if OTHER in present else []))


def _label(name: str, units: str) -> str:
    """Series name with unit, and the sign convention of roll and pitch."""
    sign = " (port up +)" if name.startswith("roll") else " (bow down +)" if name.startswith("pitch") else ""
    return f"{name} [{units}]{sign}"


# ------------------------------------------------------------------------ sending

def _outer_water(scene: AcssScene, sea: waves.WaveComponents | None, ramp_s: float, t_s: np.ndarray,
                 logged: np.ndarray) -> np.ndarray:
    """Elevations (n, n_x) [m] of the outer water at ``t_s``: the rebuilt sea, else flat at the logged wave_origin."""
    if sea is not None and sea.n_components:
        zeta = waves.elevation_grid(sea, np.concatenate([[0.0], scene.water_x]), t_s, 0.0, ramp_s)
        reproduced, error = rebuilt_sea_error(zeta[:, 0], logged)
        if reproduced:
            return zeta[:, 1:]
        warnings.warn(f"the rebuilt sea differs from the logged wave_origin by {error:.3g} m; drawing the "
                      "outer water flat at the logged wave_origin instead", RuntimeWarning, stacklevel=3)
    return np.repeat(logged[:, None], scene.water_x.size, axis=1)


def _send_static(rec: rr.RecordingStream, scene: AcssScene, channels: list[tuple[str, str, str]]) -> None:
    """Axes, wall meshes, the water meshes' triangles and colours, series names.

    ``channels`` holds (name, units, panel) of each plotted channel.
    """
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for name, (vertices, normals, triangles) in scene.walls.items():
        rec.log(f"world/barge/{name}", rr.Mesh3D(vertex_positions=vertices, vertex_normals=normals,
                                                 triangle_indices=triangles, albedo_factor=_WALL_RGBA),
                static=True)
    for surface in scene.surfaces:
        rec.log(f"world/inner_water/{surface.cushion}",
                rr.Mesh3D.from_fields(triangle_indices=surface.triangles, albedo_factor=_INNER_RGBA), static=True)
    rec.log("world/water", rr.Mesh3D.from_fields(triangle_indices=scene.water_triangles, albedo_factor=WATER_RGBA),
            static=True)
    for name, units, panel in channels:
        rec.log(plot_path(name, panel), rr.SeriesLines(names=_label(name, units)), static=True)


def build_acss_recording(ds: xr.Dataset, meta: Mapping[str, Mapping[str, str]] | None, data: xr.Dataset | None,
                         recording: rr.RecordingStream, max_scene_frames: int = MAX_SCENE_FRAMES) -> None:
    """Send a barge's run log to a recording, columnar.

    Parameters
    ----------
    ds : xarray.Dataset
        The log as :func:`ses_sim.mcap_log.read_log` gives it: a ``time`` coordinate [s]
        and one variable per channel with ``attrs["units"]`` and its panel
        (``attrs["subsystem"]`` or ``attrs["group"]``). It must hold ``heave``,
        ``roll``, ``pitch``, ``wave_origin`` and ``mode_<name>`` of every mode of ``data``.
    meta : mapping or None
        The log's metadata records (:func:`ses_sim.mcap_log.read_metadata`); None reads
        them from ``ds.attrs``. The ``vessel`` record must be of kind ``"acss"``; the
        ``sea`` and ``run`` records give the outer water.
    data : xarray.Dataset or None
        The coupled BEM data (:func:`ses_sim.acss.read_acss_data`); None finds it from
        ``meta`` (:func:`acss_data_of_log`).
    recording : rerun.RecordingStream
        Where to send; its sinks (file, viewer, server) are set by the caller.
    max_scene_frames : int
        Most 3-D frames to send; above it the scene takes every n-th sample.

    Raises
    ------
    ConfigError
        The log is a ship's.
    HydroDataError
        A mode of the data is not in the log.
    """
    meta = _records(ds) if meta is None else meta
    check_acss_log(meta)
    data = acss_data_of_log(meta) if data is None else data
    sea_record = meta.get("sea") or {}
    sea = waves.sea_from_record(dict(sea_record)) if sea_record else None
    ramp_s = float((meta.get("run") or {}).get("ramp_s", 0.0))
    scene = AcssScene.from_data(data, sea)
    missing = [m for m in scene.modes if f"mode_{m}" not in ds]
    if missing:
        raise HydroDataError(f"the log has no channel of the data's modes {', '.join(missing)}: not the data "
                             "this run was made with")
    panels = _channels(ds)
    t_s = np.asarray(ds[ds["heave"].dims[0]].values, dtype=np.float64)
    _send_static(recording, scene, [(n, str(ds[n].attrs.get("units", "")), p) for n, p in panels.items()])

    time = rr.TimeColumn(TIMELINE, duration=t_s)
    for name, panel in panels.items():
        recording.send_columns(plot_path(name, panel), indexes=[time],
                               columns=rr.Scalars.columns(scalars=np.asarray(ds[name].values, dtype=np.float64)))

    k = slice(None, None, scene_stride(t_s.size, max_scene_frames))
    t = t_s[k]
    n = t.size
    scene_time = rr.TimeColumn(TIMELINE, duration=t)

    def channel(name: str) -> np.ndarray:
        return np.asarray(ds[name].values, dtype=np.float64)[k]

    translation, quaternion = scene.barge_pose(channel("heave"), channel("roll"), channel("pitch"))
    recording.send_columns("world/barge", indexes=[scene_time],
                           columns=rr.Transform3D.columns(translation=translation, quaternion=quaternion))
    q = (np.column_stack([channel(f"mode_{m}") for m in scene.modes]) if scene.modes else np.zeros((n, 0)))
    for surface in scene.surfaces:
        vertices = scene.inner_vertices(surface, q).astype(np.float32)
        recording.send_columns(f"world/inner_water/{surface.cushion}", indexes=[scene_time],
                               columns=rr.Mesh3D.columns(vertex_positions=vertices.reshape(-1, 3)
                                                         ).partition(np.full(n, surface.n_vertices)))
    zeta = _outer_water(scene, sea, ramp_s, t, channel("wave_origin"))
    vertices = scene.water_vertices(zeta).astype(np.float32)
    recording.send_columns("world/water", indexes=[scene_time],
                           columns=rr.Mesh3D.columns(vertex_positions=vertices.reshape(-1, 3)
                                                     ).partition(np.full(n, vertices.shape[1])))
    LOG.debug("sent %d samples, %d scene frames", t_s.size, n)


# ------------------------------------------------------------------------ public API

def acss_blueprint(panels: list[str] | None = None, titles: Mapping[str, str] | None = None) -> rrb.Blueprint:
    """The layout: the 3-D scene and the motions on the left, the other panels right.

    Parameters
    ----------
    panels : list of str, optional
        Panels to give a time-series view, in this order; all of
        :data:`ACSS_PANEL_TITLES` by default.
    titles : mapping, optional
        Titles of panels beyond :data:`ACSS_PANEL_TITLES`; a panel with none is
        titled by its name.

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    names = list(ACSS_PANEL_TITLES) if panels is None else list(panels)
    all_titles = {**ACSS_PANEL_TITLES, **(titles or {})}
    views = {p: rrb.TimeSeriesView(origin=f"plots/{p}", name=all_titles.get(p, p.replace("_", " "))) for p in names}
    scene = rrb.Spatial3DView(
        origin="world", name="barge over the waves (roll port up +, pitch bow down +)",
        # From astern, to port and above the deck: over the port wall onto the water
        # inside (no deck is drawn) and the waves outside, coming from ahead.
        eye_controls=rrb.EyeControls3D(position=(-3.2, 2.4, 1.3), look_target=(0.0, 0.0, -0.05),
                                       eye_up=(0.0, 0.0, 1.0)),
    )
    return scene_beside_panels(scene, views, grid_columns=2)


def _read(mcap_path: Path) -> tuple[xr.Dataset, dict[str, dict[str, str]], xr.Dataset]:
    """The log, its records and its coupled data; a ship's log refused before its data is read."""
    meta = read_metadata(mcap_path)
    check_acss_log(meta, str(mcap_path))
    return read_log(mcap_path), meta, acss_data_of_log(meta)


def acss_replay_to_rrd(mcap_path: str | os.PathLike, rrd_path: str | os.PathLike,
                       max_scene_frames: int = MAX_SCENE_FRAMES) -> Path:
    """Write the Rerun recording of a barge's run log to an ``.rrd``, with its default blueprint.

    Parameters
    ----------
    mcap_path : str or os.PathLike
        The run's MCAP log.
    rrd_path : str or os.PathLike
        The ``.rrd`` to write; overwritten.
    max_scene_frames : int
        Most 3-D frames (:func:`build_acss_recording`).

    Returns
    -------
    pathlib.Path
        ``rrd_path``, complete (flushed and closed) on return.

    Raises
    ------
    ConfigError
        The log is a ship's (nothing is written).
    HydroDataError
        The coupled data of the log's vessel is not found.
    """
    return _deliver(Path(mcap_path), "save", Path(rrd_path), max_scene_frames)


def acss_replay(mcap_path: str | os.PathLike, mode: Literal["spawn", "save", "serve"] = "spawn",
                save_path: str | os.PathLike | None = None) -> Path | None:
    """Replay a barge's run log in Rerun (the barge's :func:`ses_sim.replay.replay`).

    Parameters
    ----------
    mcap_path : str or os.PathLike
        The run's MCAP log.
    mode : {"spawn", "save", "serve"}
        ``"spawn"`` starts a viewer (or uses one already listening) and sends the
        recording; ``"save"`` writes an ``.rrd`` (no display needed); ``"serve"``
        hosts the recording on a gRPC server plus a web viewer, logs their addresses
        (a warning, so that the CLI shows them) and blocks until interrupted (Ctrl-C).
    save_path : str or os.PathLike, optional
        ``"save"`` only: the ``.rrd`` to write; default the log's path with suffix ``.rrd``.

    Returns
    -------
    pathlib.Path or None
        The ``.rrd`` written in ``"save"`` mode, else None.
    """
    mcap_path = Path(mcap_path)
    return _deliver(mcap_path, mode, mcap_path.with_suffix(".rrd") if save_path is None else Path(save_path))


def _deliver(mcap_path: Path, mode, rrd_path: Path, max_scene_frames: int = MAX_SCENE_FRAMES) -> Path | None:
    check_mode(mode)
    ds, meta, data = _read(mcap_path)
    # served addresses as a warning, so that the CLI shows them
    return deliver(mcap_path, acss_blueprint(_acss_panels(_channels(ds))),
                   lambda rec: build_acss_recording(ds, meta, data, rec, max_scene_frames), mode, rrd_path,
                   announce=lambda text: LOG.warning("%s", text))

