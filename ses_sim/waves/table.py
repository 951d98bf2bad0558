"""Evaluation of a sea: elevations at points and times, and the wave table of a run.

Conventions (docs/model.md, Conventions and Waves)
------------------------------
* Body frame, x forward, moving with the craft at speed ``U``; origin at the
  longitudinal position of the centre of gravity.  Waves travel towards −x.
* Elevation at a body-fixed point ``x`` [m] and time ``t`` [s]::

      ζ(x, t) = r(t) Σ_j a_j cos(ω_ej t + k_j x + ε_j),   ω_ej = ω_j + k_j U

  i.e. ``ζ = Re{ r(t) Σ_j a_j e^{i(ω_ej t + k_j x + ε_j)} }`` with the
  ``e^{+iωt}`` convention; the phase reference is x = 0.  Deep water gives
  ``k = ω²/g``; a finite depth ``h`` solves ``ω² = g k tanh(k h)``.
* Start-up ramp ``r(t) = ½(1 − cos(π t / T_ramp))`` for ``t < T_ramp`` and 1
  afterwards.

The integrator reads the wave terms from a :class:`WaveTable` on the RK4
half-step grid, made chunk by chunk as the run goes, so its step cost does not
depend on the number of wave components.

The table holds no time derivatives (no ζ̇ at the seals, no d/dt of the
cushion integral).  Those would only serve the volume form of the plenum
equation, ṗ ∝ (Q_in − Q_out − dV/dt); the model's plenum states are air
masses (:mod:`ses_sim.plenum`, README "Plenums"): the adiabatic law gives
the pressure from mass and volume, which needs the cushion volume but not its
rate.  So the rates were dropped: they took a third of the table's memory and,
with 400 components, 35–55 % of its time (nine columns of coefficients no
longer fit the L1 cache).  A caller that needs a rate can difference the table
or sum the components directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .components import WaveComponents, encounter_frequency

PHASOR_GROUP = 6
"""Columns summed per pass of :func:`_phasor_sums`; a table of more wave terms is
summed in groups of this many (the last group padded with zero coefficients)."""

_PHASOR_BLOCK = 512
"""Half-steps between exact re-evaluations of the rotating phasors.  After
512 complex multiplications the accumulated rounding is ~1e-13 relative.
Even, so that the two-rows-per-pass loop of :func:`_phasor_sums` restarts on
an even row."""

CHUNK_STEP_MULTIPLE = _PHASOR_BLOCK // 2
"""A chunk of a run's wave table starts at a multiple of this many steps: on a
re-evaluation row, so that the chunks equal one table of the whole run."""


# --------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------
def ramp(t_s: np.ndarray | float, ramp_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Start-up ramp r(t) [-] and its derivative ṙ(t) [1/s].

    ``r = ½(1 − cos(π t/T))`` for 0 ≤ t < T, 1 afterwards; T = 0 means no ramp.
    """
    t = np.asarray(t_s, dtype=np.float64)
    if ramp_s <= 0.0:
        return np.ones_like(t), np.zeros_like(t)
    inside = t < ramp_s
    arg = math.pi * np.clip(t, 0.0, ramp_s) / ramp_s
    r = np.where(inside, 0.5 * (1.0 - np.cos(arg)), 1.0)
    rdot = np.where(inside & (t > 0.0), 0.5 * math.pi / ramp_s * np.sin(arg), 0.0)
    return r, rdot


def elevation_grid(components: WaveComponents, x_m: np.ndarray, t_s: np.ndarray, speed_m_s: float,
                   ramp_s: float = 0.0, block: int = 2048) -> np.ndarray:
    """Wave elevation ζ(x, t) [m] on a grid of body-fixed points and times, shape (n_t, n_x).

    ``ζ = r(t) Re Σ_j a_j e^{i(k_j x + ε_j)} e^{iω_ej t}``: the sum over components is
    a matrix product per block of ``block`` times. On a uniform time grid (a log's)
    the time phasors of a block are those of the first block times one factor per
    component, ``e^{iω(t_0 + m h)}``, a complex multiplication instead of a complex
    exponential each; the factor is exact at every block start, so rounding does not
    accumulate. The run's wave table sums the same series by a phasor recurrence
    (:func:`_phasor_sums`), tested against this.

    Parameters
    ----------
    components : the sea.
    x_m : (n_x,) body-frame x [m], forward from the CG.
    t_s : (n_t,) times [s].
    speed_m_s : forward speed U [m/s].
    ramp_s : ramp duration [s]; 0 for none.
    """
    x_m = np.atleast_1d(np.asarray(x_m, dtype=np.float64))
    t_s = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
    out = np.zeros((t_s.size, x_m.size))
    if components.n_components == 0 or t_s.size == 0:
        return out
    spatial = (components.amplitude * np.exp(1j * components.phase))[:, None] * np.exp(
        1j * np.outer(components.wavenumber, x_m))
    omega_e = encounter_frequency(components, speed_m_s)
    steps = np.diff(t_s)
    # Log times are whole nanoseconds: a uniform grid varies by a few ns at most.
    uniform = steps.size > 0 and float(np.ptp(steps)) < 1e-8
    if uniform:
        offsets = np.exp(1j * np.outer(np.arange(block) * float(np.mean(steps)), omega_e))
    for i in range(0, t_s.size, block):
        t = t_s[i : i + block]
        if uniform:
            phasors = offsets[: t.size] * np.exp(1j * omega_e * t[0])
        else:
            phasors = np.exp(1j * np.outer(t, omega_e))
        out[i : i + block] = (phasors @ spatial).real
    return out * ramp(t_s, ramp_s)[0][:, None]


def elevation(components: WaveComponents, x_m: np.ndarray | float, t_s: np.ndarray | float,
              speed_m_s: float, ramp_s: float = 0.0) -> np.ndarray:
    """Wave elevation ζ(x, t) [m] at body-fixed points and times that broadcast together.

    Evaluated by :func:`elevation_grid` on the distinct x and t values, so meant for
    a few points over many times (or a grid), not for a long list of unrelated pairs.

    Returns
    -------
    np.ndarray
        ζ [m], of the broadcast shape of ``x_m`` and ``t_s``.
    """
    x, t = np.broadcast_arrays(np.asarray(x_m, dtype=np.float64), np.asarray(t_s, dtype=np.float64))
    xs, x_index = np.unique(x.ravel(), return_inverse=True)
    ts, t_index = np.unique(t.ravel(), return_inverse=True)
    return elevation_grid(components, xs, ts, speed_m_s, ramp_s)[t_index, x_index].reshape(x.shape)


# --------------------------------------------------------------------------
# Time table for the integrator
# --------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class WaveTable:
    """Wave terms on the integrator's half-step time grid t_i = (2 n₀ + i)·dt/2, i = 0..2N (n₀ the first step).

    Attributes
    ----------
    time : np.ndarray
        t_i [s], shape (2N+1,).
    columns : np.ndarray
        Shape (2N+1, n), float64, C-contiguous, n a multiple of ``PHASOR_GROUP``;
        column j holds wave term j of the list the table was made from (the
        columns past the last term are zero).
    """

    time: np.ndarray
    columns: np.ndarray


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _phasor_sums(omega_e: np.ndarray, amplitude: np.ndarray, phase: np.ndarray,
                 coef_re: np.ndarray, coef_im: np.ndarray, h: float, i_first: int,
                 out: np.ndarray, c0: int) -> None:
    """out[i, c0 + m] = Re Σ_j a_j e^{i(ω_ej t_i + ε_j)} C[m, j], t_i = (i_first + i)·h, m < 6.

    The phasors z_j = a_j e^{i(ω_ej t + ε_j)} advance by complex
    multiplication instead of a cos/sin each; every _PHASOR_BLOCK steps they
    restart from the exact value so rounding cannot accumulate.  Arrays are
    split into real and imaginary parts and only the real part of each sum is
    formed, so the sums over j vectorise.

    Speed: the loop is bound by loads of C, not by arithmetic.  One pass over
    j serves two rows, z(t) and z(t + h) = z(t) e^{iω_e h}, with the six
    column sums of each row in registers, so each C[m, j] is loaded once per
    two rows; the phasor then advances by e^{2iω_e h} in the same pass.
    That is 1.7–1.9× the speed of one row and one column per pass (four rows
    per pass spill registers and are slower).  So the kernel sums six columns;
    :func:`wave_table` calls it once per group of six.
    """
    n_time = out.shape[0]
    n_comp = omega_e.size
    w_re = np.cos(omega_e * h)
    w_im = np.sin(omega_e * h)
    w2_re = np.cos(2.0 * omega_e * h)
    w2_im = np.sin(2.0 * omega_e * h)
    z_re = np.empty(n_comp)
    z_im = np.empty(n_comp)
    c0r, c1r, c2r, c3r, c4r, c5r = coef_re[0], coef_re[1], coef_re[2], coef_re[3], coef_re[4], coef_re[5]
    c0i, c1i, c2i, c3i, c4i, c5i = coef_im[0], coef_im[1], coef_im[2], coef_im[3], coef_im[4], coef_im[5]
    for i0 in range(0, n_time, _PHASOR_BLOCK):
        t0 = (i_first + i0) * h
        for j in range(n_comp):
            arg = omega_e[j] * t0 + phase[j]
            z_re[j] = amplitude[j] * math.cos(arg)
            z_im[j] = amplitude[j] * math.sin(arg)
        i_end = min(i0 + _PHASOR_BLOCK, n_time)
        for i in range(i0, i_end, 2):
            # a*: row i from z; b*: row i + 1 from y = z e^{iω_e h}
            a0 = a1 = a2 = a3 = a4 = a5 = 0.0
            b0 = b1 = b2 = b3 = b4 = b5 = 0.0
            for j in range(n_comp):
                zr = z_re[j]
                zi = z_im[j]
                yr = zr * w_re[j] - zi * w_im[j]
                yi = zr * w_im[j] + zi * w_re[j]
                a0 += zr * c0r[j] - zi * c0i[j]
                b0 += yr * c0r[j] - yi * c0i[j]
                a1 += zr * c1r[j] - zi * c1i[j]
                b1 += yr * c1r[j] - yi * c1i[j]
                a2 += zr * c2r[j] - zi * c2i[j]
                b2 += yr * c2r[j] - yi * c2i[j]
                a3 += zr * c3r[j] - zi * c3i[j]
                b3 += yr * c3r[j] - yi * c3i[j]
                a4 += zr * c4r[j] - zi * c4i[j]
                b4 += yr * c4r[j] - yi * c4i[j]
                a5 += zr * c5r[j] - zi * c5i[j]
                b5 += yr * c5r[j] - yi * c5i[j]
                z_re[j] = zr * w2_re[j] - zi * w2_im[j]
                z_im[j] = zr * w2_im[j] + zi * w2_re[j]
            out[i, c0 + 0] = a0
            out[i, c0 + 1] = a1
            out[i, c0 + 2] = a2
            out[i, c0 + 3] = a3
            out[i, c0 + 4] = a4
            out[i, c0 + 5] = a5
            if i + 1 < i_end:
                out[i + 1, c0 + 0] = b0
                out[i + 1, c0 + 1] = b1
                out[i + 1, c0 + 2] = b2
                out[i + 1, c0 + 3] = b3
                out[i + 1, c0 + 4] = b4
                out[i + 1, c0 + 5] = b5


def column_coefficients(components: WaveComponents, terms, excitation: np.ndarray | None) -> np.ndarray:
    """Complex C[column, j] such that the un-ramped column is Re Σ_j z_j C[column, j].

    ``terms`` are :class:`ses_sim.subsystem.WaveTerm`; the rows are padded with zeros
    to a multiple of ``PHASOR_GROUP``.
    """
    k = components.wavenumber
    n_cols = -(-max(len(terms), 1) // PHASOR_GROUP) * PHASOR_GROUP
    coef = np.zeros((n_cols, components.n_components), dtype=np.complex128)
    for c, term in enumerate(terms):
        if term.kind == "elevation":
            coef[c] = np.exp(1j * k * term.x_m)
        elif term.kind == "area_integral":
            length = term.x_fwd_m - term.x_aft_m
            # ∫_{x_a}^{x_f} e^{ikx} dx = L e^{ik x_mid} sinc(kL/2); np.sinc(u) = sin(πu)/(πu)
            # is finite at k → 0, where the integral tends to L.
            coef[c] = term.beam_m * length * np.exp(1j * k * 0.5 * (term.x_aft_m + term.x_fwd_m)) * np.sinc(
                k * length / (2.0 * math.pi))
        elif term.kind == "excitation":
            if excitation is not None:
                coef[c] = excitation[:, term.dof]
        else:
            raise ValueError(f"wave term {term.name}: unknown kind {term.kind!r}")
    return coef


def wave_table(components: WaveComponents, speed_m_s: float, dt_s: float, n_steps: int,
               terms, excitation: np.ndarray | None, ramp_s: float, first_step: int = 0,
               coefficients: np.ndarray | None = None) -> WaveTable:
    """Precompute the wave terms of a run, or of a chunk of it, on the RK4 half-step grid.

    Parameters
    ----------
    components : WaveComponents
        The sea.
    speed_m_s : float
        Forward speed U [m/s] (constant over the run).
    dt_s : float
        Integrator time step [s]; the table step is dt/2.
    n_steps : int
        Number of integrator steps N; the table has 2N + 1 rows.
    first_step : int
        Step the table starts at (a chunk of a run): rows at ``t = (2 first_step + i) dt/2``.
        A multiple of ``CHUNK_STEP_MULTIPLE``, so that a run's chunks hold the same
        numbers, bit for bit, as one table of the whole run.
    terms : sequence of ses_sim.subsystem.WaveTerm
        The columns: elevations at body-frame x [m], integrals ∬ζ dS over
        rectangles of the water plane [m³], excitation forces by DOF.
    excitation : np.ndarray or None
        Complex per-unit-amplitude heave force [N/m] and pitch moment [N·m/m]
        at each component's wave frequency, shape (n_components, n_dof),
        ``e^{+iωt}``, referenced at x = 0; None gives zero forces.
    ramp_s : float
        Ramp duration [s]; 0 for none.
    coefficients : np.ndarray, optional
        ``column_coefficients(components, terms, excitation)`` if already made (the chunks
        of a run share them); else made here.

    Returns
    -------
    WaveTable
        Column j holds ``terms[j]``, multiplied by the ramp. Elevations are
        positive up. There are no rate columns (module docstring).
    """
    if dt_s <= 0.0 or n_steps < 0:
        raise ValueError("need dt_s > 0 and n_steps >= 0")
    if first_step % CHUNK_STEP_MULTIPLE:
        raise ValueError(f"first_step {first_step} is not a multiple of {CHUNK_STEP_MULTIPLE}")
    for term in terms:
        if term.kind == "area_integral" and not (term.x_fwd_m > term.x_aft_m and term.beam_m > 0.0):
            raise ValueError(f"wave term {term.name}: the rectangle needs x_fwd_m > x_aft_m and beam_m > 0")
    if excitation is not None:
        excitation = np.asarray(excitation, dtype=np.complex128)
        if excitation.ndim != 2 or excitation.shape[0] != components.n_components:
            raise ValueError(f"excitation must have shape ({components.n_components}, n_dof), "
                             f"got {excitation.shape}")

    h = 0.5 * dt_s
    n_time = 2 * n_steps + 1
    time = np.arange(2 * first_step, 2 * first_step + n_time) * h
    coef = column_coefficients(components, terms, excitation) if coefficients is None else coefficients
    columns = np.zeros((n_time, coef.shape[0]))
    if components.n_components:
        omega_e = encounter_frequency(components, speed_m_s)
        for c0 in range(0, coef.shape[0], PHASOR_GROUP):
            group = coef[c0 : c0 + PHASOR_GROUP]
            _phasor_sums(omega_e, components.amplitude, components.phase, np.ascontiguousarray(group.real),
                         np.ascontiguousarray(group.imag), h, 2 * first_step, columns, c0)
    if ramp_s > 0.0:
        # Only the rows inside the ramp (t < T_ramp, where r < 1) change.
        n_ramp = int(np.searchsorted(time, ramp_s))
        columns[:n_ramp] *= ramp(time[:n_ramp], ramp_s)[0][:, None]
    return WaveTable(time=time, columns=columns)
