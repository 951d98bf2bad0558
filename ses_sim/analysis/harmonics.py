"""Harmonic analysis of a settled periodic response: least squares over whole encounter periods."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HarmonicFit:
    """``x(t) ≈ mean + drift (t − t_mid) + Re Σ_n harmonics[n−1] e^{i n ω t}`` over a window.

    Attributes
    ----------
    mean : the constant part (at the window's middle, ``t_mid``).
    drift : the linear trend [units/s] (zero if not fitted).
    harmonics : complex amplitudes of harmonics 1..N, phase at t = 0 (``e^{+iωt}``).
    residual_rms : RMS of what the fit leaves.
    peak_to_peak : max − min of the signal over the window.
    """

    mean: float
    drift: float
    harmonics: np.ndarray
    residual_rms: float
    peak_to_peak: float

    @property
    def first(self) -> complex:
        """The first-harmonic complex amplitude."""
        return complex(self.harmonics[0])

    @property
    def higher_share(self) -> float:
        """√Σ_{n≥2}|c_n|² / |c_1|: the higher harmonics against the first (0 for a pure sinusoid)."""
        first = abs(self.harmonics[0])
        higher = float(np.sqrt(np.sum(np.abs(self.harmonics[1:]) ** 2)))
        return higher / first if first > 0.0 else (0.0 if higher == 0.0 else np.inf)


def harmonic_fit(t_s: np.ndarray, x: np.ndarray, omega: float, n_harmonics: int = 3,
                 drift: bool = True) -> HarmonicFit:
    """Least-squares fit of a constant, a linear drift and ``n_harmonics`` harmonics of ``omega``.

    Parameters
    ----------
    t_s : sample times [s] (any spacing; best over a whole number of periods).
    x : samples.
    omega : fundamental (encounter) frequency [rad/s].
    n_harmonics : harmonics fitted, 1 the fundamental alone.
    drift : fit a linear trend too (a response still settling leaves less in the harmonics).
    """
    return harmonic_fits(t_s, np.asarray(x, dtype=float)[:, None], omega, n_harmonics, drift)[0]


def harmonic_fits(t_s: np.ndarray, x: np.ndarray, omega: float, n_harmonics: int = 3,
                  drift: bool = True) -> list[HarmonicFit]:
    """:func:`harmonic_fit` of each column of ``x`` (shape (n_samples, n_signals)), in one solve."""
    t = np.asarray(t_s, dtype=float)
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or t.size != x.shape[0] or t.size < 2 * n_harmonics + 2:
        raise ValueError(f"harmonic_fit: {t.size} samples are too few for {n_harmonics} harmonics, or the "
                         "signals do not match the times")
    t_mid = 0.5 * (t[0] + t[-1])
    columns = [np.ones_like(t)]
    if drift:
        columns.append(t - t_mid)
    for n in range(1, n_harmonics + 1):
        columns += [np.cos(n * omega * t), np.sin(n * omega * t)]
    design = np.column_stack(columns)
    coef, *_ = np.linalg.lstsq(design, x, rcond=None)
    k = 2 if drift else 1
    residual = x - design @ coef
    rms = np.sqrt(np.mean(residual**2, axis=0))
    ptp = np.ptp(x, axis=0)
    # a cos + b sin = Re[(a − i b) e^{iωt}]
    harmonics = coef[k::2] - 1j * coef[k + 1::2]
    return [HarmonicFit(mean=float(coef[0, j]), drift=float(coef[1, j]) if drift else 0.0,
                        harmonics=harmonics[:, j], residual_rms=float(rms[j]), peak_to_peak=float(ptp[j]))
            for j in range(x.shape[1])]


def whole_periods(t_s: np.ndarray, omega: float, t_end_s: float, n_periods: int) -> slice:
    """The samples of the ``n_periods`` encounter periods that end at ``t_end_s``."""
    t = np.asarray(t_s)
    start = t_end_s - n_periods * 2.0 * np.pi / omega
    return slice(int(np.searchsorted(t, start - 1e-9)), int(np.searchsorted(t, t_end_s - 1e-9)))
