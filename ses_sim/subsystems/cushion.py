"""Cushion plenum: air mass, volume, pressure and lift of the cushion (Moulijn 1997, eq. 3–10).

The state is the cushion's air mass; the adiabatic law gives the pressure from mass
and volume. The volume is the footprint times the air height above the depressed
inner water level, less the incident wave under the footprint and the volumes other
subsystems take from it (the summed signal ``cushion_volume_taken``: the stern bag's,
and the cushion-generated waves' with ``cushion.water_response = "strip2d"`` or ``"patch3d"``). The
footprint runs from the bag's lower edge to the forward end the bow fingers give
(longer when they bend back). The uniform pressure lifts the craft at the footprint's
centroid. Air flows in and out through the summed signal
``mdot_cushion``, to which fans and the bag's feed holes contribute; the seal gaps
and vent valves add their volume flows to ``q_outflow_cushion``, which leaves at the
cushion's outflow density.
"""

from __future__ import annotations

from ..errors import EquilibriumError
from ..plenum import air_density, excess_pressure
from ..subsystem import Channel, Contribution, Limit, Stage, State, Subsystem, Unknown, WaveTerm, kernel


def pressure_guess(vessel) -> float:
    """Start of the equilibrium search for the plenum pressures [Pa]: a cushion fan's design point, else 80 % of the weight."""
    fan_p = [f.p0_pa for f in vessel.fans if f.feeds == "cushion" and f.p0_pa is not None]
    if fan_p:
        return fan_p[0]
    return 0.8 * vessel.mass.mass_kg * vessel.environment.g_m_s2 / (vessel.cushion.beam_m * vessel.cushion.length_m)


def mass_flow_scale(vessel) -> float:
    """Scale of the plenums' mass-balance residuals [kg/s]: the fans' air at their first table point."""
    return max(sum(f.table()[0][0] for f in vessel.fans) * vessel.environment.rho_air_kg_m3, 1.0)


@kernel
def wet_deck_clearance(wet_deck: float, depression: float, x_fwd: float, x_aft: float, z3: float, z5: float,
                       zeta_fwd: float, zeta_aft: float) -> float:
    """Least height [m] of the wet deck above the water inside the cushion, at its two ends (negative: immersed).

    The deck is at ``h + z3 − x z5`` above the design waterline; the inner water at
    ``ζ(x)`` less the depression the cushion pressure keeps.
    """
    return min(wet_deck + z3 - x_fwd * z5 - zeta_fwd + depression,
               wet_deck + z3 - x_aft * z5 - zeta_aft + depression)


@kernel
def outflow_mass(rho_outflow: float, q_outflow: float) -> float:
    """Mass flow [kg/s] of the summed cushion-to-atmosphere volume flow at the outflow density."""
    return rho_outflow * q_outflow


@kernel
def cushion_air(x_aft: float, x_bow_edge: float, beam: float, wet_deck: float, depression: float,
                v_min: float, p_ambient: float, rho_air: float, kappa: float, x_fwd: float, z3: float,
                z5: float, wave_integral: float, wave_bow: float, volume_taken: float,
                air_mass: float) -> tuple[float, float, float, float, float, float, float, float]:
    """Footprint, volume, density and pressure of the cushion, and its lift.

    The strip the bent-back fingers add (``x_bow_edge .. x_fwd``) is short against a
    wavelength: its wave integral takes the elevation at the edge.

    Returns
    -------
    (area [m²], centroid x [m], volume [m³], density [kg/m³], excess pressure [Pa],
    density of the air that leaves [kg/m³], lift [N], its pitch moment [N m, bow down +]).
    """
    area = beam * (x_fwd - x_aft)
    x_c = 0.5 * (x_fwd + x_aft)
    wave_volume = wave_integral + beam * (x_fwd - x_bow_edge) * wave_bow
    volume = area * (wet_deck + depression + z3 - x_c * z5) - wave_volume - volume_taken
    volume = max(volume, v_min)
    rho = air_mass / volume
    p = excess_pressure(rho, p_ambient, rho_air, kappa)
    rho_out = rho if p >= 0.0 else rho_air
    lift = p * area
    return area, x_c, volume, rho, p, rho_out, lift, -lift * x_c


class Cushion(Subsystem):
    name = "cushion"

    def states(self):
        return (State("air_mass_cushion", "kg", "air mass in the cushion", "mdot_cushion"),)

    def parameters(self):
        v = self.vessel
        env, c = v.environment, v.cushion
        return {
            "x_aft": c.x_aft_m, "x_bow_edge": c.x_fwd_m, "beam": c.beam_m, "wet_deck": c.wet_deck_height_m,
            "depression": 0.0,  # inner water level below the outer one, p_c0/(ρ g) [m]: set by the equilibrium
            # a floor that keeps trial states of the equilibrium search finite; the
            # equilibrium sets the run's stopping volume from the rest volume
            "v_min": 1e-3 * c.beam_m * c.length_m * c.wet_deck_height_m,
            "p_ambient": env.p_ambient_pa, "rho_air": env.rho_air_kg_m3, "kappa": env.kappa,
            "deck_limit": 0.0,
        }

    def stages(self):
        return (Stage(cushion_air, ("p.x_aft", "p.x_bow_edge", "p.beam", "p.wet_deck", "p.depression", "p.v_min",
                                    "p.p_ambient", "p.rho_air", "p.kappa", "x_cushion_fwd", "z3", "z5",
                                    "cushion_wave_integral", "water_bow_seal", "cushion_volume_taken",
                                    "air_mass_cushion"),
                      ("cushion_area", "cushion_x_centroid", "v_cushion", "rho_cushion", "p_cushion",
                       "rho_cushion_outflow", "f_cushion_heave", "f_cushion_pitch")),
                Stage(outflow_mass, ("rho_cushion_outflow", "q_outflow_cushion"), ("mdot_outflow_cushion",)),
                Stage(wet_deck_clearance, ("p.wet_deck", "p.depression", "p.x_bow_edge", "p.x_aft", "z3", "z5",
                                           "water_bow_seal", "water_stern_seal"), ("wet_deck_clearance",)))

    def sums(self):
        # q_outflow_cushion: volume flows from the cushion to the atmosphere (seal gaps,
        # vents), all at the cushion's outflow density
        # cushion_volume_taken: volumes that are not the cushion's air (the stern bag's; the
        # water its pressure pushes down, with cushion.water_response = "strip2d" or "patch3d", negative)
        # water_bow_seal, water_stern_seal: the water surface at the cushion's ends, which the seal
        # gaps and the wet deck see: the incident wave, plus the cushion-generated waves' end
        # elevations with cushion.seal_water = "cushion_waves"
        return ("mdot_cushion", "q_outflow_cushion", "q_fan_cushion", "mdot_fan_cushion", "cushion_volume_taken",
                "water_bow_seal", "water_stern_seal")

    def contributions(self):
        return (Contribution("f_cushion_heave", "force_heave"), Contribution("f_cushion_pitch", "force_pitch"),
                Contribution("mdot_outflow_cushion", "mdot_cushion", -1.0),
                Contribution("wave_bow_seal", "water_bow_seal"), Contribution("wave_stern_seal", "water_stern_seal"))

    def wave_terms(self):
        c = self.vessel.cushion
        return (WaveTerm("cushion_wave_integral", "area_integral", x_aft_m=c.x_aft_m, x_fwd_m=c.x_fwd_m,
                         beam_m=c.beam_m),
                WaveTerm("wave_bow_seal", "elevation", x_m=c.x_fwd_m),
                WaveTerm("wave_stern_seal", "elevation", x_m=c.x_aft_m))

    def channels(self):
        return (
            Channel("p_cushion", "Pa", "cushion excess pressure", "pressures"),
            Channel("v_cushion", "m^3", "cushion air volume", "air"),
            Channel("air_mass_cushion", "kg", "air mass in the cushion", "air"),
            Channel("cushion_area", "m^2", "cushion water-surface footprint", "air"),
            Channel("cushion_x_centroid", "m", "x of the footprint centroid", "air"),
            Channel("q_fan_cushion", "m^3/s", "volume flow of the cushion fans at inlet density", "flows"),
            Channel("mdot_fan_cushion", "kg/s", "air mass flow of the cushion fans", "flows"),
            Channel("f_cushion_heave", "N", "cushion pressure force, up positive", "forces"),
            Channel("f_cushion_pitch", "N m", "cushion pressure moment, bow down positive", "moments"),
            Channel("wet_deck_clearance", "m", "least wet-deck height above the water in the cushion, at its ends",
                    "hull"),
        )

    def limits(self):
        return (Limit("wet_deck_clearance", "the wet deck entered the water (at an end of the cushion): a smaller "
                      "sea, or a higher wet deck", min_param="cushion.deck_limit"),
                Limit("v_cushion", "the cushion volume collapsed (wet-deck contact with the water)",
                      min_param="cushion.v_min"))

    # --- equilibrium ----------------------------------------------------------------

    def closed(self) -> bool:
        """True when no fan draws from the atmosphere (then the seals must be sealed)."""
        v = self.vessel
        sealed = v.bow_seal.sealed and v.stern_seal.sealed
        from_atmosphere = any(f.draws_from == "atmosphere" for f in v.fans)
        if not from_atmosphere and not sealed:
            raise EquilibriumError(
                f"{v.name}: the cushion leaks under its seals but no fan draws from the atmosphere: "
                "add a fan (draws_from = \"atmosphere\") or set bow_seal.sealed and stern_seal.sealed"
            )
        return not from_atmosphere

    def unknowns(self):
        self.closed()  # refuses a leaking cushion with no fan before any search
        p = pressure_guess(self.vessel)
        return (Unknown("p_cushion_eq", p, p),)

    def equilibrium_parameters(self, trial):
        env = self.vessel.environment
        return {"depression": trial.unknowns["p_cushion_eq"] / (env.rho_water_kg_m3 * env.g_m_s2)}

    def rest_state(self, trial):
        env = self.vessel.environment
        rho = air_density(trial.unknowns["p_cushion_eq"], env.p_ambient_pa, env.rho_air_kg_m3, env.kappa)
        return {"air_mass_cushion": rho * trial.outputs["v_cushion"]}

    def residuals(self, trial, derivative):
        # a closed cushion has no flow balance: it holds the air that floats the craft at z3 = 0
        if self.closed():
            return (trial.unknowns["heave_eq"],)
        return (derivative["air_mass_cushion"] / mass_flow_scale(self.vessel),)

    def after_equilibrium(self, trial):
        # the run stops when the cushion volume falls below 2 % of its rest value
        return {"v_min": 0.02 * trial.outputs["v_cushion"]}


def make(vessel) -> list[Subsystem]:
    return [Cushion(vessel)]
