"""What a run logs, and the writer the run loop calls (docs/model.md, Logs).

A run log has four groups (few, because the cost per MCAP message dominates):

``scalars`` (topic ``/ses/scalars``, every logged sample)
    All per-sample channels the craft's subsystems declare
    (:attr:`ses_sim.assembly.Layout.channels`) in one ``Float64MultiArray``. The
    channel metadata has ``names`` and ``units`` and, for plotting, ``subsystems``
    (comma-separated, aligned with the names: the plot panel each channel declares;
    :func:`ses_sim.mcap_log.read_log` gives it as each variable's
    ``attrs["subsystem"]``), ``long_names`` (a JSON list) and ``panel_titles`` (a
    JSON object, panel -> title).
``hull_pose`` (``/ses/hull_pose``, every logged sample)
    ``foxglove.FrameTransform`` from frame ``hull`` to frame ``world``: translation
    ``(0, 0, η3)`` and a rotation about +y by +η5 (pitch bow down positive is
    right-handed about +y), so a hull point ``(x, 0, z)`` lies at world height
    ``η3 − x sin η5 + z cos η5``. Both frames are x forward, z up; the world frame is
    the static equilibrium (origin at the CG's x on the calm waterline), and the hull
    frame is the world frame at zero motion.
``seal_shape`` (``/ses/seal_shape``, at :attr:`RunLogWriter.seal_every` samples)
    Outline points of the bow fingers and the stern bag, x and z interleaved per
    point (:data:`SEAL_SHAPE_NAMES`), from :meth:`SealGeometry.points`. They are in
    the coordinates of the vessel config (x from the CG, z above the design
    waterline), not yet in the hull frame: rotate them by the equilibrium trim about
    +y and raise them by the equilibrium heave (``trim_rad``, ``heave_m`` of the
    ``equilibrium`` metadata record) to place them there, as :mod:`ses_sim.replay`
    does with its hull meshes and its seal outlines (computed by the same method).
``diagnostics`` (``/ses/diagnostics``, once per integration chunk)
    Solver diagnostics (:data:`DIAGNOSTICS_CHANNELS`).
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from types import TracebackType
from typing import Sequence

import numpy as np

from .mcap_log import LogWriter
from .subsystem import Channel

__all__ = [
    "BAG_POINTS",
    "DIAGNOSTICS",
    "DIAGNOSTICS_CHANNELS",
    "FINGER_POINTS",
    "HULL_FRAMES",
    "HULL_POSE",
    "RunLogWriter",
    "SCALARS",
    "SEAL_SHAPE",
    "SEAL_SHAPE_NAMES",
    "PANEL_TITLES",
    "SealGeometry",
    "hull_pose",
    "log_groups",
    "pose_quaternions",
]

SCALARS = "scalars"
HULL_POSE = "hull_pose"
SEAL_SHAPE = "seal_shape"
DIAGNOSTICS = "diagnostics"
#: (parent, child) frame ids of the hull pose.
HULL_FRAMES = ("world", "hull")

#: The built-in plot panels, in display order: key -> title. A channel names its
#: panel (:class:`ses_sim.subsystem.Channel`); a subsystem may add panels of its own
#: (:meth:`ses_sim.subsystem.Subsystem.panels`), shown after these. One panel a kind
#: of quantity (one unit or a few related ones), so that a panel's curves share an
#: axis: the heave forces [N] apart from the pitch moments [N m], the motions apart
#: from their rates.
PANEL_TITLES: dict[str, str] = {
    "motions": "motions (pitch bow down +)",
    "velocities": "velocities (pitch bow down +)",
    "accelerations": "accelerations",
    "pressures": "cushion and bag pressure",
    "air": "air volumes, masses, footprint",
    "waves": "incident waves",
    "seals": "seal gaps and contact",
    "hull": "keel immersion and wet-deck clearance",
    "flows": "air flows",
    "forces": "heave forces",
    "moments": "pitch moments (bow down +)",
}

#: Points of the seal outlines: the bow finger line (wet-deck attachment, where it
#: meets the water, finger tip) and the stern bag (forward attachment, forward and
#: aft end of its bottom, aft attachment).
FINGER_POINTS, BAG_POINTS = 3, 4
SEAL_SHAPE_NAMES: tuple[str, ...] = tuple(
    f"{seal}_{i}_{axis}"
    for seal, n in (("finger", FINGER_POINTS), ("bag", BAG_POINTS))
    for i in range(n)
    for axis in ("x", "z")
)

#: (name, units, description) of the per-chunk solver diagnostics.
DIAGNOSTICS_CHANNELS: tuple[tuple[str, str, str], ...] = (
    ("diag_chunk_wall", "s", "wall time of the integration chunk"),
    ("diag_chunk_steps", "1", "Runge-Kutta steps in the chunk"),
    ("diag_real_time_factor", "1", "simulated time per wall time in the chunk"),
    ("diag_steps_total", "1", "steps since the run start"),
    ("diag_wall_total", "s", "integration wall time since the run start"),
    ("diag_log_wall_total", "s", "wall time spent writing the log since the run start"),
)


def log_groups(channels: Sequence[Channel], panel_titles: dict[str, str] | None = None) -> dict[str, tuple]:
    """The Float64MultiArray groups of a run log, as :class:`LogWriter` takes them.

    Parameters
    ----------
    channels : the scalar channels, in output-row order.
    panel_titles : titles of panels beyond :data:`PANEL_TITLES`.

    Returns
    -------
    dict
        Group name -> (names, units, channel metadata).
    """
    titles = {**PANEL_TITLES, **(panel_titles or {})}
    return {
        SCALARS: (
            [c.name for c in channels],
            [c.units for c in channels],
            {
                "subsystems": ",".join(c.panel for c in channels),
                "long_names": json.dumps([c.description for c in channels], ensure_ascii=False),
                "panel_titles": json.dumps({p: titles.get(p, p) for p in dict.fromkeys(c.panel for c in channels)},
                                           ensure_ascii=False),
            },
        ),
        SEAL_SHAPE: (
            list(SEAL_SHAPE_NAMES),
            ["m"] * len(SEAL_SHAPE_NAMES),
            {"subsystems": ",".join(["seal_shape"] * len(SEAL_SHAPE_NAMES))},
        ),
        DIAGNOSTICS: (
            [c[0] for c in DIAGNOSTICS_CHANNELS],
            [c[1] for c in DIAGNOSTICS_CHANNELS],
            {
                "subsystems": ",".join(["diagnostics"] * len(DIAGNOSTICS_CHANNELS)),
                "long_names": json.dumps([c[2] for c in DIAGNOSTICS_CHANNELS]),
            },
        ),
    }


def pose_quaternions(pitch: np.ndarray) -> np.ndarray:
    """Rotation quaternions of pitch about +y (bow down positive).

    Parameters
    ----------
    pitch : numpy.ndarray
        ``(n,)`` pitch η5 [rad], bow down positive.

    Returns
    -------
    numpy.ndarray
        ``(n, 4)`` unit quaternions (x, y, z, w) = (0, sin(η5/2), 0, cos(η5/2)).
    """
    half = 0.5 * np.asarray(pitch, dtype=np.float64)
    q = np.zeros((half.size, 4))
    q[:, 1] = np.sin(half)
    q[:, 3] = np.cos(half)
    return q


def hull_pose(heave: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Transform from the hull frame to the world frame.

    Parameters
    ----------
    heave : numpy.ndarray
        ``(n,)`` heave η3 [m], up positive.
    pitch : numpy.ndarray
        ``(n,)`` pitch η5 [rad], bow down positive.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``(n, 3)`` translation (0, 0, η3) [m] and ``(n, 4)`` quaternions (x, y, z, w).
    """
    heave = np.asarray(heave, dtype=np.float64)
    translation = np.zeros((heave.size, 3))
    translation[:, 2] = heave
    return translation, pose_quaternions(pitch)


@dataclass(frozen=True)
class SealGeometry:
    """Hull-fixed seal geometry for the seal outlines, vessel config coordinates [m].

    x from the CG, z above the design waterline (see ``seal_shape`` in the module
    docstring for the equilibrium pose that puts them in the hull frame).

    Attributes
    ----------
    x_finger_edge, z_finger_edge : finger tips at rest (the bow cushion edge) [m].
    cot_finger : cot of the finger angle τ [1].
    x_bag_edge, z_bag_edge : the bag's lower edge (the aft cushion edge) [m].
    tan_bag_slope : tan of the bag bottom slope β [1].
    x_transom : aft attachment of the bag [m].
    z_wet_deck : wet-deck height, where both seals attach [m].
    """

    x_finger_edge: float
    z_finger_edge: float
    cot_finger: float
    x_bag_edge: float
    z_bag_edge: float
    tan_bag_slope: float
    x_transom: float
    z_wet_deck: float

    @classmethod
    def from_vessel(cls, vessel) -> SealGeometry:
        """Geometry of a :class:`ses_sim.config.Vessel`, from the seal subsystems' own geometry."""
        from .subsystems.bow_fingers import finger_geometry
        from .hull_geometry import hull_extent
        from .subsystems.stern_bag import bag_geometry

        x_finger, z_finger, cot_finger = finger_geometry(vessel)
        x_bag, z_bag, tan_bag = bag_geometry(vessel)
        return cls(
            x_finger_edge=x_finger,
            z_finger_edge=z_finger,
            cot_finger=cot_finger,
            x_bag_edge=x_bag,
            z_bag_edge=z_bag,
            tan_bag_slope=tan_bag,
            x_transom=hull_extent(vessel).x_aft_m,
            z_wet_deck=vessel.cushion.wet_deck_height_m,
        )

    def points(self, bow_immersion: np.ndarray, bag_contact: np.ndarray) -> np.ndarray:
        """Seal outline points, laid out as :data:`SEAL_SHAPE_NAMES`.

        The fingers run straight from the wet deck down to the water; an immersed
        part (the seal model bends it back at the surface) lies aft along the
        water surface with its length kept. The bag hangs from the wet deck at its
        lower edge to its bottom, which lies flat on the water over the contact
        length at the immersion ``contact · tan β``, and rises to the transom.

        Parameters
        ----------
        bow_immersion : numpy.ndarray
            ``(n,)`` water height above the finger tips [m] (channel
            ``bow_immersion``).
        bag_contact : numpy.ndarray
            ``(n,)`` length of bag lying on the water [m] (``bag_contact_length``).

        Returns
        -------
        numpy.ndarray
            ``(n, 14)`` x, z per point [m].
        """
        i_bow = np.asarray(bow_immersion, dtype=np.float64)
        contact = np.asarray(bag_contact, dtype=np.float64)
        out = np.empty((i_bow.size, len(SEAL_SHAPE_NAMES)))
        x_fe, z_fe, cot = self.x_finger_edge, self.z_finger_edge, self.cot_finger
        z_water = z_fe + i_bow
        x_water = x_fe + i_bow * cot
        # The finger length below the waterline, i / sin τ, laid along the water.
        bent = i_bow * math.sqrt(1.0 + cot * cot)
        finger = (
            (x_fe + (self.z_wet_deck - z_fe) * cot, self.z_wet_deck),
            (x_water, z_water),
            (x_water - bent, z_water),
        )
        z_bottom = self.z_bag_edge + contact * self.tan_bag_slope
        bag = (
            (self.x_bag_edge, self.z_wet_deck),
            (self.x_bag_edge, z_bottom),
            (self.x_bag_edge - contact, z_bottom),
            (self.x_transom, self.z_wet_deck),
        )
        for k, (x, z) in enumerate(finger + bag):
            out[:, 2 * k] = x
            out[:, 2 * k + 1] = z
        return out


class RunLogWriter:
    """The log of one run: scalars, hull pose, seal outlines and diagnostics.

    Parameters
    ----------
    path : str or os.PathLike
        MCAP file to write; overwritten.
    metadata : dict of str to dict of str to str
        MCAP metadata records (run configuration, seed, versions, hydro hash ...).
        A record ``log`` describing the groups is added.
    seals : SealGeometry
        Geometry for the seal outlines.
    channels : sequence of Channel
        The scalar channels, in output-row order (they must include ``heave``,
        ``pitch``, ``bow_immersion`` and ``bag_contact_length``).
    log_rate_hz : float
        Rate of the samples given to :meth:`write_block` [Hz].
    seal_rate_hz : float, optional
        Rate of the seal outlines [Hz]; every ``round(log_rate_hz / seal_rate_hz)``-th
        sample (at least every sample), counted from the first.
    chunk_size : int, optional
        Uncompressed MCAP chunk size [bytes]; a killed run loses at most the samples
        of the unfinished chunk.

    Notes
    -----
    Use as a context manager, so that the log is closed (summary and footer) also
    when the run raises.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        metadata: dict[str, dict[str, str]],
        seals: SealGeometry,
        channels: Sequence[Channel],
        log_rate_hz: float,
        seal_rate_hz: float = 10.0,
        chunk_size: int = 1 << 20,
        panel_titles: dict[str, str] | None = None,
    ) -> None:
        if not (log_rate_hz > 0 and seal_rate_hz > 0):
            raise ValueError("log_rate_hz and seal_rate_hz must be positive")
        self.seal_every = max(1, round(log_rate_hz / seal_rate_hz))
        self._seals = seals
        index = {c.name: i for i, c in enumerate(channels)}
        self._heave, self._pitch = index["heave"], index["pitch"]
        self._bow_immersion, self._bag_contact = index["bow_immersion"], index["bag_contact_length"]
        record = {
            "groups": json.dumps({SCALARS: "every sample", HULL_POSE: "every sample",
                                  SEAL_SHAPE: f"every {self.seal_every} samples",
                                  DIAGNOSTICS: "every integration chunk"}),
            "log_rate_hz": repr(float(log_rate_hz)),
            "seal_rate_hz": repr(float(log_rate_hz) / self.seal_every),
            "hull_frame": "FrameTransform hull -> world: translation (0, 0, heave), "
                          "rotation about +y by +pitch (bow down positive)",
        }
        self._writer = LogWriter(path, log_groups(channels, panel_titles), {**metadata, "log": record},
                                 chunk_size=chunk_size, frames={HULL_POSE: HULL_FRAMES})
        self._n_samples = 0
        self._steps_total = 0
        self._wall_total = 0.0
        self._log_wall = 0.0

    def write_block(self, time_s: np.ndarray, rows: np.ndarray) -> None:
        """Log a block of consecutive samples.

        Parameters
        ----------
        time_s : numpy.ndarray
            ``(n,)`` sim times [s] from run start.
        rows : numpy.ndarray
            ``(n, n_channels)`` output rows in the order of the writer's channels.
        """
        start = time.perf_counter()
        time_s = np.asarray(time_s, dtype=np.float64)
        rows = np.asarray(rows, dtype=np.float64)
        self._writer.write(SCALARS, time_s, rows)
        translation, quaternion = hull_pose(rows[:, self._heave], rows[:, self._pitch])
        self._writer.write_frames(HULL_POSE, time_s, translation, quaternion)
        pick = (self._n_samples + np.arange(time_s.size)) % self.seal_every == 0
        self._writer.write(
            SEAL_SHAPE, time_s[pick],
            self._seals.points(rows[pick, self._bow_immersion], rows[pick, self._bag_contact]),
        )
        self._n_samples += time_s.size
        self._log_wall += time.perf_counter() - start

    def write_diagnostics(self, time_s: float, wall_s: float, steps: int, sim_span_s: float) -> None:
        """Log the diagnostics of one integration chunk.

        Parameters
        ----------
        time_s : float
            Sim time at the end of the chunk [s].
        wall_s : float
            Wall time the chunk's integration took [s].
        steps : int
            Runge-Kutta steps in the chunk.
        sim_span_s : float
            Simulated time the chunk covered [s].
        """
        self._steps_total += steps
        self._wall_total += wall_s
        rtf = sim_span_s / wall_s if wall_s > 0 else math.inf
        row = [wall_s, steps, rtf, self._steps_total, self._wall_total, self._log_wall]
        self._writer.write(DIAGNOSTICS, np.array([time_s]), np.array([row], dtype=np.float64))

    def close(self) -> None:
        """Finish the log (last chunk, summary, footer); calling it again does nothing."""
        self._writer.close()

    def abort(self) -> None:
        """After a failure: keep an older log at the path as it was (:meth:`LogWriter.abort`)."""
        self._writer.abort()

    def __enter__(self) -> RunLogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
