"""Sending to Rerun: the recording's timeline and entity paths, its layout, and a block of samples.

Shared by the ship's replay (:mod:`ses_sim.replay`) and the barge's
(:mod:`ses_sim.acss_replay`). Samples go as columns (``send_columns``, one call per
entity, never one ``log`` per sample), times on the ``sim_time`` timeline [s].
"""

from __future__ import annotations

import time as _time
from pathlib import Path
from typing import Callable, Literal, Mapping

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .log_channels import hull_pose
from .replay_scene import SceneGeometry, rotate_y
from .replay_water import WaterSurface, water_on_grid

APPLICATION_ID = "ses-sim"
TIMELINE = "sim_time"

# A channel without a panel (no attrs["subsystem"]) is plotted here, so that
# nothing logged is hidden.
OTHER = "other"

#: the most scene frames a recording sends (the plots keep every sample)
MAX_SCENE_FRAMES = 36_000
WATER_RGBA = (40, 110, 190, 255)
_BAG_RGB = (240, 140, 30)
_FINGER_RGB = (250, 200, 40)
_GAP_RGB = (230, 30, 30)


def _label(name: str, units: str, description: str) -> str:
    """Series name with unit, and the sign convention where it matters (pitch bow down +)."""
    sign = " (bow down +)" if "bow down positive" in description else ""
    return f"{name} [{units}]{sign}"


def send_static(rec: rr.RecordingStream, geometry: SceneGeometry,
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
    rec.log("world/water", rr.Mesh3D.from_fields(triangle_indices=triangles, albedo_factor=WATER_RGBA),
            static=True)
    for gap in ("bow_gap", "stern_gap"):
        rec.log(f"world/{gap}", rr.LineStrips3D.from_fields(colors=_GAP_RGB, radii=0.08), static=True)
    for name, units, subsystem, description in channels:
        rec.log(plot_path(name, subsystem), rr.SeriesLines(names=_label(name, units, description)), static=True)


def plot_path(name: str, subsystem: str) -> str:
    return f"plots/{subsystem}/{name}"


def send_block(rec: rr.RecordingStream, geometry: SceneGeometry, surface: WaterSurface,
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
        sea did not match the log (see :func:`water_on_grid`).
    """
    time = rr.TimeColumn(TIMELINE, duration=t_s)
    for name, values in data.items():
        rec.send_columns(plot_path(name, subsystems[name]), indexes=[time],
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
    surface, zeta = water_on_grid(surface, geometry, t, logged)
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
        top = rotate_y(np.broadcast_to(edge, (n, 3)), pitch) + translation
        strips = np.stack([top, top], axis=1)
        strips[:, 1, 2] -= np.asarray(data[gap])[k]
        rec.send_columns(entity, indexes=[scene_time], columns=rr.LineStrips3D.columns(strips=strips))
    return surface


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


def scene_stride(n: int, max_scene_frames: int) -> int:
    return max(1, -(-n // max_scene_frames))


def named_recording(name: str) -> rr.RecordingStream:
    """A new recording of this application, named (e.g. after the log file) in the viewer."""
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.send_recording_name(name)
    return rec


#: where a replay goes: a viewer it starts, an ``.rrd`` file, or a gRPC and web viewer it serves
MODES = ("spawn", "save", "serve")


def check_mode(mode: str) -> None:
    if mode not in MODES:
        raise ValueError(f"mode must be 'spawn', 'save' or 'serve', got {mode!r}")


def deliver(mcap_path: Path, blueprint, build: Callable[[rr.RecordingStream], None],
            mode: Literal["spawn", "save", "serve"], rrd_path: Path | None = None,
            announce: Callable[[str], None] = print) -> Path | None:
    """Make a log's recording with ``build`` and send it as ``mode`` says (the ship's and the barge's replay).

    ``"save"`` writes ``rrd_path`` and returns it, flushed and closed; ``"spawn"`` sends
    to a viewer it starts (or one already listening); ``"serve"`` serves gRPC and a web
    viewer, ``announce``-s their addresses and blocks until interrupted (Ctrl-C), since
    the data lives in this process.
    """
    check_mode(mode)
    rec = named_recording(mcap_path.stem)
    if mode == "save":
        rec.save(rrd_path, default_blueprint=blueprint)
        build(rec)
        rec.flush()
        rec.disconnect()
        return Path(rrd_path)
    if mode == "spawn":
        rec.spawn(default_blueprint=blueprint)
        build(rec)
        rec.flush()
        return None
    url = rec.serve_grpc(default_blueprint=blueprint)
    build(rec)
    rr.serve_web_viewer(open_browser=False, connect_to=url)
    announce(f"serving {mcap_path.name}: `rerun --connect {url}`, or the web viewer at "
             f"http://localhost:9090/?url={url}; Ctrl-C to stop")
    try:
        while True:
            _time.sleep(3600)
    except KeyboardInterrupt:
        return None
