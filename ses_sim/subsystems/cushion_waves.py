"""Cushion-generated waves (prototype, not registered): the water the oscillating cushion pressure pushes away.

The 2-D pressure-strip response of :mod:`ses_sim.hydro.cushion_waves` (docs/cushion_waves.md),
fitted as ``ẋ = A x + B (p_c − p_ref)``, ``V_w = beam · C x`` (strictly proper: no
algebraic loop with the cushion's adiabatic law), gives the volume V_w [m³] by which the
water under the cushion sits lower than the static depression p_ref/(ρg) the cushion
already has. The cushion's air volume must grow by V_w: this subsystem contributes
``−V_w`` to a summed signal of volume *taken* from the cushion (``volume_sum``). The
built-in cushion (:mod:`ses_sim.subsystems.cushion`) declares no such sum yet, so the
subsystem is not in the registry; see docs/cushion_waves.md ("Coupling") for the plan.

One state per fitted pole (conjugate pairs as 2×2 blocks), one stage per state, each
reading all states as a tuple (the contract's vector of signals), and one stage for
the volume. At rest every state is zero.
"""

from __future__ import annotations

import numpy as np

from ..hydro.cushion_waves import PatchStateSpace, fit_state_space, steady_volume, volume_transfer
from ..subsystem import Channel, Contribution, Stage, State, Subsystem, kernel

#: Default band of the fit [rad/s]: 1–20 rad/s about the ses35 cushion resonance (~11 rad/s).
DEFAULT_BAND = (1.0, 20.0)


@kernel
def water_volume(c, c_off: int, x) -> float:
    """V_w = Σ c_k x_k [m³] (``c`` already multiplied by the beam)."""
    acc = 0.0
    for k in range(len(x)):
        acc += c[c_off + k] * x[k]
    return acc


@kernel
def state_rate(a, a_off: int, b, b_off: int, row: float, x, p_cushion: float, p_ref: float) -> float:
    """Row ``row`` of ẋ = A x + B (p_c − p_ref) (A row-major)."""
    i = int(row)
    n = len(x)
    acc = b[b_off + i] * (p_cushion - p_ref)
    for k in range(n):
        acc += a[a_off + i * n + k] * x[k]
    return acc


def fit_for_vessel(vessel, band: tuple[float, float] = DEFAULT_BAND, n_omega: int = 300,
                   tolerance: float = 0.01, order: int | None = None) -> PatchStateSpace:
    """The fitted 2-D strip response of the vessel's cushion at its speed, per unit beam [m²/Pa]."""
    c, env = vessel.cushion, vessel.environment
    omega = np.linspace(band[0], band[1], n_omega)
    u = vessel.speed_m_s
    v, _ = volume_transfer(omega, u, c.x_aft_m, c.x_fwd_m, rho=env.rho_water_kg_m3, g=env.g_m_s2)
    dc = float(steady_volume(u, c.x_aft_m, c.x_fwd_m, rho=env.rho_water_kg_m3, g=env.g_m_s2))
    return fit_state_space(omega, v, dc, tolerance=tolerance, order=order)


class CushionWaves(Subsystem):
    """The water volume the cushion pressure oscillations displace (prototype).

    Parameters
    ----------
    vessel : Vessel
        Its cushion (ends, beam), environment and operation speed.
    fit : PatchStateSpace, optional
        A fit per unit beam [m²/Pa]; by default :func:`fit_for_vessel`.
    volume_sum : str
        The summed signal of volume taken from the cushion [m³] to which −V_w is added.
    """

    name = "cushion_waves"

    def __init__(self, vessel, fit: PatchStateSpace | None = None,
                 volume_sum: str = "cushion_volume_taken") -> None:
        super().__init__(vessel)
        self.fit = fit if fit is not None else fit_for_vessel(vessel)
        self.volume_sum = volume_sum
        self._names = tuple(f"cushion_wave_x{k}" for k in range(self.fit.order))

    def states(self):
        return tuple(State(n, "m^3/m/Pa·Pa", "state of the fitted cushion-wave response", f"d_{n}")
                     for n in self._names)

    def parameters(self):
        beam = self.vessel.cushion.beam_m
        return {"a": self.fit.a.ravel(), "b": self.fit.b, "c": beam * self.fit.c,
                "rows": np.arange(self.fit.order, dtype=float),
                # the pressure about which the states oscillate: the equilibrium's
                "p_ref": 0.0}

    def stages(self):
        rate = tuple(Stage(state_rate, ("P@a", "P@b", f"p.rows[{k}]", self._names, "p_cushion", "p.p_ref"),
                           (f"d_{n}",)) for k, n in enumerate(self._names))
        return (Stage(water_volume, ("P@c", self._names), ("v_cushion_waves",)),) + rate

    def contributions(self):
        return (Contribution("v_cushion_waves", self.volume_sum, -1.0),)

    def channels(self):
        return (Channel("v_cushion_waves", "m^3", "water pushed down under the cushion by its pressure "
                        "oscillations (2-D strip, fitted)", "air"),)

    def equilibrium_parameters(self, trial):
        return {"p_ref": trial.unknowns["p_cushion_eq"]}


def make(vessel) -> list[Subsystem]:
    """Factory for the registry, once the cushion declares ``cushion_volume_taken``."""
    return [CushionWaves(vessel)]
