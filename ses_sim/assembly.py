"""From subsystem declarations to the layout and the compiled right-hand side.

:class:`Layout` derives, from the subsystems of :mod:`ses_sim.subsystems`, the state
vector, the packed parameter vector, the wave table's columns, the output (log)
channels, the summed signals and the run's stopping limits. Nothing outside this
module and the subsystem declarations indexes a state, a parameter, an output or a
wave column by number.

:func:`compile_layout` writes a flat Python function ``evaluate`` that calls the
subsystems' kernels in dependency order with literal indices, together with the
Runge–Kutta loop of :mod:`ses_sim.integrator`, into one generated module, and lets
numba compile and cache it. The generated file is named by a hash of its own text
and of the sources of every module it calls, so an edit anywhere gives a new file
and a fresh compilation: numba re-validates a cache only against the file of the
function itself, which is how a stale cache ran old seal code before.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import inspect
import logging
import os
import re
import sys
import tempfile
import textwrap
from pathlib import Path
from types import ModuleType
from typing import Sequence

import numba
import numpy as np

from . import integrator
from .paths import cache_dir  # noqa: F401  (part of this module's interface)
from .paths import file_hash
from .subsystem import Channel, Contribution, Limit, Stage, State, Subsystem, WaveTerm

logger = logging.getLogger(__name__)

RUNTIME_ARGS = ("y", "dy", "memory_history", "h_mem", "radiation_ss")


class LayoutError(ValueError):
    """The subsystem declarations do not fit together (a programming error, not bad input)."""


def _ident(name: str) -> str:
    return "s_" + re.sub(r"\W", "_", name)


class Layout:
    """Everything the core derives from the subsystem declarations.

    Attributes
    ----------
    subsystems : the subsystem instances, in registration order.
    states : the fixed-size states, in ``y`` order; a run-time sized block (the
        radiation states) follows them at ``n_fixed_states``.
    channels : the logged signals, in output-row order.
    wave_terms : one per wave-table column, in column order.
    parameter_offsets : ``"subsystem.param"`` -> (offset, size) in the packed vector.
    sums : summed signal -> its contributions, in declaration order.
    limits : the physical range of the run, checked at every step.
    """

    def __init__(self, subsystems: Sequence[Subsystem]) -> None:
        self.subsystems = tuple(subsystems)
        names = [s.name for s in self.subsystems]
        if len(set(names)) != len(names):
            raise LayoutError(f"subsystem names must be unique: {names}")
        sized = [s for s in self.subsystems if s.runtime_sized_states]
        if len(sized) > 1:
            raise LayoutError("at most one subsystem may have a run-time sized state block")
        self.states: tuple[State, ...] = tuple(st for s in self.subsystems for st in s.states())
        self.n_fixed_states = len(self.states)
        self.state_index = {st.name: i for i, st in enumerate(self.states)}
        if len(self.state_index) != len(self.states):
            raise LayoutError("state names must be unique")

        self.parameter_offsets: dict[str, tuple[int, int]] = {}
        n = 0
        self._defaults: list[tuple[int, np.ndarray]] = []
        for s in self.subsystems:
            for pname, value in s.parameters().items():
                arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
                self.parameter_offsets[f"{s.name}.{pname}"] = (n, arr.size)
                self._defaults.append((n, arr))
                n += arr.size
        self.n_parameters = n

        self.wave_terms: tuple[WaveTerm, ...] = ()
        self.wave_column: dict[str, int] = {}
        keys: dict[tuple, int] = {}
        terms: list[WaveTerm] = []
        for s in self.subsystems:
            for term in s.wave_terms():
                k = term.key()
                if k not in keys:
                    keys[k] = len(terms)
                    terms.append(term)
                if term.name in self.wave_column and self.wave_column[term.name] != keys[k]:
                    raise LayoutError(f"wave term {term.name} declared twice with different meanings")
                self.wave_column[term.name] = keys[k]
        self.wave_terms = tuple(terms)

        self.sums: dict[str, list[Contribution]] = {name: [] for s in self.subsystems for name in s.sums()}
        for s in self.subsystems:
            for c in s.contributions():
                if c.to not in self.sums:
                    raise LayoutError(f"{s.name} contributes to {c.to}, which no subsystem declares as a sum")
                self.sums[c.to].append(c)

        self.channels: tuple[Channel, ...] = tuple(ch for s in self.subsystems for ch in s.channels())
        self.channel_index = {ch.name: i for i, ch in enumerate(self.channels)}
        if len(self.channel_index) != len(self.channels):
            raise LayoutError("channel names must be unique")
        self.panel_titles: dict[str, str] = {}
        for s in self.subsystems:
            self.panel_titles.update(s.panels())
        self.limits: tuple[Limit, ...] = tuple(lim for s in self.subsystems for lim in s.limits())
        dof = [s for s in self.subsystems if s.dof_velocities]
        if len(dof) != 1:
            raise LayoutError("exactly one subsystem (the rigid body) declares dof_velocities")
        self.dof_velocity_states: tuple[str, ...] = tuple(dof[0].dof_velocities)
        self.n_dof = len(self.dof_velocity_states)
        self._order = self._dependency_order()

    # --- lookups -----------------------------------------------------------------
    @property
    def n_out(self) -> int:
        return len(self.channels)

    @property
    def channel_names(self) -> tuple[str, ...]:
        return tuple(ch.name for ch in self.channels)

    def out(self, name: str) -> int:
        """Index of channel ``name`` in the output row."""
        return self.channel_index[name]

    def state(self, name: str) -> int:
        """Index of state ``name`` in ``y``."""
        return self.state_index[name]

    def parameter(self, qualified: str) -> slice:
        """Slice of parameter ``"subsystem.param"`` in the packed vector."""
        off, size = self.parameter_offsets[qualified]
        return slice(off, off + size)

    def subsystem(self, name: str) -> Subsystem:
        return next(s for s in self.subsystems if s.name == name)

    def default_parameters(self) -> np.ndarray:
        P = np.zeros(self.n_parameters)
        for off, arr in self._defaults:
            P[off : off + arr.size] = arr
        return P

    def state_names(self, n_total: int) -> tuple[str, ...]:
        """Names of all ``n_total`` states, the run-time sized block included."""
        sized = next((s.name for s in self.subsystems if s.runtime_sized_states), "extra")
        return tuple(st.name for st in self.states) + tuple(
            f"{sized}_{k}" for k in range(n_total - self.n_fixed_states))

    def status_messages(self) -> dict[int, str]:
        """Integrator status code -> cause (0 is success)."""
        out = {integrator.STATUS_NOT_FINITE: "the state became NaN or infinite"}
        for k, lim in enumerate(self.limits):
            out[integrator.STATUS_FIRST_LIMIT + k] = lim.message
        return out

    # --- the dependency graph ------------------------------------------------------
    def _dependency_order(self) -> list[tuple[str, object]]:
        """Stages and sums in an order where every signal is computed before it is read."""
        available = set(self.state_index) | set(self.wave_column)
        pending: list[tuple[str, object]] = [("stage", (s, st)) for s in self.subsystems for st in s.stages()]
        pending += [("sum", name) for name in self.sums]
        produced: dict[str, str] = {}
        for kind, item in pending:
            outs = item[1].outputs if kind == "stage" else (item,)
            for o in outs:
                if o in produced or o in available:
                    raise LayoutError(f"signal {o} is produced twice")
                produced[o] = kind
        def needs(kind: str, item) -> list[str]:
            return self._signal_args(item[1]) if kind == "stage" else [c.signal for c in self.sums[item]]

        order = []
        while pending:
            for i, (kind, item) in enumerate(pending):
                if all(n in available for n in needs(kind, item)):
                    order.append(pending.pop(i))
                    available.update(item[1].outputs if kind == "stage" else (item,))
                    break
            else:
                missing = sorted({n for kind, item in pending for n in needs(kind, item) if n not in available})
                raise LayoutError(f"signals that nothing computes, or a dependency cycle: {missing}")
        for lim in self.limits:
            if lim.signal not in self.channel_index:
                raise LayoutError(f"limit on {lim.signal}: a limit reads the output row, so the signal must be a channel")
            if lim.max_abs is None and lim.min_param is None:
                raise LayoutError(f"limit on {lim.signal}: give max_abs or min_param")
            if lim.min_param is not None and lim.min_param not in self.parameter_offsets:
                raise LayoutError(f"limit on {lim.signal}: no parameter {lim.min_param}")
        needed = [st.derivative for st in self.states] + [ch.name for ch in self.channels]
        for n in needed:
            if n not in available:
                raise LayoutError(f"signal {n} is read but never computed")
        return order

    @staticmethod
    def _signal_args(stage: Stage) -> list[str]:
        names = [n for a in stage.args for n in (a if isinstance(a, tuple) else (a,))]
        return [a for a in names if not a.startswith(("p.", "P@", "W@", "rt.", "offset."))]


# --- code generation -------------------------------------------------------------
def _arg_code(layout: Layout, sub: Subsystem, arg: str | tuple[str, ...],
              constants: dict[tuple[int, ...], str]) -> str:
    if isinstance(arg, tuple):
        # a vector of signals, however many (one per DOF of a generalized body): a numba tuple
        return "(" + "".join(f"{_ident(a)}, " for a in arg) + ")"
    if arg.startswith(("p.", "P@")):
        m = re.fullmatch(r"(?:p\.|P@)(\w+)(?:\[(\d+)\])?", arg)
        if m is None or f"{sub.name}.{m.group(1)}" not in layout.parameter_offsets:
            raise LayoutError(f"{sub.name}: argument {arg!r} names no parameter of the subsystem")
    if arg.startswith("p."):
        off, size = layout.parameter_offsets[f"{sub.name}.{m.group(1)}"]
        k = int(m.group(2) or 0)
        if k >= size:
            raise LayoutError(f"{sub.name}: {arg} is past the parameter's {size} entries")
        return f"P[{off + k}]"
    if arg.startswith("P@"):
        off, _ = layout.parameter_offsets[f"{sub.name}.{arg[2:]}"]
        return f"P, {off}"
    if arg.startswith("W@"):
        # the wave row and a tuple of the columns: a term per station, however many
        columns = [layout.wave_column[t.name] for t in sub.wave_terms() if t.name.startswith(arg[2:])]
        if not columns:
            raise LayoutError(f"{sub.name}: {arg} names no wave term of the subsystem")
        # numba freezes a global array of the generated module into the code
        return "w, " + constants.setdefault(tuple(columns), f"_WAVE_COLUMNS_{len(constants)}")
    if arg.startswith("rt."):
        if arg[3:] not in RUNTIME_ARGS:
            raise LayoutError(f"{sub.name}: unknown run-time argument {arg}")
        return arg[3:]
    if arg.startswith("offset."):
        name = arg[7:]
        return str(layout.n_fixed_states if name == "runtime" else layout.state_index[name])
    return _ident(arg)


def generate_source(layout: Layout) -> str:
    """Text of the generated module: ``evaluate``, its helpers and the RK4 loop."""
    imports: dict[tuple[str, str], str] = {}
    constants: dict[tuple[int, ...], str] = {}
    body: list[str] = []
    for i, st in enumerate(layout.states):
        body.append(f"{_ident(st.name)} = y[{i}]")
    for name, col in layout.wave_column.items():
        body.append(f"{_ident(name)} = w[{col}]")
    for kind, item in layout._order:
        if kind == "stage":
            sub, stage = item
            fn = stage.kernel
            py = getattr(fn, "py_func", fn)
            key = (py.__module__, py.__name__)
            alias = imports.setdefault(key, f"k{len(imports)}_{py.__name__}")
            args = ", ".join(_arg_code(layout, sub, a, constants) for a in stage.args)
            outs = ", ".join(_ident(o) for o in stage.outputs)
            body.append(f"{outs} = {alias}({args})  # {sub.name}")
        else:
            terms = []
            for c in layout.sums[item]:
                if c.sign == 1.0:
                    terms.append(f"+ {_ident(c.signal)}")
                elif c.sign == -1.0:
                    terms.append(f"- {_ident(c.signal)}")
                else:
                    terms.append(f"+ {c.sign!r} * {_ident(c.signal)}")
            expr = " ".join(terms).removeprefix("+ ")
            if expr.startswith("- "):
                expr = "-" + expr[2:]
            if not terms:
                expr = "0.0"
            body.append(f"{_ident(item)} = {expr}")
    for i, st in enumerate(layout.states):
        body.append(f"dy[{i}] = {_ident(st.derivative)}")
    outputs = [f"o[{i}] = {_ident(ch.name)}" for i, ch in enumerate(layout.channels)]

    limits = []
    for k, lim in enumerate(layout.limits):
        cond = []
        if lim.max_abs is not None:
            cond.append(f"abs(o[{layout.out(lim.signal)}]) > {lim.max_abs!r}")
        if lim.min_param is not None:
            off, _ = layout.parameter_offsets[lim.min_param]
            cond.append(f"o[{layout.out(lim.signal)}] <= P[{off}]")
        limits.append(f"if {' or '.join(cond)}:\n        return {integrator.STATUS_FIRST_LIMIT + k}")
    vel = "\n    ".join(f"velocity[n, {j}] = y[{layout.state(s)}]" for j, s in enumerate(layout.dof_velocity_states))

    lines = [
        "# Generated by ses_sim.assembly from the subsystem declarations: do not edit.",
        "import numpy as np",
        "from numba import njit",
        "from ses_sim.integrator import memory_history_sum, STATUS_OK, STATUS_NOT_FINITE",
    ]
    for (mod, name), alias in sorted(imports.items(), key=lambda kv: kv[1]):
        lines.append(f"from {mod} import {name} as {alias}")
    for columns, name in constants.items():
        lines.append(f"{name} = np.array({list(columns)}, dtype=np.int64)")
    lines += [
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def evaluate(y, w, memory_history, h_mem, radiation_ss, P, dy, o):",
        *("    " + b for b in body + outputs),
        "",
        "",
        # the inner Runge-Kutta stages need only the rates: without the output row the
        # compiler drops what only the log and the limits read
        '@njit(cache=True, error_model="numpy")',
        "def rates(y, w, memory_history, h_mem, radiation_ss, P, dy):",
        *("    " + b for b in body),
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def check_limits(o, P):",
        *("    " + l for l in limits),
        "    return STATUS_OK",
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def store_velocity(y, velocity, n):",
        f"    {vel}",
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        _integrator_source(),
    ]
    return "\n".join(lines) + "\n"


@functools.cache
def _integrator_source() -> str:
    """The text of :func:`ses_sim.integrator.integrate_steps`, read once per process (like the files'
    hashes of :func:`source_digest`: the code this process runs is the code it imported)."""
    return textwrap.dedent(inspect.getsource(integrator.integrate_steps))


# --- the compile cache -------------------------------------------------------------
def source_digest(layout: Layout, text: str | None = None) -> str:
    """Hash of a layout's generated module and of every source it depends on (as this process loaded them).

    The sources are every module of ``ses_sim`` and ``ses_sim.seals``, and the files of
    each subsystem class and of every kernel and numba function they call (a subsystem
    registered from outside the package included), hashed once per process.
    """
    text = generate_source(layout) if text is None else text
    h = hashlib.sha256(text.encode())
    h.update(numba.__version__.encode())
    files = set(_package_files())
    for sub in layout.subsystems:
        files.update(_class_files(type(sub)))
        for st in sub.stages():
            files.update(_kernel_files(getattr(st.kernel, "py_func", st.kernel)))
    for f in sorted(files):
        h.update(str(f.name).encode())
        h.update(file_hash(f))
    return h.hexdigest()[:20]


# the files a digest reads, found once per process (a study's cases digest the same layout
# again and again; the files' contents are hashed once per process anyway)
@functools.cache
def _package_files() -> frozenset[Path]:
    files = set()
    for pkg in ("ses_sim", "ses_sim.seals"):
        files.update(Path(importlib.import_module(pkg).__file__).parent.rglob("*.py"))
    return frozenset(files)


@functools.cache
def _class_files(cls: type) -> frozenset[Path]:
    return frozenset({Path(inspect.getsourcefile(cls))})


@functools.cache
def _kernel_files(py) -> frozenset[Path]:
    return frozenset(_kernel_sources(py))


def _kernel_sources(kernel, seen: set | None = None) -> set[Path]:
    """Source files of a kernel and of every numba function it calls, wherever they live.

    Follows the names the function's code uses that are numba dispatchers in its
    module's globals (a kernel registered from outside the package may call helpers
    of a third module: their edits must reach the cache key too); a global that is a
    module (``h.f(x)`` after ``import mylib.h as h``) adds that module's file.
    """
    seen = set() if seen is None else seen
    py = getattr(kernel, "py_func", kernel)
    if py in seen:
        return set()
    seen.add(py)
    files = {Path(inspect.getsourcefile(py))}
    for name in py.__code__.co_names:
        target = py.__globals__.get(name)
        if isinstance(target, numba.core.registry.CPUDispatcher):
            files |= _kernel_sources(target, seen)
        elif isinstance(target, ModuleType) and getattr(target, "__file__", None):
            files.add(Path(target.__file__))
    return files


_COMPILED: dict[str, ModuleType] = {}


def _write_generated(folder: Path, key: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"rhs_{key}.py"
    if not path.is_file():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            tmp.write_text(text)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
        logger.debug("generated %s", path)
    return path


def compile_layout(layout: Layout) -> ModuleType:
    """The generated module of ``layout`` (``evaluate``, ``integrate_steps``), compiled on first call."""
    text = generate_source(layout)
    key = source_digest(layout, text)
    if key in _COMPILED:
        return _COMPILED[key]
    try:
        path = _write_generated(cache_dir() / "generated", key, text)
    except OSError as err:
        # an unwritable cache costs a compilation per process, nothing else
        folder = Path(tempfile.mkdtemp(prefix="ses-sim-"))
        logger.warning("cache folder %s not writable (%s): compiling into %s, not kept", cache_dir(),
                       err.strerror, folder)
        path = _write_generated(folder, key, text)
    name = f"ses_sim_generated_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _COMPILED[key] = module
    return module
