"""The physical range of a run: a run that leaves it stops, names the cause, and keeps its log.

* the side hulls out of the water at every station (the linear hull model no longer holds);
* a keel out of the water at one hull end only (with the linear restoring, unless
  ``hull.keel_emergence = "report"``);
* the wet deck in the water inside the cushion;
* a large wave that drives the craft out of its range in the middle of a run.

Each stop is checked against the geometry by hand: the logged clearance that
tripped it, and the rows before it inside the range.
"""

from __future__ import annotations

import numpy as np
import pytest

from ses_sim import waves
from ses_sim.config import load_vessel
from ses_sim.mcap_log import read_log
from ses_sim.run import DIVERGED, RunOptions, simulate


@pytest.fixture(scope="module")
def ses35():
    return load_vessel("ses35")


def test_keel_out_of_the_water_stops_the_run(ses35, tmp_path):
    path = tmp_path / "keel.mcap"
    r = simulate(ses35, waves.calm(), RunOptions(duration_s=5.0, initial_heave_m=1.0, progress=False),
                 log_path=path)
    assert r.status == DIVERGED and "hulls left the water" in r.message and "t = 0.000 s" in r.message
    # by hand: the keel is 0.703 m deep at rest; lifted 1 m it stands 0.297 m clear at both ends
    eq = r.equilibrium
    for name in ("keel_immersion_fwd", "keel_immersion_aft", "hull_immersion"):
        assert r.traces[name].values[0] == pytest.approx(eq.draft_m - 1.0, abs=1e-12)
    assert read_log(path).hull_immersion.values[0] == r.traces.hull_immersion.values[0]


def test_a_keel_out_at_one_end_stops_a_linear_run(ses35, tmp_path):
    """Trimmed 2.5 deg bow down, the keel's aft station is out and the stern seal station still in.

    The fore and aft stations of a box hull are its section table's end slices, half a slice
    (35 m / 40 / 2) in from the ends."""
    import math

    from ses_sim.config import with_value
    from ses_sim.summary import summary_table

    pitch = math.radians(2.5)
    options = RunOptions(duration_s=5.0, initial_pitch_rad=pitch, progress=False)
    r = simulate(ses35, waves.calm(), options, log_path=tmp_path / "keel_end.mcap")
    assert r.status == DIVERGED and "a keel left the water" in r.message and "t = 0.000 s" in r.message
    # by hand: at x the keel lies T − z3 + x z5 below the calm water (motions from the equilibrium draft)
    end = 17.5 - 35.0 / 40 / 2
    depth = {x: r.equilibrium.draft_m + x * pitch for x in (-end, -14.0, 14.0, end)}
    assert depth[-end] < 0.0 < depth[-14.0]
    tr = r.traces
    for name, x in (("aft", -end), ("stern_seal", -14.0), ("bow_seal", 14.0), ("fwd", end)):
        assert tr[f"keel_immersion_{name}"].values[0] == pytest.approx(depth[x], abs=1e-12), name
    assert tr.keel_immersion_least.values[0] == pytest.approx(depth[-end], abs=1e-12)
    assert tr.hull_immersion.values[0] == pytest.approx(depth[end], abs=1e-12)
    assert read_log(tmp_path / "keel_end.mcap").keel_immersion_least.values[0] == tr.keel_immersion_least.values[0]
    # counted instead: the run goes on, and the summary gives the share of the time
    counted = simulate(with_value(ses35, "hull.keel_emergence", "report", "test"), waves.calm(), options)
    assert counted.status == "completed"
    out_share = float(np.mean(counted.traces.keel_immersion_aft.values <= 0.0))
    assert 0.0 < out_share < 1.0
    assert f"at the stern end {out_share:.1%}" in summary_table(counted)
    # the nonlinear restoring carries an emerging hull: no stop
    carried = simulate(with_value(ses35, "hull.restoring", "nonlinear", "test"), waves.calm(), options)
    assert carried.status == "completed"


def test_wet_deck_in_the_water_stops_the_run(ses35, tmp_path):
    r = simulate(ses35, waves.calm(), RunOptions(duration_s=5.0, initial_heave_m=-2.05, progress=False),
                 log_path=tmp_path / "deck.mcap")
    assert r.status == DIVERGED and "wet deck entered the water" in r.message
    # by hand: at rest the deck is h + z3 above the design waterline (h = 1.512 m, z3 the
    # equilibrium heave), the inner water p_c/(ρ g) (0.488 m) below it: 2.0 m of air;
    # 2.05 m down leaves it about 5 cm under water
    env = ses35.environment
    air_at_rest = (ses35.cushion.wet_deck_height_m + r.equilibrium.heave_m
                   + r.equilibrium.p_cushion_pa / (env.rho_water_kg_m3 * env.g_m_s2))
    clearance = r.traces.wet_deck_clearance.values[0]
    assert clearance == pytest.approx(air_at_rest - 2.05, abs=1e-9) and clearance < 0.0


def test_a_large_sea_stops_the_run_where_it_leaves_the_range(ses35):
    sea = waves.regular(2.5, 6.0)  # H/λ = 0.044: a real wave, too big for this craft
    # logged at every step, so that the row that left the range is in the traces
    r = simulate(ses35, sea, RunOptions(duration_s=60.0, ramp_s=5.0, log_rate_hz=200.0, progress=False))
    assert r.status == DIVERGED and ("keel left" in r.message or "wet deck" in r.message)
    assert 0.5 < r.time_s < 60.0  # in the middle of the run, as the wave grows
    tr = r.traces
    inside = np.minimum(tr.keel_immersion_least.values, tr.wet_deck_clearance.values)
    assert inside[-1] <= 0.0 and np.all(inside[:-1] > 0.0)


def test_a_divergence_names_the_pitch_stability_margin():
    """A run that goes non-finite (here: a 0.1 s step the valves' acceleration filters cannot take)
    says how much of the water's and the cushion's pitch stiffness is left at rest."""
    import re

    from ses_sim.config import with_value
    from ses_sim.equilibrium import equilibrium_of, static_stiffness
    from ses_sim.hull import attach_hydrodynamics, load_hull_hydrodynamics

    vessel = with_value(load_vessel("ses35"), "ride_control.enabled", True, "test")
    result = simulate(vessel, waves.calm(), RunOptions(duration_s=20.0, dt_s=0.1, log_rate_hz=10.0,
                                                       initial_heave_m=0.1, progress=False))
    assert result.status == "diverged" and "NaN" in result.message
    found = re.search(r"pitch stiffness C55 = (\S+) N m/rad is (\d+)% of the (\S+) the water", result.message)
    assert found, result.message
    c55, share, restoring = float(found[1]), int(found[2]), float(found[3])
    eq = equilibrium_of(vessel)
    model = attach_hydrodynamics(eq.model, load_hull_hydrodynamics(vessel, eq), waves.calm(), 0.1)[0]
    k55 = static_stiffness(model, eq.state())[1, 1]
    gravity = vessel.mass.mass_kg * vessel.environment.g_m_s2 * vessel.mass.zg_m
    munk = float(model.param("radiation.c_inf")[3])
    assert c55 == pytest.approx(k55, rel=1e-2) and restoring == pytest.approx(k55 + gravity - munk, rel=1e-2)
    assert share == round(100 * k55 / (k55 + gravity - munk))
