"""Irregular-sea statistics of a run: spectra with confidence bands, levels, periods, ride quality.

Spectra are one-sided in the encounter frequency, ``S(ω_e)`` [units²/(rad/s)], so that
``∫ S dω_e`` is the variance. The linear prediction is ``|RAO(ω)|² S_ζ(ω) / (dω_e/dω)``
with ``dω_e/dω = 1 + 2ωU/g`` (head seas, deep water): the wave spectrum carried over
to the encounter frequency (docs/model.md, Statistics).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import xarray as xr
from scipy import signal, stats

from ..acss_config import AcssVessel
from ..config import Vessel
from ..errors import ConfigError
from ..waves import WaveComponents, spectrum_function
from ..hydro.complex_values import merge_complex

LOG = logging.getLogger(__name__)

#: the channels a statistics report covers by default (those present in the run)
DEFAULT_CHANNELS = ("wave_cg", "heave", "pitch", "p_cushion", "p_bag", "acc_bow", "acc_cg", "acc_stern")


def barge_channels(vessel: AcssVessel) -> tuple[str, ...]:
    """:data:`DEFAULT_CHANNELS` of a barge: the wave at its origin, heave, pitch and each cushion's pressure."""
    return ("wave_origin", "heave", "pitch", *(f"p_{c}" for c in vessel.structure().cushion_names))


def barge_stations(vessel: AcssVessel) -> dict[str, float]:
    """A barge's bow, middle and stern [m from its origin], where a ship logs its accelerations."""
    half = 0.5 * vessel.barge.length_m
    return {"bow": half, "middle": 0.0, "stern": -half}


def station_acceleration(traces: xr.Dataset, x_m: float) -> np.ndarray:
    """Vertical acceleration [m/s²] at body station ``x_m`` (forward +): ``η̈3 − x η̈5`` (pitch bow down)."""
    return traces.heave_acceleration.values - x_m * traces.pitch_acceleration.values


def after(traces: xr.Dataset, after_s: float) -> xr.Dataset:
    """The part of the record from ``after_s`` on (the ramp and the start-up left out)."""
    return traces.sel(time=slice(after_s, None))


def zero_crossing_period(t_s: np.ndarray, x: np.ndarray) -> float:
    """Mean zero up-crossing period [s] of ``x`` about its mean (NaN with fewer than two crossings)."""
    d = x - x.mean()
    up = np.flatnonzero((d[:-1] < 0.0) & (d[1:] >= 0.0))
    if up.size < 2:
        return math.nan
    # the crossing times by linear interpolation between the samples
    tc = t_s[up] - d[up] * (t_s[up + 1] - t_s[up]) / (d[up + 1] - d[up])
    return float((tc[-1] - tc[0]) / (up.size - 1))


def levels(t_s: np.ndarray, x: np.ndarray) -> dict[str, float]:
    """Mean, RMS about the mean (σ), significant double amplitude 4σ, largest excursion max |x − mean|, Tz."""
    sigma = float(np.std(x))
    return {"mean": float(np.mean(x)), "rms": sigma, "significant": 4.0 * sigma,
            "max_excursion": float(np.max(np.abs(x - np.mean(x)))), "tz_s": zero_crossing_period(t_s, x)}


def welch_degrees_of_freedom(n_segments: int) -> float:
    """Equivalent degrees of freedom of a Welch estimate, Hann window, 50 % overlap.

    ``ν = 36 K² / (19 K − 1)`` for K segments (Percival & Walden 1993, eq. 292b).
    """
    k = float(n_segments)
    return 36.0 * k * k / (19.0 * k - 1.0)


def welch_spectrum(x: np.ndarray, fs_hz: float, segment_s: float,
                   confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """One-sided Welch spectrum in rad/s with its χ² confidence band.

    Returns ``(omega [rad/s], S [units²/(rad/s)], lower, upper, ν)``.
    """
    nperseg = min(int(round(segment_s * fs_hz)), x.size)
    f, p = signal.welch(x, fs=fs_hz, window="hann", nperseg=nperseg, noverlap=nperseg // 2, detrend="constant")
    n_segments = max(1, (x.size - nperseg) // (nperseg - nperseg // 2) + 1)
    nu = welch_degrees_of_freedom(n_segments)
    alpha = 1.0 - confidence
    lower = nu * p / stats.chi2.ppf(1.0 - alpha / 2.0, nu)
    upper = nu * p / stats.chi2.ppf(alpha / 2.0, nu)
    to_rad = 1.0 / (2.0 * math.pi)
    return 2.0 * math.pi * f, p * to_rad, lower * to_rad, upper * to_rad, nu


def wave_spectrum_at_encounter(sea: WaveComponents, speed_m_s: float, omega_e: np.ndarray,
                               g: float) -> tuple[np.ndarray, np.ndarray]:
    """The sea's spectrum carried to the encounter frequency: ``(ω, S_ζ(ω)/(dω_e/dω))``.

    ``S_ζ`` is the spectrum the sea was made from, zero outside the band it was cut to.
    """
    from .rao import wave_frequency_of

    p = sea.parameters
    s_of_w, _ = spectrum_function(p["spectrum"], p["hs_m"], p["tp_s"], p.get("gamma", 3.3))
    omega = wave_frequency_of(omega_e, speed_m_s, g)
    inside = (omega >= p.get("omega_min_rad_s", 0.0)) & (omega <= p.get("omega_max_rad_s", np.inf))
    density = np.where(inside, s_of_w(np.maximum(omega, 1e-9)), 0.0) / (1.0 + 2.0 * omega * speed_m_s / g)
    return omega, density


def statistics_of(traces: xr.Dataset, vessel: Vessel | AcssVessel, sea: WaveComponents, after_s: float,
                  stations_m: dict[str, float] | None = None, channels=DEFAULT_CHANNELS,
                  segment_s: float | None = None, confidence: float = 0.95, linear: bool = True) -> xr.Dataset:
    """Levels, spectra and ride quality of an irregular-sea run.

    Parameters
    ----------
    traces : the run's channels (:func:`ses_sim.mcap_log.read_log` or ``RunResult.traces``).
    vessel, sea : the case (the log's records, :func:`ses_sim.run.case_from_log`).
    after_s : start of the analysed record [s] (leave out the ramp).
    stations_m : extra stations ``{name: x [m]}`` whose vertical accelerations are analysed.
    channels : channels analysed (those the run has).
    segment_s : Welch segment length [s]; default an eighth of the record, at most 200 s.
    confidence : level of the spectra's confidence band.
    linear : add the linear model's prediction ``|RAO|² S`` where the BEM data reach.

    Returns
    -------
    xarray.Dataset
        Dims ``channel`` and ``omega_e``: ``spectrum``, ``spectrum_lower``, ``spectrum_upper``
        [units²/(rad/s)], ``linear_spectrum`` (NaN where the linear model is not
        available); per channel ``mean``, ``rms``, ``significant`` (4σ), ``max_excursion``,
        ``tz_s`` and, for accelerations, the ISO 2631-1 values ``iso_wk_rms``
        [m/s²], ``msdv`` [m/s^1.5] and ``vdv`` [m/s^1.75].
    """
    from . import iso2631

    rec = after(traces, after_s)
    t = rec.time.values
    if t.size < 16:
        raise ConfigError(f"--after {after_s:g}: the record after it holds {t.size} samples, too few for "
                          "statistics: start earlier or run longer")
    fs = 1.0 / float(np.median(np.diff(t)))
    series = {name: rec[name].values for name in channels if name in rec}
    for name, x in (stations_m or {}).items():
        series[name] = station_acceleration(rec, x)
    duration = t[-1] - t[0]
    segment = segment_s if segment_s is not None else min(duration / 8.0, 200.0)
    names = list(series)
    spectra = [welch_spectrum(series[n], fs, segment, confidence) for n in names]
    omega_e = spectra[0][0]
    data = {key: (("channel", "omega_e"), np.array([s[i] for s in spectra]))
            for i, key in ((1, "spectrum"), (2, "spectrum_lower"), (3, "spectrum_upper"))}
    level = {n: levels(t, series[n]) for n in names}
    for key in ("mean", "rms", "significant", "max_excursion", "tz_s"):
        data[key] = ("channel", np.array([level[n][key] for n in names]))
    accelerations = [n for n in names if n.startswith("acc") or n in (stations_m or {})]
    iso = {key: np.full(len(names), np.nan) for key in ("iso_wk_rms", "msdv", "vdv")}
    for i, n in enumerate(names):
        if n in accelerations:
            iso["iso_wk_rms"][i] = iso2631.weighted_rms(series[n], fs, "k")
            iso["msdv"][i] = iso2631.msdv(series[n], fs)
            iso["vdv"][i] = iso2631.vdv(series[n], fs)
    for key, values in iso.items():
        data[key] = ("channel", values)
    nperseg = min(int(round(segment * fs)), t.size)
    data["linear_spectrum"] = (("channel", "omega_e"),
                               _linear_spectra(vessel, sea, omega_e, names, stations_m, nperseg, fs)
                               if linear else np.full((len(names), omega_e.size), np.nan))
    ds = xr.Dataset(data, coords={"channel": names, "omega_e": ("omega_e", omega_e, {"units": "rad/s"})})
    speed_kn = 0.0 if isinstance(vessel, AcssVessel) else float(vessel.operation.speed_kn)
    ds.attrs.update(vessel=vessel.name, speed_kn=speed_kn, record_s=float(duration),
                    segment_s=float(segment), confidence=confidence,
                    degrees_of_freedom=float(spectra[0][4]), sample_rate_hz=fs)
    units = {n: rec[n].attrs.get("units", "") for n in names if n in rec}
    units.update({n: "m/s^2" for n in (stations_m or {})})
    ds["spectrum"].attrs["units_by_channel"] = repr(units)
    return ds


def welch_window_kernel(nperseg: int, fs_hz: float, d_omega: float) -> tuple[np.ndarray, np.ndarray]:
    """The spectral window of a Hann-windowed segment: the weights a Welch estimate averages with.

    Returns ``(Δω [rad/s], weight [1/(rad/s)])`` on a grid of spacing ``d_omega``, of unit
    area, so that the expected Welch estimate of ``S`` is ``∫ weight(ω − ω') S(ω') dω'``.
    """
    window = signal.get_window("hann", nperseg)
    n_fft = int(2 ** math.ceil(math.log2(max(8 * nperseg, 2 * math.pi * fs_hz / d_omega))))
    kernel = np.abs(np.fft.fft(window, n_fft)) ** 2
    shift = np.fft.fftshift(np.fft.fftfreq(n_fft, 1.0 / fs_hz)) * 2.0 * math.pi
    kernel = np.fft.fftshift(kernel)
    # the main lobe and the first side lobes carry all but ~1e-5 of the weight
    keep = np.abs(shift) <= 8 * 2.0 * math.pi * fs_hz / nperseg
    half = int(shift[keep].max() // d_omega)
    grid = d_omega * np.arange(-half, half + 1)  # zero lag at the centre, as the convolution assumes
    weight = np.interp(grid, shift[keep], kernel[keep])
    return grid, weight / (weight.sum() * d_omega)


def _linear_model(vessel: Vessel | AcssVessel):
    """The linear model's frequency range [rad/s] and its RAOs at wave frequencies (complex merged):
    a ship's hull data, or a barge's coupled data."""
    if isinstance(vessel, AcssVessel):
        from ..acss import acss_linear_rao, cached_acss_model, read_acss_data
        from .rao import RaoOptions

        data, sha256 = read_acss_data(vessel)
        model = cached_acss_model(vessel, data, sha256, RaoOptions().dt_s)  # the RAO set's, if it ran here
        return (float(data.omega.min()), float(data.omega.max()),
                lambda omega: merge_complex(acss_linear_rao(model, omega)))
    from ..hull import read_hull_data
    from .linear import linear_rao

    if vessel.hydro.enabled:
        bem = read_hull_data(vessel)[0].omega.values
        lo, top = float(bem.min()), float(bem.max())
    else:
        lo, top = 1e-3, math.inf
    return lo, top, lambda omega: merge_complex(linear_rao(vessel, omega))


def _linear_spectra(vessel: Vessel | AcssVessel, sea: WaveComponents, omega_e: np.ndarray, names, stations_m,
                    nperseg: int, fs_hz: float) -> np.ndarray:
    """The expected Welch estimate of ``|RAO|² S_ζ/(dω_e/dω)`` per channel.

    The prediction is made on a grid eight times finer than the Welch frequencies and
    averaged with the Welch estimate's own spectral window (:func:`welch_window_kernel`):
    an RAO with sharp notches is compared with what the estimate of it shows. NaN
    within a window's half-width of the hydro data's ends.
    """
    out = np.full((len(names), omega_e.size), np.nan)
    if "spectrum" not in sea.parameters:
        LOG.info("the sea has no spectrum (regular or custom): no linear prediction")
        return out
    g = vessel.environment.g_m_s2
    lo, top, raos = _linear_model(vessel)
    if not math.isfinite(top):  # no hull data: as far as the record's frequencies go
        top = float(omega_e.max())
    d_omega = (omega_e[1] - omega_e[0]) / 8.0
    fine = np.arange(lo, top, d_omega)
    lag, weight = welch_window_kernel(nperseg, fs_hz, d_omega)
    half = float(lag.max())
    if fine.size < 2:
        return out
    omega, density = wave_spectrum_at_encounter(sea, vessel.speed_m_s, fine, g)
    rao = raos(omega)
    valid = (omega_e >= lo + half) & (omega_e <= top - half)
    if not valid.any():
        LOG.warning("no linear prediction: the Welch window (±%.2g rad/s, %.3g s segments) is wider than the hydro "
                    "data's %.3g–%.3g rad/s; give a longer --segment (and record)", half, nperseg / fs_hz, lo, top)
        return out
    for i, n in enumerate(names):
        if n in rao:
            h = rao[n].values
        elif n in (stations_m or {}):
            h = rao.heave_acceleration.values - stations_m[n] * rao.pitch_acceleration.values
        else:
            continue
        full = np.convolve(np.abs(h) ** 2 * density, weight) * d_omega
        start = (weight.size - 1) // 2
        smooth = full[start:start + fine.size]
        out[i, valid] = np.interp(omega_e[valid], fine, smooth)
    return out
