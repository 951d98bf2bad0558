"""ISO 2631-1:1997 frequency weightings and dose values for whole-body vibration and motion sickness.

The weightings are the analog transfer functions of ISO 2631-1:1997 Annex A (the same parameters
as ISO 8041), a product of stages in the Laplace variable ``s = j 2π f``:

- band limiting, 2nd-order Butterworth (``Q1 = Q2 = 1/√2``):
  high-pass ``H_h = 1 / (1 + √2 ω1/s + (ω1/s)²)``, low-pass ``H_l = 1 / (1 + √2 s/ω2 + (s/ω2)²)``;
- acceleration–velocity transition ``H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + (s/ω4)²)``;
- upward step ``H_s = (1 + s/(Q5 ω5) + (s/ω5)²) / (1 + s/(Q6 ω6) + (s/ω6)²) · (ω5/ω6)²``;
- gain ``K``;

with ``ωi = 2π fi``. An infinite ``f3`` makes the numerator of ``H_t`` 1; infinite ``f5 = f6``
leaves out ``H_s``. The input is acceleration [m/s²], and so is the weighted output.

Weightings here: ``"k"`` (W_k, vertical, seated/standing/recumbent, health and comfort),
``"d"`` (W_d, horizontal) and ``"f"`` (W_f, vertical, motion sickness).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.signal as sig

logger = logging.getLogger(__name__)

_Q_BUTTERWORTH = 1.0 / math.sqrt(2.0)
#: the band-limiting low-pass is left out of the digital filter when ``f2 >= _LOW_PASS_LIMIT * fs``
_LOW_PASS_LIMIT = 0.45
#: corner frequencies are pre-warped as for at most ``_PREWARP_CAP * fs`` (see :func:`weighting_sos`)
_PREWARP_CAP = 0.1


@dataclass(frozen=True)
class Weighting:
    """The parameters of one weighting (ISO 2631-1:1997 Table A.2; ISO 8041 gives the same).

    Attributes
    ----------
    f1, f2 : band-limiting high-pass and low-pass corner frequencies [Hz].
    f3, f4, q4 : acceleration–velocity transition: zero [Hz], pole [Hz] and its quality factor.
        ``f3 = inf`` means no zero.
    f5, q5, f6, q6 : upward step: zeros [Hz] and their Q, poles [Hz] and their Q.
        ``f5 = f6 = inf`` means no step.
    gain : the gain K [-].
    description : what the weighting is for.
    """

    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float
    q5: float
    f6: float
    q6: float
    gain: float
    description: str


WEIGHTINGS: dict[str, Weighting] = {
    "k": Weighting(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91,
                   gain=1.0, description="W_k: vertical (z), health, comfort and perception"),
    "d": Weighting(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63, f5=math.inf, q5=1.0, f6=math.inf, q6=1.0,
                   gain=1.0, description="W_d: horizontal (x, y), health, comfort and perception"),
    "f": Weighting(f1=0.08, f2=0.63, f3=math.inf, f4=0.25, q4=0.86, f5=0.0625, q5=0.80, f6=0.10, q6=0.80,
                   gain=1.0, description="W_f: vertical (z), motion sickness"),
}


def weighting(name: str) -> Weighting:
    """The parameters of weighting ``name``: ``"k"``, ``"d"`` or ``"f"`` (``"Wk"``, ``"W_k"`` also)."""
    key = name.strip().lower().removeprefix("w").removeprefix("_")
    if key not in WEIGHTINGS:
        raise ValueError(f"unknown ISO 2631-1 weighting {name!r}: known are {sorted(WEIGHTINGS)}")
    return WEIGHTINGS[key]


def keeps_low_pass(name: str, fs_hz: float) -> bool:
    """Whether the digital filter at ``fs_hz`` [Hz] keeps the band-limiting low-pass ``f2``.

    It is left out when ``f2 >= 0.45 fs``: W_k's and W_d's ``f2 = 100 Hz`` at sample rates up to
    222 Hz. Below ``fs/10`` that low-pass changes the response by less than 0.01 %.
    """
    _check_fs(fs_hz)
    return weighting(name).f2 < _LOW_PASS_LIMIT * fs_hz


def _quadratic(f_hz: float, q: float) -> np.ndarray:
    """``1 + s/(q ω) + (s/ω)²`` as coefficients in ``s`` (highest power first); 1 for an infinite ``f``."""
    if math.isinf(f_hz):
        return np.array([1.0])
    w = 2.0 * math.pi * f_hz
    return np.array([1.0 / w**2, 1.0 / (q * w), 1.0])


def _linear(f_hz: float) -> np.ndarray:
    """``1 + s/ω`` as coefficients in ``s``; 1 for an infinite ``f``."""
    if math.isinf(f_hz):
        return np.array([1.0])
    return np.array([1.0 / (2.0 * math.pi * f_hz), 1.0])


def _stages(w: Weighting, low_pass: bool, warp=lambda f: f) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The stages ``(label, num, den)`` in ``s``, each corner frequency passed through ``warp``.

    Each factor is written with unit value at ``s = 0`` (the high-pass: unit value at ``s → ∞``),
    so moving a corner does not change those gains; the step's low-frequency gain ``(f5/f6)²``
    uses the unwarped corners.
    """
    f1 = warp(w.f1)
    stages = [("high-pass", np.array([1.0 / (2.0 * math.pi * f1) ** 2, 0.0, 0.0]),
               _quadratic(f1, _Q_BUTTERWORTH))]
    if low_pass:
        stages.append(("low-pass", np.array([1.0]), _quadratic(warp(w.f2), _Q_BUTTERWORTH)))
    stages.append(("a-v transition", _linear(warp(w.f3)), _quadratic(warp(w.f4), w.q4)))
    if not math.isinf(w.f5):
        stages.append(("upward step", _quadratic(warp(w.f5), w.q5) * (w.f5 / w.f6) ** 2,
                       _quadratic(warp(w.f6), w.q6)))
    return stages


def weighting_stages(name: str, fs_hz: float | None = None) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The analog stages of weighting ``name`` as ``(label, num, den)``, polynomials in ``s`` [rad/s].

    Parameters
    ----------
    name : ``"k"``, ``"d"`` or ``"f"``.
    fs_hz : sample rate [Hz]: if given, the stages the digital filter at that rate realises
        (the low-pass is dropped where :func:`keeps_low_pass` says so); ``None``: all stages.

    Returns
    -------
    ``[(label, num, den), ...]`` with labels ``"high-pass"``, ``"low-pass"``, ``"a-v transition"``
    and ``"upward step"`` (where present); ``num``/``den`` highest power first. The weighting is the
    gain times the product of the stages.
    """
    w = weighting(name)
    return _stages(w, low_pass=True if fs_hz is None else keeps_low_pass(name, fs_hz))


def weighting_response(name: str, f_hz, fs_hz: float | None = None) -> np.ndarray:
    """The complex analog response ``W(j 2π f)`` [-] (acceleration in, weighted acceleration out).

    Parameters
    ----------
    name : ``"k"``, ``"d"`` or ``"f"``.
    f_hz : frequencies [Hz] (any shape).
    fs_hz : if given, the analog response of the stages kept at that sample rate
        (see :func:`weighting_stages`); ``None``: the full weighting of the standard.
    """
    s = 2j * math.pi * np.asarray(f_hz, dtype=float)
    h = np.full(s.shape, weighting(name).gain, dtype=complex)
    for _, num, den in weighting_stages(name, fs_hz):
        h = h * np.polyval(num, s) / np.polyval(den, s)
    return h


def _check_fs(fs_hz: float) -> None:
    if not (np.isfinite(fs_hz) and fs_hz > 0.0):
        raise ValueError(f"sample rate must be positive and finite, got {fs_hz!r}")


def weighting_sos(name: str, fs_hz: float) -> np.ndarray:
    """The digital weighting filter at ``fs_hz`` [Hz] as second-order sections (for ``sosfilt``).

    The analog stages are mapped by the bilinear transform (``scipy.signal.bilinear_zpk``) with
    each corner frequency ``fi`` pre-warped, ``fi · tan(π fp/fs) / (π fp/fs)``, at
    ``fp = min(fi, fs/10)``: the digital corners fall on the analog ones up to ``fs/10``, and the
    corners above (W_k's 12.5 Hz transition at low rates, even above Nyquist) are scaled as for
    ``fs/10``, the top of the band the filter is meant for. The band-limiting low-pass is left out
    when ``f2 >= 0.45 fs`` (:func:`keeps_low_pass`): at the 20–200 Hz of ship-motion records that
    is W_k's and W_d's 100 Hz, far above the motions of interest (< 20 Hz).

    Accuracy against :func:`weighting_response` ``(name, f, fs_hz)``: the bilinear transform warps
    frequency by ``tan(π f/fs)/(π f/fs)`` (3.4 % at ``fs/10``), so the magnitude is within 1 % for
    ``f <= fs/20`` and within 3.5 % (0.3 dB) up to ``fs/10`` for W_k and W_d. W_f's steep skirt
    (``f > 1 Hz``, below 1/40 of its peak) is off by up to 13 % of its own value at ``fs/10``, but
    by less than 0.1 % of W_f's peak (``fs >= 16 Hz``); where W_f is at least 1/10 of its peak it
    is within 1 %. ISO 8041 allows instruments far more (about ±1 dB).

    Parameters
    ----------
    name : ``"k"``, ``"d"`` or ``"f"``.
    fs_hz : sample rate [Hz].

    Returns
    -------
    ``(n_sections, 6)`` array of second-order sections.
    """
    _check_fs(fs_hz)
    w = weighting(name)
    low_pass = keeps_low_pass(name, fs_hz)
    if not low_pass:
        logger.debug("W_%s at %g Hz: band-limiting low-pass f2 = %g Hz >= 0.45 fs left out", name, fs_hz, w.f2)

    def warp(f: float) -> float:
        if math.isinf(f):
            return f
        x = math.pi * min(f, _PREWARP_CAP * fs_hz) / fs_hz
        return f * math.tan(x) / x

    zeros, poles, gain = [], [], w.gain
    for _, num, den in _stages(w, low_pass, warp):
        z, p, k = sig.tf2zpk(num, den)
        zeros.extend(z)
        poles.extend(p)
        gain *= k
    zd, pd, kd = sig.bilinear_zpk(np.array(zeros), np.array(poles), gain, fs_hz)
    return sig.zpk2sos(zd, pd, kd)


def weighted(acc, fs_hz: float, name: str, axis: int = -1) -> np.ndarray:
    """The frequency-weighted acceleration [m/s²] of the record ``acc`` [m/s²] sampled at ``fs_hz``.

    The filter (:func:`weighting_sos`) starts at rest at the first sample, so the first few time
    constants of its slowest poles (W_k, W_d: 0.56 s; W_f: 2.8 s, both from the high-pass ``f1``)
    carry a start-up transient.

    Parameters
    ----------
    acc : acceleration samples [m/s²], evenly spaced in time.
    fs_hz : sample rate [Hz].
    name : ``"k"``, ``"d"`` or ``"f"``.
    axis : the time axis of ``acc``.
    """
    return sig.sosfilt(weighting_sos(name, fs_hz), np.asarray(acc, dtype=float), axis=axis)


def weighted_rms(acc, fs_hz: float, name: str = "k") -> float:
    """The weighted r.m.s. acceleration ``a_w = sqrt(mean(a_w(t)²))`` [m/s²] of a 1-D record."""
    aw = weighted(acc, fs_hz, name)
    return float(np.sqrt(np.mean(aw**2)))


def msdv(acc, fs_hz: float) -> float:
    """The motion sickness dose value ``MSDV = sqrt(∫ a_wf(t)² dt)`` [m/s^1.5] (ISO 2631-1, 9.2).

    ``a_wf`` is the record ``acc`` [m/s²] (vertical, 1-D, sampled at ``fs_hz`` [Hz]) weighted with
    W_f; the integral runs over the whole record (rectangle rule, ``dt = 1/fs``).
    """
    aw = weighted(acc, fs_hz, "f")
    return float(np.sqrt(np.sum(aw**2) / fs_hz))


def vdv(acc, fs_hz: float, name: str = "k") -> float:
    """The vibration dose value ``VDV = (∫ a_w(t)⁴ dt)^(1/4)`` [m/s^1.75] (ISO 2631-1, 6.3.2).

    ``a_w`` is the record ``acc`` [m/s²] (1-D, sampled at ``fs_hz`` [Hz]) weighted with ``name``
    (W_k for vertical vibration); the integral runs over the whole record (``dt = 1/fs``).
    """
    aw = weighted(acc, fs_hz, name)
    return float((np.sum(aw**4) / fs_hz) ** 0.25)
