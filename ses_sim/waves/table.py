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

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np

from .components import WaveComponents, encounter_frequency

PHASOR_GROUP = 6
"""The table's width is a multiple of this many columns: its wave terms, then zero
columns (:func:`column_coefficients` pads the coefficients)."""

_BLOCK = 512
"""Half-steps of a block of the table.  At each block's first row the component
phasors are evaluated exactly (a cos and a sin each), so nothing accumulates from
block to block; the rows within come from the block's expansion
(:func:`_block_basis`).  Even, so that blocks start on whole steps."""

CHUNK_STEP_MULTIPLE = _BLOCK // 2
"""A chunk of a run's wave table starts at a multiple of this many steps: on a
block's first row, so that the chunks equal one table of the whole run."""

BASIS_TOLERANCE = 1e-12
"""Bound of the truncation of the block expansion (:func:`_block_basis`), relative
to Σ_j |a_j C_mj| of each column m: a row differs from the exact sum by at most
this share of it, beyond rounding.  The expansion's own rounding is ~1e-13 (eps
times the norm of the block's rotations); the measured departures from the exact
sums are ~1e-15 of Σ_j |a_j C_mj| (tests/test_waves.py)."""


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
    accumulate. The run's wave table sums the same series block by block
    (:func:`_block_sums`), tested against this.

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


def _block_basis(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Factors of the phasor rotations over one block: e^{iθ_j l} ≈ Σ_k P[l, k] Q[k, j], l < _BLOCK.

    With the block's centre c = (L − 1)/2, l' = l − c, the band's centre θ_c and
    half-width Δ, and u_j = (θ_j − θ_c)/Δ in [−1, 1], the Jacobi–Anger expansion
    e^{ixu} = Σ_k ε_k i^k J_k(x) T_k(u) (ε_0 = 1, else 2) gives::

        e^{iθ_j l} = e^{iθ_j c} e^{iθ_c l'} e^{iΔ l' u_j}
                   = Σ_k [ε_k i^k J_k(Δ l') e^{iθ_c l'}] [T_k(u_j) e^{iθ_j c}]

    A sea is a narrow band on the half-step grid (θ = ω_e dt/2 ≤ 0.15 where RK4
    resolves it), so Δ l' stays small and the series is short: it is cut at the K
    whose remainder, at most Σ_{k≥K} 2 (x/2)^k / k! with x = Δ L/2, is below
    :data:`BASIS_TOLERANCE`.  Then a block of rows costs about K (4 n_components + 2 L)
    multiply-adds per column instead of 2 L n_components (K = 45 for ses35's 400
    components at 5 ms).

    The factors are made of elementwise functions only, so they are the same numbers
    in every process: the sea's own frequencies would do with fewer terms (30 for
    ses35), but recompressing the product through QR and SVD gives factors that
    differ in their last bits with the BLAS thread count, and a run (or a study's case
    on another backend) would no longer repeat bit for bit.

    Parameters
    ----------
    theta : (n,) phasor rotation per table row ω_e h of each component [rad].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        ``(L, 2K)`` real basis [Re P, −Im P] (so that Re(P W) = basis · [Re W; Im W]),
        and the ``(K, n)`` real and imaginary parts of Q.
    """
    from scipy.special import jv

    lo, hi = float(theta.min()), float(theta.max())
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    c = 0.5 * (_BLOCK - 1)
    x = half * c
    # smallest K with the remainder bound 2 Σ_{k≥K} (x/2)^k/k! below the tolerance (the terms
    # fall at least geometrically, by x/2/(k+1) < 1/2, once k + 1 > x)
    k_max, term, tail = 0, 2.0, math.inf
    while tail > BASIS_TOLERANCE:
        k_max += 1
        term *= 0.5 * x / k_max
        ratio = 0.5 * x / (k_max + 1)
        tail = term / (1.0 - ratio) if ratio < 1.0 else math.inf
    k = np.arange(k_max)
    lag = np.arange(_BLOCK) - c
    weight = np.where(k == 0, 1.0, 2.0) * (1j ** k)
    p = weight * jv(k[None, :], half * lag[:, None]) * np.exp(1j * centre * lag)[:, None]
    u = (theta - centre) / half if half > 0.0 else np.zeros_like(theta)
    q = np.cos(np.outer(k, np.arccos(np.clip(u, -1.0, 1.0)))) * np.exp(1j * theta * c)
    return (np.ascontiguousarray(np.concatenate([p.real, -p.imag], axis=1)), np.ascontiguousarray(q.real),
            np.ascontiguousarray(q.imag))


@functools.lru_cache(maxsize=8)
def _basis_of(theta_bytes: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return _block_basis(np.frombuffer(theta_bytes))


def _cached_basis(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_block_basis` of ``theta``, made once per sea and step (a run's chunks share it)."""
    return _basis_of(np.ascontiguousarray(theta, dtype=np.float64).tobytes())


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _block_sums(omega_e: np.ndarray, amplitude: np.ndarray, phase: np.ndarray, coef_re: np.ndarray,
                coef_im: np.ndarray, h: float, i_first: int, basis: np.ndarray, q_re: np.ndarray,
                q_im: np.ndarray, out: np.ndarray) -> None:
    """out[i, m] = Re Σ_j a_j e^{i(ω_ej t_i + ε_j)} C[m, j], t_i = (i_first + i)·h, block by block.

    ``i_first`` is a multiple of _BLOCK.  At the first row of each block, t_0, the
    phasors z_j = a_j e^{i(ω_ej t_0 + ε_j)} are exact; with g_mj = z_j C[m, j] and
    the factors of :func:`_block_basis`, the block's rows are
    Re Σ_k P[l, k] W[k, m] with W = Q g: two small products instead of a sum over
    the components per row.  Each row depends only on its block's first time and
    its place in the block, so a table made in chunks holds the whole table's
    numbers bit for bit.
    """
    n_time, n_cols = out.shape
    n_comp = omega_e.size
    rank = q_re.shape[0]
    g_re = np.empty((n_cols, n_comp))
    g_im = np.empty((n_cols, n_comp))
    w = np.empty((n_cols, 2 * rank))
    for i0 in range(0, n_time, _BLOCK):
        t0 = (i_first + i0) * h
        for j in range(n_comp):
            arg = omega_e[j] * t0 + phase[j]
            zr = amplitude[j] * math.cos(arg)
            zi = amplitude[j] * math.sin(arg)
            for m in range(n_cols):
                g_re[m, j] = zr * coef_re[m, j] - zi * coef_im[m, j]
                g_im[m, j] = zr * coef_im[m, j] + zi * coef_re[m, j]
        for m in range(n_cols):
            for k in range(rank):
                sr = 0.0
                si = 0.0
                for j in range(n_comp):
                    sr += q_re[k, j] * g_re[m, j] - q_im[k, j] * g_im[m, j]
                    si += q_re[k, j] * g_im[m, j] + q_im[k, j] * g_re[m, j]
                w[m, k] = sr
                w[m, rank + k] = si
        for l in range(min(_BLOCK, n_time - i0)):
            for m in range(n_cols):
                s = 0.0
                for k in range(2 * rank):
                    s += basis[l, k] * w[m, k]
                out[i0 + l, m] = s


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
               coefficients: np.ndarray | None = None, out: np.ndarray | None = None) -> WaveTable:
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
    out : np.ndarray, optional
        Array of at least 2N + 1 rows and the table's columns to hold them (a run's, reused
        from chunk to chunk); else a new one.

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
    if out is None:
        columns = np.zeros((n_time, coef.shape[0]))
    else:
        columns = out[:n_time]
        columns[:] = 0.0
    if components.n_components:
        omega_e = encounter_frequency(components, speed_m_s)
        used = coef[: len(terms)]  # the padding columns stay zero
        _block_sums(omega_e, components.amplitude, components.phase, np.ascontiguousarray(used.real),
                    np.ascontiguousarray(used.imag), h, 2 * first_step, *_cached_basis(omega_e * h),
                    columns[:, : len(terms)])
    if ramp_s > 0.0:
        # Only the rows inside the ramp (t < T_ramp, where r < 1) change.
        n_ramp = int(np.searchsorted(time, ramp_s))
        columns[:n_ramp] *= ramp(time[:n_ramp], ramp_s)[0][:, None]
    return WaveTable(time=time, columns=columns)
