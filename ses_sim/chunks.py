"""The time loop in chunks: the wave table made, and the logged rows handed out, chunk by chunk.

Glue between a layout's compiled ``integrate_steps`` (:mod:`ses_sim.integrator`) and a
run (:func:`ses_sim.run.simulate`, :func:`ses_sim.acss.simulate_acss`): the memory of a
run is then bounded by its chunk and the kernel window, not by its duration, and the
rows reach the log (and the caller) as each chunk ends. The records are those of one
call over the whole run, bit for bit (``tests/test_waves.py``, the ship;
``tests/test_acss_time_domain.py``, the barge).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from .integrator import STATUS_OK, VelocityHistory
from .waves import CHUNK_STEP_MULTIPLE

#: simulated time per chunk [s]: a 3-hour ship run's memory is then a few hundred MB, and a
#: killed run loses at most this much of its log
DEFAULT_CHUNK_S = 10.0


@dataclass(frozen=True)
class Chunk:
    """One integrated chunk.

    Attributes
    ----------
    status : the integrator's status at its end (``STATUS_OK`` unless the run stopped in it).
    steps : steps made.
    time_s : (n,) times of its logged samples [s].
    rows : (n, n_out) its logged output rows: a view of the loop's own buffer, which the next
        chunk overwrites (copy to keep them; a fresh array per chunk would cost its page faults).
    waves_s, integration_s : wall time making its wave table, and integrating it [s].
    """

    status: int
    steps: int
    time_s: np.ndarray
    rows: np.ndarray
    waves_s: float
    integration_s: float


def chunk_steps(chunk_s: float, duration_s: float, dt_s: float, log_every: int, n_steps: int) -> int:
    """Steps per chunk: about ``chunk_s`` of simulated time, a multiple of the wave table's
    re-evaluation rows and of the log step (so that every chunk starts on both)."""
    multiple = math.lcm(log_every, CHUNK_STEP_MULTIPLE)
    return min(max(1, round(min(chunk_s, duration_s) / dt_s / multiple)), -(-n_steps // multiple)) * multiple


def integrate_in_chunks(integrate_steps: Callable, y: np.ndarray, n_steps: int, dt_s: float, log_every: int,
                        steps_per_chunk: int, n_out: int, kernel_half: np.ndarray, radiation_ss: np.ndarray,
                        params: np.ndarray, wave_chunk: Callable[[int, int], np.ndarray]) -> Iterator[Chunk]:
    """Advance ``y`` in place over ``n_steps``, one chunk per item, until done or stopped.

    Parameters
    ----------
    integrate_steps : the layout's compiled loop (``model.code.integrate_steps``).
    y : the state at step 0, overwritten as the run goes.
    log_every : steps per logged sample; the last step of the run is logged too (a run of
        no steps is the one sample of its start).
    steps_per_chunk : from :func:`chunk_steps`.
    kernel_half : convolution kernel at half-step lags (one zero lag: no memory).
    wave_chunk : ``(first_step, n_steps) -> columns`` of the wave table for those steps.
    """
    n_dof = kernel_half.shape[1]
    velocity = VelocityHistory(n_dof, (kernel_half.shape[0] - 1) // 2, steps_per_chunk, log_every)
    rows = np.empty((steps_per_chunk // log_every + 1, n_out))
    n_done = n_logged = 0
    status = STATUS_OK
    while status == STATUS_OK and (n_done < n_steps or n_logged == 0):
        n_last = min(n_done + steps_per_chunk, n_steps)
        t_start = time.perf_counter()
        waves = wave_chunk(n_done, n_last - n_done)
        t_waves = time.perf_counter()
        base = velocity.make_room(n_done, n_last - n_done)
        status, steps, logged = integrate_steps(y, n_done - base, n_last - base, dt_s, waves, kernel_half,
                                                velocity.rows, radiation_ss, params, log_every, rows,
                                                n_last == n_steps)
        t_integrated = time.perf_counter()
        yield Chunk(int(status), int(steps), np.arange(n_logged, n_logged + logged) * (log_every * dt_s),
                    rows[:logged], t_waves - t_start, t_integrated - t_waves)
        n_logged += logged
        n_done += steps
