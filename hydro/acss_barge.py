"""The air-cushion supported barge: its geometry, mass and rigid-body hydrostatics.

The part of :mod:`ses_sim.hydro.cushion_modes` that needs no BEM solver: the barge of
Pinkster et al. (1998), "The behaviour of large air cushion supported structures in
waves", as a dataclass, and its particulars, mass matrix and stiffness (their
derivation in :mod:`ses_sim.hydro.cushion_modes` and docs/model.md, "Cushion modes"); and
the exact reductions of a solved coupled dataset to fewer modes or none, and its
frequency-domain analysis (natural frequencies, responses). A run of a shipped barge,
and the inspection of its data file, import this, not Capytaine.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, fields, replace
from typing import Sequence

import numpy as np
import scipy.linalg
import scipy.optimize
import xarray as xr
from scipy.interpolate import CubicSpline

LOG = logging.getLogger(__name__)
_TOL = 1e-9

#: Capytaine wave directions: head seas (towards -x) and beam seas (towards +y).
HEAD_SEAS = np.pi
BEAM_SEAS = np.pi / 2
#: Rigid DOFs solved by default; ``Surge`` and ``Sway`` may be added.
RIGID_DOFS: tuple[str, ...] = ("Heave", "Roll", "Pitch")
ALL_RIGID_DOFS: tuple[str, ...] = ("Surge", "Sway", "Heave", "Roll", "Pitch")


@dataclass(frozen=True)
class AcssBarge:
    """An air-cushion supported barge: a rectangular box open at the bottom.

    Every length in m, in the body frame (x forward, y to port, z up, origin on the
    outer calm waterline at midship).

    Parameters
    ----------
    length_m, beam_m : float
        Outer length and beam [m].
    draft_m : float
        Depth of the wall bottoms below the outer waterline [m].
    side_wall_m, end_wall_m : float
        Thickness of the side walls (along y) and the end walls (along x) [m].
    inner_level_m : float
        Depth of the mean inner water level below the outer waterline [m]; the mean
        cushion pressure is ``rho g inner_level_m``.
    air_height_m : float
        Mean air height between the inner water surface and the deck [m]; sets the
        cushion volume ``V_c = A_c air_height_m``.
    n_cushions : {1, 2}
        One cushion, or two separated by a midship bulkhead.
    bulkhead_m : float
        Thickness of the midship bulkhead (two cushions only) [m]; it reaches the draft.
    kg_m : float
        Height of the centre of gravity above the wall bottoms [m].
    kxx_m, kyy_m : float
        Roll and pitch radii of gyration about the centre of gravity [m].
    rho, g : float
        Water density [kg/m^3] and gravity [m/s^2].
    p_atm_pa : float
        Ambient pressure [Pa].
    kappa : float
        Polytropic exponent of the cushion air (1.4: adiabatic).
    """

    length_m: float = 2.50
    beam_m: float = 0.78
    draft_m: float = 0.15
    side_wall_m: float = 0.06
    end_wall_m: float = 0.02
    inner_level_m: float = 0.05
    air_height_m: float = 0.18
    n_cushions: int = 1
    bulkhead_m: float = 0.02
    kg_m: float = 0.30
    kxx_m: float = 0.223
    kyy_m: float = 0.751
    rho: float = 1000.0
    g: float = 9.81
    p_atm_pa: float = 101325.0
    kappa: float = 1.4

    def __post_init__(self) -> None:
        for name in ("length_m", "beam_m", "draft_m", "side_wall_m", "end_wall_m",
                     "inner_level_m", "air_height_m", "kxx_m", "kyy_m", "rho", "g",
                     "p_atm_pa", "kappa"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"AcssBarge.{name} must be a positive finite number, got {value!r}")
        if self.n_cushions not in (1, 2):
            raise ValueError(f"AcssBarge.n_cushions must be 1 or 2, got {self.n_cushions!r}")
        if not self.inner_level_m < self.draft_m:
            raise ValueError(f"inner_level_m={self.inner_level_m} must be above the draft "
                             f"{self.draft_m} m, or the cushion air leaks under the walls")
        if 2 * self.side_wall_m >= self.beam_m or 2 * self.end_wall_m >= self.length_m:
            raise ValueError("the walls leave no cushion inside the barge")
        if self.n_cushions == 2 and not 0 < self.bulkhead_m < self.length_m - 2 * self.end_wall_m:
            raise ValueError(f"bulkhead_m={self.bulkhead_m} must be positive and leave room "
                             "for both cushions")

    @classmethod
    def pinkster_1998(cls, n_cushions: int = 1, **changes) -> "AcssBarge":
        """The free-floating model of Pinkster et al. (1998), §5.4 and Table I.

        Parameters
        ----------
        n_cushions : {1, 2}
            The one- or two-cushion arrangement.
        **changes
            Fields to override (e.g. ``air_height_m=0.20``).

        Returns
        -------
        AcssBarge

        Notes
        -----
        From the paper: 2.50 m x 0.78 m, draft 0.15 m, side walls 0.06 m and end walls
        0.02 m thick, deck 0.15 m above the still waterline, inner water level 0.05 m below
        it, air height 0.18 m (as stated; the deck 0.15 m above the waterline and the water
        0.05 m below it would give 0.20 m, so the deck plate is taken as 0.02 m thick, like
        the walls of their captive model), KG 0.30 m, k_xx 0.223 m, k_yy 0.751 m (Table I).
        Not given for this model, chosen here: the bulkhead's thickness, 0.02 m (the end
        walls' and the captive model's), down to the draft; fresh water (rho = 1000 kg/m^3;
        the Delft towing tank); p_a = 101 325 Pa; kappa = 1.4 (their eq. 1, adiabatic). The
        mass follows from the equilibrium (0.130 m^3 displaced, 62 % of it by the air).
        """
        return replace(cls(n_cushions=n_cushions), **changes)

    # ---- derived geometry
    @property
    def inner_half_length_m(self) -> float:
        """Half the inner length between the end walls, ``a`` [m]."""
        return self.length_m / 2 - self.end_wall_m

    @property
    def inner_half_beam_m(self) -> float:
        """Half the inner beam between the side walls, ``b`` [m]."""
        return self.beam_m / 2 - self.side_wall_m

    @property
    def cushion_names(self) -> tuple[str, ...]:
        """``("cushion",)``, or ``("aft", "fore")`` for two cushions."""
        return ("cushion",) if self.n_cushions == 1 else ("aft", "fore")

    def cushion_plans(self) -> list[tuple[float, float, float, float]]:
        """Plan rectangle ``(x0, x1, y0, y1)`` [m] of each cushion, in :attr:`cushion_names` order."""
        a, b = self.inner_half_length_m, self.inner_half_beam_m
        if self.n_cushions == 1:
            return [(-a, a, -b, b)]
        t = self.bulkhead_m / 2
        return [(-a, -t, -b, b), (t, a, -b, b)]

    def wall_plans(self) -> list[tuple[float, float, float, float]]:
        """Plan rectangles ``(x0, x1, y0, y1)`` [m] of the walls (their waterplane), not overlapping."""
        L2, B2 = self.length_m / 2, self.beam_m / 2
        a, b = self.inner_half_length_m, self.inner_half_beam_m
        walls = [(-L2, L2, -B2, -b), (-L2, L2, b, B2), (-L2, -a, -b, b), (a, L2, -b, b)]
        if self.n_cushions == 2:
            walls.append((-self.bulkhead_m / 2, self.bulkhead_m / 2, -b, b))
        return walls

    @property
    def cushion_pressure_pa(self) -> float:
        """Mean cushion (excess) pressure ``rho g h`` [Pa]."""
        return self.rho * self.g * self.inner_level_m

    @property
    def z_g_m(self) -> float:
        """Height of the centre of gravity above the outer waterline [m]."""
        return self.kg_m - self.draft_m


def barge_of(ds: xr.Dataset) -> AcssBarge:
    """The barge a coupled dataset was solved for (from its ``barge_*`` attrs).

    Raises ``ValueError`` when the attrs do not describe one (not a barge's coupled data).
    """
    names = [f.name for f in fields(AcssBarge)]
    missing = [n for n in names if f"barge_{n}" not in ds.attrs]
    if missing:
        raise ValueError(f"not the coupled data of a barge: no attribute barge_{missing[0]}")
    return AcssBarge(**{n: ds.attrs[f"barge_{n}"] for n in names})


def rect_moments(rects) -> dict[str, float]:
    """Exact area and first and second moments of non-overlapping plan rectangles [m^k]."""
    out = dict(area=0.0, x=0.0, y=0.0, xx=0.0, yy=0.0, xy=0.0)
    for x0, x1, y0, y1 in rects:
        dx, dy = x1 - x0, y1 - y0
        ix, iy = (x1**2 - x0**2) / 2, (y1**2 - y0**2) / 2
        out["area"] += dx * dy
        out["x"] += ix * dy
        out["y"] += iy * dx
        out["xx"] += (x1**3 - x0**3) / 3 * dy
        out["yy"] += (y1**3 - y0**3) / 3 * dx
        out["xy"] += ix * iy
    return out


def barge_particulars(barge: AcssBarge) -> dict[str, float]:
    """Displacement, mass, air share and metacentric heights of the barge at rest.

    Parameters
    ----------
    barge : AcssBarge

    Returns
    -------
    dict
        ``wall_volume_m3``, ``cushion_area_m2`` (all cushions), ``displacement_m3``,
        ``mass_kg``, ``air_share`` (of the displacement), ``cushion_pressure_pa``,
        ``gm_t_m`` and ``gm_l_m`` (static: with the inner water free, i.e. level, and
        the cushion air at its volume; the air spring of a pitched two-cushion barge
        included), ``c44_nm_rad`` and ``c55_nm_rad`` (the rigid-body part of
        :func:`rigid_stiffness`).
    """
    walls = rect_moments(barge.wall_plans())
    a_c = sum(rect_moments([p])["area"] for p in barge.cushion_plans())
    v_w = walls["area"] * barge.draft_m
    v_air = a_c * barge.inner_level_m
    disp = v_w + v_air
    mass = barge_mass(barge)
    c = rigid_stiffness(barge, ("Heave", "Roll", "Pitch"), rotation_center_z_m=barge.z_g_m)
    # Static pitch stiffness of the cushions: air spring in series with the water column.
    k_air_pitch = 0.0
    for plan in barge.cushion_plans():
        m = rect_moments([plan])
        k = barge.kappa * (barge.p_atm_pa + barge.cushion_pressure_pa) / (m["area"] * barge.air_height_m)
        k_series = 1.0 / (m["area"] / (barge.rho * barge.g) + 1.0 / k)
        k_air_pitch += k_series * m["x"] ** 2
    w = mass * barge.g
    return dict(wall_volume_m3=v_w, cushion_area_m2=a_c, displacement_m3=disp, mass_kg=mass,
                air_share=v_air / disp, cushion_pressure_pa=barge.cushion_pressure_pa,
                gm_t_m=c[1, 1] / w, gm_l_m=(c[2, 2] + k_air_pitch) / w,
                c44_nm_rad=c[1, 1], c55_nm_rad=c[2, 2])


def rigid_mass(barge: AcssBarge, dofs: Sequence[str], rotation_center_z_m: float) -> np.ndarray:
    """Rigid-body mass matrix about ``(0, 0, rotation_center_z_m)`` [kg, kg m, kg m^2].

    Parameters
    ----------
    barge : AcssBarge
    dofs : sequence of str
        Rigid DOF names among ``Surge, Sway, Heave, Roll, Pitch``.
    rotation_center_z_m : float
        Height of the rotation centre above the outer waterline [m].

    Returns
    -------
    (n, n) ndarray
    """
    m = barge_mass(barge)
    dz = barge.z_g_m - rotation_center_z_m
    full = {("Surge", "Surge"): m, ("Sway", "Sway"): m, ("Heave", "Heave"): m,
            ("Roll", "Roll"): m * (barge.kxx_m**2 + dz**2),
            ("Pitch", "Pitch"): m * (barge.kyy_m**2 + dz**2),
            # A rotation about +y moves the CG by +dz along x; about +x, by -dz along y.
            ("Surge", "Pitch"): m * dz, ("Pitch", "Surge"): m * dz,
            ("Sway", "Roll"): -m * dz, ("Roll", "Sway"): -m * dz}
    return np.array([[full.get((i, j), 0.0) for j in dofs] for i in dofs])


def barge_mass(barge: AcssBarge) -> float:
    """The barge's mass from its equilibrium, ``rho (V_walls + sum_c A_c h)`` [kg]."""
    v_w = rect_moments(barge.wall_plans())["area"] * barge.draft_m
    a_c = sum(rect_moments([p])["area"] for p in barge.cushion_plans())
    return barge.rho * (v_w + a_c * barge.inner_level_m)


def rigid_stiffness(barge: AcssBarge, dofs: Sequence[str], rotation_center_z_m: float) -> np.ndarray:
    """Hydrostatic and gravity stiffness of the rigid DOFs, the air spring excluded.

    The walls' waterplane and buoyancy, the weight, and the mean cushion pressure's
    effect on a rotated barge (:mod:`ses_sim.hydro.cushion_modes`, "Equations"): the air-borne weight ``rho g A_c h``
    acts at the centroid ``z = -h/2`` of the water the cushion displaces, and the inner
    surface, staying level, adds no waterplane inertia. So for roll and pitch about
    ``(0, 0, z_R)``::

        C = rho g int_W x^2 dA + rho g V_W (z_BW - z_R) + rho g A_c h (-h/2 - z_R)
            - m g (z_G - z_R)

    (``y^2`` for roll), the second variation of the potential energy of the barge, the
    water and the trapped air at constant air mass. With ``m = rho (V_W + A_c h)`` the
    ``z_R`` terms cancel.

    Parameters
    ----------
    barge : AcssBarge
    dofs : sequence of str
        Rigid DOF names among ``Surge, Sway, Heave, Roll, Pitch``.
    rotation_center_z_m : float
        Height of the rotation centre above the outer waterline [m]. The result does not
        depend on it (the barge is in equilibrium), but it is written out term by term.

    Returns
    -------
    (n, n) ndarray
        [N/m, N/rad, N m/rad]; zero for surge and sway.
    """
    rg = barge.rho * barge.g
    w = rect_moments(barge.wall_plans())
    t, h, z_r = barge.draft_m, barge.inner_level_m, rotation_center_z_m
    v_w = w["area"] * t
    a_c = sum(rect_moments([p])["area"] for p in barge.cushion_plans())
    mass = barge_mass(barge)
    rot = (rg * v_w * (-t / 2 - z_r) + rg * a_c * h * (-h / 2 - z_r)
           - mass * barge.g * (barge.z_g_m - z_r))
    full = {("Heave", "Heave"): rg * w["area"],
            ("Heave", "Roll"): rg * w["y"], ("Roll", "Heave"): rg * w["y"],
            ("Heave", "Pitch"): -rg * w["x"], ("Pitch", "Heave"): -rg * w["x"],
            ("Roll", "Roll"): rg * w["yy"] + rot, ("Pitch", "Pitch"): rg * w["xx"] + rot,
            ("Roll", "Pitch"): -rg * w["xy"], ("Pitch", "Roll"): -rg * w["xy"]}
    return np.array([[full.get((i, j), 0.0) for j in dofs] for i in dofs])


# --------------------------------------------------------------------------- reductions of a solve
def select_modes(ds: xr.Dataset, n_x: int | None = None, n_y: int | None = None) -> xr.Dataset:
    """The same barge with fewer Fourier lid modes (orders ``m <= n_x``, ``n <= n_y``).

    Dropping a DOF from a solved set is exact: each radiation problem of the coupled
    solve holds every other DOF still, so the coefficients of the kept DOFs are those a
    solve with the smaller basis would give. One solve with many modes therefore gives
    the convergence in the number of modes.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`solve_cushion_modes` with ``basis="fourier"``.
    n_x, n_y : int, optional
        Highest orders kept; None keeps all. ``n_x = n_y = 0`` keeps the pistons.

    Returns
    -------
    xarray.Dataset
        The rigid DOFs and the kept modes, with ``n_x``, ``n_y`` and ``n_dofs`` updated.
    """
    if ds.attrs["basis"] != "fourier":
        raise ValueError(f"select_modes needs Fourier modes, not basis={ds.attrs['basis']!r}")
    rigid = json.loads(ds.attrs["rigid_dofs"])
    keep = np.ones(ds.sizes["mode"], dtype=bool)
    if n_x is not None:
        keep &= ds.mode_order_x.values <= n_x
    if n_y is not None:
        keep &= ds.mode_order_y.values <= n_y
    kept = [str(m) for m in ds.mode.values[keep]]
    out = ds.sel(influenced_dof=rigid + kept, radiating_dof=rigid + kept, mode=kept)
    out.attrs.update(n_dofs=len(rigid) + len(kept),
                     n_x=int(ds.attrs["n_x"] if n_x is None else min(n_x, ds.attrs["n_x"])),
                     n_y=int(ds.attrs["n_y"] if n_y is None else min(n_y, ds.attrs["n_y"])))
    return out


def without_modes(ds: xr.Dataset) -> xr.Dataset:
    """The same barge with a rigid inner water surface: the lid modes dropped.

    The rigid DOFs' coefficients of the coupled solve are those of the walls moving
    with the lids held (Pinkster et al.'s "potentials associated with the flow around the
    structure oscillating in still water under the assumption that the free surface
    within each air cushion is rigid and fixed"), so dropping the modes is exactly the
    rigid-surface model: a closed air spring over flat water.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`solve_cushion_modes`.

    Returns
    -------
    xarray.Dataset
        Only the rigid DOFs; the lid panel and mode data dropped.
    """
    rigid = json.loads(ds.attrs["rigid_dofs"])
    out = ds.sel(influenced_dof=rigid, radiating_dof=rigid)
    out = out.drop_dims(["mode", "lid_panel"])
    out.attrs.update(n_dofs=len(rigid), basis="none (rigid inner surface)", n_x=-1, n_y=-1)
    return out


# --------------------------------------------------------------------------- analysis
def _spline(ds: xr.Dataset, name: str):
    return CubicSpline(ds.omega.values, ds[name].values, axis=0)


def total_stiffness(ds: xr.Dataset) -> np.ndarray:
    """``C_hs + C_air`` of a coupled dataset, (influenced, radiating) [N/m ...]."""
    return (ds.hydrostatic_stiffness + ds.air_stiffness).transpose("influenced_dof", "radiating_dof").values


def _added_mass_at(ds: xr.Dataset, spline, w: float) -> np.ndarray:
    """A(w): the spline inside the BEM range, A_inf above it, A(w_min) below it."""
    lo, hi = float(ds.omega[0]), float(ds.omega[-1])
    if w > hi:
        return ds.added_mass_inf.values
    return spline(max(w, lo))


def _eig(ds: xr.Dataset, a: np.ndarray, j: int) -> tuple[float, float]:
    """The undamped eigenfrequency [rad/s] that dominates DOF j's static flexibility, and its share.

    With ``phi^T (M+A) phi = 1``, the static flexibility of DOF j is
    ``sum_i phi_ij^2 / lambda_i``: the mode with the largest term is the one a force on
    DOF j excites most. (The largest effective modal mass would pick the air-spring mode,
    where the barge heaves against its own inner water at about 100 rad/s.)
    """
    m = ds.mass.values + a
    m = (m + m.T) / 2
    c = total_stiffness(ds)
    c = (c + c.T) / 2
    lam, vec = scipy.linalg.eig(c, m)
    lam = lam.real
    share = np.zeros(len(lam))
    for i in range(len(lam)):
        if not np.isfinite(lam[i]) or lam[i] <= 1e-9 * np.abs(lam[np.isfinite(lam)]).max():
            continue
        phi = vec[:, i].real
        modal = float(phi @ m @ phi)
        if modal > 0:
            share[i] = phi[j] ** 2 / (modal * lam[i])
    i = int(np.argmax(share))
    return float(np.sqrt(lam[i])), float(share[i] / share.sum())


def natural_frequencies(ds: xr.Dataset, dofs: Sequence[str] = ("Heave", "Roll", "Pitch"), *,
                        tol_rad_s: float = 1e-5) -> xr.Dataset:
    """Coupled undamped natural frequencies, consistent with the frequency-dependent A(omega).

    For each rigid DOF j and trial frequency w: solve ``C phi = Omega^2 (M + A(w)) phi``
    (all DOFs, lid modes included) and take the eigenmode that carries the largest share
    of DOF j's static flexibility, ``phi_j^2 / (Omega^2 phi^T (M+A) phi)`` (the resonance
    a force on DOF j excites most). The natural frequency is the root of
    ``Omega_j(w) = w``: the first sign change of ``Omega_j(w) - w`` over the BEM
    frequencies, refined by Brent's method. ``A(w)`` is a cubic spline through the BEM
    values, ``A_inf`` above the last BEM frequency and ``A(w_1)`` below the first.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`solve_cushion_modes` (or :func:`without_modes`).
    dofs : sequence of str
        Rigid DOFs whose natural frequencies are wanted.
    tol_rad_s : float
        Tolerance on the root [rad/s].

    Returns
    -------
    xarray.Dataset
        Over ``rigid_dof``: ``omega_n`` [rad/s], ``period`` [s], ``participation`` (the
        mode's share of DOF j's static flexibility), ``in_bem_range`` (False: the
        frequency lies outside the BEM data, with ``A_inf`` above it or ``A(w_1)`` below;
        NaN, with a warning, if that answer falls back inside the data).
    """
    spline = _spline(ds, "added_mass")
    names = [str(d) for d in ds.radiating_dof.values]
    grid = ds.omega.values
    lo, hi = float(grid[0]), float(grid[-1])
    omega_n, shares, inside = [], [], []
    for dof in dofs:
        j = names.index(dof)

        def excess(w: float) -> float:
            return _eig(ds, _added_mass_at(ds, spline, w), j)[0] - w

        g = np.array([excess(w) for w in grid])
        cross = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
        down = [k for k in cross if g[k] > 0]             # Omega_j(w) - w falls through 0
        if cross.size:
            k = int(down[0] if down else cross[0])
            w = scipy.optimize.brentq(excess, grid[k], grid[k + 1], xtol=tol_rad_s)
        elif g[-1] > 0:      # above the BEM range: with A_inf
            w = _eig(ds, ds.added_mass_inf.values, j)[0]
        else:                # below it: with A(w_1)
            w = _eig(ds, _added_mass_at(ds, spline, lo), j)[0]
        if cross.size == 0 and lo <= w <= hi:
            LOG.warning("natural frequency of %s: no root inside %.3f-%.3f rad/s, and the one with "
                        "A %s gives %.4f rad/s inside it; extend the frequencies", dof, lo, hi,
                        "at infinity" if g[-1] > 0 else f"at {lo:.3f} rad/s", w)
            w = np.nan
        omega_n.append(w)
        shares.append(_eig(ds, _added_mass_at(ds, spline, w), j)[1] if np.isfinite(w) else np.nan)
        inside.append(bool(lo <= w <= hi) and cross.size > 0)
    res = xr.Dataset({"omega_n": ("rigid_dof", np.array(omega_n), {"units": "rad/s"}),
                      "participation": ("rigid_dof", np.array(shares)),
                      "in_bem_range": ("rigid_dof", np.array(inside))},
                     coords={"rigid_dof": list(dofs)}, attrs={"n_dofs": len(names)})
    res["period"] = ("rigid_dof", 2 * np.pi / res.omega_n.values, {"units": "s"})
    return res


def response(ds: xr.Dataset, omega_rad_s: np.ndarray | None = None,
             held: Sequence[str] = ()) -> xr.Dataset:
    """Motion, lid-mode and cushion-pressure RAOs per unit wave amplitude.

    ``[-omega^2 (M + A) + i omega B + C] q = F`` at each frequency and wave direction;
    coefficients between BEM frequencies from cubic splines.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`solve_cushion_modes` (or :func:`without_modes`).
    omega_rad_s : array, optional
        Wave frequencies [rad/s] inside the BEM range; default the BEM frequencies.
    held : sequence of str, optional
        DOFs held still (their RAO is zero): the rigid DOFs for the captive barge of
        the paper's §5.3, whose inner water still moves.

    Returns
    -------
    xarray.Dataset
        ``e^{+i omega t}``, the wave crest at the origin at t = 0. ``rao`` (omega,
        wave_direction, dof) complex [m/m, rad/m, mode amplitude/m]; ``cushion_pressure``
        (omega, wave_direction, cushion) complex [Pa/m]; ``cushion_pressure_nondim``
        |p_c| / (rho g) [m/m]; ``air_volume`` (omega, wave_direction, cushion) [m^3/m].
    """
    w_bem = ds.omega.values
    omega = w_bem if omega_rad_s is None else np.asarray(omega_rad_s, dtype=float)
    if omega.min() < w_bem[0] - _TOL or omega.max() > w_bem[-1] + _TOL:
        raise ValueError(f"omega from {omega.min():.3f} to {omega.max():.3f} rad/s leaves the BEM "
                         f"range {w_bem[0]:.3f}-{w_bem[-1]:.3f} rad/s")
    dofs = [str(d) for d in ds.radiating_dof.values]
    unknown = set(held) - set(dofs)
    if unknown:
        raise ValueError(f"held DOFs {sorted(unknown)} are not in the dataset")
    free = np.array([d not in held for d in dofs])
    a, b, f = (_spline(ds, n)(omega) for n in ("added_mass", "radiation_damping", "excitation"))
    m, c = ds.mass.values, total_stiffness(ds)
    z = -omega[:, None, None] ** 2 * (m + a) + 1j * omega[:, None, None] * b + c
    z = z[:, free][:, :, free]
    q = np.zeros(f.shape, dtype=complex)                            # (omega, direction, dof)
    q[..., free] = np.linalg.solve(z[:, None], f[..., free][..., None])[..., 0]
    dv = np.einsum("ci,wdi->wdc", ds.air_volume_change.values, q)
    p = -ds.air_spring.values * dv
    rho_g = float(ds.attrs["barge_rho"]) * float(ds.attrs["barge_g"])
    return xr.Dataset(
        {"rao": (("omega", "wave_direction", "dof"), q,
                 {"long_name": "response per unit wave amplitude (pitch bow down, roll port up)"}),
         "cushion_pressure": (("omega", "wave_direction", "cushion"), p, {"units": "Pa/m"}),
         "cushion_pressure_nondim": (("omega", "wave_direction", "cushion"), np.abs(p) / rho_g,
                                     {"units": "m/m", "long_name": "|p_c| / (rho g) per wave amplitude"}),
         "air_volume": (("omega", "wave_direction", "cushion"), dv, {"units": "m^3/m"})},
        coords={"omega": omega, "wave_direction": ds.wave_direction.values, "dof": dofs,
                "cushion": ds.cushion.values},
        attrs={"complex_convention": "exp(+i omega t)", "held": json.dumps(list(held))})


def frequency_domain(ds: xr.Dataset, omega_rad_s: np.ndarray | None = None,
                     dofs: Sequence[str] = ("Heave", "Roll", "Pitch")) -> xr.Dataset:
    """Natural frequencies and the head- and beam-sea responses in one dataset.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`solve_cushion_modes` (or :func:`select_modes`, :func:`without_modes`).
    omega_rad_s : array, optional
        Wave frequencies of the responses [rad/s]; default the BEM frequencies.
    dofs : sequence of str
        Rigid DOFs whose natural frequencies are wanted.

    Returns
    -------
    xarray.Dataset
        :func:`natural_frequencies` (over ``rigid_dof``) merged with :func:`response`
        (over ``omega``, ``wave_direction``, ``dof``, ``cushion``).
    """
    out = xr.merge([natural_frequencies(ds, dofs), response(ds, omega_rad_s)], combine_attrs="drop")
    out.attrs.update(complex_convention="exp(+i omega t)", n_dofs=int(ds.attrs["n_dofs"]))
    return out
