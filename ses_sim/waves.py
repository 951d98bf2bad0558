"""Long-crested head-sea waves and the precomputed wave terms of a run.

Conventions (docs/model.md, Conventions and Waves)
------------------------------
* Body frame, x forward, moving with the craft at speed ``U``; origin at the
  longitudinal position of the centre of gravity.  Waves travel towards −x.
* Elevation at a body-fixed point ``x`` [m] and time ``t`` [s]::

      ζ(x, t) = r(t) Σ_j a_j cos(ω_ej t + k_j x + ε_j),   ω_ej = ω_j + k_j U

  i.e. ``ζ = Re{ r(t) Σ_j a_j e^{i(ω_ej t + k_j x + ε_j)} }`` with the
  ``e^{+iωt}`` convention; the phase reference is x = 0.  Deep water gives
  ``k = ω²/g``; a finite depth ``h`` solves ``ω² = g k tanh(k h)``.
* Start-up ramp ``r(t) = ½(1 − cos(π t / T_ramp))`` for ``t < T_ramp`` and 1
  afterwards.

The integrator reads the wave terms from a :class:`WaveTable` on the RK4
half-step grid, made chunk by chunk as the run goes, so its step cost does not
depend on the number of wave components.

The table holds no time derivatives (no ζ̇ at the seals, no d/dt of the
cushion integral).  Those would only serve the volume form of the plenum
equation, ṗ ∝ (Q_in − Q_out − dV/dt); the model's plenum states are air
masses (:mod:`ses_sim.plenum`, README "Plenums"): the adiabatic law gives
the pressure from mass and volume, which needs the cushion volume but not its
rate.  So the rates were dropped: they took a third of the table's memory and,
with 400 components, 35–55 % of its time (nine columns of coefficients no
longer fit the L1 cache).  A caller that needs a rate can difference the table
or sum the components directly.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from scipy import integrate, optimize

from .hydro.encounter import encounter_frequency as _encounter_frequency

G_STANDARD = 9.81
"""Default gravitational acceleration [m/s²]."""

PHASOR_GROUP = 6
"""Columns summed per pass of :func:`_phasor_sums`; a table of more wave terms is
summed in groups of this many (the last group padded with zero coefficients)."""

UNIFORM_GRID_MAX_COMPONENTS = 400
"""Above this many components a non-repeating uniform grid is replaced by
equal-weight bins (see :func:`irregular`)."""

UNIFORM_GRID_MIN_COMPONENTS = 100
"""A uniform grid never uses fewer components than this, so that short runs
still sample the spectrum shape."""

SPECTRUM_CUTOFF_FRACTION = 1e-3
"""Default lower frequency limit: where ``S(ω)`` has fallen to this fraction of
``S(ω_p)`` below the peak (the energy below is < 1e-6 of m0)."""

M2_TAIL_FRACTION = 0.01
"""Default upper frequency limit: the ω⁻⁵ tail above it holds this fraction of
m2, so Tz is within 0.5 % of the full spectrum's."""

_PHASOR_BLOCK = 512
"""Half-steps between exact re-evaluations of the rotating phasors.  After
512 complex multiplications the accumulated rounding is ~1e-13 relative.
Even, so that the two-rows-per-pass loop of :func:`_phasor_sums` restarts on
an even row."""

CHUNK_STEP_MULTIPLE = _PHASOR_BLOCK // 2
"""A chunk of a run's wave table starts at a multiple of this many steps: on a
re-evaluation row, so that the chunks equal one table of the whole run."""


# --------------------------------------------------------------------------
# Components
# --------------------------------------------------------------------------
#: the arrays of a WaveComponents, in its field order
_COMPONENT_ARRAYS = ("omega", "amplitude", "phase", "wavenumber")


# eq=False: a generated __eq__ would compare arrays element-wise and fail in
# a boolean context; identity is what a frozen run input needs.
@dataclass(frozen=True, eq=False)
class WaveComponents:
    """A sum of long-crested head-sea wave components.

    Attributes
    ----------
    omega : np.ndarray
        Absolute (earth-fixed) wave frequencies ω_j [rad/s], shape (n,).
    amplitude : np.ndarray
        Amplitudes a_j [m], shape (n,).
    phase : np.ndarray
        Phases ε_j at x = 0, t = 0 [rad], shape (n,).
    wavenumber : np.ndarray
        Wavenumbers k_j [rad/m], shape (n,).
    kind : str
        ``"calm"``, ``"regular"``, ``"jonswap"``, ``"pm"`` or ``"custom"``.
    parameters : dict
        Generation parameters, for logging (units in the key names).

    The arrays are made read-only so that a shared instance cannot be
    modified behind a run's back.
    """

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    wavenumber: np.ndarray
    kind: str = "custom"
    parameters: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = None
        for name in _COMPONENT_ARRAYS:
            arr = np.array(getattr(self, name), dtype=np.float64, copy=True)
            if arr.ndim != 1:
                raise ValueError(f"WaveComponents.{name} must be 1-D, got shape {arr.shape}")
            if n is not None and arr.size != n:
                raise ValueError("WaveComponents arrays must all have the same length")
            n = arr.size
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_components(self) -> int:
        """Number of components."""
        return int(self.omega.size)


def wavenumber(omega: np.ndarray | float, g: float = G_STANDARD,
               depth_m: float = math.inf) -> np.ndarray:
    """Wavenumber from the linear dispersion relation ``ω² = g k tanh(k h)``.

    Parameters
    ----------
    omega : array_like
        Wave frequency [rad/s], ≥ 0.
    g : float
        Gravitational acceleration [m/s²].
    depth_m : float
        Water depth h [m]; ``inf`` for deep water (``k = ω²/g``).

    Returns
    -------
    np.ndarray
        Wavenumber k [rad/m], same shape as ``omega``.
    """
    omega = np.asarray(omega, dtype=np.float64)
    k_deep = omega**2 / g
    if math.isinf(depth_m):
        return k_deep
    if depth_m <= 0.0:
        raise ValueError("depth_m must be positive")
    # Start from the larger of the deep and shallow water limits: f(k) below is
    # concave increasing in k, so Newton from above converges monotonically.
    k = np.maximum(k_deep, omega / math.sqrt(g * depth_m))
    for _ in range(100):
        th = np.tanh(k * depth_m)
        f = g * k * th - omega**2
        df = g * th + g * k * depth_m * (1.0 - th**2)
        step = np.divide(f, df, out=np.zeros_like(k), where=df > 0.0)
        k = k - step
        if np.all(np.abs(step) <= 1e-15 * np.maximum(k, 1e-300)):
            break
    return k


def _group_velocity(omega: np.ndarray, k: np.ndarray, depth_m: float) -> np.ndarray:
    """Group velocity dω/dk [m/s] of the linear dispersion relation."""
    if math.isinf(depth_m):
        return 0.5 * omega / k
    kh = k * depth_m
    return 0.5 * omega / k * (1.0 + 2.0 * kh / np.sinh(2.0 * kh))


def encounter_frequency(components: WaveComponents, speed_m_s: float) -> np.ndarray:
    """Encounter frequencies ``ω_e = ω + k U`` [rad/s] of the components in head seas."""
    return _encounter_frequency(components.omega, speed_m_s, wavenumber=components.wavenumber)


def sea_record(components: WaveComponents, speed_m_s: float) -> dict[str, str]:
    """The log's record of a sea: kind, generation parameters, speed and every component.

    Values are strings (MCAP metadata); the arrays and the parameters are JSON, whose
    floats round-trip exactly, so :func:`sea_from_record` rebuilds the same sea.
    """
    def plain(v: Any) -> Any:
        return v.tolist() if isinstance(v, (np.generic, np.ndarray)) else v

    return {
        "kind": components.kind,
        "speed_m_s": repr(float(speed_m_s)),
        "n_components": str(components.n_components),
        "parameters": json.dumps({k: plain(v) for k, v in components.parameters.items()}),
        **{name: json.dumps(getattr(components, name).tolist()) for name in _COMPONENT_ARRAYS},
    }


def sea_from_record(record: dict[str, str]) -> WaveComponents | None:
    """The sea of a :func:`sea_record`; None if the record does not hold one."""
    try:
        arrays = {name: np.array(json.loads(record[name]), dtype=float) for name in _COMPONENT_ARRAYS}
        return WaveComponents(**arrays, kind=record["kind"], parameters=json.loads(record.get("parameters", "{}")))
    except (KeyError, ValueError, TypeError):
        return None


def calm() -> WaveComponents:
    """Calm water: no components."""
    empty = np.zeros(0)
    return WaveComponents(empty, empty, empty, empty, kind="calm", parameters={})


def regular(height_m: float, period_s: float, phase_rad: float = 0.0,
            g: float = G_STANDARD, depth_m: float = math.inf) -> WaveComponents:
    """A single regular head wave.

    Parameters
    ----------
    height_m : float
        Crest-to-trough height H [m]; the amplitude is H/2.
    period_s : float
        Absolute (earth-fixed) period [s].
    phase_rad : float
        Phase ε at x = 0, t = 0 [rad]; ε = 0 puts a crest at the CG at t = 0.
    g : float
        Gravitational acceleration [m/s²].
    depth_m : float
        Water depth [m]; ``inf`` for deep water.
    """
    if period_s <= 0.0:
        raise ValueError("period_s must be positive")
    omega = np.array([2.0 * math.pi / period_s])
    return WaveComponents(
        omega=omega,
        amplitude=np.array([0.5 * height_m]),
        phase=np.array([phase_rad]),
        wavenumber=wavenumber(omega, g, depth_m),
        kind="regular",
        parameters={"height_m": height_m, "period_s": period_s, "phase_rad": phase_rad,
                    "g_m_s2": g, "depth_m": depth_m},
    )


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
    """Share of the spectrum's m0 (its energy) at frequencies below ``omega_max``."""
    s_of_w, _ = spectrum_function(spectrum, hs_m, tp_s, gamma)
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


def sea_statistics(components: WaveComponents) -> dict[str, float]:
    """Hs = 4√m0 [m] and Tz = 2π√(m0/m2) [s] of the components as made (absolute frequencies)."""
    m0 = float(np.sum(components.amplitude**2) / 2.0)
    m2 = float(np.sum(components.omega**2 * components.amplitude**2) / 2.0)
    return {"hs_m": 4.0 * math.sqrt(m0), "tz_s": 2.0 * math.pi * math.sqrt(m0 / m2) if m2 > 0 else math.nan}


def spectrum_statistics(spectrum: str, hs_m: float, tp_s: float, gamma: float = 3.3) -> dict[str, float]:
    """Hs [m] and Tz [s] of the whole spectrum asked for (all frequencies)."""
    s_of_w, _ = spectrum_function(spectrum, hs_m, tp_s, gamma)
    wp = 2.0 * math.pi / tp_s
    m0, _ = integrate.quad(lambda w: float(s_of_w(w)), 0.0, np.inf, limit=200)
    m2, _ = integrate.quad(lambda w: w * w * float(s_of_w(w)), 0.0, 100.0 * wp, limit=400)
    return {"hs_m": 4.0 * math.sqrt(m0), "tz_s": 2.0 * math.pi * math.sqrt(m0 / m2)}


# --------------------------------------------------------------------------
# Irregular seas
# --------------------------------------------------------------------------
def default_frequency_range(spectrum: str, tp_s: float, gamma: float = 3.3) -> tuple[float, float]:
    """The (ω_min, ω_max) [rad/s] :func:`irregular` uses when none is given."""
    return _range_of(spectrum, 1.0, tp_s, gamma)


@functools.lru_cache(maxsize=256)  # a pure function of four numbers; its quadratures cost ~50 ms
def _range_of(spectrum: str, hs_m: float, tp_s: float, gamma: float) -> tuple[float, float]:
    s_of_w, _ = spectrum_function(spectrum, hs_m, tp_s, gamma)
    return _default_range(s_of_w, 2.0 * math.pi / tp_s)


def _default_range(s_of_w, wp: float) -> tuple[float, float]:
    """Default (ω_min, ω_max) [rad/s], see SPECTRUM_CUTOFF_FRACTION and M2_TAIL_FRACTION.

    The upper limit is set by m2, not by S/S_p: cutting where S = 1e-3 S(ω_p)
    (≈ 4 ω_p for JONSWAP γ = 3.3) drops ~6 % of m2 and makes Tz 3 % long.
    """
    target = SPECTRUM_CUTOFF_FRACTION * float(s_of_w(wp))
    lo = optimize.brentq(lambda w: float(s_of_w(w)) - target, 0.2 * wp, wp, xtol=1e-12 * wp)

    def m2_above(w: float) -> float:
        return integrate.quad(lambda v: v * v * float(s_of_w(v)), w, np.inf,
                              epsabs=0.0, epsrel=1e-10, limit=200)[0]

    m2 = m2_above(wp) + integrate.quad(lambda v: v * v * float(s_of_w(v)), 0.0, wp,
                                      epsabs=0.0, epsrel=1e-10, limit=200)[0]
    hi = optimize.brentq(lambda w: m2_above(w) - M2_TAIL_FRACTION * m2, wp, 1000.0 * wp,
                         xtol=1e-9 * wp)
    return lo, hi


def irregular(spectrum: str, hs_m: float, tp_s: float, gamma: float = 3.3, seed: int = 0,
              duration_s: float = 10800.0, n_components: int | None = None,
              omega_min: float | None = None, omega_max: float | None = None,
              g: float = G_STANDARD, depth_m: float = math.inf,
              speed_m_s: float = 0.0) -> WaveComponents:
    """Irregular long-crested head sea from a spectrum, reproducible by seed.

    Frequency range, by default: from where ``S`` has fallen to 1e-3 S(ω_p)
    below the peak, up to where the tail above holds 1 % of m2 — about
    [0.60, 9.95] ω_p for JONSWAP γ = 3.3 and [0.58, 11.2] ω_p for PM.  That
    keeps Tz within 0.5 % and m0 within 0.1 % of the full spectrum's.  A
    narrower range such as S ≥ 1e-3 S(ω_p) on both sides (≈ 4 ω_p at the top)
    would lose ~6 % of m2.  Elevation rates seen at speed weigh the tail even
    more (their variance grows like ∫ω_e² S dω, ω_e ≈ ω²U/g), so they depend on
    ``omega_max``: set it explicitly when seal rates matter.

    Sampling (docs/model.md, Waves) — the choice is automatic:

    * **Uniform grid** when it does not repeat within the run, i.e. when the
      encounter-frequency spacing satisfies ``Δω_e ≤ 2π/duration`` with at
      most ``n_components`` (default 400) components.  ``Δω_e = Δω (1 + U/c_g)``
      is largest at ω_max.  Components sit at bin centres, ``a_j = √(2 S(ω_j) Δω)``.
      Without ``n_components`` the grid uses the needed count, but at least 100.
    * **Equal-weight bins** otherwise (long runs, or high speed, would need
      thousands of components and the time table would get expensive).  The
      range is split into ``n`` bins of equal ∫ S(ω) (1 + (ω/ω_p)²) dω, i.e.
      equal shares of m0 + m2/ω_p²; each holds one component at a random
      frequency inside its bin, which makes the frequencies incommensurate,
      so the record never repeats.  ``a_j = √(2 S̄_j Δω_j)`` with S̄_j the
      bin mean, so every bin carries its exact energy and Hs is not
      randomised by where the frequency falls.  Pure equal-energy bins were
      rejected: their few, wide tail bins make the moments depend on the
      seed (400 components, JONSWAP: Tz scatters by 1.7 % and m4 by 90 %
      between seeds; with the m2 weight 0.03 % and 2 %).

    Parameters
    ----------
    spectrum : str
        ``"jonswap"`` or ``"pm"`` (aliases ``"pierson_moskowitz"``,
        ``"bretschneider"``, ``"ittc"``).
    hs_m : float
        Significant wave height [m].
    tp_s : float
        Peak period [s].
    gamma : float
        JONSWAP peak enhancement factor [-]; ignored for PM.
    seed : int
        Seed of ``np.random.default_rng``; the same seed gives a bit-identical
        set of components.
    duration_s : float
        Run length [s] that the record must not repeat within.
    n_components : int, optional
        Number of components; default automatic (see above).
    omega_min, omega_max : float, optional
        Frequency range [rad/s]; default as described above.
    g : float
        Gravitational acceleration [m/s²].
    depth_m : float
        Water depth [m]; ``inf`` for deep water.
    speed_m_s : float
        Craft speed U [m/s] used only for the non-repetition criterion; the
        components themselves are independent of speed.

    Returns
    -------
    WaveComponents
        Components sorted by frequency; ``parameters`` records the method and
        the retained fraction of m0.
    """
    if hs_m < 0.0 or tp_s <= 0.0 or duration_s <= 0.0:
        raise ValueError("need hs_m >= 0, tp_s > 0 and duration_s > 0")
    # The range and bins depend on the spectrum's shape only; a unit Hs stands
    # in for calm (Hs = 0) so that the root finding stays well posed.
    hs_shape = hs_m if hs_m > 0.0 else 1.0
    s_of_w, kind = spectrum_function(spectrum, hs_shape, tp_s, gamma)
    wp = 2.0 * math.pi / tp_s
    lo_default, hi_default = _range_of(spectrum, hs_shape, tp_s, gamma)
    w_lo = lo_default if omega_min is None else float(omega_min)
    w_hi = hi_default if omega_max is None else float(omega_max)
    if not 0.0 < w_lo < w_hi:
        raise ValueError("need 0 < omega_min < omega_max")

    k_hi = float(wavenumber(w_hi, g, depth_m))
    stretch = 1.0 + speed_m_s / float(_group_velocity(np.array(w_hi), np.array(k_hi), depth_m))
    n_needed = math.ceil((w_hi - w_lo) * stretch * duration_s / (2.0 * math.pi))
    if n_components is None:
        n = min(max(n_needed, UNIFORM_GRID_MIN_COMPONENTS), UNIFORM_GRID_MAX_COMPONENTS)
    else:
        n = int(n_components)
        if n < 1:
            raise ValueError("n_components must be >= 1")
    method = "uniform" if n >= n_needed else "equal_weight"

    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * math.pi, n)
    # Cumulative energy on a fine grid: the bins' energies (and the edges of
    # equal-weight bins) come from it.  4000 points per ω_p resolve σ = 0.07.
    n_fine = max(20001, int(4000 * (w_hi - w_lo) / wp))
    w_fine = np.linspace(w_lo, w_hi, n_fine)
    s_fine = s_of_w(w_fine)
    cum = integrate.cumulative_trapezoid(s_fine, w_fine, initial=0.0)
    m0_band = float(cum[-1])

    if method == "uniform":
        dw = (w_hi - w_lo) / n
        omega = w_lo + (np.arange(n) + 0.5) * dw
        amplitude = np.sqrt(2.0 * s_of_w(omega) * dw)
    else:
        cum_weight = integrate.cumulative_trapezoid(s_fine * (1.0 + (w_fine / wp) ** 2), w_fine,
                                                    initial=0.0)
        edges = np.interp(np.linspace(0.0, cum_weight[-1], n + 1), cum_weight, w_fine)
        edges[0], edges[-1] = w_lo, w_hi
        omega = edges[:-1] + rng.uniform(0.0, 1.0, n) * np.diff(edges)
        amplitude = np.sqrt(2.0 * np.diff(np.interp(edges, w_fine, cum)))
    if hs_m == 0.0:
        amplitude = np.zeros(n)

    return WaveComponents(
        omega=omega,
        amplitude=amplitude,
        phase=phase,
        wavenumber=wavenumber(omega, g, depth_m),
        kind=kind,
        parameters={
            "spectrum": kind, "hs_m": hs_m, "tp_s": tp_s,
            "gamma": gamma if kind == "jonswap" else 1.0, "seed": seed,
            "duration_s": duration_s, "method": method, "n_components": n,
            "omega_min_rad_s": w_lo, "omega_max_rad_s": w_hi,
            "speed_for_repeat_m_s": speed_m_s, "g_m_s2": g, "depth_m": depth_m,
            "m0_fraction_in_band": m0_band / (hs_shape / 4.0) ** 2,
        },
    )


# --------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------
def ramp(t_s: np.ndarray | float, ramp_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Start-up ramp r(t) [-] and its derivative ṙ(t) [1/s].

    ``r = ½(1 − cos(π t/T))`` for 0 ≤ t < T, 1 afterwards; T = 0 means no ramp.
    """
    t = np.asarray(t_s, dtype=np.float64)
    if ramp_s <= 0.0:
        return np.ones_like(t), np.zeros_like(t)
    inside = t < ramp_s
    arg = math.pi * np.clip(t, 0.0, ramp_s) / ramp_s
    r = np.where(inside, 0.5 * (1.0 - np.cos(arg)), 1.0)
    rdot = np.where(inside & (t > 0.0), 0.5 * math.pi / ramp_s * np.sin(arg), 0.0)
    return r, rdot


def elevation_grid(components: WaveComponents, x_m: np.ndarray, t_s: np.ndarray, speed_m_s: float,
                   ramp_s: float = 0.0, block: int = 2048) -> np.ndarray:
    """Wave elevation ζ(x, t) [m] on a grid of body-fixed points and times, shape (n_t, n_x).

    ``ζ = r(t) Re Σ_j a_j e^{i(k_j x + ε_j)} e^{iω_ej t}``: the sum over components is
    a matrix product per block of ``block`` times. On a uniform time grid (a log's)
    the time phasors of a block are those of the first block times one factor per
    component, ``e^{iω(t_0 + m h)}``, a complex multiplication instead of a complex
    exponential each; the factor is exact at every block start, so rounding does not
    accumulate. The run's wave table sums the same series by a phasor recurrence
    (:func:`_phasor_sums`), tested against this.

    Parameters
    ----------
    components : the sea.
    x_m : (n_x,) body-frame x [m], forward from the CG.
    t_s : (n_t,) times [s].
    speed_m_s : forward speed U [m/s].
    ramp_s : ramp duration [s]; 0 for none.
    """
    x_m = np.atleast_1d(np.asarray(x_m, dtype=np.float64))
    t_s = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
    out = np.zeros((t_s.size, x_m.size))
    if components.n_components == 0 or t_s.size == 0:
        return out
    spatial = (components.amplitude * np.exp(1j * components.phase))[:, None] * np.exp(
        1j * np.outer(components.wavenumber, x_m))
    omega_e = encounter_frequency(components, speed_m_s)
    steps = np.diff(t_s)
    # Log times are whole nanoseconds: a uniform grid varies by a few ns at most.
    uniform = steps.size > 0 and float(np.ptp(steps)) < 1e-8
    if uniform:
        offsets = np.exp(1j * np.outer(np.arange(block) * float(np.mean(steps)), omega_e))
    for i in range(0, t_s.size, block):
        t = t_s[i : i + block]
        if uniform:
            phasors = offsets[: t.size] * np.exp(1j * omega_e * t[0])
        else:
            phasors = np.exp(1j * np.outer(t, omega_e))
        out[i : i + block] = (phasors @ spatial).real
    return out * ramp(t_s, ramp_s)[0][:, None]


def elevation(components: WaveComponents, x_m: np.ndarray | float, t_s: np.ndarray | float,
              speed_m_s: float, ramp_s: float = 0.0) -> np.ndarray:
    """Wave elevation ζ(x, t) [m] at body-fixed points and times that broadcast together.

    Evaluated by :func:`elevation_grid` on the distinct x and t values, so meant for
    a few points over many times (or a grid), not for a long list of unrelated pairs.

    Returns
    -------
    np.ndarray
        ζ [m], of the broadcast shape of ``x_m`` and ``t_s``.
    """
    x, t = np.broadcast_arrays(np.asarray(x_m, dtype=np.float64), np.asarray(t_s, dtype=np.float64))
    xs, x_index = np.unique(x.ravel(), return_inverse=True)
    ts, t_index = np.unique(t.ravel(), return_inverse=True)
    return elevation_grid(components, xs, ts, speed_m_s, ramp_s)[t_index, x_index].reshape(x.shape)


# --------------------------------------------------------------------------
# Time table for the integrator
# --------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class WaveTable:
    """Wave terms on the integrator's half-step time grid t_i = (2 n₀ + i)·dt/2, i = 0..2N (n₀ the first step).

    Attributes
    ----------
    time : np.ndarray
        t_i [s], shape (2N+1,).
    columns : np.ndarray
        Shape (2N+1, n), float64, C-contiguous, n a multiple of ``PHASOR_GROUP``;
        column j holds wave term j of the list the table was made from (the
        columns past the last term are zero).
    """

    time: np.ndarray
    columns: np.ndarray


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _phasor_sums(omega_e: np.ndarray, amplitude: np.ndarray, phase: np.ndarray,
                 coef_re: np.ndarray, coef_im: np.ndarray, h: float, i_first: int,
                 out: np.ndarray, c0: int) -> None:
    """out[i, c0 + m] = Re Σ_j a_j e^{i(ω_ej t_i + ε_j)} C[m, j], t_i = (i_first + i)·h, m < 6.

    The phasors z_j = a_j e^{i(ω_ej t + ε_j)} advance by complex
    multiplication instead of a cos/sin each; every _PHASOR_BLOCK steps they
    restart from the exact value so rounding cannot accumulate.  Arrays are
    split into real and imaginary parts and only the real part of each sum is
    formed, so the sums over j vectorise.

    Speed: the loop is bound by loads of C, not by arithmetic.  One pass over
    j serves two rows, z(t) and z(t + h) = z(t) e^{iω_e h}, with the six
    column sums of each row in registers, so each C[m, j] is loaded once per
    two rows; the phasor then advances by e^{2iω_e h} in the same pass.
    That is 1.7–1.9× the speed of one row and one column per pass (four rows
    per pass spill registers and are slower).  So the kernel sums six columns;
    :func:`wave_table` calls it once per group of six.
    """
    n_time = out.shape[0]
    n_comp = omega_e.size
    w_re = np.cos(omega_e * h)
    w_im = np.sin(omega_e * h)
    w2_re = np.cos(2.0 * omega_e * h)
    w2_im = np.sin(2.0 * omega_e * h)
    z_re = np.empty(n_comp)
    z_im = np.empty(n_comp)
    c0r, c1r, c2r, c3r, c4r, c5r = coef_re[0], coef_re[1], coef_re[2], coef_re[3], coef_re[4], coef_re[5]
    c0i, c1i, c2i, c3i, c4i, c5i = coef_im[0], coef_im[1], coef_im[2], coef_im[3], coef_im[4], coef_im[5]
    for i0 in range(0, n_time, _PHASOR_BLOCK):
        t0 = (i_first + i0) * h
        for j in range(n_comp):
            arg = omega_e[j] * t0 + phase[j]
            z_re[j] = amplitude[j] * math.cos(arg)
            z_im[j] = amplitude[j] * math.sin(arg)
        i_end = min(i0 + _PHASOR_BLOCK, n_time)
        for i in range(i0, i_end, 2):
            # a*: row i from z; b*: row i + 1 from y = z e^{iω_e h}
            a0 = a1 = a2 = a3 = a4 = a5 = 0.0
            b0 = b1 = b2 = b3 = b4 = b5 = 0.0
            for j in range(n_comp):
                zr = z_re[j]
                zi = z_im[j]
                yr = zr * w_re[j] - zi * w_im[j]
                yi = zr * w_im[j] + zi * w_re[j]
                a0 += zr * c0r[j] - zi * c0i[j]
                b0 += yr * c0r[j] - yi * c0i[j]
                a1 += zr * c1r[j] - zi * c1i[j]
                b1 += yr * c1r[j] - yi * c1i[j]
                a2 += zr * c2r[j] - zi * c2i[j]
                b2 += yr * c2r[j] - yi * c2i[j]
                a3 += zr * c3r[j] - zi * c3i[j]
                b3 += yr * c3r[j] - yi * c3i[j]
                a4 += zr * c4r[j] - zi * c4i[j]
                b4 += yr * c4r[j] - yi * c4i[j]
                a5 += zr * c5r[j] - zi * c5i[j]
                b5 += yr * c5r[j] - yi * c5i[j]
                z_re[j] = zr * w2_re[j] - zi * w2_im[j]
                z_im[j] = zr * w2_im[j] + zi * w2_re[j]
            out[i, c0 + 0] = a0
            out[i, c0 + 1] = a1
            out[i, c0 + 2] = a2
            out[i, c0 + 3] = a3
            out[i, c0 + 4] = a4
            out[i, c0 + 5] = a5
            if i + 1 < i_end:
                out[i + 1, c0 + 0] = b0
                out[i + 1, c0 + 1] = b1
                out[i + 1, c0 + 2] = b2
                out[i + 1, c0 + 3] = b3
                out[i + 1, c0 + 4] = b4
                out[i + 1, c0 + 5] = b5


def column_coefficients(components: WaveComponents, terms, excitation: np.ndarray | None) -> np.ndarray:
    """Complex C[column, j] such that the un-ramped column is Re Σ_j z_j C[column, j].

    ``terms`` are :class:`ses_sim.subsystem.WaveTerm`; the rows are padded with zeros
    to a multiple of ``PHASOR_GROUP``.
    """
    k = components.wavenumber
    n_cols = -(-max(len(terms), 1) // PHASOR_GROUP) * PHASOR_GROUP
    coef = np.zeros((n_cols, components.n_components), dtype=np.complex128)
    for c, term in enumerate(terms):
        if term.kind == "elevation":
            coef[c] = np.exp(1j * k * term.x_m)
        elif term.kind == "area_integral":
            length = term.x_fwd_m - term.x_aft_m
            # ∫_{x_a}^{x_f} e^{ikx} dx = L e^{ik x_mid} sinc(kL/2); np.sinc(u) = sin(πu)/(πu)
            # is finite at k → 0, where the integral tends to L.
            coef[c] = term.beam_m * length * np.exp(1j * k * 0.5 * (term.x_aft_m + term.x_fwd_m)) * np.sinc(
                k * length / (2.0 * math.pi))
        elif term.kind == "excitation":
            if excitation is not None:
                coef[c] = excitation[:, term.dof]
        else:
            raise ValueError(f"wave term {term.name}: unknown kind {term.kind!r}")
    return coef


def wave_table(components: WaveComponents, speed_m_s: float, dt_s: float, n_steps: int,
               terms, excitation: np.ndarray | None, ramp_s: float, first_step: int = 0) -> WaveTable:
    """Precompute the wave terms of a run, or of a chunk of it, on the RK4 half-step grid.

    Parameters
    ----------
    components : WaveComponents
        The sea.
    speed_m_s : float
        Forward speed U [m/s] (constant over the run).
    dt_s : float
        Integrator time step [s]; the table step is dt/2.
    n_steps : int
        Number of integrator steps N; the table has 2N + 1 rows.
    first_step : int
        Step the table starts at (a chunk of a run): rows at ``t = (2 first_step + i) dt/2``.
        A multiple of ``CHUNK_STEP_MULTIPLE``, so that a run's chunks hold the same
        numbers, bit for bit, as one table of the whole run.
    terms : sequence of ses_sim.subsystem.WaveTerm
        The columns: elevations at body-frame x [m], integrals ∬ζ dS over
        rectangles of the water plane [m³], excitation forces by DOF.
    excitation : np.ndarray or None
        Complex per-unit-amplitude heave force [N/m] and pitch moment [N·m/m]
        at each component's wave frequency, shape (n_components, n_dof),
        ``e^{+iωt}``, referenced at x = 0; None gives zero forces.
    ramp_s : float
        Ramp duration [s]; 0 for none.

    Returns
    -------
    WaveTable
        Column j holds ``terms[j]``, multiplied by the ramp. Elevations are
        positive up. There are no rate columns (module docstring).
    """
    if dt_s <= 0.0 or n_steps < 0:
        raise ValueError("need dt_s > 0 and n_steps >= 0")
    if first_step % CHUNK_STEP_MULTIPLE:
        raise ValueError(f"first_step {first_step} is not a multiple of {CHUNK_STEP_MULTIPLE}")
    for term in terms:
        if term.kind == "area_integral" and not (term.x_fwd_m > term.x_aft_m and term.beam_m > 0.0):
            raise ValueError(f"wave term {term.name}: the rectangle needs x_fwd_m > x_aft_m and beam_m > 0")
    if excitation is not None:
        excitation = np.asarray(excitation, dtype=np.complex128)
        if excitation.ndim != 2 or excitation.shape[0] != components.n_components:
            raise ValueError(f"excitation must have shape ({components.n_components}, n_dof), "
                             f"got {excitation.shape}")

    h = 0.5 * dt_s
    n_time = 2 * n_steps + 1
    time = np.arange(2 * first_step, 2 * first_step + n_time) * h
    coef = column_coefficients(components, terms, excitation)
    columns = np.zeros((n_time, coef.shape[0]))
    if components.n_components:
        omega_e = encounter_frequency(components, speed_m_s)
        for c0 in range(0, coef.shape[0], PHASOR_GROUP):
            group = coef[c0 : c0 + PHASOR_GROUP]
            _phasor_sums(omega_e, components.amplitude, components.phase, np.ascontiguousarray(group.real),
                         np.ascontiguousarray(group.imag), h, 2 * first_step, columns, c0)
    if ramp_s > 0.0:
        # Only the rows inside the ramp (t < T_ramp, where r < 1) change.
        n_ramp = int(np.searchsorted(time, ramp_s))
        columns[:n_ramp] *= ramp(time[:n_ramp], ramp_s)[0][:, None]
    return WaveTable(time=time, columns=columns)
