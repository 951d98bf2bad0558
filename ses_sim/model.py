"""Assembly of one craft: its subsystems, their layout, packed parameters and compiled code.

This is glue: the physics lives in the subsystem modules (:mod:`ses_sim.subsystems`),
the layout and the generated right-hand side in :mod:`ses_sim.assembly`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import ModuleType
from typing import Mapping

import numpy as np

from .assembly import Layout, compile_layout
from .config import Vessel
from .subsystems import subsystems_of


@dataclass(frozen=True)
class CraftModel:
    """One craft ready for the time loop.

    Attributes
    ----------
    vessel : the configuration it was built from.
    layout : states, parameters, wave columns and channels of its subsystems.
    params : packed parameters (addressed by ``"subsystem.param"`` through the layout).
    """

    vessel: Vessel
    layout: Layout
    params: np.ndarray
    _code: list = field(default_factory=list, repr=False, compare=False)

    @property
    def code(self) -> ModuleType:
        """The compiled generated module (``evaluate``, ``integrate_steps``), made on first use."""
        if not self._code:
            self._code.append(compile_layout(self.layout))
        return self._code[0]

    def with_params(self, entries: Mapping[str, float | np.ndarray]) -> "CraftModel":
        """A copy with some parameters replaced, by ``"subsystem.param"`` name."""
        p = self.params.copy()
        for name, value in entries.items():
            sl = self.layout.parameter(name)
            value = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
            if value.size != sl.stop - sl.start:
                raise ValueError(f"{name}: {value.size} values for a parameter of {sl.stop - sl.start}")
            p[sl] = value
        return CraftModel(self.vessel, self.layout, p, self._code)

    def param(self, name: str) -> float | np.ndarray:
        """Parameter ``"subsystem.param"`` (a float if it has one entry)."""
        v = self.params[self.layout.parameter(name)]
        return float(v[0]) if v.size == 1 else v.copy()

    def output(self, row: np.ndarray, name: str) -> float:
        """Channel ``name`` of an output row."""
        return float(row[self.layout.out(name)])


def assemble(vessel: Vessel) -> CraftModel:
    """The craft's subsystems with their default parameters (hull unattached, equilibrium unset).

    :func:`ses_sim.equilibrium.solve_equilibrium` fills the equilibrium entries and
    :func:`ses_sim.hull.attach_hydrodynamics` the added mass, stiffness and radiation.
    """
    layout = Layout(subsystems_of(vessel))
    return CraftModel(vessel, layout, layout.default_parameters())


def evaluate_at(model: CraftModel, y: np.ndarray, wave_row: Mapping[str, float] | np.ndarray | None = None,
                radiation_ss: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """State derivative and output row at ``y`` with no convolution memory (for Python callers).

    ``wave_row`` is a full table row or a mapping of wave-term names to values (the
    others zero).
    """
    layout = model.layout
    if wave_row is None or isinstance(wave_row, Mapping):
        w = np.zeros(max(len(layout.wave_terms), 1))
        for name, value in (wave_row or {}).items():
            w[layout.wave_column[name]] = value
    else:
        w = np.asarray(wave_row, dtype=float)
    y = np.asarray(y, dtype=float)
    dy = np.empty(y.size)
    o = np.empty(layout.n_out)
    ss = np.zeros((layout.n_dof, layout.n_dof)) if radiation_ss is None else radiation_ss
    model.code.evaluate(y, w, np.zeros(layout.n_dof), 0.0, ss, model.params, dy, o)
    return dy, o
