"""Wave spectra and their moments: Pierson–Moskowitz, JONSWAP, statistics, default frequency range.

One-sided densities S(ω) [m² s/rad] of absolute (earth-fixed) frequency ω [rad/s],
normalised so that 4√m0 = Hs.  :func:`default_frequency_range` is the band that
:func:`ses_sim.waves.components.irregular` samples when none is given.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import integrate, optimize

SPECTRUM_CUTOFF_FRACTION = 1e-3
"""Default lower frequency limit: where ``S(ω)`` has fallen to this fraction of
``S(ω_p)`` below the peak (the energy below is < 1e-6 of m0)."""

M2_TAIL_FRACTION = 0.01
"""Default upper frequency limit: the ω⁻⁵ tail above it holds this fraction of
m2, so Tz is within 0.5 % of the full spectrum's."""


# --------------------------------------------------------------------------
# Spectra
# --------------------------------------------------------------------------
def pierson_moskowitz_spectrum(omega: np.ndarray | float, hs_m: float,
                               tp_s: float) -> np.ndarray:
    """Two-parameter Pierson–Moskowitz (ITTC / Bretschneider) spectrum.

    ``S(ω) = (5/16) Hs² ω_p⁴ ω⁻⁵ exp(−(5/4)(ω_p/ω)⁴)``, ``ω_p = 2π/Tp``.
    Its integral over (0, ∞) is exactly Hs²/16, so 4√m0 = Hs.

    Parameters
    ----------
    omega : array_like
        Frequency [rad/s]; S = 0 for ω ≤ 0.
    hs_m : float
        Significant wave height Hs = 4√m0 [m].
    tp_s : float
        Peak period [s].

    Returns
    -------
    np.ndarray
        One-sided spectral density [m² s/rad].
    """
    omega = np.asarray(omega, dtype=np.float64)
    wp = 2.0 * math.pi / tp_s
    pos = omega > 0.0
    # Evaluate on ω > 0 only: at ω → 0 the exponential underflows to 0 while
    # ω⁻⁵ overflows, and the product is 0.
    w = np.where(pos, omega, 1.0)
    s = 5.0 / 16.0 * hs_m**2 * wp**4 * w**-5.0 * np.exp(-1.25 * (wp / w) ** 4)
    return np.where(pos, s, 0.0)


def _jonswap_peak_factor(nu: np.ndarray, gamma: float) -> np.ndarray:
    """γ^r with σ = 0.07 below and 0.09 above the peak; ``nu = ω/ω_p``."""
    sigma = np.where(nu <= 1.0, 0.07, 0.09)
    return gamma ** np.exp(-0.5 * ((nu - 1.0) / sigma) ** 2)


@functools.lru_cache(maxsize=64)
def _jonswap_normalisation(gamma: float) -> float:
    """Factor A_γ making 4√m0 = Hs exactly for the JONSWAP shape.

    In ν = ω/ω_p the PM density is ``(Hs²/16) · 5ν⁻⁵ exp(−1.25ν⁻⁴)`` (unit
    integral), so A_γ = 1 / ∫ 5ν⁻⁵ exp(−1.25ν⁻⁴) γ^r(ν) dν, by quadrature.
    DNV-RP-C205's closed form 1 − 0.287 ln γ is 0.24 % high at γ = 3.3.
    """
    def shape(nu: float) -> float:
        return float(5.0 * nu**-5 * math.exp(-1.25 * nu**-4)
                     * _jonswap_peak_factor(np.array(nu), gamma))

    # Split at the peak where σ changes; below ν = 0.2 the integrand is < 1e-300.
    lower, _ = integrate.quad(shape, 0.2, 1.0, epsabs=0.0, epsrel=1e-13, limit=200)
    upper, _ = integrate.quad(shape, 1.0, np.inf, epsabs=0.0, epsrel=1e-13, limit=200)
    return 1.0 / (lower + upper)


def jonswap_spectrum(omega: np.ndarray | float, hs_m: float, tp_s: float,
                     gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectrum, normalised so that 4√m0 = Hs exactly.

    ``S(ω) = A_γ S_PM(ω) γ^r``, ``r = exp(−(ω − ω_p)² / (2σ²ω_p²))``,
    σ = 0.07 for ω ≤ ω_p and 0.09 above, with S_PM from
    :func:`pierson_moskowitz_spectrum`.  ``A_γ`` is not the usual
    approximation 1 − 0.287 ln γ but the exact factor from quadrature of the
    shape over (0, ∞), so ∫S dω = Hs²/16 to ~1e-12.

    Parameters
    ----------
    omega : array_like
        Frequency [rad/s]; S = 0 for ω ≤ 0.
    hs_m : float
        Significant wave height Hs = 4√m0 [m].
    tp_s : float
        Peak period [s].
    gamma : float
        Peak enhancement factor [-] (1 gives Pierson–Moskowitz).

    Returns
    -------
    np.ndarray
        One-sided spectral density [m² s/rad].
    """
    if gamma < 1.0:
        raise ValueError("gamma must be >= 1")
    omega = np.asarray(omega, dtype=np.float64)
    nu = omega * tp_s / (2.0 * math.pi)
    return (_jonswap_normalisation(float(gamma)) * pierson_moskowitz_spectrum(omega, hs_m, tp_s)
            * _jonswap_peak_factor(nu, gamma))


def spectrum_function(spectrum: str, hs_m: float, tp_s: float, gamma: float):
    """S(ω) as a one-argument callable, and its canonical kind name."""
    name = spectrum.lower()
    if name == "jonswap":
        return (lambda w: jonswap_spectrum(w, hs_m, tp_s, gamma)), "jonswap"
    if name in ("pm", "pierson_moskowitz", "bretschneider", "ittc"):
        return (lambda w: pierson_moskowitz_spectrum(w, hs_m, tp_s)), "pm"
    raise ValueError(f"unknown spectrum {spectrum!r}; use 'jonswap' or 'pm'")


def energy_share_below(spectrum: str, hs_m: float, tp_s: float, gamma: float, omega_max: float) -> float:
    """Share of the spectrum's m0 (its energy) at frequencies below ``omega_max``.

    A share does not depend on Hs (``S`` scales with Hs²): it is computed once per shape
    and cut, for a unit Hs.
    """
    return _share_below(spectrum, tp_s, gamma, omega_max)


@functools.lru_cache(maxsize=1024)
def _share_below(spectrum: str, tp_s: float, gamma: float, omega_max: float) -> float:
    s_of_w, _ = spectrum_function(spectrum, 1.0, tp_s, gamma)
    below, _ = integrate.quad(lambda w: float(s_of_w(w)), 0.0, omega_max, limit=200)
    total, _ = integrate.quad(lambda w: float(s_of_w(w)), 0.0, np.inf, limit=200)
    return below / total


def spectral_moments(omega: np.ndarray, density: np.ndarray,
                     orders: tuple[int, ...] = (0, 1, 2, 4)) -> tuple[float, ...]:
    """Spectral moments m_n = ∫ ωⁿ S(ω) dω by the trapezoid rule.

    Parameters
    ----------
    omega : np.ndarray
        Increasing frequency grid [rad/s].
    density : np.ndarray
        Spectral density on that grid [m² s/rad].
    orders : tuple of int
        Moment orders n.

    Returns
    -------
    tuple of float
        m_n [m² (rad/s)ⁿ], in the order of ``orders``.
    """
    omega = np.asarray(omega, dtype=np.float64)
    density = np.asarray(density, dtype=np.float64)
    return tuple(float(integrate.trapezoid(omega**n * density, omega)) for n in orders)


def zero_crossing_period(omega: np.ndarray, density: np.ndarray) -> float:
    """Mean zero-crossing period Tz = 2π √(m0/m2) [s] of a tabulated spectrum."""
    m0, m2 = spectral_moments(omega, density, (0, 2))
    return 2.0 * math.pi * math.sqrt(m0 / m2)


def spectrum_statistics(spectrum: str, hs_m: float, tp_s: float, gamma: float = 3.3) -> dict[str, float]:
    """Hs [m] and Tz [s] of the whole spectrum asked for (all frequencies)."""
    s_of_w, _ = spectrum_function(spectrum, hs_m, tp_s, gamma)
    wp = 2.0 * math.pi / tp_s
    m0, _ = integrate.quad(lambda w: float(s_of_w(w)), 0.0, np.inf, limit=200)
    m2, _ = integrate.quad(lambda w: w * w * float(s_of_w(w)), 0.0, 100.0 * wp, limit=400)
    return {"hs_m": 4.0 * math.sqrt(m0), "tz_s": 2.0 * math.pi * math.sqrt(m0 / m2)}


# --------------------------------------------------------------------------
# Default frequency range of an irregular sea
# --------------------------------------------------------------------------
def default_frequency_range(spectrum: str, tp_s: float, gamma: float = 3.3) -> tuple[float, float]:
    """The (ω_min, ω_max) [rad/s] :func:`irregular` uses when none is given."""
    return _range_of(spectrum, 1.0, tp_s, gamma)


@functools.lru_cache(maxsize=256)  # a pure function of four numbers; its quadratures cost ~50 ms
def _range_of(spectrum: str, hs_m: float, tp_s: float, gamma: float) -> tuple[float, float]:
    s_of_w, _ = spectrum_function(spectrum, hs_m, tp_s, gamma)
    return _default_range(s_of_w, 2.0 * math.pi / tp_s)


@functools.lru_cache(maxsize=1024)  # one root of S: ~2 ms, where the whole range's quadratures cost ~50 ms
def _lower_of(spectrum: str, hs_m: float, tp_s: float, gamma: float) -> float:
    """The lower limit of :func:`_range_of` alone (the same number: the same root finding), for a
    sea whose upper limit is given (a run's: :func:`ses_sim.run.irregular_head_sea`)."""
    s_of_w, _ = spectrum_function(spectrum, hs_m, tp_s, gamma)
    return _lower_limit(s_of_w, 2.0 * math.pi / tp_s)


def _lower_limit(s_of_w, wp: float) -> float:
    """Where ``S`` has fallen to SPECTRUM_CUTOFF_FRACTION of S(ω_p) below the peak [rad/s]."""
    target = SPECTRUM_CUTOFF_FRACTION * float(s_of_w(wp))
    return optimize.brentq(lambda w: float(s_of_w(w)) - target, 0.2 * wp, wp, xtol=1e-12 * wp)


def _default_range(s_of_w, wp: float) -> tuple[float, float]:
    """Default (ω_min, ω_max) [rad/s], see SPECTRUM_CUTOFF_FRACTION and M2_TAIL_FRACTION.

    The upper limit is set by m2, not by S/S_p: cutting where S = 1e-3 S(ω_p)
    (≈ 4 ω_p for JONSWAP γ = 3.3) drops ~6 % of m2 and makes Tz 3 % long.
    """
    lo = _lower_limit(s_of_w, wp)

    def m2_above(w: float) -> float:
        return integrate.quad(lambda v: v * v * float(s_of_w(v)), w, np.inf,
                              epsabs=0.0, epsrel=1e-10, limit=200)[0]

    m2 = m2_above(wp) + integrate.quad(lambda v: v * v * float(s_of_w(v)), 0.0, wp,
                                      epsabs=0.0, epsrel=1e-10, limit=200)[0]
    hi = optimize.brentq(lambda w: m2_above(w) - M2_TAIL_FRACTION * m2, wp, 1000.0 * wp,
                         xtol=1e-9 * wp)
    return lo, hi
