"""One simulation run: assemble, solve the equilibrium, integrate, log.

``simulate`` follows SciPy's ``solve_ivp`` in spirit: a plain function with explicit
options that returns a result object. The traces are an ``xarray.Dataset`` with a
``time`` coordinate and one variable per channel (names and units in
:attr:`ses_sim.assembly.Layout.channels` of the craft's subsystems).
"""

from __future__ import annotations

import ast
import hashlib
import json
import logging
import math
import time as _time
from collections import OrderedDict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from .config import Vessel, resolved_toml, vessel_from_toml, vessel_toml_text
from .equilibrium import Equilibrium, equilibrium_of, static_stiffness
from .errors import ConfigError
from .hull import HullHydrodynamics, HullTerms, attach_terms, hull_terms, hydro_frequency_max, run_hull_terms
from .chunks import DEFAULT_CHUNK_S, chunk_steps, integrate_in_chunks
from .integrator import STATUS_FIRST_LIMIT, STATUS_NOT_FINITE, STATUS_OK
from .log_channels import RunLogWriter, SealGeometry
from .mcap_log import read_metadata
from .summary import RunningStatistics
from .waves import (WaveComponents, column_coefficients, default_frequency_range,
                    encounter_frequency, energy_share_below, irregular, sea_from_record, sea_record, wave_table)

if TYPE_CHECKING:  # the traces are made where a run keeps them: a run that does not needs no xarray
    import xarray as xr


#: the most steps a run may take (checked before anything is allocated; its 100 Hz log
#: alone would be tens of GB)
MAX_STEPS = 5e7


@dataclass(frozen=True)
class RunOptions:
    """Options of :func:`simulate`.

    Attributes
    ----------
    duration_s : simulated time [s].
    dt_s : Runge–Kutta step [s]; the log interval must be a whole number of steps.
    log_rate_hz : samples per second written to the log and the traces.
    ramp_s : start-up ramp of the waves [s].
    initial_heave_m, initial_pitch_rad : free-decay start offsets from equilibrium
        (the air masses stay those of the equilibrium).
    radiation_memory : include the radiation memory (state-space or convolution, as the
        vessel's ``hydro.radiation`` says). Off, the hull keeps A∞, its stiffness, the
        excitation and the frequency-independent speed terms B∞(U), C∞(U) (B∞ is the
        skew ±U·A33∞ and dissipates nothing; C∞,55 = −U²A33(0) is the static Munk
        moment, so static pitch stability is the same either way).
    progress : show a progress bar.
    chunk_s : simulated time integrated between two log writes [s], rounded to a whole
        number of wave-table chunks (256 steps) and log samples; the wave table and the
        log rows are held for one chunk at a time.
    keep_traces : keep the logged rows in memory and return them as ``traces`` (the
        CLI does not: it writes the log and accumulates the summary as it goes).
    """

    duration_s: float = 300.0
    dt_s: float = 0.005
    log_rate_hz: float = 100.0
    ramp_s: float = 10.0
    initial_heave_m: float = 0.0
    initial_pitch_rad: float = 0.0
    radiation_memory: bool = True
    progress: bool = True
    chunk_s: float = DEFAULT_CHUNK_S
    keep_traces: bool = True

    def steps(self) -> tuple[int, int]:
        """(number of steps, steps per logged sample), checked (``ValueError`` names what is wrong)."""
        if not (math.isfinite(self.duration_s) and math.isfinite(self.dt_s) and self.dt_s > 0):
            raise ValueError(f"duration_s {self.duration_s} and dt_s {self.dt_s} must be finite, dt_s positive")
        if not (math.isfinite(self.log_rate_hz) and self.log_rate_hz > 0):
            raise ValueError(f"log_rate_hz {self.log_rate_hz} must be finite and positive")
        if self.duration_s / self.dt_s > MAX_STEPS:
            raise ValueError(f"duration_s / dt_s = {self.duration_s / self.dt_s:.3g} steps is more than {MAX_STEPS:.0e}: "
                             "shorten the run or lengthen the step")
        n = int(round(self.duration_s / self.dt_s))
        every = self.dt_s * self.log_rate_hz
        log_every = int(round(1.0 / every)) if every <= 1.0 else 1
        if n < 1:
            raise ValueError("duration_s must be at least one time step")
        if abs(log_every * self.dt_s * self.log_rate_hz - 1.0) > 1e-9:
            raise ValueError(f"log_rate_hz {self.log_rate_hz} is not a whole number of dt_s {self.dt_s} steps")
        return n, log_every


LOG = logging.getLogger(__name__)

#: the values of :attr:`RunResult.status`
COMPLETED, DIVERGED, STOPPED = "completed", "diverged", "stopped"


@dataclass
class RunResult:
    """What a run returns; the one object a study collects.

    Attributes
    ----------
    status : ``"completed"``, ``"diverged"`` (the run left the physical range, or a
        state became NaN) or ``"stopped"`` (interrupted, e.g. Ctrl-C).
    message : what happened, in one line (the cause of a stop, with its time).
    traces : logged channels on the log time grid up to the stop, or None when the
        options did not ask for them (``keep_traces``).
    statistics : mean, RMS and max |x| per channel after the ramp, accumulated as the
        run goes (:class:`ses_sim.summary.RunningStatistics`).
    equilibrium : the static equilibrium the motions are measured from.
    sea : the wave components used.
    options : the run options.
    log_path : the MCAP file written, if any (closed and readable, also after a stop).
    time_s : simulated time reached [s].
    timings : wall-clock seconds per phase ("setup", "waves" (the wave table, made chunk
        by chunk), "integration", "logging").
    """

    status: str
    message: str
    traces: xr.Dataset | None
    statistics: RunningStatistics
    equilibrium: Equilibrium
    sea: WaveComponents
    options: RunOptions
    log_path: Path | None
    time_s: float
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == COMPLETED


def package_versions() -> dict[str, str]:
    """The versions of this package and of what it runs on, as the log records them."""
    import importlib.metadata as md

    out = {}
    for pkg in ("ses-sim", "numpy", "scipy", "numba", "xarray", "mcap", "zstandard", "protobuf",
                "foxglove-schemas-protobuf", "capytaine", "rerun-sdk"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def simulate(
    vessel: Vessel,
    sea: WaveComponents,
    options: RunOptions = RunOptions(),
    log_path: str | Path | None = None,
    hydro: HullHydrodynamics | None = None,
    on_block: Callable[[np.ndarray, np.ndarray], None] | None = None,
    equilibrium: Equilibrium | None = None,
) -> RunResult:
    """Simulate the craft in a head sea.

    Parameters
    ----------
    vessel : validated vessel configuration.
    sea : wave components (:mod:`ses_sim.waves`).
    options : run options.
    log_path : MCAP file to write incrementally, or None.
    hydro : hull hydrodynamics already loaded (else read from the vessel's file).
    on_block : called after every integration chunk with the chunk's logged times [s]
        and rows (channels of the layout, ``model.layout.channels``), e.g. to stream the run
        to a viewer (:class:`ses_sim.replay.LiveRerun`).
    equilibrium : the vessel's static equilibrium, if already solved.

    Returns
    -------
    RunResult
        With ``status`` completed, diverged or stopped: a run that leaves the
        physical range returns (it does not raise) with its traces and log up to the
        stop and the cause in ``message``.

    Raises
    ------
    SesSimError
        For input that cannot be run (config, hydro file, sea, no equilibrium).
    """
    t0 = _time.perf_counter()
    n_steps, log_every = options.steps()
    dt = options.dt_s
    speed = vessel.speed_m_s
    if equilibrium is None:
        equilibrium = equilibrium_of(vessel)
    elif resolved_toml(equilibrium.model.vessel) != resolved_toml(vessel):
        raise ConfigError(f"simulate: the equilibrium given was solved for another configuration than "
                          f"{vessel.name}'s: pass equilibrium_of(vessel) or none")
    check_sea(sea, speed, dt, _data_omega_max(vessel, hydro))  # before the setup: a bad sea costs nothing
    terms = (run_hull_terms(vessel, equilibrium, dt, options.radiation_memory) if hydro is None
             else hull_terms(hydro, vessel, dt, options.radiation_memory))
    made_for = float(sea.parameters.get("duration_s", math.inf))
    if made_for < options.duration_s:
        LOG.warning("the sea was made for %g s and repeats within this %g s run: make it with these run options "
                    "(irregular_head_sea(..., options=...))", made_for, options.duration_s)
    model, kernel_half, radiation_ss, excitation = attach_terms(equilibrium.model, terms, sea)
    layout = model.layout
    stability = check_static_stability(model, equilibrium)
    y = np.concatenate([equilibrium.state(), np.zeros(radiation_ss.shape[0] - layout.n_dof)])
    y[layout.state("heave")] = options.initial_heave_m
    y[layout.state("pitch")] = options.initial_pitch_rad
    # compile (or load from numba's cache) the stepper now, so that the integration
    # timing of a first run is not its compile time: zero steps, nothing logged
    integrate_steps = model.code.integrate_steps
    integrate_steps(y.copy(), 0, 0, dt, np.zeros((1, max(len(layout.wave_terms), 1))), kernel_half,
                    np.zeros((1, layout.n_dof)), radiation_ss, model.params, 1, np.empty((1, layout.n_out)), False)
    # the wave table is made chunk by chunk as the integration goes (memory bounded by the chunk)
    steps_per_chunk = chunk_steps(options.chunk_s, options.duration_s, dt, log_every, n_steps)
    # the table's coefficients of each component in each column: the same for every chunk;
    # a run of no more than a quarter of TABLE_CACHE_BYTES keeps its chunks for the next run
    # of the same table (a study's cases that differ only in the craft)
    coefficients = column_coefficients(sea, layout.wave_terms, excitation)
    table_bytes = (2 * n_steps + 1) * coefficients.shape[0] * 8
    table_key = (_table_key(sea, speed, dt, coefficients, options.ramp_s)
                 if sea.n_components and table_bytes <= TABLE_CACHE_BYTES // 4 else None)
    table_buffer = None if table_key is not None else np.empty((2 * steps_per_chunk + 1, coefficients.shape[0]))
    kept: list[np.ndarray] = []
    statistics = RunningStatistics(layout.channel_names, after_s=options.ramp_s)
    timings = {"setup": _time.perf_counter() - t0, "waves": 0.0, "integration": 0.0, "logging": 0.0}

    writer = None
    if log_path is not None:
        writer = RunLogWriter(
            log_path,
            seals=SealGeometry.from_vessel(vessel),
            channels=layout.channels,
            panel_titles=layout.panel_titles,
            log_rate_hz=options.log_rate_hz,
            metadata=run_metadata(vessel, sea, options, equilibrium, terms, kernel_half, radiation_ss),
        )
    status = STATUS_OK
    n_done = 0
    stopped = False
    bar = _progress(options, vessel.name)
    try:
        chunks = integrate_in_chunks(
            integrate_steps, y, n_steps, dt, log_every, steps_per_chunk, layout.n_out, kernel_half, radiation_ss,
            model.params, lambda first, n: wave_chunk(table_key, sea, speed, dt, first, n, layout.wave_terms,
                                                       excitation, options.ramp_s, coefficients, table_buffer))
        for chunk in chunks:
            t_logging = _time.perf_counter()
            status, steps, block, block_time = chunk.status, chunk.steps, chunk.rows, chunk.time_s
            statistics.update(block_time, block)
            if options.keep_traces:
                kept.append(block.copy())
            if writer is not None and block.size:
                writer.write_block(block_time, block)
            if on_block is not None and block.size:
                on_block(block_time, block.copy())
            if writer is not None:
                writer.write_diagnostics(time_s=(n_done + steps) * dt, wall_s=chunk.integration_s, steps=steps,
                                         sim_span_s=steps * dt)
            n_done += steps
            timings["waves"] += chunk.waves_s
            timings["integration"] += chunk.integration_s
            timings["logging"] += _time.perf_counter() - t_logging
            if bar is not None:
                bar.update(min(steps * dt, bar.total - bar.n))  # float sums must not pass the total
    except KeyboardInterrupt:
        stopped = True
    except BaseException:
        # a failure (not the run's own stop): an older log at the path is kept as it was
        if writer is not None:
            writer.abort()
        raise
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.close()
    traces = None
    if options.keep_traces:
        rows = np.concatenate(kept) if kept else np.empty((0, layout.n_out))
        traces = _traces(rows, log_every * dt, vessel, equilibrium)
    where = f" (log kept: {log_path})" if log_path is not None else ""
    if stopped:
        result_status, message = STOPPED, f"run interrupted at t = {n_done * dt:.3f} s{where}"
    elif status != STATUS_OK:
        result_status = DIVERGED
        cause = layout.status_messages()[status]
        if status == STATUS_NOT_FINITE:
            bad = [n for n, v in zip(layout.state_names(y.size), y) if not np.isfinite(v)]
            cause += (f" (first: {', '.join(bad[:3])}): reduce --dt, or check the vessel's stability ({stability}) "
                      "and its hydro data (`ses-sim hydro inspect`)")
        elif layout.limits[status - STATUS_FIRST_LIMIT].signal in ("heave", "pitch"):
            cause += f" ({stability})"
        message = f"run stopped at t = {n_done * dt:.3f} s: {cause}{where}"
    else:
        result_status, message = COMPLETED, f"completed {n_done * dt:g} s"
    return RunResult(result_status, message, traces, statistics, equilibrium, sea, options,
                     None if log_path is None else Path(log_path), n_done * dt, timings)


#: wave-table chunks made in this process, by the table's inputs (:func:`_table_key`), the chunk's
#: first step and its steps: the cases of a study that share a sea (and the craft's wave terms
#: and excitation) integrate one table, made once (the same numbers: the same inputs)
_TABLES: OrderedDict[tuple, np.ndarray] = OrderedDict()
#: the most bytes of wave table kept, the least recently used out first; a run whose whole table
#: is larger than a quarter of this keeps none (a long run stays bounded by its chunk)
TABLE_CACHE_BYTES = 64 * 2**20


def _table_key(sea: WaveComponents, speed_m_s: float, dt_s: float, coefficients: np.ndarray,
               ramp_s: float) -> bytes:
    """Hash of everything a run's wave table is made of (the components, the columns'
    coefficients: the terms and the excitation, the speed, the step and the ramp)."""
    h = hashlib.blake2b(digest_size=20)
    for a in (sea.omega, sea.amplitude, sea.phase, sea.wavenumber, coefficients):
        a = np.ascontiguousarray(a)
        h.update(repr((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    h.update(repr((float(speed_m_s), float(dt_s), float(ramp_s))).encode())
    return h.digest()


def wave_chunk(key: bytes | None, sea: WaveComponents, speed_m_s: float, dt_s: float, first_step: int,
                n_steps: int, terms, excitation: np.ndarray | None, ramp_s: float,
                coefficients: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """The columns of :func:`ses_sim.waves.wave_table` for one chunk of a run, kept by ``key`` (None: not kept).

    The integration only reads them: a kept chunk is handed out as it is. A chunk not
    kept is made in ``out`` if given (the run's buffer, which the next chunk overwrites).
    """
    if key is not None and (key, first_step, n_steps) in _TABLES:
        _TABLES.move_to_end((key, first_step, n_steps))
        return _TABLES[key, first_step, n_steps]
    columns = wave_table(sea, speed_m_s, dt_s, n_steps, terms, excitation, ramp_s, first_step=first_step,
                         coefficients=coefficients, out=None if key is not None else out).columns
    if key is not None:
        _TABLES[key, first_step, n_steps] = columns
        kept = sum(a.nbytes for a in _TABLES.values())
        while kept > TABLE_CACHE_BYTES:
            kept -= _TABLES.popitem(last=False)[1].nbytes
    return columns


def run_metadata(vessel: Vessel, sea: WaveComponents, options: RunOptions, equilibrium: Equilibrium,
                 hull: HullTerms | None, kernel_half: np.ndarray,
                 radiation_ss: np.ndarray) -> dict[str, dict[str, str]]:
    """The MCAP metadata records of a run: everything needed to repeat it (:func:`case_from_log`).

    ``vessel.toml`` is the vessel as it ran, after every override; ``vessel.source_toml``
    the text of the file it was read from ("" for a vessel made in Python).
    """
    return {
        "vessel": {"name": vessel.name, "toml": resolved_toml(vessel), "source_toml": vessel_toml_text(vessel),
                   "source_path": vessel.source_path or ""},
        "sea": sea_record(sea, vessel.speed_m_s),
        "run": {k: repr(v) for k, v in asdict(options).items()},
        "equilibrium": {
            "heave_m": repr(equilibrium.heave_m), "trim_rad": repr(equilibrium.trim_rad),
            "p_cushion_pa": repr(equilibrium.p_cushion_pa), "p_bag_pa": repr(equilibrium.p_bag_pa),
        },
        "versions": package_versions(),
        "hydro": {
            "source": "" if hull is None else hull.source,
            "sha256": "" if hull is None else hull.sha256,
            "radiation": vessel.hydro.radiation if options.radiation_memory else "off",
            "state_space_states": str(radiation_ss.shape[0] - equilibrium.model.layout.n_dof),
            "kernel_lags": str(kernel_half.shape[0]),
        },
    }


def case_from_log(path: str | Path) -> tuple[Vessel, WaveComponents, RunOptions]:
    """The vessel, sea and options a run log records, to run the same case again.

    Raises :class:`ConfigError` or :class:`ses_sim.mcap_log.LogFileError` with a
    one-line message when the log does not hold them.
    """
    meta = read_metadata(path)
    try:
        vessel_record, sea_rec, run_record = meta["vessel"], meta["sea"], meta["run"]
        options = RunOptions(**{k: ast.literal_eval(v) for k, v in run_record.items()})
    except (KeyError, TypeError, ValueError, SyntaxError) as err:
        raise ConfigError(f"--from {path}: the log has no complete run record ({err}): it was not written "
                          "by this version of ses-sim") from None
    vessel = vessel_from_toml(vessel_record.get("toml", ""), source=f"{path} (vessel record)",
                              source_path=vessel_record.get("source_path") or None)
    # provenance: the text the case was first read from, not what that file says today
    vessel = vessel.model_copy(update={"source_text": vessel_record.get("source_toml") or None})
    sea = sea_from_record(sea_rec)
    if sea is None:
        raise ConfigError(f"--from {path}: the log's sea record holds no wave components")
    return vessel, sea, options


def check_static_stability(model, equilibrium: Equilibrium) -> str:
    """Refuse a craft that is statically unstable at rest (:class:`ConfigError`, with the stiffness).

    The smallest eigenvalue of the symmetric part of :func:`ses_sim.equilibrium.static_stiffness`
    must not be negative (beyond round-off: a neutral mode, as in pitch of a closed
    cushion on no hulls, passes). Returns the pitch stability margin in words, for the
    diagnosis of a run that diverges.
    """
    k = static_stiffness(model, equilibrium.state())
    munk = float(model.param("radiation.c_inf")[3])
    gravity = -float(model.param("rigid_body.mg_zg"))
    values = np.linalg.eigvals(k).real  # static divergence: an eigenvalue of K with negative real part
    if values.min() < -1e-6 * max(np.abs(values).max(), 1.0):
        mode = "pitch" if k[1, 1] <= 0.0 or k[0, 0] > 0.0 else "heave"
        fix = ("lower the speed: the hulls' speed terms (the Munk moment) outweigh the waterplane"
               if munk < gravity else "lower mass.zg_m, or give the hulls more waterplane")
        raise ConfigError(
            f"{model.vessel.name}: statically unstable in {mode} at rest (pitch stiffness C55 = {k[1, 1]:.3g} "
            f"N m/rad, of which gravity -m g z_G = {gravity:.3g} N m and the hull's speed terms C∞,55 = "
            f"{munk:.3g} N m at {model.vessel.operation.speed_kn:g} kn): {fix}")
    # what the water and the cushion give, before gravity and the speed terms take their share
    restoring = k[1, 1] - gravity - munk
    if not restoring > 0.0:  # a neutral craft: a closed cushion with no hulls
        return f"at rest the pitch stiffness C55 = {k[1, 1]:.3g} N m/rad; the water and the cushion give none"
    return (f"at rest the pitch stiffness C55 = {k[1, 1]:.3g} N m/rad is {k[1, 1] / restoring:.0%} of the "
            f"{restoring:.3g} the water and the cushion give (gravity {gravity:.3g}, speed terms {munk:.3g})")


def _progress(options: RunOptions, name: str):
    if not options.progress:
        return None
    from tqdm import tqdm

    return tqdm(total=options.duration_s, unit="sim s", desc=f"{name}", bar_format=(
        "{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s [{elapsed}<{remaining}]"))


def _traces(rows: np.ndarray, dt_log: float, vessel: Vessel, equilibrium: Equilibrium) -> xr.Dataset:
    import xarray as xr

    t = np.arange(rows.shape[0]) * dt_log
    data = {
        ch.name: ("time", rows[:, i], {"units": ch.units, "long_name": ch.description})
        for i, ch in enumerate(equilibrium.model.layout.channels)
    }
    ds = xr.Dataset(data, coords={"time": ("time", t, {"units": "s"})})
    ds.attrs.update(
        vessel=vessel.name,
        equilibrium=json.dumps({"heave_m": equilibrium.heave_m, "trim_rad": equilibrium.trim_rad,
                                "p_cushion_pa": equilibrium.p_cushion_pa, "p_bag_pa": equilibrium.p_bag_pa}),
    )
    return ds


#: an irregular sea cut to keep less of its spectrum's energy than this is refused (unless accepted)
MIN_ENERGY_SHARE = 0.95


def irregular_head_sea(vessel: Vessel, spectrum: str, hs_m: float, tp_s: float, gamma: float = 3.3, seed: int = 0,
                       options: RunOptions = RunOptions(),
                       hydro: HullHydrodynamics | None = None, accept_cut: bool = False) -> WaveComponents:
    """An irregular head sea at the vessel's speed for the run ``options`` describe.

    The duration and the time step are the run's (one source): the record does not
    repeat within ``options.duration_s``, and the spectrum's own range
    (:func:`ses_sim.waves.default_frequency_range`) is cut at the lowest of the
    frequency whose encounter frequency RK4 resolves at ``options.dt_s``
    (:func:`default_omega_max`) and the highest BEM frequency of the hull data
    (``hydro``, else read from the vessel's hydro file). A cut that keeps less than
    ``MIN_ENERGY_SHARE`` of the spectrum's energy is refused (:class:`ConfigError`)
    unless ``accept_cut``: the run would not be the sea asked for.
    """
    return cut_irregular_sea(spectrum, hs_m, tp_s, gamma, seed, options, vessel.speed_m_s,
                             vessel.environment.g_m_s2, _data_omega_max(vessel, hydro), accept_cut)


def _data_omega_max(vessel: Vessel, hydro: HullHydrodynamics | None) -> float | None:
    """The highest wave frequency of the hull data a run takes [rad/s] (``hydro``'s, else the vessel's
    file's; None without either)."""
    return float(hydro.data.omega.max()) if hydro is not None else hydro_frequency_max(vessel)


def cut_irregular_sea(spectrum: str, hs_m: float, tp_s: float, gamma: float, seed: int, options: RunOptions,
                      speed_m_s: float, g: float, omega_max_data: float | None,
                      accept_cut: bool = False) -> WaveComponents:
    """The irregular sea of :func:`irregular_head_sea`, its spectrum cut at what the time step and the
    hydro data (up to ``omega_max_data`` [rad/s]) carry; a cut keeping less than ``MIN_ENERGY_SHARE``
    of the energy is refused unless ``accept_cut``."""
    caps = [default_frequency_range(spectrum, tp_s, gamma)[1], default_omega_max(options.dt_s, speed_m_s, g)]
    if omega_max_data is not None:
        caps.append(omega_max_data)
    share = energy_share_below(spectrum, hs_m, tp_s, gamma, min(caps))
    if share < MIN_ENERGY_SHARE and not accept_cut:
        raise ConfigError(
            f"sea: cut at {min(caps):.2f} rad/s (what the time step and the hydro data carry), the spectrum keeps "
            f"{share:.0%} of its energy (Hs {hs_m * share ** 0.5:.3g} m of {hs_m:g} m): reduce --dt, use a longer --tp, "
            "or accept the cut with --accept-spectrum-cut")
    return irregular(spectrum, hs_m, tp_s, gamma=gamma, seed=seed, duration_s=options.duration_s,
                     omega_max=min(caps), g=g, speed_m_s=speed_m_s)


def head_sea(vessel: Vessel, kind: str, options: RunOptions = RunOptions(), height_m: float = 0.5,
             period_s: float = 4.0, hs_m: float = 0.5, tp_s: float = 6.0, gamma: float = 3.3, seed: int = 0,
             accept_cut: bool = False) -> WaveComponents:
    """The sea of a run by kind: ``"calm"``, ``"regular"`` (height, period) or a spectrum
    (``"jonswap"``, ``"pm"``: Hs, Tp, γ, seed, through :func:`irregular_head_sea`)."""
    from . import waves

    if kind == "calm":
        return waves.calm()
    if kind == "regular":
        return waves.regular(height_m, period_s, g=vessel.environment.g_m_s2)
    return irregular_head_sea(vessel, kind, hs_m, tp_s, gamma=gamma, seed=seed, options=options,
                              accept_cut=accept_cut)


#: regular waves steeper than this (H/λ) break: the linear wave the model carries does not exist
BREAKING_STEEPNESS = 1.0 / 7.0


def check_sea(sea: WaveComponents, speed_m_s: float, dt_s: float, omega_max_data: float | None) -> None:
    """Refuse wave components the time step or the BEM data (up to ``omega_max_data`` [rad/s], None: no
    data) cannot carry (:class:`ConfigError`)."""
    if sea.n_components == 0:
        return
    steepness = 2.0 * sea.amplitude * sea.wavenumber / (2.0 * math.pi)  # H/λ of each component
    if sea.kind == "regular" and float(steepness[0]) > BREAKING_STEEPNESS:
        raise ConfigError(
            f"sea: a regular wave {2 * sea.amplitude[0]:g} m high and {2 * math.pi / sea.wavenumber[0]:.3g} m long "
            f"has H/λ = {float(steepness[0]):.3g}, steeper than the breaking limit 1/7: lower --height or "
            "lengthen --period")
    we = float(np.max(encounter_frequency(sea, speed_m_s)))
    if we * dt_s > 0.6:
        raise ConfigError(
            f"sea: components are met at up to {we:.1f} rad/s, too fast for dt = {dt_s} s (omega_e dt > 0.6): "
            f"cut the spectrum at omega_max = {default_omega_max(dt_s, speed_m_s):.2f} rad/s "
            "(ses_sim.run.irregular_head_sea does) or reduce dt"
        )
    if omega_max_data is not None:
        w_bem = omega_max_data
        if sea.omega.max() > w_bem * (1 + 1e-9):
            raise ConfigError(
                f"sea: wave frequencies up to {sea.omega.max():.2f} rad/s exceed the hydro data's "
                f"{w_bem:.2f} rad/s: cut the spectrum there or rebuild the hydro file with a finer mesh"
            )


def default_omega_max(dt_s: float, speed_m_s: float, g: float = 9.81) -> float:
    """Highest wave frequency [rad/s] whose encounter frequency RK4 resolves at ``dt_s``.

    Keeps ``ω_e dt ≤ 0.3`` (about 20 steps per encounter period), i.e. solves
    ``ω + ω² U/g = 0.3/dt``.
    """
    we = 0.3 / dt_s
    if speed_m_s == 0.0:
        return we
    a = speed_m_s / g
    return (-1.0 + math.sqrt(1.0 + 4.0 * a * we)) / (2.0 * a)
