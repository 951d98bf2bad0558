"""RAO sets from regular head-wave time-domain runs (docs/model.md, Analysis), of a ship or a barge.

Each case is one regular wave of frequency ω and steepness kA. It runs until it has
settled, then every channel is fitted over whole encounter periods
(:func:`ses_sim.analysis.harmonics.harmonic_fit`): the first harmonic per unit wave
amplitude, the mean, the peak-to-peak level and the higher-harmonic content. The
last two windows are compared: a case whose first harmonics still change is
flagged ``settled = False``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..acss_config import AcssVessel
from ..cases import CaseFailure, run_cases
from ..config import Vessel, with_value
from ..equilibrium import equilibrium_of
from ..errors import ConfigError
from ..hull import load_hull_hydrodynamics, read_hull_data
from ..run import COMPLETED, RunOptions, check_sea, simulate
from ..hydro.encounter import encounter_frequency as encounter_frequency_of
from ..waves import encounter_frequency, regular, wavenumber
from ..hydro.complex_values import split_complex
from .harmonics import harmonic_fits, whole_periods

LOG = logging.getLogger(__name__)

#: the channels whose first harmonics must agree between the two windows of a settled case
SETTLE_CHANNELS = ("heave", "pitch", "p_cushion")
#: the seal gaps whose closed share is reported
SEAL_GAPS = {"bow": "gap_bow", "stern": "gap_stern"}


#: the default steepnesses kA of a ship's RAO set, and of a barge's (small: its walls are a few cm deep)
DEFAULT_STEEPNESS = (0.01, 0.03, 0.05)
BARGE_STEEPNESS = (0.001, 0.002, 0.004)
#: a barge's default frequencies start where the steepest default wave's amplitude is this share of the
#: walls' depth (longer waves of the same kA would uncover their bottoms)
BARGE_AMPLITUDE_SHARE = 0.1


def default_steepness(vessel: Vessel | AcssVessel) -> tuple[float, ...]:
    """:data:`DEFAULT_STEEPNESS`, or :data:`BARGE_STEEPNESS` for a barge."""
    return BARGE_STEEPNESS if isinstance(vessel, AcssVessel) else DEFAULT_STEEPNESS


def settle_channels(vessel: Vessel | AcssVessel) -> tuple[str, ...]:
    """:data:`SETTLE_CHANNELS`; a barge's heave, pitch and the pressure of each of its cushions."""
    if isinstance(vessel, AcssVessel):
        return ("heave", "pitch", *(f"p_{c}" for c in vessel.structure().cushion_names))
    return SETTLE_CHANNELS


def closed_gaps(vessel: Vessel | AcssVessel) -> dict[str, str]:
    """The gaps whose closed share is reported, by name: a ship's seals, a barge's walls (one gap per cushion)."""
    if isinstance(vessel, AcssVessel):
        return {c: f"wall_gap_{c}" for c in vessel.structure().cushion_names}
    return SEAL_GAPS


@dataclass(frozen=True)
class RaoOptions:
    """How each regular-wave case runs and is analysed.

    Attributes
    ----------
    settle_s : simulated time before the first analysis window [s] (after the ramp).
    window_periods : encounter periods in each of the two analysis windows (at least
        ``min_window_s`` long: more periods at high frequency).
    min_window_s : shortest window [s].
    n_harmonics : harmonics fitted (1 the fundamental; the rest give the higher content).
    settle_tolerance : the two windows' first harmonics of ``SETTLE_CHANNELS`` may differ
        by this share of the larger before the case counts as not settled.
    dt_s, ramp_s : the runs' time step and wave ramp.
    log_rate_hz : the runs' sample rate, at most (the nearest whole number of steps).
    radiation_memory : as :class:`ses_sim.run.RunOptions`.
    """

    settle_s: float = 60.0
    window_periods: int = 10
    min_window_s: float = 20.0
    n_harmonics: int = 4
    settle_tolerance: float = 0.005
    dt_s: float = 0.005
    ramp_s: float = 10.0
    log_rate_hz: float = 200.0
    radiation_memory: bool = True

    def window_s(self, omega_e: float) -> float:
        """Length of one analysis window [s]: whole encounter periods."""
        period = 2.0 * math.pi / omega_e
        return max(self.window_periods, math.ceil(self.min_window_s / period)) * period


@dataclass(frozen=True)
class RaoCase:
    """One regular-wave run of an RAO set."""

    vessel: Vessel | AcssVessel
    omega: float
    steepness: float
    options: RaoOptions


def _case_setup(case: RaoCase) -> tuple:
    """The case's wave, its amplitude [m], encounter frequency [rad/s], window and duration [s]."""
    vessel, opt = case.vessel, case.options
    g = vessel.environment.g_m_s2
    amplitude = case.steepness / float(wavenumber(case.omega, g))
    sea = regular(2.0 * amplitude, 2.0 * math.pi / case.omega, g=g)
    omega_e = float(encounter_frequency(sea, vessel.speed_m_s)[0])
    window = opt.window_s(omega_e)
    return sea, amplitude, omega_e, window, opt.ramp_s + opt.settle_s + 2.0 * window


def case_duration(case: RaoCase) -> float:
    """Simulated time of a case [s] (its cost, for the order the pool takes them in)."""
    return _case_setup(case)[-1]


def case_result(case: RaoCase) -> dict:
    """Run one case and analyse it (module-level: it runs in the worker processes)."""
    vessel, opt = case.vessel, case.options
    sea, amplitude, omega_e, window, duration = _case_setup(case)
    every = max(1, round(1.0 / (opt.log_rate_hz * opt.dt_s)))  # steps per sample, for any dt
    run_options = RunOptions(duration_s=duration, dt_s=opt.dt_s, log_rate_hz=1.0 / (every * opt.dt_s), ramp_s=opt.ramp_s,
                             radiation_memory=opt.radiation_memory, progress=False)
    if isinstance(vessel, AcssVessel):
        from ..acss import run_acss

        result = run_acss(vessel, sea, duration, opt.dt_s, ramp_s=opt.ramp_s, log_rate_hz=run_options.log_rate_hz)
    else:
        result = simulate(vessel, sea, run_options)
    out = {"status": result.status, "message": result.message, "amplitude": amplitude, "omega_e": omega_e}
    if result.status != COMPLETED:
        return out
    tr = result.traces
    t = tr.time.values
    t_end = t[-1] + 0.5 * (t[1] - t[0])
    n_periods = int(round(window * omega_e / (2.0 * math.pi)))
    last = whole_periods(t, omega_e, t_end, n_periods)
    before = whole_periods(t, omega_e, t_end - window, n_periods)
    names = list(tr.data_vars)
    rows = np.column_stack([tr[name].values for name in names])
    fits = harmonic_fits(t[last], rows[last], omega_e, opt.n_harmonics)
    earlier = harmonic_fits(t[before], rows[before], omega_e, opt.n_harmonics)
    change = 0.0
    settle = settle_channels(vessel)
    for name, fit, prior in zip(names, fits, earlier):
        out[name] = (fit.first / amplitude, fit.mean, fit.peak_to_peak, fit.higher_share)
        if name in settle:
            scale = max(abs(fit.first), abs(prior.first))
            if scale > 0.0:
                change = max(change, abs(fit.first - prior.first) / scale)
    out["settle_change"] = change
    for seal, gap in closed_gaps(vessel).items():
        if gap in tr:
            out[f"closed_share_{seal}"] = float(np.mean(tr[gap].values[last] <= 0.0))
    return out


def default_frequencies(vessel: Vessel | AcssVessel, n: int = 30, omega_e_min: float = 0.3) -> np.ndarray:
    """``n`` wave frequencies [rad/s] whose encounter frequencies span ``omega_e_min`` to the top (a barge:
    its data's frequencies, from where :data:`BARGE_STEEPNESS`'s waves stay shallow against its walls).

    The top is 1.5 × the cushion resonance (the highest mode of
    :func:`ses_sim.analysis.linear.natural_modes`, ride control off),
    or the BEM data's top if that is higher, but no higher than the encounter frequency
    of the highest wave frequency the data have (what a run can carry).
    """
    if isinstance(vessel, AcssVessel):  # zero speed, up to the coupled data's top
        omega = vessel.omega_rad_s()
        g = vessel.environment.g_m_s2
        # amplitude kA g/ω² of the steepest default wave at most a share of the walls' depth
        shallow = math.sqrt(max(BARGE_STEEPNESS) * g / (BARGE_AMPLITUDE_SHARE * vessel.barge.draft_m))
        return np.linspace(max(omega_e_min, omega[0], shallow), omega[-1], n)
    from .linear import natural_modes

    g, u = vessel.environment.g_m_s2, vessel.speed_m_s
    # the craft's own resonances: ride control's filter and actuator modes would be the highest
    own = with_value(vessel, "ride_control.enabled", False, "rao") if vessel.ride_control.valves else vessel
    cushion = max((m[0].imag for m in natural_modes(own)), default=0.0)
    top = 1.5 * cushion
    if vessel.hydro.enabled:
        bem = float(read_hull_data(vessel)[0].omega.max())
        top = min(max(top, bem), float(encounter_frequency_of(bem, u, g)))
    omega_e = np.linspace(max(omega_e_min, 1e-3), top, n)
    return wave_frequency_of(omega_e, u, g)


def wave_frequency_of(omega_e: np.ndarray, speed_m_s: float, g: float) -> np.ndarray:
    """Wave frequency [rad/s] met at encounter frequency ``omega_e`` in head seas (deep water)."""
    omega_e = np.asarray(omega_e, dtype=float)
    if speed_m_s == 0.0:
        return omega_e
    a = speed_m_s / g
    return (-1.0 + np.sqrt(1.0 + 4.0 * a * omega_e)) / (2.0 * a)


def rao_set(vessel: Vessel | AcssVessel, omega: np.ndarray, steepness: np.ndarray, options: RaoOptions = RaoOptions(),
            workers: int | None = None, progress: bool = True) -> xr.Dataset:
    """Time-domain RAOs over wave frequencies ``omega`` [rad/s] and steepnesses kA.

    Cases run in parallel (:func:`ses_sim.cases.run_cases`). A case that diverges or
    fails keeps NaN values, its ``status`` and its ``message``.

    Returns
    -------
    xarray.Dataset
        Dims ``omega``, ``steepness`` and ``complex`` (``re``, ``im``). For each channel
        ``C``: ``C`` the first harmonic per metre of wave amplitude (phase against the
        crest at the CG), ``C_mean``, ``C_peak_to_peak`` and ``C_higher`` (the higher
        harmonics' amplitude against the first). Also ``amplitude`` [m], ``settled``,
        ``settle_change``, ``closed_share_bow``/``_stern``, ``status`` and ``message``.
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    steepness = np.atleast_1d(np.asarray(steepness, dtype=float))
    if not (omega.size and np.all(np.isfinite(omega)) and np.all(omega > 0.0)):
        raise ConfigError("rao: the wave frequencies must be finite and positive")
    if not (steepness.size and np.all(np.isfinite(steepness)) and np.all(steepness > 0.0)):
        raise ConfigError("rao: the steepnesses kA must be finite and positive")
    g = vessel.environment.g_m_s2
    seas = [regular(2.0 * ka / float(wavenumber(w, g)), 2.0 * math.pi / w, g=g)
            for w in (omega.min(), omega.max()) for ka in (steepness.min(), steepness.max())]
    warm, channels = (_barge_setup if isinstance(vessel, AcssVessel) else _ship_setup)(vessel, seas, options)
    cases = [RaoCase(vessel, float(w), float(ka), options) for w in omega for ka in steepness]
    results = run_cases(case_result, cases, workers=workers, progress=progress,
                        description=f"{vessel.name} RAO", warm=warm, cost=case_duration)
    return _dataset(vessel, omega, steepness, options, results, channels)


def _ship_setup(vessel: Vessel, seas, options: RaoOptions):
    """Check the set's extreme waves; a warm-up that compiles and fits once (forked workers inherit both);
    the channels."""
    equilibrium = equilibrium_of(vessel)
    hydro = load_hull_hydrodynamics(vessel, equilibrium) if vessel.hydro.enabled else None
    for sea in seas:
        check_sea(sea, vessel.speed_m_s, options.dt_s, None if hydro is None else float(hydro.data.omega.max()))

    def warm() -> None:
        still = regular(0.0, 2.0 * math.pi / float(seas[0].omega[0]), g=vessel.environment.g_m_s2)
        simulate(vessel, still, RunOptions(duration_s=options.dt_s, dt_s=options.dt_s, log_rate_hz=1.0 / options.dt_s,
                                           radiation_memory=options.radiation_memory, progress=False, ramp_s=0.0),
                 hydro=hydro, equilibrium=equilibrium)

    return warm, equilibrium.model.layout.channels


def _barge_setup(vessel: AcssVessel, seas, options: RaoOptions):
    """As :func:`_ship_setup`, for a barge: its data read, its waves checked, its model made and compiled here."""
    from ..acss import cached_acss_model, check_acss_sea, read_acss_data

    data, sha256 = read_acss_data(vessel)
    for sea in seas:
        try:
            check_acss_sea(sea, data)
        except ConfigError as err:  # said for a run's --height; here it is the steepness and the frequency
            reason = str(err).removeprefix("sea: ").split(": a smaller")[0].split(": lower")[0]
            raise ConfigError(f"--steepness, --omega-e: kA {sea.amplitude[0] * sea.wavenumber[0]:.3g} at "
                              f"{sea.omega[0]:.3g} rad/s: {reason}: smaller steepnesses or higher frequencies") from None
    model = cached_acss_model(vessel, data, sha256, options.dt_s)
    return (lambda: model.code), model.layout.channels


def _dataset(vessel, omega, steepness, options, results, channels) -> xr.Dataset:
    shape = (omega.size, steepness.size)
    dims = ("omega", "steepness")

    def grid(fill, dtype=float):
        return np.full(shape, fill, dtype=dtype)

    first = {ch.name: grid(np.nan + 0j, complex) for ch in channels}
    mean = {ch.name: grid(np.nan) for ch in channels}
    p2p = {ch.name: grid(np.nan) for ch in channels}
    higher = {ch.name: grid(np.nan) for ch in channels}
    scalars = {n: grid(np.nan) for n in ("amplitude", "settle_change",
                                         *(f"closed_share_{s}" for s in closed_gaps(vessel)))}
    status = grid("", object)
    message = grid("", object)
    omega_e = encounter_frequency_of(omega, vessel.speed_m_s, vessel.environment.g_m_s2)
    for index, res in enumerate(results):
        i, j = divmod(index, steepness.size)
        if isinstance(res, CaseFailure):
            status[i, j], message[i, j] = "failed", res.message
            continue
        status[i, j], message[i, j] = res["status"], res["message"]
        for name in scalars:
            if name in res:
                scalars[name][i, j] = res[name]
        for ch in channels:
            if ch.name in res:
                first[ch.name][i, j], mean[ch.name][i, j], p2p[ch.name][i, j], higher[ch.name][i, j] = res[ch.name]
    data = {}
    for ch in channels:
        n = ch.name
        data[n] = (dims, first[n], {"units": f"{ch.units}/m", "long_name": f"first harmonic of {ch.description} "
                                    "per unit wave amplitude"})
        data[f"{n}_mean"] = (dims, mean[n], {"units": ch.units, "long_name": f"mean {ch.description}"})
        data[f"{n}_peak_to_peak"] = (dims, p2p[n], {"units": ch.units, "long_name": f"peak-to-peak {ch.description}"})
        data[f"{n}_higher"] = (dims, higher[n], {"units": "1", "long_name": "higher harmonics against the first"})
    for name, values in scalars.items():
        data[name] = (dims, values)
    data["settled"] = (dims, scalars["settle_change"] <= options.settle_tolerance)
    data["status"] = (dims, status.astype(str))
    data["message"] = (dims, message.astype(str))
    ds = xr.Dataset(data, coords={
        "omega": ("omega", omega, {"units": "rad/s", "long_name": "wave frequency"}),
        "omega_e": ("omega", omega_e, {"units": "rad/s", "long_name": "encounter frequency"}),
        "steepness": ("steepness", steepness, {"units": "1", "long_name": "wave steepness kA"}),
    })
    ds["amplitude"].attrs.update(units="m", long_name="wave amplitude")
    ds.attrs.update(vessel=vessel.name, speed_kn=0.0 if isinstance(vessel, AcssVessel) else
                    float(vessel.operation.speed_kn), model="time domain", options=repr(options))
    return split_complex(ds)
