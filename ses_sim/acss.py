"""Time-domain runs of an air-cushion supported structure with its inner water-surface modes.

The craft is the coupled BEM solve of :mod:`ses_sim.hydro.cushion_modes` (walls and lid
modes): :class:`~ses_sim.subsystems.generalized_body.GeneralizedBody` carries every DOF,
one :class:`~ses_sim.subsystems.closed_cushion.ClosedCushion` each cushion. The layout,
the generated right-hand side and the Runge–Kutta loop are the project's own
(:mod:`ses_sim.assembly`, :mod:`ses_sim.integrator`), as for a surface effect ship; the
radiation memory is the integrator's direct convolution with the coupled kernels
(:func:`ses_sim.hydro.kernels.retardation_kernels`). Zero speed, head or calm seas.

:func:`simulate_acss` returns an :class:`AcssRun`: the channels over time as an
``xarray.Dataset``, with a status and a message like ``scipy.integrate.solve_ivp``'s.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import scipy.optimize
import xarray as xr

from .assembly import Layout, compile_layout
from .hull import excitation_at
from .hydro.cushion_modes import HEAD_SEAS
from .hydro.kernels import ogilvie_check, retardation_kernels
from .integrator import STATUS_OK
from .subsystems.closed_cushion import ClosedCushion
from .subsystems.generalized_body import GeneralizedBody, dof_states
from .waves import WaveComponents, calm
from .waves.table import wave_table

LOG = logging.getLogger(__name__)

#: length of the coupled radiation kernels [s]: the lid modes' kernels decay within it
DEFAULT_KERNEL_DURATION_S = 10.0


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
    """

    data: xr.Dataset
    layout: Layout
    params: np.ndarray
    kernel_half: np.ndarray
    ogilvie: xr.Dataset
    dt_s: float

    @property
    def dofs(self) -> tuple[str, ...]:
        return self.layout.subsystem("body").dofs

    def rest_state(self) -> np.ndarray:
        """Every DOF at rest, each cushion holding its rest air mass."""
        y = np.zeros(self.layout.n_fixed_states)
        for sub in self.layout.subsystems:
            if isinstance(sub, ClosedCushion):
                y[self.layout.state(f"air_mass_{sub.cushion}")] = sub.rest_air_mass()
        return y


def acss_model(data: xr.Dataset, dt_s: float, kernel_duration_s: float = DEFAULT_KERNEL_DURATION_S) -> AcssModel:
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
    """
    t = np.arange(0.0, kernel_duration_s + 0.25 * dt_s, 0.5 * dt_s)
    kernels = retardation_kernels(data, t)
    dims = ("time", "influenced_dof", "radiating_dof")
    k_half = np.ascontiguousarray(kernels["K"].transpose(*dims).values.real)
    body = GeneralizedBody(data, k_half[0])
    layout = Layout([body] + [ClosedCushion(data, str(c)) for c in data.cushion.values])
    return AcssModel(data, layout, layout.default_parameters(), k_half, ogilvie_check(data, kernels), dt_s)


@dataclass(frozen=True)
class AcssRun:
    """The result of :func:`simulate_acss`.

    Attributes
    ----------
    traces : ``xarray.Dataset`` over ``time`` [s], one variable per channel (with its units).
    status : ``"completed"``, or ``"stopped"`` when the run left the physical range.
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
                  log_every: int = 1) -> AcssRun:
    """Integrate the barge over ``duration_s`` at the model's time step.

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
    """
    layout, dt = model.layout, model.dt_s
    sea = calm() if sea is None else sea
    n_steps = int(round(duration_s / dt))
    y = model.rest_state()
    for name, value in (initial or {}).items():
        y[layout.state(name)] = value
    excitation = head_sea_excitation(model.data, sea) if sea.n_components else None
    waves = wave_table(sea, 0.0, dt, n_steps, layout.wave_terms, excitation, ramp_s).columns
    velocity = np.zeros((n_steps + 1, layout.n_dof))
    log = np.empty((n_steps // log_every + 1, layout.n_out))
    code = compile_layout(layout)
    status, steps, logged = code.integrate_steps(y, 0, n_steps, dt, waves, model.kernel_half, velocity,
                                                 np.zeros((1, 1)), model.params, log_every, log, True)
    time = np.arange(logged) * (log_every * dt)
    traces = xr.Dataset({ch.name: ("time", log[:logged, k], {"units": ch.units, "long_name": ch.description})
                         for k, ch in enumerate(layout.channels)}, coords={"time": time})
    traces["time"].attrs["units"] = "s"
    if status == STATUS_OK:
        return AcssRun(traces, "completed", "completed")
    message = layout.status_messages()[status]
    LOG.warning("run stopped at t = %.3f s: %s", steps * dt, message)
    return AcssRun(traces, "stopped", f"at t = {steps * dt:.3f} s: {message}")


def static_deflection(data: xr.Dataset, dof: str, value: float) -> dict[str, float]:
    """Initial state of a free decay: the static deflection under a load on one DOF, scaled so that
    the DOF's value is ``value`` (the water surface and the other DOFs where that load puts them).

    Solves ``(C_hs + C_air) q = e_dof``: releasing a displacement of the DOF alone would
    also start the stiff air-spring mode of the piston against the deck.
    """
    dims = ("influenced_dof", "radiating_dof")
    stiffness = (data["hydrostatic_stiffness"] + data["air_stiffness"]).transpose(*dims).values
    dofs = [str(d) for d in data.radiating_dof.values]
    q = np.linalg.solve(stiffness, np.eye(len(dofs))[dofs.index(dof)])
    q *= value / q[dofs.index(dof)]
    return {dof_states(d)[0]: float(v) for d, v in zip(dofs, q)}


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
