"""Static equilibrium of the craft in calm water (``docs/model.md``, "Static equilibrium").

The unknowns and residuals are declared by the subsystems
(:class:`ses_sim.subsystem.Subsystem`): for ``ses35`` heave ``z3`` and trim ``z5``
relative to the design waterline (rigid body: force and moment balance), cushion
pressure ``p_c`` and bag pressure ``p_s`` (plenums: steady mass balance, fan flow =
leakage + feed flow). The craft finds the height at which the fans' air escapes.

The residuals are the time loop's own right-hand side at zero motion, so the
equilibrium is an exact rest point of the simulation. Hull buoyancy here is the
hulls' section table at the trial draft and trim (:mod:`ses_sim.hydro.geometry`, any
hull kind); the linear restoring linearises it about the solution with the BEM mesh's
stiffness.

Closed plenums (no fan, sealed, no feed) have no flow balance: their air mass is an
input. A closed cushion is given the air that floats the craft at its design
waterline (``z3 = 0``); a closed bag is given the cushion's pressure. A cushion that
leaks with no fan drawing from the atmosphere to make up for it has no equilibrium
and is refused.

The heights and ``z_G`` are measured from the design waterline, so pitch turns about
a point there, while the BEM mesh sits at the equilibrium waterline; the two differ by
the equilibrium heave (3 mm for ``ses35``), which this model neglects.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from .errors import EquilibriumError
from .model import CraftModel, evaluate_at
from .paths import code_digest, load_arrays, store_arrays
from .subsystem import EquilibriumTrial


@dataclass(frozen=True)
class Equilibrium:
    """The solved static equilibrium.

    Attributes
    ----------
    unknowns : the solved unknowns by name (``heave_eq`` [m], ``trim_eq`` [rad],
        ``p_cushion_eq``, ``p_bag_eq`` [Pa], and any a subsystem adds).
    rest_state : the state vector at rest (fixed-size states).
    outputs : the output row at rest (gaps, flows, forces).
    residual : the scaled residuals at the solution.
    model : the craft model with the equilibrium entries filled.
    """

    unknowns: dict[str, float]
    rest_state: np.ndarray
    outputs: np.ndarray
    residual: np.ndarray
    model: CraftModel

    @property
    def heave_m(self) -> float:
        """Rise of the origin above the design waterline (negative: sinkage) [m]."""
        return self.unknowns["heave_eq"]

    @property
    def trim_rad(self) -> float:
        """Trim, bow down positive [rad]."""
        return self.unknowns["trim_eq"]

    @property
    def p_cushion_pa(self) -> float:
        return self.output("p_cushion")

    @property
    def p_bag_pa(self) -> float:
        return self.output("p_bag")

    @property
    def draft_m(self) -> float:
        """Depth of the side hulls' lowest point below the calm waterline, untrimmed [m] (the keel at x = 0
        of a box or Wigley hull)."""
        from .hull_geometry import hull_extent

        return hull_extent(self.model.vessel).draft_m - self.heave_m

    def output(self, name: str) -> float:
        return self.model.output(self.outputs, name)

    def state(self) -> np.ndarray:
        """The state vector at rest (a copy)."""
        return self.rest_state.copy()

    def copy(self) -> "Equilibrium":
        """An equal equilibrium that shares no array or dict with this one."""
        return Equilibrium(dict(self.unknowns), self.rest_state.copy(), self.outputs.copy(), self.residual.copy(),
                           self.model.with_params({}))


#: equilibria solved in this process: (resolved vessel TOML, mesh file digest, source digest, parameters)
#: -> Equilibrium
_SOLVED: dict[tuple[str, str, str, bytes], Equilibrium] = {}


def equilibrium_of(vessel) -> Equilibrium:
    """``solve_equilibrium(assemble(vessel))``, solved once per configuration, kept in this process and on disk.

    Keyed by the resolved vessel TOML (and the content of a mesh file it names,
    :func:`ses_sim.hull_geometry.geometry_sha256`), the source digest of its layout (the generated
    right-hand side, which names every subsystem, registered ones included, and the
    code it runs) and the packed parameters (which a registered subsystem may take
    from elsewhere than the vessel file), so that the cases of a study that differ
    only in the sea or the run options share one equilibrium; on disk also by
    :func:`ses_sim.paths.code_digest` (the solver's library among it), so that a fresh
    process loads the numbers an earlier one solved. Each caller gets its own copy:
    nothing it changes reaches the next.
    """
    from .assembly import source_digest
    from .config import resolved_toml
    from .hull_geometry import geometry_sha256
    from .model import assemble

    model = assemble(vessel)
    key = (resolved_toml(vessel), geometry_sha256(vessel), source_digest(model.layout), model.params.tobytes())
    if key not in _SOLVED:
        _SOLVED[key] = _solved_or_kept(model, key)
    return _SOLVED[key].copy()


#: what an equilibrium kept on disk holds
_KEPT = ("names", "values", "rest_state", "outputs", "residual", "params")


def _solved_or_kept(model: CraftModel, key: tuple[str, str, str, bytes]) -> Equilibrium:
    """:func:`solve_equilibrium`, or the equilibrium a process solved before for this key (from the cache)."""
    h = hashlib.sha256(repr(key[:3]).encode())
    h.update(key[3])
    h.update(code_digest().encode())
    name = h.hexdigest()[:24]
    kept = load_arrays("equilibria", name, _KEPT)
    if kept is not None and kept["params"].shape == model.params.shape:
        return Equilibrium(dict(zip(kept["names"].tolist(), kept["values"].tolist())), kept["rest_state"],
                           kept["outputs"], kept["residual"],
                           CraftModel(model.vessel, model.layout, kept["params"], model._code))
    eq = solve_equilibrium(model)
    store_arrays("equilibria", name, dict(zip(_KEPT, (np.array(list(eq.unknowns)), np.array(list(eq.unknowns.values())),
                                                      eq.rest_state, eq.outputs, eq.residual, eq.model.params))))
    return eq


def _trial(model: CraftModel, values: dict[str, float]) -> tuple[CraftModel, EquilibriumTrial, np.ndarray]:
    """Model with the trial's parameters, the trial (with first-pass outputs) and the rest state."""
    layout = model.layout
    trial = EquilibriumTrial(values)
    entries = {}
    for sub in layout.subsystems:
        entries.update({f"{sub.name}.{k}": v for k, v in sub.equilibrium_parameters(trial).items()})
    trial_model = model.with_params(entries)
    # first pass with every state zero (empty plenums: finite, if meaningless,
    # pressures): the volumes and what else the rest states need
    _, o = evaluate_at(trial_model, np.zeros(layout.n_fixed_states))
    trial.outputs = {name: float(o[i]) for i, name in enumerate(layout.channel_names)}
    y = np.zeros(layout.n_fixed_states)
    for sub in layout.subsystems:
        for name, value in sub.rest_state(trial).items():
            y[layout.state(name)] = value
    return trial_model, trial, y


def solve_equilibrium(model: CraftModel) -> Equilibrium:
    """Solve the static equilibrium; raises :class:`EquilibriumError` if there is none."""
    v = model.vessel
    layout = model.layout
    unknowns = [u for sub in layout.subsystems for u in sub.unknowns()]
    names = [u.name for u in unknowns]
    scale = np.array([u.scale for u in unknowns])

    def residual(x: np.ndarray) -> np.ndarray:
        values = dict(zip(names, x * scale))
        trial_model, trial, y = _trial(model, values)
        dy, _ = evaluate_at(trial_model, y)
        rates = {st.name: float(dy[i]) for i, st in enumerate(layout.states)}
        return np.array([r for sub in layout.subsystems for r in sub.residuals(trial, rates)])

    from scipy import optimize  # here: an equilibrium kept on disk needs no solver

    x0 = np.array([u.guess for u in unknowns]) / scale
    sol = optimize.least_squares(residual, x0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
    res = residual(sol.x)
    values = {n: float(x) for n, x in zip(names, sol.x * scale)}
    trial_model, trial, y = _trial(model, values)
    _, o = evaluate_at(trial_model, y)
    v_min = trial_model.param("cushion.v_min")
    wet_deck = trial_model.output(o, "v_cushion") <= v_min
    p_c = trial_model.output(o, "p_cushion")
    if not np.all(np.isfinite(res)) or np.max(np.abs(res)) > 1e-9 or p_c <= 0.0 or wet_deck:
        raise EquilibriumError(
            f"{v.name}: no static equilibrium (residuals {np.array2string(res, precision=2)}; "
            f"at heave {values['heave_eq']:.3f} m, trim {np.degrees(values['trim_eq']):.3f} deg, p_c {p_c:.0f} Pa): "
            "check that the fans can lift the craft against the seal gaps (or do not over-lift it with the "
            "seals sealed) and that the hulls are deep enough; keel emergence is not modelled"
        )
    trial.outputs = {name: float(o[i]) for i, name in enumerate(layout.channel_names)}
    final = {}
    for sub in layout.subsystems:
        final.update({f"{sub.name}.{k}": val for k, val in sub.after_equilibrium(trial).items()})
    return Equilibrium(unknowns=values, rest_state=y, outputs=o, residual=res, model=trial_model.with_params(final))


def static_stiffness(model: CraftModel, rest_state: np.ndarray) -> np.ndarray:
    """Heave–pitch stiffness K [N/m, N m/rad] of the craft at rest, its air masses held.

    ``K = −M ∂a/∂η`` by central differences of the time loop's own accelerations, so
    everything that restores or upsets is in it: hull buoyancy, gravity (``−m g z_G``
    in pitch), the cushion's adiabatic air spring and its moving pressure centre, the
    seals, and the speed terms of the hull (the Munk moment ``C∞,55``). Call it on a
    model with the hull hydrodynamics attached.
    """
    layout = model.layout
    jac = np.zeros((2, 2))
    for j, (name, step) in enumerate((("heave", 1e-3), ("pitch", 1e-4))):
        up, down = rest_state.copy(), rest_state.copy()
        up[layout.state(name)] += step
        down[layout.state(name)] -= step
        a_up, a_down = evaluate_at(model, up)[0], evaluate_at(model, down)[0]
        for i, rate in enumerate(layout.dof_velocity_states):
            jac[i, j] = (a_up[layout.state(rate)] - a_down[layout.state(rate)]) / (2.0 * step)
    return -np.linalg.inv(model.param("rigid_body.minv").reshape(2, 2)) @ jac

