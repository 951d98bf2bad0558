"""The seal gaps and the wet deck over the cushion-generated waves: ``cushion.seal_water = "cushion_waves"``.

With the 2-D strip (``cushion.water_response = "strip2d"``) the surface elevations the
oscillating cushion pressure makes at the cushion's two ends
(:func:`ses_sim.hydro.cushion_waves.end_elevation_transfer`) are fitted with states of
their own and added to the water the bow fingers, the stern bag and the wet deck see
there (:mod:`ses_sim.subsystems.cushion_waves`). Checked here:

- each end's fit against the strip's closed form over the band, and its ω = 0 value;
- in the generated right-hand side, the seals and the wet deck see the incident wave
  plus the fitted end elevation, to the last bit, while the hulls' keels see the
  incident wave only; the end states obey their fitted ẋ = A x + B (p_c − p_c0);
- in a small regular head wave at 50 kn, the time loop's cushion pressure is the linear
  model's, and the logged end elevations are the closed form times the logged pressure;
- the effect on the cushion-mode peaks, against the strip alone (docs/model.md,
  "Cushion-generated waves");
- with the 3-D patch, which has no end elevations, one line and exit status 2.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ses_sim_cli, small_regular_wave_run
from ses_sim.analysis.harmonics import harmonic_fit
from ses_sim.analysis.linear import linear_rao
from ses_sim.analysis.rao import wave_frequency_of
from ses_sim.config import load_vessel, with_value
from ses_sim.equilibrium import equilibrium_of
from ses_sim.hydro.cushion_waves import end_elevation_transfer
from ses_sim.model import evaluate_at
from ses_sim.subsystems.cushion_waves import DEFAULT_BAND, FIT_TOLERANCE, end_fits_for_vessel

G = 9.81
ENDS = ("bow_seal", "stern_seal")
SEAL_CHANNELS = ("gap_bow", "bow_immersion", "q_leak_bow", "gap_stern", "bag_contact_length", "f_seal_heave",
                 "f_seal_pitch", "q_leak_stern", "wet_deck_clearance", "v_cushion", "p_cushion", "f_cushion_heave")


@pytest.fixture(scope="module")
def ships():
    strip = with_value(load_vessel("ses35"), "cushion.water_response", "strip2d", "test")
    return strip, with_value(strip, "cushion.seal_water", "cushion_waves", "test")


def _closed_form(vessel, omega):
    c, env = vessel.cushion, vessel.environment
    return dict(zip(ENDS, end_elevation_transfer(omega, vessel.speed_m_s, c.x_aft_m, c.x_fwd_m,
                                                 rho=env.rho_water_kg_m3, g=env.g_m_s2)))


def test_each_end_s_fit_reproduces_the_strip_s_closed_form(ships):
    _, on = ships
    fits = end_fits_for_vessel(on)
    omega = np.linspace(*DEFAULT_BAND, 401)                 # not the fit's own grid
    exact, at_rest = _closed_form(on, omega), _closed_form(on, np.array([0.0]))
    for end in ENDS:
        f = fits[end]
        eye = np.eye(f.order)
        # the realisation's response, formed here from its matrices
        response = np.array([f.c @ np.linalg.solve(1j * w * eye - f.a, f.b) for w in omega])
        peak = np.max(np.abs(exact[end]))
        err = np.max(np.abs(response - exact[end])) / peak
        print(f"\n{end}: {f.order} states, largest error {100 * err:.2f} % of the peak {peak * 1e4:.3f} m per 10 kPa")
        assert err <= 1.05 * FIT_TOLERANCE
        assert -f.c @ np.linalg.solve(f.a, f.b) == pytest.approx(at_rest[end][0].real, rel=1e-9)
        assert np.max(np.linalg.eigvals(f.a).real) < 0


def test_the_seals_and_the_deck_see_the_end_elevations_and_the_keels_do_not(ships):
    strip, on = ships
    m_on, m_strip = equilibrium_of(on).model, equilibrium_of(strip).model
    lay_on, lay_strip = m_on.layout, m_strip.layout
    fits = end_fits_for_vessel(on)
    rng = np.random.default_rng(5)
    y_strip = equilibrium_of(strip).state() + 0.0
    y_strip[lay_strip.state("heave")] += 0.04
    y_strip[lay_strip.state("pitch")] += 0.002
    volume_states = [n for n in lay_strip.state_names(lay_strip.n_fixed_states) if n.startswith("cushion_wave_x")]
    for n in volume_states:
        y_strip[lay_strip.state(n)] = rng.normal(scale=1e2)
    y_on = np.zeros(lay_on.n_fixed_states)
    for n in lay_strip.state_names(lay_strip.n_fixed_states):
        y_on[lay_on.state(n)] = y_strip[lay_strip.state(n)]
    end_states = {end: [lay_on.state(f"cushion_wave_{end.split('_')[0]}_x{k}") for k in range(fits[end].order)]
                  for end in ENDS}
    for idx in end_states.values():
        y_on[idx] = rng.normal(scale=5e3, size=len(idx))
    others = {"wave_cg": 0.02, "wave_hull_fwd_end": 0.05, "wave_hull_aft_end": -0.03}
    _, o_on = evaluate_at(m_on, y_on, others)
    zeta = {end: o_on[lay_on.out(f"cushion_wave_{end}")] for end in ENDS}   # the states', whatever the sea
    for end in ENDS:
        assert zeta[end] == pytest.approx(np.dot(fits[end].c, y_on[end_states[end]]), rel=1e-12)
        assert abs(zeta[end]) > 0.01                              # the case moves the water by centimetres
    # two seas, by the water they make at the seals with the end elevations: the fingers clear of the
    # water and the deck's aft end the nearest it; the fingers immersed (bent back: the footprint's
    # strip) and the deck's bow end the nearest
    for bow, stern, immersed, deck_end in ((-0.3, 0.6, False, "stern"), (0.45, -0.3, True, "bow")):
        row = {"wave_bow_seal": bow - zeta["bow_seal"], "wave_stern_seal": stern - zeta["stern_seal"], **others}
        dy_on, o_on = evaluate_at(m_on, y_on, row)
        # the same state with the end elevations put into the incident wave at the seals
        shifted = {**row, "wave_bow_seal": row["wave_bow_seal"] + zeta["bow_seal"],
                   "wave_stern_seal": row["wave_stern_seal"] + zeta["stern_seal"]}
        _, o_shifted = evaluate_at(m_strip, y_strip, shifted)
        _, o_strip = evaluate_at(m_strip, y_strip, row)
        assert (o_on[lay_on.out("bow_immersion")] > 0) == immersed
        # which end of the deck is the nearest the water: moving the other end's water changes nothing
        other = "wave_stern_seal" if deck_end == "bow" else "wave_bow_seal"
        _, o_moved = evaluate_at(m_strip, y_strip, {**shifted, other: shifted[other] - 0.01})
        assert o_moved[lay_strip.out("wet_deck_clearance")] == o_shifted[lay_strip.out("wet_deck_clearance")]
        for ch in SEAL_CHANNELS:
            assert o_on[lay_on.out(ch)] == o_shifted[lay_strip.out(ch)], (ch, deck_end)
        assert any(o_on[lay_on.out(ch)] != o_strip[lay_strip.out(ch)] for ch in ("gap_stern", "bag_contact_length"))
        assert o_on[lay_on.out("wet_deck_clearance")] != o_strip[lay_strip.out("wet_deck_clearance")]
        for ch in ("keel_immersion_bow_seal", "keel_immersion_stern_seal", "wave_bow_seal", "wave_stern_seal"):
            assert o_on[lay_on.out(ch)] == o_strip[lay_strip.out(ch)], ch
    # the end states: ẋ = A x + B (p_c − p_c0), each block with its own fit
    dp = o_on[lay_on.out("p_cushion")] - m_on.param("cushion_waves.p_ref")
    for end in ENDS:
        x = y_on[end_states[end]]
        np.testing.assert_allclose(dy_on[end_states[end]], fits[end].a @ x + fits[end].b * dp, rtol=1e-12,
                                   atol=1e-12 * np.max(np.abs(fits[end].a @ x)))


def test_time_loop_end_elevations_are_the_closed_form_times_the_pressure(ships):
    _, on = ships
    omega_e, amplitude = 8.35, 0.002
    tr, window, p, p_lin = small_regular_wave_run(on, omega_e, amplitude)
    assert abs(p - p_lin) < 0.01 * abs(p_lin)
    t = tr.time.values
    exact = _closed_form(on, np.array([omega_e]))
    for end in ENDS:
        zeta = harmonic_fit(t[window], tr[f"cushion_wave_{end}"].values[window], omega_e, 3).first
        expected = complex(exact[end][0]) * p * amplitude
        print(f"\n{end}, 50 kn, omega_e {omega_e}: {abs(zeta) * 1e3:.3f} mm against the closed form's "
              f"{abs(expected) * 1e3:.3f} mm ({100 * abs(zeta - expected) / abs(expected):.2f} %)")
        assert abs(zeta - expected) < 0.02 * abs(expected)


def _pressure_peak(vessel, omega_e):
    rao = linear_rao(vessel, wave_frequency_of(omega_e, vessel.speed_m_s, G), above_data="tail")
    return float(np.max(np.abs(rao.p_cushion.sel(complex="re").values + 1j * rao.p_cushion.sel(complex="im").values)))


def test_the_end_elevations_take_a_third_off_the_strip_s_pressure_peak_at_50_kn(ships):
    """Measured (docs/model.md, "Cushion-generated waves"): the seals' share of the strip's water
    changes the cushion-mode peak by −33 % at 50 kn (and +24 % at 35 kn, −42 % at 58 kn)."""
    strip, on = ships
    omega_e = np.linspace(2.0, 16.0, 141)
    ratio = _pressure_peak(on, omega_e) / _pressure_peak(strip, omega_e)
    print(f"\nses35 at 50 kn, cushion-pressure RAO peak with / without the end elevations at the seals: {ratio:.3f}")
    assert 0.6 < ratio < 0.75


def test_the_3d_patch_with_seal_water_is_refused_in_one_line(tmp_path):
    r = ses_sim_cli("run", "ses35", "--sea", "calm", "--duration", "1", "--water-response", "patch3d",
                    "--seal-water", "cushion_waves", "--out", "x.mcap", cwd=tmp_path)
    assert r.returncode == 2 and "cushion.seal_water" in r.stderr and "strip2d" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.mcap").exists()
