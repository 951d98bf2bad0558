"""Air plenums, fans and orifices (``docs/model.md``, "Plenums"; Moulijn 1997, eq. 3–7).

The state of a plenum is the mass of air it holds. With the adiabatic law
``(p + p_a)/ρ^κ = p_a/ρ_a^κ`` the excess pressure follows from mass and volume
algebraically, so the mass form ``d(ρV)/dt = Σ ṁ_in − Σ ṁ_out`` needs no ``dV/dt``
and a closed plenum keeps ``(p + p_a) V^κ`` constant exactly.

Mass flows are ``ṁ = ρ_upstream Q``: a fan's volume flow is taken at its inlet
density, leakage and feed-hole flows at the density of the plenum they leave
. Taking every Q at plenum density (Moulijn's volume form) misses the
air mass budget by about the density ratio, 3 % for a 5 kPa cushion.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .config import Fan
from .subsystem import kernel

#: pressure scale of the orifice regularisation [Pa]: below it the square root
#: law is blended into a linear one so that the right-hand side stays Lipschitz.
ORIFICE_DP_REGULARISATION_PA = 1.0


def fan_table(fan: Fan) -> np.ndarray:
    """The rated-speed characteristic packed for :func:`fan_flow`: pressures [Pa] ascending, then flows [m³/s].

    Sorted by pressure, so that the flow is interpolated as a function of pressure rise.
    """
    q, p = fan.table()
    order = np.argsort(p)
    return np.concatenate([np.asarray(p, dtype=float)[order], np.asarray(q, dtype=float)[order]])


@njit(cache=True, error_model="numpy")
def air_density(p_excess_pa: float, p_ambient_pa: float, rho_ambient: float, kappa: float) -> float:
    """Density [kg/m³] on the ambient adiabat at excess pressure ``p_excess_pa``."""
    return rho_ambient * ((p_excess_pa + p_ambient_pa) / p_ambient_pa) ** (1.0 / kappa)


@njit(cache=True, error_model="numpy")
def excess_pressure(density: float, p_ambient_pa: float, rho_ambient: float, kappa: float) -> float:
    """Excess pressure [Pa] on the ambient adiabat at ``density`` [kg/m³]."""
    return p_ambient_pa * (density / rho_ambient) ** kappa - p_ambient_pa


@njit(cache=True, error_model="numpy")
def orifice_flow(c_d: float, area_m2: float, dp_pa: float, rho_upstream: float) -> float:
    """Volume flow [m³/s] ``c_d A sign(Δp) sqrt(2|Δp|/ρ)``, regularised near Δp = 0.

    ``Δp / (Δp² + δ²)^(1/4)`` equals ``sign(Δp) sqrt|Δp|`` to 1e-8 relative for
    ``|Δp| > 10⁴ δ`` and is smooth through zero.
    """
    if area_m2 == 0.0:  # a closed gap or a shut valve: nothing to evaluate
        return 0.0
    d = ORIFICE_DP_REGULARISATION_PA
    # the fourth root as two square roots: within about an ulp of ** 0.25, and much cheaper than pow
    return c_d * area_m2 * np.sqrt(2.0 / rho_upstream) * dp_pa / np.sqrt(np.sqrt(dp_pa * dp_pa + d * d))


@njit(cache=True, error_model="numpy")
def fan_flow(P: np.ndarray, offset: int, npts: int, rpm_ratio: float, pressure_rise_pa: float,
             density_ratio: float) -> float:
    """Volume flow [m³/s at inlet density] of a fan against ``pressure_rise_pa``.

    The table (:func:`fan_table`) is read from ``P[offset : offset + 2 npts]``. Fan
    laws: at speed ratio n the flow scales with n and the pressure with n²; the
    pressure also scales with the inlet density relative to the rated (ambient)
    one, ``density_ratio`` (a bag fan drawing from the cushion). Beyond the table the
    end segments are extended linearly (stall and backflow are a stated
    extrapolation, never a NaN).
    """
    p = pressure_rise_pa / (rpm_ratio * rpm_ratio * density_ratio)
    i = offset
    while i < offset + npts - 2 and P[i + 1] < p:
        i += 1
    j = i + npts
    slope = (P[j + 1] - P[j]) / (P[i + 1] - P[i])
    return rpm_ratio * (P[j] + slope * (p - P[i]))


@kernel
def seal_leakage(c_d: float, sealed: float, width_m: float, gap_m: float, p_cushion_pa: float,
                 rho_upstream: float) -> float:
    """Leakage under a seal, cushion to atmosphere: volume flow [m³/s] at the upstream density."""
    if sealed != 0.0:
        return 0.0
    return orifice_flow(c_d, width_m * gap_m, p_cushion_pa, rho_upstream)
