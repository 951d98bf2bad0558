"""Ride-control vent valves (issue 7): the first subsystem built only through the contract.

* the air budget of a run with the valves working closes with the valve outflow
  recomputed from the logged areas, and misses without it;
* valves held shut (ride control off) give the valve-less craft's run bit for bit;
* the actuator keeps its area and rate limits when the controller asks for more;
* with the controller on, the vertical accelerations in the default sea fall by the
  stated share.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_air_budget import _density, _flows, _orifice, _trapezoid

from conftest import modified_ses35
from ses_sim import waves
from ses_sim.config import load_vessel
from ses_sim.mcap_log import read_log
from ses_sim.run import RunOptions, irregular_head_sea, simulate

#: the CG's RMS vertical acceleration in the default sea (JONSWAP Hs 0.5 m, Tp 6 s,
#: seed 1, 50 kn, 300 s) falls by at least this share with ses35's ride control on
#: (measured: 2.97 -> 2.24 m/s², 25 %)
MIN_RMS_REDUCTION = 0.20


def _with_ride_control(vessel, enabled: bool, **valve_updates):
    valves = [v.model_copy(update=valve_updates) for v in vessel.ride_control.valves]
    rc = vessel.ride_control.model_copy(update={"enabled": enabled, "valves": valves})
    return vessel.model_copy(update={"ride_control": rc})


def _default_sea(vessel, duration_s=300.0):
    return irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=1, options=RunOptions(duration_s=duration_s))


@pytest.fixture(scope="module")
def ride_control_on():
    return _with_ride_control(load_vessel("ses35"), True)


@pytest.fixture(scope="module")
def budget_log(ride_control_on, tmp_path_factory):
    v = ride_control_on
    sea = irregular_head_sea(v, "jonswap", 0.5, 6.0, seed=3, options=RunOptions(duration_s=300.0))
    path = tmp_path_factory.mktemp("rc_budget") / "rc.mcap"
    simulate(v, sea, RunOptions(duration_s=300.0, progress=False), log_path=path)
    return read_log(path)


def test_air_budget_closes_with_the_valve_flows(ride_control_on, budget_log):
    v, tr = ride_control_on, budget_log
    t = tr.time.values
    mdot_fans, mdot_leak, _, stored_c, stored_s, _ = _flows(v, tr)
    env = v.environment
    p_c = tr.p_cushion.values
    rho_out = np.where(p_c >= 0, _density(p_c, env), env.rho_air_kg_m3)
    mdot_valves = sum(rho_out * _orifice(valve.c_d, tr[f"vent_valve_{i}_area"].values, p_c, rho_out)
                      for i, valve in enumerate(v.ride_control.valves))
    fan_in = _trapezoid(t, mdot_fans)
    vented = _trapezoid(t, mdot_valves)
    stored = (stored_c[-1] + stored_s[-1]) - (stored_c[0] + stored_s[0])
    assert vented > 0.05 * fan_in  # the valves pass a real share of the air
    assert abs(stored - (fan_in - _trapezoid(t, mdot_leak) - vented)) < 1e-5 * fan_in
    # without the valves' outflow the budget misses by that share
    assert abs(stored - (fan_in - _trapezoid(t, mdot_leak))) > 0.04 * fan_in
    # the logged flow is the orifice law at the logged area
    np.testing.assert_allclose(tr.q_vent_valve_0.values * rho_out,
                               rho_out * _orifice(v.ride_control.valves[0].c_d, tr.vent_valve_0_area.values,
                                                  p_c, rho_out), rtol=1e-6, atol=1e-9)


def test_valves_held_shut_reproduce_the_valveless_run():
    with_valves = load_vessel("ses35")
    assert with_valves.ride_control.valves and not with_valves.ride_control.enabled
    without = modified_ses35(ride_control={"enabled": False, "valves": []})
    sea = waves.regular(0.3, 4.0)
    options = RunOptions(duration_s=30.0, ramp_s=3.0, progress=False)
    a = simulate(with_valves, sea, options).traces
    b = simulate(without, sea, options).traces
    assert set(b.data_vars) < set(a.data_vars)
    for name in b.data_vars:
        assert np.array_equal(a[name].values, b[name].values), name
    assert np.all(a.vent_valve_0_area.values == 0.0) and np.all(a.q_vent_valve_1.values == 0.0)


@pytest.mark.parametrize("rate", [0.5, 50.0])
def test_actuator_respects_its_area_and_rate_limits(ride_control_on, rate):
    """A strong gain asks for more than the valve gives: slow (0.5 m²/s), the rate limit
    holds the area back; fast (50 m²/s), the area runs into 0 and its maximum."""
    v = _with_ride_control(ride_control_on, True, pressure_gain_m2_pa=5e-3, rate_limit_m2_s=rate,
                           actuator_time_s=0.01)
    sea = waves.regular(0.3, 3.78)  # met near the cushion resonance at 50 kn
    tr = simulate(v, sea, RunOptions(duration_s=40.0, ramp_s=5.0, progress=False)).traces
    for i, valve in enumerate(v.ride_control.valves):
        area = tr[f"vent_valve_{i}_area"].values
        command = tr[f"vent_valve_{i}_command"].values
        assert area.min() >= 0.0 and area.max() <= valve.max_area_m2
        assert command.min() == 0.0 and command.max() == valve.max_area_m2  # the command saturates
        # over a 0.01 s log interval the area moves at most rate * interval
        dA = np.abs(np.diff(area)) / np.diff(tr.time.values)
        assert dA.max() <= rate * (1 + 1e-9)
        if rate < 1.0:
            assert dA.max() > 0.99 * rate  # it does move that fast: the limit is what holds it back
        else:
            # the area follows the command to both ends of its range, and no further
            assert area.min() < 1e-3 * valve.max_area_m2 and area.max() > 0.995 * valve.max_area_m2


def test_ride_control_reduces_vertical_accelerations_in_the_default_sea(ride_control_on):
    off = load_vessel("ses35")
    sea = _default_sea(off)
    options = RunOptions(duration_s=300.0, progress=False)
    rms = {}
    for name, v in (("off", off), ("on", ride_control_on)):
        tr = simulate(v, sea, options).traces
        tr = tr.where(tr.time > 20.0, drop=True)
        rms[name] = {c: float(np.sqrt(np.mean((tr[c] - tr[c].mean()) ** 2)))
                     for c in ("acc_bow", "acc_cg", "acc_stern")}
    for c in ("acc_bow", "acc_cg", "acc_stern"):
        reduction = 1.0 - rms["on"][c] / rms["off"][c]
        print(f"{c}: RMS {rms['off'][c]:.3f} -> {rms['on'][c]:.3f} m/s^2 ({reduction:.0%} lower)")
        assert reduction >= MIN_RMS_REDUCTION, c
