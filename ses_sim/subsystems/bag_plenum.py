"""Bag plenum: the stern bag's air mass and pressure, and its feed holes into the cushion.

Fed by the bag fans (summed signal ``mdot_bag``); the feed holes are orifices
between bag and cushion at the density of the side the air leaves.
"""

from __future__ import annotations

from ..plenum import air_density, excess_pressure, orifice_flow
from ..subsystem import Channel, Contribution, Stage, State, Subsystem, Unknown, kernel
from .cushion import mass_flow_scale, pressure_guess


@kernel
def bag_air(p_ambient: float, rho_air: float, kappa: float, air_mass: float, volume: float) -> tuple[float, float]:
    """(density [kg/m³], excess pressure [Pa]) of the bag."""
    rho = air_mass / volume
    return rho, excess_pressure(rho, p_ambient, rho_air, kappa)


@kernel
def feed_holes(area: float, c_d: float, p_bag: float, p_cushion: float, rho_bag: float,
               rho_cushion: float) -> tuple[float, float]:
    """Bag-to-cushion flow through the feed holes: (volume flow [m³/s], mass flow [kg/s])."""
    dp = p_bag - p_cushion
    rho = rho_bag if dp >= 0.0 else rho_cushion
    q = orifice_flow(c_d, area, dp, rho)
    return q, rho * q


class BagPlenum(Subsystem):
    name = "bag_plenum"

    def states(self):
        return (State("air_mass_bag", "kg", "air mass in the bag", "mdot_bag"),)

    def parameters(self):
        env, s = self.vessel.environment, self.vessel.stern_seal
        return {"p_ambient": env.p_ambient_pa, "rho_air": env.rho_air_kg_m3, "kappa": env.kappa,
                "feed_area": s.feed_hole_area_m2, "feed_c_d": s.feed_hole_c_d}

    def stages(self):
        return (
            Stage(bag_air, ("p.p_ambient", "p.rho_air", "p.kappa", "air_mass_bag", "v_bag"), ("rho_bag", "p_bag")),
            Stage(feed_holes, ("p.feed_area", "p.feed_c_d", "p_bag", "p_cushion", "rho_bag", "rho_cushion"),
                  ("q_bag_to_cushion", "mdot_feed")),
        )

    def sums(self):
        return ("mdot_bag", "q_fan_bag", "mdot_fan_bag")

    def contributions(self):
        return (Contribution("mdot_feed", "mdot_cushion"), Contribution("mdot_feed", "mdot_bag", -1.0))

    def channels(self):
        return (
            Channel("p_bag", "Pa", "bag excess pressure", "pressures"),
            Channel("air_mass_bag", "kg", "air mass in the bag", "air"),
            Channel("q_fan_bag", "m^3/s", "volume flow of the bag fans at inlet density", "flows"),
            Channel("q_bag_to_cushion", "m^3/s", "feed-hole flow from bag to cushion at upstream density", "flows"),
            Channel("mdot_fan_bag", "kg/s", "air mass flow of the bag fans", "flows"),
        )

    # --- equilibrium: a closed bag (no fan, no feed holes) is given the cushion's pressure
    def closed(self) -> bool:
        v = self.vessel
        return not any(f.feeds == "bag" for f in v.fans) and v.stern_seal.feed_hole_area_m2 == 0.0

    def unknowns(self):
        p = pressure_guess(self.vessel)
        return (Unknown("p_bag_eq", p, 1.1 * p),)

    def rest_state(self, trial):
        env = self.vessel.environment
        rho = air_density(trial.unknowns["p_bag_eq"], env.p_ambient_pa, env.rho_air_kg_m3, env.kappa)
        return {"air_mass_bag": rho * trial.outputs["v_bag"]}

    def residuals(self, trial, derivative):
        if self.closed():
            return ((trial.unknowns["p_bag_eq"] - trial.unknowns["p_cushion_eq"]) / pressure_guess(self.vessel),)
        return (derivative["air_mass_bag"] / mass_flow_scale(self.vessel),)


def make(vessel) -> list[Subsystem]:
    return [BagPlenum(vessel)]
