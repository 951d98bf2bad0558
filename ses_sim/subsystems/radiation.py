"""Radiation: the hull's frequency-dependent radiation force (Cummins 1962; Ogilvie 1964).

``F_rad = −B∞(U) η̇ − C∞(U) η − ∫₀ᵗ K(t−τ) η̇(τ) dτ`` (A∞ is on the rigid body's
mass side). The memory comes one of two ways, each zero when the other is used:

* direct convolution, ``S + h K(0) η̇``: the integrator sums the stored velocity
  history ``S`` for each Runge–Kutta stage (``memory_history``), and the stage's own
  velocity closes it with weight ``h_mem``, so the convolution is not frozen across
  the stages;
* a state-space realisation ``ẋ = A_r x + B_r η̇``, ``F = C_r x + D_r η̇``, packed as
  ``radiation_ss = [[A_r, B_r], [C_r, D_r]]``. Its states are the run-time sized
  block at the end of ``y``: their number comes from the fit.
"""

from __future__ import annotations

import numpy as np

from ..subsystem import Channel, Contribution, Stage, Subsystem, kernel


@kernel
def radiation_force(memory_history, h_mem: float, radiation_ss, y, dy, offset: int, a_bandwidth: float,
                    k0: float, k1: float, k2: float, k3: float, b0: float, b1: float, b2: float, b3: float,
                    c0: float, c1: float, c2: float, c3: float, heave: float, pitch: float,
                    v3: float, v5: float) -> tuple[float, float]:
    """Radiation force [N] and moment [N m]; writes the state-space derivatives into ``dy[offset:]``.

    ``k*``, ``b*``, ``c*`` are K(0), B∞ and C∞, row-major. ``A_r`` is visited only
    within ``a_bandwidth`` of its diagonal, where its non-zero entries are (a vector
    fit gives 1 × 1 and 2 × 2 blocks: bandwidth 1), in the same order as the full
    row, so the sums are those of the dense product bit for bit.
    """
    bw = int(a_bandwidth)
    f3 = -(memory_history[0] + h_mem * (k0 * v3 + k1 * v5) + b0 * v3 + b1 * v5 + c0 * heave + c1 * pitch)
    f5 = -(memory_history[1] + h_mem * (k2 * v3 + k3 * v5) + b2 * v3 + b3 * v5 + c2 * heave + c3 * pitch)
    n_s = radiation_ss.shape[0] - 2
    # one pass over the states: each state's rate, and its share of the two forces
    # (summed in the same order as the full products, so bit for bit the same)
    f_ss3 = radiation_ss[n_s, n_s] * v3 + radiation_ss[n_s, n_s + 1] * v5
    f_ss5 = radiation_ss[n_s + 1, n_s] * v3 + radiation_ss[n_s + 1, n_s + 1] * v5
    for i in range(n_s):
        acc = radiation_ss[i, n_s] * v3 + radiation_ss[i, n_s + 1] * v5
        for k in range(max(0, i - bw), min(n_s, i + bw + 1)):
            acc += radiation_ss[i, k] * y[offset + k]
        dy[offset + i] = acc
        x = y[offset + i]
        f_ss3 += radiation_ss[n_s, i] * x
        f_ss5 += radiation_ss[n_s + 1, i] * x
    return f3 - f_ss3, f5 - f_ss5


class Radiation(Subsystem):
    name = "radiation"
    runtime_sized_states = True

    def parameters(self):
        # K(0), B∞(U), C∞(U) and the bandwidth of A_r: set when the hull hydrodynamics are attached
        return {"k0": np.zeros(4), "b_inf": np.zeros(4), "c_inf": np.zeros(4), "a_bandwidth": 0.0}

    def stages(self):
        return (Stage(radiation_force, ("rt.memory_history", "rt.h_mem", "rt.radiation_ss", "rt.y", "rt.dy",
                                        "offset.runtime", "p.a_bandwidth",
                                        *(f"p.{n}[{k}]" for n in ("k0", "b_inf", "c_inf") for k in range(4)),
                                        "heave", "pitch", "heave_velocity", "pitch_rate"),
                      ("f_radiation_heave", "f_radiation_pitch")),)

    def contributions(self):
        return (Contribution("f_radiation_heave", "force_heave"), Contribution("f_radiation_pitch", "force_pitch"))

    def channels(self):
        return (Channel("f_radiation_heave", "N", "radiation force −B∞η̇ − C∞η − ∫K η̇ (A∞ on the left)", "forces"),
                Channel("f_radiation_pitch", "N m", "radiation moment", "moments"))


def bandwidth(radiation_ss: np.ndarray) -> int:
    """Largest distance from the diagonal of a non-zero entry of ``A_r`` in ``[[A_r, B_r], [C_r, D_r]]``."""
    n_s = radiation_ss.shape[0] - 2
    rows, cols = np.nonzero(radiation_ss[:n_s, :n_s])
    return int(np.max(np.abs(rows - cols), initial=0))


def make(vessel) -> list[Subsystem]:
    return [Radiation(vessel)]
