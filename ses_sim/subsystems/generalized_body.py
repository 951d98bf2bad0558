"""A body with generalized DOFs: rigid motions and the water-surface modes inside its cushions.

The Cummins equation of every DOF of a coupled BEM solve
(:mod:`ses_sim.hydro.cushion_modes`): the rigid heave, roll and pitch of an air-cushion
supported structure and the generalized modes of its inner water surface, which are
massless but carry the water's added mass (docs/model.md, "Cushion modes"):

``(M + A∞) q̈ = F_exc(t) − C_hs q − ∫₀ᵗ K(t−τ) q̇(τ) dτ + Σ_c (p_c − p_c0) v_c``

``C_hs`` is the hydrostatic stiffness of the walls and of the modes (ρg∫f_i f_j dS);
the air term is each cushion's contribution to the summed signal ``force_<state>``
(:mod:`ses_sim.subsystems.closed_cushion`); the memory is the direct convolution of
the integrator with the kernels of the coupled ``B(ω)``, or (``memory="state-space"``)
the common-pole realisation of :func:`ses_sim.hydro.matrix_fit.fit_memory_matrix`,
its states the run-time sized block at the end of ``y``. A DOF's force and
acceleration are each one stage over a tuple of signals, so the number of modes comes
from the data, not from the code.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..hydro.acss_barge import barge_of
from ..subsystem import Channel, Contribution, Limit, Stage, State, Subsystem, WaveTerm, kernel, row_dot

#: names and units of the rigid DOFs, by the BEM's DOF name
RIGID = {
    "Heave": ("heave", "m", "heave_velocity", "m/s", "up positive"),
    "Roll": ("roll", "rad", "roll_rate", "rad/s", "port side up positive"),
    "Pitch": ("pitch", "rad", "pitch_rate", "rad/s", "bow down positive"),
}


def dof_states(dof: str) -> tuple[str, str]:
    """The position and velocity state names of a DOF of the BEM data."""
    if dof in RIGID:
        return RIGID[dof][0], RIGID[dof][2]
    return f"mode_{dof}", f"mode_{dof}_rate"


def acceleration_signal(dof: str) -> str:
    position, _ = dof_states(dof)
    return f"{position}_acceleration"


def force_sum(dof: str) -> str:
    """The summed generalized force on a DOF [N, N m]; other subsystems contribute to it."""
    return f"force_{dof_states(dof)[0]}"


@kernel
def restoring_force(P, offset: int, positions) -> float:
    """Hydrostatic force of one DOF, ``−Σ_j C_kj q_j`` [N, N m]."""
    return -row_dot(P, offset, positions)


@kernel
def memory_force(memory_history, index: float, h_mem: float, P, offset: int, velocities) -> float:
    """Radiation memory of one DOF, ``−∫ K_kj q̇_j``: the integrator's history sum closed by this stage's
    velocities with weight ``h_mem`` (as :func:`ses_sim.subsystems.radiation.radiation_force` does)."""
    return -(memory_history[int(index)] + h_mem * row_dot(P, offset, velocities))


@kernel
def memory_state_space(memory_history, index: float, radiation_ss, y, dy, offset: int, block: float,
                       velocities) -> float:
    """Radiation memory of DOF k from the common-pole realisation; writes the rates of the states DOF k's
    velocity drives into ``dy[offset:]``.

    ``radiation_ss = [[A_r, B_r], [C_r, D_r]]`` (:meth:`ses_sim.hydro.matrix_fit.MatrixRealization.packed`):
    input DOF k drives states ``k·block ... (k+1)·block − 1`` only, through ``B_r[:, k]``, and
    ``A_r`` is the pole block (1 × 1 and 2 × 2: bandwidth 1) once per input, so only that band
    is visited. The force is ``−(S_k + C_r[k] x + D_r[k] q̇)``, ``S_k`` the integrator's
    history sum (zero in a run: a single zero-lag kernel; the linearisation's memory input).
    With no states (``radiation_ss`` of n_dof rows) it is ``−S_k``.
    """
    k = int(index)
    n = len(velocities)
    n_s = radiation_ss.shape[0] - n
    f = memory_history[k]
    if n_s <= 0:
        return -f
    m = int(block)
    lo = k * m
    v = velocities[k]
    for i in range(lo, lo + m):
        acc = radiation_ss[i, n_s + k] * v
        for j in range(max(lo, i - 1), min(lo + m, i + 2)):
            acc += radiation_ss[i, j] * y[offset + j]
        dy[offset + i] = acc
    row = n_s + k
    for i in range(n_s):
        f += radiation_ss[row, i] * y[offset + i]
    for j in range(n):
        f += radiation_ss[row, n_s + j] * velocities[j]
    return -f


#: the barge's radiation memory: the integrator's convolution, or the common-pole state space
MEMORY_KINDS = ("convolution", "state-space")


class GeneralizedBody(Subsystem):
    """The rigid body and the cushion modes of a coupled BEM dataset.

    Parameters
    ----------
    data : xarray.Dataset
        From :func:`ses_sim.hydro.cushion_modes.solve_cushion_modes` (or
        :func:`~ses_sim.hydro.cushion_modes.select_modes`,
        :func:`~ses_sim.hydro.cushion_modes.without_modes`): ``mass``,
        ``added_mass_inf``, ``hydrostatic_stiffness`` over its DOFs.
    kernel_at_zero : (n, n) array
        K(0) of the coupled kernels, for the memory's closing term [N s/m ...] (convolution).
    memory : {"convolution", "state-space"}
        The convolution of the integrator, or the states of ``realization`` (run-time sized,
        passed as ``radiation_ss``).
    realization : MatrixRealization, optional
        :func:`ses_sim.hydro.matrix_fit.fit_memory_matrix` of the data (state-space).
    """

    name = "body"

    def __init__(self, data: xr.Dataset, kernel_at_zero: np.ndarray, memory: str = "convolution",
                 realization=None) -> None:
        super().__init__(None)
        if memory not in MEMORY_KINDS:
            raise ValueError(f"memory must be one of {MEMORY_KINDS}, got {memory!r}")
        self.memory = memory
        self.runtime_sized_states = memory == "state-space"
        self.memory_block = 0 if realization is None else realization.order
        if self.runtime_sized_states and (realization is None or realization.dofs != tuple(
                str(d) for d in data.radiating_dof.values)):
            raise ValueError("memory='state-space' needs the data's memory-matrix realization, in its DOF order")
        self.dofs = tuple(str(d) for d in data.radiating_dof.values)
        n = len(self.dofs)
        dims = ("influenced_dof", "radiating_dof")
        total = (data["mass"] + data["added_mass_inf"]).transpose(*dims).values
        self.minv = np.linalg.inv(total)
        self.stiffness = data["hydrostatic_stiffness"].transpose(*dims).values
        self.kernel_at_zero = np.asarray(kernel_at_zero, dtype=float).reshape(n, n)
        self.dof_velocities = tuple(dof_states(d)[1] for d in self.dofs)
        barge = barge_of(data)
        self.max_motion = {"Heave": barge.draft_m, "Pitch": barge.draft_m / (barge.length_m / 2),
                           "Roll": barge.draft_m / (barge.beam_m / 2)}

    @property
    def positions(self) -> tuple[str, ...]:
        return tuple(dof_states(d)[0] for d in self.dofs)

    def states(self):
        out = []
        for d in self.dofs:
            position, velocity = dof_states(d)
            units, rate_units, sense = (RIGID[d][1], RIGID[d][3], RIGID[d][4]) if d in RIGID else (
                "m", "m/s", "amplitude of the water-surface mode, up positive")
            out.append(State(position, units, f"{d} {sense}", velocity))
            out.append(State(velocity, rate_units, f"rate of {position}", acceleration_signal(d)))
        return tuple(out)

    def parameters(self):
        out = {}
        for k, d in enumerate(self.dofs):
            out[f"minv_{k}"] = self.minv[k]
            out[f"stiffness_{k}"] = self.stiffness[k]
            out[f"k0_{k}"] = self.kernel_at_zero[k]
            out[f"index_{k}"] = float(k)
        out["memory_block"] = float(self.memory_block)
        return out

    def stages(self):
        positions = self.positions
        velocities = self.dof_velocities
        forces = tuple(force_sum(d) for d in self.dofs)
        out = []
        for k, d in enumerate(self.dofs):
            position = dof_states(d)[0]
            out.append(Stage(restoring_force, (f"P@stiffness_{k}", positions), (f"f_hydrostatic_{position}",)))
            if self.memory == "state-space":
                out.append(Stage(memory_state_space, ("rt.memory_history", f"p.index_{k}", "rt.radiation_ss", "rt.y",
                                                      "rt.dy", "offset.runtime", "p.memory_block", velocities),
                                 (f"f_radiation_{position}",)))
            else:
                out.append(Stage(memory_force, ("rt.memory_history", f"p.index_{k}", "rt.h_mem", f"P@k0_{k}",
                                                velocities), (f"f_radiation_{position}",)))
            out.append(Stage(row_dot, (f"P@minv_{k}", forces), (acceleration_signal(d),)))
        return tuple(out)

    def sums(self):
        return tuple(force_sum(d) for d in self.dofs)

    def contributions(self):
        out = []
        for d in self.dofs:
            position = dof_states(d)[0]
            out += [Contribution(f"f_excitation_{position}", force_sum(d)),
                    Contribution(f"f_hydrostatic_{position}", force_sum(d)),
                    Contribution(f"f_radiation_{position}", force_sum(d))]
        return tuple(out)

    def wave_terms(self):
        return (WaveTerm("wave_origin", "elevation", x_m=0.0),) + tuple(
            WaveTerm(f"f_excitation_{dof_states(d)[0]}", "excitation", dof=k) for k, d in enumerate(self.dofs))

    def channels(self):
        out = [Channel("wave_origin", "m", "incident wave elevation at the origin", "waves")]
        for d in self.dofs:
            position, velocity = dof_states(d)
            panel = "motions" if d in RIGID else "modes"
            units = RIGID[d][1] if d in RIGID else "m"
            out.append(Channel(position, units, f"{d} from rest", panel))
            if d in RIGID:
                out.append(Channel(acceleration_signal(d), units + "/s^2", f"{d} acceleration", "accelerations"))
        return tuple(out)

    def panels(self):
        return {"modes": "water-surface modes inside the cushions"}

    def limits(self):
        # the linear model's range: no motion alone may lift a wall's bottom to the waterline
        # (heave by the draft, pitch and roll by the draft over the half length or beam)
        return tuple(Limit(RIGID[d][0], f"the {RIGID[d][0]} left the physical range (|{RIGID[d][0]}| > "
                                        f"{self.max_motion[d]:.3g} {RIGID[d][1]}, where the walls would leave "
                                        "the water): a smaller sea or start", max_abs=self.max_motion[d])
                     for d in self.dofs if d in RIGID)
