"""Side-hull hydrodynamics of a craft: its BEM data checked against the vessel, packed for the run.

The hull is linear (docs/model.md, Rigid body and hull): infinite-frequency added mass, the retardation
kernel, the buoyancy stiffness of the BEM mesh at the equilibrium draft and trim,
and the excitation at the wave frequency applied at the encounter frequency.
At speed the zero-speed coefficients are taken at the encounter frequency and
corrected with the Salvesen–Tuck–Faltinsen terms (:mod:`ses_sim.hydro.forward_speed`), split
into A∞(U), B∞(U), C∞(U) and a decaying kernel; this is an approximation, the one most
practical codes make.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .config import Vessel, resolved_toml
from .equilibrium import Equilibrium
from .errors import HydroDataError
from .hull_geometry import geometry_sha256, hull_extent, section_table
from .hydro.geometry import froude_krylov_long_wave
from .hydro.geometry import hydrostatics as table_hydrostatics
from .model import CraftModel
from .paths import code_digest, content_sha256, load_arrays, store_arrays
from .subsystems.radiation import bandwidth as radiation_bandwidth
from .subsystems.rigid_body import rigid_body_mass_matrix
from .waves import WaveComponents

if TYPE_CHECKING:  # xarray is imported where the data are read: a run set up from the cache needs none
    import xarray as xr

LOG = logging.getLogger(__name__)

DOFS = ("Heave", "Pitch")
#: how far the hydro file's trim may differ from the solved equilibrium (the draft: hydro.draft_tolerance_m)
TRIM_TOLERANCE_RAD = np.radians(0.05)
#: highest order of each pair's state-space radiation fit
FIT_MAX_ORDER = 32


@dataclass(frozen=True)
class HullHydrodynamics:
    """BEM coefficients of both side hulls (our data model, see :mod:`ses_sim.hydro.dataset`).

    Attributes
    ----------
    data : the dataset.
    source : where it came from.
    sha256 : content hash of the file.
    kernel_duration_s : length of the retardation kernel [s].
    """

    data: xr.Dataset
    source: str
    sha256: str
    kernel_duration_s: float

    def matrix(self, name: str) -> np.ndarray:
        return _pairs(self.data[name])


#: hydro files read in this process: (path, mtime, size) -> (dataset, sha256)
_READ: dict[tuple, tuple[xr.Dataset, str]] = {}
#: fitted state-space systems of this process: fit key (:func:`cached_fit`) -> system matrix
_FITS: dict[tuple, np.ndarray] = {}
#: hull data at forward speed made in this process: (file sha256, speed) -> dataset
_AT_SPEED: dict[tuple, xr.Dataset] = {}


def read_hull_data(vessel: Vessel, copy: bool = True) -> tuple[xr.Dataset, str]:
    """The vessel's hydro file as our data model, and its SHA-256; read once per process.

    A file changed on disk (other modification time or size) is read again. Each caller
    gets a copy, unless ``copy`` is false: then the process's own dataset, to be read only.
    """
    path = vessel.hydro_path()
    if path is None:
        raise HydroDataError(f"{vessel.name}: hydro.file is not set: run `ses-sim hydro build {vessel.name}` "
                             "or set hydro.enabled = false")
    try:
        st = Path(path).stat()
    except FileNotFoundError:
        raise HydroDataError(f"hydro.file: {path} not found: build it with `ses-sim hydro build "
                             f"{vessel.source_path or vessel.name}`") from None
    key = (str(Path(path).resolve()), st.st_mtime_ns, st.st_size)
    if key not in _READ:
        from .hydro.dataset import load_hydro

        try:
            ds = load_hydro(path, dofs=DOFS)
        except (OSError, ValueError, KeyError, AttributeError) as err:
            raise HydroDataError(f"hydro.file: {path} is not a readable hydro file ({str(err).splitlines()[0]}): "
                                 f"rebuild it with `ses-sim hydro build {vessel.source_path or vessel.name}`") from None
        _READ[key] = (ds, _hydro_sha256(vessel))
    ds, digest = _READ[key]
    return (ds.copy(deep=True) if copy else ds), digest


def load_hull_hydrodynamics(vessel: Vessel, equilibrium: Equilibrium) -> HullHydrodynamics:
    """The vessel's hydro data (:func:`read_hull_data`), checked to be built at this equilibrium."""
    ds, digest = read_hull_data(vessel)
    path = vessel.hydro_path()
    check_hydro_matches(ds, vessel, equilibrium, str(path))
    return HullHydrodynamics(ds, str(path), digest, vessel.hydro.kernel_duration_s)


#: how far a hydro file's displaced volume and waterplane area may lie from the hull geometry's
GEOMETRY_TOLERANCE = 0.02


def check_hydro_matches(ds: xr.Dataset, vessel: Vessel, equilibrium: Equilibrium, source: str) -> None:
    """Raise :class:`HydroDataError` if the BEM data was built for another hull, draft or trim.

    The hull: the file's displaced volume and its hydrostatic stiffness (waterplane area,
    pitch stiffness, their coupling) against the section table's at the file's draft and
    trim, within :data:`GEOMETRY_TOLERANCE`. Then the draft and trim against the equilibrium.
    """
    env = vessel.environment
    rebuild = f"rebuild it with `ses-sim hydro build {vessel.source_path or vessel.name}`"
    for key, expected in (("rho", env.rho_water_kg_m3), ("g", env.g_m_s2)):
        stored = float(ds.attrs.get(key, np.nan))
        if not abs(stored - expected) <= 1e-9 * max(1.0, abs(expected)):
            raise HydroDataError(f"hydro.file: {source} was built with {key} = {stored:g}, the vessel has "
                                 f"{expected:g}: {rebuild}")
    draft = float(ds.attrs.get("draft_m", np.nan))
    trim = float(ds.attrs.get("trim_rad", np.nan))
    if np.isfinite(draft) and np.isfinite(trim):
        geometry = table_hydrostatics(section_table(vessel), hull_extent(vessel).draft_m - draft, trim,
                                      env.rho_water_kg_m3, env.g_m_s2)
        rho_g = env.rho_water_kg_m3 * env.g_m_s2
        c = _pairs(ds["hydrostatic_stiffness"]) / rho_g
        own_c = geometry["stiffness"] / rho_g
        # (what, the file's, the geometry's, the scale of the difference)
        checks = [("displaced volume", float(ds["displaced_volume"]) if "displaced_volume" in ds else np.nan,
                   geometry["displaced_volume"], geometry["displaced_volume"]),
                  ("waterplane area (C33 / rho g)", c[0, 0], own_c[0, 0], own_c[0, 0]),
                  ("pitch stiffness (C55 / rho g)", c[1, 1], own_c[1, 1], own_c[1, 1]),
                  ("heave-pitch coupling (C35 / rho g)", c[0, 1], own_c[0, 1], np.sqrt(own_c[0, 0] * own_c[1, 1]))]
        for what, value, own, scale in checks:
            if np.isfinite(value) and not abs(value - own) <= GEOMETRY_TOLERANCE * scale:
                raise HydroDataError(
                    f"hydro.file: {source} has a {what} of {value:.4g} at its draft {draft:.3f} m, the hull geometry "
                    f"({vessel.hull.kind}) {own:.4g} (off by {abs(value - own) / scale:.1%} of it, beyond "
                    f"{GEOMETRY_TOLERANCE:.0%}): the file is of another hull: {rebuild}, or correct [hull]")
    if not (abs(draft - equilibrium.draft_m) <= vessel.hydro.draft_tolerance_m
            and abs(trim - equilibrium.trim_rad) <= TRIM_TOLERANCE_RAD):
        raise HydroDataError(
            f"hydro.file: {source} was built at draft {draft:.3f} m, trim {np.degrees(trim):.3f} deg but the "
            f"equilibrium is at draft {equilibrium.draft_m:.3f} m, trim {np.degrees(equilibrium.trim_rad):.3f} deg: "
            f"{rebuild}, or accept the file's "
            f"coefficients at this draft with a larger hydro.draft_tolerance_m (now {vessel.hydro.draft_tolerance_m:g})"
        )


def excitation_at(data: xr.Dataset, omega: np.ndarray, dofs: Sequence[str] = DOFS) -> np.ndarray:
    """Excitation per unit amplitude at wave frequencies ``omega``, shape (n, len(dofs)), complex
    (:func:`interpolate_excitation` of the data's)."""
    return interpolate_excitation(*_excitation_table(data, dofs), omega)


def _excitation_table(data: xr.Dataset, dofs: Sequence[str] = DOFS) -> tuple[np.ndarray, np.ndarray]:
    """The data's wave frequencies [rad/s] and excitation at them, (n_omega, len(dofs)) complex."""
    exc = data["excitation"].sel(influenced_dof=list(dofs)).transpose("omega", "influenced_dof")
    return exc["omega"].values.astype(float), exc.values.astype(complex)


def interpolate_excitation(omega_data: np.ndarray, excitation: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Excitation (n_data, n_dof) given at ``omega_data``, at the frequencies ``omega``: (n, n_dof) complex.

    Interpolated linearly in magnitude and unwrapped phase: referenced at x = 0, the
    phase of a long hull's excitation turns by up to a few radians per BEM frequency
    step, and a linear interpolation of real and imaginary parts would cut across the
    circle. Outside the BEM range the end values are held: the run cuts its wave
    spectrum at the BEM range, so this only matters below the first BEM frequency,
    where the force tends to its hydrostatic limit smoothly.
    """
    out = np.empty((omega.size, excitation.shape[1]), dtype=complex)
    for j in range(excitation.shape[1]):
        x = excitation[:, j]
        magnitude = np.interp(omega, omega_data, np.abs(x))
        phase = np.interp(omega, omega_data, np.unwrap(np.angle(x)))
        out[:, j] = magnitude * np.exp(1j * phase)
    return out


def wave_excitation(model: CraftModel, terms: HullTerms, sea: WaveComponents) -> np.ndarray:
    """The excitation the wave table sums, per unit amplitude, (n_components, 2) complex.

    The BEM's (:func:`interpolate_excitation`); with ``hull.restoring = "nonlinear"`` less the
    long-wave Froude–Krylov part that the restoring integrates itself
    (:func:`ses_sim.hydro.geometry.froude_krylov_long_wave`), so that at small amplitude
    the two together are the BEM's excitation again.
    """
    excitation = interpolate_excitation(terms.omega, terms.excitation, sea.omega)
    vessel = model.vessel
    if vessel.hull.restoring == "nonlinear":
        env = vessel.environment
        excitation = excitation - froude_krylov_long_wave(
            section_table(vessel), model.param("rigid_body.z3_eq"), model.param("rigid_body.z5_eq"),
            sea.wavenumber, env.rho_water_kg_m3, env.g_m_s2)
    return excitation


def _pairs(da: xr.DataArray) -> np.ndarray:
    """The (influenced, radiating) heave-pitch block of a 2-D coefficient, as ``da.sel`` would give it
    (in ``da``'s order of the two dimensions), by position: a case reads five of them."""
    if set(da.dims) == {"influenced_dof", "radiating_dof"} and all(da.indexes[d].is_unique for d in da.dims):
        where = [da.indexes[d].get_indexer(list(DOFS)) for d in da.dims]
        if all(np.all(w >= 0) for w in where):
            return da.values[np.ix_(*where)].real
    return da.sel(influenced_dof=list(DOFS), radiating_dof=list(DOFS)).values.real


def kernel_at_half_steps(hydro: HullHydrodynamics, dt_s: float, speed_m_s: float = 0.0) -> np.ndarray:
    """Retardation kernel at lags ``m dt/2`` up to the kernel duration, shape (n_lag, 2, 2).

    At speed the kernel is that of ``B(ω; U) − B∞(U)`` with the Salvesen–Tuck–Faltinsen
    terms (:func:`ses_sim.hydro.forward_speed.forward_speed_kernels`).
    """
    from .hydro.forward_speed import forward_speed_kernels
    from .hydro.kernels import retardation_kernels

    t = np.arange(0.0, hydro.kernel_duration_s + 0.25 * dt_s, 0.5 * dt_s)
    try:
        if speed_m_s > 0.0:
            K = forward_speed_kernels(hydro.data, speed_m_s, t)["K"]
        else:
            K = retardation_kernels(hydro.data, t)["K"]
    except ValueError as err:
        raise HydroDataError(f"hydro.kernel_duration_s: {str(err).splitlines()[0]}") from None
    return np.ascontiguousarray(K.sel(influenced_dof=list(DOFS), radiating_dof=list(DOFS))
                                .transpose("time", "influenced_dof", "radiating_dof").values.real)


def radiation_system_matrix(data: xr.Dataset, tolerance: float) -> np.ndarray:
    """State-space radiation ``[[A_r, B_r], [C_r, D_r]]`` fitted to the (speed-corrected) data.

    At speed the fit shares the heave states between the speed terms, which keeps
    the memory passive (:mod:`ses_sim.hydro.state_space`).
    """
    from .hydro.state_space import fit_radiation

    try:
        fit = fit_radiation(data, dofs=DOFS, tolerance=tolerance, max_order=FIT_MAX_ORDER)
    except ValueError as err:
        raise HydroDataError(f"hydro.state_space_tolerance: {str(err).splitlines()[0]} "
                             "(loosen the tolerance or use hydro.radiation = \"convolution\")") from None
    if not fit.passivity.passive:
        # a non-passive memory can feed energy into the motions: refuse rather than warn
        raise HydroDataError(
            f"hydro.radiation: the state-space fit is not passive (min eigenvalue ratio "
            f"{fit.passivity.min_eigenvalue_ratio:.2e} at {fit.passivity.omega_at_min:.3g} rad/s): "
            "use hydro.radiation = \"convolution\" or check the data with `ses-sim hydro inspect`")
    A, B, C, D = fit.block()
    return np.ascontiguousarray(np.block([[A, B], [C, D]]))


def cached_fit(data: xr.Dataset, tolerance: float) -> np.ndarray:
    """:func:`radiation_system_matrix`, fitted once per data, tolerance and fitting code.

    Kept in this process and on disk (``fits/`` of :func:`ses_sim.paths.cache_dir`),
    keyed by a hash of the coefficients the fit reads (speed-corrected and zero-speed,
    :data:`ses_sim.hydro.state_space.FIT_VARIABLES`), the tolerance and the sources of
    the fitting modules, so that the cases of a study that differ in the sea (or in
    anything else the fit does not see) pay no fit,
    while changed data or a changed fitter is fitted afresh. Each caller gets a copy.
    """
    from .hydro.state_space import FIT_MODULES, FIT_VARIABLES

    h = hashlib.sha256(repr((float(tolerance), FIT_MAX_ORDER)).encode())
    for name in FIT_VARIABLES:
        if name in data.variables:
            h.update(name.encode())
            h.update(np.ascontiguousarray(data[name].values).tobytes())
    h.update(repr(sorted((k, str(v)) for k, v in data.attrs.items())).encode())
    for module in FIT_MODULES:
        h.update(_module_source(f".hydro.{module}"))
    h.update(code_digest().encode())  # the libraries' versions (the fitting modules are hashed above)
    key = h.hexdigest()[:24]
    if key in _FITS:
        return _FITS[key].copy()
    kept = load_arrays("fits", key, ("system",))
    if kept is not None:
        system = kept["system"]
    else:
        system = radiation_system_matrix(data, tolerance)
        store_arrays("fits", key, {"system": system})
    _FITS[key] = system
    return system.copy()


def _module_source(relative: str) -> bytes:
    import importlib

    return Path(importlib.import_module(relative, __package__).__file__).read_bytes()


def speed_corrected(hydro: HullHydrodynamics, speed_m_s: float) -> xr.Dataset:
    """The hull data at forward speed: A(ω_e; U), B(ω_e; U), B∞(U), C∞(U) and X(ω; U) (STF terms).

    Beside them the zero-speed A⁰, B⁰ they were made from, which the state-space fit
    realizes (:func:`cached_fit`). The zero-speed data themselves at ``speed_m_s == 0``
    (:func:`ses_sim.hydro.forward_speed.apply_forward_speed`); made once per file and speed
    in a process, each caller gets a copy.
    """
    from .hydro.forward_speed import apply_forward_speed

    if speed_m_s <= 0.0:
        return hydro.data
    key = (hydro.sha256, float(speed_m_s))
    if key not in _AT_SPEED:
        try:
            _AT_SPEED[key] = apply_forward_speed(hydro.data, speed_m_s)
        except ValueError as err:
            raise HydroDataError(f"hydro.file: {hydro.source}: {str(err).splitlines()[0]}") from None
    return _AT_SPEED[key].copy(deep=True)


@dataclass(frozen=True)
class HullTerms:
    """The hull's coefficients at the craft's speed as a run takes them (:func:`hull_terms`).

    Arrays only, so that a run set up from the cache (:func:`run_hull_terms`) does not
    parse the hydro file.

    Attributes
    ----------
    source, sha256 : the hydro file and the hash of its content.
    omega : the BEM wave frequencies [rad/s].
    excitation : X(ω; U) per unit wave amplitude at ``omega``, (n_omega, 2) complex [N/m, N m/m].
    added_mass_inf, damping_inf, stiffness_inf : A∞(U), B∞(U), C∞(U), heave-pitch (2, 2).
    hydrostatic_stiffness : the BEM mesh's, (2, 2).
    kernel : retardation kernel at half-step lags (n_lag, 2, 2), or (1, 2, 2) zeros (no convolution).
    state_space : radiation system matrix ``[[A_r, B_r], [C_r, D_r]]``, or (2, 2) zeros (none).
    """

    source: str
    sha256: str
    omega: np.ndarray
    excitation: np.ndarray
    added_mass_inf: np.ndarray
    damping_inf: np.ndarray
    stiffness_inf: np.ndarray
    hydrostatic_stiffness: np.ndarray
    kernel: np.ndarray
    state_space: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        """The fields as arrays (for :func:`ses_sim.paths.store_arrays`)."""
        return {name: np.asarray(getattr(self, name)) for name in self.__dataclass_fields__}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> "HullTerms":
        return cls(**{name: (str(a) if a.dtype.kind == "U" else a) for name, a in arrays.items()})

    @classmethod
    def fields(cls) -> tuple[str, ...]:
        return tuple(cls.__dataclass_fields__)


def hull_terms(hydro: HullHydrodynamics, vessel: Vessel, dt_s: float, memory: bool = True) -> HullTerms:
    """The hull data at the vessel's speed, checked, with the radiation memory the vessel's
    ``hydro.radiation`` asks for (none unless ``memory``)."""
    n_dof = len(DOFS)
    data = speed_corrected(hydro, vessel.speed_m_s)
    a_inf = _pairs(data["added_mass_inf"])
    if not (np.all(np.isfinite(a_inf)) and a_inf[0, 0] > 0.0 and a_inf[1, 1] > 0.0):
        # a body in water always adds mass: a negative or missing A∞ is a bad solve or a sign slip
        raise HydroDataError(f"hydro.file: {hydro.source}: A∞ is not physical (A33∞ = {a_inf[0, 0]:.3g} kg, "
                             f"A55∞ = {a_inf[1, 1]:.3g} kg m²; both must be positive): rebuild it, or check the "
                             "convention of the file it came from")
    zeros = np.zeros((n_dof, n_dof))
    kernel, state_space = np.zeros((1, n_dof, n_dof)), zeros
    if memory and vessel.hydro.radiation == "convolution":
        kernel = kernel_at_half_steps(hydro, dt_s, vessel.speed_m_s)
    elif memory:
        state_space = cached_fit(data, vessel.hydro.state_space_tolerance)
    omega, excitation = _excitation_table(data)
    return HullTerms(
        source=hydro.source, sha256=hydro.sha256, omega=omega, excitation=excitation, added_mass_inf=a_inf,
        damping_inf=_pairs(data["damping_inf"]) if "damping_inf" in data else zeros,
        stiffness_inf=_pairs(data["stiffness_inf"]) if "stiffness_inf" in data else zeros,
        hydrostatic_stiffness=hydro.matrix("hydrostatic_stiffness"), kernel=kernel, state_space=state_space)


def _hydro_sha256(vessel: Vessel) -> str:
    """:func:`ses_sim.paths.content_sha256` of the vessel's hydro file, a :class:`HydroDataError` if unreadable."""
    path = vessel.hydro_path()
    try:
        return content_sha256(path)
    except OSError as err:
        raise HydroDataError(f"hydro.file: {path} cannot be read ({err.strerror}): rebuild it with "
                             f"`ses-sim hydro build {vessel.source_path or vessel.name}`") from None


def run_hull_terms(vessel: Vessel, equilibrium: Equilibrium, dt_s: float, memory: bool = True) -> HullTerms | None:
    """:func:`hull_terms` of the vessel's hydro file (None with ``hydro.enabled`` false), kept on disk.

    Keyed by the file's content, the resolved vessel (and the content of its mesh file,
    :func:`ses_sim.hull_geometry.geometry_sha256`), the equilibrium, the step (for a
    kernel) and :func:`ses_sim.paths.code_digest`, so that a fresh process running a case
    set up before hashes the file but neither parses it nor fits; what the file is
    checked against (:func:`load_hull_hydrodynamics`) is all in the key, so a kept entry
    passed the checks.
    """
    if not vessel.hydro.enabled:
        return None
    path = vessel.hydro_path()
    key = None
    if path is not None and path.is_file():
        convolution = memory and vessel.hydro.radiation == "convolution"
        h = hashlib.sha256(repr((_hydro_sha256(vessel), resolved_toml(vessel), geometry_sha256(vessel),
                                 sorted(equilibrium.unknowns.items()), memory, dt_s if convolution else None,
                                 code_digest())).encode())
        key = h.hexdigest()[:24]
        kept = load_arrays("hull", key, HullTerms.fields())
        if kept is not None:
            return HullTerms.from_arrays(kept)
    terms = hull_terms(load_hull_hydrodynamics(vessel, equilibrium), vessel, dt_s, memory)
    if key is not None:
        store_arrays("hull", key, terms.arrays())
    return terms


def hydro_frequency_max(vessel: Vessel) -> float | None:
    """The highest wave frequency of the vessel's hydro data [rad/s], None without a file; kept on disk by
    the file's content (a sea is cut there before a run, which then needs the file no more)."""
    path = vessel.hydro_path()
    if not (vessel.hydro.enabled and path is not None and path.is_file()):
        return None
    key = hashlib.sha256(repr((_hydro_sha256(vessel), code_digest())).encode()).hexdigest()[:24]
    kept = load_arrays("hull", key, ("omega_max",))
    if kept is None:
        kept = {"omega_max": np.array(float(read_hull_data(vessel, copy=False)[0].omega.max()))}
        store_arrays("hull", key, kept)
    return float(kept["omega_max"])


def attach_terms(model: CraftModel, terms: HullTerms | None, sea: WaveComponents
                 ) -> tuple[CraftModel, np.ndarray, np.ndarray, np.ndarray | None]:
    """Pack the hull's added mass, stiffness, speed terms and radiation memory into the model.

    Returns
    -------
    (model, kernel at half-step lags, state-space system matrix, excitation
    (n_components, 2) or None). The radiation memory is either the kernel (direct
    convolution) or the system matrix; the other is empty. With ``terms`` None (hull
    hydrodynamics switched off) the hull adds nothing.
    """
    n_dof = len(DOFS)
    if terms is None:
        return model, np.zeros((1, n_dof, n_dof)), np.zeros((n_dof, n_dof)), None
    mass = rigid_body_mass_matrix(model.vessel) + terms.added_mass_inf
    packed = model.with_params({
        "rigid_body.minv": np.linalg.inv(mass).ravel(),
        "hydrostatics.stiffness": terms.hydrostatic_stiffness.ravel(),
        "radiation.k0": terms.kernel[0].ravel(),
        "radiation.b_inf": terms.damping_inf.ravel(),
        "radiation.c_inf": terms.stiffness_inf.ravel(),
        "radiation.a_bandwidth": float(radiation_bandwidth(terms.state_space)),
    })
    excitation = wave_excitation(packed, terms, sea) if sea.n_components else None
    return packed, terms.kernel, terms.state_space, excitation


def attach_hydrodynamics(
    model: CraftModel, hydro: HullHydrodynamics | None, sea: WaveComponents, dt_s: float, memory: bool = True
) -> tuple[CraftModel, np.ndarray, np.ndarray, np.ndarray | None]:
    """:func:`attach_terms` of the :func:`hull_terms` of ``hydro`` (None: the hull adds nothing)."""
    terms = None if hydro is None else hull_terms(hydro, model.vessel, dt_s, memory)
    return attach_terms(model, terms, sea)


#: trims below this [rad] are meshed as none (1e-10 rad moves the ends of a 100 m hull by 5 nm)
TRIM_ROUND_OFF_RAD = 1e-10


def build_hull_hydrodynamics(vessel: Vessel, path: str | Path | None = None, progress: bool = True) -> Path:
    """Run the BEM for the vessel's side hulls at its equilibrium draft and trim; write NetCDF.

    One hull is meshed at the solved heave and trim and solved alone, its coefficients
    doubled (:func:`ses_sim.hydro.bem.solve_hull_mesh`):

    - a box or Wigley hull by its own mesher (:func:`ses_sim.hydro.mesh.offset_demihull`):
      centred on the CG with both its symmetries, off it built at its own midship and
      moved there (exact untrimmed, an O(x_mid θ²) shift along the keel at a trim θ);
    - a sections hull lofted from its offset table
      (:func:`ses_sim.hydro.mesh.sections_hull_mesh`), a mesh hull read from its file
      (port-starboard symmetric if the file is), both then rotated and raised into place
      (:func:`ses_sim.hydro.mesh.immersed_hull`) and given a lid under their waterline
      (:func:`ses_sim.hydro.mesh.waterline_lid`).

    ``hydro.panel_size_m`` is the target panel edge of the meshers and of the lids (no
    longer than the hull's own longest edge); a mesh file keeps its own panels. The
    frequency range runs from ``hydro.omega_min_rad_s`` in steps of
    ``hydro.d_omega_rad_s`` up to the highest frequency the hull and lid resolve
    (panel ≤ λ/8); the kernel's higher frequencies come from the stated tail of
    :func:`ses_sim.hydro.kernels.retardation_kernels`.
    """
    from .hydro import mesh as hm
    from .hydro.bem import solve_hull_mesh
    from .hydro.dataset import write_hydro

    from .model import assemble
    from .equilibrium import solve_equilibrium

    if not vessel.hydro.enabled:
        raise HydroDataError(f"{vessel.name}: hydro.enabled is false: nothing to build")
    out = Path(path) if path is not None else vessel.hydro_path()
    if out is None:
        raise HydroDataError(f"{vessel.name}: set hydro.file or give an output path")
    h, hy, env = vessel.hull, vessel.hydro, vessel.environment
    eq = solve_equilibrium(assemble(vessel))
    # a trim of round-off (1e-19 rad for a craft balanced fore and aft) is none: the
    # meshes then keep their fore-aft symmetry and need no clip at the waterline
    trim = eq.trim_rad if abs(eq.trim_rad) > TRIM_ROUND_OFF_RAD else 0.0
    extent = hull_extent(vessel)
    try:
        if h.kind in ("box", "wigley"):
            mesh, lid = hm.offset_demihull(h.length_m, h.beam_m, eq.draft_m, hy.panel_size_m, trim,
                                           h.x_aft_m + 0.5 * h.length_m, shape=h.kind)
        else:
            if h.kind == "sections":
                t = h.sections
                # a row of vertices on the waterline: untrimmed, the clip then cuts no panel
                surface = hm.sections_hull_mesh(t.x_m, t.z_m, t.half_breadth_m, hy.panel_size_m, level_m=-eq.heave_m)
            else:
                from capytaine import Mesh

                from .hull_geometry import read_hull_mesh

                surface = hm.port_starboard_half(Mesh(*read_hull_mesh(vessel.mesh_path()), auto_check=False,
                                                      name=vessel.mesh_path().name))
            mesh = hm.immersed_hull(surface, eq.heave_m, trim)
            # no lid panel longer than the hull's: the lid would cap the frequency range
            lid = hm.waterline_lid(mesh, min(hy.panel_size_m, hm.max_panel_size(mesh)))
    except ValueError as err:
        raise HydroDataError(f"hull ({h.kind}): cannot mesh it at the equilibrium (draft {eq.draft_m:.3f} m, trim "
                             f"{np.degrees(trim):.3f} deg): {str(err).splitlines()[0]}") from None
    # the largest panel of the meshes actually built (diagonals, clipping) sets the range
    panel = max(hm.max_panel_size(mesh), hm.max_panel_size(lid))
    w_max = hm.resolved_omega_max(panel, env.g_m_s2)
    omega = np.arange(hy.omega_min_rad_s, w_max, hy.d_omega_rad_s)
    if omega.size == 0:
        fix = "refine the mesh file" if h.kind == "mesh" else "lower hydro.panel_size_m"
        raise HydroDataError(f"hydro.omega_min_rad_s: the {h.kind} hull's longest panel edge {panel:.3f} m resolves "
                             f"omega <= {w_max:.3f} rad/s only (panel <= lambda/8), below omega_min "
                             f"{hy.omega_min_rad_s:g} rad/s: {fix}")
    try:
        ds = solve_hull_mesh(mesh, lid, omega, draft_m=eq.draft_m, trim_rad=trim, hull_kind=h.kind, n_hulls=2,
                             length_m=extent.length_m, beam_m=extent.beam_m, rho=env.rho_water_kg_m3, g=env.g_m_s2,
                             progress=progress, cache=True,
                             source=(f"ses_sim.hull.build_hull_hydrodynamics: {h.kind} hull of {vessel.name}, "
                                     f"x {extent.x_aft_m:g} .. {extent.x_fwd_m:g} m"))
    except ValueError as err:
        raise HydroDataError(f"hydro: {str(err).splitlines()[0]}") from None
    ds.attrs.update(vessel=vessel.name)
    write_hydro(ds, out)
    return out
