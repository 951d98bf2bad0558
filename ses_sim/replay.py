"""Rerun replay of a run: the hull moving over the waves, and the channels by subsystem.

``ses-sim replay RUN.mcap`` turns a run log (:func:`ses_sim.mcap_log.read_log`) into a
Rerun recording and opens it in the viewer, saves it as an ``.rrd`` or serves it;
``ses-sim run --rerun`` sends the same recording while the run goes
(:class:`LiveRerun`). Rerun's own MCAP importer shows the log's
``Float64MultiArray`` messages as unnamed series; this module gives every channel
its name and unit and adds the 3-D scene: the hull meshes, seal outlines, leakage
gaps and the wave surface rebuilt from the logged components
(:mod:`ses_sim.replay_scene`, :mod:`ses_sim.replay_water`), sent by
:mod:`ses_sim.replay_send`. The recording's entities, frames and rates are in
docs/model.md, "Logs", *The replay recording*.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from pathlib import Path
from typing import Literal, Mapping

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import xarray as xr

from . import waves
from .config import Vessel, vessel_from_toml
from .equilibrium import Equilibrium
from .log_channels import PANEL_TITLES, SCALARS
from .mcap_log import read_log
from .replay_scene import SceneGeometry
from .replay_send import (APPLICATION_ID, MAX_SCENE_FRAMES, OTHER, TIMELINE, check_mode, deliver, named_recording,
                          scene_beside_panels, scene_stride, send_block, send_static)
from .replay_water import WaterSurface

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
    stride = scene_stride(t_s.size, max_scene_frames)
    sea = _metadata(ds, "sea")
    surface = WaterSurface(geometry.x_seals, waves.sea_from_record(sea),
                           float(sea.get("speed_m_s", vessel.speed_m_s)),
                           float(_metadata(ds, "run").get("ramp_s", 0.0)))
    send_static(recording, geometry,
                 [(n, str(ds[n].attrs.get("units", "")), sub, str(ds[n].attrs.get("long_name", "")))
                  for n, sub in subsystems.items()])
    send_block(recording, geometry, surface, t_s, data, subsystems, stride)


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
    check_mode(mode)
    ds = read_log(mcap_path, groups=[SCALARS])
    return deliver(mcap_path, default_blueprint(_subsystems_of(ds)), lambda rec: build_recording(ds, None, rec), mode,
                   mcap_path.with_suffix(".rrd") if save_path is None else Path(save_path))


def _subsystems_of(ds: xr.Dataset) -> list[str]:
    """The plot panels of a run log (see :func:`_plotted` and :func:`_panels`)."""
    return _panels(_plotted(ds)[1])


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
    return replay(mcap_path, "save", rrd_path)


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
        self._rec = named_recording(vessel.name)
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
        send_static(self._rec, self._geometry,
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
        self._surface = send_block(self._rec, self._geometry, self._surface, time_s, data,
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
