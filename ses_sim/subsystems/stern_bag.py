"""Stern bag seal, the simple model: fixed volumes, hull-fixed lower edge (kernels in :mod:`ses_sim.seals.bag`).

The bag's volumes go to the bag plenum (its pressure) and the cushion (the volume it
takes); its contact with the water pushes the hull up at the edge; its gap leaks
cushion air.
"""

from __future__ import annotations

import math

from ses_sim.seals.bag import simple_bag_contact, simple_bag_volumes

from ..plenum import seal_leakage
from ..subsystem import Channel, Contribution, Stage, Subsystem, WaveTerm


def bag_geometry(vessel) -> tuple[float, float, float]:
    """(x of the bag's lower edge [m], its height above the design waterline [m], tan of the bottom slope β).

    The one source of the bag geometry: the time loop and the logged seal outline use it.
    """
    return vessel.cushion.x_aft_m, vessel.stern_seal.edge_height_m, math.tan(math.radians(vessel.stern_seal.contact_slope_deg))


class SternBag(Subsystem):
    name = "stern_bag"

    def parameters(self):
        s, c = self.vessel.stern_seal, self.vessel.cushion
        x_edge, edge_height, tan_slope = bag_geometry(self.vessel)
        return {
            "x_edge": x_edge, "width": c.beam_m, "edge_height": edge_height,
            "bag_volume": s.bag_volume_m3, "cushion_volume_taken": s.cushion_volume_taken_m3,
            "cot_slope": 1.0 / tan_slope,
            "max_contact": s.max_contact_length_m, "c_d": s.c_d, "sealed": float(s.sealed),
        }

    def stages(self):
        return (
            Stage(simple_bag_volumes, ("p.bag_volume", "p.cushion_volume_taken"), ("v_bag", "bag_cushion_volume")),
            Stage(simple_bag_contact, ("p.x_edge", "p.width", "p.cot_slope", "p.max_contact", "p.edge_height",
                                       "z3", "z5", "water_stern_seal", "p_bag"),
                  ("gap_stern", "bag_contact_length", "f_seal_heave", "f_seal_pitch")),
            Stage(seal_leakage, ("p.c_d", "p.sealed", "p.width", "gap_stern", "p_cushion", "rho_cushion_outflow"),
                  ("q_leak_stern",)),
        )

    def contributions(self):
        return (Contribution("f_seal_heave", "force_heave"), Contribution("f_seal_pitch", "force_pitch"),
                Contribution("q_leak_stern", "q_outflow_cushion"),
                Contribution("bag_cushion_volume", "cushion_volume_taken"))

    def wave_terms(self):
        return (WaveTerm("wave_stern_seal", "elevation", x_m=self.vessel.cushion.x_aft_m),)

    def channels(self):
        return (
            Channel("v_bag", "m^3", "bag air volume", "air"),
            Channel("wave_stern_seal", "m", "incident wave elevation at the stern seal edge", "waves"),
            Channel("gap_stern", "m", "leakage gap under the stern bag", "seals"),
            Channel("bag_contact_length", "m", "length of the bag lying on the water", "seals"),
            Channel("q_leak_stern", "m^3/s", "leakage under the stern seal at upstream density", "flows"),
            Channel("f_seal_heave", "N", "stern seal force on the hull", "forces"),
            Channel("f_seal_pitch", "N m", "stern seal moment", "moments"),
        )


def make(vessel) -> list[Subsystem]:
    return [SternBag(vessel)]
