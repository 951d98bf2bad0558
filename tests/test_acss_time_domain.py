"""The air-cushion supported barge of Pinkster et al. (1998) in the time domain, with its cushion modes.

The coupled walls-and-lid BEM data (:mod:`ses_sim.hydro.cushion_modes`) run through the
project's subsystem layout and Runge–Kutta loop (:mod:`ses_sim.acss`): a generalized body
with a piston and cosine modes of the inner water, and a closed adiabatic cushion.
Checked here:

- free decays: heave, pitch and roll natural frequencies within 5 % of Table I, one and
  two cushions (two-cushion pitch 4.97 rad/s);
- the reduction: the modes switched off, the closed cushion is the rigid-surface air
  spring, whose heave frequency the frequency-domain model gives in closed form;
- the air budget: the logged volume is the rest volume plus the deck's and the water
  surface's displacements, summed independently over the lid panels, and the pressure
  follows the adiabat of the unchanged air mass;
- small regular head waves against the frequency-domain model of the same data
  (``response``): heave, pitch and cushion pressure, and the pressure's zero where
  the wavelength is about the cushion length;
- leakage: air leaves only where the water inside falls below a wall's edge, by the
  orifice law, and the air mass falls by the leak integrated over the run;
- the linear model of issue 10 on the barge: the time loop's right-hand side linearised,
  with the coupled BEM data as its memory, is the frequency-domain model to 1e-6.

The CI mesh has 0.125 m lid panels; the modes are a piston and cosines up to the 2nd
order along x and the 1st across (9 DOFs for one cushion, 15 for two). Their kernels
reproduce the BEM added mass within the Ogilvie error printed (``pytest -s``).
"""

from __future__ import annotations

import numpy as np
import pytest

from ses_sim.acss import acss_linear_rao, acss_model, decay_fit, simulate_acss, static_deflection
from ses_sim.analysis.harmonics import harmonic_fit, whole_periods
from ses_sim.hydro import cushion_modes as cm
from ses_sim.plenum import ORIFICE_DP_REGULARISATION_PA
from ses_sim.waves import regular

#: Pinkster et al. (1998), Table I [rad/s].
TABLE_I = {1: {"Heave": 5.00, "Roll": 2.96, "Pitch": 4.33},
           2: {"Heave": 5.00, "Roll": 2.97, "Pitch": 4.97}}
OMEGA = np.concatenate([[0.25, 0.5, 0.75, 1.0, 1.5], np.arange(2.0, 7.801, 0.2)])
PANEL = 0.125
DT = 0.01
DECAY = {"Heave": ("heave", 0.005), "Pitch": ("pitch", 0.005), "Roll": ("roll", 0.01)}


def _data(n_cushions):
    return cm.solve_cushion_modes(cm.AcssBarge.pinkster_1998(n_cushions), OMEGA, PANEL, cache=True,
                                  n_x=2, n_y=1)


@pytest.fixture(scope="module")
def one():
    return _data(1)


@pytest.fixture(scope="module")
def one_model(one):
    model = acss_model(one, DT)
    print(f"\none cushion: {len(model.dofs)} DOFs, kernels' Ogilvie error: added mass "
          f"{model.ogilvie.attrs['max_added_mass_error']:.3f}, damping {model.ogilvie.attrs['max_damping_error']:.3f}")
    return model


def _decays(data, model):
    out = {}
    for dof, (state, value) in DECAY.items():
        run = simulate_acss(model, 20.0, initial=static_deflection(data, dof, value))
        assert run.status == "completed", run.message
        out[dof] = decay_fit(run.traces.time.values, run.traces[state].values)
    return out


@pytest.mark.parametrize("n_cushions", [1, 2])
def test_free_decays_give_table_I_natural_frequencies(n_cushions, one, one_model):
    data, model = (one, one_model) if n_cushions == 1 else (_data(2), None)
    model = model or acss_model(data, DT)
    found = _decays(data, model)
    fd = cm.natural_frequencies(data, tuple(DECAY))
    print(f"\n{n_cushions} cushion(s), free decays (time domain) against Table I and the frequency domain:")
    for dof, (omega_n, zeta) in found.items():
        ref = TABLE_I[n_cushions][dof]
        print(f"  {dof:<5} {omega_n:.3f} rad/s (zeta {zeta:.3f}): {100 * (omega_n / ref - 1):+.1f}% of Table I's "
              f"{ref}, frequency domain {float(fd.omega_n.sel(rigid_dof=dof)):.3f}")
        assert omega_n == pytest.approx(ref, rel=0.05), dof
    # Roll and pitch are lightly damped: the decay and the undamped eigenproblem agree closely;
    # heave radiates strongly (zeta about 0.2), and the two definitions part by a few per cent.
    for dof in ("Roll", "Pitch"):
        assert found[dof][0] == pytest.approx(float(fd.omega_n.sel(rigid_dof=dof)), rel=0.02), dof
    assert 0.1 < found["Heave"][1] < 0.3 and found["Roll"][1] < 0.02


def test_modes_switched_off_reduce_to_the_rigid_surface_air_spring(one):
    """Without its modes the water under the cushion is flat: heave rides the closed air spring."""
    rigid = cm.without_modes(one)
    fd = float(cm.natural_frequencies(rigid, ("Heave",)).omega_n.sel(rigid_dof="Heave"))
    model = acss_model(rigid, 0.001, kernel_duration_s=5.0)
    assert model.dofs == ("Heave", "Roll", "Pitch")
    run = simulate_acss(model, 1.0, initial={"heave": 1e-4})
    omega_n, zeta = decay_fit(run.traces.time.values, run.traces.heave.values)
    print(f"\nrigid inner surface: time-domain heave {omega_n:.2f} rad/s (zeta {zeta:.4f}), frequency domain "
          f"{fd:.2f} (closed form sqrt(C33 / (m + A33_inf))); with the modes: about 5")
    # far above the BEM data the memory is negligible: the closed form of the frequency domain
    assert omega_n == pytest.approx(fd, rel=0.005)
    assert omega_n > 15 * TABLE_I[1]["Heave"]


def test_air_budget_closes_with_the_modes_volume_changes(one, one_model):
    """Volume from the deck's motion and the lid panels' displacements; pressure on the air mass's adiabat."""
    init = static_deflection(one, "Pitch", 0.01) | {"heave": 0.004, "roll": 0.01}
    run = simulate_acss(one_model, 5.0, initial=init)
    tr = run.traces
    # the water surface at every lid panel from the logged mode amplitudes and the shapes
    modes = [str(m) for m in one.mode.values]
    amplitudes = np.stack([tr[f"mode_{m}"].values for m in modes], axis=1)       # (time, mode)
    w = amplitudes @ one.mode_shape.values                                       # (time, panel)
    x, y, area = one.lid_x.values, one.lid_y.values, one.lid_area.values
    # the deck rises with heave, with roll on the port side, and falls forward with bow-down pitch
    deck = tr["heave"].values[:, None] + y * tr["roll"].values[:, None] - x * tr["pitch"].values[:, None]
    volume = float(one.cushion_volume.item()) + ((deck - w) * area).sum(axis=1)
    np.testing.assert_allclose(tr.v_cushion.values, volume, rtol=1e-12)
    assert np.ptp(volume) > 0.02 * volume.mean()                   # the modes and the deck did move
    # nothing leaks from a closed cushion: the air mass is the rest mass, and p V^kappa its constant
    mass = tr.air_mass_cushion.values
    np.testing.assert_allclose(mass, mass[0], rtol=1e-14)
    barge = cm.AcssBarge.pinkster_1998(1)
    absolute = tr.p_cushion.values + barge.p_atm_pa
    adiabat = (barge.p_atm_pa + barge.cushion_pressure_pa) * float(one.cushion_volume.item()) ** barge.kappa
    np.testing.assert_allclose(absolute * tr.v_cushion.values**barge.kappa, adiabat, rtol=1e-12)


def test_small_head_waves_agree_with_the_frequency_domain_model(one, one_model):
    """The time loop (kernels, adiabatic air, wave table) against [-w^2 (M+A) + i w B + C] q = F."""
    omegas = np.array([2.5, 3.5, 4.3, 4.8, 5.5, 6.5, 7.5])
    amplitude = 0.001                                              # kA below 0.006
    fd = cm.response(one, omegas)
    td = {ch: [] for ch in ("heave", "pitch", "p_cushion")}
    for w in omegas:
        run = simulate_acss(one_model, 60.0, sea=regular(2 * amplitude, 2 * np.pi / w), ramp_s=10.0)
        assert run.status == "completed", run.message
        t = run.traces.time.values
        window = whole_periods(t, w, t[-1], 20)
        for ch in td:
            td[ch].append(harmonic_fit(t[window], run.traces[ch].values[window], w, 3).first / amplitude)
    head = fd.sel(wave_direction=cm.HEAD_SEAS)
    ref = {"heave": head.rao.sel(dof="Heave").values, "pitch": head.rao.sel(dof="Pitch").values,
           "p_cushion": head.cushion_pressure.sel(cushion="cushion").values}
    print("\nsmall head waves, time domain against frequency domain (|difference| / peak):")
    for ch, values in td.items():
        values = np.array(values)
        error = np.abs(values - ref[ch]) / np.abs(ref[ch]).max()
        print(f"  {ch:<9} " + "  ".join(f"{w:.1f}: {e:.3f}" for w, e in zip(omegas, error)))
        # the kernels' added-mass error (Ogilvie, printed with the model) shows most in the pressure
        assert error.max() < (0.07 if ch == "p_cushion" else 0.04), ch
    # the cushion pressure nearly vanishes where the wavelength is about the cushion length
    p = np.abs(td["p_cushion"])
    assert p[list(omegas).index(4.8)] < 0.1 * p.max()


def test_air_leaks_only_where_the_water_inside_falls_below_a_wall(one, one_model):
    """A 1.3 cm wave at the pitch resonance opens gaps under the end walls; 1 cm does not."""
    sea = {a: regular(2 * a, 2 * np.pi / 4.3) for a in (0.01, 0.013)}
    calm_enough = simulate_acss(one_model, 40.0, sea=sea[0.01], ramp_s=10.0).traces
    assert calm_enough.wall_gap_cushion.max() < 0 and np.all(calm_enough.mdot_leak_cushion.values == 0)
    run = simulate_acss(one_model, 40.0, sea=sea[0.013], ramp_s=10.0)
    assert run.status == "completed", run.message
    tr = run.traces
    t, mass, mdot = tr.time.values, tr.air_mass_cushion.values, tr.mdot_leak_cushion.values
    lost = mass[0] - mass[-1]
    print(f"\n1.3 cm wave at 4.3 rad/s: widest gap {1e3 * float(tr.wall_gap_cushion.max()):.1f} mm, open "
          f"{100 * np.mean(tr.leak_area_cushion.values > 0):.0f} % of the time, {100 * lost / mass[0]:.0f} % of "
          f"the air lost, pressure down to {float(tr.p_cushion.min()):.0f} Pa (rest 490)")
    assert lost > 0.1 * mass[0]
    # the air mass falls by the leak integrated over the run (trapezoid of the logged flow)
    assert lost == pytest.approx(np.trapezoid(mdot, t), rel=2e-3)
    # the gaps, from the logged motions and modes: each outer wall's edge against the water at the
    # lid panels next to it (the wall rises by heave + y roll - x pitch where it stands)
    barge = cm.AcssBarge.pinkster_1998(1)
    a, b = barge.inner_half_length_m, barge.inner_half_beam_m
    modes = [str(m) for m in one.mode.values]
    w = np.stack([tr[f"mode_{m}"].values for m in modes], axis=1) @ one.mode_shape.values
    x, y = one.lid_x.values, one.lid_y.values
    heave, roll, pitch = (tr[n].values[:, None] for n in ("heave", "roll", "pitch"))
    dx, dy = 2 * a / np.unique(x.round(9)).size, 2 * b / np.unique(y.round(9)).size
    gaps, lengths = [], []
    for at, x_wall, y_wall, length in ((np.isclose(x, x.max()), a, y, dy), (np.isclose(x, x.min()), -a, y, dy),
                                       (np.isclose(y, y.max()), x, b, dx), (np.isclose(y, y.min()), x, -b, dx)):
        xw = np.broadcast_to(x_wall, x.shape)[at]
        yw = np.broadcast_to(y_wall, y.shape)[at]
        gaps.append(barge.inner_level_m - barge.draft_m + heave + yw * roll - xw * pitch - w[:, at])
        lengths.append(np.full(at.sum(), length))
    gaps, lengths = np.concatenate(gaps, axis=1), np.concatenate(lengths)
    np.testing.assert_allclose(tr.wall_gap_cushion.values, gaps.max(axis=1), atol=1e-12)
    # each open element an orifice of its gap's height, driven by the head of water below the edge,
    # at the cushion's density
    rho = mass / tr.v_cushion.values
    open_gap = np.maximum(gaps, 0.0)
    head = 1000 * 9.81 * open_gap                        # ρ_w g gap, regularised as plenum.orifice_flow says
    root = head / (head**2 + ORIFICE_DP_REGULARISATION_PA**2) ** 0.25
    flow = 0.61 * (open_gap * lengths * np.sqrt(2 / rho[:, None]) * root).sum(axis=1)
    np.testing.assert_allclose(tr.leak_area_cushion.values, (open_gap * lengths).sum(axis=1), atol=1e-14)
    np.testing.assert_allclose(mdot, rho * flow, rtol=1e-9, atol=1e-12 * mdot.max())


@pytest.mark.parametrize("n_cushions", [1, 2])
def test_the_linearised_time_loop_is_the_frequency_domain_model(n_cushions, one):
    """The barge's generated right-hand side linearised about rest, with the coupled BEM data as its
    memory (analysis.linear), against the frequency-domain model assembled from the matrices."""
    data = one if n_cushions == 1 else _data(2)
    omegas = data.omega.values[::4]                          # BEM frequencies: no interpolation between them
    lin = acss_linear_rao(acss_model(data, DT), omegas)
    fd = cm.response(data, omegas).sel(wave_direction=cm.HEAD_SEAS)
    for channel, ref in [("heave", fd.rao.sel(dof="Heave")), ("pitch", fd.rao.sel(dof="Pitch")),
                         *((f"mode_{m}", fd.rao.sel(dof=str(m))) for m in data.mode.values),
                         *((f"p_{c}", fd.cushion_pressure.sel(cushion=str(c))) for c in data.cushion.values)]:
        value = lin[channel].sel(complex="re").values + 1j * lin[channel].sel(complex="im").values
        np.testing.assert_allclose(value, ref.values, rtol=0, atol=1e-6 * np.abs(ref.values).max(), err_msg=channel)


def test_a_run_in_chunks_is_the_run_in_one_bit_for_bit(one_model):
    """The wave table and the velocity history are held one chunk at a time (ses_sim.chunks):
    the shortest chunks (256 steps, 2.56 s) against the 10 s kernel window slide the history
    several times a window."""
    sea = regular(0.004, 2 * np.pi / 4.3)
    whole = simulate_acss(one_model, 24.0, sea=sea, ramp_s=5.0, chunk_s=1000.0).traces
    blocks = []
    chunked = simulate_acss(one_model, 24.0, sea=sea, ramp_s=5.0, chunk_s=1.0,
                            on_block=lambda t, rows: blocks.append(t.size)).traces
    assert len(blocks) == 10 and sum(blocks) == whole.time.size
    for name in whole.data_vars:
        np.testing.assert_array_equal(chunked[name].values, whole[name].values, err_msg=name)
    np.testing.assert_array_equal(chunked.time.values, whole.time.values)


def test_air_passes_under_the_bulkhead_only_from_the_side_that_pushes_it(one):
    """Two cushions, the aft one's water lowered at the bulkhead below the edge (its first sloshing
    mode at 0.13). Its air passes into the fore cushion only where its pressure exceeds the water's
    at the edge on the fore side: with 1 % more air aft it does, by the walls' orifice law element
    by element along the bulkhead (from the state's motions, modes and pressures); with 1 % more
    air fore the same open gap passes none. Each cushion's air mass changes by what leaves under its
    walls and what crosses the bulkhead."""
    from ses_sim.model import evaluate_at

    two = _data(2)
    model = acss_model(two, DT)
    layout = model.layout
    assert "mdot_bulkhead_aft" in layout.channel_names
    assert not [c for c in acss_model(one, DT).layout.channel_names if "bulkhead" in c]
    barge = cm.AcssBarge.pinkster_1998(2)
    modes = [str(m) for m in two.mode.values]
    outs = {}
    for more in ("aft", "fore"):
        y = model.initial_state({"mode_aft_x1y0": 0.13})
        y[layout.state(f"air_mass_{more}")] *= 1.01
        dy, o = evaluate_at(model, y)
        out = {ch: o[layout.out(ch)] for ch in layout.channel_names}
        outs[more] = out
        for c, other in (("aft", "fore"), ("fore", "aft")):
            assert dy[layout.state(f"air_mass_{c}")] == pytest.approx(
                -out[f"mdot_leak_{c}"] - out[f"mdot_bulkhead_{c}"] + out[f"mdot_bulkhead_{other}"], rel=1e-12, abs=1e-15)
        # the gaps under the bulkhead on each side: its edge at x = ∓t/2 against the water at the lid
        # panels next to it, the elements paired across by y
        q = np.array([y[layout.state(f"mode_{m}")] for m in modes])
        heave, roll, pitch = (y[layout.state(n)] for n in ("heave", "roll", "pitch"))
        gaps = {}
        for k, (side, x_wall) in enumerate((("aft", -barge.bulkhead_m / 2), ("fore", barge.bulkhead_m / 2))):
            on = np.flatnonzero(two.lid_cushion.values == k)
            x = two.lid_x.values[on]
            at = on[np.isclose(x, x.max() if side == "aft" else x.min())]
            at = at[np.argsort(two.lid_y.values[at])]
            w = q @ two.mode_shape.values[:, at]
            gaps[side] = barge.inner_level_m - barge.draft_m + heave + two.lid_y.values[at] * roll - x_wall * pitch - w
        assert out["bulkhead_gap_aft"] == pytest.approx(gaps["aft"].max(), abs=1e-12) and out["bulkhead_gap_aft"] > 0
        assert out["bulkhead_gap_fore"] == pytest.approx(gaps["fore"].max(), abs=1e-12) and out["bulkhead_gap_fore"] < 0
        length = 2 * barge.inner_half_beam_m / gaps["aft"].size
        rho = y[layout.state("air_mass_aft")] / out["v_aft"]
        dp = out["p_aft"] - out["p_fore"] + 1000 * 9.81 * np.minimum(gaps["fore"], 0.0)
        passing = (gaps["aft"] > 0) & (dp > 0)
        head = np.where(passing, dp, 0.0)
        root = head / (head**2 + ORIFICE_DP_REGULARISATION_PA**2) ** 0.25
        flow = 0.61 * np.sum(np.where(passing, gaps["aft"], 0.0) * length * np.sqrt(2 / rho) * root)
        assert out["mdot_bulkhead_aft"] == pytest.approx(rho * flow, rel=1e-9, abs=1e-15)
        assert out["mdot_bulkhead_fore"] == 0.0
    assert outs["aft"]["mdot_bulkhead_aft"] > 0 and outs["aft"]["p_aft"] > outs["aft"]["p_fore"]
    assert outs["fore"]["mdot_bulkhead_aft"] == 0.0 and outs["fore"]["p_fore"] > outs["fore"]["p_aft"]
    print(f"\nmore air aft: {1e3 * outs['aft']['mdot_bulkhead_aft']:.1f} g/s cross the bulkhead "
          f"(p_aft − p_fore {outs['aft']['p_aft'] - outs['aft']['p_fore']:.0f} Pa, widest gap "
          f"{1e3 * outs['aft']['bulkhead_gap_aft']:.1f} mm); more air fore: none")
