"""The subsystem contract: what every physical subsystem of the craft declares.

In the spirit of OpenFAST's module framework, a subsystem (rigid body, hull
hydrostatics, radiation, excitation, cushion plenum, bag plenum, a fan, the bow
fingers, the stern bag, a ride-control valve, ...) is one module that declares

* its continuous **states** (name, units, and the signal that is their derivative);
* its **parameters**, packed from its own config section;
* its **stages**: numba kernels, each reading parameters and input *signals* and
  returning output signals (scalar in, tuple out);
* its **channels**: the signals it logs, with units and a plot panel;
* its **contributions** to summed signals (forces on the hull, air mass flows
  into a plenum), so that a new subsystem adds a force or a flow without editing
  the subsystem that receives it;
* the **wave terms** it needs from the sea (elevations, cushion integrals,
  excitation forces);
* its part of the **static equilibrium**: unknowns, residuals and rest states.

:mod:`ses_sim.assembly` derives the state layout, the parameter vector, the wave
table's columns, the log channel table and a flat, generated right-hand side from
these declarations. Signals are plain names in one namespace: a state's name, a
wave term's name, a stage output or a sum. See ``docs/model.md`` ("Subsystems")
for how to add one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Mapping

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from .config import Vessel


kernel = njit(error_model="numpy")
"""Decorator of a stage kernel: numba, without a cache of its own.

A kernel is compiled into the generated module of each layout
(:func:`ses_sim.assembly.compile_layout`), which is cached under a hash of every
source it depends on. A kernel cached on its own would be re-validated against its
own file only, and keep a stale copy of any helper of another module it calls.
Helpers that kernels call (:mod:`ses_sim.plenum`) may keep ``cache=True`` as long as
they call no numba function of another module.
"""


@kernel
def row_dot(P, offset: int, values) -> float:
    """``Σ_j P[offset + j] values[j]``: a packed parameter row times a tuple of signals (a stage's
    vector argument), the flat loop the generated right-hand side inlines."""
    acc = 0.0
    for j in range(len(values)):
        acc += P[offset + j] * values[j]
    return acc


@dataclass(frozen=True)
class State:
    """A continuous state. ``derivative`` names the signal that is its time derivative."""

    name: str
    units: str
    description: str
    derivative: str


@dataclass(frozen=True)
class Channel:
    """A logged signal: its name, units, description and the plot panel it belongs to."""

    name: str
    units: str
    description: str
    panel: str


@dataclass(frozen=True)
class Stage:
    """One numba kernel of a subsystem.

    The kernel is called as ``kernel(*args)`` and returns ``outputs`` (a tuple when
    there are several, a float when there is one). Each entry of ``args`` is

    * ``"p.NAME"``: the subsystem's scalar parameter NAME, or ``"p.NAME[k]"`` its
      entry k;
    * ``"P@NAME"``: two arguments, the whole parameter vector and the offset of
      the array parameter NAME in it (for tables: no array slicing in the hot path);
    * ``"W@PREFIX"``: two arguments, the wave row and a tuple of the columns of the
      subsystem's wave terms whose names start with PREFIX, in declaration order
      (a term per station of a hull, however many);
    * ``"rt.NAME"``: a run-time argument of the right-hand side: ``y``, ``dy``,
      ``memory_history``, ``h_mem``, ``radiation_ss``;
    * ``"offset.NAME"``: the index in ``y`` of the subsystem's state NAME;
    * a tuple of signal names: one argument, the tuple of their values (a vector of
      signals whose length comes from the configuration, e.g. one per DOF);
    * any other string: a signal.
    """

    kernel: Callable
    args: tuple[str | tuple[str, ...], ...]
    outputs: tuple[str, ...]


@dataclass(frozen=True)
class Contribution:
    """``sign × signal`` is added to the summed signal ``to`` (in declaration order)."""

    signal: str
    to: str
    sign: float = 1.0


@dataclass(frozen=True)
class WaveTerm:
    """A wave term the subsystem reads as the signal ``name``.

    ``kind`` is ``"elevation"`` (at body-fixed ``x_m``), ``"area_integral"``
    (∬ ζ dS over the rectangle ``x_aft_m .. x_fwd_m`` × ``beam_m``) or
    ``"excitation"`` (the hull's wave force in DOF ``dof``, 0 heave, 1 pitch).
    """

    name: str
    kind: str
    x_m: float = 0.0
    x_aft_m: float = 0.0
    x_fwd_m: float = 0.0
    beam_m: float = 0.0
    dof: int = 0

    def key(self) -> tuple:
        """What makes two terms the same column."""
        if self.kind == "elevation":
            return (self.kind, self.x_m)
        if self.kind == "area_integral":
            return (self.kind, self.x_aft_m, self.x_fwd_m, self.beam_m)
        return (self.kind, self.dof)


@dataclass(frozen=True)
class Limit:
    """A physical range the run must stay in: ``|signal| <= max_abs`` and ``signal > P[min_param]``.

    ``signal`` is a logged channel (the check reads the output row); ``min_param`` a
    qualified parameter name (``"cushion.v_min"``); ``message`` names the cause when
    the run stops there.
    """

    signal: str
    message: str
    max_abs: float | None = None
    min_param: str | None = None


@dataclass(frozen=True)
class Unknown:
    """An unknown of the static equilibrium: its name, scale and initial guess (in its units)."""

    name: str
    scale: float
    guess: float


@dataclass
class EquilibriumTrial:
    """What a subsystem sees of a trial point of the equilibrium search.

    Attributes
    ----------
    unknowns : the trial values of every subsystem's unknowns, by name.
    outputs : channels of a first evaluation at this trial with every state zero,
        by name (volumes, gaps); empty while parameters are being set.
    """

    unknowns: Mapping[str, float]
    outputs: Mapping[str, float] = field(default_factory=dict)


class Subsystem:
    """Base class of the subsystem declarations; a subclass overrides what it has.

    Attributes
    ----------
    name : unique name in the craft; parameters are addressed as ``name.param``.
    vessel : the configuration the instance was made from.
    """

    name: str = ""
    #: the states whose rates are the DOF velocities (declared by the rigid body only)
    dof_velocities: tuple[str, ...] = ()
    #: a state block of run-time size (the radiation fit), placed last in ``y``
    runtime_sized_states: bool = False

    def __init__(self, vessel: "Vessel", name: str | None = None) -> None:
        self.vessel = vessel
        if name is not None:
            self.name = name

    # --- declarations ----------------------------------------------------------
    def states(self) -> tuple[State, ...]:
        return ()

    def parameters(self) -> dict[str, float | np.ndarray]:
        """Packed parameters by name, from the config [SI units]."""
        return {}

    def stages(self) -> tuple[Stage, ...]:
        return ()

    def channels(self) -> tuple[Channel, ...]:
        return ()

    def contributions(self) -> tuple[Contribution, ...]:
        return ()

    def sums(self) -> tuple[str, ...]:
        """Summed signals this subsystem owns (zero when nothing contributes)."""
        return ()

    def limits(self) -> tuple[Limit, ...]:
        """The physical range of the run, checked at every step."""
        return ()

    def wave_terms(self) -> tuple[WaveTerm, ...]:
        return ()

    def panels(self) -> dict[str, str]:
        """Plot panels this subsystem adds: key -> title."""
        return {}

    # --- static equilibrium ----------------------------------------------------
    def unknowns(self) -> tuple[Unknown, ...]:
        return ()

    def equilibrium_parameters(self, trial: EquilibriumTrial) -> dict[str, float | np.ndarray]:
        """Parameters that depend on the trial unknowns (e.g. the buoyancy at the trial draft)."""
        return {}

    def rest_state(self, trial: EquilibriumTrial) -> dict[str, float]:
        """Values of this subsystem's states at rest; states not named rest at zero."""
        return {}

    def residuals(self, trial: EquilibriumTrial, derivative: Mapping[str, float]) -> tuple[float, ...]:
        """Scaled residuals, one per unknown; ``derivative`` maps state name to its rate at rest."""
        return ()

    def after_equilibrium(self, trial: EquilibriumTrial) -> dict[str, float | np.ndarray]:
        """Parameters set once the equilibrium is known (e.g. stopping thresholds)."""
        return {}
