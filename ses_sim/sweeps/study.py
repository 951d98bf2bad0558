"""A sensitivity study: its file, its parameters and outputs, and its cases (docs/model.md, Studies).

A study file (TOML) names a base vessel and sea, the parameters (any vessel config value
by its dotted path, ``sea.*`` and ``run.*``), the design (one-at-a-time, full grid,
fractional factorial, Morris or Sobol', the last three through SALib) and the outputs.
Everything is checked when the file is read: an unknown path, a range outside what the
config accepts, or an unknown output is a :class:`ConfigError` naming it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..config import Vessel, load_vessel, with_value
from ..errors import ConfigError, SesSimError

LOG = logging.getLogger(__name__)

#: the sea settings a parameter may vary (``sea.<name>``)
SEA_FIELDS = ("hs_m", "tp_s", "gamma", "seed", "height_m", "period_s")
#: the run options a parameter may vary (``run.<name>``)
RUN_FIELDS = ("duration_s", "dt_s", "ramp_s")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class SeaSpec(_Strict):
    """The base sea: ``kind`` calm, regular (height, period) or jonswap/pm (Hs, Tp, γ, seed)."""

    kind: Literal["calm", "regular", "jonswap", "pm"] = "jonswap"
    hs_m: Annotated[float, Field(gt=0, le=20)] = 0.5
    tp_s: Annotated[float, Field(ge=0.2, le=60)] = 6.0
    gamma: Annotated[float, Field(ge=1, le=20)] = 3.3
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 1
    height_m: Annotated[float, Field(gt=0, le=30)] = 0.5
    period_s: Annotated[float, Field(ge=0.1, le=60)] = 4.0


class RunSpec(_Strict):
    """Run options of every case (:class:`ses_sim.run.RunOptions`)."""

    duration_s: Annotated[float, Field(gt=0, le=1e6)] = 300.0
    dt_s: Annotated[float, Field(ge=1e-5, le=0.1)] = 0.005
    log_rate_hz: Annotated[float, Field(gt=0, le=1e4)] = 20.0
    ramp_s: Annotated[float, Field(ge=0, le=1e4)] = 10.0
    analyse_after_s: Annotated[float, Field(ge=0, le=1e6)] = 20.0
    keep_logs: bool = False


class Parameter(_Strict):
    """A varied value: ``path`` with a ``range`` [low, high] (Morris, Sobol', OAT) or ``levels``."""

    path: str
    range: list[float] | None = None
    levels: list[float] | None = None
    base: float | None = None

    @model_validator(mode="after")
    def _range_or_levels(self):
        if (self.range is None) == (not self.levels):
            raise ValueError(f"parameter {self.path}: give either range = [low, high] or levels = [...]")
        if self.range is not None and not (len(self.range) == 2 and self.range[0] < self.range[1]):
            raise ValueError(f"parameter {self.path}: range {list(self.range)} needs low < high")
        return self

    def bounds(self) -> tuple[float, float]:
        return (self.range[0], self.range[1]) if self.range is not None else (min(self.levels), max(self.levels))


class Output(_Strict):
    """A case result: ``statistic`` of ``channel`` after ``run.analyse_after_s``, or the case ``status``.

    ``mean``, ``rms`` (σ about the mean), ``significant`` (4σ), ``max_abs`` (max |x|),
    ``closed_share`` (share of samples ≤ 0: a seal gap closed), the ISO 2631-1 values
    ``iso_wk_rms``, ``vdv``, ``msdv`` of an acceleration, and ``first_harmonic`` (its
    amplitude per unit wave amplitude in a regular sea: an RAO value). ``channel`` is
    a logged channel, or ``acc_at_<x>`` for the vertical acceleration at station x [m].
    """

    name: str
    statistic: Literal["mean", "rms", "max_abs", "significant", "closed_share", "iso_wk_rms", "vdv", "msdv",
                       "first_harmonic", "status"]
    channel: str | None = None

    @model_validator(mode="after")
    def _channel(self):
        if self.statistic != "status" and not self.channel:
            raise ValueError(f"output {self.name}: statistic {self.statistic} needs a channel")
        return self


class Design(_Strict):
    """``method``: oat, grid, ff (2-level fractional factorial), morris or sobol."""

    method: Literal["oat", "grid", "ff", "morris", "sobol"] = "morris"
    n: Annotated[int, Field(ge=1, le=1_000_000)] = 10
    levels: Annotated[int, Field(ge=2, le=100)] = 4
    second_order: bool = False
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    confidence: Annotated[float, Field(gt=0, lt=1)] = 0.95


class Study(_Strict):
    """A whole study file."""

    name: str
    description: str = ""
    vessel: str = "ses35"
    #: vessel config values set in every case (dotted path -> value), before the parameters
    overrides: dict[str, float | int | bool | str] = Field(default_factory=dict)
    sea: SeaSpec = SeaSpec()
    run: RunSpec = RunSpec()
    design: Design = Design()
    parameters: list[Parameter] = Field(min_length=1)
    outputs: list[Output] = Field(min_length=1)
    source_path: str | None = None

    def problem(self) -> dict:
        """The SALib problem: names and bounds of the parameters."""
        return {"num_vars": len(self.parameters), "names": [p.path for p in self.parameters],
                "bounds": [list(p.bounds()) for p in self.parameters]}


@dataclass(frozen=True)
class StudyCase:
    """One case: its index in the design, its parameter values and its key."""

    index: int
    values: tuple[tuple[str, float], ...]
    key: str

    def value_dict(self) -> dict[str, float]:
        return dict(self.values)


def builtin_studies() -> list[str]:
    """Names of the studies shipped with the package."""
    files = resources.files("ses_sim.studies")
    return sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))


def load_study(name_or_path: str | Path) -> Study:
    """Read and check a study file (a path, or the name of a built-in study)."""
    s = str(name_or_path)
    path = Path(s)
    if not s.endswith(".toml") and not path.exists():
        if s not in builtin_studies():
            raise ConfigError(f"unknown study '{s}': built-ins are {', '.join(builtin_studies())}, or give a .toml path")
        path = Path(str(resources.files("ses_sim.studies") / f"{s}.toml"))
    if not path.is_file():
        raise ConfigError(f"{s}: no such study file")
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"{path}: not a readable TOML file ({err})") from None
    try:
        study = Study(**data, source_path=str(path))
    except ValidationError as err:
        e = err.errors()[0]
        where = ".".join(str(x) for x in e["loc"])
        raise ConfigError(f"{path}: {where}: {e['msg']}" + (f" (got {e['input']!r})" if "input" in e else "")) from None
    except TypeError as err:
        raise ConfigError(f"{path}: {err}") from None
    check_study(study)
    return study


def base_vessel(study: Study) -> Vessel:
    """The study's vessel, a built-in name or a path relative to the study file."""
    name = study.vessel
    if (name.endswith(".toml") or "/" in name) and study.source_path and not Path(name).is_absolute():
        name = str(Path(study.source_path).parent / name)
    vessel = load_vessel(name)
    for path, value in study.overrides.items():
        vessel = with_value(vessel, path, value, f"{study.source_path or study.name}: overrides.{path}")
    return vessel


def check_study(study: Study) -> None:
    """Refuse unknown paths, values the config does not accept, and unknown outputs (one line each)."""
    from ..model import assemble

    vessel = base_vessel(study)
    where = study.source_path or study.name
    for p in study.parameters:
        for value in (p.levels or p.range):
            apply_value(vessel, study.sea, study.run, p.path, value, f"{where}: parameter {p.path} = {value!r}")
        if study.design.method in ("morris", "sobol", "ff") and p.range is None and len(set(p.levels)) < 2:
            raise ConfigError(f"{where}: parameter {p.path}: {study.design.method} needs a range or two levels")
    _check_run_options(study, where)
    n = study.design.n
    if study.design.method == "sobol" and n & (n - 1):
        LOG.warning("%s: design.n = %d is not a power of two: Sobol' points keep their balance only at one "
                    "(%d or %d)", where, n, 1 << (n.bit_length() - 1), 1 << n.bit_length())
    channels = set(assemble(vessel).layout.channel_names)
    reserved = {"key", "index", "status", "message", *(p.path for p in study.parameters)}
    names = set()
    for out in study.outputs:
        if out.name in names:
            raise ConfigError(f"{where}: output {out.name} is named twice")
        if (out.name in reserved and out.statistic != "status") or out.name.startswith("time_"):
            raise ConfigError(f"{where}: output {out.name}: the name is a column of the table already "
                              "(key, index, status, message, time_*, the parameters): give another")
        names.add(out.name)
        if out.statistic == "first_harmonic" and study.sea.kind != "regular":
            raise ConfigError(f"{where}: output {out.name}: first_harmonic needs sea.kind = \"regular\"")
        if out.statistic == "status":
            continue
        if out.channel.startswith("acc_at_"):
            try:
                x = float(out.channel.removeprefix("acc_at_"))
            except ValueError:
                x = math.nan
            if not math.isfinite(x) or out.statistic == "first_harmonic":
                raise ConfigError(f"{where}: output {out.name}: {out.channel!r}: acc_at_<x> takes a station x in m "
                                  "(e.g. acc_at_8.5) and the statistics of a series, not first_harmonic")
        elif out.channel not in channels:
            raise ConfigError(f"{where}: output {out.name}: {out.channel!r} is not a channel of {vessel.name} "
                              f"(channels: {', '.join(sorted(channels)[:12])}, ...; or acc_at_<x>)")


def _check_run_options(study: Study, where: str) -> None:
    """The run settings at every end of the parameters' ranges give a valid time grid."""
    from ..run import RunOptions

    runs = [study.run]
    for p in study.parameters:
        if p.path.startswith("run."):
            runs += [_updated(study.run, p.path.removeprefix("run."), v, where) for v in (p.levels or p.range)]
    for run in runs:
        try:
            RunOptions(duration_s=run.duration_s, dt_s=run.dt_s, log_rate_hz=run.log_rate_hz,
                       ramp_s=run.ramp_s).steps()
        except ValueError as err:
            raise ConfigError(f"{where}: run: {err}: give a log rate that is a whole number of steps") from None


def apply_value(vessel: Vessel, sea: SeaSpec, run: RunSpec, path: str, value: float, source: str):
    """The (vessel, sea, run) with one parameter set; a value the config refuses is a ConfigError."""
    head, _, rest = path.partition(".")
    if head == "sea":
        if rest not in SEA_FIELDS:
            raise ConfigError(f"{source}: sea.{rest} is not a sea setting ({', '.join(SEA_FIELDS)})")
        return vessel, _updated(sea, rest, value, source), run
    if head == "run":
        if rest not in RUN_FIELDS:
            raise ConfigError(f"{source}: run.{rest} is not a varied run option ({', '.join(RUN_FIELDS)})")
        return vessel, sea, _updated(run, rest, value, source)
    field_type = _vessel_value(vessel, path, source)
    return with_value(vessel, path, _as_type(value, field_type), source), sea, run


def _vessel_value(vessel: Vessel, path: str, source: str):
    node = vessel.model_dump()
    try:
        for key in path.split("."):
            node = node[int(key)] if isinstance(node, list) else node[key]
    except (KeyError, IndexError, ValueError, TypeError):
        raise ConfigError(f"{source}: {path} is not a value of the vessel config") from None
    if isinstance(node, (dict, list)):
        raise ConfigError(f"{source}: {path} is a section, not a value")
    return type(node)


def _as_type(value: float, kind: type):
    if kind is bool:
        return bool(round(value))
    if kind is int:
        return int(round(value))
    return float(value)


def _updated(spec: _Strict, name: str, value: float, source: str):
    kind = type(getattr(spec, name))
    try:
        return spec.model_validate({**spec.model_dump(), name: _as_type(value, kind)})
    except ValidationError as err:
        raise ConfigError(f"{source}: {err.errors()[0]['msg']}") from None


def design_matrix(study: Study) -> np.ndarray:
    """The parameter values of every case, shape (n_cases, n_parameters), in design order."""
    d, params = study.design, study.parameters
    problem = study.problem()
    if d.method == "sobol":
        import warnings

        from SALib.sample import sobol

        with warnings.catch_warnings():
            # SALib warns (in several lines) when n is not a power of two; say it once, in one
            warnings.simplefilter("ignore", UserWarning)
            return sobol.sample(problem, d.n, calc_second_order=d.second_order, seed=d.seed)
    if d.method == "morris":
        from SALib.sample import morris

        return morris.sample(problem, d.n, num_levels=d.levels, seed=d.seed)
    if d.method == "ff":
        from SALib.sample import ff

        return ff.sample(problem, seed=d.seed)
    levels = [np.asarray(p.levels) if p.levels is not None else np.linspace(*p.range, d.levels) for p in params]
    if d.method == "grid":
        return np.array(list(itertools.product(*levels)), dtype=float)
    # one at a time: the base case, then each parameter through its levels with the others at base
    base = [p.base if p.base is not None else float(np.mean(p.bounds())) for p in params]
    rows = [base]
    for j, lv in enumerate(levels):
        for v in lv:
            if not math.isclose(v, base[j], rel_tol=1e-12):
                rows.append(base[:j] + [float(v)] + base[j + 1:])
    return np.array(rows, dtype=float)


def code_version() -> str:
    """Hash of every source file of the package (a case computed by other code is another case)."""
    from ..paths import package_source_hash

    return package_source_hash()[:16]


def study_cases(study: Study, model_name: str = "simulator") -> list[StudyCase]:
    """The cases of the design, each keyed by a hash of its fully resolved case and the code.

    The resolved case is the vessel TOML after every value (with the content of its hydro
    file in place of its path: the same case from an installed package and from a source
    tree is the same case), the sea and the run settings (a case that cannot be resolved: the study's
    base settings and its values).
    """
    x = design_matrix(study)
    names = [p.path for p in study.parameters]
    vessel = base_vessel(study)
    code = code_version()
    outputs = json.dumps([o.model_dump() for o in study.outputs], sort_keys=True)
    base = json.dumps(study.model_dump(exclude={"design", "parameters", "outputs", "source_path", "name",
                                                "description"}), sort_keys=True, default=str)
    file_digests: dict[str, str] = {}
    cases = []
    for i, row in enumerate(x):
        values = tuple((n, float(v)) for n, v in zip(names, row))
        resolved = base + json.dumps(values)
        if model_name == "simulator":
            try:
                v, sea, run = resolve(study, dict(values), vessel)
                resolved = (_portable_toml(v) + _input_files_digest(v, file_digests)
                            + json.dumps(sea.model_dump(), sort_keys=True)
                            + json.dumps(run.model_dump(exclude={"keep_logs"}), sort_keys=True))
            except SesSimError:
                pass  # the case fails when it runs, and is recorded with its error
        digest = hashlib.sha256(f"{model_name}\n{resolved}\n{outputs}\n{code}".encode()).hexdigest()[:24]
        cases.append(StudyCase(i, values, digest))
    return cases


def _portable_toml(vessel: Vessel) -> str:
    """The resolved vessel without where its hydro and mesh files lie (the key holds their content).

    The values of :func:`ses_sim.config.resolved_toml`, taken from the config itself rather than
    written as TOML and read back (the same JSON text: TOML keeps every value the config holds;
    a 1,000-case study spent 2 s on the round trip).
    """
    data = vessel.model_dump(exclude_none=True)
    data.get("hydro", {}).pop("file", None)
    data.get("hull", {}).pop("mesh_file", None)
    return json.dumps(data, sort_keys=True, default=str)


def _input_files_digest(vessel: Vessel, known: dict[str, str]) -> str:
    """SHA-256 of the vessel's hydro file and hull mesh (a file rebuilt in place makes other cases), once per path."""
    paths = [vessel.hydro_path() if vessel.hydro.enabled else None, vessel.mesh_path()]
    digests = []
    for path in (p for p in paths if p is not None):
        key = str(path)
        if key not in known:
            try:
                known[key] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
            except OSError:
                known[key] = "missing"  # the case fails when it runs and says why
        digests.append(known[key])
    return " ".join(digests)


def resolve(study: Study, values: dict[str, float], vessel: Vessel | None = None):
    """The case's vessel, sea and run settings with its parameter values applied."""
    vessel = base_vessel(study) if vessel is None else vessel
    sea, run = study.sea, study.run
    for path, value in values.items():
        vessel, sea, run = apply_value(vessel, sea, run, path, value, f"{study.name}: {path} = {value!r}")
    return vessel, sea, run
