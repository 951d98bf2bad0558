"""A closed air cushion over a moving water surface (Pinkster et al. 1998, eq. 1).

The state is the cushion's air mass. Its volume is the rest volume plus the volume
change of every generalized DOF, ``V = V0 + Σ_k v_k q_k``: the deck rising with heave,
tilting with roll and pitch, and the inner water surface's modes (a mode's ``v_k`` is
``−∫ f_k dA``). That is exact for the linear modes, so the adiabatic law is the only
nonlinearity. The pressure change ``p − p_c0`` acts on every DOF through the same
``v_k`` (the work ``p dV``); the rest pressure's own share is the static equilibrium
the body's hydrostatics are taken about. No fan feeds the cushion and, without
leakage, its air mass stays what it was at rest (docs/model.md, "Cushion modes").
"""

from __future__ import annotations

import xarray as xr

from ..plenum import air_density, excess_pressure
from ..subsystem import Channel, Contribution, Limit, Stage, State, Subsystem, kernel
from .generalized_body import dof_states, force_sum, row_dot

#: air density at the ambient pressure [kg/m³]: the air mass's scale only, as nothing leaks
RHO_AIR = 1.225
#: the run stops when a cushion's volume falls below this share of its rest value
V_MIN_SHARE = 0.02


@kernel
def cushion_air(v_rest: float, P, offset: int, positions, air_mass: float, p_ambient: float,
                rho_air: float, kappa: float, p_rest: float) -> tuple[float, float, float]:
    """Volume [m³], excess pressure [Pa] and its change from rest [Pa] of one cushion."""
    volume = v_rest + row_dot(P, offset, positions)
    p = excess_pressure(air_mass / volume, p_ambient, rho_air, kappa)
    return volume, p, p - p_rest


@kernel
def pressure_force(pressure_change: float, volume_change: float) -> float:
    """Generalized force [N, N m] of a pressure change on a DOF that changes the volume by ``volume_change``."""
    return pressure_change * volume_change


class ClosedCushion(Subsystem):
    """One cushion of a coupled BEM dataset, by its name there.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`ses_sim.hydro.cushion_modes.solve_cushion_modes`:
        ``air_volume_change`` (cushion, radiating_dof), ``cushion_volume`` and the
        barge's ambient pressure, rest pressure and polytropic exponent (attrs).
    cushion : str
        The cushion's name (a value of ``data.cushion``).
    """

    def __init__(self, data: xr.Dataset, cushion: str) -> None:
        super().__init__(None, name=f"cushion_{cushion}")
        self.cushion = cushion
        self.dofs = tuple(str(d) for d in data.radiating_dof.values)
        self.volume_change = data["air_volume_change"].sel(cushion=cushion).values.astype(float)
        self.v_rest = float(data["cushion_volume"].sel(cushion=cushion))
        self.p_ambient = float(data.attrs["barge_p_atm_pa"])
        self.kappa = float(data.attrs["barge_kappa"])
        self.p_rest = float(data.attrs["barge_rho"]) * float(data.attrs["barge_g"]) * float(
            data.attrs["barge_inner_level_m"])

    def _signal(self, what: str) -> str:
        return f"{what}_{self.cushion}"

    def rest_air_mass(self) -> float:
        """The cushion's air mass at rest [kg]."""
        return air_density(self.p_rest, self.p_ambient, RHO_AIR, self.kappa) * self.v_rest

    def states(self):
        return (State(self._signal("air_mass"), "kg", f"air mass in cushion {self.cushion}",
                      self._signal("mdot")),)

    def parameters(self):
        return {"v_rest": self.v_rest, "volume_change": self.volume_change, "p_ambient": self.p_ambient,
                "rho_air": RHO_AIR, "kappa": self.kappa, "p_rest": self.p_rest,
                "v_min": V_MIN_SHARE * self.v_rest}

    def _moving(self) -> list[tuple[str, float]]:
        """The DOFs that change this cushion's volume, with their volume change [m³ per unit]."""
        return [(d, v) for d, v in zip(self.dofs, self.volume_change) if v != 0.0]

    def stages(self):
        positions = tuple(dof_states(d)[0] for d in self.dofs)
        out = [Stage(cushion_air, ("p.v_rest", "P@volume_change", positions, self._signal("air_mass"),
                                   "p.p_ambient", "p.rho_air", "p.kappa", "p.p_rest"),
                     (self._signal("v"), self._signal("p"), self._signal("dp")))]
        for k, (d, _) in enumerate(self._moving()):
            j = self.dofs.index(d)
            out.append(Stage(pressure_force, (self._signal("dp"), f"p.volume_change[{j}]"),
                             (f"f_air_{self.cushion}_{dof_states(d)[0]}",)))
        return tuple(out)

    def sums(self):
        # air flows into the cushion: nothing yet (a closed cushion)
        return (self._signal("mdot"),)

    def contributions(self):
        return tuple(Contribution(f"f_air_{self.cushion}_{dof_states(d)[0]}", force_sum(d))
                     for d, _ in self._moving())

    def channels(self):
        return (Channel(self._signal("p"), "Pa", f"excess pressure of cushion {self.cushion}", "pressures"),
                Channel(self._signal("v"), "m^3", f"air volume of cushion {self.cushion}", "air"),
                Channel(self._signal("air_mass"), "kg", f"air mass in cushion {self.cushion}", "air"))

    def limits(self):
        return (Limit(self._signal("v"), f"cushion {self.cushion} collapsed (its volume fell below "
                      f"{100 * V_MIN_SHARE:g} % of rest): a smaller sea", min_param=f"{self.name}.v_min"),)

