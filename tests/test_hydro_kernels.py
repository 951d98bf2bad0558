"""Retardation kernels against analytic cosine-transform pairs, decay check, speed."""

import time

import numpy as np
import pytest
import xarray as xr

from ses_sim.hydro.kernels import (added_mass_from_kernel, damping_from_kernel, encounter_frequency,
                           retardation_kernels)

DOFS = ["Heave", "Pitch"]


def damping_dataset(omega, b_of_omega):
    """Dataset holding a 2x2 damping matrix with distinct, scaled pairs."""
    scale = np.array([[1.0, 0.3], [-0.2, 5.0]])
    b = b_of_omega(omega)[:, None, None] * scale
    return xr.Dataset({"radiation_damping": (("omega", "influenced_dof", "radiating_dof"), b)},
                      coords={"omega": omega, "influenced_dof": DOFS, "radiating_dof": DOFS}), scale


def rel_err(k_ds, k_exact, scale):
    k = k_ds["K"].transpose("time", "influenced_dof", "radiating_dof").values
    ref = k_exact[:, None, None] * scale
    return np.abs(k - ref).max() / np.abs(ref).max()


def test_gaussian_pair():
    # B = w^2 exp(-w^2/s^2)  <->  K = (2/pi) (sqrt(pi)/4) s^3 exp(-s^2 t^2/4) (1 - s^2 t^2/2)
    s = 1.5
    omega = np.arange(0.1, 6.01, 0.1)
    ds, scale = damping_dataset(omega, lambda w: w**2 * np.exp(-(w / s) ** 2))
    t = np.arange(0, 20.0, 0.01)
    k_exact = (2 / np.pi) * (np.sqrt(np.pi) / 4) * s**3 * np.exp(-(s * t) ** 2 / 4) * (1 - (s * t) ** 2 / 2)
    k_ds = retardation_kernels(ds, t, taper_start_s=20.0)
    assert rel_err(k_ds, k_exact, scale) < 5e-3


def test_rational_pair_needs_the_tail_extension():
    # B = w^2/(w^2+a^2)^3 (tail ~ w^-4)  <->  K = exp(-a t)(1 + a t - a^2 t^2)/(8 a^3)
    a = 1.0
    omega = np.arange(0.1, 6.01, 0.1)
    ds, scale = damping_dataset(omega, lambda w: w**2 / (w**2 + a**2) ** 3)
    t = np.arange(0, 40.0, 0.01)
    k_exact = np.exp(-a * t) * (1 + a * t - (a * t) ** 2) / (8 * a**3)
    k_ds = retardation_kernels(ds, t, tail_power=4.0, omega_ext_max=200.0, taper_start_s=40.0)
    assert rel_err(k_ds, k_exact, scale) < 5e-3
    assert 0.0 < float(k_ds.extension_fraction_K0.sel(influenced_dof="Heave", radiating_dof="Heave")) < 0.05
    # Without the extension the same kernel is visibly wrong at t = 0.
    k_cut = retardation_kernels(ds, t, omega_ext_max=6.0, taper_start_s=40.0)
    assert rel_err(k_cut, k_exact, scale) > 5e-3
    assert float(k_cut.extension_fraction_K0.max()) == 0.0


def test_kernel_rebuilds_damping_and_added_mass():
    # Same rational pair: B round trip, A -> A_inf as w grows, and A - A_inf is
    # exactly -(1/w) times the sine transform of K.
    a = 1.0
    omega = np.arange(0.1, 6.01, 0.1)
    ds, scale = damping_dataset(omega, lambda w: w**2 / (w**2 + a**2) ** 3)
    k_ds = retardation_kernels(ds, np.arange(0, 40.0, 0.01), tail_power=4.0, omega_ext_max=200.0)
    b = damping_from_kernel(k_ds, omega).values
    ref = ds.radiation_damping.values
    # A 40 s window smears B over ~2 pi/40 rad/s: the kink of the linear ramp to
    # B(0) = 0 shows at the first frequencies, under 1 % of the peak.
    assert np.abs(b - ref).max() / np.abs(ref).max() < 1e-2
    assert np.abs(b - ref)[omega > 1.0].max() / np.abs(ref).max() < 1e-3
    a_inf = np.eye(2)
    am = added_mass_from_kernel(k_ds, a_inf, np.array([0.5, 50.0])).values
    assert np.abs(am[1] - a_inf).max() < 1e-3 * np.abs(am[0] - a_inf).max() + 1e-6
    w = 0.5
    k_sin = -(1 / w) * np.trapezoid(k_ds.K.values[:, 0, 0] * np.sin(w * k_ds.time.values), k_ds.time.values)
    assert am[0, 0, 0] - 1.0 == pytest.approx(k_sin, rel=1e-9)


def test_non_decaying_kernel_raises():
    # A narrow resonance (width 0.01 rad/s) rings for ~100 s: bad input for a 30 s window.
    omega = np.arange(0.1, 5.01, 0.05)
    ds, _ = damping_dataset(omega, lambda w: 1.0 / (1.0 + ((w - 1.0) / 0.01) ** 2) * w)
    with pytest.raises(ValueError, match="has not decayed"):
        retardation_kernels(ds, np.arange(0, 30.0, 0.01))


def test_taper_brings_kernel_to_zero():
    omega = np.arange(0.1, 6.01, 0.1)
    ds, _ = damping_dataset(omega, lambda w: w**2 * np.exp(-w**2))
    k_ds = retardation_kernels(ds, np.arange(0, 10.0, 0.01))
    assert np.all(k_ds.K.isel(time=-1).values == pytest.approx(0.0, abs=1e-12))
    assert k_ds.attrs["taper_start_s"] == pytest.approx(0.8 * 9.99)


def test_speed_12000_samples_4_pairs():
    omega = np.arange(0.1, 5.01, 0.1)
    ds, _ = damping_dataset(omega, lambda w: w**2 * np.exp(-w**2))
    t = np.arange(12000) * 0.005
    retardation_kernels(ds, t)  # warm-up (imports, FFT plans)
    start = time.perf_counter()
    k_ds = retardation_kernels(ds, t, omega_ext_max=50.0)
    assert time.perf_counter() - start < 1.0
    assert k_ds.K.shape == (12000, 2, 2)


def test_uneven_time_grid_rejected():
    omega = np.arange(0.1, 5.01, 0.1)
    ds, _ = damping_dataset(omega, lambda w: w**2 * np.exp(-w**2))
    with pytest.raises(ValueError, match="uniformly"):
        retardation_kernels(ds, np.array([0.0, 0.1, 0.3, 0.4]))


def test_near_duplicate_frequencies_refused_before_allocating():
    # Default d_omega = smallest BEM spacing / 10: two frequencies 1e-9 rad/s
    # apart (e.g. merged BEM runs) would ask for ~3e11 grid points (MemoryError).
    omega = np.arange(0.1, 6.01, 0.1)
    w_dup = omega[9] + 1e-9
    ds, scale = damping_dataset(np.sort(np.append(omega, w_dup)), lambda w: w**2 * np.exp(-w**2))
    t = np.arange(0, 10.0, 0.01)
    with pytest.raises(ValueError, match="near-duplicates") as err:
        retardation_kernels(ds, t)
    assert f"{omega[9]:.12g} and {w_dup:.12g} rad/s" in str(err.value)
    # A step given explicitly is honoured, and the extra point changes nothing visible.
    k_ds = retardation_kernels(ds, t, d_omega=0.005)
    ref = retardation_kernels(damping_dataset(omega, lambda w: w**2 * np.exp(-w**2))[0], t, d_omega=0.005)
    assert np.abs(k_ds.K - ref.K).max() < 1e-6 * np.abs(ref.K).max()
    # An explicit step that is too fine is refused too; the limit is a keyword.
    with pytest.raises(ValueError, match="fine-grid points"):
        retardation_kernels(ds, t, d_omega=1e-9)
    with pytest.raises(ValueError, match="limit 1000"):
        retardation_kernels(ds, t, d_omega=0.005, max_fine_points=1000)


def test_repeated_frequency_rejected():
    omega = np.arange(0.1, 5.01, 0.1)
    ds, _ = damping_dataset(np.sort(np.append(omega, omega[3])), lambda w: w**2 * np.exp(-w**2))
    with pytest.raises(ValueError, match="strictly ascending"):
        retardation_kernels(ds, np.arange(0, 10.0, 0.01))


def test_encounter_frequency_head_seas():
    u = 50 * 1852 / 3600  # 50 kn
    np.testing.assert_allclose(encounter_frequency([1.0, 2.0], u), [1 + u / 9.81, 2 + 4 * u / 9.81])
    assert encounter_frequency(2.0, u) == pytest.approx(12.49, abs=0.01)
