"""Time-domain runs of an air-cushion supported structure with its inner water-surface modes.

The craft is the coupled BEM solve of :mod:`ses_sim.hydro.cushion_modes` (walls and lid
modes): :class:`~ses_sim.subsystems.generalized_body.GeneralizedBody` carries every DOF,
one :class:`~ses_sim.subsystems.closed_cushion.ClosedCushion` each cushion. The layout,
the generated right-hand side and the Runge–Kutta loop are the project's own
(:mod:`ses_sim.assembly`, :mod:`ses_sim.integrator`), as for a surface effect ship; the
radiation memory is the integrator's direct convolution with the coupled kernels
(:func:`ses_sim.hydro.kernels.retardation_kernels`), or (``memory="state-space"``) the
states of a common-pole fit of the coupled memory matrix
(:func:`ses_sim.hydro.matrix_fit.fit_memory_matrix`). Zero speed, head or calm seas.

:func:`simulate_acss` returns an :class:`AcssRun`: the channels over time as an
``xarray.Dataset``, with a status and a message like ``scipy.integrate.solve_ivp``'s.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
import scipy.linalg
import scipy.optimize
import tomli_w
import xarray as xr

from .acss_config import AcssVessel, acss_from_toml
from .analysis.linear import frequency_response, linearise, memory_impedance
from .assembly import Layout, compile_layout
from .chunks import DEFAULT_CHUNK_S, chunk_steps, integrate_in_chunks
from .errors import ConfigError, HydroDataError
from .hull import excitation_at
from .hydro.acss_barge import HEAD_SEAS, barge_of, total_stiffness, without_modes
from .hydro.complex_values import split_complex
from .hydro.dataset import read_hydro, write_hydro
from .hydro.kernels import ogilvie_check, retardation_kernels
from .hydro.matrix_fit import MATRIX_FIT_ADDED_MASS_TOLERANCE, MATRIX_FIT_TOLERANCE, fit_memory_matrix
from .integrator import STATUS_OK
from .mcap_log import LogWriter
from .run import BREAKING_STEEPNESS, package_versions, wave_chunk
from .subsystems.closed_cushion import WALL_C_D, ClosedCushion
from .subsystems.generalized_body import GeneralizedBody, dof_states
from .waves import WaveComponents, calm, column_coefficients, sea_from_record, sea_record, wavenumber

LOG = logging.getLogger(__name__)

#: length of the coupled radiation kernels [s]: the lid modes' kernels decay within it
DEFAULT_KERNEL_DURATION_S = 10.0
#: a run warns when the kernels' Ogilvie added-mass error exceeds this share of a pair's scale
OGILVIE_WARNING = 0.2


@dataclass(frozen=True)
class AcssModel:
    """A barge ready for the time loop: its layout, parameters and kernels.

    Attributes
    ----------
    data : the coupled BEM dataset the model was made from.
    layout : states, parameters, wave columns and channels of its subsystems.
    params : the packed parameters.
    kernel_half : the coupled kernels at half-step lags, (n_lag, n_dof, n_dof).
    ogilvie : the kernels' Ogilvie check against the BEM data
        (:func:`ses_sim.hydro.kernels.ogilvie_check`).
    dt_s : the time step the kernels were sampled for [s].
    memory : ``"convolution"`` or ``"state-space"``.
    radiation_ss : the realisation's ``[[A_r, B_r], [C_r, D_r]]`` (state-space; (1, 1) zeros otherwise).
    realization : the :class:`ses_sim.hydro.matrix_fit.MatrixRealization` (state-space), else None.
    """

    data: xr.Dataset
    layout: Layout
    params: np.ndarray
    kernel_half: np.ndarray
    ogilvie: xr.Dataset
    dt_s: float
    memory: str = "convolution"
    radiation_ss: np.ndarray = field(default_factory=lambda: np.zeros((1, 1)), repr=False)
    realization: object = None
    _code: list = field(default_factory=list, repr=False, compare=False)

    @property
    def dofs(self) -> tuple[str, ...]:
        return self.layout.subsystem("body").dofs

    @property
    def code(self):
        """The compiled generated module of the layout (``evaluate``, ``integrate_steps``), made on first use."""
        if not self._code:
            self._code.append(compile_layout(self.layout))
        return self._code[0]

    def rest_state(self) -> np.ndarray:
        """Every DOF at rest, each cushion holding its rest air mass."""
        y = np.zeros(self.layout.n_fixed_states)
        for sub in self.layout.subsystems:
            if isinstance(sub, ClosedCushion):
                y[self.layout.state(f"air_mass_{sub.cushion}")] = sub.rest_air_mass()
        return y

    def initial_state(self, initial: Mapping[str, float] | None = None) -> np.ndarray:
        """The rest state with some states set by name (``{"heave": 0.01}``)."""
        y = self.rest_state()
        for name, value in (initial or {}).items():
            y[self.layout.state(name)] = value
        return y

    @property
    def n_memory_states(self) -> int:
        """States of the state-space memory at the end of ``y`` (0 for the convolution)."""
        return 0 if self.realization is None else self.realization.n_states


def acss_model(data: xr.Dataset, dt_s: float, kernel_duration_s: float = DEFAULT_KERNEL_DURATION_S,
               c_d: float = WALL_C_D, memory: str = "convolution", fit_tolerance: float = MATRIX_FIT_TOLERANCE,
               fit_added_mass_tolerance: float = MATRIX_FIT_ADDED_MASS_TOLERANCE) -> AcssModel:
    """Subsystems, layout and kernels of a coupled BEM dataset for time step ``dt_s``.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`ses_sim.hydro.cushion_modes.solve_cushion_modes`, or its
        :func:`~ses_sim.hydro.cushion_modes.select_modes` /
        :func:`~ses_sim.hydro.cushion_modes.without_modes`.
    dt_s : float
        Integrator time step [s].
    kernel_duration_s : float
        Length of the radiation kernels [s].
    c_d : float
        Discharge coefficient of the gaps under the walls.
    memory : {"convolution", "state-space"}
        The radiation memory: the direct convolution with the kernels, or the states of
        the common-pole fit of the memory matrix (the kernels are still made, for their
        Ogilvie check).
    fit_tolerance, fit_added_mass_tolerance : float
        The B and A tolerances of that fit (:func:`ses_sim.hydro.matrix_fit.fit_memory_matrix`;
        it raises ValueError when no order reaches them).
    """
    t = np.arange(0.0, kernel_duration_s + 0.25 * dt_s, 0.5 * dt_s)
    kernels = retardation_kernels(data, t)
    dims = ("time", "influenced_dof", "radiating_dof")
    k_half = np.ascontiguousarray(kernels["K"].transpose(*dims).values.real)
    ogilvie = ogilvie_check(data, kernels)
    if memory == "state-space":
        fit = fit_memory_matrix(data, tolerance=fit_tolerance, added_mass_tolerance=fit_added_mass_tolerance)
        body = GeneralizedBody(data, np.zeros_like(k_half[0]), memory, fit)
        layout = Layout([body] + [ClosedCushion(data, str(c), c_d) for c in data.cushion.values])
        return AcssModel(data, layout, layout.default_parameters(), np.zeros((1, *k_half.shape[1:])), ogilvie,
                         dt_s, memory, fit.packed(), fit)
    body = GeneralizedBody(data, k_half[0], memory)
    layout = Layout([body] + [ClosedCushion(data, str(c), c_d) for c in data.cushion.values])
    return AcssModel(data, layout, layout.default_parameters(), k_half, ogilvie, dt_s)


@dataclass(frozen=True)
class AcssRun:
    """The result of :func:`simulate_acss`.

    Attributes
    ----------
    traces : ``xarray.Dataset`` over ``time`` [s], one variable per channel (with its units).
    status : ``"completed"``, ``"stopped"`` when the run left the physical range, or
        ``"interrupted"`` (Ctrl-C; the traces and the log up to it are kept).
    message : what stopped it, or ``"completed"``.
    """

    traces: xr.Dataset
    status: str
    message: str


def head_sea_excitation(data: xr.Dataset, sea: WaveComponents) -> np.ndarray:
    """The coupled excitation of every DOF at the sea's frequencies, head seas, (n_components, n_dof)."""
    dofs = [str(d) for d in data.influenced_dof.values]
    return excitation_at(data.sel(wave_direction=HEAD_SEAS), sea.omega, dofs)


def simulate_acss(model: AcssModel, duration_s: float, *, sea: WaveComponents | None = None,
                  initial: Mapping[str, float] | None = None, ramp_s: float = 0.0,
                  log_every: int = 1, on_block: Callable[[np.ndarray, np.ndarray], None] | None = None,
                  chunk_s: float = DEFAULT_CHUNK_S) -> AcssRun:
    """Integrate the barge over ``duration_s`` at the model's time step, in chunks of ``chunk_s``.

    Parameters
    ----------
    model : AcssModel
    duration_s : float
        Run length [s].
    sea : WaveComponents, optional
        Head seas at zero speed; calm water by default (free decays).
    initial : mapping, optional
        Initial values of states by name (``{"heave": 0.01}``, ``{"pitch_rate": 0.05}``);
        the others start at rest.
    ramp_s : float
        Wave ramp [s].
    log_every : int
        Keep every ``log_every``-th step.
    on_block : callable, optional
        Called with ``(time [s], rows)`` of each chunk's kept steps as the run goes
        (:func:`run_acss` writes its log so).
    chunk_s : float
        Simulated time per chunk [s]: the wave table and the velocity history are held
        for one chunk (and the kernel window) at a time.
    """
    layout, dt = model.layout, model.dt_s
    sea = calm() if sea is None else sea
    n_steps = int(round(duration_s / dt))
    y = np.concatenate([model.initial_state(initial), np.zeros(model.n_memory_states)])
    excitation = head_sea_excitation(model.data, sea) if sea.n_components else None
    coefficients = column_coefficients(sea, layout.wave_terms, excitation)

    steps_per_chunk = chunk_steps(chunk_s, duration_s, dt, log_every, n_steps)
    table_buffer = np.empty((2 * steps_per_chunk + 1, coefficients.shape[0]))

    def waves(first: int, n: int) -> np.ndarray:
        return wave_chunk(None, sea, 0.0, dt, first, n, layout.wave_terms, excitation, ramp_s, coefficients,
                          table_buffer)

    times, blocks, steps, status, interrupted = [], [], 0, STATUS_OK, False
    try:
        for chunk in integrate_in_chunks(model.code.integrate_steps, y, n_steps, dt, log_every,
                                         steps_per_chunk, layout.n_out,
                                         model.kernel_half, model.radiation_ss, model.params, waves):
            times.append(chunk.time_s)
            rows = chunk.rows.copy()
            blocks.append(rows)
            steps += chunk.steps
            status = chunk.status
            if on_block is not None and rows.size:
                on_block(chunk.time_s, rows)
    except KeyboardInterrupt:                       # as a ship's run: what was made is returned (and logged)
        interrupted = True
    log = np.concatenate(blocks) if blocks else np.empty((0, layout.n_out))
    traces = xr.Dataset({ch.name: ("time", log[:, k], {"units": ch.units, "long_name": ch.description})
                         for k, ch in enumerate(layout.channels)},
                        coords={"time": np.concatenate(times) if times else np.empty(0)})
    traces["time"].attrs["units"] = "s"
    if interrupted:
        return AcssRun(traces, "interrupted", f"run interrupted at t = {steps * dt:.3f} s")
    if status == STATUS_OK:
        return AcssRun(traces, "completed", "completed")
    return AcssRun(traces, "stopped", f"at t = {steps * dt:.3f} s: {layout.status_messages()[status]}")


def static_deflection(data: xr.Dataset, dof: str, value: float) -> dict[str, float]:
    """Initial state of a free decay: the static deflection under a load on one DOF, scaled so that
    the DOF's value is ``value`` (the water surface and the other DOFs where that load puts them).

    Solves ``(C_hs + C_air) q = e_dof``: releasing a displacement of the DOF alone would
    also start the stiff air-spring mode of the piston against the deck.
    """
    dofs = [str(d) for d in data.radiating_dof.values]
    q = np.linalg.solve(total_stiffness(data), np.eye(len(dofs))[dofs.index(dof)])
    q *= value / q[dofs.index(dof)]
    return {dof_states(d)[0]: float(v) for d, v in zip(dofs, q)}


def acss_linear_rao(model: AcssModel, omega_rad_s: np.ndarray) -> xr.Dataset:
    """The linear frequency-domain model of the barge, in head seas, per unit wave amplitude.

    As a ship's (:func:`ses_sim.analysis.linear.linear_rao`): the time loop's own right-hand
    side linearised about rest, the radiation memory replaced by the coupled BEM data at
    each frequency (zero speed: the wave frequency). Returns one variable per channel
    over ``omega`` and ``complex`` (``re``, ``im``), phase relative to the crest at x = 0.
    """
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    layout, g = model.layout, float(model.data.attrs["barge_g"])
    unit = WaveComponents(omega, np.ones_like(omega), np.zeros_like(omega), wavenumber(omega, g), kind="custom")
    columns = column_coefficients(unit, layout.wave_terms, head_sea_excitation(model.data, unit))
    columns = columns[: len(layout.wave_terms)]
    lin = linearise(model, model.rest_state(), np.abs(columns).max(axis=1))
    impedance = memory_impedance(model.data, omega, dofs=model.dofs)
    positions = tuple(layout.state(dof_states(d)[0]) for d in model.dofs)
    _, outputs = frequency_response(lin, omega, columns, impedance, positions)
    ds = xr.Dataset({ch.name: ("omega", outputs[:, i], {"units": f"{ch.units}/m", "long_name": ch.description})
                     for i, ch in enumerate(layout.channels)},
                    coords={"omega": ("omega", omega, {"units": "rad/s", "long_name": "wave frequency"}),
                            "omega_e": ("omega", omega, {"units": "rad/s", "long_name": "encounter frequency (zero "
                                                         "speed: the wave frequency)"})},
                    attrs={"model": "linear", "speed_kn": 0.0, "bem_omega_e_max": float(model.data.omega.max()),
                           "description": "the barge's time-loop equations linearised about rest, radiation from the "
                           "coupled BEM data at each frequency"})
    return split_complex(ds)


def decay_fit(t: np.ndarray, x: np.ndarray, floor: float = 0.1) -> tuple[float, float]:
    """Natural frequency [rad/s] and damping ratio of a free decay.

    Fits ``x = e^{−σt} (a cos ω_d t + b sin ω_d t) + c`` by least squares while the
    decay's envelope stays above ``floor`` × its first peak (later the lightly
    damped modes of the inner water take over); ``ω_n = sqrt(ω_d² + σ²)``,
    ``ζ = σ / ω_n``. The start comes from the zero crossings of that window.
    """
    peak = np.abs(x).max()
    last = np.nonzero(np.abs(x) >= floor * peak)[0][-1]
    t, x = t[: last + 1], x[: last + 1]
    sign = np.signbit(x)
    crossings = t[1:][sign[1:] != sign[:-1]]
    if crossings.size < 2:
        raise ValueError("fewer than two zero crossings above the floor: run longer or lower the floor")
    omega_d = math.pi * (crossings.size - 1) / (crossings[-1] - crossings[0])

    def model(t, a, b, c, omega, sigma):
        return np.exp(-sigma * t) * (a * np.cos(omega * t) + b * np.sin(omega * t)) + c

    start = (x[0], 0.0, 0.0, omega_d, 0.1 * omega_d)
    (_, _, _, omega_d, sigma), _ = scipy.optimize.curve_fit(model, t, x, p0=start)
    omega_n = math.hypot(omega_d, sigma)
    return omega_n, sigma / omega_n


# --------------------------------------------------------------------------- a vessel file's barge
def build_acss_data(vessel: AcssVessel, path: str | Path, progress: bool = True) -> Path:
    """Solve the coupled BEM of a vessel file's barge (Capytaine) and write it to ``path`` (NetCDF).

    The mesh, modes and frequencies are the file's ``[hydro]`` and ``[modes]``; the
    file is written under a temporary name and renamed, so a failed solve leaves none.
    """
    from .hydro.cushion_modes import solve_cushion_modes

    path = Path(path)
    data = solve_cushion_modes(vessel.structure(), np.array(vessel.omega_rad_s()), vessel.hydro.panel_size_m,
                               basis=vessel.modes.basis, n_x=vessel.modes.n_x, n_y=vessel.modes.n_y,
                               progress=progress)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        write_hydro(data, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_acss_data(vessel: AcssVessel) -> tuple[xr.Dataset, str]:
    """The coupled data of a vessel file (its modes switched off if ``modes.enabled`` is false), and its sha256.

    Raises :class:`HydroDataError` when the file is missing, unreadable, or solved for
    another barge or other modes than the vessel file's.
    """
    path = vessel.hydro_path()
    fix = f"build it with `ses-sim hydro build {vessel.source_path or vessel.name}`"
    if path is None:
        raise HydroDataError(f"{vessel.name}: hydro.file: no coupled BEM data file named: {fix}")
    try:
        raw = path.read_bytes()
        data = read_hydro(path)
    except (OSError, ValueError, KeyError) as err:
        raise HydroDataError(f"hydro.file: {path}: cannot be read ({err}): {fix}") from None
    try:
        built = barge_of(data)
        settings = {key: data.attrs[key] for key in ("basis", "n_x", "n_y", "panel_size_m")}
        data["air_volume_change"]
    except (KeyError, ValueError):
        raise HydroDataError(f"hydro.file: {path}: not the coupled data of a barge and its cushion modes: {fix}") \
            from None
    if built != vessel.structure():
        differ = [k for k, v in asdict(vessel.structure()).items() if getattr(built, k) != v]
        raise HydroDataError(f"hydro.file: {path} was solved for another barge ({', '.join(differ)} differ): {fix}")
    wanted = {"basis": vessel.modes.basis, "n_x": vessel.modes.n_x, "n_y": vessel.modes.n_y,
              "panel_size_m": vessel.hydro.panel_size_m}
    if vessel.modes.basis == "panels":
        wanted.pop("n_x"), wanted.pop("n_y")
    for key, value in wanted.items():
        built_with = settings[key]
        built_with = built_with.item() if isinstance(built_with, np.generic) else built_with
        if built_with != value:
            raise HydroDataError(f"hydro.file: {path} was solved with {key} = {built_with!r}, the vessel file "
                                 f"asks for {value!r}: {fix}")
    grid = vessel.omega_rad_s()
    if data.omega.size != len(grid) or not np.allclose(data.omega.values, grid, rtol=1e-9, atol=0.0):
        raise HydroDataError(f"hydro.file: {path} was solved at other frequencies than the vessel file's "
                             f"(hydro.omega_min_rad_s, omega_max_rad_s, d_omega_rad_s): {fix}")
    if not vessel.modes.enabled:
        data = without_modes(data)
    return data, hashlib.sha256(raw).hexdigest()


def max_stable_dt(data: xr.Dataset) -> float:
    """The largest time step [s] RK4 carries the barge's fastest undamped mode with (|ω dt| ≤ 2.5).

    The fastest mode is usually the deck against the inner water on the closed air spring,
    ``(M + A∞)⁻¹ (C_hs + C_air)``'s largest eigenvalue.
    """
    dims = ("influenced_dof", "radiating_dof")
    mass = (data["mass"] + data["added_mass_inf"]).transpose(*dims).values
    omega_max = float(np.sqrt(np.max(np.abs(scipy.linalg.eigvals(total_stiffness(data), mass)))))
    return 2.5 / omega_max


def check_acss_start(model: AcssModel, y0: np.ndarray) -> None:
    """Refuse a start that opens the gap under a wall, or leaves the motions' range (:class:`ConfigError`)."""
    positions = np.array([y0[model.layout.state(dof_states(d)[0])] for d in model.dofs])
    barge = barge_of(model.data)
    for sub in model.layout.subsystems:
        if isinstance(sub, ClosedCushion):
            widest = float(sub.gaps(positions).max())
            if widest > 0.0:
                where = "the cushion" if sub.cushion == "cushion" else f"the {sub.cushion} cushion"
                margin = barge.draft_m - barge.inner_level_m
                raise ConfigError(f"initial state: it opens the gap under a wall of {where} by "
                                  f"{1e3 * widest:.0f} mm (the walls reach {1e3 * margin:.0f}"
                                  " mm below the inner water at rest): a smaller --initial-heave or --initial-pitch")


def check_acss_sea(sea: WaveComponents, data: xr.Dataset) -> None:
    """Refuse waves outside the coupled data's frequencies, a regular wave that would break, or one
    whose troughs would uncover the walls' bottoms."""
    if sea.n_components == 0:
        return
    w = data.omega.values
    if sea.omega.min() < w[0] or sea.omega.max() > w[-1]:
        raise ConfigError(f"sea: wave frequencies {sea.omega.min():.3g}-{sea.omega.max():.3g} rad/s leave the BEM "
                          f"data's {w[0]:.3g}-{w[-1]:.3g} rad/s: a period from {2 * math.pi / w[-1]:.3g} to "
                          f"{2 * math.pi / w[0]:.3g} s")
    steepness = float(np.max(sea.amplitude * sea.wavenumber / math.pi))
    if sea.kind == "regular" and steepness > BREAKING_STEEPNESS:
        raise ConfigError(f"sea: a regular wave of H/λ = {steepness:.3g} is steeper than the breaking limit 1/7: "
                          "lower --height or lengthen --period")
    draft = barge_of(data).draft_m
    trough = float(sea.amplitude[0]) if sea.kind == "regular" else float(2.0 * np.sqrt(0.5 * np.sum(sea.amplitude**2)))
    if trough >= draft:
        raise ConfigError(f"sea: troughs {trough:.3g} m deep (the amplitude, or Hs/2) would uncover the walls' bottoms "
                          f"({draft:g} m deep): a smaller --height or --hs")


def run_acss(vessel: AcssVessel, sea: WaveComponents, duration_s: float, dt_s: float, *, ramp_s: float = 0.0,
             initial: Mapping[str, float] | None = None, log_path: str | Path | None = None,
             log_rate_hz: float = 100.0, data: tuple[xr.Dataset, str] | None = None) -> AcssRun:
    """Run a vessel file's barge and, with ``log_path``, write an MCAP log of every channel.

    The log's metadata hold the vessel file's text, the sea (every component), the run
    options, the data file's sha256 and the versions, like a ship's log. ``data`` is
    :func:`read_acss_data`'s result if already read.
    """
    data, sha256 = read_acss_data(vessel) if data is None else data
    check_acss_sea(sea, data)
    dt_max = max_stable_dt(data)
    if dt_s > dt_max:
        raise ConfigError(f"--dt: {dt_s:g} s is above what RK4 carries the barge's fastest mode with "
                          f"({dt_max:.3g} s: the deck against the inner water on the air spring): a smaller --dt")
    log_every = max(1, round(1.0 / (log_rate_hz * dt_s)))
    model = cached_acss_model(vessel, data, sha256, dt_s)
    check_acss_start(model, model.initial_state(initial))
    if log_path is None:
        return simulate_acss(model, duration_s, sea=sea, initial=initial, ramp_s=ramp_s, log_every=log_every)
    # the log is written as the run goes: a run that fails half-way leaves what it made
    # (as a ship's: under a partial name, an older log at the path kept as it was)
    log = AcssLogWriter(log_path, model, metadata={
        "vessel": {"name": vessel.name, "kind": "acss", "toml": acss_resolved_toml(vessel),
                   "source_toml": vessel.source_text or "", "source_path": vessel.source_path or ""},
        "sea": sea_record(sea, 0.0),
        "run": {"duration_s": repr(duration_s), "dt_s": repr(dt_s), "ramp_s": repr(ramp_s),
                "log_rate_hz": repr(1.0 / (log_every * dt_s)), "initial": json.dumps(dict(initial or {}))},
        "hydro": {"source": str(vessel.hydro_path()), "sha256": sha256, "dofs": json.dumps(list(model.dofs)),
                  "kernel_lags": str(model.kernel_half.shape[0]),
                  "ogilvie_added_mass_error": repr(model.ogilvie.attrs["max_added_mass_error"])},
        "versions": package_versions(),
    })
    with log:
        run = simulate_acss(model, duration_s, sea=sea, initial=initial, ramp_s=ramp_s, log_every=log_every,
                            on_block=log.write_block)
        log.add_metadata("status", {"status": run.status, "message": run.message})
    return run


#: barge models made in this process, by the data's sha256, the modes kept, the time step, the kernel window,
#: the walls' c_d and the radiation memory
_MODELS: dict[tuple, AcssModel] = {}


def cached_acss_model(vessel: AcssVessel, data: xr.Dataset, sha256: str, dt_s: float) -> AcssModel:
    """:func:`acss_model` of a vessel file's data, made once per process (the kernels of a
    set of runs, e.g. an RAO set's cases, are the same)."""
    memory = vessel.hydro.radiation_memory
    key = (sha256, vessel.modes.model_dump_json(), float(dt_s), float(vessel.hydro.kernel_duration_s),
           float(vessel.walls.c_d), memory)
    if key not in _MODELS:
        try:
            _MODELS[key] = acss_model(data, dt_s, vessel.hydro.kernel_duration_s, c_d=vessel.walls.c_d, memory=memory)
        except ValueError as err:   # kernels that do not decay within the window, a grid too coarse; a fit short
            name = "radiation_memory" if str(err).startswith("memory matrix fit") else "kernel_duration_s"
            raise HydroDataError(f"hydro.{name}: {str(err).splitlines()[0]}") from None
        error = _MODELS[key].ogilvie.attrs["max_added_mass_error"]
        if error > OGILVIE_WARNING:
            LOG.warning("the coupled kernels rebuild the BEM added mass to %.2f of a pair's scale only (worst "
                        "pair): finer lid panels or fewer modes (ses-sim hydro inspect shows which)", error)
    return _MODELS[key]


def acss_resolved_toml(vessel: AcssVessel) -> str:
    """The vessel file as TOML that loads without its folder (``hydro.file`` made absolute)."""
    data = vessel.model_dump(exclude_none=True)
    if vessel.hydro_path() is not None:
        data["hydro"]["file"] = str(vessel.hydro_path().resolve())
    return tomli_w.dumps(data)


@dataclass(frozen=True)
class AcssCase:
    """What a barge's run log records: enough to run the same case again (``ses-sim run --from``)."""

    vessel: AcssVessel
    sea: WaveComponents
    duration_s: float
    dt_s: float
    ramp_s: float
    initial: dict[str, float]
    log_rate_hz: float


def acss_case_from_log(path: str | Path) -> AcssCase:
    """The case a barge's run log records (:func:`run_acss`'s metadata); one-line errors for a log without it."""
    from .mcap_log import read_metadata

    meta = read_metadata(path)
    try:
        vessel = acss_from_toml(meta["vessel"]["toml"], source=f"{path} (vessel record)")
        run = meta["run"]
        return AcssCase(vessel, sea_from_record(meta["sea"]), float(run["duration_s"]), float(run["dt_s"]),
                        float(run["ramp_s"]), json.loads(run["initial"]), float(run["log_rate_hz"]))
    except (KeyError, ValueError) as err:
        raise ConfigError(f"--from {path}: the log has no complete run record ({err})") from None


class AcssLogWriter(LogWriter):
    """A barge run's MCAP log: its channels in one group per plot panel, written block by block.

    Parameters
    ----------
    path : output file (written under a partial name and renamed when it closes,
        :class:`ses_sim.mcap_log.LogWriter`).
    model : the barge's model: its layout's channels, in output-row order.
    metadata : the run's records (``vessel``, ``sea``, ``run``, ...).
    """

    def __init__(self, path: str | Path, model: AcssModel, metadata: dict[str, dict[str, str]]) -> None:
        groups: dict[str, tuple[list[str], list[str]]] = {}
        self._columns: dict[str, list[int]] = {}
        for k, ch in enumerate(model.layout.channels):
            names, units = groups.setdefault(ch.panel, ([], []))
            names.append(ch.name)
            units.append(ch.units)
            self._columns.setdefault(ch.panel, []).append(k)
        super().__init__(path, groups, metadata=metadata)

    def write_block(self, time_s: np.ndarray, rows: np.ndarray) -> None:
        """Append output rows ``(n, n_out)`` at times ``time_s`` [s] to every group."""
        for group, columns in self._columns.items():
            self.write(group, time_s, rows[:, columns])


def acss_summary(vessel: AcssVessel, run: AcssRun, after_s: float = 0.0) -> str:
    """A table of the run's motions, modes and cushion pressures after ``after_s``: mean, RMS about it, extremes."""
    if run.traces.time.size == 0 or float(run.traces.time[-1]) < after_s:
        after_s = 0.0                               # a run no longer than its ramp: all of it
    tr = run.traces.sel(time=slice(after_s, None))
    rows = [f"{vessel.name}: {run.status} ({tr.sizes['time']} samples from t = {after_s:g} s)",
            f"{'channel':<28}{'units':>8}{'mean':>12}{'std':>12}{'min':>12}{'max':>12}"]
    for name, var in tr.data_vars.items():
        if var.attrs["units"] in ("m", "rad", "Pa", "m^3", "kg/s") and not name.startswith("wave_"):
            x = var.values
            rows.append(f"{name:<28}{var.attrs['units']:>8}{x.mean():12.4g}{x.std():12.4g}{x.min():12.4g}"
                        f"{x.max():12.4g}")
    return "\n".join(rows)
