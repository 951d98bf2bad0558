"""Rigid body: heave and pitch of the whole craft (Cummins 1962; Moulijn 1997, eq. 1–2).

``(M + A∞) η̈ = Σ F``: the forces of every other subsystem arrive through the summed
signals ``force_heave`` and ``force_pitch``; gravity is this subsystem's own
contribution. Motions are measured from the static equilibrium, whose heave and trim
relative to the design waterline are this subsystem's equilibrium unknowns. Pitch is
bow down positive; the vertical motion of a hull point at x is ``η3 − x η5``.
"""

from __future__ import annotations

import numpy as np

from ..hull_geometry import hull_extent
from ..subsystem import Channel, Contribution, Limit, Stage, State, Subsystem, Unknown, WaveTerm, kernel

#: the run stops when the motions leave this range
MAX_HEAVE_M = 20.0
MAX_PITCH_RAD = 0.5


@kernel
def pose(z3_eq: float, z5_eq: float, weight: float, mg_zg: float, heave: float,
         pitch: float) -> tuple[float, float, float, float]:
    """Heave and trim from the design waterline, and the gravity force and moment.

    Gravity acts at the CG, ``z_G`` above the waterline: turning the craft by ``z5``
    moves it forward by ``z_G z5``, a bow-down moment ``m g z_G z5``.
    """
    z5 = z5_eq + pitch
    return z3_eq + heave, z5, -weight, mg_zg * z5


@kernel
def dynamics(m0: float, m1: float, m2: float, m3: float, x_bow_m: float, x_stern_m: float,
             force_heave: float, force_pitch: float) -> tuple[float, float, float, float, float]:
    """Accelerations from ``(M + A∞)⁻¹`` (entries m0..m3, row-major) and the summed forces.

    Returns heave and pitch acceleration and the vertical accelerations at the bow
    end, the CG and the stern end of the hulls.
    """
    a3 = m0 * force_heave + m1 * force_pitch
    a5 = m2 * force_heave + m3 * force_pitch
    return a3, a5, a3 - x_bow_m * a5, a3, a3 - x_stern_m * a5


def rigid_body_mass_matrix(vessel) -> np.ndarray:
    """Heave–pitch mass matrix about the body origin [kg, kg m²].

    The pitch inertia about the origin on the waterline is ``m (k_yy² + z_G²)``; the
    CG lies at x = 0, so there is no heave–pitch mass coupling.
    """
    m = vessel.mass.mass_kg
    return np.diag([m, m * (vessel.mass.kyy_m**2 + vessel.mass.zg_m**2)])


class RigidBody(Subsystem):
    name = "rigid_body"
    dof_velocities = ("heave_velocity", "pitch_rate")

    def states(self):
        return (
            State("heave", "m", "heave η3 from equilibrium, up positive", "heave_velocity"),
            State("pitch", "rad", "pitch η5 from equilibrium, bow down positive", "pitch_rate"),
            State("heave_velocity", "m/s", "dη3/dt", "heave_acceleration"),
            State("pitch_rate", "rad/s", "dη5/dt, bow down positive", "pitch_acceleration"),
        )

    def parameters(self):
        v = self.vessel
        weight = v.mass.mass_kg * v.environment.g_m_s2
        return {
            "z3_eq": 0.0,  # equilibrium heave from the design waterline [m]
            "z5_eq": 0.0,  # equilibrium trim [rad]
            "weight": weight,
            "mg_zg": weight * v.mass.zg_m,
            "minv": np.linalg.inv(rigid_body_mass_matrix(v)).ravel(),  # (M + A∞)⁻¹ once the hull is attached
            "x_bow_end": hull_extent(v).x_fwd_m,
            "x_stern_end": hull_extent(v).x_aft_m,
        }

    def stages(self):
        return (
            Stage(pose, ("p.z3_eq", "p.z5_eq", "p.weight", "p.mg_zg", "heave", "pitch"),
                  ("z3", "z5", "f_gravity_heave", "f_gravity_pitch")),
            Stage(dynamics, ("p.minv[0]", "p.minv[1]", "p.minv[2]", "p.minv[3]", "p.x_bow_end", "p.x_stern_end",
                             "force_heave", "force_pitch"),
                  ("heave_acceleration", "pitch_acceleration", "acc_bow", "acc_cg", "acc_stern")),
        )

    def sums(self):
        return ("force_heave", "force_pitch")

    def contributions(self):
        return (Contribution("f_gravity_heave", "force_heave"), Contribution("f_gravity_pitch", "force_pitch"))

    def wave_terms(self):
        return (WaveTerm("wave_cg", "elevation", x_m=0.0),)

    def channels(self):
        return (
            Channel("heave", "m", "heave η3 from equilibrium, up positive", "motions"),
            Channel("pitch", "rad", "pitch η5 from equilibrium, bow down positive", "motions"),
            Channel("heave_velocity", "m/s", "dη3/dt", "velocities"),
            Channel("pitch_rate", "rad/s", "dη5/dt, bow down positive", "velocities"),
            Channel("heave_acceleration", "m/s^2", "d²η3/dt²", "accelerations"),
            Channel("pitch_acceleration", "rad/s^2", "d²η5/dt²", "accelerations"),
            Channel("acc_bow", "m/s^2", "vertical acceleration at the bow end of the hulls", "accelerations"),
            Channel("acc_cg", "m/s^2", "vertical acceleration at the CG", "accelerations"),
            Channel("acc_stern", "m/s^2", "vertical acceleration at the stern end of the hulls", "accelerations"),
            Channel("wave_cg", "m", "incident wave elevation at x = 0", "waves"),
        )

    def limits(self):
        return (Limit("heave", f"the heave left the physical range (|heave| > {MAX_HEAVE_M:g} m): a smaller sea, or "
                      "check the vessel's lift (fans, seals)", max_abs=MAX_HEAVE_M),
                Limit("pitch", f"the pitch left the physical range (|pitch| > {MAX_PITCH_RAD:g} rad): check the "
                      "vessel's pitch stability (zg_m, kyy_m, the cushion's pressure centre)", max_abs=MAX_PITCH_RAD))

    def unknowns(self):
        return (Unknown("heave_eq", 1.0, 0.0), Unknown("trim_eq", 1e-2, 0.0))

    def equilibrium_parameters(self, trial):
        return {"z3_eq": trial.unknowns["heave_eq"], "z5_eq": trial.unknowns["trim_eq"]}

    def residuals(self, trial, derivative):
        g = self.vessel.environment.g_m_s2
        return (derivative["heave_velocity"] / g, derivative["pitch_rate"] * hull_extent(self.vessel).length_m / g)


def make(vessel) -> list[Subsystem]:
    return [RigidBody(vessel)]
