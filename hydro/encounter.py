"""The encounter frequency of head seas: one definition for the BEM data and the wave table."""

from __future__ import annotations

import numpy as np


def encounter_frequency(omega: np.ndarray | float, speed_m_s: float, g: float = 9.81,
                        wavenumber: np.ndarray | float | None = None) -> np.ndarray:
    """Encounter frequency ``ω_e = ω + k U`` [rad/s] of waves met head on.

    Parameters
    ----------
    omega : wave (earth-fixed) frequency [rad/s].
    speed_m_s : forward speed U [m/s].
    g : gravity [m/s²], for the deep-water wavenumber ``k = ω²/g``.
    wavenumber : k [rad/m] where it is known (finite depth); deep water if None.
    """
    omega = np.asarray(omega, dtype=float)
    k = omega**2 / g if wavenumber is None else np.asarray(wavenumber, dtype=float)
    return omega + k * speed_m_s
