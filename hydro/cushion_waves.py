"""Waves made by an oscillating uniform pressure on a 2-D strip moving at constant speed.

The water under an SES cushion is pushed down by the oscillating part of the cushion
pressure, which changes the cushion air volume (Söding's "oscillating waves due to
cushion pressure oscillations", 2-D flow in vertical longitudinal planes between the
hulls). This module gives, per unit beam and per unit pressure amplitude, the
displaced water volume under the strip and its first moment, exactly (linear, deep
water, ideal flow: closed forms in E₁, Si and Ci, nothing integrated numerically),
the surface elevation at the strip's two ends (what the seal gaps see), the power
radiated, and a stable low-order state-space fit for the time domain.

Body frame x forward, speed U ≥ 0, ``e^{+iωt}`` with ω the encounter frequency; the
radiation condition is Rayleigh's (ω → ω − iε). The 2-D strip is the limit of
infinitely deep side walls; the 3-D free patch (no walls) is
:mod:`ses_sim.hydro.cushion_patch`. The problem, the derivation, the closed forms,
their limits, the energy balance and the fit are in docs/model.md, "Cushion-generated
waves".
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from typing import TYPE_CHECKING

import numpy as np
from scipy.special import exp1, sici

from .complex_values import split_complex
from .vector_fitting import basis, constrained_lstsq, realize, stabilize, upper_poles, weighted_rows

if TYPE_CHECKING:
    import xarray as xr

log = logging.getLogger(__name__)

#: Water density [kg/m^3] and gravity [m/s^2] used when none are given.
RHO_WATER = 1025.0
GRAVITY = 9.81
#: |z| above which e^z E1(z) is summed from its asymptotic series (no overflow).
_ASYMPTOTIC_Z = 30.0
#: |r| below which A(r) is taken as A(0) = π/2 (its error O(r ln r) is then below
#: the round-off of f(r)/r, which grows like 1e-14/|r|).
_SMALL_ROOT_A = 3e-8
#: |r| below which B(r) is taken from its expansion −1/2 − (π/2) r (the same balance:
#: the direct form loses 1e-14/|r|², the expansion O(r² ln r)).
_SMALL_ROOT_B = 1e-4
#: |τ − 1/4| below which the 2-D response is treated as singular (NaN).
TAU_SINGULAR_TOL = 1e-9
#: Smallest Ω the end elevations are evaluated at with speed (the limit Ω → 0⁺).
OMEGA_ND_FLOOR = 1e-9
#: Pole relocation iterations of the vector fit.
VF_ITERATIONS = 40


# --------------------------------------------------------------------------
# The two basic integrals A(r), B(r)
# --------------------------------------------------------------------------

def _exp_e1(z: np.ndarray) -> np.ndarray:
    """e^z E₁(z) (principal branch), without overflow for large |z|."""
    z = np.asarray(z, dtype=complex)
    out = np.empty_like(z)
    big = np.abs(z) > _ASYMPTOTIC_Z
    zs = z[~big]
    out[~big] = np.exp(zs) * exp1(zs)
    zb = z[big]
    # Σ (−1)ⁿ n!/z^{n+1}, n < 30: truncation error ~ 30!/|z|³¹, ≤ 1e-14 relative here.
    term = 1.0 / zb
    total = term.copy()
    for n in range(1, 30):
        term = term * (-n / zb)
        total = total + term
    out[big] = total
    return out


def _g(r: np.ndarray, side: np.ndarray) -> np.ndarray:
    """G(r) = ∫₀^∞ e^{im}/(m − r) dm.

    ``side`` is 0 for r off the path [0, ∞) and ±1 for a real positive r taken as
    r ± i0 (Plemelj: PV ± iπ e^{ir}). Off the path, rotating the contour to the
    positive imaginary axis gives e^{ir}E₁(ir), plus 2πi e^{ir} when r lies in the
    first quadrant (the rotation sweeps over the pole).
    """
    r = np.asarray(r, dtype=complex)
    side = np.asarray(side)
    out = np.empty_like(r)
    on = side != 0
    zero = (r == 0) & ~on           # G diverges there; A and B use their limits
    out[zero] = 0.0
    a = r.real[on]
    si, ci = sici(a)
    out[on] = np.exp(1j * a) * (-ci + 1j * (si + np.pi / 2) + 1j * np.pi * side[on])
    off = ~on & ~zero
    rr = r[off].copy()
    # On the positive imaginary axis ir sits on E₁'s cut; G is analytic there, so
    # step off it into the sector where the formula has no correction.
    cut = (np.abs(rr.real) <= 1e-13 * np.abs(rr)) & (rr.imag > 0)
    rr[cut] = rr[cut] - 1e-13 * np.abs(rr[cut])
    q1 = (rr.real > 0) & (rr.imag > 0)
    val = _exp_e1(1j * rr)
    val[q1] = val[q1] + 2j * np.pi * np.exp(1j * rr[q1])
    out[off] = val
    return out


def _cos_sin_integrals(r: np.ndarray, side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C(r) = ∫₀^∞ cos m/(m − r) dm and S(r) = ∫₀^∞ sin m/(m − r) dm (side as in :func:`_g`)."""
    r = np.asarray(r, dtype=complex)
    side = np.asarray(side)
    g_plus = _g(r, side)                               # ∫ e^{+im}/(m − r)
    g_minus = np.conj(_g(np.conj(r), -side))           # ∫ e^{−im}/(m − r)
    return 0.5 * (g_plus + g_minus), (g_plus - g_minus) / 2j


def _log_minus(r: np.ndarray, side: np.ndarray) -> np.ndarray:
    """Log(−r) (principal branch); for a real root r = a ± i0 (side ±1), ln a ∓ iπ. r ≠ 0."""
    r = np.asarray(r, dtype=complex)
    return np.where(np.asarray(side) != 0, np.log(np.abs(r)) - 1j * np.pi * np.asarray(side), np.log(-r))


def _integrals_ab(r: np.ndarray, side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A(r) and B(r) (docs/model.md, "Cushion-generated waves", Evaluation) at roots r (side as in :func:`_g`)."""
    r = np.asarray(r, dtype=complex)
    side = np.asarray(side)
    c_int, s_int = _cos_sin_integrals(r, side)
    zero = r == 0
    rs = np.where(zero, 1.0, r)
    # f(r) = ∫ (1 − cos m)(1/(m − r) − 1/m) dm = −Log(−r) − γ − ∫ cos m/(m − r).
    f = -_log_minus(rs, side) - np.euler_gamma - c_int
    # A(0) = ∫(1 − cos m)/m² = π/2, and A(r) = π/2 + O(r ln r).
    a_int = np.where(np.abs(r) < _SMALL_ROOT_A, np.pi / 2, f / rs)
    b_int = (s_int - 2.0 * a_int + np.pi / 2) / rs
    small = np.abs(r) < _SMALL_ROOT_B                    # B(0) = −1/2, B′(0) = −π/2
    b_int = np.where(small, -0.5 - 0.5 * np.pi * r, b_int)
    return a_int, b_int


def _half_line_roots(omega_nd: np.ndarray, froude: np.ndarray, s: int):
    """Roots r₁, r₂ of −D̃ on the half-line K = s·m, and the side of each.

    D̃ = m − (Ω − sFm)² = −F²(m − r₁)(m − r₂). A real positive root is displaced
    by the Rayleigh damping (Ω → Ω − iε) to Im δm = −2εσ/(1 + 2sFσ), σ = Ω − sFm.
    """
    b = 1.0 + 2.0 * s * omega_nd * froude
    f2 = froude**2
    disc = b * b - 4.0 * f2 * omega_nd**2               # = 1 + 4sτ
    sq = np.sqrt(np.abs(disc))
    real = disc >= 0
    r_big = np.where(real, (b + sq) / (2 * f2), (b + 1j * sq) / (2 * f2)).astype(complex)
    # Product of the roots is Ω²/F²: the small one without cancellation.
    r_small = np.where(real, omega_nd**2 / (f2 * np.where(r_big == 0, 1.0, r_big)),
                       np.conj(r_big))
    sides = []
    for root in (r_big, r_small):
        sig = omega_nd - s * froude * root.real
        on_path = real & (root.real > 0) & (sig != 0)
        sides.append(np.where(on_path, -np.sign(sig * (1.0 + 2.0 * s * froude * sig)), 0)
                     .astype(int))
    return r_big, r_small, sides[0], sides[1]


def _flat_inputs(omega_nd, froude) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Ω and F broadcast together, checked finite and ≥ 0, flattened; and their common shape."""
    om, fr = np.broadcast_arrays(np.asarray(omega_nd, float), np.asarray(froude, float))
    if np.any(om < 0) or np.any(fr < 0) or not (np.all(np.isfinite(om)) and np.all(np.isfinite(fr))):
        raise ValueError("omega_nd and froude must be finite and ≥ 0")
    return om.ravel(), fr.ravel(), om.shape


def nondimensional_response(omega_nd, froude) -> tuple[np.ndarray, np.ndarray]:
    """h(Ω, F) and μ(Ω, F) of docs/model.md, "Cushion-generated waves" (Evaluation).

    Parameters
    ----------
    omega_nd : array_like
        Ω = ω √(L/g) ≥ 0 (encounter frequency made nondimensional by the strip length).
    froude : array_like
        F = U/√(gL) ≥ 0; broadcast against ``omega_nd``.

    Returns
    -------
    h : complex ndarray
        Displaced volume per unit beam, per unit pressure, in units of L/(ρg).
    mu : complex ndarray
        Its moment about the strip centre, in units of L²/(ρg). NaN where
        τ = ΩF is within ``TAU_SINGULAR_TOL`` of 1/4 (the 2-D response is infinite).
    """
    om, fr, shape = _flat_inputs(omega_nd, froude)
    h = np.zeros(om.shape, complex)
    mu = np.zeros(om.shape, complex)
    still = fr == 0
    if np.any(still):
        # D̃ = m − Ω² on both half-lines; the root Ω² is taken as Ω² − i0 (σ = Ω > 0).
        q = om[still] ** 2
        a_int, _ = _integrals_ab(q, np.where(q > 0, -1, 0))
        h[still] = (2.0 / np.pi) * a_int
    mv = ~still
    if np.any(mv):
        o, f = om[mv], fr[mv]
        hv = np.zeros(o.shape, complex)
        mu_v = np.zeros(o.shape, complex)
        for s in (1, -1):
            r1, r2, s1, s2 = _half_line_roots(o, f, s)
            a1, b1 = _integrals_ab(r1, s1)
            a2, b2 = _integrals_ab(r2, s2)
            den = f**2 * (r1 - r2)
            with np.errstate(divide="ignore", invalid="ignore"):
                hv += -2.0 * (a1 - a2) / den
                mu_v += 1j * s * (b1 - b2) / den
        bad = np.abs(o * f - 0.25) < TAU_SINGULAR_TOL
        hv[bad] = np.nan
        mu_v[bad] = np.nan
        h[mv] = hv / (2 * np.pi)
        mu[mv] = mu_v / (2 * np.pi)
    return h.reshape(shape), mu.reshape(shape)


def _end_terms(r: np.ndarray, side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """E₊(r), E₋(r): ∫₀^Λ (e^{±im} − 1)/(m − r) dm without its ln Λ (which cancels in sums)."""
    r = np.asarray(r, dtype=complex)
    side = np.asarray(side)
    g_plus = _g(r, side)
    g_minus = np.conj(_g(np.conj(r), -side))
    log_minus_r = _log_minus(np.where(r == 0, 1.0, r), side)
    return g_plus + log_minus_r, g_minus + log_minus_r


def nondimensional_end_elevation(omega_nd, froude) -> tuple[np.ndarray, np.ndarray]:
    """Surface elevation at the strip's forward and aft ends, in units of 1/(ρg) per unit pressure.

    ζ̂(x)/p̂ = −(1/2πρ) ∫ |k| χ̂(k) e^{ikx} / D dk with χ̂ e^{ikx} = (e^{ik(x−x_aft)} −
    e^{ik(x−x_fwd)})/(ik), so at the forward end the weight is (e^{iK} − 1)/(iK) and at
    the aft end (1 − e^{−iK})/(iK) (K = kL). The static value at each end is −1/2 (the
    mean of −1 inside and 0 outside the step).

    Parameters
    ----------
    omega_nd, froude : array_like
        Ω = ω√(L/g) ≥ 0 and F = U/√(gL) ≥ 0, broadcast together.

    Returns
    -------
    fwd, aft : complex ndarray
        ρg ζ̂(x_fwd)/p̂ and ρg ζ̂(x_aft)/p̂ (e^{+iωt}); NaN at τ = 1/4.
    """
    om, fr, shape = _flat_inputs(omega_nd, froude)
    fwd = np.zeros(om.shape, complex)
    aft = np.zeros(om.shape, complex)
    still = fr == 0
    if np.any(still):
        q = om[still] ** 2
        side = np.where(q > 0, -1, 0)
        e_plus, e_minus = _end_terms(q, side)
        # Σ_s (s/i) E_s: the ln terms cancel between the half-lines.
        fwd[still] = (e_plus - e_minus) / 1j
        aft[still] = (e_plus - e_minus) / 1j      # symmetric at U = 0
        # Ω = 0: D̃ = m and ∫ (e^{iK} − 1)/(iK) dK = π.
        fwd[still & (om == 0)] = np.pi
        aft[still & (om == 0)] = np.pi
    mv = ~still
    if np.any(mv):
        # Ω → 0⁺ (a root at m = 0 would need its own limit; the response is smooth there).
        o, f = np.maximum(om[mv], OMEGA_ND_FLOOR), fr[mv]
        tf = np.zeros(o.shape, complex)
        ta = np.zeros(o.shape, complex)
        for s in (1, -1):
            r1, r2, s1, s2 = _half_line_roots(o, f, s)
            p1, m1 = _end_terms(r1, s1)
            p2, m2 = _end_terms(r2, s2)
            e_s = (p1 - p2, m1 - m2) if s == 1 else (m1 - m2, p1 - p2)   # E_s, E_{−s} differences
            den = f**2 * (r1 - r2)
            with np.errstate(divide="ignore", invalid="ignore"):
                tf += (s / 1j) * (-e_s[0] / den)
                ta += (s / 1j) * (e_s[1] / den)
        bad = np.abs(o * f - 0.25) < TAU_SINGULAR_TOL
        tf[bad] = np.nan
        ta[bad] = np.nan
        fwd[mv], aft[mv] = tf, ta
    return (-fwd / (2 * np.pi)).reshape(shape), (-aft / (2 * np.pi)).reshape(shape)


# --------------------------------------------------------------------------
# Dimensional transfer functions
# --------------------------------------------------------------------------

def _check_strip(x_aft_m: float, x_fwd_m: float) -> float:
    length = float(x_fwd_m) - float(x_aft_m)
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"strip needs x_aft_m < x_fwd_m, got {x_aft_m} and {x_fwd_m}")
    return length


def volume_transfer(omega_e_rad_s, speed_m_s, x_aft_m: float, x_fwd_m: float, *,
                    rho: float = RHO_WATER, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Displaced water volume and its moment under an oscillating pressure strip.

    Parameters
    ----------
    omega_e_rad_s : array_like
        Encounter frequencies ω ≥ 0 [rad/s].
    speed_m_s : array_like
        Forward speed U ≥ 0 [m/s]; broadcast against ``omega_e_rad_s``.
    x_aft_m, x_fwd_m : float
        Strip ends in the body frame [m] (x forward), x_aft_m < x_fwd_m.
    rho : float
        Water density [kg/m^3].
    g : float
        Gravity [m/s^2].

    Returns
    -------
    volume : complex ndarray
        V̂/p̂ = −∫ ζ̂ dx / p̂ over the strip [m^2/Pa per unit beam] (e^{+iωt}):
        L/(ρg) in the static limit. Multiply by the cushion beam for the 3-D
        volume (the 2-D assumption).
    moment : complex ndarray
        M̂/p̂ = −∫ x ζ̂ dx / p̂ about x = 0 [m^3/Pa per unit beam]; the pitch part
        of the volume change (a depression aft gives a negative moment).
    """
    length = _check_strip(x_aft_m, x_fwd_m)
    x_c = 0.5 * (float(x_aft_m) + float(x_fwd_m))
    w = np.asarray(omega_e_rad_s, float)
    u = np.asarray(speed_m_s, float)
    h, mu = nondimensional_response(w * np.sqrt(length / g), u / np.sqrt(g * length))
    scale = length / (rho * g)
    volume = scale * h
    return volume, x_c * volume + length * scale * mu


def end_elevation_transfer(omega_e_rad_s, speed_m_s, x_aft_m: float, x_fwd_m: float, *,
                           rho: float = RHO_WATER, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Surface elevation at the strip's forward and aft ends per unit pressure [m/Pa].

    What the seal gaps would see of the cushion-generated waves. At U = 0 and ω → 0
    both are −1/(2ρg), the mean of the depression inside and the level outside. With
    speed the elevation is continuous at the ends, but its slope is log-singular, and
    the limit U → 0⁺ is not uniform (the steady wave behind a sharp pressure step keeps
    an amplitude of order p/(ρg) however short it gets): a gap model should average over
    its seal's length. See :func:`nondimensional_end_elevation`.

    Parameters
    ----------
    omega_e_rad_s, speed_m_s : array_like
        Encounter frequency ω ≥ 0 [rad/s] and speed U ≥ 0 [m/s], broadcast together.
    x_aft_m, x_fwd_m : float
        Strip ends [m].
    rho, g : float
        Water density [kg/m^3] and gravity [m/s^2].

    Returns
    -------
    fwd, aft : complex ndarray
        ζ̂(x_fwd)/p̂ and ζ̂(x_aft)/p̂ [m/Pa], e^{+iωt}, up positive.
    """
    length = _check_strip(x_aft_m, x_fwd_m)
    w = np.asarray(omega_e_rad_s, float)
    u = np.asarray(speed_m_s, float)
    fwd, aft = nondimensional_end_elevation(w * np.sqrt(length / g), u / np.sqrt(g * length))
    return fwd / (rho * g), aft / (rho * g)


def steady_volume(speed_m_s, x_aft_m: float, x_fwd_m: float, *, rho: float = RHO_WATER,
                  g: float = GRAVITY) -> np.ndarray:
    """Zero-frequency (steady) displaced volume per unit beam and pressure [m^2/Pa].

    Closed form h(0, F) = 1 − (2F²/π) f(1/F²) (docs/model.md, "Cushion-generated waves",
    Closed forms and limits), independent of the general evaluation; L/(ρg) at U = 0, negative for F = U/√(gL) > 0.911.
    """
    length = _check_strip(x_aft_m, x_fwd_m)
    f2 = np.asarray(speed_m_s, float) ** 2 / (g * length)
    out = np.ones(f2.shape)
    mv = f2 > 0
    a = 1.0 / f2[mv]
    si, ci = sici(a)
    f = -np.log(a) - np.euler_gamma + np.cos(a) * ci + np.sin(a) * (si + np.pi / 2)
    out[mv] = 1.0 - (2.0 * f2[mv] / np.pi) * f
    return out * length / (rho * g)


def wave_roots(omega_e_rad_s: float, speed_m_s: float, g: float = GRAVITY) -> np.ndarray:
    """Real wavenumbers k [rad/m] of the free waves, g|k| = (ω − Uk)², for ω > 0.

    Four for τ = Uω/g < 1/4 (two if U = 0), two above. Sorted ascending.
    """
    w, u = float(omega_e_rad_s), float(speed_m_s)
    if w <= 0:
        raise ValueError("wave_roots needs ω > 0")
    if u == 0:
        return np.array([-w * w / g, w * w / g])
    roots = []
    for s in (1, -1):                                  # k = s m, m > 0
        coef = [u * u, -(2 * s * w * u + g), w * w]
        for m in np.roots(coef):
            if abs(m.imag) <= 1e-12 * abs(m) and m.real > 0:
                roots.append(s * m.real)
    return np.sort(np.array(roots))


def wave_power(omega_e_rad_s, speed_m_s, x_aft_m: float, x_fwd_m: float, *,
               rho: float = RHO_WATER, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Mean power into the water per unit beam and per |p̂|², from the radiated waves.

    Parameters
    ----------
    omega_e_rad_s, speed_m_s : array_like
        As in :func:`volume_transfer` (ω > 0).
    x_aft_m, x_fwd_m, rho, g : float
        As in :func:`volume_transfer`.

    Returns
    -------
    earth : ndarray
        Σ_j of the energy fluxes ½ρg|a_j|²|c′_j| of the wave trains (c′ their group
        velocity relative to the strip) [W/m per Pa²]; ≥ 0: the total work of the
        moving, oscillating patch in the earth frame.
    cushion : ndarray
        Σ_j (ω/σ_j) × the same fluxes (wave action), σ_j = ω − Uk_j: the work of the
        pressure on the displaced volume, which equals −(ω/2) Im(V̂/p̂). Negative at
        some frequencies at forward speed (docs/model.md, "Cushion-generated waves", Energy).
    """
    length = _check_strip(x_aft_m, x_fwd_m)
    w, u = np.broadcast_arrays(np.asarray(omega_e_rad_s, float), np.asarray(speed_m_s, float))
    earth = np.zeros(w.shape)
    cushion = np.zeros(w.shape)
    for idx in np.ndindex(w.shape):
        for k in wave_roots(w[idx], u[idx], g):
            sigma = w[idx] - u[idx] * k
            d_prime = g * np.sign(k) + 2.0 * u[idx] * sigma   # dD/dk
            s2 = (2.0 * np.sin(0.5 * k * length) / k) ** 2
            flux = abs(k) * s2 * abs(sigma) / (4.0 * rho * abs(d_prime))
            earth[idx] += flux
            cushion[idx] += w[idx] / sigma * flux
    return earth, cushion


# --------------------------------------------------------------------------
# State-space fit
# --------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class PatchStateSpace:
    """Realisation V(t) = C x + D p, ẋ = A x + B p of a fitted transfer function.

    Attributes
    ----------
    a : (n, n) float64 array
        State matrix [1/s] (block diagonal: real poles, 2×2 blocks for pairs).
    b : (n,) float64 array
        Input vector (pressure [Pa] to states).
    c : (n,) float64 array
        Output vector (states to the output, e.g. m^2 per unit beam).
    d : float
        Feed-through [output/Pa]; 0 (the response vanishes at high frequency).
    dc_value : float
        Value the fit matches at ω = 0 [output/Pa] (to round-off).
    omega_fit : (m,) array
        Frequencies fitted [rad/s].
    max_rel_error : float
        max |fit − data| / max |data| over ``omega_fit``.
    rms_rel_error : float
        RMS |fit − data| / max |data| over ``omega_fit``.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float
    dc_value: float
    omega_fit: np.ndarray
    max_rel_error: float
    rms_rel_error: float

    @property
    def order(self) -> int:
        """Number of states."""
        return int(self.b.size)

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``a`` [rad/s]."""
        return np.linalg.eigvals(self.a)

    def response(self, omega_rad_s) -> np.ndarray:
        """C (iωI − A)⁻¹ B + D at the given frequencies [output/Pa]."""
        w = np.atleast_1d(np.asarray(omega_rad_s, float))
        eye = np.eye(self.order)
        out = np.array([self.c @ np.linalg.solve(1j * wk * eye - self.a, self.b) for wk in w])
        return out.reshape(np.shape(omega_rad_s)) + self.d

    def __post_init__(self) -> None:
        if self.order and np.max(self.poles.real) >= 0:
            raise ValueError("fitted realisation is not stable")


def _vf_poles(s: np.ndarray, y: np.ndarray, order: int, weight: np.ndarray) -> np.ndarray:
    """Vector fitting (Gustavsen & Semlyen 1999) pole relocation for a strictly proper fit.

    Starting poles: lightly damped pairs spread over the band (plus one real pole
    for odd orders), as in :func:`ses_sim.hydro.vector_fitting.vector_fit`.
    """
    w = np.abs(s[s != 0])
    beta = np.linspace(w.min(), w.max(), order // 2 + 2)[1:-1]
    poles = list(-0.01 * beta + 1j * beta)
    if order % 2:
        poles.append(complex(-w.max() / 2, 0.0))
    poles = np.array(poles, dtype=complex)
    for _ in range(VF_ITERATIONS):
        phi = basis(s, poles)
        n = phi.shape[1]
        # σ(s) y ≈ Σ c φ, σ = 1 + Σ c̃ φ (Sanathanan–Koerner linearisation).
        r, rhs = weighted_rows(np.hstack([phi, -y[:, None] * phi]), y, weight, weight)
        x = np.linalg.lstsq(r, rhs, rcond=None)[0]
        a, b = realize(poles)
        new = upper_poles(stabilize(np.linalg.eigvals(a - np.outer(b, x[n:]))))
        done = new.size == poles.size and np.allclose(np.sort_complex(new), np.sort_complex(poles),
                                                      rtol=1e-9, atol=0)
        poles = new
        if done:
            break
    return poles


def fit_state_space(omega_rad_s, response, dc_value: float, *, order: int | None = None,
                    tolerance: float = 0.02, max_order: int = 24) -> PatchStateSpace:
    """Stable rational fit of a transfer function, with its DC value imposed exactly.

    Parameters
    ----------
    omega_rad_s : (m,) array_like
        Fit frequencies [rad/s], > 0 (the band the caller cares about).
    response : (m,) complex array_like
        Transfer function there [output/Pa], e^{+iωt} (e.g. from :func:`volume_transfer`).
    dc_value : float
        Value at ω = 0 (e.g. :func:`steady_volume`); imposed as a linear equality on
        the residues, so the fit matches it to round-off.
    order : int, optional
        Number of states. If omitted, even orders 2, 4, ... ``max_order`` are tried and
        the first with max relative error ≤ ``tolerance`` is kept (else the best).
    tolerance : float
        Target max |fit − data| / max |data| over the band.
    max_order : int
        Largest order tried.

    Returns
    -------
    PatchStateSpace
        Strictly proper (D = 0), poles in the open left half-plane.

    Notes
    -----
    Vector fitting with the partial-fraction basis, realisation and constrained
    least squares of :mod:`ses_sim.hydro.vector_fitting` (its radiation fit imposes
    K(0) = 0, this one K(0) = ``dc_value``, so its ``vector_fit`` is not reused
    as is). Rational functions suit the response at speed (for ``ses35`` at 50 kn
    over 1–20 rad/s, 10 states fit it to 2 %, 16 to 1e-5); at low speed the response carries
    the chirp e^{−iω²L/g} of the waves from the two strip ends, which needs many
    more states (U = 0 over 1–20 rad/s: no fit below 6 % with 20 states). Between
    0 and the band the fit is an interpolation: for U > 0 the exact 2-D response is singular at τ = Uω/g = 1/4,
    which no rational fit follows.
    """
    w = np.asarray(omega_rad_s, float)
    y = np.asarray(response, complex)
    if w.ndim != 1 or w.shape != y.shape or w.size < 4:
        raise ValueError("omega_rad_s and response must be 1-D, same length, ≥ 4 points")
    if np.any(w <= 0) or not np.all(np.isfinite(y)):
        raise ValueError("fit frequencies must be > 0 and the response finite")
    scale = float(np.max(np.abs(y)))
    yn, dcn = y / scale, float(dc_value) / scale
    s = 1j * w
    weight = np.ones(w.size)
    # The DC point takes part in the pole relocation (one more row), so that the
    # poles can bridge the gap between ω = 0 and the band; the final residues then
    # meet it exactly.
    s_vf = np.concatenate([[0j], s])
    y_vf = np.concatenate([[dcn], yn])
    w_vf = np.concatenate([[1.0], weight])
    orders = [order] if order is not None else list(range(2, max_order + 1, 2))
    best = None
    for n in orders:
        poles = _vf_poles(s_vf, y_vf, n, w_vf)
        phi = basis(s, poles)
        r, rhs = weighted_rows(phi, yn, weight, weight)
        g0 = basis(np.array([0j]), poles)[0].real[None, :]
        coef = constrained_lstsq(r, rhs, g0, None, np.array([dcn]))
        fit = phi @ coef
        err = np.abs(fit - yn)
        cand = (float(np.max(err)), float(np.sqrt(np.mean(err**2))), poles, coef)
        if best is None or cand[0] < best[0]:
            best = cand
        if cand[0] <= tolerance:
            best = cand
            break
    max_err, rms_err, poles, coef = best
    a, b = realize(poles)
    ss = PatchStateSpace(a=a, b=b, c=coef * scale, d=0.0, dc_value=float(dc_value),
                         omega_fit=w.copy(), max_rel_error=max_err, rms_rel_error=rms_err)
    if max_err > tolerance:
        # the caller decides whether that is an error (ses_sim.subsystems.cushion_waves: it is)
        log.info("cushion-wave fit: order %d reaches max relative error %.3g > %.3g",
                 ss.order, max_err, tolerance)
    else:
        log.info("cushion-wave fit: order %d, max relative error %.3g", ss.order, max_err)
    return ss


# --------------------------------------------------------------------------
# Dataset
# --------------------------------------------------------------------------

def cushion_wave_dataset(omega_e_rad_s, speeds_m_s, x_aft_m: float, x_fwd_m: float, *,
                         beam_m: float | None = None, rho: float = RHO_WATER,
                         g: float = GRAVITY) -> xr.Dataset:
    """The transfer functions, their limits and the wave power, on named dims.

    Parameters
    ----------
    omega_e_rad_s : (m,) array_like
        Encounter frequencies [rad/s], ≥ 0.
    speeds_m_s : (n,) array_like
        Forward speeds [m/s], ≥ 0.
    x_aft_m, x_fwd_m : float
        Strip (cushion) ends in the body frame [m].
    beam_m : float, optional
        Cushion beam [m]; if given, the 3-D volume ``volume_3d`` = beam × the 2-D one
        is added (Söding's 2-D assumption).
    rho, g : float
        Water density [kg/m^3] and gravity [m/s^2].

    Returns
    -------
    xarray.Dataset
        Dims ``speed``, ``omega_e`` and ``complex`` (``re``, ``im``). Variables
        ``volume`` [m^2/Pa] and ``moment`` [m^3/Pa] per unit beam (e^{+iωt}),
        ``elevation_fwd`` and ``elevation_aft`` [m/Pa] at the strip ends,
        ``quasi_static_volume`` L/(ρg), ``steady_volume`` (ω = 0 at each speed),
        ``tau`` = Uω/g, ``power_earth`` and ``power_cushion`` [W/m/Pa²] (NaN at ω = 0).
    """
    import xarray as xr

    length = _check_strip(x_aft_m, x_fwd_m)
    w = np.atleast_1d(np.asarray(omega_e_rad_s, float))
    u = np.atleast_1d(np.asarray(speeds_m_s, float))
    vol, mom = volume_transfer(w[None, :], u[:, None], x_aft_m, x_fwd_m, rho=rho, g=g)
    z_fwd, z_aft = end_elevation_transfer(w[None, :], u[:, None], x_aft_m, x_fwd_m, rho=rho, g=g)
    p_earth = np.full(vol.shape, np.nan)
    p_cush = np.full(vol.shape, np.nan)
    pos = w > 0
    if np.any(pos):
        pe, pc = wave_power(w[None, pos], u[:, None], x_aft_m, x_fwd_m, rho=rho, g=g)
        p_earth[:, pos], p_cush[:, pos] = pe, pc
    dims = ("speed", "omega_e")
    ds = xr.Dataset(
        {"volume": (dims, vol, {"units": "m^2/Pa", "long_name": "displaced water volume per "
                                "unit beam and unit pressure, -int zeta dx / p"}),
         "moment": (dims, mom, {"units": "m^3/Pa", "long_name": "its moment about x = 0, "
                                "-int x zeta dx / p (x forward)"}),
         "elevation_fwd": (dims, z_fwd, {"units": "m/Pa", "long_name": "surface elevation at "
                                         "x_fwd per unit pressure, up positive"}),
         "elevation_aft": (dims, z_aft, {"units": "m/Pa", "long_name": "surface elevation at "
                                         "x_aft per unit pressure, up positive"}),
         "steady_volume": (("speed",), steady_volume(u, x_aft_m, x_fwd_m, rho=rho, g=g),
                           {"units": "m^2/Pa", "long_name": "volume at omega_e = 0"}),
         "tau": (dims, u[:, None] * w[None, :] / g, {"units": "1", "long_name": "U omega_e / g"}),
         "power_earth": (dims, p_earth, {"units": "W/m/Pa^2", "long_name": "radiated wave "
                                         "energy flux (earth frame) per |p|^2, >= 0"}),
         "power_cushion": (dims, p_cush, {"units": "W/m/Pa^2", "long_name": "work of the "
                                          "pressure on the volume per |p|^2, -(w/2) Im volume"})},
        coords={"omega_e": ("omega_e", w, {"units": "rad/s"}),
                "speed": ("speed", u, {"units": "m/s"})},
        attrs={"complex_convention": "exp(+i omega t)", "x_aft_m": float(x_aft_m),
               "x_fwd_m": float(x_fwd_m), "length_m": length, "rho": rho, "g": g,
               "quasi_static_volume": length / (rho * g),
               "model": "2-D linear deep-water pressure strip, Rayleigh radiation condition "
                        "(docs/model.md, 'Cushion-generated waves')"})
    ds["quasi_static_volume"] = xr.DataArray(length / (rho * g), attrs={"units": "m^2/Pa"})
    if beam_m is not None:
        ds["volume_3d"] = (dims, float(beam_m) * vol, {"units": "m^3/Pa",
                                                       "long_name": "beam x volume"})
        ds.attrs["beam_m"] = float(beam_m)
    return split_complex(ds)
