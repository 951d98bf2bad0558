"""One simulation run: assemble, solve the equilibrium, integrate, log.

``simulate`` follows SciPy's ``solve_ivp`` in spirit: a plain function with explicit
options that returns a result object. The traces are an ``xarray.Dataset`` with a
``time`` coordinate and one variable per channel (names and units in
:attr:`ses_sim.assembly.Layout.channels` of the craft's subsystems).
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from .config import Vessel, vessel_toml_text
from .equilibrium import Equilibrium, solve_equilibrium
from .errors import ConfigError, DivergenceError, HydroDataError
from .hull import HullHydrodynamics, attach_hydrodynamics, load_hull_hydrodynamics
from .integrator import STATUS_OK
from .log_channels import RunLogWriter, SealGeometry
from .model import assemble
from .waves import WaveComponents, default_frequency_range, irregular, wave_table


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
    chunk_s : simulated time integrated between two log writes [s].
    """

    duration_s: float = 300.0
    dt_s: float = 0.005
    log_rate_hz: float = 100.0
    ramp_s: float = 10.0
    initial_heave_m: float = 0.0
    initial_pitch_rad: float = 0.0
    radiation_memory: bool = True
    progress: bool = True
    chunk_s: float = 10.0

    def steps(self) -> tuple[int, int]:
        """(number of steps, steps per logged sample), checked."""
        n = int(round(self.duration_s / self.dt_s))
        every = self.dt_s * self.log_rate_hz
        log_every = int(round(1.0 / every)) if every <= 1.0 else 1
        if n < 1:
            raise ValueError("duration_s must be at least one time step")
        if abs(log_every * self.dt_s * self.log_rate_hz - 1.0) > 1e-9:
            raise ValueError(f"log_rate_hz {self.log_rate_hz} is not a whole number of dt_s {self.dt_s} steps")
        return n, log_every


@dataclass
class RunResult:
    """What a run returns.

    Attributes
    ----------
    traces : logged channels on the log time grid.
    equilibrium : the static equilibrium the motions are measured from.
    sea : the wave components used.
    options : the run options.
    log_path : the MCAP file written, if any.
    timings : wall-clock seconds per phase ("setup", "integration", "logging").
    """

    traces: xr.Dataset
    equilibrium: Equilibrium
    sea: WaveComponents
    options: RunOptions
    log_path: Path | None
    timings: dict[str, float] = field(default_factory=dict)


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {}
    for pkg in ("ses-sim", "numpy", "scipy", "numba", "xarray", "mcap", "zstandard", "protobuf",
                "foxglove-schemas-protobuf", "capytaine", "rerun-sdk"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _sea_metadata(sea: WaveComponents, speed_m_s: float) -> dict[str, str]:
    meta = {"kind": sea.kind, "speed_m_s": repr(speed_m_s), "n_components": str(sea.n_components)}
    meta.update({k: str(v) for k, v in sea.parameters.items()})
    return meta


def simulate(
    vessel: Vessel,
    sea: WaveComponents,
    options: RunOptions = RunOptions(),
    log_path: str | Path | None = None,
    hydro: HullHydrodynamics | None = None,
    on_block: Callable[[np.ndarray, np.ndarray], None] | None = None,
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

    Raises
    ------
    DivergenceError
        When the integration leaves the physical range; the log up to that point is
        closed and readable.
    """
    t0 = _time.perf_counter()
    n_steps, log_every = options.steps()
    dt = options.dt_s
    speed = vessel.speed_m_s
    equilibrium = solve_equilibrium(assemble(vessel))
    if hydro is None and vessel.hydro.enabled:
        hydro = load_hull_hydrodynamics(vessel, equilibrium)
    check_sea(sea, speed, dt, hydro)
    model, kernel_half, radiation_ss, excitation = attach_hydrodynamics(equilibrium.model, hydro, sea, dt,
                                                                        memory=options.radiation_memory)
    layout = model.layout
    waves = wave_table(sea, speed, dt, n_steps, layout.wave_terms, excitation, options.ramp_s).columns
    y = np.concatenate([equilibrium.state(), np.zeros(radiation_ss.shape[0] - layout.n_dof)])
    y[layout.state("heave")] = options.initial_heave_m
    y[layout.state("pitch")] = options.initial_pitch_rad
    velocity = np.zeros((n_steps + 1, layout.n_dof))
    # compile (or load from numba's cache) the stepper now, so that the integration
    # timing of a first run is not its compile time: zero steps, nothing logged
    integrate_steps = model.code.integrate_steps
    integrate_steps(y.copy(), 0, 0, dt, waves, kernel_half, velocity, radiation_ss, model.params,
                    1, np.empty((1, layout.n_out)), False)
    n_samples = n_steps // log_every + 1
    log_rows = np.empty((n_samples, layout.n_out))
    timings = {"setup": _time.perf_counter() - t0, "integration": 0.0, "logging": 0.0}

    writer = None
    if log_path is not None:
        writer = RunLogWriter(
            log_path,
            seals=SealGeometry.from_vessel(vessel),
            channels=layout.channels,
            panel_titles=layout.panel_titles,
            log_rate_hz=options.log_rate_hz,
            metadata=_run_metadata(vessel, sea, options, equilibrium, hydro, kernel_half, radiation_ss),
        )
    chunk_steps = max(log_every, int(round(options.chunk_s / dt)) // log_every * log_every)
    n_logged = 0
    status = STATUS_OK
    n_done = 0
    bar = _progress(options, vessel.name)
    try:
        while n_done < n_steps and status == STATUS_OK:
            n_last = min(n_done + chunk_steps, n_steps)
            t1 = _time.perf_counter()
            status, steps, logged = integrate_steps(
                y, n_done, n_last, dt, waves, kernel_half, velocity, radiation_ss, model.params,
                log_every, log_rows[n_logged:], n_last == n_steps,
            )
            t2 = _time.perf_counter()
            block = log_rows[n_logged : n_logged + logged]
            block_time = np.arange(n_logged, n_logged + logged) * (log_every * dt)
            if writer is not None and logged > 0:
                writer.write_block(block_time, block)
            if on_block is not None and logged > 0:
                on_block(block_time, block)
            if writer is not None:
                writer.write_diagnostics(time_s=(n_done + steps) * dt, wall_s=t2 - t1, steps=steps,
                                         sim_span_s=steps * dt)
            n_logged += logged
            n_done += steps
            timings["integration"] += t2 - t1
            timings["logging"] += _time.perf_counter() - t2
            if bar is not None:
                bar.update(steps * dt)
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.close()
    traces = _traces(log_rows[:n_logged], log_every * dt, vessel, equilibrium)
    if status != STATUS_OK:
        where = f" (log kept: {log_path})" if log_path is not None else ""
        raise DivergenceError(
            f"run stopped at t = {n_done * dt:.3f} s: {layout.status_messages()[status]}; "
            f"reduce --dt, the sea state or the speed{where}"
        )
    return RunResult(traces, equilibrium, sea, options, None if log_path is None else Path(log_path), timings)


def _run_metadata(vessel: Vessel, sea: WaveComponents, options: RunOptions, equilibrium: Equilibrium,
                  hydro: HullHydrodynamics | None, kernel_half: np.ndarray,
                  radiation_ss: np.ndarray) -> dict[str, dict[str, str]]:
    """The MCAP metadata records of a run: everything needed to repeat it."""
    return {
        "vessel": {"name": vessel.name, "toml": vessel_toml_text(vessel)},
        "sea": _sea_metadata(sea, vessel.speed_m_s),
        "run": {k: repr(v) for k, v in asdict(options).items()},
        "equilibrium": {
            "heave_m": repr(equilibrium.heave_m), "trim_rad": repr(equilibrium.trim_rad),
            "p_cushion_pa": repr(equilibrium.p_cushion_pa), "p_bag_pa": repr(equilibrium.p_bag_pa),
        },
        "versions": _versions(),
        "hydro": {
            "source": "" if hydro is None else hydro.source,
            "sha256": "" if hydro is None else hydro.sha256,
            "radiation": vessel.hydro.radiation if options.radiation_memory else "off",
            "state_space_states": str(radiation_ss.shape[0] - equilibrium.model.layout.n_dof),
            "kernel_lags": str(kernel_half.shape[0]),
        },
    }


def _progress(options: RunOptions, name: str):
    if not options.progress:
        return None
    from tqdm import tqdm

    return tqdm(total=options.duration_s, unit="sim s", desc=f"{name}", bar_format=(
        "{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s [{elapsed}<{remaining}]"))


def _traces(rows: np.ndarray, dt_log: float, vessel: Vessel, equilibrium: Equilibrium) -> xr.Dataset:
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


def irregular_head_sea(vessel: Vessel, spectrum: str, hs_m: float, tp_s: float, gamma: float = 3.3, seed: int = 0,
                       duration_s: float = 300.0, dt_s: float = 0.005,
                       hydro: HullHydrodynamics | None = None) -> WaveComponents:
    """An irregular head sea at the vessel's speed, cut to what the run can carry.

    The spectrum's own range (:func:`ses_sim.waves.default_frequency_range`) is cut
    at the lowest of: the frequency whose encounter frequency RK4 resolves at
    ``dt_s`` (:func:`default_omega_max`) and the highest BEM frequency of the hull
    data (``hydro``, else read from the vessel's hydro file).
    """
    g = vessel.environment.g_m_s2
    caps = [default_frequency_range(spectrum, tp_s, gamma)[1], default_omega_max(dt_s, vessel.speed_m_s, g)]
    if hydro is not None:
        caps.append(float(hydro.data.omega.max()))
    elif vessel.hydro.enabled and vessel.hydro_path() is not None and vessel.hydro_path().is_file():
        try:
            with xr.open_dataset(vessel.hydro_path()) as ds:
                caps.append(float(ds.omega.max()))
        except (OSError, ValueError, KeyError, AttributeError):
            raise HydroDataError(f"hydro.file: {vessel.hydro_path()} is not a readable hydro file: rebuild it "
                                 f"with `ses-sim hydro build {vessel.source_path or vessel.name}`") from None
    return irregular(spectrum, hs_m, tp_s, gamma=gamma, seed=seed, duration_s=duration_s,
                     omega_max=min(caps), g=g, speed_m_s=vessel.speed_m_s)


def check_sea(sea: WaveComponents, speed_m_s: float, dt_s: float, hydro: HullHydrodynamics | None) -> None:
    """Refuse wave components the time step or the BEM data cannot carry (:class:`ConfigError`)."""
    if sea.n_components == 0:
        return
    we = float(np.max(sea.omega + sea.wavenumber * speed_m_s))
    if we * dt_s > 0.6:
        raise ConfigError(
            f"sea: components are met at up to {we:.1f} rad/s, too fast for dt = {dt_s} s (omega_e dt > 0.6): "
            f"cut the spectrum at omega_max = {default_omega_max(dt_s, speed_m_s):.2f} rad/s "
            "(ses_sim.run.irregular_head_sea does) or reduce dt"
        )
    if hydro is not None:
        w_bem = float(hydro.data.omega.max())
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
