"""Readers for WAMIT numeric output files (.1, .3, .hst) into our hydro data model.

:func:`read_wamit` turns the nondimensional WAMIT files of one body into the
dataset of :mod:`ses_sim.hydro.dataset` (dimensional, ascending finite ``omega``,
``added_mass_inf`` from the infinite-frequency rows), validated with
:func:`ses_sim.hydro.dataset.validate_hydro`. Everything is multiplied by
``n_hulls`` (identical hulls at the same x, interaction neglected), as in
:func:`ses_sim.hydro.dataset.from_capytaine`. The file formats, WAMIT's conventions
(periods, indices, nondimensionalisation, phase, heading, hydrostatics) and what this
reader does with each are in docs/model.md, "BEM data", *WAMIT files*.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Sequence

import numpy as np
import xarray as xr

from .dataset import DEFAULT_DOFS, MATRIX_DIMS, _set_var_attrs, validate_hydro

#: WAMIT mode index of each rigid-body DOF.
WAMIT_INDEX = {"Surge": 1, "Sway": 2, "Heave": 3, "Roll": 4, "Pitch": 5, "Yaw": 6}
_ROTATIONAL = {"Roll", "Pitch", "Yaw"}
_EXTENSIONS = ("1", "3", "hst")
#: Relative tolerance used to match the periods of the .3 file to those of the .1 file.
_PERIOD_RTOL = 1e-6


def _n_rot(*dofs: str) -> int:
    return sum(d in _ROTATIONAL for d in dofs)


def _resolve_paths(stem_or_paths) -> dict[str, str]:
    """Map "1", "3", "hst" to file paths from a stem, a mapping or a list of paths."""
    if isinstance(stem_or_paths, Mapping):
        paths = {str(k).lstrip("."): os.fspath(v) for k, v in stem_or_paths.items()}
    elif isinstance(stem_or_paths, (str, os.PathLike)):
        stem = os.fspath(stem_or_paths)
        for ext in _EXTENSIONS:  # "run/box.1" is accepted as the stem "run/box"
            if stem.endswith("." + ext):
                stem = stem[: -len(ext) - 1]
                break
        paths = {ext: f"{stem}.{ext}" for ext in _EXTENSIONS}
    else:
        paths = {}
        for p in stem_or_paths:
            p = os.fspath(p)
            ext = p.rsplit(".", 1)[-1] if "." in os.path.basename(p) else ""
            if ext not in _EXTENSIONS:
                raise ValueError(f"WAMIT file {p} has extension '.{ext}'; expected one of "
                                 f"{', '.join('.' + e for e in _EXTENSIONS)}")
            paths[ext] = p
    for ext in _EXTENSIONS:
        if ext not in paths:
            raise FileNotFoundError(f"no WAMIT .{ext} file given (pass a stem or all of "
                                    f"{', '.join('.' + e for e in _EXTENSIONS)})")
        if not os.path.isfile(paths[ext]):
            raise FileNotFoundError(f"WAMIT .{ext} file not found: {paths[ext]}")
    return paths


def _records(path: str, n_min: int, int_cols: Sequence[int]):
    """Yield (line number, values) of each non-blank line; ValueError names file and line."""
    with open(path, "r") as f:
        for lineno, line in enumerate(f, start=1):
            text = line.strip()
            if not text:
                continue
            fields = text.replace("D", "E").replace("d", "e").split()  # Fortran exponents
            try:
                values = [float(x) for x in fields]
            except ValueError:
                values = None
            if (values is None or len(values) < n_min
                    or not all(math.isfinite(v) for v in values)
                    or any(values[c] != int(values[c]) for c in int_cols if c < len(values))):
                raise ValueError(f"{path} line {lineno}: malformed WAMIT record {text!r} "
                                 f"(expected at least {n_min} numbers)")
            yield lineno, values


def _period_key(per: float, known: Sequence[float]) -> float | None:
    for k in known:
        if abs(per - k) <= _PERIOD_RTOL * max(abs(k), 1e-12):
            return k
    return None


def _read_1(path: str) -> tuple[dict, dict]:
    """Return {PER: {(I, J): (Abar, Bbar or nan)}} and {PER: first line number}."""
    table: dict[float, dict] = {}
    first_line: dict[float, int] = {}
    for lineno, v in _records(path, 4, (1, 2)):
        per, i, j = v[0], int(v[1]), int(v[2])
        if per > 0 and len(v) < 5:
            raise ValueError(f"{path} line {lineno}: malformed WAMIT record: PER={per:g} > 0 "
                             "needs 5 columns (PER I J Abar Bbar)")
        per = -1.0 if per < 0 else per
        key = _period_key(per, table) if per > 0 else (per if per in table else None)
        if key is None:
            key = per
            table[key] = {}
            first_line[key] = lineno
        if (i, j) in table[key]:
            raise ValueError(f"{path} line {lineno}: duplicate entry PER={per:g} I={i} J={j}")
        table[key][(i, j)] = (v[3], v[4] if per > 0 else float("nan"))
    if not table:
        raise ValueError(f"{path}: no WAMIT records found (empty .1 file)")
    return table, first_line


def _read_3(path: str) -> dict:
    """Return {PER: {BETA_deg: {I: complex Xbar}}}, with Mod/Pha checked against Re/Im."""
    table: dict[float, dict] = {}
    for lineno, v in _records(path, 7, (2,)):
        per, beta, i = v[0], v[1], int(v[2])
        mod, pha, re, im = v[3:7]
        x = complex(re, im)
        polar = mod * complex(math.cos(math.radians(pha)), math.sin(math.radians(pha)))
        if abs(polar - x) > 2e-3 * max(abs(x), mod) + 1e-12:
            raise ValueError(f"{path} line {lineno}: Mod/Pha ({mod:g}, {pha:g} deg) disagree "
                             f"with Re/Im ({re:g}, {im:g}); the phase must lead, in degrees, "
                             "for Re{X e^{+i omega t}}")
        if per <= 0:
            raise ValueError(f"{path} line {lineno}: excitation at PER={per:g} (zero or "
                             "infinite frequency) is not expected in a .3 file")
        key = _period_key(per, table)
        if key is None:
            key = per
            table[key] = {}
        by_beta = table[key].setdefault(beta, {})
        if i in by_beta:
            raise ValueError(f"{path} line {lineno}: duplicate entry PER={per:g} "
                             f"BETA={beta:g} I={i}")
        by_beta[i] = x
    if not table:
        raise ValueError(f"{path}: no WAMIT records found (empty .3 file)")
    return table


def _read_hst(path: str) -> dict:
    table: dict[tuple[int, int], float] = {}
    for lineno, v in _records(path, 3, (0, 1)):
        key = (int(v[0]), int(v[1]))
        if key in table:
            raise ValueError(f"{path} line {lineno}: duplicate entry I={key[0]} J={key[1]}")
        table[key] = v[2]
    if not table:
        raise ValueError(f"{path}: no WAMIT records found (empty .hst file)")
    return table


def _matrix(entries: dict, dofs: Sequence[str], col: int, path: str, what: str,
            scale) -> np.ndarray:
    """Dimensional (n, n) matrix from {(I, J): values}; missing off-diagonals are 0."""
    n = len(dofs)
    out = np.zeros((n, n))
    for a, da in enumerate(dofs):
        for b, db in enumerate(dofs):
            key = (WAMIT_INDEX[da], WAMIT_INDEX[db])
            if key not in entries:
                if a == b:
                    raise ValueError(f"{path}: no {what} entry for DOF {da} "
                                     f"(WAMIT mode {key[0]}); was the mode solved?")
                continue
            value = entries[key] if col < 0 else entries[key][col]
            out[a, b] = value * scale(da, db)
    return out


def read_wamit(stem_or_paths, length_scale_m: float = 1.0, rho: float = 1025.0,
               g: float = 9.81, dofs: Sequence[str] = DEFAULT_DOFS,
               heading_deg: float = 180.0, n_hulls: int = 1,
               draft_m: float | None = None, trim_rad: float = 0.0, *,
               displaced_volume_m3: float | None = None, mgzg_Nm: float = 0.0,
               water_depth_m: float = math.inf) -> xr.Dataset:
    """Read WAMIT .1, .3 and .hst files of one body into our hydro data model.

    Parameters
    ----------
    stem_or_paths : str, path-like, mapping or sequence of paths
        A stem (``"run/box"`` reads ``run/box.1``, ``.3`` and ``.hst``; a path
        ending in one of these extensions is taken as its stem), a mapping
        ``{"1": path, "3": path, "hst": path}``, or the three paths.
    length_scale_m : float, optional
        WAMIT's length scale ULEN [m] used to nondimensionalise the files.
    rho, g : float, optional
        Water density [kg/m^3] and gravity [m/s^2] of the WAMIT run.
    dofs : sequence of str, optional
        Rigid-body DOFs to keep, in this order.
    heading_deg : float, optional
        WAMIT heading BETA [deg] holding head seas; 180 (waves towards -x).
    n_hulls : int, optional
        Every coefficient is multiplied by this.
    draft_m : float, optional
        Draft at x = 0 [m] stored in the attrs (NaN if not given).
    trim_rad : float, optional
        Trim of the WAMIT body [rad], positive bow down.
    displaced_volume_m3 : float
        Displaced volume of ONE hull [m^3]; required (not in these files).
    mgzg_Nm : float, optional
        ``m g z_G`` [N m] of the WAMIT run's body mass, added back to C44 and
        C55 so that ``hydrostatic_stiffness`` is buoyancy only.
    water_depth_m : float, optional
        Water depth of the WAMIT run [m]; inf for deep water.

    Returns
    -------
    xarray.Dataset
        Our data model (see :mod:`ses_sim.hydro.dataset`), validated.

    Raises
    ------
    FileNotFoundError
        If a file is missing.
    ValueError
        For a malformed line (file and line number given), a missing DOF,
        heading or infinite-frequency block, inconsistent periods between the
        .1 and .3 files, or a dataset failing :func:`validate_hydro`.
    """
    dofs = [str(d) for d in dofs]
    unknown = [d for d in dofs if d not in WAMIT_INDEX]
    if unknown:
        raise ValueError(f"DOF(s) {unknown} are not WAMIT rigid-body modes {list(WAMIT_INDEX)}")
    if not (length_scale_m > 0 and math.isfinite(length_scale_m)):
        raise ValueError(f"length_scale_m must be positive and finite, got {length_scale_m!r}")
    if displaced_volume_m3 is None:
        raise ValueError("WAMIT .1/.3/.hst files hold no displaced volume; pass "
                         "displaced_volume_m3 (one hull, from the VOLX/VOLY/VOLZ line of the .out)")
    paths = _resolve_paths(stem_or_paths)
    L = float(length_scale_m)

    # --- .1: added mass and damping ------------------------------------------
    rad, first_line = _read_1(paths["1"])
    if 0.0 not in rad:
        raise ValueError(f"{paths['1']}: no PER=0 (infinite-frequency) added mass rows; "
                         "rerun WAMIT with the infinite-frequency limit (PER=0 in the .pot)")
    periods = sorted((p for p in rad if p > 0), reverse=True)  # ascending omega
    if not periods:
        raise ValueError(f"{paths['1']}: no finite positive periods")
    omega = 2.0 * np.pi / np.asarray(periods)

    def a_scale(i: str, j: str) -> float:
        return rho * L ** (3 + _n_rot(i, j))

    def per_label(p: float) -> str:
        return f"PER={p:g} s (line {first_line[p]})"

    a_inf = _matrix(rad[0.0], dofs, 0, paths["1"], f"added-mass at {per_label(0.0)}", a_scale)
    added_mass = np.empty((len(periods), len(dofs), len(dofs)))
    damping = np.empty_like(added_mass)
    for n, (p, w) in enumerate(zip(periods, omega)):
        added_mass[n] = _matrix(rad[p], dofs, 0, paths["1"], f"added-mass at {per_label(p)}",
                                a_scale)
        damping[n] = _matrix(rad[p], dofs, 1, paths["1"], f"damping at {per_label(p)}",
                             lambda i, j, w=w: a_scale(i, j) * w)

    # --- .3: excitation -------------------------------------------------------
    exc_table = _read_3(paths["3"])
    excitation = np.empty((len(periods), len(dofs)), dtype=np.complex128)
    extra = [p for p in exc_table if _period_key(p, periods) is None]
    all_betas = sorted({b for by_beta in exc_table.values() for b in by_beta})
    for n, p in enumerate(periods):
        key = _period_key(p, exc_table)
        if key is None:
            raise ValueError(f"{paths['3']}: no excitation at PER={p:g} s, which the .1 file "
                             "has; both files must come from the same run")
        by_beta = exc_table[key]
        beta_key = next((b for b in by_beta
                         if abs((b - heading_deg + 180.0) % 360.0 - 180.0) < 1e-3), None)
        if beta_key is None:
            raise ValueError(f"{paths['3']}: no heading BETA={heading_deg:g} deg at PER={p:g} s "
                             f"(headings in file: {all_betas})")
        for a, d in enumerate(dofs):
            i = WAMIT_INDEX[d]
            if i not in by_beta[beta_key]:
                raise ValueError(f"{paths['3']}: no excitation for DOF {d} (WAMIT mode {i}) "
                                 f"at PER={p:g} s, BETA={beta_key:g} deg")
            excitation[n, a] = by_beta[beta_key][i] * rho * g * L ** (2 + _n_rot(d))
    if extra:
        raise ValueError(f"{paths['3']}: periods {sorted(extra)} s are not in "
                         f"{paths['1']}; both files must come from the same run")

    # --- .hst: buoyancy stiffness --------------------------------------------
    hst = _read_hst(paths["hst"])
    stiffness = np.zeros((len(dofs), len(dofs)))
    for a, da in enumerate(dofs):
        for b, db in enumerate(dofs):
            key = (WAMIT_INDEX[da], WAMIT_INDEX[db])
            if key not in hst:
                if a == b and da in ("Heave", "Roll", "Pitch"):
                    raise ValueError(f"{paths['hst']}: no entry for DOF {da} "
                                     f"(WAMIT mode {key[0]}, I=J={key[0]})")
                continue
            stiffness[a, b] = hst[key] * rho * g * L ** (2 + _n_rot(da, db))
        if da in ("Roll", "Pitch"):
            stiffness[a, a] += mgzg_Nm  # WAMIT's C44, C55 include -m g z_G

    ds = xr.Dataset(
        {
            "added_mass": (("omega", *MATRIX_DIMS), n_hulls * added_mass),
            "radiation_damping": (("omega", *MATRIX_DIMS), n_hulls * damping),
            "added_mass_inf": (MATRIX_DIMS, n_hulls * a_inf),
            "excitation": (("omega", "influenced_dof"), n_hulls * excitation),
            "hydrostatic_stiffness": (MATRIX_DIMS, n_hulls * stiffness),
            "displaced_volume": ((), n_hulls * float(displaced_volume_m3)),
        },
        coords={"omega": omega, "influenced_dof": dofs, "radiating_dof": dofs},
        attrs={
            "rho": float(rho), "g": float(g),
            "water_depth": "inf" if math.isinf(water_depth_m) else float(water_depth_m),
            "forward_speed": 0.0,
            "draft_m": float("nan") if draft_m is None else float(draft_m),
            "trim_rad": float(trim_rad),
            "n_hulls": int(n_hulls),
            "source": (f"ses_sim.hydro.wamit.read_wamit: {paths['1']}, {paths['3']}, {paths['hst']} "
                       f"(ULEN={L} m, BETA={heading_deg} deg)"),
            "complex_convention": "exp(+i omega t)",
            "wamit_length_scale_m": L,
        },
    )
    ds = _set_var_attrs(ds)
    try:
        return validate_hydro(ds, dofs)
    except ValueError as exc:
        raise ValueError(f"WAMIT files {paths['1']}: {exc}") from exc
