"""The 3-D free pressure patch (:mod:`ses_sim.hydro.cushion_patch`): limits, accuracy, passivity, fit.

Nondimensional units (L = g = ρ = 1) unless said: H(Ω, F, a) = V̂/p̂ / (L b/(ρg)).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from ses_sim.config import load_vessel
from ses_sim.hydro.cushion_patch import nondimensional_patch_response, patch_volume_transfer
from ses_sim.hydro.cushion_waves import nondimensional_response
from ses_sim.subsystems.cushion_waves import FIT_TOLERANCE, fit_for_vessel

_X, _W = np.polynomial.legendre.leggauss(8)


def _gauss(edges):
    half = 0.5 * np.diff(edges)[:, None]
    return (half * _X + 0.5 * (edges[1:] + edges[:-1])[:, None]).ravel(), (half * _W).ravel()


def _s2(k, length):
    ks = np.where(k == 0, 1.0, k)
    return np.where(k == 0, length**2, (2 * np.sin(0.5 * ks * length) / ks) ** 2)


def _brute(om, fr, a, eps, kmax=200.0):
    """H by the Cartesian double integral (1/4π²a) ∬ κ S₁² S_a² / (κ − (Ω − iε − F k_x)²), finite ε.

    k_x panels graded about the real roots at each k_y; at U = 0 κ/D = 1 + Ω²/D (the 1 gives
    a exactly) and k_y is graded about the top of the ring κ = Ω²; at U > 0 the k_y tail
    beyond kmax is added as κ/D → 1 there (∫ S₁² dk_x = 2π, ∫_{|k_y|>K} S_a² ≈ 4/K).
    """
    base = np.concatenate([-np.geomspace(kmax, 40, 300), np.arange(-40, 40, np.pi / 8), np.geomspace(40, kmax, 300)])
    ky_edges = np.concatenate([np.arange(0, 40 / a, np.pi / (8 * a)), np.geomspace(40 / a, kmax, 200)])
    if fr == 0:
        d = np.geomspace(1e-6, 1.0, 60) * om**2
        ky_edges = np.concatenate([ky_edges, om**2 - d, om**2 + d])
    ky, wy = _gauss(np.unique(ky_edges[ky_edges >= 0]))
    total = 0j
    for k, wk in zip(ky, wy):
        coef = np.zeros(5, complex)        # (Ω − F k_x)⁴ − k_x² − k_y²
        coef[:] = np.polynomial.polynomial.polypow([om, -fr], 4) if fr > 0 else [om**4, 0, 0, 0, 0]
        coef[0] -= k * k
        coef[2] -= 1.0
        roots = np.polynomial.polynomial.polyroots(coef)
        roots = roots[np.abs(roots.imag) < 1e-9 * (1 + np.abs(roots))].real
        extra = [k0 + sgn * 2 * eps * np.geomspace(1e-3, 3e3, 120) for k0 in roots for sgn in (1, -1)]
        edges = np.unique(np.concatenate([base] + extra))
        kx, wx = _gauss(edges[np.abs(edges) <= kmax])
        kap = np.hypot(kx, k)
        sig2 = (om - 1j * eps - fr * kx) ** 2
        total += wk * _s2(k, a) * np.sum(wx * (kap if fr > 0 else sig2) * _s2(kx, 1.0) / (kap - sig2))
    if fr > 0:
        return (2 * total + 2 * np.pi * 4 / kmax) / (4 * np.pi**2 * a)
    return 1.0 + 2 * total / (4 * np.pi**2 * a)


@pytest.mark.parametrize("om, fr, a, kmax, tol", [(1.5, 0.0, 1.0, 200.0, 1e-3), (1.5, 0.6, 1.0, 200.0, 1e-3),
                                                  (3.0, 0.6, 0.5, 200.0, 1e-3), (0.0, 0.6, 1.0, 200.0, 1e-3),
                                                  (13.52, 1.552, 0.2857, 2000.0, 2e-3)])
def test_against_a_brute_force_double_integral(om, fr, a, kmax, tol):
    """Richardson ε → 0 of the brute force (ε = 0.02, 0.01) agrees within its own error (1e-4 to 1e-3).

    The last case is ses35 at 50 kn and 8 rad/s, where the waves reach k L ~ 4Ω² ~ 700.
    """
    brute = 2 * _brute(om, fr, a, 0.01, kmax) - _brute(om, fr, a, 0.02, kmax)
    h = complex(nondimensional_patch_response(om, fr, a))
    print(f"\nΩ {om}, F {fr}, a {a}: closed form + θ quadrature {h:.6f}, brute force {brute:.6f}")
    assert abs(h - brute) < tol * abs(h)


def test_static_limit_is_the_hydrostatic_depression():
    for a in (0.05, 0.286, 1.0, 8.0):
        assert abs(nondimensional_patch_response(0.0, 0.0, a) - 1.0) < 1e-7
    rho, g = 1025.0, 9.81
    v = patch_volume_transfer(0.0, 0.0, -14.0, 14.0, 8.0, rho=rho, g=g)
    assert v == pytest.approx(28.0 * 8.0 / (rho * g), rel=1e-7)   # the surface sits p L b/(ρg) lower
    # ... and the response tends to it as ω → 0 (down to OMEGA_ND_MIN)
    small = nondimensional_patch_response(np.array([0.2, 0.3]), 0.0, 0.286)
    assert np.all(np.abs(small - 1.0) < [0.01, 0.025]) and abs(small[0] - 1) < abs(small[1] - 1)


def test_two_dimensional_limit_as_the_beam_grows():
    """V/b → the strip's V per unit beam: the relative difference falls like 1/a."""
    om = np.array([1.0, 2.0])
    for fr, beams, bound in ((0.0, (16.0, 64.0), 0.015), (1.0, (4.0, 16.0), 0.1)):
        h2 = nondimensional_response(om, fr)[0]
        err = [np.abs(nondimensional_patch_response(om, fr, a) - h2) / np.abs(h2) for a in beams]
        print(f"\nF {fr}: |H − h|/|h| at a = {beams}: {err[0]}, {err[1]}")
        assert np.all(err[1] < 0.35 * err[0]) and np.all(err[1] < bound)


def _ring_imaginary_part(om, a):
    """Im H at U = 0 from the radiated ring κ = Ω² alone: −(Ω⁴/4πa) ∫₀^{2π} S₁(Ω² cos θ)² S_a(Ω² sin θ)² dθ."""
    k0 = om**2
    val = quad(lambda t: k0**2 * _s2(k0 * np.cos(t), 1.0) * _s2(k0 * np.sin(t), a), 0, 2 * np.pi, limit=400,
               epsabs=1e-14)[0]
    return -val / (4 * np.pi * a)


def test_passive_at_zero_speed():
    """The cushion's work on the water, −(ω/2) Im(V̂/p̂)|p̂|², is ≥ 0: Im H ≤ 0 at every Ω, and it is
    the energy of the radiated ring wave (an independent 1-D integral)."""
    om = np.linspace(0.5, 8.0, 31)
    h = nondimensional_patch_response(om, 0.0, 0.286)
    assert np.all(h.imag < 0)
    for k in (0, 10, 30):
        assert abs(h[k].imag - _ring_imaginary_part(om[k], 0.286)) < 1e-5 * abs(h[k])


def test_converged_in_theta_for_ses35():
    """Doubling the θ panels changes H by < 1e-6 of its peak over the fit band (ses35, 50 kn)."""
    vessel = load_vessel("ses35")
    c = vessel.cushion
    w = np.array([0.0, 1.0, 5.0, 11.0, 20.0])
    args = (vessel.speed_m_s, c.x_aft_m, c.x_fwd_m, c.beam_m)
    v1, v2 = patch_volume_transfer(w, *args), patch_volume_transfer(w, *args, resolution=2.0)
    assert np.max(np.abs(v1 - v2)) < 1e-6 * np.max(np.abs(v2))
    assert v1[0].imag == 0.0 and np.all(v1[1:].imag < 0)    # passive at 50 kn too (unlike the strip)


def test_fitted_state_space_follows_the_transfer_function():
    vessel = load_vessel("ses35")
    c = vessel.cushion
    fit = fit_for_vessel(vessel, "patch3d")
    w = np.linspace(1.0, 20.0, 40) + 0.1234            # off the fit grid
    exact = patch_volume_transfer(w, vessel.speed_m_s, c.x_aft_m, c.x_fwd_m, c.beam_m) / c.beam_m
    scale = np.max(np.abs(fit.response(fit.omega_fit)))
    assert fit.max_rel_error <= FIT_TOLERANCE
    assert np.max(np.abs(fit.response(w) - exact)) <= FIT_TOLERANCE * scale
    dc = patch_volume_transfer(0.0, vessel.speed_m_s, c.x_aft_m, c.x_fwd_m, c.beam_m) / c.beam_m
    assert fit.response(0.0) == pytest.approx(dc.real, rel=1e-9)
    assert np.max(fit.poles.real) < 0
