"""The replay's water: the incident wave surface along the hulls, rebuilt or through the logged points.

Elevations ζ [m] at body x [m] and sim times [s] (docs/model.md, Logs; :mod:`ses_sim.replay`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from . import waves
from .replay_scene import SceneGeometry

#: a rebuilt sea reproduces a log when it is within this [m] of the logged elevations (per metre of them, plus 1)
WAVE_CHECK_TOL_M = 1e-6


def rebuilt_sea_error(rebuilt: np.ndarray, logged: np.ndarray) -> tuple[bool, float]:
    """Whether a sea rebuilt from the log's record reproduces the logged elevations, and its largest error [m]."""
    error = float(np.max(np.abs(rebuilt - logged), initial=0.0))
    return error <= WAVE_CHECK_TOL_M * (1.0 + float(np.max(np.abs(logged), initial=0.0))), error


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


def water_on_grid(surface: WaterSurface, geometry: SceneGeometry, t_s: np.ndarray, logged: np.ndarray
           ) -> tuple[WaterSurface, np.ndarray]:
    """The wave surface on the water grid, (n, g) [m], and the surface drawn.

    A rebuilt sea is evaluated at the three logged points in the same product; if it
    does not reproduce them, the logged-points line is used instead (with a
    warning), and returned so that later blocks use it too.
    """
    if surface.sea is None:
        return surface, surface.elevations(geometry.water_x, t_s, logged)
    zeta = surface.elevations(np.concatenate([geometry.x_seals, geometry.water_x]), t_s, logged)
    reproduced, error = rebuilt_sea_error(zeta[:, :3], logged)
    if reproduced:
        return surface, zeta[:, 3:]
    warnings.warn(f"the rebuilt sea differs from the logged wave elevations by {error:.3g} m; "
                  "drawing the water through the three logged points instead",
                  RuntimeWarning, stacklevel=4)
    line = replace(surface, sea=None)
    return line, line.elevations(geometry.water_x, t_s, logged)
