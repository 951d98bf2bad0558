"""A closed air cushion over a moving water surface (Pinkster et al. 1998, eq. 1).

The state is the cushion's air mass. Its volume is the rest volume plus the volume
change of every generalized DOF, ``V = V0 + Σ_k v_k q_k``: the deck rising with heave,
tilting with roll and pitch, and the inner water surface's modes (a mode's ``v_k`` is
``−∫ f_k dA``). That is exact for the linear modes, so the adiabatic law is the only
nonlinearity. The pressure change ``p − p_c0`` acts on every DOF through the same
``v_k`` (the work ``p dV``); the rest pressure's own share is the static equilibrium
the body's hydrostatics are taken about.

No fan feeds the cushion. Air leaks only where the water inside falls below a wall's
bottom edge (a trough passing under the wall): along each outer wall, the gap under
the edge is the wall's depth below the inner water level, ``(h − T) + z_wall − w``,
with ``w`` the water surface at the lid panel next to the wall and ``z_wall`` the
wall's vertical motion there. Where it is positive, air leaves through it as through
an orifice (``c_d``) driven by the head of water the air has pushed below the edge,
``ρ_w g · gap`` (the water outside stands at the edge at the inner surface's pressure
less that head). Otherwise the air mass stays what it was at rest (docs/model.md,
"Cushion modes"). Under a midship bulkhead between two cushions the air of the cushion
whose water falls below the bulkhead's edge passes into the other where its pressure
exceeds the water's at the edge on the other side (:func:`bulkhead_flow`).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..hydro.acss_barge import barge_of
from ..plenum import air_density, excess_pressure, orifice_flow
from ..subsystem import Channel, Contribution, Limit, Stage, State, Subsystem, kernel, row_dot
from .generalized_body import dof_states, force_sum

#: air density at the ambient pressure [kg/m³]
RHO_AIR = 1.225
#: the run stops when a cushion's volume, or its air mass, falls below this share of its rest value
V_MIN_SHARE = 0.02
#: discharge coefficient of the gap under a wall (a sharp edge)
WALL_C_D = 0.61
#: wall elements along x and y of a cushion whose inner surface is rigid (no lid panels)
RIGID_SURFACE_ELEMENTS = (10, 4)


@kernel
def cushion_air(v_rest: float, P, offset: int, positions, air_mass: float, p_ambient: float,
                rho_air: float, kappa: float, p_rest: float) -> tuple[float, float, float, float]:
    """Volume [m³], density [kg/m³], excess pressure [Pa] and its change from rest [Pa] of one cushion."""
    volume = v_rest + row_dot(P, offset, positions)
    rho = air_mass / volume
    p = excess_pressure(rho, p_ambient, rho_air, kappa)
    return volume, rho, p, p - p_rest


@kernel
def element_gap(P, elements: int, m: int, i: int, positions) -> float:
    """Gap [m] of element ``i`` of the ``m`` packed at ``P[elements:]`` (:func:`wall_gaps`: the rest
    gaps, the rows of ``∂gap/∂q``, the lengths) at DOF positions ``positions``."""
    return P[elements + i] + row_dot(P, elements + m + i * len(positions), positions)


@kernel
def wall_leakage(P, walls: int, n_edge: float, positions, c_d: float, rho_g_water: float,
                 rho: float) -> tuple[float, float, float, float]:
    """Air leaking under the walls of one cushion.

    ``P[walls:]`` holds, for the ``n_edge`` wall elements, the gaps at rest, the matrix
    ``∂gap/∂q`` row by row and the elements' lengths (:func:`wall_gaps`): element i's
    gap [m] is positive where the inner water is below the wall's edge, and passes air
    as an orifice of that height driven by ``ρ_w g · gap``. Returns the open area [m²],
    the largest gap [m], the volume flow [m³/s] and the mass flow [kg/s] of the air
    that leaves (at the cushion's density ``rho``).
    """
    n = len(positions)
    m = int(n_edge)
    area = 0.0
    q = 0.0
    widest = -np.inf
    for i in range(m):
        gap = element_gap(P, walls, m, i, positions)
        widest = max(widest, gap)
        if gap > 0.0:
            element = gap * P[walls + m + m * n + i]
            area += element
            q += orifice_flow(c_d, element, rho_g_water * gap, rho)
    return area, widest, q, rho * q


@kernel
def bulkhead_flow(P, own: int, n_edge: float, positions, c_d: float, rho_g_water: float,
                  p_own: float, p_other: float, rho: float) -> tuple[float, float, float, float]:
    """Air passing under the bulkhead from this cushion into the other.

    ``P[own:]`` holds the bulkhead's elements on this side, then on the other, paired
    element by element (the same y), each as :func:`wall_gaps` gives them. Where this side's
    gap is open, its air meets the water under the edge; it passes if its pressure exceeds
    that water's at the edge on the other side, ``p_other + ρ_w g · depth of the edge below
    the other water`` (or the other air's, where that gap is open too), as an orifice of
    this side's gap. Returns the open area [m²], this side's widest gap [m], the volume
    flow [m³/s] and the mass flow [kg/s] (at this cushion's density ``rho``).
    """
    n = len(positions)
    m = int(n_edge)
    other = own + 2 * m + m * n
    area = 0.0
    q = 0.0
    widest = -np.inf
    for i in range(m):
        gap = element_gap(P, own, m, i, positions)
        widest = max(widest, gap)
        if gap > 0.0:
            gap_other = element_gap(P, other, m, i, positions)
            dp = p_own - p_other + rho_g_water * min(gap_other, 0.0)
            if dp > 0.0:
                element = gap * P[own + m + m * n + i]
                area += element
                q += orifice_flow(c_d, element, dp, rho)
    return area, widest, q, rho * q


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
    c_d : float
        Discharge coefficient of the gaps under the walls.
    """

    def __init__(self, data: xr.Dataset, cushion: str, c_d: float = WALL_C_D) -> None:
        super().__init__(None, name=f"cushion_{cushion}")
        self.cushion = cushion
        self.c_d = c_d
        self.dofs = tuple(str(d) for d in data.radiating_dof.values)
        self.gap_rest, self.gap_matrix, self.edge_length = wall_gaps(data, cushion)
        # the bulkhead's side of this cushion, the cushion its air passes to, and that one's side
        bulkhead = wall_gaps(data, cushion, "bulkhead")
        others = [str(c) for c in data.cushion.values if str(c) != cushion]
        self.neighbour = others[0] if bulkhead[0].size and len(others) == 1 else None
        self.bulkhead = bulkhead if self.neighbour is not None else None
        self.bulkhead_other = None if self.neighbour is None else wall_gaps(data, self.neighbour, "bulkhead")
        self.volume_change = data["air_volume_change"].sel(cushion=cushion).values.astype(float)
        self.v_rest = float(data["cushion_volume"].sel(cushion=cushion))
        self.p_ambient = float(data.attrs["barge_p_atm_pa"])
        self.rho_g_water = float(data.attrs["barge_rho"]) * float(data.attrs["barge_g"])
        self.kappa = float(data.attrs["barge_kappa"])
        self.p_rest = float(data.attrs["barge_rho"]) * float(data.attrs["barge_g"]) * float(
            data.attrs["barge_inner_level_m"])

    def gaps(self, positions: np.ndarray) -> np.ndarray:
        """The gaps under the walls [m] at DOF positions ``positions`` (positive: open)."""
        return self.gap_rest + self.gap_matrix @ positions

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
                "v_min": V_MIN_SHARE * self.v_rest, "m_min": V_MIN_SHARE * self.rest_air_mass(),
                "c_d": self.c_d, "rho_g_water": self.rho_g_water,
                "n_edge": float(self.gap_rest.size),
                "walls": np.concatenate([self.gap_rest, self.gap_matrix.ravel(), self.edge_length]),
                **({} if self.bulkhead is None else {
                    "n_bulkhead": float(self.bulkhead[0].size),
                    # this side's elements, then the other side's
                    "bulkhead": np.concatenate([np.concatenate([rest, matrix.ravel(), length]) for rest, matrix, length
                                                in (self.bulkhead, self.bulkhead_other)])})}

    def _moving(self) -> list[tuple[str, float]]:
        """The DOFs that change this cushion's volume, with their volume change [m³ per unit]."""
        return [(d, v) for d, v in zip(self.dofs, self.volume_change) if v != 0.0]

    def stages(self):
        positions = tuple(dof_states(d)[0] for d in self.dofs)
        out = [Stage(cushion_air, ("p.v_rest", "P@volume_change", positions, self._signal("air_mass"),
                                   "p.p_ambient", "p.rho_air", "p.kappa", "p.p_rest"),
                     (self._signal("v"), self._signal("rho"), self._signal("p"), self._signal("dp"))),
               Stage(wall_leakage, ("P@walls", "p.n_edge", positions, "p.c_d", "p.rho_g_water",
                                    self._signal("rho")),
                     (self._signal("leak_area"), self._signal("wall_gap"), self._signal("q_leak"),
                      self._signal("mdot_leak")))]
        if self.bulkhead is not None:
            out.append(Stage(bulkhead_flow, ("P@bulkhead", "p.n_bulkhead", positions, "p.c_d",
                                             "p.rho_g_water", self._signal("p"), f"p_{self.neighbour}",
                                             self._signal("rho")),
                             (self._signal("bulkhead_area"), self._signal("bulkhead_gap"),
                              self._signal("q_bulkhead"), self._signal("mdot_bulkhead"))))
        for d, _ in self._moving():
            j = self.dofs.index(d)
            out.append(Stage(pressure_force, (self._signal("dp"), f"p.volume_change[{j}]"),
                             (f"f_air_{self.cushion}_{dof_states(d)[0]}",)))
        return tuple(out)

    def sums(self):
        return (self._signal("mdot"),)

    def contributions(self):
        bulkhead = () if self.bulkhead is None else (
            Contribution(self._signal("mdot_bulkhead"), self._signal("mdot"), -1.0),
            Contribution(self._signal("mdot_bulkhead"), f"mdot_{self.neighbour}"))
        return (Contribution(self._signal("mdot_leak"), self._signal("mdot"), -1.0),) + bulkhead + tuple(
            Contribution(f"f_air_{self.cushion}_{dof_states(d)[0]}", force_sum(d)) for d, _ in self._moving())

    def channels(self):
        return (Channel(self._signal("p"), "Pa", f"excess pressure of cushion {self.cushion}", "pressures"),
                Channel(self._signal("v"), "m^3", f"air volume of cushion {self.cushion}", "air"),
                Channel(self._signal("air_mass"), "kg", f"air mass in cushion {self.cushion}", "air"),
                Channel(self._signal("wall_gap"), "m", f"widest gap under a wall of cushion {self.cushion} "
                        "(negative: the water inside stands above every wall's edge)", "flows"),
                Channel(self._signal("leak_area"), "m^2", f"open area under the walls of cushion {self.cushion}",
                        "flows"),
                Channel(self._signal("mdot_leak"), "kg/s", f"air leaking under the walls of cushion {self.cushion}",
                        "flows")) + (() if self.bulkhead is None else (
                Channel(self._signal("bulkhead_gap"), "m", f"widest gap under the bulkhead on cushion "
                        f"{self.cushion}'s side (negative: its water stands above the edge)", "flows"),
                Channel(self._signal("mdot_bulkhead"), "kg/s", f"air passing under the bulkhead from cushion "
                        f"{self.cushion} to cushion {self.neighbour}", "flows")))

    def limits(self):
        return (Limit(self._signal("v"), f"cushion {self.cushion} collapsed (its volume fell below "
                      f"{100 * V_MIN_SHARE:g} % of rest): a smaller sea", min_param=f"{self.name}.v_min"),
                Limit(self._signal("air_mass"), f"cushion {self.cushion} emptied (its air mass fell below "
                      f"{100 * V_MIN_SHARE:g} % of rest, leaking under the walls): a smaller sea",
                      min_param=f"{self.name}.m_min"))


def wall_gaps(data: xr.Dataset, cushion: str, walls: str = "outer") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The gaps under a cushion's outer walls, or under its bulkhead, one element per lid panel along them.

    Returns the gaps at rest ``h − T`` [m], the matrix ``∂gap/∂q`` (n_edge, n_dof) — the
    wall's rise ``heave + y roll − x pitch`` at the wall, less the water surface at the
    panel next to it — and the elements' lengths [m]. ``walls = "bulkhead"`` gives the
    elements along the midship bulkhead on this cushion's side (none for one cushion):
    air under it passes to the other cushion.
    """
    barge = barge_of(data)
    c = list(data.cushion.values).index(cushion)
    x0, x1, y0, y1 = barge.cushion_plans()[c]
    a, b = barge.inner_half_length_m, barge.inner_half_beam_m
    if "lid_x" in data:
        on = np.flatnonzero(data.lid_cushion.values == c)
        x, y, area = data.lid_x.values[on], data.lid_y.values[on], data.lid_area.values[on]
        n_x, n_y = np.unique(x.round(9)).size, np.unique(y.round(9)).size
        if not np.allclose(area, (x1 - x0) * (y1 - y0) / (n_x * n_y)):
            raise ValueError(f"cushion {cushion}: the lid is not a uniform grid, so its wall elements are "
                             "not defined")
    else:                                           # a rigid inner surface: the walls' own motion only
        n_x, n_y = RIGID_SURFACE_ELEMENTS
        on = np.full(n_x * n_y, -1)
        x, y = (g.ravel() for g in np.meshgrid(x0 + (np.arange(n_x) + 0.5) * (x1 - x0) / n_x,
                                               y0 + (np.arange(n_y) + 0.5) * (y1 - y0) / n_y))
    elements = []                                   # (lid panel or -1, wall x, wall y, length)
    for edge, outer in ((x0, np.isclose(x0, -a)), (x1, np.isclose(x1, a))):
        if outer == (walls == "outer"):
            row = np.isclose(x, x.min() if edge == x0 else x.max())
            elements += [(on[i], edge, y[i], (y1 - y0) / n_y) for i in np.flatnonzero(row)]
    for edge in ((y0, y1) if walls == "outer" else ()):
        if np.isclose(abs(edge), b):
            row = np.isclose(y, y.min() if edge == y0 else y.max())
            elements += [(on[i], x[i], edge, (x1 - x0) / n_x) for i in np.flatnonzero(row)]
    if walls == "bulkhead":                         # by y: the two sides' elements pair
        elements.sort(key=lambda e: e[2])
    dofs = [str(d) for d in data.radiating_dof.values]
    modes = [str(m) for m in data.mode.values] if "mode" in data.dims else []
    shape = data.mode_shape.values if modes else None
    matrix = np.zeros((len(elements), len(dofs)))
    for i, (panel, xw, yw, _) in enumerate(elements):
        for d, value in (("Heave", 1.0), ("Roll", yw), ("Pitch", -xw)):
            if d in dofs:
                matrix[i, dofs.index(d)] = value
        for k, m in enumerate(modes):
            matrix[i, dofs.index(m)] -= shape[k, panel]
    rest = np.full(len(elements), barge.inner_level_m - barge.draft_m)
    return rest, matrix, np.array([e[3] for e in elements])
