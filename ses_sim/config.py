"""Vessel configuration: a strict TOML schema.

Units are in the key names (``_m``, ``_kg``, ``_pa``, ``_m3_s``, ``_deg``, ``_kn``);
unknown keys are rejected so that a misspelt key cannot silently fall back to a
default. All heights are relative to the *design* outer calm waterline, x forward
from the centre of gravity (docs/model.md, Conventions). The static equilibrium
(:mod:`ses_sim.equilibrium`) solves sinkage, trim, cushion and bag pressure; the
motions of a run are measured from it.

Inputs versus solved values
---------------------------
Inputs: everything in this file. Solved by the equilibrium: sinkage and trim
relative to the design waterline, cushion and bag excess pressure, the seal gaps and
the steady flows.
"""

from __future__ import annotations

import difflib
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal, NamedTuple

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import ConfigError

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegativeFloat = Annotated[float, Field(ge=0)]
# The stated physical range of a vessel: beyond it a number is a typo or a unit slip
# (mm for m), and the models are not meant for it.
Length = Annotated[float, Field(gt=0, le=500.0)]  #: a dimension [m]
Station = Annotated[float, Field(ge=-500.0, le=500.0)]  #: an x from the CG [m]
Height = Annotated[float, Field(ge=-50.0, le=50.0)]  #: a height above the design waterline [m]


class _Strict(BaseModel):
    # strict: a string is not a number; every float finite
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class Environment(_Strict):
    """Water and air properties. Model-scale studies must scale ``p_ambient_pa`` too."""

    rho_water_kg_m3: Annotated[float, Field(ge=500.0, le=2000.0)] = 1025.0
    g_m_s2: Annotated[float, Field(ge=0.1, le=100.0)] = 9.81
    p_ambient_pa: Annotated[float, Field(ge=100.0, le=1e7)] = 101325.0
    rho_air_kg_m3: Annotated[float, Field(ge=1e-3, le=100.0)] = 1.225
    kappa: Annotated[float, Field(gt=1.0, le=1.67)] = 1.4


class Mass(_Strict):
    """Rigid-body mass of the whole craft (not the hulls' displacement)."""

    mass_kg: Annotated[float, Field(gt=0, le=1e8)]
    kyy_m: Length = Field(description="pitch radius of gyration about the CG")
    zg_m: Height = Field(description="CG height above the design waterline")


class Sections(_Strict):
    """An offset table of one side hull: half-breadths at stations and waterlines."""

    x_m: list[Station] = Field(description="stations, x forward from the CG, increasing; the hull ends at the first "
                               "and last")
    z_m: list[Height] = Field(description="waterlines, heights above the design waterline, increasing, the lowest "
                              "at or below the keel")
    half_breadth_m: list[list[Annotated[float, Field(ge=0.0, le=25.0)]]] = Field(
        description="half-breadth of the hull at each station (row) and waterline (column), from its own centreplane")

    @model_validator(mode="after")
    def _table(self) -> "Sections":
        for name, values in (("x_m", self.x_m), ("z_m", self.z_m)):
            if len(values) < 2 or any(b <= a for a, b in zip(values, values[1:])):
                raise ValueError(f"{name}: give at least two values, strictly increasing (got {values})")
        if len(self.half_breadth_m) != len(self.x_m) or any(len(r) != len(self.z_m) for r in self.half_breadth_m):
            raise ValueError(f"half_breadth_m: needs one row per station ({len(self.x_m)}) of one value per "
                             f"waterline ({len(self.z_m)})")
        if not any(v > 0.0 for row in self.half_breadth_m for v in row):
            raise ValueError("half_breadth_m: every half-breadth is zero: the hull has no volume")
        return self


HullKind = Literal["box", "wigley", "sections", "mesh"]


class Hull(_Strict):
    """Two identical side hulls, symmetric about the centreplane.

    ``kind`` "box" and "wigley" take ``length_m``, ``beam_m``, ``draft_m`` and
    ``x_aft_m``; "sections" an offset table; "mesh" a closed mesh file of one hull in
    the vessel's axes (x forward from the CG, z up from the design waterline, y from
    the hull's own centreplane). :func:`ses_sim.hull_geometry.hull_extent` gives the
    extent of any kind.
    """

    kind: HullKind = "box"
    length_m: Length | None = None
    beam_m: Annotated[float, Field(gt=0, le=50.0)] | None = Field(None, description="beam of one side hull")
    draft_m: Annotated[float, Field(gt=0, le=30.0)] | None = Field(
        None, description="keel depth below the design waterline")
    x_aft_m: Station | None = Field(None, description="x of the transom (aft end of the hulls)")
    top_m: Annotated[float, Field(gt=0, le=50.0)] | None = Field(
        None, description="box and Wigley: height of the hull's top above the design waterline (default: the wet deck)")
    sections: Sections | None = None
    mesh_file: str | None = Field(None, description="closed mesh of one hull (any format Capytaine or meshio reads), "
                                  "relative to the TOML")
    spacing_m: Annotated[float, Field(gt=0, le=200.0)] = Field(description="centreline-to-centreline distance of the hulls")
    restoring: Literal["linear", "nonlinear"] = Field(
        "linear", description="hull buoyancy: linearised about the equilibrium, or integrated over the instantaneous "
        "wetted hull under the incident wave (with the Froude-Krylov force)")
    keel_emergence: Literal["stop", "report"] = Field(
        "stop", description="with the linear restoring, a keel out of the water (at a hull end or a seal station) "
        "stops the run, where the linear hull model no longer holds; \"report\" goes on and gives the share of "
        "the time in the summary")
    stations: Annotated[int, Field(ge=4, le=400)] = Field(
        40, description="slices of the hull's section table (its hydrostatics and the nonlinear restoring)")
    level_spacing_m: Annotated[float, Field(gt=0, le=5.0)] | None = Field(
        None, description="spacing of the section table's levels (default: a 20th of the draft, or of the height of "
        "the sections or mesh over 40)")

    @model_validator(mode="before")
    @classmethod
    def _renamed(cls, data):
        if isinstance(data, dict) and "shape" in data:
            raise ValueError(f"shape: renamed to kind (hull.kind = {data['shape']!r}): rename the key")
        return data

    @model_validator(mode="after")
    def _kind_inputs(self) -> "Hull":
        dims = ("length_m", "beam_m", "draft_m", "x_aft_m")
        given = {k for k in dims + ("top_m", "sections", "mesh_file") if getattr(self, k) is not None}
        needs = {"box": set(dims), "wigley": set(dims), "sections": {"sections"}, "mesh": {"mesh_file"}}[self.kind]
        allowed = needs | ({"top_m"} if self.kind in ("box", "wigley") else set())
        missing, extra = sorted(needs - given), sorted(given - allowed)
        if missing:
            raise ValueError(f"{missing[0]}: a {self.kind} hull needs it")
        if extra:
            raise ValueError(f"{extra[0]}: not used by a {self.kind} hull (hull.kind = {self.kind!r}): remove it")
        return self


class Hydro(_Strict):
    """Side-hull hydrodynamics (linear, from BEM)."""

    enabled: bool = True
    file: str | None = Field(None, description="NetCDF file from `ses-sim hydro build`, relative to the TOML")
    radiation: Literal["state-space", "convolution"] = Field(
        "state-space", description="radiation memory: a fitted state-space model (fast) or direct convolution")
    state_space_tolerance: Annotated[float, Field(gt=0, lt=0.5)] = Field(
        0.005, description="largest error of the fitted A(ω), B(ω), as a fraction of each pair's peak")
    draft_tolerance_m: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        0.01, description="how far the equilibrium draft may lie from the draft the hydro file was built at; "
        "within it the file's coefficients are used as they are (a study that moves the sinkage may widen it)")
    kernel_duration_s: Annotated[float, Field(gt=0, le=600.0)] = 20.0
    panel_size_m: Annotated[float, Field(gt=0, le=10.0)] = 0.25
    omega_min_rad_s: Annotated[float, Field(gt=0, le=100.0)] = 0.1
    d_omega_rad_s: Annotated[float, Field(gt=0, le=10.0)] = 0.1


class Cushion(_Strict):
    """Cushion plan: its water footprint runs from the bag's lower edge to the bow fingers' edge."""

    x_aft_m: Station = Field(description="aft end of the cushion footprint (the stern bag's lower edge)")
    x_fwd_m: Station = Field(description="forward end at rest (the bow fingers' lower edge)")
    beam_m: Annotated[float, Field(gt=0, le=200.0)]
    wet_deck_height_m: Height = Field(description="wet-deck height above the design waterline")
    water_response: Literal["incident", "strip2d", "patch3d"] = Field(
        "incident", description="the water under the cushion: the incident wave over the static depression, or "
        "also its response to the cushion pressure's oscillations, as a 2-D strip (the limit of deep side walls) "
        "or a 3-D free rectangular patch (no walls) (ses_sim.subsystems.cushion_waves)")
    seal_water: Literal["incident", "cushion_waves"] = Field(
        "incident", description="the water the seal gaps and the wet-deck clearance see at the cushion's ends: the "
        "incident wave, or also the end elevations of the cushion-generated waves (water_response = \"strip2d\")")

    @property
    def length_m(self) -> float:
        return self.x_fwd_m - self.x_aft_m


class BowSeal(_Strict):
    """Finger seal: fingers along a line rising forward at ``finger_angle_deg`` to a hull-fixed edge."""

    model: Literal["finger"] = "finger"
    edge_height_m: Height = Field(description="height of the finger tips above the design waterline")
    finger_angle_deg: Annotated[float, Field(gt=5, lt=90)] = 45.0
    c_d: Annotated[float, Field(gt=0, le=1.0)] = 0.61
    sealed: bool = Field(False, description="pass no air whatever the gap (closed test cushions)")


class SternSeal(_Strict):
    """Simple bag seal: hull-fixed lower edge, rigid volume, contact force on immersion."""

    model: Literal["simple"] = "simple"
    edge_height_m: Height = Field(description="height of the bag's lowest point above the design waterline")
    c_d: Annotated[float, Field(gt=0, le=1.0)] = 1.0
    sealed: bool = False
    bag_volume_m3: Annotated[float, Field(gt=0, le=1e5)]
    cushion_volume_taken_m3: Annotated[float, Field(ge=0, le=1e5)]
    contact_slope_deg: Annotated[float, Field(gt=1, lt=90)] = 20.0
    max_contact_length_m: Annotated[float, Field(gt=0, le=100.0)] = 2.0
    feed_hole_area_m2: Annotated[float, Field(ge=0, le=1e3)] = Field(description="total area of the bag-to-cushion feed holes")
    feed_hole_c_d: Annotated[float, Field(gt=0, le=1.0)] = 0.61


class Fan(_Strict):
    """One fan: a linear characteristic or a table p(Q) at rated speed."""

    name: str
    feeds: Literal["cushion", "bag"]
    draws_from: Literal["atmosphere", "cushion"] = "atmosphere"
    q0_m3_s: Annotated[float, Field(gt=0, le=1e5)] | None = Field(None, description="linear form: flow at p0_pa")
    p0_pa: Annotated[float, Field(gt=0, le=1e6)] | None = None
    dq_dp_m3_s_pa: Annotated[float, Field(lt=0, ge=-1e3)] | None = None
    q_m3_s: list[Annotated[float, Field(ge=-1e5, le=1e5)]] | None = Field(None, description="table form: flows (ascending)")
    p_pa: list[Annotated[float, Field(ge=-1e6, le=1e6)]] | None = Field(None, description="table form: pressure rise (descending)")
    rpm_ratio: Annotated[float, Field(gt=0, le=10.0)] = Field(1.0, description="speed relative to the rated speed (fan laws)")

    @model_validator(mode="after")
    def _one_form(self) -> "Fan":
        linear = (self.q0_m3_s, self.p0_pa, self.dq_dp_m3_s_pa)
        table = (self.q_m3_s, self.p_pa)
        if all(v is not None for v in linear) and all(v is None for v in table):
            return self
        if all(v is not None for v in table) and all(v is None for v in linear):
            q, p = self.q_m3_s, self.p_pa
            if len(q) != len(p) or len(q) < 2:
                raise ValueError("q_m3_s and p_pa must have the same length, at least 2")
            if any(b <= a for a, b in zip(q, q[1:])) or any(b >= a for a, b in zip(p, p[1:])):
                raise ValueError("q_m3_s must increase and p_pa decrease strictly")
            return self
        raise ValueError("give either q0_m3_s, p0_pa, dq_dp_m3_s_pa (linear) or q_m3_s, p_pa (table)")

    def table(self) -> tuple[list[float], list[float]]:
        """Characteristic at rated speed as (Q [m³/s], p [Pa]) points; linear form as 2 points."""
        if self.q_m3_s is not None:
            return list(self.q_m3_s), list(self.p_pa)
        # two points on the line; evaluation extrapolates linearly beyond them
        return [self.q0_m3_s, self.q0_m3_s - self.dq_dp_m3_s_pa * self.p0_pa], [self.p0_pa, 0.0]


class VentValve(_Strict):
    """A ride-control vent valve on the cushion (:mod:`ses_sim.subsystems.vent_valves`)."""

    name: str = "vent valve"
    x_m: Station = Field(description="station of the valve, x forward from the CG")
    max_area_m2: Annotated[float, Field(gt=0, le=100.0)] = Field(description="fully open effective area")
    bias_area_m2: NonNegativeFloat = Field(description="opening at rest with ride control on")
    c_d: Annotated[float, Field(gt=0, le=1.0)] = 0.61
    pressure_gain_m2_pa: NonNegativeFloat = Field(0.0, description="opening per Pa of cushion pressure fluctuation")
    acceleration_gain_m2_s2_m: NonNegativeFloat = Field(
        0.0, description="opening per m/s² of upward acceleration at the valve")
    washout_time_s: PositiveFloat = Field(2.0, description="time constant of the pressure washout filter")
    acceleration_filter_s: PositiveFloat = Field(0.05, description="time constant of the acceleration low-pass")
    actuator_time_s: PositiveFloat = Field(0.05, description="first-order actuator time constant")
    rate_limit_m2_s: PositiveFloat = Field(2.0, description="largest rate of change of the area")

    @model_validator(mode="after")
    def _bias_within_range(self) -> "VentValve":
        if self.bias_area_m2 > self.max_area_m2:
            raise ValueError(f"bias_area_m2: {self.bias_area_m2} exceeds max_area_m2 {self.max_area_m2}: "
                             "the bias opening must lie within the valve's range")
        return self


class RideControl(_Strict):
    """Ride control: vent valves; off, they are held shut."""

    enabled: bool = False
    valves: list[VentValve] = Field(default_factory=list)


class Operation(_Strict):
    speed_kn: Annotated[float, Field(ge=0, le=100.0)] = 0.0


class HullExtent(NamedTuple):
    """Where one side hull lies: its ends [m, x from the CG], keel depth below the design waterline [m] and
    largest beam [m]."""

    x_aft_m: float
    x_fwd_m: float
    draft_m: float
    beam_m: float

    @property
    def length_m(self) -> float:
        return self.x_fwd_m - self.x_aft_m


def extent_from_config(hull: Hull) -> HullExtent | None:
    """The extent of a box, Wigley or sectioned hull from its config; None for a mesh (read the file)."""
    if hull.kind in ("box", "wigley"):
        return HullExtent(hull.x_aft_m, hull.x_aft_m + hull.length_m, hull.draft_m, hull.beam_m)
    if hull.kind == "sections":
        t = hull.sections
        wide = [k for k in range(len(t.z_m)) if any(row[k] > 0.0 for row in t.half_breadth_m)]
        keel = t.z_m[max(wide[0] - 1, 0)]
        return HullExtent(t.x_m[0], t.x_m[-1], -keel, 2.0 * max(max(row) for row in t.half_breadth_m))
    return None


def check_hull_fits(vessel: "Vessel", extent: HullExtent) -> None:
    """Raise ValueError (one line) unless the cushion lies between the hulls and the seal edges above the keel."""
    h, c = vessel.hull, vessel.cushion
    if c.x_aft_m < extent.x_aft_m - 1e-9 or c.x_fwd_m > extent.x_fwd_m + 1e-9:
        raise ValueError(
            f"cushion.x_aft_m/x_fwd_m: the cushion ({c.x_aft_m} .. {c.x_fwd_m} m) must lie within the hulls "
            f"({extent.x_aft_m:g} .. {extent.x_fwd_m:g} m): shorten the cushion or lengthen the hulls")
    if c.beam_m > h.spacing_m - extent.beam_m + 1e-9:
        raise ValueError(f"cushion.beam_m: {c.beam_m} m exceeds the clear space between the hulls' inner sides "
                         f"(hull.spacing_m - the hull's largest beam = {h.spacing_m - extent.beam_m:g} m)")
    if extent.draft_m <= 0.0:
        raise ValueError(f"hull: the hull's lowest point is {-extent.draft_m:g} m above the design waterline: "
                         "the hulls must reach below it")
    for name, seal in (("bow_seal", vessel.bow_seal), ("stern_seal", vessel.stern_seal)):
        if seal.edge_height_m <= -extent.draft_m:
            raise ValueError(f"{name}.edge_height_m: {seal.edge_height_m} m is below the keel ({-extent.draft_m:g} m): "
                             "a seal edge lies between the keel and the wet deck")


class Vessel(_Strict):
    """A whole craft. See the module docstring for which values are inputs."""

    name: str
    description: str = ""
    provenance: dict[str, str] = Field(default_factory=dict)
    environment: Environment = Environment()
    mass: Mass
    hull: Hull
    hydro: Hydro = Hydro()
    cushion: Cushion
    bow_seal: BowSeal
    stern_seal: SternSeal
    fans: list[Fan] = Field(default_factory=list)
    ride_control: RideControl = RideControl()
    operation: Operation = Operation()
    source_path: str | None = Field(None, exclude=True)
    source_text: str | None = Field(None, exclude=True, description="the text it was read from (provenance)")

    @model_validator(mode="after")
    def _geometry(self) -> "Vessel":
        c = self.cushion
        if c.x_fwd_m <= c.x_aft_m:
            raise ValueError("cushion.x_fwd_m: must be forward of cushion.x_aft_m")
        if c.seal_water == "cushion_waves" and c.water_response != "strip2d":
            raise ValueError(f"cushion.seal_water: \"cushion_waves\" needs the end elevations of the 2-D strip, but "
                             f"cushion.water_response is \"{c.water_response}\": set it to \"strip2d\", or "
                             "seal_water to \"incident\"")
        if c.wet_deck_height_m <= 0.0:
            raise ValueError(f"cushion.wet_deck_height_m: {c.wet_deck_height_m} m puts the wet deck below the "
                             "waterline: the cushion needs it above the water")
        if c.wet_deck_height_m <= max(self.bow_seal.edge_height_m, self.stern_seal.edge_height_m):
            raise ValueError("cushion.wet_deck_height_m: must be above the seal edges")
        if self.hull.top_m is not None and self.hull.top_m < c.wet_deck_height_m:
            raise ValueError(f"hull.top_m: {self.hull.top_m} m is below the wet deck ({c.wet_deck_height_m} m): the "
                             "side hulls reach up to it at least")
        extent = extent_from_config(self.hull)
        if extent is not None:  # a mesh hull is checked when its file is read (ses_sim.hull_geometry)
            check_hull_fits(self, extent)
        s = self.stern_seal
        if s.bag_volume_m3 < s.cushion_volume_taken_m3:
            raise ValueError(f"stern_seal.bag_volume_m3: {s.bag_volume_m3} m3 is smaller than the cushion volume "
                             f"it takes ({s.cushion_volume_taken_m3} m3): the bag holds at least what it displaces")
        for i, valve in enumerate(self.ride_control.valves):
            if not c.x_aft_m < valve.x_m < c.x_fwd_m:
                raise ValueError(f"ride_control.valves.{i}.x_m: {valve.x_m} m is outside the cushion "
                                 f"({c.x_aft_m} .. {c.x_fwd_m} m): put the valve on the cushion's wet deck")
        return self

    @property
    def speed_m_s(self) -> float:
        return self.operation.speed_kn * 1852.0 / 3600.0

    def hydro_path(self) -> Path | None:
        if not self.hydro.enabled or self.hydro.file is None:
            return None
        return self._relative_to_source(self.hydro.file)

    def mesh_path(self) -> Path | None:
        """The hull's mesh file (``hull.kind = "mesh"``), relative to the TOML."""
        return None if self.hull.mesh_file is None else self._relative_to_source(self.hull.mesh_file)

    def _relative_to_source(self, name: str) -> Path:
        p = Path(name)
        if not p.is_absolute() and self.source_path is not None:
            p = Path(self.source_path).parent / p
        return p


def _format_validation_error(err: ValidationError, source: str) -> str:
    errors = err.errors()
    first = errors[0]
    loc = ".".join(str(x) for x in first["loc"])
    msg = first["msg"].removeprefix("Value error, ")
    key = re.match(r"([A-Za-z_]\w*): (.*)", msg)
    if first["type"] == "value_error" and loc and key:
        # a section's own check names its key: "hull" + "beam_m: ..." reads "hull.beam_m: ..."
        loc, msg = f"{loc}.{key.group(1)}", key.group(2)
    if first["type"] == "extra_forbidden":
        msg = "unknown key (check the spelling; the allowed keys are in the README)"
    elif first["type"] == "missing":
        msg = "required key is missing"
        # a misspelt key shows up as an unknown key beside the missing one
        parent = first["loc"][:-1]
        unknown = [str(e["loc"][-1]) for e in errors if e["type"] == "extra_forbidden" and e["loc"][:-1] == parent]
        close = difflib.get_close_matches(str(first["loc"][-1]), unknown, n=1)
        if close:
            msg += f" (is {close[0]!r} a misspelling of it?)"
    elif not isinstance(first.get("input"), (dict, list)):
        msg += f" (got {first['input']!r})"
    return f"{source}: {loc}: {msg}" if loc else f"{source}: {msg}"


def vessel_from_dict(data: dict, source: str = "<dict>", source_path: str | None = None,
                     source_text: str | None = None) -> Vessel:
    """Validate a parsed TOML table; raises :class:`ConfigError` with a one-line message."""
    try:
        v = Vessel.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format_validation_error(err, source)) from None
    return v.model_copy(update={"source_path": source_path, "source_text": source_text})


def with_value(vessel: Vessel, dotted: str, value, source: str) -> Vessel:
    """The vessel with the value at a dotted config path replaced (``"operation.speed_kn"``,
    ``"fans.0.rpm_ratio"``), validated like the file: a bad value gives :class:`ConfigError`
    naming ``source`` (the option or study entry it came from)."""
    data = vessel.model_dump(exclude_none=True)
    node = data
    keys = dotted.split(".")
    try:
        for key in keys[:-1]:
            node = node[int(key)] if isinstance(node, list) else node[key]
        if isinstance(node, list):
            node[int(keys[-1])] = value
        else:
            node[keys[-1]] = value
    except (KeyError, IndexError, ValueError, TypeError):
        raise ConfigError(f"{source}: {dotted} is not a value of the vessel config") from None
    return vessel_from_dict(data, source=source, source_path=vessel.source_path, source_text=vessel.source_text)


def is_builtin(path: str | Path) -> bool:
    """Whether a file belongs to the vessels shipped in the package (not to be written over)."""
    return Path(path).resolve().parent == Path(str(resources.files("ses_sim.vessels"))).resolve()


#: the kinds of craft a vessel file describes: a surface effect ship (no ``kind`` key), or
#: an air-cushion supported structure (``kind = "acss"``, :mod:`ses_sim.acss_config`)
VESSEL_KINDS = ("ses", "acss")


def vessel_kind(text: str) -> str:
    """The ``kind`` a vessel TOML text declares ("ses" when it declares none)."""
    try:
        kind = tomllib.loads(text).get("kind", "ses")
    except tomllib.TOMLDecodeError:
        return "ses"                    # the ship's loader reports the file's syntax error
    return kind if isinstance(kind, str) else "ses"


def builtin_vessels(kind: str | None = "ses") -> list[str]:
    """Names of the vessels shipped with the package, of one kind (None: all)."""
    files = resources.files("ses_sim.vessels")
    names = sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))
    if kind is None:
        return names
    return [n for n in names if vessel_kind((files / f"{n}.toml").read_text(encoding="utf-8")) == kind]


def read_vessel_file(name_or_path: str | Path) -> tuple[Path, str]:
    """The path and text of a built-in vessel by name, or of a TOML file by path."""
    s = str(name_or_path)
    if s.endswith(".toml") or Path(s).exists():
        path = Path(s)
        if not path.is_file():
            raise ConfigError(f"{s}: no such vessel file")
    elif s in builtin_vessels(None):
        path = Path(str(resources.files("ses_sim.vessels") / f"{s}.toml"))
    else:
        raise ConfigError(f"unknown vessel '{s}': built-ins are {', '.join(builtin_vessels(None))}, or give a "
                          ".toml path")
    try:
        return path, path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file: save the vessel TOML as UTF-8") from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot be read ({err.strerror})") from None


def load_vessel(name_or_path: str | Path) -> Vessel:
    """Load a built-in surface effect ship by name or a TOML file by path."""
    path, text = read_vessel_file(name_or_path)
    if vessel_kind(text) == "acss":
        raise ConfigError(f"{path.name}: an air-cushion supported structure (kind = \"acss\"): only "
                          "`ses-sim run`, `replay`, `rao`, `stats`, `show`, `vessels` and `hydro` take it so far "
                          "(studies do not)")
    return vessel_from_toml(text, source=str(path.name), source_path=str(path))


def vessel_toml_text(vessel: Vessel) -> str:
    """The TOML text the vessel was read from, or "" for a vessel made in Python (provenance)."""
    return vessel.source_text or ""


def resolved_toml(vessel: Vessel) -> str:
    """The vessel as it is, after every override, as TOML that :func:`vessel_from_toml` loads back.

    ``hydro.file`` and ``hull.mesh_file`` are written as absolute paths, so that the text
    loads without the folder of the original file.
    """
    import tomli_w

    data = vessel.model_dump(exclude_none=True)
    path = vessel.hydro_path()
    if path is not None:
        data["hydro"]["file"] = str(Path(path).resolve())
    if vessel.mesh_path() is not None:
        data["hull"]["mesh_file"] = str(vessel.mesh_path().resolve())
    return tomli_w.dumps(data)


def vessel_from_toml(text: str, source: str = "<toml>", source_path: str | None = None) -> Vessel:
    """Parse and validate vessel TOML text; raises :class:`ConfigError` with a one-line message."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{source}: not valid TOML: {err}") from None
    return vessel_from_dict(data, source=source, source_path=source_path, source_text=text)
