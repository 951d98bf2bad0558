"""Fixed-step classic Runge–Kutta 4 with the Cummins convolution, in numba.

The radiation memory ``∫₀ᵗ K(t−τ) η̇(τ) dτ`` is a trapezoid sum over the velocity
history stored at the step points, re-evaluated at every stage time ``t_n + c·dt``
(c = 0, ½, 1) with the kernel sampled at half steps, and closed at the stage's own
velocity (``h_mem`` of the radiation subsystem, :mod:`ses_sim.subsystems.radiation`). That makes the memory term
second order in dt; a sum frozen at ``t_n`` for all four stages would be first order.

With a state-space realisation of the radiation instead, the kernel passed is a
single zero lag (the history sum vanishes) and the realisation's states ride in
``y``, integrated by the same four stages.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Status codes of integrate_steps; the limits of the layout follow STATUS_FIRST_LIMIT
# (their messages: ses_sim.assembly.Layout.status_messages).
STATUS_OK = 0
STATUS_NOT_FINITE = 1
STATUS_FIRST_LIMIT = 2


@njit(cache=True, error_model="numpy")
def memory_history_sum(kernel_half: np.ndarray, velocity: np.ndarray, n: int, q: int, dt: float, out: np.ndarray) -> None:
    """History part of the convolution at the stage time ``t_n + q·dt/2``.

    Parameters
    ----------
    kernel_half : K at lags ``m·dt/2``, shape (n_lag, n_dof, n_dof) [N/m/s, ...].
    velocity : velocity history at the step points from step 0 of this call's numbering, shape (≥ n + 1, n_dof).
    n : index of the current step start.
    q : stage offset in half steps (0, 1 or 2).
    dt : time step [s].
    out : result, length n_dof.

    Returns, in ``out``, ``dt Σ_j w_j K(t − t_j) η̇_j + (q dt/4) K(q dt/2) η̇_n``, the
    trapezoid over ``[0, t_n]`` plus the history end of the last partial interval.
    """
    n_dof = out.shape[0]
    for i in range(n_dof):
        out[i] = 0.0
    n_lag = kernel_half.shape[0]
    if n_lag < 2:
        return
    j_first = max(0, n - (n_lag - 1 - q) // 2)
    # dt Σ over all points with unit weight (branch-free: this is the hot loop),
    # then the trapezoid's half weights at both ends and the partial interval
    for j in range(j_first, n + 1):
        lag = 2 * (n - j) + q
        for i in range(n_dof):
            acc = 0.0
            for k in range(n_dof):
                acc += kernel_half[lag, i, k] * velocity[j, k]
            out[i] += acc
    end_weight = 0.25 * q * dt - (0.5 * dt if j_first < n else dt)
    for i in range(n_dof):
        out[i] *= dt
        for k in range(n_dof):
            out[i] += end_weight * kernel_half[q, i, k] * velocity[n, k]
            if j_first < n:
                out[i] -= 0.5 * dt * kernel_half[2 * (n - j_first) + q, i, k] * velocity[j_first, k]


class VelocityHistory:
    """The DOF velocity history the convolution reads, kept over the kernel's window only.

    ``rows`` holds steps ``base`` on; a run calls :meth:`make_room` before each chunk and
    passes step numbers less ``base`` to ``integrate_steps``. The memory then grows with
    the chunk and the kernel window, not with the run (a 3-hour run at 5 ms stored
    35 MB of velocities). ``base`` stays a multiple of ``log_every``, so the log
    samples fall on the same steps, and at least the window behind the chunk's first
    step, so the history sums are the same bit for bit.

    Parameters
    ----------
    n_dof : velocities per step.
    window_steps : steps the history sums reach back (``(n_lag − 1) // 2`` of the kernel).
    chunk_steps : the most steps of one call.
    log_every : steps per logged sample.
    """

    def __init__(self, n_dof: int, window_steps: int, chunk_steps: int, log_every: int) -> None:
        self.window_steps = int(window_steps)
        self.log_every = int(log_every)
        self.rows = np.zeros((self.window_steps + self.log_every + int(chunk_steps) + 1, n_dof))
        self.base = 0

    def make_room(self, n_first: int, n_steps: int) -> int:
        """Slide the rows so that steps ``n_first − window`` to ``n_first + n_steps`` fit; returns ``base``."""
        if n_first + n_steps - self.base < self.rows.shape[0]:
            return self.base
        base = max(0, (n_first - self.window_steps) // self.log_every * self.log_every)
        kept = n_first + 1 - base
        self.rows[:kept] = self.rows[base - self.base:n_first + 1 - self.base]
        self.base = base
        if n_first + n_steps - base >= self.rows.shape[0]:
            raise ValueError(f"VelocityHistory: {n_steps} steps are more than the chunk it was made for")
        return base


def integrate_steps(
    y: np.ndarray,
    n_first: int,
    n_last: int,
    dt: float,
    waves: np.ndarray,
    kernel_half: np.ndarray,
    velocity: np.ndarray,
    radiation_ss: np.ndarray,
    P: np.ndarray,
    log_every: int,
    log_out: np.ndarray,
    log_end: bool,
) -> tuple[int, int, int]:
    """Advance ``y`` in place from step ``n_first`` to ``n_last`` (exclusive).

    This is the source of the loop, not a compiled function: :mod:`ses_sim.assembly`
    compiles it into the generated module of each layout, beside that layout's
    ``evaluate``, ``rates``, ``store_velocity`` and ``check_limits`` (which it calls by name).

    Parameters
    ----------
    y : state at step ``n_first`` (overwritten with the state at the end).
    waves : wave table rows at half steps from step ``n_first`` on: row
        ``2 (n − n_first) + q`` at ``t_n + q dt/2``.
    kernel_half : kernel at half-step lags (shape (1, n_dof, n_dof) of zeros: no memory).
    velocity : velocity history (rows up to ``n_first`` filled, reaching back over the kernel window;
        this call fills more): :attr:`VelocityHistory.rows`.
    radiation_ss : state-space radiation system matrix (the radiation subsystem).
    P : packed parameters of the layout.
    log_every : log the output row at the start of every ``log_every``-th step.
    log_out : rows for the logged samples of this call.
    log_end : also log step ``n_last`` (true for the last call of a run; otherwise
        the next call logs it as its first step).

    Returns
    -------
    (status, steps done, samples logged); a status other than ``STATUS_OK`` stops
    the run: a state that is not finite, or a limit of the layout left at the step
    start (that row is in the log when the step is a log step).
    """
    n_dof = velocity.shape[1]
    n_state = y.shape[0]
    k1 = np.empty(n_state)
    k2 = np.empty(n_state)
    k3 = np.empty(n_state)
    k4 = np.empty(n_state)
    ys = np.empty(n_state)
    o = np.empty(log_out.shape[1])
    s0 = np.empty(n_dof)
    s_half = np.empty(n_dof)
    s1 = np.empty(n_dof)
    n_logged = 0
    # the q = 0 history sum ends at velocity[n]: make it the state's own
    store_velocity(y, velocity, n_first)
    for n in range(n_first, n_last + 1):
        if n == n_last and not log_end:
            break
        memory_history_sum(kernel_half, velocity, n, 0, dt, s0)
        row = 2 * (n - n_first)
        evaluate(y, waves[row], s0, 0.0, radiation_ss, P, k1, o)
        if n % log_every == 0:
            log_out[n_logged, :] = o
            n_logged += 1
        status = check_limits(o, P)
        if status != STATUS_OK:
            return status, n - n_first, n_logged
        if n == n_last:
            break
        memory_history_sum(kernel_half, velocity, n, 1, dt, s_half)
        memory_history_sum(kernel_half, velocity, n, 2, dt, s1)
        for i in range(n_state):
            ys[i] = y[i] + 0.5 * dt * k1[i]
        rates(ys, waves[row + 1], s_half, 0.25 * dt, radiation_ss, P, k2)
        for i in range(n_state):
            ys[i] = y[i] + 0.5 * dt * k2[i]
        rates(ys, waves[row + 1], s_half, 0.25 * dt, radiation_ss, P, k3)
        for i in range(n_state):
            ys[i] = y[i] + dt * k3[i]
        rates(ys, waves[row + 2], s1, 0.5 * dt, radiation_ss, P, k4)
        for i in range(n_state):
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        store_velocity(y, velocity, n + 1)
        for i in range(n_state):
            if not np.isfinite(y[i]):
                return STATUS_NOT_FINITE, n + 1 - n_first, n_logged
    return STATUS_OK, n_last - n_first, n_logged
