"""Ride-control vent valves: any number of controlled orifices from the cushion to the atmosphere.

After Sørensen & Egeland (1995) and Söding's SEDOS ride-control valves. Each valve at
station x has an effective area between 0 and its maximum, around a bias opening:

* controller: ``A_cmd = A_bias + K_p (p_c − p̄_c) + K_a ā_x``, clipped to
  ``[0, A_max]``, where ``p̄_c`` is the cushion pressure through a first-order
  low-pass (time constant ``T_w``), so that ``p_c − p̄_c`` is its washout (high-pass):
  the controller acts on the pressure's fluctuation, not its mean; ``ā_x`` is the
  vertical acceleration at the station through a first-order low-pass (``T_a``). Rising pressure or upward acceleration
  opens the valve, which lets air out and takes lift off.
* actuator: first order, ``dA/dt = (A_cmd − A)/T_act``, limited to ``±rate``.
* flow: the orifice law at the cushion density (``ses_sim.plenum.orifice_flow``),
  counted in the cushion's air budget.

With ride control off the valves are held shut (area zero): no air passes, and the
run is the valve-less run exactly. The valve's states are its two filters and its area.
"""

from __future__ import annotations

from ..plenum import orifice_flow
from ..subsystem import Channel, Contribution, Stage, State, Subsystem, kernel


@kernel
def vent_valve(enabled: float, x_m: float, max_area: float, bias_area: float, c_d: float,
               pressure_gain: float, acceleration_gain: float, washout_s: float, acc_filter_s: float,
               actuator_s: float, rate_limit: float, p_cushion: float, rho_outflow: float,
               heave_acc: float, pitch_acc: float, pressure_filter: float, acc_filter: float,
               area: float) -> tuple[float, float, float, float, float, float]:
    """Area, command and flow of one valve, and the rates of its three states.

    Returns
    -------
    (effective area [m²], commanded area [m²], volume flow out at the cushion's outflow
    density [m³/s], d(pressure filter)/dt [Pa/s], d(acceleration filter)/dt [m/s³], dA/dt [m²/s]).
    """
    acc = heave_acc - x_m * pitch_acc
    d_pressure_filter = (p_cushion - pressure_filter) / washout_s
    d_acc_filter = (acc - acc_filter) / acc_filter_s
    command = 0.0
    if enabled != 0.0:
        command = bias_area + pressure_gain * (p_cushion - pressure_filter) + acceleration_gain * acc_filter
        command = min(max(command, 0.0), max_area)
    d_area = min(max((command - area) / actuator_s, -rate_limit), rate_limit)
    effective = min(max(area, 0.0), max_area)
    q = orifice_flow(c_d, effective, p_cushion, rho_outflow)
    return effective, command, q, d_pressure_filter, d_acc_filter, d_area


class VentValve(Subsystem):
    def __init__(self, vessel, index: int) -> None:
        super().__init__(vessel, f"vent_valve_{index}")
        self.config = vessel.ride_control.valves[index]

    def _s(self, what: str) -> str:
        return f"{self.name}_{what}"

    def states(self):
        return (
            State(self._s("pressure_filter"), "Pa", "cushion pressure through the washout filter",
                  self._s("d_pressure_filter")),
            State(self._s("acc_filter"), "m/s^2", "low-passed vertical acceleration at the valve",
                  self._s("d_acc_filter")),
            State(self._s("area_state"), "m^2", "actuator position as an area", self._s("d_area")),
        )

    def parameters(self):
        c = self.config
        return {"enabled": float(self.vessel.ride_control.enabled), "x": c.x_m, "max_area": c.max_area_m2,
                "bias_area": c.bias_area_m2, "c_d": c.c_d, "pressure_gain": c.pressure_gain_m2_pa,
                "acceleration_gain": c.acceleration_gain_m2_s2_m, "washout": c.washout_time_s,
                "acc_filter": c.acceleration_filter_s, "actuator": c.actuator_time_s, "rate": c.rate_limit_m2_s}

    def stages(self):
        return (Stage(vent_valve, ("p.enabled", "p.x", "p.max_area", "p.bias_area", "p.c_d", "p.pressure_gain",
                                   "p.acceleration_gain", "p.washout", "p.acc_filter", "p.actuator", "p.rate",
                                   "p_cushion", "rho_cushion_outflow", "heave_acceleration", "pitch_acceleration",
                                   self._s("pressure_filter"), self._s("acc_filter"), self._s("area_state")),
                      (self._s("area"), self._s("command"), f"q_{self.name}",
                       self._s("d_pressure_filter"), self._s("d_acc_filter"), self._s("d_area"))),)

    def contributions(self):
        return (Contribution(f"q_{self.name}", "q_outflow_cushion"),)

    def panels(self):
        return {"ride_control": "ride-control valve areas"}

    def channels(self):
        label = f"{self.config.name} at x = {self.config.x_m:g} m"
        return (
            Channel(self._s("area"), "m^2", f"effective area of {label}", "ride_control"),
            Channel(self._s("command"), "m^2", f"commanded area of {label}", "ride_control"),
            Channel(f"q_{self.name}", "m^3/s", f"outflow through {label} at cushion density", "flows"),
        )

    def rest_state(self, trial):
        on = self.vessel.ride_control.enabled
        return {self._s("pressure_filter"): trial.unknowns["p_cushion_eq"],
                self._s("area_state"): self.config.bias_area_m2 if on else 0.0}


def make(vessel) -> list[Subsystem]:
    return [VentValve(vessel, i) for i in range(len(vessel.ride_control.valves))]
