"""Static equilibrium: balances, steady flows, and a run started there stays there."""

import numpy as np
import pytest

from ses_sim import waves
from ses_sim.equilibrium import solve_equilibrium
from ses_sim.model import assemble, evaluate_at
from ses_sim.plenum import air_density
from ses_sim.run import RunOptions, simulate


@pytest.fixture(scope="module")
def eq(ses35):
    return solve_equilibrium(assemble(ses35))


def test_force_and_moment_balance(ses35, eq):
    """Weight = buoyancy + cushion lift + seal force, moments about the CG cancel, recomputed here."""
    g = ses35.environment.g_m_s2
    weight = ses35.mass.mass_kg * g
    c = ses35.cushion
    area = c.beam_m * (c.x_fwd_m - c.x_aft_m)
    lift = eq.p_cushion_pa * area
    h = ses35.hull
    draft = h.draft_m - eq.heave_m
    buoyancy = ses35.environment.rho_water_kg_m3 * g * 2 * h.beam_m * h.length_m * draft
    assert buoyancy + lift == pytest.approx(weight, rel=1e-10)
    assert 0.75 < lift / weight < 0.85  # about 80 % on the cushion (the ses35 provenance)
    # symmetric cushion and hulls about the CG: no trim
    assert abs(eq.trim_rad) < 1e-9
    assert eq.output("f_seal_heave") == 0.0  # the bag's edge is clear of the water at rest


def test_steady_fan_flow_equals_leakage(ses35, eq):
    env = ses35.environment
    rho_c = air_density(eq.p_cushion_pa, env.p_ambient_pa, env.rho_air_kg_m3, env.kappa)
    rho_s = air_density(eq.p_bag_pa, env.p_ambient_pa, env.rho_air_kg_m3, env.kappa)
    fans_in = env.rho_air_kg_m3 * (eq.output("q_fan_cushion") + eq.output("q_fan_bag"))
    leak = rho_c * (eq.output("q_leak_bow") + eq.output("q_leak_stern"))
    assert fans_in == pytest.approx(leak, rel=1e-12)
    assert env.rho_air_kg_m3 * eq.output("q_fan_bag") == pytest.approx(rho_s * eq.output("q_bag_to_cushion"), rel=1e-12)
    # the fan line: Q = Q0 + dQ/dp (p - p0)
    lift = ses35.fans[0]
    assert eq.output("q_fan_cushion") == pytest.approx(
        lift.q0_m3_s + lift.dq_dp_m3_s_pa * (eq.p_cushion_pa - lift.p0_pa), rel=1e-12)
    # both gaps open, about the design pressure
    assert 0.1 < eq.output("gap_bow") < 0.2 and 0.1 < eq.output("gap_stern") < 0.2
    assert abs(eq.p_cushion_pa / 4903.0 - 1) < 0.02


def test_rest_state_is_a_fixed_point_of_the_rhs(eq):
    dy, _ = evaluate_at(eq.model, eq.state())
    layout = eq.model.layout
    scale = {"heave": 1, "pitch": 1, "heave_velocity": 9.81, "pitch_rate": 9.81 / 35,
             "air_mass_cushion": 200, "air_mass_bag": 200}
    assert all(abs(dy[layout.state(name)] / s) < 1e-12 for name, s in scale.items())
    # every other state (the valves' filters and areas) rests too
    assert np.max(np.abs(dy)) < 1e-9


def test_calm_run_from_equilibrium_does_not_drift(ses35):
    r = simulate(ses35, waves.calm(), RunOptions(duration_s=100.0, ramp_s=0.0, log_rate_hz=10.0, progress=False))
    assert np.max(np.abs(r.traces.heave.values)) < 1e-6
    assert np.max(np.abs(r.traces.pitch.values)) < 1e-7


def test_no_equilibrium_is_a_clear_error(ses35):
    from conftest import modified_ses35
    from ses_sim.errors import EquilibriumError

    # no hull buoyancy and fans that cannot reach the 6 kPa the cushion alone would need
    weak = modified_ses35(hydro={"enabled": False}, fans=[{"name": "tiny", "feeds": "cushion", "q0_m3_s": 1.0,
                                                          "p0_pa": 100.0, "dq_dp_m3_s_pa": -0.01}])
    with pytest.raises(EquilibriumError, match="no static equilibrium"):
        solve_equilibrium(assemble(weak))


def test_leaking_cushion_without_a_fan_is_refused():
    from conftest import modified_ses35
    from ses_sim.errors import EquilibriumError

    # the air leaks under the open seals and nothing makes up for it: a family of
    # "equilibria" with the seals just touching, none of them a real operating point
    no_fans = modified_ses35(fans=[])
    with pytest.raises(EquilibriumError, match="no fan draws from the atmosphere"):
        solve_equilibrium(assemble(no_fans))
