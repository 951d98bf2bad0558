"""Hull hydrostatics: buoyancy of the two side hulls, linearised about the equilibrium.

``F = F0 − C η``: the buoyancy force and moment ``F0`` at the equilibrium draft and
trim are exact for the box hulls (the equilibrium solves for them), the stiffness
``C`` is the BEM mesh's at that draft (attached with the hydro file; zero until
then, and zero with the hull hydrodynamics switched off).
"""

from __future__ import annotations

import numpy as np

from ..subsystem import Channel, Contribution, Limit, Stage, Subsystem, WaveTerm, kernel


@kernel
def hull_restoring(buoyancy0: float, moment0: float, c0: float, c1: float, c2: float, c3: float,
                   heave: float, pitch: float) -> tuple[float, float]:
    """Buoyancy force [N] and pitch moment [N m] at the motions from equilibrium (C row-major)."""
    return buoyancy0 - c0 * heave - c1 * pitch, moment0 - c2 * heave - c3 * pitch


@kernel
def keel_immersion(draft: float, x_fwd: float, x_aft: float, z3: float, z5: float, zeta_fwd: float,
                   zeta_aft: float) -> tuple[float, float, float]:
    """Depth [m] of the side hulls' keel below the water at two stations (negative: out of the water).

    At x the keel lies ``draft − z3 + x z5`` below the design waterline and the water
    stands ``ζ(x)`` above it. Returns (forward, aft, the deeper of the two).
    """
    fwd = draft - z3 + x_fwd * z5 + zeta_fwd
    aft = draft - z3 + x_aft * z5 + zeta_aft
    return fwd, aft, max(fwd, aft)


def _positive_part_moments(a: float, b: float, x0: float, x1: float) -> tuple[float, float]:
    """∫ max(a + b x, 0) dx and ∫ x max(a + b x, 0) dx over [x0, x1], exactly."""
    lo, hi = x0, x1
    if b != 0.0:
        xz = -a / b
        if b > 0.0:
            lo = min(max(lo, xz), hi)
        else:
            hi = max(min(hi, xz), lo)
    elif a <= 0.0:
        return 0.0, 0.0
    m0 = a * (hi - lo) + 0.5 * b * (hi**2 - lo**2)
    m1 = 0.5 * a * (hi**2 - lo**2) + b * (hi**3 - lo**3) / 3.0
    return m0, m1


def hull_buoyancy(vessel, z3: float, z5: float) -> tuple[float, float]:
    """Buoyancy force [N] and its pitch moment [N m] of the two box hulls at heave z3, trim z5.

    The immersed depth at x is ``draft − z3 + x z5`` (clipped at zero: an emerging
    keel carries nothing). Zero when the hull hydrodynamics are switched off.
    """
    if not vessel.hydro.enabled:
        return 0.0, 0.0
    h, env = vessel.hull, vessel.environment
    m0, m1 = _positive_part_moments(h.draft_m - z3, z5, h.x_aft_m, h.x_fwd_m)
    rho_g_b = env.rho_water_kg_m3 * env.g_m_s2 * 2.0 * h.beam_m
    return rho_g_b * m0, -rho_g_b * m1


class Hydrostatics(Subsystem):
    name = "hydrostatics"

    def parameters(self):
        v = self.vessel
        return {"buoyancy0": 0.0, "moment0": 0.0, "stiffness": np.zeros(4), "draft": v.hull.draft_m,
                # the keel is checked where the wave is known, at the seal stations
                "x_fwd": v.cushion.x_fwd_m, "x_aft": v.cushion.x_aft_m,
                # with the hull hydrodynamics off there is no hull model to leave
                "keel_limit": 0.0 if v.hydro.enabled else -1e300}

    def stages(self):
        return (Stage(hull_restoring, ("p.buoyancy0", "p.moment0", "p.stiffness[0]", "p.stiffness[1]",
                                       "p.stiffness[2]", "p.stiffness[3]", "heave", "pitch"),
                      ("f_hydrostatic_heave", "f_hydrostatic_pitch")),
                Stage(keel_immersion, ("p.draft", "p.x_fwd", "p.x_aft", "z3", "z5", "wave_bow_seal",
                                       "wave_stern_seal"), ("keel_immersion_fwd", "keel_immersion_aft",
                                                            "hull_immersion")))

    def wave_terms(self):
        c = self.vessel.cushion
        return (WaveTerm("wave_bow_seal", "elevation", x_m=c.x_fwd_m),
                WaveTerm("wave_stern_seal", "elevation", x_m=c.x_aft_m))

    def limits(self):
        # a keel out of the water at one end now and then is reported (the summary); the
        # hulls out at both ends is a craft the linear hull model cannot carry
        return (Limit("hull_immersion", "the side hulls left the water (their keels clear of it at both seal "
                      "stations), where the linear hull model no longer holds: a smaller sea, or a deeper hull",
                      min_param="hydrostatics.keel_limit"),)

    def contributions(self):
        return (Contribution("f_hydrostatic_heave", "force_heave"), Contribution("f_hydrostatic_pitch", "force_pitch"))

    def channels(self):
        return (Channel("f_hydrostatic_heave", "N", "hull buoyancy", "forces"),
                Channel("f_hydrostatic_pitch", "N m", "hull buoyancy moment", "moments"),
                Channel("keel_immersion_fwd", "m", "keel depth below the water at the bow seal station", "hull"),
                Channel("keel_immersion_aft", "m", "keel depth below the water at the stern seal station", "hull"),
                Channel("hull_immersion", "m", "the deeper of the two keel depths", "hull"))

    def equilibrium_parameters(self, trial):
        f, m = hull_buoyancy(self.vessel, trial.unknowns["heave_eq"], trial.unknowns["trim_eq"])
        return {"buoyancy0": f, "moment0": m}


def make(vessel) -> list[Subsystem]:
    return [Hydrostatics(vessel)]
