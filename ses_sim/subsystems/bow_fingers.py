"""Bow finger seal: gap, bend-back and leakage (kernels in :mod:`ses_sim.seals.finger`).

With the water above the finger tips the fingers bend back and the cushion's
forward end moves forward along the finger line (``x_cushion_fwd``), which the
cushion plenum uses for its footprint and pressure centre; with the water below, the
gap leaks cushion air.
"""

from __future__ import annotations

import math

from ses_sim.seals.finger import finger_seal

from ..plenum import seal_leakage
from ..subsystem import Channel, Contribution, Stage, Subsystem, WaveTerm


def finger_geometry(vessel) -> tuple[float, float, float]:
    """(x of the finger tips [m], their height above the design waterline [m], cot of the finger angle).

    The one source of the finger geometry: the time loop and the logged seal outline use it.
    """
    return (vessel.cushion.x_fwd_m, vessel.bow_seal.edge_height_m,
            1.0 / math.tan(math.radians(vessel.bow_seal.finger_angle_deg)))


class BowFingers(Subsystem):
    name = "bow_fingers"

    def parameters(self):
        s, c = self.vessel.bow_seal, self.vessel.cushion
        x_edge, edge_height, cot_angle = finger_geometry(self.vessel)
        return {"x_edge": x_edge, "cot_angle": cot_angle, "edge_height": edge_height, "c_d": s.c_d,
                "sealed": float(s.sealed), "width": c.beam_m}

    def stages(self):
        return (
            Stage(finger_seal, ("p.x_edge", "p.cot_angle", "p.edge_height", "z3", "z5", "water_bow_seal"),
                  ("gap_bow", "bow_immersion", "x_cushion_fwd")),
            Stage(seal_leakage, ("p.c_d", "p.sealed", "p.width", "gap_bow", "p_cushion", "rho_cushion_outflow"),
                  ("q_leak_bow",)),
        )

    def contributions(self):
        return (Contribution("q_leak_bow", "q_outflow_cushion"),)

    def wave_terms(self):
        return (WaveTerm("wave_bow_seal", "elevation", x_m=self.vessel.cushion.x_fwd_m),)

    def channels(self):
        return (
            Channel("wave_bow_seal", "m", "incident wave elevation at the bow seal edge", "waves"),
            Channel("gap_bow", "m", "leakage gap under the bow fingers", "seals"),
            Channel("bow_immersion", "m", "water height above the finger tips", "seals"),
            Channel("q_leak_bow", "m^3/s", "leakage under the bow seal at upstream density", "flows"),
        )


def make(vessel) -> list[Subsystem]:
    return [BowFingers(vessel)]
