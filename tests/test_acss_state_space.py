"""The barge's radiation memory as the states of a common-pole fit of the coupled memory matrix.

:func:`ses_sim.hydro.matrix_fit.fit_memory_matrix` fits every entry of
``K(jω) = B(ω) − B∞ + jω (A(ω) − A∞)`` of the coupled walls-and-lid data with one pole
set; ``acss_model(..., memory="state-space")`` runs its states in the time loop in place
of the convolution. Checked here, on the CI mesh's one-cushion barge (9 DOFs, as
``test_acss_time_domain.py``):

- the realisation's own matrices (A_r, B_r, C_r, D_r), evaluated here, give the BEM
  A and B within the fit's tolerances over the BEM range, entry by entry, and are stable;
- free decays (heave, pitch, roll): natural frequencies within 1 % of the convolution's
  run and 5 % of Table I, damping ratios close;
- small regular head waves: heave, pitch and the cushion pressure's first harmonics
  against the convolution's.
"""

from __future__ import annotations

import numpy as np
import pytest

from ses_sim.acss import acss_model, decay_fit, simulate_acss, static_deflection
from ses_sim.analysis.harmonics import harmonic_fit, whole_periods
from ses_sim.hydro.kernels import pair_scales
from ses_sim.hydro.matrix_fit import fit_memory_matrix
from ses_sim.waves import regular

from test_acss_time_domain import DECAY, DT, TABLE_I, _data

DIMS = ("omega", "influenced_dof", "radiating_dof")


@pytest.fixture(scope="module")
def one():
    return _data(1)


@pytest.fixture(scope="module")
def models(one):
    return {m: acss_model(one, DT, memory=m) for m in ("convolution", "state-space")}


def test_the_realisation_reproduces_the_coupled_memory(one):
    fit = fit_memory_matrix(one)
    a_r, b_r, c_r, d_r = fit.block()
    n = one.sizes["radiating_dof"]
    assert a_r.shape == (fit.order * n,) * 2 and np.linalg.eigvals(a_r).real.max() < 0
    omega = one.omega.values
    k = np.array([c_r @ np.linalg.solve(1j * w * np.eye(a_r.shape[0]) - a_r, b_r) + d_r for w in omega])
    a_mem = (one["added_mass"] - one["added_mass_inf"]).transpose(*DIMS).values
    b_mem = one["radiation_damping"].transpose(*DIMS).values
    a_scale = pair_scales(np.abs(one["added_mass"]).max("omega")).values
    b_scale = pair_scales(np.abs(one["radiation_damping"]).max("omega")).values
    eb = np.abs(k.real - b_mem).max(axis=0) / b_scale
    ea = np.abs(k.imag / omega[:, None, None] - a_mem).max(axis=0) / a_scale
    print(f"\ncommon-pole fit: {fit.order} poles, {fit.n_states} states, B error {eb.max():.4f} (tolerance "
          f"{fit.tolerance}), A error {ea.max():.4f} ({fit.added_mass_tolerance}); Hermitian part's smallest "
          f"eigenvalue {fit.passivity_ratio:+.3f} of the largest; {fit.fit_time_s:.2f} s")
    assert eb.max() <= fit.tolerance and ea.max() <= fit.added_mass_tolerance
    np.testing.assert_allclose(eb, fit.damping_error, atol=1e-9)
    np.testing.assert_allclose(ea, fit.added_mass_error, atol=1e-9)
    # the memory is there to fit: the diagonal damping is matched to a small share of its size
    assert np.all(np.diag(eb) < 0.05)


def test_free_decays_match_the_convolution_and_table_I(one, models):
    found = {}
    for memory, model in models.items():
        for dof, (state, value) in DECAY.items():
            run = simulate_acss(model, 20.0, initial=static_deflection(one, dof, value))
            assert run.status == "completed", run.message
            found[memory, dof] = decay_fit(run.traces.time.values, run.traces[state].values)
    print("\nfree decays, state-space memory against the convolution:")
    for dof in DECAY:
        (w_ss, z_ss), (w_cv, z_cv) = found["state-space", dof], found["convolution", dof]
        print(f"  {dof:<5} {w_ss:.3f} rad/s (zeta {z_ss:.3f}) against {w_cv:.3f} ({z_cv:.3f}): "
              f"{100 * (w_ss / w_cv - 1):+.2f} %, Table I {TABLE_I[1][dof]}")
        assert w_ss == pytest.approx(w_cv, rel=0.01), dof
        assert w_ss == pytest.approx(TABLE_I[1][dof], rel=0.05), dof
    # heave radiates strongly: the memory's damping is what the decay measures
    assert found["state-space", "Heave"][1] == pytest.approx(found["convolution", "Heave"][1], rel=0.03)
    assert found["state-space", "Pitch"][1] == pytest.approx(found["convolution", "Pitch"][1], rel=0.05)


def test_small_head_waves_match_the_convolution(models):
    amplitude, omegas = 0.001, (3.5, 4.3, 5.5)
    first = {m: {ch: [] for ch in ("heave", "pitch", "p_cushion")} for m in models}
    for memory, model in models.items():
        for w in omegas:
            run = simulate_acss(model, 60.0, sea=regular(2 * amplitude, 2 * np.pi / w), ramp_s=10.0)
            assert run.status == "completed", run.message
            t = run.traces.time.values
            window = whole_periods(t, w, t[-1], 20)
            for ch in first[memory]:
                first[memory][ch].append(harmonic_fit(t[window], run.traces[ch].values[window], w, 3).first)
    print("\nsmall head waves, state-space memory against the convolution (|difference| / peak):")
    for ch in first["convolution"]:
        ss, cv = np.array(first["state-space"][ch]), np.array(first["convolution"][ch])
        error = np.abs(ss - cv) / np.abs(cv).max()
        print(f"  {ch:<9} " + "  ".join(f"{w:.1f}: {e:.4f}" for w, e in zip(omegas, error)))
        assert error.max() < 0.02, ch


def test_the_vessel_file_switches_the_memory():
    """``hydro.radiation_memory = "state-space"`` in a barge's file runs the fit's states (default: convolution)."""
    from ses_sim.acss import cached_acss_model, read_acss_data, run_acss
    from ses_sim.acss_config import acss_from_toml, load_acss

    base = load_acss("acss-barge")
    assert base.hydro.radiation_memory == "convolution"
    vessel = acss_from_toml(base.source_text.replace("[hydro]\n", '[hydro]\nradiation_memory = "state-space"\n'),
                            source_path=base.source_path)
    data = read_acss_data(vessel)
    model = cached_acss_model(vessel, *data, DT)
    assert model.memory == "state-space" and model.n_memory_states == model.realization.n_states > 0
    assert model.kernel_half.shape[0] == 1                      # no convolution left
    run = run_acss(vessel, regular(0.002, 2 * np.pi / 4.3), 5.0, DT, data=data)
    assert run.status == "completed", run.message


def _hermitian_ratio_of_the_matrices(fit, omega):
    """Smallest over largest eigenvalue over ``omega`` of S (K + Kᴴ)/2 S, K = C (jωI − A)⁻¹ B + D of the
    realisation's own matrices (through the eigen-decomposition of A), S = diag(1/sqrt(peak Re K_ii))."""
    a_r, b_r, c_r, d_r = fit.block()
    lam, v = np.linalg.eig(a_r)
    left, right = c_r @ v, np.linalg.solve(v, b_r)
    k = np.einsum("ik,wk,kj->wij", left, 1.0 / (1j * omega[:, None] - lam[None, :]), right) + d_r
    peak = np.abs(np.diagonal(k.real, axis1=1, axis2=2))[(omega >= fit.omega_judged[0])
                                                         & (omega <= fit.omega_judged[1])].max(0)
    s = 1.0 / np.sqrt(peak)
    h = 0.5 * (k + np.conj(np.swapaxes(k, 1, 2))) * s[None, :, None] * s[None, None, :]
    eig = np.linalg.eigvalsh(h)
    return eig.min() / eig.max()


@pytest.mark.parametrize("n_modes, tolerances", [(1, (0.06, 0.10)), (5, (0.07, 0.10))])
def test_the_enforced_fit_is_passive_within_its_tolerances(n_modes, tolerances):
    """``tail_weight=0.1, passive=True``: the Hermitian part of the realisation's own K(jω) is PSD to 1e-3 of its largest
    eigenvalue on 6000 points from 1e-3 to 1e3 rad/s, where the plain fit's is not; errors within tolerances."""
    from ses_sim.hydro import cushion_modes as cm
    from ses_sim.hydro.passivity import MATRIX_PASSIVITY_OMEGA, MATRIX_PASSIVITY_TOLERANCE

    n_x = {1: 0, 5: 4}[n_modes]
    omega = np.concatenate([[0.25, 0.5, 0.75, 1.0, 1.5], np.arange(2.0, 7.801, 0.2)])
    data = cm.solve_cushion_modes(cm.AcssBarge.pinkster_1998(1), omega, 0.125, cache=True, n_x=n_x, n_y=0)
    tol, tol_a = tolerances
    plain = fit_memory_matrix(data, tolerance=tol, added_mass_tolerance=tol_a, tail_weight=0.1)
    fit = fit_memory_matrix(data, tolerance=tol, added_mass_tolerance=tol_a, tail_weight=0.1, passive=True)
    ratio_plain = _hermitian_ratio_of_the_matrices(plain, MATRIX_PASSIVITY_OMEGA)
    ratio = _hermitian_ratio_of_the_matrices(fit, MATRIX_PASSIVITY_OMEGA)
    print(f"\n{n_modes} lid modes: plain fit {plain.order} poles, B {plain.damping_error.max():.3f}, A "
          f"{plain.added_mass_error.max():.3f}, Hermitian min/max {ratio_plain:+.4f}; enforced {fit.order} poles, "
          f"B {fit.damping_error.max():.3f}, A {fit.added_mass_error.max():.3f}, {ratio:+.5f}")
    assert ratio_plain < -0.005                    # there was something to enforce
    assert ratio >= -MATRIX_PASSIVITY_TOLERANCE
    assert fit.passivity_ratio == pytest.approx(ratio, abs=1e-4)
    assert fit.damping_error.max() <= tol and fit.added_mass_error.max() <= tol_a
    assert np.linalg.eigvals(fit.block()[0]).real.max() < 0
    if n_modes == 5:      # the soft tail is what lets 5 modes reach the default tolerances; at full weight B stalls
        assert plain.damping_error.max() <= 0.06
        with pytest.raises(ValueError, match="did not reach"):
            fit_memory_matrix(data, tolerance=0.06, added_mass_tolerance=0.10, tail_weight=1.0, max_order=20)
