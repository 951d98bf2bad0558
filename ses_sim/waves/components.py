"""Wave components: the sea a run is given, and the seas that make one.

:class:`WaveComponents` holds the frequencies, amplitudes, phases and
wavenumbers of a sum of long-crested head-sea components (the dispersion
relation ``ω² = g k tanh(k h)`` gives the wavenumbers, :func:`wavenumber`).
:func:`calm`, :func:`regular` and :func:`irregular` (sampled from a spectrum of
:mod:`ses_sim.waves.spectra`) make one; :func:`sea_record` and
:func:`sea_from_record` write it to a log and read it back.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import integrate

from ..hydro.encounter import encounter_frequency as _encounter_frequency
from .spectra import _lower_of, _range_of, spectrum_function

G_STANDARD = 9.81
"""Default gravitational acceleration [m/s²]."""

UNIFORM_GRID_MAX_COMPONENTS = 400
"""Above this many components a non-repeating uniform grid is replaced by
equal-weight bins (see :func:`irregular`)."""

UNIFORM_GRID_MIN_COMPONENTS = 100
"""A uniform grid never uses fewer components than this, so that short runs
still sample the spectrum shape."""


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


def sea_statistics(components: WaveComponents) -> dict[str, float]:
    """Hs = 4√m0 [m], Tz = 2π√(m0/m2) [s] and Tp [s] of the components as made (absolute frequencies).

    Tp is the period of the largest spectral density ``a²/(2Δω)``, each component standing
    for the band between the midpoints to its neighbours.
    """
    a, w = components.amplitude, components.omega
    m0 = float(np.sum(a**2) / 2.0)
    m2 = float(np.sum(w**2 * a**2) / 2.0)
    tp = 2.0 * math.pi / float(w[0]) if w.size == 1 else math.nan
    if w.size >= 2:
        order = np.argsort(w)
        ws = w[order]
        edges = np.concatenate(([1.5 * ws[0] - 0.5 * ws[1]], 0.5 * (ws[1:] + ws[:-1]), [1.5 * ws[-1] - 0.5 * ws[-2]]))
        density = a[order] ** 2 / (2.0 * np.diff(edges))
        tp = 2.0 * math.pi / float(ws[np.argmax(density)])
    return {"hs_m": 4.0 * math.sqrt(m0), "tz_s": 2.0 * math.pi * math.sqrt(m0 / m2) if m2 > 0 else math.nan,
            "tp_s": tp}


# --------------------------------------------------------------------------
# Irregular seas
# --------------------------------------------------------------------------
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
    # the upper default costs its quadratures of m2: only when no upper limit is given
    w_lo = _lower_of(spectrum, hs_shape, tp_s, gamma) if omega_min is None else float(omega_min)
    w_hi = _range_of(spectrum, hs_shape, tp_s, gamma)[1] if omega_max is None else float(omega_max)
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
