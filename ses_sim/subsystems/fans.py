"""Fans: one subsystem per fan, feeding the cushion or the bag from the atmosphere or the cushion.

A fan's volume flow is at its inlet density; its mass flow leaves the plenum it
draws from and enters the one it feeds (backflow, ``Q < 0``, carries the fed
plenum's air). The characteristic, fan laws and extrapolation are in
:func:`ses_sim.plenum.fan_flow`.
"""

from __future__ import annotations

from ..plenum import fan_flow, fan_table
from ..subsystem import Contribution, Stage, Subsystem, kernel


@kernel
def fan(P, offset: int, n_points: float, rpm_ratio: float, from_atmosphere: float, rho_air: float,
        p_to: float, rho_to: float, p_cushion: float, rho_cushion: float) -> tuple[float, float]:
    """(volume flow [m³/s at inlet density], mass flow [kg/s]) into the fed plenum."""
    from_atm = from_atmosphere != 0.0
    p_from = 0.0 if from_atm else p_cushion
    rho_from = rho_air if from_atm else rho_cushion
    q = fan_flow(P, offset, int(n_points), rpm_ratio, p_to - p_from, rho_from / rho_air)
    mdot = rho_from * q if q >= 0.0 else rho_to * q
    return q, mdot


class Fan(Subsystem):
    def __init__(self, vessel, index: int) -> None:
        super().__init__(vessel, f"fan_{index}")
        self.config = vessel.fans[index]
        self.plenum = "cushion" if self.config.feeds == "cushion" else "bag"

    def parameters(self):
        table = fan_table(self.config)
        return {"n_points": table.size // 2, "rpm_ratio": self.config.rpm_ratio,
                "from_atmosphere": float(self.config.draws_from == "atmosphere"),
                "rho_air": self.vessel.environment.rho_air_kg_m3, "table": table}

    def stages(self):
        return (Stage(fan, ("P@table", "p.n_points", "p.rpm_ratio", "p.from_atmosphere", "p.rho_air",
                            f"p_{self.plenum}", f"rho_{self.plenum}", "p_cushion", "rho_cushion"),
                      (f"q_{self.name}", f"mdot_{self.name}")),)

    def contributions(self):
        q, mdot = f"q_{self.name}", f"mdot_{self.name}"
        out = [Contribution(q, f"q_fan_{self.plenum}"), Contribution(mdot, f"mdot_fan_{self.plenum}"),
               Contribution(mdot, f"mdot_{self.plenum}")]
        if self.config.draws_from == "cushion":
            out.append(Contribution(mdot, "mdot_cushion", -1.0))
        return tuple(out)


def make(vessel) -> list[Subsystem]:
    return [Fan(vessel, i) for i in range(len(vessel.fans))]
