"""The ship's cushion over a responding water surface: ``cushion.water_response = "strip2d"`` or ``"patch3d"``.

The 2-D pressure-strip response (:mod:`ses_sim.hydro.cushion_waves`) or the 3-D free
patch's (:mod:`ses_sim.hydro.cushion_patch`) coupled into the cushion's volume by
:mod:`ses_sim.subsystems.cushion_waves`. Checked here, for both where it applies:

- off by default, the layout has no such subsystem (tests/test_oracle.py pins the bits);
- on, the water the pressure pushes down adds to the cushion's air volume (the sign);
- on, in a small regular head wave at 50 kn, the time loop's cushion pressure is the
  linear model's (which linearises the same subsystem), and the water volume it logs is
  the exact transfer function times the logged pressure;
- on, the craft's cushion mode moves (Moulijn's comparison; the measured effect on the
  RAOs is in docs/model.md, "Cushion-generated waves"): the strip lowers it and takes
  damping away, the patch damps the RAO peaks;
- at low speed, where the response cannot be fitted, one line and exit status 2.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ses_sim_cli, small_regular_wave_run
from ses_sim import waves
from ses_sim.analysis.harmonics import harmonic_fit
from ses_sim.analysis.linear import linear_rao, natural_modes
from ses_sim.analysis.rao import wave_frequency_of
from ses_sim.config import load_vessel, with_value
from ses_sim.equilibrium import equilibrium_of
from ses_sim.hydro.cushion_patch import patch_volume_transfer
from ses_sim.hydro.cushion_waves import volume_transfer
from ses_sim.model import assemble
from ses_sim.run import RunOptions, simulate

G = 9.81


@pytest.fixture(scope="module")
def ships():
    off = load_vessel("ses35")
    return off, with_value(off, "cushion.water_response", "strip2d", "test")


@pytest.fixture(scope="module")
def models(ships):
    off, strip = ships
    return {"incident": off, "strip2d": strip, "patch3d": with_value(off, "cushion.water_response", "patch3d", "test")}


def _exact_volume(vessel, omega_e):
    """V̂/p̂ [m³/Pa] of the vessel's water model at ω_e and its speed."""
    c, rho = vessel.cushion, vessel.environment.rho_water_kg_m3
    if c.water_response == "strip2d":
        return c.beam_m * complex(volume_transfer(omega_e, vessel.speed_m_s, c.x_aft_m, c.x_fwd_m, rho=rho, g=G)[0])
    return complex(patch_volume_transfer(omega_e, vessel.speed_m_s, c.x_aft_m, c.x_fwd_m, c.beam_m, rho=rho, g=G))


@pytest.mark.parametrize("model", ["strip2d", "patch3d"])
def test_off_by_default_and_on_adds_the_subsystem(models, model):
    off, on = models["incident"], models[model]
    assert off.cushion.water_response == "incident"
    names = {s.name for s in assemble(off).layout.subsystems}
    assert "cushion_waves" not in names
    layout = assemble(on).layout
    assert "cushion_waves" in {s.name for s in layout.subsystems}
    assert [c.signal for c in layout.sums["cushion_volume_taken"]] == ["bag_cushion_volume", "v_cushion_waves"]


@pytest.mark.parametrize("model", ["strip2d", "patch3d"])
def test_the_water_pushed_down_adds_to_the_cushion_volume(models, model):
    """Calm-water decay: the logged volume is the deck's geometry less the bag's share, plus V_w."""
    on = models[model]
    eq = equilibrium_of(on)
    run = simulate(on, waves.calm(), RunOptions(duration_s=5.0, dt_s=0.002, initial_heave_m=0.05, progress=False,
                                                keep_traces=True), equilibrium=eq)
    tr = run.traces
    c, env = on.cushion, on.environment
    z3, z5 = eq.heave_m + tr["heave"].values, eq.trim_rad + tr["pitch"].values
    depression = eq.p_cushion_pa / (env.rho_water_kg_m3 * env.g_m_s2)
    geometric = tr.cushion_area.values * (c.wet_deck_height_m + depression + z3 - tr.cushion_x_centroid.values * z5)
    water = tr.v_cushion_waves.values
    assert np.abs(water).max() > 1e-3 * tr.v_cushion.values.mean()      # the water did respond
    np.testing.assert_allclose(tr.v_cushion.values, geometric - on.stern_seal.cushion_volume_taken_m3 + water,
                               rtol=1e-12)


@pytest.mark.parametrize("model, omega_e", [("strip2d", 8.35), ("strip2d", 10.0), ("patch3d", 8.1),
                                            ("patch3d", 10.0)])
def test_time_loop_matches_the_linear_model_and_the_exact_response(models, model, omega_e):
    on = models[model]
    amplitude = 0.002
    tr, window, p_per_m, p_lin = small_regular_wave_run(on, omega_e, amplitude)
    t = tr.time.values
    p = p_per_m * amplitude
    v = harmonic_fit(t[window], tr.v_cushion_waves.values[window], omega_e, 3).first
    assert abs(p_per_m - p_lin) < 0.01 * abs(p_lin)
    expected = _exact_volume(on, omega_e) * p
    print(f"\n{model}, 50 kn, omega_e {omega_e}: p_cushion {abs(p) / amplitude:.0f} Pa/m (linear {abs(p_lin):.0f}); "
          f"water volume {abs(v):.4g} m^3 against the exact response {abs(expected):.4g} "
          f"({100 * abs(v - expected) / abs(expected):.2f} %)")
    assert abs(v - expected) < 0.02 * abs(expected)


def test_the_interaction_moves_the_cushion_mode(ships):
    off, on = ships
    mode = {}
    for label, vessel in (("off", off), ("on", on)):
        # the lightly damped heave-cushion mode between 5 and 10 rad/s
        found = [lam for lam, _ in natural_modes(vessel) if 5 < abs(lam.imag) < 10 and -lam.real / abs(lam) < 0.3]
        assert len(found) == 1, (label, found)
        mode[label] = found[0]
    w_off, w_on = abs(mode["off"].imag), abs(mode["on"].imag)
    z_off, z_on = (-mode[k].real / abs(mode[k]) for k in ("off", "on"))
    print(f"\nses35 at 50 kn, cushion mode: {w_off:.3f} rad/s (zeta {z_off:.3f}) without the water's response, "
          f"{w_on:.3f} (zeta {z_on:.3f}) with it")
    # at 50 kn the mode sits where the water's compliance is compliant and, in the body frame, gives
    # energy (docs/model.md, "Effect on ses35"): lower and less damped, against Moulijn's direction
    assert w_on < 0.97 * w_off and z_on < 0.7 * z_off


def _peaks(vessel, omega_e):
    """|RAO| peaks of p_cushion and the bow acceleration over ω_e (head seas, linear model)."""
    rao = linear_rao(vessel, wave_frequency_of(omega_e, vessel.speed_m_s, G), above_data="tail")
    return {ch: float(np.max(np.abs(rao[ch].sel(complex="re").values + 1j * rao[ch].sel(complex="im").values)))
            for ch in ("p_cushion", "acc_bow")}


def test_the_free_patch_damps_the_cushion_mode(models):
    """ses35 at 50 kn: the 3-D patch's water is passive (tests/test_cushion_patch.py) and takes a third
    off the cushion-mode peaks (docs/model.md, "Effect on ses35"); the strip raises them by a fifth."""
    omega_e = np.linspace(6.0, 10.5, 46)
    base = _peaks(models["incident"], omega_e)
    ratio = {m: {ch: _peaks(models[m], omega_e)[ch] / base[ch] for ch in base} for m in ("strip2d", "patch3d")}
    print(f"\nses35 at 50 kn, cushion-mode peaks with / without the water's response: {ratio}")
    for ch in base:
        assert 0.6 < ratio["patch3d"][ch] < 0.75
        assert 1.1 < ratio["strip2d"][ch] < 1.3


@pytest.mark.parametrize("model", ["strip2d", "patch3d"])
def test_low_speed_is_refused_in_one_line(tmp_path, model):
    r = ses_sim_cli("run", "ses35", "--speed-kn", "2", "--sea", "calm", "--duration", "1", "--water-response",
                    model, "--out", "x.mcap", cwd=tmp_path)
    assert r.returncode == 2 and "cushion.water_response" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
