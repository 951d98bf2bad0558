"""Generalized modes of the water surface inside air cushions, solved with Capytaine.

The air-cushion supported barge of Pinkster et al. (1998) at zero speed, in the frequency
domain: the walls' wetted surface and a lid at the mean inner water level form one
Capytaine body; the rigid ``Heave``, ``Roll``, ``Pitch`` act on the walls only, and the lid
carries generalized modes per cushion (a piston plus cosines after Lee & Newman 2000,
``basis="fourier"``, or one DOF per lid panel, ``basis="panels"``), massless, with the
hydrostatic restoring ``ρg∫f_i f_j dS`` and each cushion's adiabatic air spring. The
geometry, the equations (``[-ω²(M + A) + iωB + C_hs + C_air] q = F``), the rigid
hydrostatics and the accuracy against Pinkster's Table I are in docs/model.md, "Cushion
free-surface modes".

:func:`solve_cushion_modes` returns coefficients and matrices as one ``xarray.Dataset``
(dims ``omega``, ``influenced_dof``, ``radiating_dof``, ``wave_direction``, ``cushion``,
``mode``, ``lid_panel``), cached like the hull BEM (:mod:`ses_sim.hydro.cache`). The
barge, the exact reductions of a solve (:func:`select_modes`, :func:`without_modes`) and
the frequency-domain analysis (:func:`natural_frequencies`, :func:`response`) need no
solver and live in :mod:`ses_sim.hydro.acss_barge`; they are re-exported here. The time
loop is :mod:`ses_sim.acss`.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import asdict, dataclass
from typing import Literal, Sequence

import numpy as np
import xarray as xr
import capytaine as cpt
from capytaine.bem.airy_waves import froude_krylov_force
from capytaine.bodies.dofs import DofOnSubmesh
from capytaine.meshes.abstract_meshes import AbstractMesh
from capytaine.tools.block_circulant_matrices import NestedBlockCirculantMatrix
from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

# the barge itself lives apart from the solver (a run imports it without Capytaine); re-exported
from .acss_barge import (ALL_RIGID_DOFS, BEAM_SEAS, HEAD_SEAS, RIGID_DOFS, AcssBarge,  # noqa: F401
                         barge_mass, barge_of, barge_particulars, rect_moments, rigid_mass, rigid_stiffness,
                         frequency_domain, natural_frequencies, response, select_modes, without_modes)
from .cache import CacheSpec, bem_cache_key, cache_dir, load_cached, store_cached
from .mesh import resolution_report, resolved_omega_max

LOG = logging.getLogger(__name__)

#: Part of every cache key of this module (bump when the problems solved change).
CACHE_FORMAT = "ses-sim-cushion-modes-1"
Basis = Literal["fourier", "panels"]


# --------------------------------------------------------------------------- the mesh
@dataclass(frozen=True)
class BargeMesh:
    """The Capytaine body surface of a barge: walls and lids, and which face is which.

    Attributes
    ----------
    mesh : AbstractMesh
        Walls' wetted surface joined with the lids, normals into the water, nested
        reflection symmetric (port-starboard and fore-aft).
    lid_cushion : (nb_faces,) int ndarray
        Index of the cushion a face's lid belongs to, -1 for the walls.
    lid_grid : tuple of (int, int)
        Lid panels per cushion along x and y.
    panel_size_m, wall_panel_size_m : float
        Target panel edges the mesh was built for [m] (:func:`barge_mesh`).
    """

    mesh: AbstractMesh
    lid_cushion: np.ndarray
    lid_grid: tuple[tuple[int, int], ...]
    panel_size_m: float
    wall_panel_size_m: float

    @property
    def wall_mask(self) -> np.ndarray:
        """True on wall faces."""
        return self.lid_cushion < 0

    @property
    def n_lid_panels(self) -> int:
        return int(np.sum(self.lid_cushion >= 0))

    @property
    def n_wall_panels(self) -> int:
        return int(np.sum(self.lid_cushion < 0))


def _cells(x0: float, x1: float, size: float) -> np.ndarray:
    """Uniform breakpoints from x0 to x1 with cells no longer than ``size``."""
    n = max(1, int(np.ceil((x1 - x0) / size - 1e-9)))
    return np.linspace(x0, x1, n + 1)


def _graded(x0: float, x1: float, size: float, n_min: int = 1) -> np.ndarray:
    """Breakpoints from x0 to x1 clustered towards x0 (half-cosine), at least ``n_min`` cells.

    The number of cells is that of a uniform spacing ``size``; the first cell is about
    ``(1 - cos(pi / 2n))`` of the span, the last about ``pi / 2n``.
    """
    n = max(n_min, int(np.ceil((x1 - x0) / size - 1e-9)))
    return x0 + (x1 - x0) * (1.0 - np.cos(0.5 * np.pi * np.arange(n + 1) / n))


def _plane(axis: int, value: float, c1: np.ndarray, c2: np.ndarray, sign: int):
    """Structured quads on the plane ``coord[axis] = value`` over breakpoints ``c1 x c2``.

    ``c1`` and ``c2`` are the next two coordinates in cyclic order (for axis z: x, y; for
    x: y, z; for y: z, x), whose cross product is +axis; ``sign`` = -1 flips the normals.
    """
    u, v = np.meshgrid(c1, c2, indexing="ij")
    pts = np.empty(u.shape + (3,))
    pts[..., axis] = value
    pts[..., (axis + 1) % 3] = u
    pts[..., (axis + 2) % 3] = v
    idx = np.arange(u.size).reshape(u.shape)
    faces = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(),
                             idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    if sign < 0:
        faces = faces[:, ::-1]
    return pts.reshape(-1, 3), faces


def barge_mesh(barge: AcssBarge, panel_size_m: float,
               wall_panel_size_m: float | None = None) -> BargeMesh:
    """Walls and lids of a barge as one Capytaine mesh (module docstring, Geometry).

    Parameters
    ----------
    barge : AcssBarge
    panel_size_m : float
        Largest panel edge [m] along x and y: the lid (a uniform grid, so that the
        Fourier modes are exact there), the wall faces' horizontal edges and the wall
        bottoms (a wall thinner than that gets one panel across).
    wall_panel_size_m : float, optional
        Sets the number of panels over the walls' depth, ``ceil(depth / size)``; they
        are clustered towards the wall bottoms (half-cosine), where the flow between the
        cushion and the sea turns round the edge. Default ``panel_size_m / 2``.

    Returns
    -------
    BargeMesh
        The quarter x <= 0, y <= 0 mirrored about y = 0 and x = 0.

    Notes
    -----
    The depth resolution matters as much as the lid's: on the 0.095 m lid, going from 2
    to 12 uniform panels over the 0.15 m draft raised the pitch frequency by 1.8 %;
    clustered panels get there with about half as many.
    """
    p = float(panel_size_m)
    if not np.isfinite(p) or p <= 0:
        raise ValueError(f"panel_size_m must be positive, got {panel_size_m!r}")
    pz = p / 2 if wall_panel_size_m is None else float(wall_panel_size_m)
    if not np.isfinite(pz) or pz <= 0:
        raise ValueError(f"wall_panel_size_m must be positive, got {wall_panel_size_m!r}")
    L2, B2, T, h = barge.length_m / 2, barge.beam_m / 2, barge.draft_m, barge.inner_level_m
    a, b = barge.inner_half_length_m, barge.inner_half_beam_m
    x_b = -barge.bulkhead_m / 2 if barge.n_cushions == 2 else 0.0
    xs_in = _cells(-a, x_b, p)                      # the (aft) cushion, in the quarter
    xs_end = _cells(-L2, -a, p)
    xs_bh = _cells(x_b, 0.0, p) if barge.n_cushions == 2 else np.array([0.0])
    xs_all = np.concatenate([xs_end, xs_in[1:], xs_bh[1:]])
    ys_in = _cells(-b, 0.0, p)
    ys_side = _cells(-B2, -b, p)
    ys_all = np.concatenate([ys_side, ys_in[1:]])
    z_out = _graded(-T, 0.0, pz)
    z_in = _graded(-T, -h, pz)
    X, Y, Z = 0, 1, 2
    sheets = [
        _plane(Y, -B2, z_out, xs_all, -1),          # outer side wall face
        _plane(X, -L2, ys_all, z_out, -1),          # outer end wall face
        _plane(Z, -T, xs_all, ys_side, -1),         # side wall bottom
        _plane(Z, -T, xs_end, ys_in, -1),           # end wall bottom
        _plane(Y, -b, z_in, xs_in, +1),             # inner side wall face
        _plane(X, -a, ys_in, z_in, +1),             # inner end wall face
        _plane(Z, -h, xs_in, ys_in, -1),            # lid (the inner water surface)
    ]
    if barge.n_cushions == 2:
        sheets += [_plane(Z, -T, xs_bh, ys_in, -1),     # bulkhead bottom
                   _plane(X, x_b, ys_in, z_in, -1)]     # bulkhead face (aft cushion side)
    verts, faces, offset = [], [], 0
    for v, f in sheets:
        verts.append(v)
        faces.append(f + offset)
        offset += len(v)
    quarter = cpt.Mesh(np.concatenate(verts), np.concatenate(faces), name="acss_quarter")
    mesh = cpt.ReflectionSymmetricMesh(cpt.ReflectionSymmetricMesh(quarter, plane="yOz"),
                                       plane="xOz", name=f"acss_barge_{barge.n_cushions}c")
    centers, normals = mesh.faces_centers, mesh.faces_normals
    is_lid = (np.abs(centers[:, 2] + h) < 1e-9) & (normals[:, 2] < -0.5)
    lid_cushion = np.full(mesh.nb_faces, -1, dtype=int)
    if barge.n_cushions == 1:
        lid_cushion[is_lid] = 0
    else:
        lid_cushion[is_lid & (centers[:, 0] < 0)] = 0
        lid_cushion[is_lid & (centers[:, 0] > 0)] = 1
    n_lid_x = 2 * (len(xs_in) - 1) if barge.n_cushions == 1 else len(xs_in) - 1
    grid = tuple((n_lid_x, 2 * (len(ys_in) - 1)) for _ in range(barge.n_cushions))
    expected = sum(nx * ny for nx, ny in grid)
    if int(is_lid.sum()) != expected:
        raise RuntimeError(f"found {int(is_lid.sum())} lid panels, expected {expected}")
    return BargeMesh(mesh=mesh, lid_cushion=lid_cushion, lid_grid=grid, panel_size_m=p,
                     wall_panel_size_m=pz)


# --------------------------------------------------------------------------- lid modes
def mode_shapes(barge: AcssBarge, bm: BargeMesh, basis: Basis = "fourier", n_x: int = 6,
                n_y: int = 2) -> xr.Dataset:
    """The lid modes of every cushion, evaluated at the lid panel centres.

    Parameters
    ----------
    barge : AcssBarge
    bm : BargeMesh
        From :func:`barge_mesh`.
    basis : {"fourier", "panels"}
        Piston plus cosines ``cos(m pi (x - x0)/l_x) cos(n pi (y - y0)/l_y)``,
        ``0 <= m <= n_x``, ``0 <= n <= n_y`` (``m = n = 0`` is the piston), or one DOF
        per lid panel (``n_x`` and ``n_y`` ignored).
    n_x, n_y : int
        Highest cosine orders along x and y (fourier only); at most the lid panels
        along that direction less one (the panel centres alias higher orders).

    Returns
    -------
    xarray.Dataset
        ``shape`` (mode, lid_panel) [m per unit mode amplitude]: the upward water
        displacement; ``mode_cushion`` (mode) the cushion index; ``order_x``,
        ``order_y`` (mode; -1 for panel DOFs); over ``lid_panel``: ``x``, ``y`` [m],
        ``area`` [m^2], ``cushion`` (index) and ``face`` (index in ``bm.mesh``).
    """
    faces = np.flatnonzero(bm.lid_cushion >= 0)
    centers = bm.mesh.faces_centers[faces]
    areas = bm.mesh.faces_areas[faces]
    cushion = bm.lid_cushion[faces]
    names, rows, owner, ox, oy = [], [], [], [], []
    for c, (plan, label, (nx, ny)) in enumerate(zip(barge.cushion_plans(), barge.cushion_names,
                                                    bm.lid_grid)):
        x0, x1, y0, y1 = plan
        on = cushion == c
        if basis == "fourier":
            if not (0 <= n_x <= nx - 1 and 0 <= n_y <= ny - 1):
                raise ValueError(f"n_x={n_x}, n_y={n_y}: the lid of {label} has {nx} x {ny} "
                                 f"panels, so at most n_x={nx - 1}, n_y={ny - 1}")
            ux = (centers[:, 0] - x0) / (x1 - x0)
            uy = (centers[:, 1] - y0) / (y1 - y0)
            for m in range(n_x + 1):
                for n in range(n_y + 1):
                    f = np.where(on, np.cos(m * np.pi * ux) * np.cos(n * np.pi * uy), 0.0)
                    names.append(f"{label}_piston" if m == n == 0 else f"{label}_x{m}y{n}")
                    rows.append(f)
                    owner.append(c)
                    ox.append(m)
                    oy.append(n)
        elif basis == "panels":
            for local, i in enumerate(np.flatnonzero(on)):
                f = np.zeros(len(faces))
                f[i] = 1.0
                names.append(f"{label}_panel{local}")
                rows.append(f)
                owner.append(c)
                ox.append(-1)
                oy.append(-1)
        else:
            raise ValueError(f"basis={basis!r}: use 'fourier' or 'panels'")
    return xr.Dataset(
        {"shape": (("mode", "lid_panel"), np.array(rows),
                   {"units": "m/(unit mode amplitude)", "long_name": "upward water displacement"}),
         "mode_cushion": ("mode", np.array(owner, dtype=int)),
         "order_x": ("mode", np.array(ox, dtype=int)),
         "order_y": ("mode", np.array(oy, dtype=int)),
         "x": ("lid_panel", centers[:, 0], {"units": "m"}),
         "y": ("lid_panel", centers[:, 1], {"units": "m"}),
         "area": ("lid_panel", areas, {"units": "m^2"}),
         "cushion": ("lid_panel", cushion.astype(int)),
         "face": ("lid_panel", faces.astype(int))},
        coords={"mode": names}, attrs={"basis": basis, "n_x": int(n_x), "n_y": int(n_y)})


def air_volume_change(barge: AcssBarge, modes: xr.Dataset, dofs: Sequence[str]) -> np.ndarray:
    """``dV_c/dq``: each cushion's air-volume change per unit DOF [m^3 per m or rad].

    Parameters
    ----------
    barge : AcssBarge
    modes : xarray.Dataset
        From :func:`mode_shapes`.
    dofs : sequence of str
        All DOF names, rigid ones first, then ``modes.mode``.

    Returns
    -------
    (n_cushions, n_dofs) ndarray
        Heave ``A_c``, roll ``int y dA``, pitch ``-int x dA`` (bow down lowers the deck
        forward), a lid mode of that cushion ``-int f dA`` (the water rises into the
        air), zero otherwise.
    """
    v = np.zeros((barge.n_cushions, len(dofs)))
    col = {d: i for i, d in enumerate(dofs)}
    for c, plan in enumerate(barge.cushion_plans()):
        mom = rect_moments([plan])
        for d, value in (("Heave", mom["area"]), ("Roll", mom["y"]), ("Pitch", -mom["x"])):
            if d in col:
                v[c, col[d]] = value
    area = modes.area.values
    for k, name in enumerate(modes.mode.values):
        c = int(modes.mode_cushion.values[k])
        v[c, col[str(name)]] = -float(np.sum(modes.shape.values[k] * area))
    return v


# --------------------------------------------------------------------------- the solve
def cushion_body(bm: BargeMesh, modes: xr.Dataset, rigid_dofs: Sequence[str] = RIGID_DOFS,
                 rotation_center: Sequence[float] = (0.0, 0.0, 0.0)) -> cpt.FloatingBody:
    """The Capytaine body: rigid DOFs on the walls only, generalized DOFs on the lids.

    Parameters
    ----------
    bm : BargeMesh
    modes : xarray.Dataset
        From :func:`mode_shapes`.
    rigid_dofs : sequence of str
        Rigid DOF names (Capytaine's).
    rotation_center : 3 floats
        Centre of the rigid rotations [m].

    Returns
    -------
    capytaine.FloatingBody
        DOFs in the order ``rigid_dofs`` then ``modes.mode``.
    """
    rigid = cpt.rigid_body_dofs(only=list(rigid_dofs), rotation_center=np.asarray(rotation_center, float))
    dofs = {name: DofOnSubmesh(rigid[name], bm.wall_mask) for name in rigid_dofs}
    n_faces = bm.mesh.nb_faces
    face = modes.face.values
    for k, name in enumerate(modes.mode.values):
        motion = np.zeros((n_faces, 3))
        motion[face, 2] = modes.shape.values[k]
        dofs[str(name)] = motion
    return cpt.FloatingBody(mesh=bm.mesh, dofs=dofs, name=bm.mesh.name)


def _modes_digest(modes: xr.Dataset) -> str:
    h = hashlib.sha256(CACHE_FORMAT.encode())
    for name in ("shape", "face"):
        a = np.ascontiguousarray(modes[name].values.astype(np.float64))
        h.update(str(a.shape).encode() + a.tobytes())
    h.update(json.dumps([str(m) for m in modes.mode.values]).encode())
    return h.hexdigest()


def _diffraction(solver, body, dofs, w, wave_directions, rho, g, diff, fk) -> None:
    """Diffraction and Froude-Krylov forces of one frequency into ``diff``, ``fk`` (direction, dof)."""
    for kd, beta in enumerate(wave_directions):
        pb = cpt.DiffractionProblem(body=body, omega=w, wave_direction=float(beta), rho=rho, g=g)
        res = solver.solve(pb, keep_details=False, _check_wavelength=False)
        f_fk = froude_krylov_force(pb)
        diff[kd] = [complex(res.forces[i]) for i in dofs]
        fk[kd] = [complex(f_fk[i]) for i in dofs]


def _release_matrices() -> None:
    """Free the influence matrices of the frequency just solved.

    Capytaine 3.0 caches ``NestedBlockCirculantMatrix.to_BlockCirculantMatrix`` with an
    ``lru_cache`` on the method, which keeps every frequency's matrices of a mesh with
    two reflection symmetries alive (up to 128 of them): 9 GB for 18 frequencies of a
    3 584-panel barge, against 1.3 GB for two.
    """
    clear = getattr(NestedBlockCirculantMatrix.to_BlockCirculantMatrix, "cache_clear", None)
    if clear is not None:
        clear()


def _bem_raw(body: cpt.FloatingBody, omegas: list[float], wave_directions: Sequence[float], *,
             rho: float, g: float, progress: bool, n_threads: int | None) -> xr.Dataset:
    """Solve every problem; Capytaine's dataset layout and convention (e^{-i omega t}).

    The dataset is assembled here from each result's forces: ``assemble_dataset`` builds
    one record per (result, influenced DOF), re-deriving every DOF's added mass each
    time, which is cubic in the DOFs (a minute for the 123 panel DOFs of a coarse lid).
    """
    solver = cpt.BEMSolver()
    dofs = list(body.dofs)
    n, n_dir, n_w = len(dofs), len(wave_directions), len(omegas)
    am = np.full((n_w, n, n), np.nan)
    bd = np.full((n_w, n, n), np.nan)
    diff = np.full((n_w, n_dir, n), np.nan + 0j)
    fk = np.full((n_w, n_dir, n), np.nan + 0j)
    with threadpool_limits(limits=n_threads):
        for iw, w in enumerate(tqdm(omegas, desc="BEM frequencies (cushion modes)", unit="omega",
                                    disable=not progress)):
            # One problem at a time: solve_all's memory monitor costs up to 0.2 s per
            # call. The matrices and their LU factors are reused across the problems of
            # one frequency. Our resolution check ran before; Capytaine's would repeat it.
            for jr, d in enumerate(dofs):
                res = solver.solve(cpt.RadiationProblem(body=body, omega=w, radiating_dof=d,
                                                        rho=rho, g=g),
                                   keep_details=False, _check_wavelength=False)
                a_col, b_col = res.added_mass, res.radiation_damping
                am[iw, :, jr] = [a_col[i] for i in dofs]
                bd[iw, :, jr] = [b_col[i] for i in dofs]
            if np.isfinite(w):
                _diffraction(solver, body, dofs, w, wave_directions, rho, g, diff[iw], fk[iw])
            _release_matrices()
    mat = ("omega", "influenced_dof", "radiating_dof")
    vec = ("omega", "wave_direction", "influenced_dof")
    return xr.Dataset(
        {"added_mass": (mat, am), "radiation_damping": (mat, bd),
         "diffraction_force": (vec, diff), "Froude_Krylov_force": (vec, fk),
         "excitation_force": (vec, diff + fk)},
        coords={"omega": np.asarray(omegas, float), "influenced_dof": dofs, "radiating_dof": dofs,
                "wave_direction": np.asarray(wave_directions, float), "rho": rho, "g": g,
                "water_depth": np.inf, "forward_speed": 0.0},
        attrs={"capytaine_version": cpt.__version__, "body_name": str(body.name),
               "complex_convention": "exp(-i omega t) (Capytaine)"})


def solve_cushion_modes(barge: AcssBarge, omega_rad_s: np.ndarray, panel_size_m: float, *,
                        wall_panel_size_m: float | None = None, basis: Basis = "fourier",
                        n_x: int = 6, n_y: int = 2,
                        rigid_dofs: Sequence[str] = RIGID_DOFS,
                        rotation_center_z_m: float | None = None,
                        wave_directions: Sequence[float] = (HEAD_SEAS, BEAM_SEAS),
                        cache: CacheSpec = False, progress: bool = False,
                        n_threads: int | None = 1) -> xr.Dataset:
    """Coupled rigid-body and lid-mode coefficients of a barge, and its mass and stiffness.

    Parameters
    ----------
    barge : AcssBarge
    omega_rad_s : array
        Finite wave frequencies [rad/s], all resolved by the mesh (longest panel edge
        <= lambda/8); ``omega = inf`` is solved as well (``added_mass_inf``).
    panel_size_m, wall_panel_size_m : float
        Target panel edges [m] (:func:`barge_mesh`).
    basis, n_x, n_y
        Lid modes (:func:`mode_shapes`).
    rigid_dofs : sequence of str
        Rigid DOFs, among ``Surge, Sway, Heave, Roll, Pitch``.
    rotation_center_z_m : float, optional
        Height of the rotation centre above the outer waterline [m]. Default: the centre
        of gravity. A barge free in surge and sway (the soft-moored model) pitches and
        rolls about a point near its CG; rotations about the waterline origin with surge
        and sway held would add ``m z_G^2`` to the roll inertia (45 % of it).
    wave_directions : sequence of float
        Capytaine wave directions [rad] of the diffraction problems: pi is head seas
        (towards -x), pi/2 beam seas (towards +y).
    cache : bool or path
        BEM cache (:mod:`ses_sim.hydro.cache`); the key covers the mesh, the mode shapes,
        the DOFs, the frequencies and directions and the solver settings.
    progress : bool
        Progress bar over the frequencies.
    n_threads : int or None
        BLAS threads during the solve (None: the library's default). One is fastest for
        meshes of a few hundred panels per symmetry quarter: on a shared 2-core machine
        the default threads made a 788-panel solve 1.4 times slower when it was quiet
        and up to 8 times when it was busy.

    Returns
    -------
    xarray.Dataset
        ``e^{+i omega t}``, per unit wave amplitude, phase at the origin.
        Over (omega, influenced_dof, radiating_dof): ``added_mass``,
        ``radiation_damping``; ``added_mass_inf``; over (omega, wave_direction,
        influenced_dof): ``excitation``, ``froude_krylov``; over (influenced_dof,
        radiating_dof): ``mass``, ``hydrostatic_stiffness`` (rigid body and lid modes),
        ``air_stiffness``; over (cushion, radiating_dof): ``air_volume_change``
        [m^3/unit]; over cushion: ``air_spring`` kappa (p_a + p_c0)/V_c [Pa/m^3],
        ``cushion_area`` [m^2], ``cushion_volume`` [m^3]; the lid modes' ``mode_shape``
        (mode, lid_panel) with the panels' ``lid_x``, ``lid_y``, ``lid_area``. Attrs:
        the barge's fields, panel counts, ``solve_time_s`` (0 on a cache hit),
        ``cache_hit``, ``rigid_dofs``, ``omega_resolved_max``.
    """
    omega = np.sort(np.asarray(omega_rad_s, dtype=float))
    if omega.size == 0 or not np.all(np.isfinite(omega)) or omega[0] <= 0:
        raise ValueError("omega_rad_s must hold finite positive frequencies")
    unknown = set(rigid_dofs) - set(ALL_RIGID_DOFS)
    if unknown:
        raise ValueError(f"rigid_dofs {sorted(unknown)} unknown; use some of {list(ALL_RIGID_DOFS)}")
    rigid_dofs = [d for d in ALL_RIGID_DOFS if d in rigid_dofs]
    z_r = barge.z_g_m if rotation_center_z_m is None else float(rotation_center_z_m)
    bm = barge_mesh(barge, panel_size_m, wall_panel_size_m)
    report = resolution_report(bm.mesh, omega, barge.g)
    if not bool(report.resolved.all()):
        raise ValueError(f"{report.attrs['summary']}: refine the mesh or cap the frequencies")
    modes = mode_shapes(barge, bm, basis, n_x, n_y)
    body = cushion_body(bm, modes, rigid_dofs, (0.0, 0.0, z_r))
    dofs = list(body.dofs)
    omegas = [float(w) for w in omega] + [np.inf]
    directory = cache_dir(cache)
    key = None
    raw = None
    t0 = time.perf_counter()
    if directory is not None:
        solver = cpt.BEMSolver()
        base = bem_cache_key(bm.mesh, None, np.array(omegas), dofs=dofs,
                             rotation_center=(0.0, 0.0, z_r), rho=barge.rho, g=barge.g,
                             water_depth=np.inf, wave_directions=list(wave_directions),
                             forward_speed=0.0, capytaine_version=cpt.__version__,
                             solver_settings=solver.exportable_settings)
        key = hashlib.sha256((base + _modes_digest(modes)).encode()).hexdigest()
        raw = load_cached(directory, key)
        if raw is not None:
            LOG.info("BEM cache hit: %s.nc", directory / key)
    hit = raw is not None
    if raw is None:
        LOG.info("cushion modes: %s, %d DOFs, %d frequencies", report.attrs["summary"],
                 len(dofs), len(omegas))
        raw = _bem_raw(body, omegas, wave_directions, rho=barge.rho, g=barge.g,
                       progress=progress, n_threads=n_threads)
        if directory is not None:
            store_cached(directory, key, raw, description=dict(
                module="ses_sim.hydro.cushion_modes", barge=asdict(barge),
                panel_size_m=bm.panel_size_m, wall_panel_size_m=bm.wall_panel_size_m,
                basis=basis, n_x=n_x, n_y=n_y, dofs=dofs,
                omega=omegas, wave_directions=list(wave_directions)))
    solve_time = 0.0 if hit else time.perf_counter() - t0
    return _assemble(barge, bm, modes, raw, rigid_dofs, dofs, z_r, list(wave_directions),
                     dict(solve_time_s=solve_time, cache_hit=int(hit),
                          omega_resolved_max=resolved_omega_max(float(report.max_panel_size), barge.g),
                          resolution_summary=report.attrs["summary"]))


def _assemble(barge, bm, modes, raw, rigid_dofs, dofs, z_r, wave_directions, extra) -> xr.Dataset:
    """Capytaine's dataset (e^{-i omega t}) to ours, with M, C and the cushion data."""
    def named(da):
        return da.assign_coords({d: [str(v) for v in da[d].values]
                                 for d in ("influenced_dof", "radiating_dof") if d in da.dims})

    w_all = np.asarray(raw.omega.values, dtype=float)
    finite = np.flatnonzero(np.isfinite(w_all))
    finite = finite[np.argsort(w_all[finite])]
    inf = np.flatnonzero(np.isinf(w_all))
    mat = ("influenced_dof", "radiating_dof")

    def matrix(name):
        return named(raw[name]).sel(influenced_dof=dofs, radiating_dof=dofs).transpose("omega", *mat)

    am, bd = matrix("added_mass"), matrix("radiation_damping")
    data = {
        "added_mass": (("omega", *mat), am.values[finite]),
        "radiation_damping": (("omega", *mat), bd.values[finite]),
        "added_mass_inf": (mat, am.values[inf[0]]),
    }
    for ours, theirs in (("excitation", "excitation_force"), ("froude_krylov", "Froude_Krylov_force")):
        da = named(raw[theirs]).sel(influenced_dof=dofs).sel(
            wave_direction=wave_directions, method="nearest").transpose("omega", "wave_direction",
                                                                        "influenced_dof")
        data[ours] = (("omega", "wave_direction", "influenced_dof"),
                      np.conj(da.values[finite]).astype(np.complex128))
    n_r = len(rigid_dofs)
    n = len(dofs)
    mass = np.zeros((n, n))
    mass[:n_r, :n_r] = rigid_mass(barge, rigid_dofs, z_r)
    c_hs = np.zeros((n, n))
    c_hs[:n_r, :n_r] = rigid_stiffness(barge, rigid_dofs, z_r)
    shape, area = modes.shape.values, modes.area.values
    owner = modes.mode_cushion.values
    same = owner[:, None] == owner[None, :]
    c_hs[n_r:, n_r:] = barge.rho * barge.g * (shape * area) @ shape.T * same
    v = air_volume_change(barge, modes, dofs)
    a_c = np.array([rect_moments([p])["area"] for p in barge.cushion_plans()])
    vol = a_c * barge.air_height_m
    k_air = barge.kappa * (barge.p_atm_pa + barge.cushion_pressure_pa) / vol
    c_air = np.einsum("c,ci,cj->ij", k_air, v, v)
    ds = xr.Dataset(
        {**data,
         "mass": (mat, mass), "hydrostatic_stiffness": (mat, c_hs), "air_stiffness": (mat, c_air),
         "air_volume_change": (("cushion", "radiating_dof"), v),
         "air_spring": ("cushion", k_air), "cushion_area": ("cushion", a_c),
         "cushion_volume": ("cushion", vol),
         "mode_shape": (("mode", "lid_panel"), shape),
         "mode_order_x": ("mode", modes.order_x.values), "mode_order_y": ("mode", modes.order_y.values),
         "mode_cushion": ("mode", modes.mode_cushion.values),
         "lid_x": ("lid_panel", modes.x.values), "lid_y": ("lid_panel", modes.y.values),
         "lid_area": ("lid_panel", area), "lid_cushion": ("lid_panel", modes.cushion.values)},
        coords={"omega": w_all[finite], "influenced_dof": dofs, "radiating_dof": dofs,
                "wave_direction": np.asarray(wave_directions, float),
                "cushion": list(barge.cushion_names), "mode": [str(m) for m in modes.mode.values]},
        attrs={**{f"barge_{k}": v for k, v in asdict(barge).items()},
               "rigid_dofs": json.dumps(list(rigid_dofs)), "rotation_center_z_m": z_r,
               "basis": modes.attrs["basis"], "n_x": modes.attrs["n_x"], "n_y": modes.attrs["n_y"],
               "panel_size_m": bm.panel_size_m, "wall_panel_size_m": bm.wall_panel_size_m,
               "n_wall_panels": bm.n_wall_panels,
               "n_lid_panels": bm.n_lid_panels, "n_dofs": n,
               "capytaine_version": cpt.__version__,
               "complex_convention": "exp(+i omega t)",
               "source": ("ses_sim.hydro.cushion_modes: air-cushion supported barge, walls + lid "
                          "modes (Pinkster et al. 1998)"), **extra})
    units = {"added_mass": "kg (generalized)", "radiation_damping": "kg/s (generalized)",
             "added_mass_inf": "kg (generalized)", "excitation": "N/m (generalized)",
             "froude_krylov": "N/m (generalized)", "mass": "kg (generalized)",
             "hydrostatic_stiffness": "N/m (generalized)", "air_stiffness": "N/m (generalized)",
             "air_volume_change": "m^3 per unit DOF", "air_spring": "Pa/m^3",
             "cushion_area": "m^2", "cushion_volume": "m^3", "mode_shape": "m per unit mode",
             "lid_x": "m", "lid_y": "m", "lid_area": "m^2"}
    for name, u in units.items():
        ds[name].attrs["units"] = u
    ds["omega"].attrs.update(units="rad/s")
    ds["wave_direction"].attrs.update(units="rad", long_name="Capytaine wave direction: pi head "
                                      "seas (towards -x), pi/2 beam seas (towards +y)")
    return ds
