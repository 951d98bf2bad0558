"""State-space radiation memory: ses35 fit quality, time domain, exact recovery, stability."""

from importlib import resources

import numpy as np
import pytest
import xarray as xr

from ses_sim.hydro.dataset import load_hydro
from ses_sim.hydro.forward_speed import apply_forward_speed, forward_speed_kernels
from ses_sim.hydro.kernels import pair_scales, retardation_kernels
from ses_sim.hydro.state_space import (PairRealization, RadiationStateSpace, SharedStates, added_mass_damping,
                                       fit_radiation, fit_radiation_at_speed, frequency_response, is_passive,
                                       simulate_response, speed_terms)
from ses_sim.hydro.vector_fitting import basis, realize, upper_poles, vector_fit

DOFS = ["Heave", "Pitch"]
DIMS = ("omega", "influenced_dof", "radiating_dof")
DENSE = np.geomspace(0.01, 50.0, 2000)


@pytest.fixture(scope="module")
def ses35_hydro() -> xr.Dataset:
    return load_hydro(resources.files("ses_sim.vessels") / "ses35.hydro.nc")


@pytest.fixture(scope="module")
def ses35_fit(ses35_hydro):
    return fit_radiation(ses35_hydro)


def block_response(ss: RadiationStateSpace, omega: np.ndarray) -> np.ndarray:
    """C_r (jωI − A_r)⁻¹ B_r + D_r from the assembled block, independent of the pair code."""
    a, b, c, d = ss.block()
    eye = np.eye(a.shape[0])
    return np.array([c @ np.linalg.solve(1j * w * eye - a, b) + d for w in omega])


def trapezoid_convolution(k: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """F_i(t_n) = Σ_j ∫₀^{t_n} K_ij(t_n − τ) v_j(τ) dτ by the trapezoid rule (v(0) = 0)."""
    n = v.shape[0]
    f = np.zeros_like(v)
    for i in range(v.shape[1]):
        for j in range(v.shape[1]):
            full = np.convolve(k[:, i, j], v[:, j])[:n] * dt
            # Half weight on the τ = t_n end (the τ = 0 end has v = 0).
            f[:, i] += full - 0.5 * dt * k[0, i, j] * v[:, j]
    return f


def modal_memory(s: np.ndarray, modes) -> np.ndarray:
    """Σ α s / (s² + 2ζω₀ s + ω₀²): K(0) = 0, relative degree 1, passive for α, ζ > 0."""
    return sum(a * s / (s * s + 2 * z * w0 * s + w0 * w0) for a, z, w0 in modes)


def synthetic_dataset(k_of_s, omega: np.ndarray, a_inf: np.ndarray,
                      c_inf: np.ndarray | None = None) -> xr.Dataset:
    """Dataset whose A and B come from a known memory K(jω) (plus an optional C∞)."""
    k = k_of_s(1j * omega)
    c_inf = np.zeros_like(a_inf) if c_inf is None else c_inf
    w = omega[:, None, None]
    return xr.Dataset({"added_mass": (DIMS, a_inf[None] - c_inf[None] / w**2 + k.imag / w),
                       "radiation_damping": (DIMS, k.real),
                       "added_mass_inf": (DIMS[1:], a_inf)},
                      coords={"omega": omega, "influenced_dof": DOFS, "radiating_dof": DOFS})


HEAVE_MODES = [(2e4, 0.3, 0.8), (1e4, 0.15, 1.6), (5e3, 0.25, 2.8)]
PITCH_MODES = [(2e6, 0.2, 1.2), (1e6, 0.1, 2.2)]
A_INF = np.diag([1.6e4, 1.6e6])
OMEGA = np.arange(0.1, 4.71, 0.1)


def modal_k(s: np.ndarray, coupling=None) -> np.ndarray:
    out = np.zeros((s.size, 2, 2), complex)
    out[:, 0, 0] = modal_memory(s, HEAVE_MODES)
    out[:, 1, 1] = modal_memory(s, PITCH_MODES)
    if coupling is not None:
        out[:, 0, 1] = coupling(s)
    return out


def true_poles(modes) -> np.ndarray:
    return np.concatenate([np.roots([1.0, 2 * z * w0, w0 * w0]) for _, z, w0 in modes])


def assert_same_poles(found: np.ndarray, expected: np.ndarray, atol: float) -> None:
    assert found.size == expected.size
    for p in expected:
        assert np.min(np.abs(found - p)) < atol, (p, found)


# 1. ses35 ------------------------------------------------------------------


def _check_rebuilt(ss, data, k, tolerance):
    """A and B rebuilt from the fit within ``tolerance`` of ``data`` (judged like ogilvie_check),
    the fit's own error report agreeing, and the assembled block's response ``k`` equal to the
    per-pair responses (the (i, j) -> row i, column j mapping). Returns the errors."""
    a_fit, b_fit = added_mass_damping(ss, data["added_mass_inf"], data.omega.values)
    a_ref = data["added_mass"].transpose(*DIMS)
    b_ref = data["radiation_damping"].transpose(*DIMS)
    a_err = (np.abs(a_fit - a_ref.values).max("omega") / pair_scales(np.abs(a_ref).max("omega"))).values
    b_err = (np.abs(b_fit - b_ref.values).max("omega") / pair_scales(np.abs(b_ref).max("omega"))).values
    assert a_err.max() <= tolerance and b_err.max() <= tolerance
    np.testing.assert_allclose(ss.errors().added_mass_error.values, a_err, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ss.errors().damping_error.values, b_err, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(k, frequency_response(ss, DENSE).values, rtol=1e-9,
                               atol=1e-9 * np.abs(k).max())
    return a_err, b_err


def _check_block(ss):
    """The assembled realisation: plain float64 arrays of the right shapes, and stable."""
    a_r, b_r, c_r, d_r = ss.block()
    for m in (a_r, b_r, c_r, d_r):
        assert m.dtype == np.float64 and m.flags.c_contiguous
    assert a_r.shape == (ss.n_states, ss.n_states) and b_r.shape == (ss.n_states, 2)
    assert np.max(np.linalg.eigvals(a_r).real) < 0.0
    return a_r, b_r, c_r, d_r


def test_ses35_fit_stable_passive_and_within_tolerance(ses35_hydro, ses35_fit):
    ss = ses35_fit
    a_r, b_r, c_r, d_r = _check_block(ss)

    # Passivity, computed here from the assembled block on 2000 points 0.01-50 rad/s.
    k = block_response(ss, DENSE)
    herm = 0.5 * (k + np.conj(np.swapaxes(k, 1, 2)))
    s = 1.0 / np.sqrt(np.abs(np.diagonal(herm.real, axis1=1, axis2=2)).max(axis=0))
    eig = np.linalg.eigvalsh(herm * s[None, :, None] * s[None, None, :])
    assert eig.min() >= -1e-9 * eig.max()
    report = is_passive(ss, DENSE)
    assert report.passive and report.min_eigenvalue_ratio >= -1e-9

    # A and B rebuilt, judged like ogilvie_check, on the resolved BEM range.
    a_err, b_err = _check_rebuilt(ss, ses35_hydro, k, 0.02)

    orders = ss.errors().order.values
    print(f"\nses35 orders {ss.orders}, n_states {ss.n_states}, fit {ss.fit_time_s:.3f} s; "
          f"B errors {b_err.round(4).tolist()}, A errors {a_err.round(4).tolist()}, "
          f"passivity min eig ratio {report.min_eigenvalue_ratio:.2e}")
    # Couplings vanish by symmetry (below the pair_scales floor): no states spent on them.
    assert orders[0, 1] == orders[1, 0] == 0
    assert 2 <= orders[0, 0] <= 12 and 2 <= orders[1, 1] <= 12
    assert ss.fit_time_s < 10.0


def test_ses35_tighter_tolerance_needs_more_states(ses35_hydro, ses35_fit):
    tight = fit_radiation(ses35_hydro, tolerance=0.01)
    assert tight.n_states > ses35_fit.n_states
    assert float(tight.errors().damping_error.max()) <= 0.01
    with pytest.raises(ValueError, match=r"pair Heave-Heave .* best damping error 0\.1\d+"):
        fit_radiation(ses35_hydro, tolerance=0.02, max_order=3)


def test_ses35_era_cross_check(ses35_hydro, ses35_fit):
    era = fit_radiation(ses35_hydro, method="era")
    assert np.max(np.linalg.eigvals(era.block()[0]).real) < 0.0
    assert era.passivity.passive
    assert float(era.errors().damping_error.max()) <= 0.02
    # At its own orders ERA's worst A error is not better than the FDI fit's.
    assert float(era.errors().added_mass_error.max()) >= float(ses35_fit.errors().added_mass_error.max())


# 2. time domain -------------------------------------------------------------

def test_time_response_matches_trapezoid_convolution(ses35_hydro):
    # tolerance 0.01: the response error follows the fit error (a 2 % max misfit
    # gives ~1.3 % RMS on pitch for this broadband input), and the point here is
    # that the realization and its simulation reproduce the convolution.
    ss = fit_radiation(ses35_hydro, tolerance=0.01)
    dt = 0.01
    t = np.arange(0.0, 60.0 + dt / 2, dt)
    rng = np.random.default_rng(7)
    freqs = np.linspace(0.3, 3.0, 12)
    phases = rng.uniform(0, 2 * np.pi, (freqs.size, 2))
    ramp = np.where(t < 10.0, 0.5 * (1 - np.cos(np.pi * t / 10.0)), 1.0)  # from rest
    v = ramp[:, None] * np.stack([amp * np.sin(np.outer(t, freqs) + phases[:, k]).sum(axis=1)
                                  for k, amp in enumerate([0.1, 0.01])], axis=1)
    k_ds = retardation_kernels(ses35_hydro, np.arange(0.0, 40.0, dt))
    f_conv = trapezoid_convolution(k_ds.K.transpose("time", *DIMS[1:]).values, v, dt)
    f_ss = simulate_response(ss, t, v)
    rms_err = np.sqrt(np.mean((f_ss - f_conv) ** 2, axis=0)) / np.sqrt(np.mean(f_conv**2, axis=0))
    print(f"\nRMS error vs convolution (heave, pitch): {rms_err.round(4).tolist()}")
    assert np.all(rms_err < 0.01)


# 3. exact recovery ------------------------------------------------------------

def test_known_rational_memory_is_recovered():
    coupling = lambda s: modal_memory(s, [(3e3, 0.3, 1.5)])  # noqa: E731 - one-liner target
    ds = synthetic_dataset(lambda s: modal_k(s, coupling), OMEGA, A_INF)
    ss = fit_radiation(ds, tolerance=1e-9, extension_factor=1.0)
    assert ss.orders == {("Heave", "Heave"): 6, ("Heave", "Pitch"): 2,
                         ("Pitch", "Heave"): 0, ("Pitch", "Pitch"): 4}
    assert_same_poles(ss.pair("Heave", "Heave").poles, true_poles(HEAVE_MODES), 1e-6)
    assert_same_poles(ss.pair("Pitch", "Pitch").poles, true_poles(PITCH_MODES), 1e-6)
    assert_same_poles(ss.pair("Heave", "Pitch").poles, true_poles([(0, 0.3, 1.5)]), 1e-6)
    # Off the fit grid too, and through the assembled block (non-symmetric coupling).
    omega = np.geomspace(0.01, 50.0, 300)
    ref = modal_k(1j * omega, coupling)
    np.testing.assert_allclose(block_response(ss, omega), ref, rtol=0, atol=1e-7 * np.abs(ref).max())


def test_forward_speed_c_inf_term():
    # A carries −C∞/ω² (a restoring part, C∞_55 = −U² A33∞ < 0): given C∞, the
    # memory is the same rational function and A is rebuilt with the term.
    c_inf = np.array([[0.0, 0.0], [0.0, -2.5e5]])
    ds = synthetic_dataset(modal_k, OMEGA, A_INF, c_inf)
    ss = fit_radiation(ds, tolerance=1e-9, extension_factor=1.0, c_inf=c_inf)
    assert_same_poles(ss.pair("Pitch", "Pitch").poles, true_poles(PITCH_MODES), 1e-6)
    a_fit, _ = added_mass_damping(ss, A_INF, OMEGA)
    np.testing.assert_allclose(a_fit.values, ds.added_mass.values, rtol=1e-9)
    # Without C∞ the 1/ω² growth is not a memory a stable passive fit can carry.
    with pytest.raises(ValueError, match="Pitch-Pitch"):
        fit_radiation(ds, tolerance=0.02, max_order=8)


# 4. stability -----------------------------------------------------------------

def test_unstable_input_is_stabilised_or_refused():
    # A coupling generated by poles at +0.26 ± 1.27j (right half-plane).
    z, w0 = -0.2, 1.3
    unstable = lambda s: 5e4 * s / (s * s + 2 * z * w0 * s + w0 * w0)  # noqa: E731
    s = 1j * OMEGA
    k = unstable(s)
    # Vector fitting reflects the poles instead of returning the exact unstable fit ...
    poles, _ = vector_fit(OMEGA, k / 5e4, np.ones(OMEGA.size), np.ones(OMEGA.size), 2, None)
    np.testing.assert_allclose(poles, [complex(z * w0, w0 * np.sqrt(1 - z * z))], atol=1e-6)
    # ... whose response cannot match, so the fit is refused, naming the pair.
    ds = synthetic_dataset(lambda s: modal_k(s, unstable), OMEGA, A_INF)
    with pytest.raises(ValueError, match=r"pair Heave-Pitch did not reach tolerance .* best damping"):
        fit_radiation(ds, max_order=8)
    # A hand-made unstable realization is refused outright.
    with pytest.raises(ValueError, match="not stable"):
        PairRealization("Heave", "Heave", np.array([[0.1]]), np.ones(1), np.ones(1), 0.0, 0.0, 0.0)


def strongly_coupled_dataset(alpha: float) -> xr.Dataset:
    """Passive diagonals plus a symmetric coupling resonance at 3 rad/s of strength alpha."""
    coupling = lambda s: modal_memory(s, [(alpha, 0.3, 3.0)])  # noqa: E731

    def k_of_s(s):
        k = modal_k(s, coupling)
        k[:, 1, 0] = coupling(s)
        return k
    return synthetic_dataset(k_of_s, OMEGA, A_INF)


def test_coupling_passivity_fixed_by_small_d_or_reported():
    # alpha = 6e4: the data's Hermitian part dips to -0.2 % of its max near 3.5 rad/s,
    # where the diagonals have decayed: a diagonal D restores passivity within 2 %.
    ss = fit_radiation(strongly_coupled_dataset(6e4))
    assert ss.passivity.passive and is_passive(ss, DENSE).passive
    assert all(d > 0 for d in ss.passivity.d_perturbation)
    assert float(ss.errors().damping_error.max()) <= 0.02
    assert np.all(np.diag(ss.block()[3]) > 0)
    # alpha = 2e5: -17 %; the fix would spoil the fit, so it is reported instead.
    with pytest.warns(RuntimeWarning, match="not passive"):
        bad = fit_radiation(strongly_coupled_dataset(2e5))
    assert not bad.passivity.passive and bad.passivity.min_eigenvalue_ratio < -0.1
    assert np.all(bad.block()[3] == 0)


def test_is_passive_flags_negative_damping():
    # One lightly damped pair with a negative residue: Re K < 0 around 2 rad/s.
    a = np.array([[-0.2, 2.0], [-2.0, -0.2]])
    pair = PairRealization("Heave", "Heave", a, np.array([2.0, 0.0]), np.array([-1.0, 0.0]), 0.0,
                           0.0, 0.0)
    ss = RadiationStateSpace(("Heave",), (pair,), np.zeros((1, 1)), np.zeros((1, 1)), "fdi", 0.02,
                             np.array([0.1, 4.7]))
    report = is_passive(ss, DENSE)
    assert not report.passive and report.min_eigenvalue_ratio < -0.1
    assert 1.0 < report.omega_at_min < 3.0


def test_order_zero_memory_simulates_to_feedthrough():
    zero = PairRealization("Heave", "Heave", np.zeros((0, 0)), np.zeros(0), np.zeros(0), 2.0, 0.0, 0.0)
    ss = RadiationStateSpace(("Heave",), (zero,), np.zeros((1, 1)), np.zeros((1, 1)), "fdi", 0.02,
                             np.array([0.1, 4.7]))
    assert ss.n_states == 0
    np.testing.assert_allclose(simulate_response(ss, np.arange(3.0), np.arange(3.0)), [[0.0], [2.0], [4.0]])


# 5. forward speed: STF terms on the shared heave states ---------------------------

U_50KN = 25.72


@pytest.fixture(scope="module")
def ses35_stf(ses35_hydro):
    return apply_forward_speed(ses35_hydro, U_50KN)


@pytest.fixture(scope="module")
def ses35_speed_fit(ses35_hydro):
    return fit_radiation_at_speed(ses35_hydro, U_50KN, tolerance=0.01)


def broadband_velocity(t: np.ndarray) -> np.ndarray:
    rng = np.random.default_rng(7)
    freqs = np.linspace(0.3, 3.0, 12)
    phases = rng.uniform(0, 2 * np.pi, (freqs.size, 2))
    ramp = np.where(t < 10.0, 0.5 * (1 - np.cos(np.pi * t / 10.0)), 1.0)  # from rest
    return ramp[:, None] * np.stack([amp * np.sin(np.outer(t, freqs) + phases[:, k]).sum(axis=1)
                                     for k, amp in enumerate([0.1, 0.01])], axis=1)


def test_speed_terms_realize_the_stf_transforms_exactly():
    # K33⁰ rational with K(0) = 0: the extra pitch column/row give exactly
    # U K33/s, −U K33/s and −U² (K33 − s K33′(0))/s² in the other three pairs.
    poles = upper_poles(true_poles(HEAVE_MODES))
    a, b = realize(poles)
    s = 1j * np.geomspace(0.01, 50.0, 400)
    k33 = modal_memory(s, HEAVE_MODES)
    # Residues of Σ α s/(s² + 2ζω₀s + ω₀²) in the basis of realize, by least squares on exact data.
    phi = basis(s, poles)
    coef = np.linalg.lstsq(np.vstack([phi.real, phi.imag]), np.concatenate([k33.real, k33.imag]),
                           rcond=None)[0]
    k_prime0 = sum(al / w0**2 for al, _, w0 in HEAVE_MODES)  # d/ds α s/(...) at 0
    u = 12.0
    b5, c5 = speed_terms(a, b, coef, u)
    pair = PairRealization("Heave", "Heave", a, b, coef, 0.0, 0.0, 0.0)
    zero = PairRealization("Heave", "Pitch", np.zeros((0, 0)), np.zeros(0), np.zeros(0), 0.0, 0.0, 0.0)
    pairs = (pair, zero, replace_names(zero, "Pitch", "Heave"), replace_names(zero, "Pitch", "Pitch"))
    ss = RadiationStateSpace(tuple(DOFS), pairs, np.zeros((2, 2)), np.zeros((2, 2)), "fdi", 0.01,
                             np.array([0.1, 4.7]),
                             shared=(SharedStates(("Heave", "Heave"), (("Pitch", b5),), (("Pitch", c5),)),))
    assert ss.n_states == 6     # the speed terms add no states
    k = block_response(ss, s.imag)
    ref = np.stack([np.stack([k33, u * k33 / s], 1),
                    np.stack([-u * k33 / s, -u**2 * (k33 - s * k_prime0) / s**2], 1)], 1)
    np.testing.assert_allclose(k, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    np.testing.assert_allclose(frequency_response(ss, s.imag).values, k, rtol=1e-12, atol=1e-12 * np.abs(k).max())
    # Hermitian part = Rᴴ H⁰ R with R = [[1, U/s], [0, 1]]: passive because K33⁰ is.
    eig = np.linalg.eigvalsh(0.5 * (k + np.conj(np.swapaxes(k, 1, 2))))
    assert eig.min() >= -1e-12 * eig.max()


def replace_names(p: PairRealization, i: str, j: str) -> PairRealization:
    return PairRealization(i, j, p.a, p.b, p.c, p.d, p.damping_error, p.added_mass_error)


def test_ses35_at_50_kn_stable_passive_and_within_tolerance(ses35_hydro, ses35_stf, ses35_speed_fit):
    ss = ses35_speed_fit
    a_r, b_r, c_r, d_r = _check_block(ss)
    assert ss.speed_m_s == U_50KN and np.all(d_r == 0)

    # Passivity of the whole MIMO block on 2000 points 0.01-50 rad/s (the separate
    # per-pair fit of the same data reaches only -6e-2 at 0.01 rad/s).
    k = block_response(ss, DENSE)
    herm = 0.5 * (k + np.conj(np.swapaxes(k, 1, 2)))
    s = 1.0 / np.sqrt(np.abs(np.diagonal(herm.real, axis1=1, axis2=2)).max(axis=0))
    eig = np.linalg.eigvalsh(herm * s[None, :, None] * s[None, None, :])
    ratio = eig.min() / eig.max()
    assert ratio >= -1e-6
    report = is_passive(ss, DENSE)
    assert report.passive and report.min_eigenvalue_ratio >= -1e-9

    # B∞ and C∞ are the STF data's (they stay in the equation of motion) ...
    np.testing.assert_array_equal(ss.b_inf, ses35_stf.damping_inf.transpose(*DIMS[1:]).values)
    np.testing.assert_array_equal(ss.c_inf, ses35_stf.stiffness_inf.transpose(*DIMS[1:]).values)
    # ... and A, B rebuilt with them are within 1 % of the STF data over the resolved range.
    a_err, b_err = _check_rebuilt(ss, ses35_stf, k, 0.01)
    print(f"\nses35 at 50 kn: orders {ss.orders}, n_states {ss.n_states}, fit {ss.fit_time_s:.3f} s; "
          f"B errors {b_err.round(4).tolist()}, A errors {a_err.round(4).tolist()}, "
          f"passivity min eig ratio {ratio:.2e}")
    # The speed terms ride on the Heave-Heave states: no states of their own.
    assert ss.orders[("Heave", "Pitch")] == ss.orders[("Pitch", "Heave")] == 0
    assert ss.n_states <= 24
    assert ss.fit_time_s < 10.0

    # The memory's zero-frequency limit matches C∞,55 = -U² A33(0): K33⁰'(0) = A33(0) - A33∞.
    p = ss.pair("Heave", "Heave")
    a_inv = np.linalg.inv(p.a)
    a33_inf = float(ses35_hydro.added_mass_inf.sel(influenced_dof="Heave", radiating_dof="Heave"))
    assert -p.c @ a_inv @ a_inv @ p.b == pytest.approx(ses35_stf.attrs["a33_zero_frequency"] - a33_inf,
                                                       rel=1e-9)
    assert abs(p.c @ a_inv @ p.b) < 1e-9 * np.abs(p.c).max()


def test_fit_radiation_detects_stf_data(ses35_stf, ses35_speed_fit):
    # fit_radiation on apply_forward_speed output fits the zero-speed coefficients it keeps: the same path.
    ss = fit_radiation(ses35_stf, tolerance=0.01)
    assert ss.orders == ses35_speed_fit.orders and ss.passivity.passive
    for got, ref in zip(ss.block(), ses35_speed_fit.block()):
        np.testing.assert_array_equal(got, ref)
    with pytest.raises(ValueError, match="zero-speed data"):
        fit_radiation_at_speed(ses35_stf, U_50KN)


def test_speed_time_response_matches_forward_speed_convolution(ses35_hydro, ses35_speed_fit):
    # Memory parts only on both sides: the kernel is built from B - B∞ (and A + C∞/ω²),
    # the state space holds K from the same split; B∞ η̇ and C∞ η stay outside both.
    dt = 0.01
    t = np.arange(0.0, 60.0 + dt / 2, dt)
    v = broadband_velocity(t)
    k_ds = forward_speed_kernels(ses35_hydro, U_50KN, np.arange(0.0, 40.0, dt))
    f_conv = trapezoid_convolution(k_ds.K.transpose("time", *DIMS[1:]).values, v, dt)
    f_ss = simulate_response(ses35_speed_fit, t, v)
    rms_err = np.sqrt(np.mean((f_ss - f_conv) ** 2, axis=0)) / np.sqrt(np.mean(f_conv**2, axis=0))
    print(f"\n50 kn RMS error vs convolution (heave, pitch): {rms_err.round(4).tolist()}")
    assert np.all(rms_err < 0.01)
