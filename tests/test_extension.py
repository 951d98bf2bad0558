"""A subsystem registered from outside the package plugs in without touching the core.

The test-only subsystem is a first-order low-pass filter of the heave,
``τ dx/dt = η3 − x``, with its own state, parameter, channel, plot panel and a
contribution to a summed signal (a small heave force ``−k x`` it adds to the hull).
Registered here alone, it must appear in the state vector, the output row, the run's
traces and its MCAP log, and its physics must be what it declares: the filter of a
known heave history, and the force changing the motion.
"""

from __future__ import annotations

import numpy as np
import pytest

from ses_sim import subsystems, waves
from ses_sim.config import load_vessel
from ses_sim.mcap_log import read_log
from ses_sim.equilibrium import solve_equilibrium
from ses_sim.model import assemble, evaluate_at
from ses_sim.run import RunOptions, simulate
from ses_sim.subsystem import Channel, Contribution, Stage, State, Subsystem, kernel

TAU_S = 0.8
STIFFNESS_N_M = 2.0e5


@kernel
def heave_filter(tau_s: float, stiffness: float, heave: float, filtered: float) -> tuple[float, float]:
    """(d filtered / dt, the force −k·filtered)."""
    return (heave - filtered) / tau_s, -stiffness * filtered


class HeaveFilter(Subsystem):
    name = "heave_filter"

    def __init__(self, vessel, stiffness: float) -> None:
        super().__init__(vessel)
        self.stiffness = stiffness

    def states(self):
        return (State("heave_filtered", "m", "heave through a first-order low-pass", "d_heave_filtered"),)

    def parameters(self):
        return {"tau": TAU_S, "stiffness": self.stiffness}

    def stages(self):
        return (Stage(heave_filter, ("p.tau", "p.stiffness", "heave", "heave_filtered"),
                      ("d_heave_filtered", "f_filter_heave")),)

    def contributions(self):
        return (Contribution("f_filter_heave", "force_heave"),)

    def panels(self):
        return {"test_filter": "test-only heave filter"}

    def channels(self):
        return (Channel("heave_filtered", "m", "low-passed heave", "test_filter"),
                Channel("f_filter_heave", "N", "force of the test filter", "forces"))


@pytest.fixture
def registered():
    """Registers the filter (with a force, or with none) for one test, and removes it after."""
    made = []

    def register(stiffness: float):
        factory = subsystems.register(lambda vessel: [HeaveFilter(vessel, stiffness)])
        made.append(factory)

    yield register
    for factory in made:
        subsystems.unregister(factory)


def _decay(vessel, log_path=None):
    options = RunOptions(duration_s=8.0, initial_heave_m=0.05, progress=False, log_rate_hz=100.0)
    return simulate(vessel, waves.calm(), options, log_path=log_path).traces


def test_registered_subsystem_is_in_the_state_outputs_and_log(registered, tmp_path):
    vessel = load_vessel("ses35")
    base = _decay(vessel)
    registered(0.0)
    layout = assemble(vessel).layout
    assert layout.states[-1].name == "heave_filtered"
    assert "heave_filtered" in layout.channel_names and "f_filter_heave" in layout.channel_names
    assert layout.panel_titles["test_filter"] == "test-only heave filter"

    path = tmp_path / "filtered.mcap"
    tr = _decay(vessel, path)
    # with no force the craft moves as without the filter, bit for bit
    for name in base.data_vars:
        assert np.array_equal(tr[name].values, base[name].values), name
    # the filter state is the low-pass of the logged heave: integrate τ x' = η − x
    # independently (trapezoid on the 100 Hz log) and compare
    t, eta, x = tr.time.values, tr.heave.values, tr.heave_filtered.values
    assert x[0] == 0.0 and np.max(np.abs(x)) > 0.1 * 0.05  # a tenth of the initial heave
    ref = np.zeros_like(x)
    dt = np.diff(t)
    for k in range(1, t.size):
        a = dt[k - 1] / (2 * TAU_S)
        ref[k] = (ref[k - 1] * (1 - a) + a * (eta[k - 1] + eta[k])) / (1 + a)
    # the trapezoid on the log's 0.01 s grid errs by about (ω dt)²/12 ≈ 7e-4 of the
    # amplitude at the 1.4 Hz heave; a 10 % error of τ would show as ~5e-2
    np.testing.assert_allclose(x, ref, rtol=0, atol=2e-3 * np.max(np.abs(x)))
    # and it is in the log, on its own panel
    ds = read_log(path)
    np.testing.assert_array_equal(ds.heave_filtered.values, x)
    assert ds.heave_filtered.attrs["subsystem"] == "test_filter"
    assert ds.f_filter_heave.attrs["units"] == "N"


def test_registered_contribution_reaches_the_hull(registered):
    vessel = load_vessel("ses35")
    base = _decay(vessel)
    registered(STIFFNESS_N_M)
    tr = _decay(vessel)
    np.testing.assert_allclose(tr.f_filter_heave.values, -STIFFNESS_N_M * tr.heave_filtered.values, rtol=1e-14)
    assert np.max(np.abs(tr.heave.values - base.heave.values)) > 1e-4  # it changes the motion
    # by hand, at rest with the filter state set to x: the filter's rate is −x/τ, and
    # the heave acceleration changes by −k x / m (the rigid mass matrix is diagonal;
    # the hull's added mass is not attached to the bare equilibrium model)
    eq = solve_equilibrium(assemble(vessel))
    layout = eq.model.layout
    y = eq.state()
    dy0, _ = evaluate_at(eq.model, y)
    x = 0.1
    y[layout.state("heave_filtered")] = x
    dy1, o = evaluate_at(eq.model, y)
    assert dy1[layout.state("heave_filtered")] == pytest.approx(-x / TAU_S, rel=1e-15)
    accel = layout.state("heave_velocity")
    assert dy1[accel] - dy0[accel] == pytest.approx(-STIFFNESS_N_M * x / vessel.mass.mass_kg, rel=1e-9)
    assert eq.model.output(o, "f_filter_heave") == -STIFFNESS_N_M * x


def test_inner_stage_rates_are_the_full_evaluation_s_bit_for_bit(registered):
    """The RK4 stages 2-4 call the generated ``rates`` (``evaluate`` without the output
    row). It must give ``evaluate``'s derivatives bit for bit, also of the states a kernel
    writes itself (the state-space radiation's) and of a registered subsystem's state,
    at perturbed states with waves, memory and a stage weight."""
    from ses_sim.equilibrium import equilibrium_of
    from ses_sim.hull import attach_hydrodynamics, load_hull_hydrodynamics

    registered(STIFFNESS_N_M)
    vessel = load_vessel("ses35")
    eq = equilibrium_of(vessel)
    model, _, radiation_ss, _ = attach_hydrodynamics(eq.model, load_hull_hydrodynamics(vessel, eq),
                                                     waves.calm(), 0.005)
    layout, code = model.layout, model.code
    n_state = radiation_ss.shape[0] - layout.n_dof + layout.n_fixed_states
    assert n_state > layout.n_fixed_states + 4 and "heave_filtered" in layout.state_names(n_state)
    rng = np.random.default_rng(3)
    y0 = np.concatenate([eq.state(), np.zeros(n_state - layout.n_fixed_states)])
    for _ in range(20):
        y = y0 + rng.normal(scale=1e-3, size=n_state) * np.maximum(np.abs(y0), 1.0)
        w = rng.normal(scale=0.2, size=max(len(layout.wave_terms), 1))
        memory = rng.normal(scale=1e4, size=layout.n_dof)
        dy_full, dy_rates = np.full(n_state, np.nan), np.full(n_state, np.nan)
        code.evaluate(y, w, memory, 0.00125, radiation_ss, model.params, dy_full, np.empty(layout.n_out))
        code.rates(y, w, memory, 0.00125, radiation_ss, model.params, dy_rates)
        assert np.all(np.isfinite(dy_full))
        np.testing.assert_array_equal(dy_rates, dy_full)
