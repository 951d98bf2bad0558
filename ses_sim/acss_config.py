"""Configuration of an air-cushion supported structure: a strict TOML schema (``kind = "acss"``).

A barge open at the bottom over one or two closed cushions, at zero speed: the geometry
and mass of :class:`ses_sim.hydro.cushion_modes.AcssBarge`, the lid modes of its inner
water surface, the BEM mesh and frequencies, and the gap under its walls. Units are in
the key names; unknown keys are refused, as for a ship (:mod:`ses_sim.config`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from .config import Environment, Length, _format_validation_error, _Strict, read_vessel_file, vessel_kind
from .errors import ConfigError
from .hydro.acss_barge import AcssBarge
from .hydro.dataset import MIN_FREQUENCIES

Frequency = Annotated[float, Field(gt=0, le=100.0)]


class Barge(_Strict):
    """The box open at the bottom (Pinkster et al. 1998): lengths in m, origin on the outer waterline midship."""

    length_m: Length
    beam_m: Length
    draft_m: Length = Field(description="wall bottoms below the outer waterline")
    side_wall_m: Length
    end_wall_m: Length
    inner_level_m: Length = Field(description="mean inner water level below the outer waterline")
    air_height_m: Length = Field(description="mean air height between the inner water and the deck")
    n_cushions: Literal[1, 2] = 1
    bulkhead_m: Length = 0.02
    kg_m: Length = Field(description="centre of gravity above the wall bottoms")
    kxx_m: Length
    kyy_m: Length


class Modes(_Strict):
    """The water surface inside each cushion: a piston plus cosines up to ``n_x`` along x and ``n_y`` across."""

    enabled: bool = True
    basis: Literal["fourier", "panels"] = "fourier"
    n_x: Annotated[int, Field(ge=0, le=40)] = 2
    n_y: Annotated[int, Field(ge=0, le=20)] = 1


def frequency_grid(omega_min: float, omega_max: float, d_omega: float) -> list[float]:
    """``omega_min, omega_min + d_omega, ...`` up to ``omega_max`` (not beyond it) [rad/s]."""
    n = int(np.floor((omega_max - omega_min) / d_omega + 1e-9))
    return [round(omega_min + k * d_omega, 10) for k in range(n + 1)]


class AcssHydro(_Strict):
    """The coupled BEM data: the file, and the mesh and frequencies ``ses-sim hydro build`` solves it on."""

    file: str | None = None
    panel_size_m: Length = 0.125
    omega_min_rad_s: Frequency = 0.25
    omega_max_rad_s: Frequency = 7.8
    d_omega_rad_s: Frequency = 0.2
    kernel_duration_s: Annotated[float, Field(ge=0.5, le=200.0)] = 10.0
    #: the radiation memory in the time loop: the direct convolution with the kernels, or the states of
    #: the common-pole fit of the coupled memory matrix (ses_sim.hydro.matrix_fit)
    radiation_memory: Literal["convolution", "state-space"] = "convolution"

    @model_validator(mode="after")
    def _range(self) -> "AcssHydro":
        if self.omega_max_rad_s <= self.omega_min_rad_s:
            raise ValueError("omega_max_rad_s: must be above omega_min_rad_s")
        n = len(frequency_grid(self.omega_min_rad_s, self.omega_max_rad_s, self.d_omega_rad_s))
        if n < MIN_FREQUENCIES:
            raise ValueError(f"d_omega_rad_s: {self.d_omega_rad_s:g} rad/s gives {n} frequencies from "
                             f"omega_min_rad_s to omega_max_rad_s; the kernels need at least {MIN_FREQUENCIES}")
        return self


class Walls(_Strict):
    """The gap under the walls when the water inside falls below their edge."""

    c_d: Annotated[float, Field(gt=0, le=1.0)] = 0.61


class AcssVessel(_Strict):
    """An air-cushion supported structure at zero speed."""

    kind: Literal["acss"]
    name: str
    description: str = ""
    provenance: dict[str, str] = Field(default_factory=dict)
    environment: Environment = Environment(rho_water_kg_m3=1000.0)
    barge: Barge
    modes: Modes = Modes()
    hydro: AcssHydro = AcssHydro()
    walls: Walls = Walls()
    source_path: str | None = Field(None, exclude=True)
    source_text: str | None = Field(None, exclude=True)

    @model_validator(mode="after")
    def _geometry(self) -> "AcssVessel":
        try:
            self.structure()
        except ValueError as err:
            raise ValueError(f"barge: {err}") from None
        return self

    def structure(self) -> AcssBarge:
        """The barge of :mod:`ses_sim.hydro.cushion_modes`, with this file's water and air."""
        env = self.environment
        return AcssBarge(**self.barge.model_dump(), rho=env.rho_water_kg_m3, g=env.g_m_s2,
                         p_atm_pa=env.p_ambient_pa, kappa=env.kappa)

    @property
    def speed_m_s(self) -> float:
        """Forward speed [m/s]: an air-cushion supported structure lies still."""
        return 0.0

    def omega_rad_s(self) -> list[float]:
        """The BEM frequencies [rad/s]."""
        h = self.hydro
        return frequency_grid(h.omega_min_rad_s, h.omega_max_rad_s, h.d_omega_rad_s)

    def hydro_path(self) -> Path | None:
        if self.hydro.file is None:
            return None
        p = Path(self.hydro.file)
        if not p.is_absolute() and self.source_path is not None:
            p = Path(self.source_path).parent / p
        return p


def acss_from_toml(text: str, source: str = "<toml>", source_path: str | None = None) -> AcssVessel:
    """Parse and validate ACSS TOML text; raises :class:`ConfigError` with a one-line message."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{source}: not valid TOML: {err}") from None
    try:
        v = AcssVessel.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format_validation_error(err, source)) from None
    return v.model_copy(update={"source_path": source_path, "source_text": text})


def load_acss(name_or_path: str | Path) -> AcssVessel:
    """Load a built-in air-cushion supported structure by name, or a TOML file by path."""
    path, text = read_vessel_file(name_or_path)
    if vessel_kind(text) != "acss":
        raise ConfigError(f"{path.name}: not an air-cushion supported structure (no kind = \"acss\")")
    return acss_from_toml(text, source=path.name, source_path=str(path))
