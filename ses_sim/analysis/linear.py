"""The linear frequency-domain model of the craft (docs/model.md, Linear frequency-domain model).

Nothing here restates the physics. The time loop's own right-hand side
(``model.code.evaluate``, generated from the subsystems) is linearised about the
static equilibrium by central differences:

    ẏ = A y + B_w w + B_m m,    o = C y + D_w w + D_m m,

with ``y`` the fixed states (rigid body, plenums, fans, valves), ``w`` the wave-table
row and ``m`` the radiation memory input the time loop feeds the radiation subsystem.
The memory is then replaced by the hull's BEM coefficients at each encounter
frequency, ``m = Z_m(ω_e) η`` with ``Z_m = −ω_e²(A − A∞) + iω_e(B − B∞) − C∞`` (the
same forward-speed terms as the time loop), and each frequency is one complex
linear solve.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import xarray as xr
from scipy.interpolate import PchipInterpolator

from ..config import Vessel
from ..equilibrium import Equilibrium, equilibrium_of
from ..errors import ConfigError
from ..hull import DOFS, HullHydrodynamics, attach_hydrodynamics, load_hull_hydrodynamics, speed_corrected
from ..model import CraftModel
from ..waves import WaveComponents, column_coefficients, encounter_frequency, wavenumber
from ..hydro.forward_speed import ADDED_MASS_TAIL_POWER
from ..hydro.kernels import DEFAULT_TAIL_POWER
from ..hydro.complex_values import split_complex

LOG = logging.getLogger(__name__)

#: relative size of the difference steps (central differences: error ~ step², here ~1e-12)
RELATIVE_STEP = 1e-6


@dataclass(frozen=True)
class Linearisation:
    """The time loop's equations linearised about a rest state (deviations from it).

    Attributes
    ----------
    a, b_wave, b_memory : ∂ẏ/∂y, ∂ẏ/∂w, ∂ẏ/∂m.
    c, d_wave, d_memory : ∂o/∂y, ∂o/∂w, ∂o/∂m (o the output row, the logged channels).
    rest_state : the state linearised about.
    rest_outputs : the output row there.
    """

    a: np.ndarray
    b_wave: np.ndarray
    b_memory: np.ndarray
    c: np.ndarray
    d_wave: np.ndarray
    d_memory: np.ndarray
    rest_state: np.ndarray
    rest_outputs: np.ndarray


def linearise(model: CraftModel, rest_state: np.ndarray, wave_scale: np.ndarray) -> Linearisation:
    """Central-difference Jacobians of ``model.code.evaluate`` at ``rest_state``, calm water.

    ``model`` is a ship's :class:`CraftModel` or anything with its ``layout``, ``params``
    and ``code`` (a barge's :class:`ses_sim.acss.AcssModel`).

    ``wave_scale`` is the size of each wave-table column for a 1 m wave (its step is
    ``RELATIVE_STEP`` of that); the memory input enters linearly (any step is exact).
    """
    layout = model.layout
    n_w = max(len(layout.wave_terms), 1)
    ss = np.zeros((layout.n_dof, layout.n_dof))
    y0 = np.asarray(rest_state, dtype=float)
    w0 = np.zeros(n_w)
    m0 = np.zeros(layout.n_dof)

    def f(y, w, m):
        dy, o = np.empty(y.size), np.empty(layout.n_out)
        model.code.evaluate(y, w, m, 0.0, ss, model.params, dy, o)
        return dy, o

    def jacobian(which: int, x0: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        jd = np.zeros((y0.size, x0.size))
        jo = np.zeros((layout.n_out, x0.size))
        for j, h in enumerate(steps):
            args_up, args_down = [y0.copy(), w0.copy(), m0.copy()], [y0.copy(), w0.copy(), m0.copy()]
            args_up[which][j] += h
            args_down[which][j] -= h
            (d_up, o_up), (d_down, o_down) = f(*args_up), f(*args_down)
            jd[:, j] = (d_up - d_down) / (2.0 * h)
            jo[:, j] = (o_up - o_down) / (2.0 * h)
        return jd, jo

    a, c = jacobian(0, y0, RELATIVE_STEP * np.maximum(np.abs(y0), 1.0))
    scale = np.ones(n_w)
    scale[: len(wave_scale)] = np.where(np.asarray(wave_scale) > 0.0, wave_scale, 1.0)
    b_w, d_w = jacobian(1, w0, RELATIVE_STEP * scale)
    b_m, d_m = jacobian(2, m0, np.ones(layout.n_dof))
    o0 = f(y0, w0, m0)[1]
    return Linearisation(a, b_w, b_m, c, d_w, d_m, y0.copy(), o0)


def memory_impedance(data_at_speed: xr.Dataset, omega_e: np.ndarray, above_data: str = "refuse",
                     dofs: Sequence[str] = DOFS) -> np.ndarray:
    """``Z_m(ω_e) = −ω_e²(A − A∞) + iω_e(B − B∞) − C∞``, shape (n, n_dof, n_dof), from the BEM data.

    ``data_at_speed`` is :func:`ses_sim.hull.speed_corrected` (its ``omega`` the encounter
    frequency); A and B are interpolated between the BEM frequencies (PCHIP). Above the
    last BEM frequency ω_c, ``above_data="tail"`` continues them with the tails the
    kernels assume, ``B(ω) = B(ω_c)(ω_c/ω)³`` and ``A − A∞ ∝ (ω_c/ω)²``; ``"refuse"``
    raises :class:`ConfigError` there. ``dofs`` are the DOFs of the memory input, in its
    order (a barge's rigid DOFs and cushion modes: :func:`ses_sim.acss.acss_linear_rao`).
    """
    w = data_at_speed.omega.values
    lo, top = float(w.min()), float(w.max())
    if omega_e.min() < lo * (1 - 1e-9) or (above_data == "refuse" and omega_e.max() > top * (1 + 1e-9)):
        raise ConfigError(f"rao: encounter frequencies {omega_e.min():.3g}..{omega_e.max():.3g} rad/s leave the "
                          f"hydro data's {lo:.3g}..{top:.3g} rad/s: narrow the frequency range")

    def pairs(name):
        da = data_at_speed[name].sel(influenced_dof=list(dofs), radiating_dof=list(dofs))
        return np.asarray(da.values.real, dtype=float)

    inside = np.minimum(omega_e, top)
    added = PchipInterpolator(w, pairs("added_mass"), axis=0)(inside)
    damping = PchipInterpolator(w, pairs("radiation_damping"), axis=0)(inside)
    zeros = np.zeros((len(dofs), len(dofs)))
    a_inf = pairs("added_mass_inf")
    b_inf = pairs("damping_inf") if "damping_inf" in data_at_speed else zeros
    c_inf = pairs("stiffness_inf") if "stiffness_inf" in data_at_speed else zeros
    ratio = (top / np.maximum(omega_e, top))[:, None, None]
    added = a_inf + (added - a_inf) * ratio**ADDED_MASS_TAIL_POWER
    damping = b_inf + (damping - b_inf) * ratio**DEFAULT_TAIL_POWER
    we = omega_e[:, None, None]
    return -we**2 * (added - a_inf) + 1j * we * (damping - b_inf) - c_inf


def frequency_response(lin: Linearisation, omega_e: np.ndarray, wave_columns: np.ndarray,
                       impedance: np.ndarray, dof_states: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Complex state and output amplitudes per unit wave, shapes (n, n_y) and (n, n_out).

    ``wave_columns`` (n_w, n) are the wave-table columns' complex amplitudes of each
    frequency's unit wave; ``impedance`` (n, n_dof, n_dof) the memory's ``Z_m``;
    ``dof_states`` the state indices of the DOFs' positions (a ship's heave and pitch).
    """
    n_y = lin.a.shape[0]
    select = np.zeros((len(dof_states), n_y))
    select[np.arange(len(dof_states)), list(dof_states)] = 1.0
    states = np.empty((omega_e.size, n_y), dtype=complex)
    outputs = np.empty((omega_e.size, lin.c.shape[0]), dtype=complex)
    n_w = lin.b_wave.shape[1]
    for k, we in enumerate(omega_e):
        w = np.zeros(n_w, dtype=complex)
        w[: wave_columns.shape[0]] = wave_columns[:, k]
        memory = impedance[k] @ select  # m = Z_m η as a map of the states
        lhs = 1j * we * np.eye(n_y) - lin.a - lin.b_memory @ memory
        y = np.linalg.solve(lhs, lin.b_wave @ w)
        states[k] = y
        outputs[k] = lin.c @ y + lin.d_wave @ w + lin.d_memory @ (memory @ y)
    return states, outputs


def natural_modes(vessel: Vessel, equilibrium: Equilibrium | None = None) -> list[tuple[complex, str]]:
    """Oscillatory modes of the craft with the hull's memory left out (A∞, B∞, C∞ only).

    Returns ``(eigenvalue [1/s], the state that moves most)`` of each underdamped mode,
    by increasing frequency: ``|Im λ|`` is its natural frequency [rad/s], ``−Re λ/|λ|``
    its damping ratio. States are compared in units of their rest values (air masses)
    or metres and radians (motions).
    """
    if equilibrium is None:
        equilibrium = equilibrium_of(vessel)
    hydro = load_hull_hydrodynamics(vessel, equilibrium) if vessel.hydro.enabled else None
    calm = WaveComponents(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), kind="calm")
    model, _, _, _ = attach_hydrodynamics(equilibrium.model, hydro, calm, 0.005, memory=False)
    rest = equilibrium.state()
    lin = linearise(model, rest, np.ones(len(model.layout.wave_terms)))
    values, vectors = np.linalg.eig(lin.a)
    names = model.layout.state_names(rest.size)
    # the mode is named by the motion (m, rad) or air mass (share of its rest value) that
    # moves most; filter and actuator states name none
    named = np.array([n in ("heave", "pitch") or n.startswith("air_mass") for n in names])
    scale = np.where(np.abs(rest) > 0.0, np.abs(rest), 1.0)
    modes = [(complex(v), names[int(np.argmax(np.where(named, np.abs(vec) / scale, -1.0)))])
             for v, vec in zip(values, vectors.T) if v.imag > 1e-9]
    return sorted(modes, key=lambda m: m[0].imag)


def linear_rao(vessel: Vessel, omega: np.ndarray, hydro: HullHydrodynamics | None = None,
               equilibrium: Equilibrium | None = None, above_data: str = "refuse") -> xr.Dataset:
    """First-order transfer functions of every channel in regular head waves, per unit amplitude.

    Parameters
    ----------
    vessel : the craft (its speed is ``operation.speed_kn``).
    omega : wave (earth-fixed) frequencies [rad/s].
    hydro, equilibrium : already loaded or solved, else read and solved here.
    above_data : ``"tail"`` to continue the hull coefficients above the BEM data
        (:func:`memory_impedance`), ``"refuse"`` to refuse those frequencies.

    Returns
    -------
    xarray.Dataset
        Dims ``omega`` and ``complex`` (``re``, ``im``, as Capytaine stores complex
        values); one variable per channel: its complex amplitude per metre of wave
        amplitude, phase relative to the wave crest at the CG (``e^{+iω_e t}``).
        Coordinates ``omega_e`` [rad/s], ``wavenumber`` [rad/m] and ``hull_from_bem`` (False where
        the hull coefficients are their tails); the rest outputs
        are the variables' ``mean`` attribute.
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if not (omega.size and np.all(np.isfinite(omega)) and np.all(omega > 0.0)):
        raise ConfigError("rao: the wave frequencies must be finite and positive")
    if equilibrium is None:
        equilibrium = equilibrium_of(vessel)
    if hydro is None and vessel.hydro.enabled:
        hydro = load_hull_hydrodynamics(vessel, equilibrium)
    g = vessel.environment.g_m_s2
    speed = vessel.speed_m_s
    k = wavenumber(omega, g)
    unit = WaveComponents(omega, np.ones_like(omega), np.zeros_like(omega), k, kind="custom")
    omega_e = encounter_frequency(unit, speed)
    model, _, _, excitation = attach_hydrodynamics(equilibrium.model, hydro, unit, 0.005, memory=False)
    layout = model.layout
    if hydro is not None:
        data = speed_corrected(hydro, speed)
        impedance = memory_impedance(data, omega_e, above_data)
    else:
        impedance = np.zeros((omega.size, layout.n_dof, layout.n_dof), dtype=complex)
    columns = column_coefficients(unit, layout.wave_terms, excitation)[: len(layout.wave_terms)]
    lin = linearise(model, equilibrium.state(), np.abs(columns).max(axis=1) if columns.size else np.ones(0))
    _, outputs = frequency_response(lin, omega_e, columns, impedance,
                                    (layout.state("heave"), layout.state("pitch")))
    data_vars = {}
    for i, ch in enumerate(layout.channels):
        data_vars[ch.name] = ("omega", outputs[:, i], {"units": f"{ch.units}/m", "long_name": ch.description,
                                                       "mean": float(lin.rest_outputs[i])})
    ds = xr.Dataset(data_vars, coords={
        "omega": ("omega", omega, {"units": "rad/s", "long_name": "wave frequency"}),
        "omega_e": ("omega", omega_e, {"units": "rad/s", "long_name": "encounter frequency"}),
        "wavenumber": ("omega", k, {"units": "rad/m"}),
        "hull_from_bem": ("omega", omega_e <= (float(data.omega.max()) if hydro is not None else np.inf) * (1 + 1e-9),
                          {"long_name": "hull coefficients from the BEM data (else their assumed tails)"}),
    })
    if hydro is not None:
        ds.attrs["bem_omega_e_max"] = float(data.omega.max())  # the hull coefficients' last BEM frequency
    ds.attrs.update(vessel=vessel.name, speed_kn=float(vessel.operation.speed_kn), model="linear",
                    description="linear frequency-domain model: the time loop's equations linearised about the "
                                "static equilibrium, hull radiation from the BEM data at each encounter frequency")
    return split_complex(ds)
