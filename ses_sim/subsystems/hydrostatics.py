"""Hull hydrostatics: buoyancy of the two side hulls, linear or over the instantaneous wetted hull.

``hull.restoring = "linear"``: ``F = F0 − C η``. The buoyancy force and moment ``F0``
at the equilibrium draft and trim come from the hull's section table
(:mod:`ses_sim.hydro.geometry`; the equilibrium solves for them), the stiffness ``C``
is the BEM mesh's at that draft (attached with the hydro file; zero until then, and
zero with the hull hydrodynamics switched off).

``hull.restoring = "nonlinear"``: the hydrostatic and incident-wave pressure under the
wave surface, summed over the table's stations at every stage (docs/model.md, "Hull
geometry and nonlinear restoring"); the excitation then keeps only what the BEM adds
to that (:func:`ses_sim.hull.wave_excitation`).
"""

from __future__ import annotations

import numpy as np

from ..hull_geometry import section_table
from ..hydro.geometry import restoring, waterline_breadth
from ..subsystem import Channel, Contribution, Limit, Stage, Subsystem, WaveTerm, kernel

#: prefix of the wave terms at the section table's stations (nonlinear restoring)
STATION_WAVE = "wave_hull_station_"


@kernel
def hull_restoring(buoyancy0: float, moment0: float, c0: float, c1: float, c2: float, c3: float,
                   heave: float, pitch: float) -> tuple[float, float]:
    """Buoyancy force [N] and pitch moment [N m] at the motions from equilibrium (C row-major)."""
    return buoyancy0 - c0 * heave - c1 * pitch, moment0 - c2 * heave - c3 * pitch


@kernel
def hull_restoring_nonlinear(P, table: int, w, columns, rho_g: float, buoyancy0: float,
                             z3: float, z5: float, heave: float, pitch: float) -> tuple[float, float, float]:
    """Buoyancy force [N] and pitch moment [N m] over the wetted hull under the wave, and how far the force
    departs from its linearisation about the equilibrium [N].

    ``P[table:]`` is :meth:`ses_sim.hydro.geometry.SectionTable.packed` followed by the
    waterline breadth at each station at rest; ``w[columns[i]]`` is the wave at station i.
    Within a level cell the breadth is constant, so area and moment are exact there
    (:func:`ses_sim.hydro.geometry.restoring` is the same sum, vectorised).
    """
    n_x = int(P[table])
    n_z = int(P[table + 1])
    z0 = P[table + 2]
    dz = P[table + 3]
    scale = rho_g * P[table + 4]
    x0 = table + 5
    a0 = x0 + n_x
    q0 = a0 + n_x * n_z
    b0 = q0 + n_x * n_z
    half_t2 = 0.5 * z5 * z5
    force = 0.0
    moment = 0.0
    linear = 0.0
    for i in range(n_x):
        x = P[x0 + i]
        zeta = w[columns[i]]
        linear += P[b0 + i] * (zeta - heave + x * pitch)
        level = zeta - z3 + x * z5
        u = (level - z0) / dz
        if u <= 0.0:
            continue
        row = i * n_z
        if u >= n_z - 1:
            area = P[a0 + row + n_z - 1]
            first = P[q0 + row + n_z - 1]
            b = 0.0
        else:
            j = int(u)
            t = (u - j) * dz
            zj = z0 + j * dz
            aj = P[a0 + row + j]
            b = (P[a0 + row + j + 1] - aj) / dz
            area = aj + b * t
            first = P[q0 + row + j] + b * 0.5 * ((zj + t) * (zj + t) - zj * zj)
        force += area + half_t2 * level * b
        moment += x * area + z5 * first + half_t2 * x * level * b
    force *= scale
    return force, -scale * moment, force - (buoyancy0 + scale * linear)


@kernel
def keel_immersion(keel_fwd_end: float, keel_bow_seal: float, keel_stern_seal: float, keel_aft_end: float,
                   x_fwd_end: float, x_bow_seal: float, x_stern_seal: float, x_aft_end: float, z3: float, z5: float,
                   zeta_fwd_end: float, zeta_bow_seal: float, zeta_stern_seal: float,
                   zeta_aft_end: float) -> tuple[float, float, float, float, float, float]:
    """Depth [m] of the side hulls' keel below the water (negative: out of it) at the hull's fore and aft
    stations and the seal stations.

    At x the keel lies ``T(x) − z3 + x z5`` below the design waterline (``T(x)`` its
    depth at rest there) and the water stands ``ζ(x)`` above it. Returns (fore, bow
    seal, stern seal, aft, the least of the four, the deepest).
    """
    fwd = keel_fwd_end - z3 + x_fwd_end * z5 + zeta_fwd_end
    bow = keel_bow_seal - z3 + x_bow_seal * z5 + zeta_bow_seal
    stern = keel_stern_seal - z3 + x_stern_seal * z5 + zeta_stern_seal
    aft = keel_aft_end - z3 + x_aft_end * z5 + zeta_aft_end
    return fwd, bow, stern, aft, min(fwd, bow, stern, aft), max(fwd, bow, stern, aft)


#: the keel's fore and aft check stations are the outermost of the section table whose keel lies at least this
#: share of the hull's draft deep at rest (a raked stem's last sliver of hull would stop a run on any rise)
END_STATION_DEPTH_SHARE = 0.5


def hull_buoyancy(vessel, z3: float, z5: float) -> tuple[float, float]:
    """Buoyancy force [N] and its pitch moment [N m] of the side hulls in calm water at heave z3, trim z5.

    From the hull's section table (an emerging keel carries nothing). Zero when the
    hull hydrodynamics are switched off.
    """
    if not vessel.hydro.enabled:
        return 0.0, 0.0
    env = vessel.environment
    force, moment, _ = restoring(section_table(vessel), z3, z5, 0.0, env.rho_water_kg_m3, env.g_m_s2)
    return force, moment


class Hydrostatics(Subsystem):
    name = "hydrostatics"

    @property
    def nonlinear(self) -> bool:
        return self.vessel.hull.restoring == "nonlinear" and self.vessel.hydro.enabled

    @property
    def keel_stations(self) -> np.ndarray:
        """x [m] where the keel is checked: fore, the bow seal, the stern seal, aft (:attr:`keel_depths`)."""
        return self._keel_checks()[0]

    @property
    def keel_depths(self) -> np.ndarray:
        """Keel depth at rest below the design waterline [m] at :attr:`keel_stations`: fore and aft the
        outermost stations of the section table at least :data:`END_STATION_DEPTH_SHARE` of the draft deep,
        at the seals the table's nearest station."""
        return self._keel_checks()[1]

    def _keel_checks(self) -> tuple[np.ndarray, np.ndarray]:
        table, c = section_table(self.vessel), self.vessel.cushion
        depth = -table.keel_z_m
        deep = np.flatnonzero(depth >= END_STATION_DEPTH_SHARE * depth.max())
        at_seals = np.abs(table.x_m[None, :] - np.array([c.x_fwd_m, c.x_aft_m])[:, None]).argmin(axis=1)
        x = np.array([table.x_m[deep[-1]], c.x_fwd_m, c.x_aft_m, table.x_m[deep[0]]])
        return x, np.array([depth[deep[-1]], depth[at_seals[0]], depth[at_seals[1]], depth[deep[0]]])

    def parameters(self):
        v = self.vessel
        linear = v.hydro.enabled and not self.nonlinear
        out = {"buoyancy0": 0.0, "moment0": 0.0, "stiffness": np.zeros(4),
               "keel_station_x": self.keel_stations, "keel_depth": self.keel_depths,
               # with the hull hydrodynamics off there is no hull model to leave; the
               # nonlinear restoring carries a hull out of the water
               "keel_limit": 0.0 if linear else -1e300,
               "keel_end_limit": 0.0 if linear and v.hull.keel_emergence == "stop" else -1e300}
        if self.nonlinear:
            table = section_table(v)
            # the breadths at rest follow the table; the equilibrium sets them
            out.update(table=np.concatenate([table.packed(), np.zeros(table.x_m.size)]),
                       rho_g=v.environment.rho_water_kg_m3 * v.environment.g_m_s2)
        return out

    def stages(self):
        if self.nonlinear:
            restoring_stage = Stage(hull_restoring_nonlinear, ("P@table", f"W@{STATION_WAVE}", "p.rho_g",
                                                               "p.buoyancy0", "z3", "z5", "heave", "pitch"),
                                    ("f_hydrostatic_heave", "f_hydrostatic_pitch", "f_hydrostatic_nonlinear"))
        else:
            restoring_stage = Stage(hull_restoring, ("p.buoyancy0", "p.moment0", "p.stiffness[0]", "p.stiffness[1]",
                                                     "p.stiffness[2]", "p.stiffness[3]", "heave", "pitch"),
                                    ("f_hydrostatic_heave", "f_hydrostatic_pitch"))
        return (restoring_stage,
                Stage(keel_immersion, (*(f"p.keel_depth[{i}]" for i in range(4)),
                                       *(f"p.keel_station_x[{i}]" for i in range(4)), "z3", "z5",
                                       "wave_hull_fwd_end", "wave_bow_seal", "wave_stern_seal", "wave_hull_aft_end"),
                      ("keel_immersion_fwd", "keel_immersion_bow_seal", "keel_immersion_stern_seal",
                       "keel_immersion_aft", "keel_immersion_least", "hull_immersion")))

    def wave_terms(self):
        x_fwd_end, x_bow_seal, x_stern_seal, x_aft_end = (float(x) for x in self.keel_stations)
        terms = [WaveTerm("wave_bow_seal", "elevation", x_m=x_bow_seal),
                 WaveTerm("wave_stern_seal", "elevation", x_m=x_stern_seal),
                 WaveTerm("wave_hull_fwd_end", "elevation", x_m=x_fwd_end),
                 WaveTerm("wave_hull_aft_end", "elevation", x_m=x_aft_end)]
        if self.nonlinear:
            terms += [WaveTerm(f"{STATION_WAVE}{i}", "elevation", x_m=float(x))
                      for i, x in enumerate(section_table(self.vessel).x_m)]
        return tuple(terms)

    def limits(self):
        # the linear hull model holds while the keel is in the water; with keel_emergence
        # "report" a keel out now and then is only counted, the hulls out at every
        # station still stop the run
        return (Limit("hull_immersion", "the side hulls left the water (their keels clear of it at the hull ends "
                      "and the seal stations), where the linear hull model no longer holds: a smaller sea, a deeper "
                      "hull, or hull.restoring = \"nonlinear\"", min_param="hydrostatics.keel_limit"),
                Limit("keel_immersion_least", "a keel left the water (keel_immersion_* in the log say where), "
                      "where the linear hull model no longer holds: hull.restoring = \"nonlinear\" carries it, "
                      "hull.keel_emergence = \"report\" (--keel-emergence report) goes on and counts it, or a "
                      "smaller sea or a deeper hull", min_param="hydrostatics.keel_end_limit"))

    def contributions(self):
        return (Contribution("f_hydrostatic_heave", "force_heave"), Contribution("f_hydrostatic_pitch", "force_pitch"))

    def channels(self):
        out = [Channel("f_hydrostatic_heave", "N", "hull buoyancy" + (" and Froude-Krylov force" if self.nonlinear
                                                                      else ""), "forces"),
               Channel("f_hydrostatic_pitch", "N m", "hull buoyancy moment", "moments")]
        if self.nonlinear:
            out.append(Channel("f_hydrostatic_nonlinear", "N", "the hull force's departure from its linearisation "
                               "about the equilibrium", "forces"))
        return tuple(out) + (
            Channel("keel_immersion_fwd", "m", "keel depth below the water at the hulls' fore station", "hull"),
            Channel("keel_immersion_bow_seal", "m", "keel depth below the water at the bow seal", "hull"),
            Channel("keel_immersion_stern_seal", "m", "keel depth below the water at the stern seal", "hull"),
            Channel("keel_immersion_aft", "m", "keel depth below the water at the hulls' aft station", "hull"),
            Channel("keel_immersion_least", "m", "the least keel depth of the four stations", "hull"),
            Channel("hull_immersion", "m", "the deepest keel depth of the four stations", "hull"))

    def equilibrium_parameters(self, trial):
        z3, z5 = trial.unknowns["heave_eq"], trial.unknowns["trim_eq"]
        f, m = hull_buoyancy(self.vessel, z3, z5)
        out = {"buoyancy0": f, "moment0": m}
        if self.nonlinear:
            table = section_table(self.vessel)
            out["table"] = np.concatenate([table.packed(), waterline_breadth(table, z3, z5)])
        return out


def make(vessel) -> list[Subsystem]:
    return [Hydrostatics(vessel)]
