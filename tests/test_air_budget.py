"""Air mass budget of an irregular-sea ses35 run, recomputed from the logged values.

The flows are recomputed here from the logged pressures, volumes and gaps with the
orifice law and the fan lines of the config, independently of the integrator's
states; the stored air follows from the adiabatic law. The budget must close to
1e-5 of the air that entered through the fans.
"""

import numpy as np
import pytest

from ses_sim.mcap_log import read_log
from ses_sim.run import RunOptions, irregular_head_sea, simulate


def _density(p, env):
    return env.rho_air_kg_m3 * ((p + env.p_ambient_pa) / env.p_ambient_pa) ** (1 / env.kappa)


def _orifice(c_d, area, dp, rho_up):
    return c_d * area * np.sign(dp) * np.sqrt(2 * np.abs(dp) / rho_up)


def _fan(fan, p):
    return fan.q0_m3_s + fan.dq_dp_m3_s_pa * (p - fan.p0_pa)


def _trapezoid(t, f):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


OPTIONS = RunOptions(duration_s=300.0, dt_s=0.005, log_rate_hz=100.0, progress=False)


@pytest.fixture(scope="module")
def budget_run(ses35, tmp_path_factory):
    sea = irregular_head_sea(ses35, "jonswap", 0.5, 6.0, seed=3, options=OPTIONS)
    path = tmp_path_factory.mktemp("budget") / "budget.mcap"
    simulate(ses35, sea, OPTIONS, log_path=path)
    return read_log(path)


def _flows(v, tr, fan_density="inlet"):
    env = v.environment
    p_c, p_s = tr.p_cushion.values, tr.p_bag.values
    rho_c, rho_s = _density(p_c, env), _density(p_s, env)
    lift, bag_fan = v.fans
    q_lift, q_bag = _fan(lift, p_c), _fan(bag_fan, p_s)
    # a fan flow is at its inlet density; backflow (past the stall end) leaves at plenum density
    rho_in = env.rho_air_kg_m3 if fan_density == "inlet" else rho_c
    mdot_lift = np.where(q_lift >= 0, rho_in, rho_c) * q_lift
    mdot_bag_fan = np.where(q_bag >= 0, rho_in, rho_s) * q_bag
    mdot_fans = mdot_lift + mdot_bag_fan
    rho_leak = np.where(p_c >= 0, rho_c, env.rho_air_kg_m3)
    b = v.cushion.beam_m
    q_leak = (_orifice(v.bow_seal.c_d, b * tr.gap_bow.values, p_c, rho_leak)
              + _orifice(v.stern_seal.c_d, b * tr.gap_stern.values, p_c, rho_leak))
    dp = p_s - p_c
    rho_feed = np.where(dp >= 0, rho_s, rho_c)
    mdot_feed = rho_feed * _orifice(v.stern_seal.feed_hole_c_d, v.stern_seal.feed_hole_area_m2, dp, rho_feed)
    stored_c = rho_c * tr.v_cushion.values
    stored_s = rho_s * tr.v_bag.values
    return mdot_fans, rho_leak * q_leak, mdot_feed, stored_c, stored_s, mdot_bag_fan


def test_air_mass_budget_closes(ses35, budget_run):
    tr = budget_run
    t = tr.time.values
    assert t[-1] == pytest.approx(300.0) and np.all(np.abs(np.diff(t) - 0.01) < 1e-9)
    assert tr.gap_bow.values.min() == 0.0 and tr.gap_bow.values.max() > 0.2  # seals wet and dry: nonlinear
    mdot_fans, mdot_leak, mdot_feed, stored_c, stored_s, mdot_bag_fan = _flows(ses35, tr)
    fan_in = _trapezoid(t, mdot_fans)
    stored = (stored_c[-1] + stored_s[-1]) - (stored_c[0] + stored_s[0])
    whole = stored - (fan_in - _trapezoid(t, mdot_leak))
    assert abs(whole) < 1e-5 * fan_in
    # per plenum, the feed holes move air from the bag to the cushion. The feed flow
    # reverses now and then, and the square root's infinite slope at Δp = 0 limits
    # the 100 Hz trapezoid to ~1e-4 here (the flow at the wrong upstream density
    # would miss by ~1.5e-4)
    bag = (stored_s[-1] - stored_s[0]) - _trapezoid(t, mdot_bag_fan - mdot_feed)
    assert abs(bag) < 1e-4 * fan_in
    # the logged air masses are the integrator's own states: they agree with rho(p) V
    np.testing.assert_allclose(tr.air_mass_cushion.values, stored_c, rtol=1e-12)


def test_fan_flow_at_cushion_density_misses_the_budget(ses35, budget_run):
    """Moulijn's volume form (every Q at plenum density) would miss by the density ratio."""
    tr = budget_run
    t = tr.time.values
    mdot_fans, mdot_leak, _, stored_c, stored_s, _ = _flows(ses35, tr, fan_density="cushion")
    fan_in = _trapezoid(t, mdot_fans)
    miss = (stored_c[-1] + stored_s[-1] - stored_c[0] - stored_s[0]) - (fan_in - _trapezoid(t, mdot_leak))
    assert abs(miss) / fan_in > 0.02
