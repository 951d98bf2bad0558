"""Oscillating pressure strip with forward speed (ses_sim.hydro.cushion_waves).

Checks against analytic solutions (zero speed, zero frequency), limits (static,
high frequency), an x-space computation on a periodic domain with Rayleigh damping,
a brute-force wavenumber integral with Rayleigh damping of either sign (the radiation
condition), wave-energy conservation, and the state-space fit.
"""

import numpy as np
import scipy.integrate
import pytest
from scipy.special import sici

from ses_sim.hydro.cushion_waves import (cushion_wave_dataset, end_elevation_transfer, fit_state_space,
                                         nondimensional_end_elevation, nondimensional_response,
                                         steady_volume, volume_transfer, wave_power, wave_roots)
from ses_sim.subsystem import Channel, Stage, State, Subsystem, kernel

RHO, G = 1025.0, 9.81
L_SES, U_SES = 28.0, 25.72                 # ses35 cushion length [m] and 50 kn [m/s]


def h_zero_speed(q):
    """h at U = 0 from the sine and cosine integrals, q = ω²L/g (docs/model.md, "Cushion-generated waves")."""
    si, ci = sici(q)
    re = 2 / (np.pi * q) * (np.cos(q) * ci + np.sin(q) * (si + np.pi / 2) - np.log(q) - np.euler_gamma)
    return re - 4j / q * np.sin(q / 2) ** 2


def test_zero_speed_matches_sine_cosine_integral_form():
    omega_nd = np.geomspace(0.05, 40.0, 300)
    h, mu = nondimensional_response(omega_nd, 0.0)
    np.testing.assert_allclose(h, h_zero_speed(omega_nd**2), rtol=1e-10, atol=1e-13)
    assert np.all(mu == 0)                          # symmetric strip, no speed: no moment


def test_static_limit():
    q_static = L_SES / (RHO * G)
    v, m = volume_transfer(np.array([0.0, 1e-4]), 0.0, -10.0, 18.0, rho=RHO, g=G)
    np.testing.assert_allclose(v, q_static, rtol=1e-6)
    # The moment about x = 0 is the volume times the strip centre (4 m).
    np.testing.assert_allclose(m, 4.0 * q_static, rtol=1e-6)
    # Both limits together: slow oscillation of a slow strip.
    v, _ = volume_transfer(0.01, 0.01, -14.0, 14.0, rho=RHO, g=G)
    assert abs(v / q_static - 1) < 1e-3


def test_zero_frequency_with_speed_is_the_steady_wave_pattern():
    # h(0, F) = (4/π) PV ∫₀^∞ sin²(K/2) / (K² (1 − F²K)) dK, closed form in steady_volume;
    # the general evaluation must agree at ω = 0 and be continuous as ω → 0⁺.
    speeds = np.array([0.5, 3.0, 10.0, U_SES])
    v0, m0 = volume_transfer(0.0, speeds, -14.0, 14.0)
    np.testing.assert_allclose(v0, steady_volume(speeds, -14.0, 14.0), rtol=1e-9)
    v1, _ = volume_transfer(1e-6, speeds, -14.0, 14.0)
    np.testing.assert_allclose(v1, v0, rtol=1e-5)
    # At 50 kn (F = 1.55) the water under the strip rises: the depression is behind.
    assert v0[-1].real < 0
    assert m0[-1].real < 0                           # ... and the volume shifts aft
    # Brute-force PV integral (subtract the pole at K = 1/F²) as an independent check.
    f2 = U_SES**2 / (G * L_SES)
    a = 1 / f2
    k = np.linspace(1e-9, 2 * a, 400_001)
    num = lambda x: np.sin(x / 2) ** 2 / x**2                       # noqa: E731
    near = np.trapezoid((num(k) - num(a)) / (1 - f2 * k), k)        # PV of num(a)/(..) is 0
    far_k = np.linspace(2 * a, 4000.0, 2_000_001)
    far = np.trapezoid(num(far_k) / (1 - f2 * far_k), far_k)
    far += -1 / (2 * f2) * (1 / 4000.0**2)                          # tail, mean sin² = 1/2
    h0 = 4 / np.pi * (near + far)
    assert abs(v0[-1] / (L_SES / (RHO * G)) - h0) < 1e-5


def test_high_frequency_limit_and_rate():
    # U = 0: h ≈ −(2/πq)(ln q + γ) − (2i/q)(1 − e^{−iq}), error O(1/q²).
    q = np.array([1e3, 1e4, 1e5])
    h, _ = nondimensional_response(np.sqrt(q), 0.0)
    asym = -2 / (np.pi * q) * (np.log(q) + np.euler_gamma) - 2j / q * (1 - np.exp(-1j * q))
    err = np.abs(h - asym) * q
    assert err[0] < 1e-2 and err[1] < 1e-3 and err[2] < 1e-4
    # U > 0: the waves behind have K ≈ Ω/F, so the residues give
    # |Im h| ≤ Σ 2 sin²(K_j/2)/(K_j |D̃′_j|) → 2 √F Ω^{-3/2}: a slower decay than at U = 0.
    f = 1.5
    for om0 in (50.0, 400.0, 3200.0):
        om = np.linspace(om0, 1.1 * om0, 2001)
        h, _ = nondimensional_response(om, f)
        bound = 2 * np.sqrt(f) * om**-1.5
        assert np.all(np.abs(h.imag) <= 1.05 * bound)
        assert np.all(np.abs(h) <= 2.0 * bound)
        assert np.max(np.abs(h.imag) / bound) > 0.1          # and not faster than Ω^{-3/2}


def x_space_response(omega_nd, froude, eps, x_aft, x_fwd, span=3000.0, n=2**20):
    """Nondimensional (L = ρ = g = 1) volume and moment about x = 0 from a periodic domain.

    The pressure is sampled in x (cell fractions), the surface is solved mode by mode
    with Rayleigh damping ω → ω − iε, and the volume and the moment are summed in x.
    """
    dx = span / n
    x = -span / 2 + dx * np.arange(n)
    lo, hi = x - dx / 2, x + dx / 2
    chi = np.clip((np.minimum(hi, x_fwd) - np.maximum(lo, x_aft)) / dx, 0.0, 1.0)
    k = 2 * np.pi * np.fft.fftfreq(n, dx)
    d = np.abs(k) - (omega_nd - 1j * eps - froude * k) ** 2
    zeta = np.fft.ifft(-np.fft.fft(chi) * np.abs(k) / d)
    return -np.sum(chi * zeta) * dx, -np.sum(chi * x * zeta) * dx


@pytest.mark.parametrize("omega_nd, froude", [(2.0, 0.0), (0.6, 0.3), (1.3, 0.3), (1.5, 0.6)])
def test_x_space_with_rayleigh_damping_converges_to_it(omega_nd, froude):
    x_aft, x_fwd = -0.3, 0.7                      # an off-centre strip of unit length
    h, mu = nondimensional_response(omega_nd, froude)
    v_exact = h
    m_exact = 0.2 * h + mu
    # Error O(ε): second-order Richardson extrapolation to ε → 0 from three dampings.
    (v1, m1), (v2, m2), (v3, m3) = (x_space_response(omega_nd, froude, e, x_aft, x_fwd)
                                    for e in (0.02, 0.01, 0.005))
    v_r, m_r = (8 * v3 - 6 * v2 + v1) / 3, (8 * m3 - 6 * m2 + m1) / 3
    scale = abs(v_exact)
    assert abs(v_r - v_exact) < 2e-3 * scale
    assert abs(m_r - m_exact) < 2e-3 * scale
    # ... and the damped answers approach it as ε falls.
    assert abs(v3 - v_exact) < abs(v2 - v_exact) < abs(v1 - v_exact)


def k_integral(omega_nd, froude, eps, k_max=3000.0):
    """Brute-force (1/2π) ∫ |K| S̃² / D̃ dK and the moment term, Rayleigh damping ε (any sign)."""
    roots = [] if froude == 0 else list(wave_roots(omega_nd, froude, g=1.0))
    if froude == 0:
        roots = [-omega_nd**2, omega_nd**2]
    pieces = [np.linspace(-k_max, k_max, 600_001)]
    for r in roots:                               # resolve the near-poles, width ~ ε
        pieces.append(r + np.linspace(-400 * abs(eps), 400 * abs(eps), 40_001))
    k = np.unique(np.concatenate(pieces))
    k = k[k != 0]
    s = 2 * np.sin(k / 2) / k
    s_prime = np.cos(k / 2) / k - 2 * np.sin(k / 2) / k**2
    d = np.abs(k) - (omega_nd - 1j * eps - froude * k) ** 2
    h = np.trapezoid(np.abs(k) * s**2 / d, k) / (2 * np.pi)
    mu = np.trapezoid(-1j * np.abs(k) * s * s_prime / d, k) / (2 * np.pi)
    return h, mu


@pytest.mark.parametrize("omega_nd, froude", [(0.8, 0.25), (18.6, 1.55), (3.0, 0.8)])
def test_radiation_condition_against_damped_wavenumber_integral(omega_nd, froude):
    # (0.8, 0.25): τ = 0.2 < 1/4, four waves; (18.6, 1.55): ses35 at 11 rad/s, τ = 29.
    h, mu = nondimensional_response(omega_nd, froude)
    eps = 2e-3 * max(omega_nd, 1.0)
    hp1, mp1 = k_integral(omega_nd, froude, eps)
    hp2, mp2 = k_integral(omega_nd, froude, eps / 2)
    h_r, mu_r = 2 * hp2 - hp1, 2 * mp2 - mp1
    scale = abs(h)
    assert abs(h_r - h) < 2e-3 * scale
    assert abs(mu_r - mu) < 2e-3 * scale
    # The other sign of ε (waves that come in from infinity) gives something else.
    hm, _ = k_integral(omega_nd, froude, -eps / 2)
    assert abs(hm - h) > 0.2 * scale


def test_energy_radiated_waves():
    omega = np.linspace(0.05, 20.0, 400)
    for u in (0.0, 0.5, 2.0, 8.0, U_SES):
        earth, cushion = wave_power(omega, u, -14.0, 14.0)
        v, _ = volume_transfer(omega, u, -14.0, 14.0)
        # Wave action: the work on the volume, −(ω/2) Im V̂/p̂ (from the closed form),
        # equals Σ (ω/σ_j) × energy flux of each train (from the dispersion roots).
        np.testing.assert_allclose(-omega / 2 * v.imag, cushion, rtol=1e-8,
                                   atol=1e-10 * np.max(earth))
        assert np.all(earth >= 0)                         # energy leaves in the waves
        if u == 0:
            np.testing.assert_allclose(cushion, earth, rtol=1e-12)
    # At 50 kn the wave with σ < 0 carries negative body-frame energy, and the work of
    # the cushion on the water changes sign with frequency (docs/model.md, "Cushion-generated waves").
    _, cushion = wave_power(omega, U_SES, -14.0, 14.0)
    assert np.any(cushion < 0) and np.any(cushion > 0)


def test_energy_flux_of_wave_trains():
    # Far-field check of wave_power: the wave amplitude of each train is the residue
    # |p̂ S(k_j) k_j / (ρ D′(k_j))| and it travels at c′ = |D′|/(2|σ|) relative to the strip.
    w, u = 0.5, 3.0                                   # τ = 0.15: four trains
    earth, _ = wave_power(w, u, -14.0, 14.0)
    total = 0.0
    for k in wave_roots(w, u):
        sigma = w - u * k
        dd = G * np.sign(k) + 2 * u * sigma
        amp = abs(2 * np.sin(k * 14.0) / k * k / (RHO * dd))
        total += 0.5 * RHO * G * amp**2 * abs(dd) / (2 * abs(sigma))
    assert len(wave_roots(w, u)) == 4
    np.testing.assert_allclose(earth, total, rtol=1e-12)


def test_end_elevations_static_and_energy_balance():
    # U = 0, ω → 0: the mean of the depression −p/ρg inside and 0 outside.
    fwd, aft = end_elevation_transfer(np.array([0.0, 1e-4]), 0.0, -14.0, 14.0)
    np.testing.assert_allclose(fwd, -0.5 / (RHO * G), rtol=1e-6)
    np.testing.assert_allclose(aft, -0.5 / (RHO * G), rtol=1e-6)
    # P_e − P_c is U times the mean horizontal force of the pressure on the sloping
    # surface: (U/2) Re(ζ̂(x_fwd) − ζ̂(x_aft)) per |p̂|². Residues (wave_power) against
    # the closed forms of the end elevations.
    omega = np.linspace(0.05, 20.0, 300)
    for u in (1.0, 3.0, 8.0, U_SES):
        earth, cushion = wave_power(omega, u, -14.0, 14.0)
        fwd, aft = end_elevation_transfer(omega, u, -14.0, 14.0)
        np.testing.assert_allclose(earth - cushion, u / 2 * np.real(fwd - aft), rtol=0,
                                   atol=1e-10 * np.max(earth))


@pytest.mark.parametrize("omega_nd, froude", [(1.2, 0.5), (0.6, 0.3), (2.0, 1.0)])
def test_end_elevations_against_x_space(omega_nd, froude):
    # The elevation is continuous at the ends with speed but its slope is log-singular
    # there: the grid puts a point on each end (off them the error would be ~1 %).
    fwd, aft = nondimensional_end_elevation(omega_nd, froude)
    x_aft, x_fwd = -0.5, 0.5
    n, dx = 2**20, 1 / 350
    span = n * dx
    x = -span / 2 + dx * np.arange(n)
    chi = np.clip((np.minimum(x + dx / 2, x_fwd) - np.maximum(x - dx / 2, x_aft)) / dx, 0.0, 1.0)
    k = 2 * np.pi * np.fft.fftfreq(n, dx)
    zs = []
    for eps in (0.02, 0.01, 0.005):
        zeta = np.fft.ifft(-np.fft.fft(chi) * np.abs(k) / (np.abs(k) - (omega_nd - 1j * eps - froude * k) ** 2))
        zs.append((zeta[np.argmin(np.abs(x - x_fwd))], zeta[np.argmin(np.abs(x - x_aft))]))
    z_fwd = (8 * zs[2][0] - 6 * zs[1][0] + zs[0][0]) / 3
    z_aft = (8 * zs[2][1] - 6 * zs[1][1] + zs[0][1]) / 3
    scale = max(abs(fwd), abs(aft))
    assert abs(z_fwd - fwd) < 1e-3 * scale
    assert abs(z_aft - aft) < 1e-3 * scale


def test_state_space_fit_ses35():
    omega = np.linspace(1.0, 20.0, 300)
    v, _ = volume_transfer(omega, U_SES, -14.0, 14.0)
    dc = float(steady_volume(U_SES, -14.0, 14.0))
    ss = fit_state_space(omega, v, dc, tolerance=0.01)
    assert ss.max_rel_error <= 0.01 and ss.order <= 20
    assert np.all(ss.poles.real < 0)
    assert abs(ss.response(0.0) - dc) < 1e-9 * abs(dc)
    # Between the fit points too (the stated tolerance, judged on a finer grid).
    dense = np.linspace(1.0, 20.0, 1001)
    v_dense, _ = volume_transfer(dense, U_SES, -14.0, 14.0)
    err = np.max(np.abs(ss.response(dense) - v_dense)) / np.max(np.abs(v_dense))
    assert err <= 1.2 * max(ss.max_rel_error, 1e-4)
    # Time domain: a unit pressure step, integrated, settles at the DC value.
    t_end = 20.0 / np.min(np.abs(ss.poles.real))
    step = scipy.integrate.solve_ivp(lambda t, x: ss.a @ x + ss.b, (0.0, t_end), np.zeros(ss.order),
                                     rtol=1e-10, atol=1e-14 / max(abs(dc), 1e-30), method="LSODA")
    assert abs(ss.c @ step.y[:, -1] - dc) < 1e-5 * abs(dc)


def test_dataset_layout():
    omega = np.array([0.0, 2.0, 11.0])
    ds = cushion_wave_dataset(omega, [0.0, U_SES], -14.0, 14.0, beam_m=8.0)
    assert ds["volume"].dims == ("complex", "speed", "omega_e")
    assert list(ds["complex"].values) == ["re", "im"]
    v, _ = volume_transfer(omega, U_SES, -14.0, 14.0)
    back = ds["volume"].sel(complex="re", speed=U_SES) + 1j * ds["volume"].sel(complex="im", speed=U_SES)
    np.testing.assert_allclose(back.values, v, rtol=1e-14)
    np.testing.assert_allclose(ds["volume_3d"].values, 8.0 * ds["volume"].values)
    assert float(ds["quasi_static_volume"]) == pytest.approx(28.0 / (RHO * G))
    assert np.isnan(ds["power_earth"].sel(omega_e=0.0)).all()
    fwd, _ = end_elevation_transfer(omega, U_SES, -14.0, 14.0)
    np.testing.assert_allclose(ds["elevation_fwd"].sel(complex="re", speed=U_SES).values, fwd.real, rtol=1e-14)


# --------------------------------------------------------------------------
# Prototype time-domain subsystem (ses_sim.subsystems.cushion_waves, not registered)
# --------------------------------------------------------------------------

P_REF, P_AMP, OMEGA_TEST = 4900.0, 300.0, 11.0


@kernel
def _body_rate() -> float:
    return 0.0


@kernel
def _pressure(p0: float, amp: float, w: float, s: float, c: float) -> tuple[float, float, float]:
    """p = p0 + amp sin(ωt) from an oscillator (s, c) = (sin ωt, cos ωt)."""
    return p0 + amp * s, w * c, -w * s


@kernel
def _identity(v: float) -> float:
    return v


class _Body(Subsystem):
    """The one DOF the layout needs, at rest."""

    name = "test_body"
    dof_velocities = ("test_v",)

    def states(self):
        return (State("test_v", "m/s", "a DOF at rest", "test_v_rate"),)

    def stages(self):
        return (Stage(_body_rate, (), ("test_v_rate",)),)


class _Source(Subsystem):
    """A sinusoidal cushion pressure, and the sum of volume taken from the cushion."""

    name = "test_pressure"

    def states(self):
        return (State("osc_s", "1", "sin", "osc_s_rate"), State("osc_c", "1", "cos", "osc_c_rate"))

    def parameters(self):
        return {"p0": P_REF, "amp": P_AMP, "w": OMEGA_TEST}

    def stages(self):
        return (Stage(_pressure, ("p.p0", "p.amp", "p.w", "osc_s", "osc_c"),
                      ("p_cushion", "osc_s_rate", "osc_c_rate")),
                Stage(_identity, ("cushion_volume_taken",), ("taken",)))

    def sums(self):
        return ("cushion_volume_taken",)

    def channels(self):
        return (Channel("taken", "m^3", "volume taken from the cushion", "air"),)


def test_prototype_subsystem_reproduces_the_transfer_function():
    """Built standalone with a test body, a sinusoidal cushion pressure and a volume sum.

    The states start on the periodic solution of the fit, so the logged water volume
    must follow beam · V̂/p̂ · p̂ at once, within the fit's error and the RK4 error.
    """
    from ses_sim.assembly import Layout, compile_layout
    from ses_sim.config import load_vessel
    from ses_sim.subsystems.cushion_waves import CushionWaves, fit_for_vessel

    vessel = load_vessel("ses35")
    omega, p_ref, p_amp = OMEGA_TEST, P_REF, P_AMP

    fit = fit_for_vessel(vessel, tolerance=0.01)
    waves_sub = CushionWaves(vessel, fit=fit)
    layout = Layout([_Body(vessel), _Source(vessel), waves_sub])
    code = compile_layout(layout)
    params = layout.default_parameters()
    params[layout.parameter("cushion_waves.p_ref")] = p_ref
    n = layout.n_fixed_states
    y = np.zeros(n)
    y[layout.state("osc_c")] = 1.0
    x_hat = np.linalg.solve(1j * omega * np.eye(fit.order) - fit.a, fit.b) * (-1j * p_amp)
    for k in range(fit.order):
        y[layout.state(f"cushion_wave_x{k}")] = x_hat[k].real

    def rhs(state):
        dy, o = np.empty(n), np.empty(layout.n_out)
        code.evaluate(state, np.zeros(1), np.zeros(1), 0.0, np.zeros((3, 3)), params, dy, o)
        return dy, o

    h = 2 * np.pi / omega / 200
    t_all, taken = [], []
    for step in range(400):                               # two periods
        k1, o = rhs(y)
        t_all.append(step * h)
        taken.append(o[layout.out("taken")])
        k2, _ = rhs(y + h / 2 * k1)
        k3, _ = rhs(y + h / 2 * k2)
        k4, _ = rhs(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    t_all, taken = np.array(t_all), np.array(taken)
    v_exact, _ = volume_transfer(omega, vessel.speed_m_s, vessel.cushion.x_aft_m, vessel.cushion.x_fwd_m,
                                 rho=vessel.environment.rho_water_kg_m3, g=vessel.environment.g_m_s2)
    # Water pushed down (V_w) is volume given back to the cushion: taken = −V_w, and the
    # periodic solution of the fit is beam · H_fit(ω) · p̂ (RK4 error ~ (ωh)⁴ ~ 1e-6).
    beam = vessel.cushion.beam_m
    phasor = -1j * p_amp * np.exp(1j * omega * t_all)
    expected = -np.real(beam * fit.response(omega) * phasor)
    amp = abs(beam * v_exact * p_amp)
    assert np.max(np.abs(taken - expected)) <= 1e-4 * amp
    # ... which is the exact 2-D response within the fit's stated error.
    assert abs(fit.response(omega) - v_exact) <= fit.max_rel_error * np.max(np.abs(fit.response(fit.omega_fit)))
    assert np.max(np.abs(taken + np.real(beam * v_exact * phasor))) <= 0.05 * amp
    assert vessel.speed_m_s == pytest.approx(U_SES, rel=1e-3)
