"""State-space realization of the radiation memory: the realization and its fit.

The convolution ``∫₀ᵗ K(t−τ) η̇(τ) dτ`` of the Cummins equation is replaced by states
integrated inside the Runge–Kutta step, ``ẋ = A_r x + B_r η̇`` and
``F_mem = C_r x + D_r η̇``. Each DOF pair (i, j) gets a SISO realization of its memory
transfer function (force on DOF i from the velocity of DOF j)::

    K_ij(jω) = B_ij(ω) − B∞_ij + jω (A_ij(ω) − A∞_ij + C∞_ij/ω²)

fitted by vector fitting (:mod:`ses_sim.hydro.vector_fitting`) with K(0) = 0 and
Re K_ii ≥ 0 imposed, its order grown until the rebuilt A and B are within the
tolerance; the whole memory is then checked passive (:mod:`ses_sim.hydro.passivity`).
At forward speed the STF speed terms ride on the zero-speed Heave-Heave states
(:func:`fit_radiation_at_speed`). The method, its choices and the derivations:
docs/model.md, Radiation, State-space realisation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import xarray as xr

from .dataset import MATRIX_DIMS
from .forward_speed import HEAVE, PITCH, ZERO_SPEED_NAMES, apply_forward_speed, zero_speed_radiation
from .kernels import DEFAULT_EXTENSION_FACTOR, DEFAULT_TAIL_POWER, pair_scales, retardation_kernels
from .passivity import PASSIVITY_RTOL, PassivityReport, enforce_passivity, passivity_grids
from .passivity import is_passive  # noqa: F401  (the check of a fit, importable from here too)
from .vector_fitting import era, realize, vector_fit

#: Number of tail rows appended above the last BEM frequency (FDI).
N_TAIL_POINTS = 40
#: Shares of the tolerance the Heave-Heave fit may spend on the speed terms it
#: carries, tried in turn until the pitch pairs also fit (forward speed).
SPEED_BUDGETS = (1.0, 0.7, 0.5)
#: Variables of a hydro dataset the fit reads (with its attrs): what the fit cache
#: of ses_sim.hull keys on.
FIT_VARIABLES = ("omega", "added_mass", "radiation_damping", "added_mass_inf", "damping_inf",
                 "stiffness_inf", *ZERO_SPEED_NAMES.values())
#: Modules of ses_sim.hydro whose code makes the fit: the fit cache keys on their sources.
FIT_MODULES = ("state_space", "vector_fitting", "passivity", "forward_speed", "kernels", "dataset")


@dataclass(frozen=True, eq=False)
class PairRealization:
    """SISO realization of the memory of one DOF pair.

    Attributes
    ----------
    influenced, radiating : str
        Force DOF i and velocity DOF j.
    a : (n, n) float64 array
        State matrix [1/s]; block diagonal (1×1 real poles, 2×2 rotation
        blocks for complex pairs).
    b : (n,) float64 array
        Input vector (velocity of DOF j to states).
    c : (n,) float64 array
        Output vector (states to force of DOF i) [pair kernel units,
        e.g. N/(m/s)/s for Heave-Heave].
    d : float
        Feed-through [N s/m ... per pair]; 0 unless the passivity fix set it.
    damping_error, added_mass_error : float
        max |B_fit − B_BEM| and max |A_fit − A_BEM| over the judged range,
        divided by the pair scales.
    """

    influenced: str
    radiating: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float
    damping_error: float
    added_mass_error: float

    @property
    def order(self) -> int:
        """Number of states of this pair."""
        return int(self.b.size)

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``a`` [rad/s], conjugate pairs both listed."""
        return np.linalg.eigvals(self.a) if self.order else np.zeros(0, complex)

    def __post_init__(self) -> None:
        if self.order and np.max(self.poles.real) >= 0.0:
            raise ValueError(f"pair {self.influenced}-{self.radiating}: realization is not "
                             f"stable (max Re eigenvalue {np.max(self.poles.real):.3g} 1/s)")


@dataclass(frozen=True, eq=False)
class SharedStates:
    """Extra input columns and output rows on the states of one pair.

    This is how the forward-speed terms are carried (see
    :func:`fit_radiation_at_speed`): the Heave-Heave states are also driven
    by the pitch velocity and also read into the pitch moment.

    Attributes
    ----------
    pair : (str, str)
        (influenced, radiating) of the pair whose states are shared.
    inputs : tuple of (str, (n,) array)
        (velocity DOF, extra B column on those states).
    outputs : tuple of (str, (n,) array)
        (force DOF, extra C row on those states).
    """

    pair: tuple[str, str]
    inputs: tuple[tuple[str, np.ndarray], ...] = ()
    outputs: tuple[tuple[str, np.ndarray], ...] = ()


@dataclass(frozen=True, eq=False)
class RadiationStateSpace:
    """Radiation memory of n_dof DOFs as block-diagonal state space.

    Attributes
    ----------
    dofs : tuple of str
        DOF order of the velocity input and force output.
    pairs : tuple of PairRealization
        One per (i, j), row-major over ``dofs``; order-0 pairs have no states.
    b_inf, c_inf : (n_dof, n_dof) float64 arrays
        B∞ [N s/m ...] and C∞ [N/m ...] removed before the fit.
    method : str
        ``"fdi"`` or ``"era"``.
    tolerance : float
        Acceptance threshold of the fit errors.
    omega_judged : (2,) float64 array
        First and last BEM frequency the errors were judged on [rad/s].
    fit_time_s : float
        Wall time of :func:`fit_radiation` [s].
    passivity : PassivityReport or None
        Check on ``PASSIVITY_OMEGA`` (or the grid passed to the fit); None
        for a hand-built instance.
    shared : tuple of SharedStates
        Extra inputs/outputs on the states of some pairs (forward speed:
        the STF speed terms on the Heave-Heave states); empty at zero speed.
    speed_m_s : float
        Forward speed U [m/s] of the fit (0 at zero speed).
    """

    dofs: tuple[str, ...]
    pairs: tuple[PairRealization, ...]
    b_inf: np.ndarray
    c_inf: np.ndarray
    method: str
    tolerance: float
    omega_judged: np.ndarray
    fit_time_s: float = 0.0
    passivity: PassivityReport | None = None
    shared: tuple[SharedStates, ...] = ()
    speed_m_s: float = 0.0

    @property
    def n_dof(self) -> int:
        """Number of DOFs."""
        return len(self.dofs)

    @property
    def n_states(self) -> int:
        """Total number of memory states."""
        return sum(p.order for p in self.pairs)

    @property
    def orders(self) -> dict[tuple[str, str], int]:
        """Order of each pair, keyed by (influenced, radiating)."""
        return {(p.influenced, p.radiating): p.order for p in self.pairs}

    def pair(self, influenced: str, radiating: str) -> PairRealization:
        """The realization of one pair by DOF names."""
        return self.pairs[self.dofs.index(influenced) * self.n_dof + self.dofs.index(radiating)]

    def state_groups(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per pair with states: (a, B, C) with B (order, n_dof), C (n_dof, order).

        B holds the pair's own b in column j plus any shared input columns, C
        its own c in row i plus any shared output rows; the MIMO response is
        Σ C (sI − a)⁻¹ B + D_r.
        """
        groups = []
        shared = {sh.pair: sh for sh in self.shared}
        for p in self.pairs:
            if p.order == 0:
                continue
            i, j = self.dofs.index(p.influenced), self.dofs.index(p.radiating)
            b = np.zeros((p.order, self.n_dof))
            c = np.zeros((self.n_dof, p.order))
            b[:, j] = p.b
            c[i, :] = p.c
            sh = shared.get((p.influenced, p.radiating))
            if sh is not None:
                for dof, vec in sh.inputs:
                    b[:, self.dofs.index(dof)] += vec
                for dof, vec in sh.outputs:
                    c[self.dofs.index(dof), :] += vec
            groups.append((p.a, b, c))
        return groups

    def block(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Assembled MIMO realization as plain C-contiguous float64 arrays.

        Returns
        -------
        A_r : (n_s, n_s) array
            Block-diagonal state matrix [1/s].
        B_r : (n_s, n_dof) array
            Velocity vector to states: the states of pair (i, j) read column j
            (at forward speed the Heave-Heave states also read the pitch
            velocity, see :class:`SharedStates`).
        C_r : (n_dof, n_s) array
            States to forces: pair (i, j) writes row i (at forward speed the
            Heave-Heave states also write the pitch moment).
        D_r : (n_dof, n_dof) array
            Feed-through (zero unless the passivity fix set it).
        """
        n_s, n = self.n_states, self.n_dof
        a_r = np.zeros((n_s, n_s))
        b_r = np.zeros((n_s, n))
        c_r = np.zeros((n, n_s))
        d_r = np.zeros((n, n))
        for p in self.pairs:
            d_r[self.dofs.index(p.influenced), self.dofs.index(p.radiating)] = p.d
        k = 0
        for a, b, c in self.state_groups():
            sl = slice(k, k + a.shape[0])
            a_r[sl, sl] = a
            b_r[sl] = b
            c_r[:, sl] = c
            k += a.shape[0]
        return (np.ascontiguousarray(a_r), np.ascontiguousarray(b_r),
                np.ascontiguousarray(c_r), np.ascontiguousarray(d_r))

    def response(self, omega: np.ndarray) -> np.ndarray:
        """K_fit(jω), (omega, n_dof, n_dof) complex: Re = B − B∞ [N s/m ...], Im = ω(A − A∞ + C∞/ω²).

        ``omega`` [rad/s] is taken as a 1-D array.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.n_dof
        k = np.zeros((omega.size, n, n), dtype=complex)
        k += self.block()[3][None]
        for a, b, c in self.state_groups():
            mats = 1j * omega[:, None, None] * np.eye(a.shape[0]) - a[None]
            k += c[None] @ np.linalg.solve(mats, np.broadcast_to(b, (omega.size, *b.shape)))
        return k

    def errors(self) -> xr.Dataset:
        """Per-pair fit errors and orders.

        Returns
        -------
        xarray.Dataset
            ``damping_error``, ``added_mass_error`` (relative to the pair
            scales) and ``order``, each (influenced_dof, radiating_dof).
        """
        n = self.n_dof
        shape = (n, n)
        eb = np.array([p.damping_error for p in self.pairs]).reshape(shape)
        ea = np.array([p.added_mass_error for p in self.pairs]).reshape(shape)
        order = np.array([p.order for p in self.pairs]).reshape(shape)
        coords = {"influenced_dof": list(self.dofs), "radiating_dof": list(self.dofs)}
        return xr.Dataset({"damping_error": (MATRIX_DIMS, eb, {"units": "1"}),
                           "added_mass_error": (MATRIX_DIMS, ea, {"units": "1"}),
                           "order": (MATRIX_DIMS, order)}, coords=coords)

    def __post_init__(self) -> None:
        if len(self.pairs) != self.n_dof**2:
            raise ValueError(f"expected {self.n_dof**2} pairs for DOFs {self.dofs}, "
                             f"got {len(self.pairs)}")
        a_r = self.block()[0]
        if a_r.size and np.max(np.linalg.eigvals(a_r).real) >= 0.0:
            raise ValueError("assembled radiation state space is not stable")


# --------------------------------------------------------------------------
# Fit driver
# --------------------------------------------------------------------------

def _as_matrix(x: xr.DataArray | np.ndarray | None, dofs: Sequence[str]) -> np.ndarray:
    n = len(dofs)
    if x is None:
        return np.zeros((n, n))
    if isinstance(x, xr.DataArray):
        return x.sel(influenced_dof=list(dofs), radiating_dof=list(dofs)).transpose(*MATRIX_DIMS).values
    x = np.asarray(x, dtype=float)
    if x.shape != (n, n):
        raise ValueError(f"expected a {n}x{n} matrix for DOFs {list(dofs)}, got shape {x.shape}")
    return x


def _pair_response(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float,
                   omega: np.ndarray) -> np.ndarray:
    """c (jωI − a)⁻¹ b + d at every ω."""
    if b.size == 0:
        return np.full(omega.size, d, dtype=complex)
    eye = np.eye(b.size)
    mats = 1j * omega[:, None, None] * eye - a[None]
    return np.linalg.solve(mats, np.broadcast_to(b, (omega.size, b.size))[..., None])[..., 0] @ c + d


def _make_pair(i: str, j: str, poles: np.ndarray, coef: np.ndarray, data: "_PairData",
               d: float = 0.0) -> PairRealization:
    """Realize (poles, coef) and judge it: B error on Re K, A error on Im K / ω."""
    a, b = realize(poles)
    c = coef * data.b_scale
    k_fit = _pair_response(a, b, c, d, data.omega)
    eb = float(np.max(np.abs(k_fit.real - data.b_mem)) / data.b_scale)
    ea = float(np.max(np.abs(k_fit.imag / data.omega - data.a_mem)) / data.a_scale)
    return PairRealization(i, j, a, b, c, float(d), eb, ea)


@dataclass(frozen=True)
class _PairData:
    """Targets of one pair: judged on the BEM range, fitted on it plus the tail."""

    omega: np.ndarray        # judged BEM frequencies [rad/s]
    b_mem: np.ndarray        # B − B∞ there
    a_mem: np.ndarray        # A − A∞ + C∞/ω² there
    b_scale: float
    a_scale: float
    omega_fit: np.ndarray    # fit frequencies [rad/s] (BEM subset + tail)
    k_fit: np.ndarray        # K(jω)/b_scale there
    w_re: np.ndarray         # row weights of Re and Im
    w_im: np.ndarray


def _pair_data(omega: np.ndarray, fit_mask: np.ndarray, b_mem: np.ndarray, a_mem: np.ndarray,
               b_scale: float, a_scale: float, tail_power: float,
               extension_factor: float) -> _PairData:
    """Fit rows of one pair.

    Weights follow the judging: an error δ in Re K is a damping error δ, in
    Im K an added-mass error δ/ω. Above ω_c the tail B(ω_c)(ω_c/ω)^n of
    ses_sim.hydro.kernels is appended as Re-only rows up to ``extension_factor`` ω_c:
    without it the poles are placed with no information above the mesh cap,
    and keeping Re K ≥ 0 there then costs 4–6 extra states per pair on
    ses35. Im has no stated law above ω_c, so its rows are left out.
    """
    wc = omega[-1]
    n_tail = N_TAIL_POINTS if extension_factor > 1 else 0
    omega_tail = np.geomspace(wc, extension_factor * wc, n_tail + 1)[1:]
    b_tail = b_mem[-1] * (wc / omega_tail) ** tail_power
    k_bem = (b_mem + 1j * omega * a_mem) / b_scale
    return _PairData(
        omega, b_mem, a_mem, b_scale, a_scale,
        np.concatenate([omega[fit_mask], omega_tail]),
        np.concatenate([k_bem[fit_mask], b_tail / b_scale + 0j]),
        np.ones(fit_mask.sum() + omega_tail.size),
        np.concatenate([b_scale / (omega[fit_mask] * a_scale), np.zeros(omega_tail.size)]))


def fit_radiation(ds: xr.Dataset, dofs: Sequence[str] = ("Heave", "Pitch"), tolerance: float = 0.02,
                  max_order: int = 16, omega_fit: np.ndarray | None = None, method: str = "fdi",
                  b_inf: xr.DataArray | np.ndarray | None = None,
                  c_inf: xr.DataArray | np.ndarray | None = None,
                  omega_passivity: np.ndarray | None = None,
                  tail_power: float = DEFAULT_TAIL_POWER,
                  extension_factor: float = DEFAULT_EXTENSION_FACTOR,
                  kernel_dt_s: float = 0.1, kernel_t_max_s: float = 60.0,
                  share_speed_states: bool = True) -> RadiationStateSpace:
    """Fit a stable, passive state-space radiation memory to a hydro dataset.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydro dataset: ``added_mass``, ``radiation_damping`` (omega,
        influenced_dof, radiating_dof) and ``added_mass_inf``. Data from
        :func:`ses_sim.hydro.forward_speed.apply_forward_speed` (attrs
        ``forward_speed`` ≠ 0 and ``a33_zero_frequency``) are fitted as
        :func:`fit_radiation_at_speed` does, from the zero-speed coefficients
        they keep (unless ``share_speed_states`` is False or ``b_inf``/``c_inf``
        are given, or ``method="era"``).
    dofs : sequence of str, optional
        DOFs, in the order of the velocity and force vectors.
    tolerance : float, optional
        Largest accepted A and B error per pair (max abs error over the judged
        range / pair scale, as in :func:`ses_sim.hydro.kernels.ogilvie_check`).
    max_order : int, optional
        Largest number of states tried per pair.
    omega_fit : array, optional
        Subset of the BEM frequencies to fit on [rad/s] (FDI). Default: every
        BEM frequency up to ``ds.attrs["omega_resolved_max"]`` (all if absent).
        Errors are always judged on that default range.
    method : {"fdi", "era"}, optional
        Frequency-domain vector fitting (default) or ERA on K(t); see the
        docs/model.md (State-space realisation) for why FDI is the default.
    b_inf : (n_dof, n_dof) array or DataArray, optional
        B∞ [N s/m ...], subtracted from B before the fit (forward speed).
        Default: ``ds["damping_inf"]`` if present (ses_sim.hydro.forward_speed), else 0.
    c_inf : (n_dof, n_dof) array or DataArray, optional
        C∞ [N/m ...]: the fit target is B − B∞ + jω(A − A∞ + C∞/ω²).
        Default: ``ds["stiffness_inf"]`` if present, else 0.
    omega_passivity : array, optional
        Dense grid of the passivity check [rad/s]. Default ``PASSIVITY_OMEGA``.
    tail_power, extension_factor : float, optional
        Damping tail above the last judged frequency ω_c, as in
        :func:`ses_sim.hydro.kernels.retardation_kernels`: B ∝ ω^−tail_power up to
        extension_factor · ω_c (fit rows for FDI; the kernel for ERA).
        ``extension_factor <= 1`` fits the BEM data alone (FDI).
    kernel_dt_s, kernel_t_max_s : float, optional
        Kernel sampling step and window [s] of the ERA method (zero speed
        only: retardation_kernels has no B∞/C∞).
    share_speed_states : bool, optional
        At forward speed, realize the STF speed terms on the shared
        Heave-Heave states (default, passive by construction). False fits
        the four speed-corrected pairs separately (the older path: within
        tolerance, but not passive below the BEM range).

    Returns
    -------
    RadiationStateSpace

    Raises
    ------
    ValueError
        If a pair cannot be fitted within ``tolerance`` (and passive on the
        diagonal) up to ``max_order``: the message names the pair and the best
        error reached.
    """
    start = time.perf_counter()
    if method not in ("fdi", "era"):
        raise ValueError(f"method must be 'fdi' or 'era', got {method!r}")
    dofs = tuple(str(d) for d in dofs)
    speed = float(ds.attrs.get("forward_speed", 0.0))
    if (share_speed_states and speed != 0.0 and method == "fdi" and b_inf is None
            and c_inf is None and "a33_zero_frequency" in ds.attrs):
        return _fit_speed(zero_speed_radiation(ds), ds, speed, float(ds.attrs["a33_zero_frequency"]),
                          dofs, tolerance, max_order, omega_fit, omega_passivity, tail_power,
                          extension_factor, start)
    b_inf_m = _as_matrix(ds.get("damping_inf") if b_inf is None else b_inf, dofs)
    c_inf_m = _as_matrix(ds.get("stiffness_inf") if c_inf is None else c_inf, dofs)
    if method == "era" and (np.any(b_inf_m) or np.any(c_inf_m)):
        raise ValueError("method='era' works from the zero-speed kernel; use 'fdi' with B_inf/C_inf")
    omega_pass, omega_con = passivity_grids(omega_passivity)
    tg = _targets(ds, dofs, b_inf_m, c_inf_m)
    sub, omega, b_mem, a_mem, a_scale, b_scale = (tg.sub, tg.omega, tg.b_mem, tg.a_mem,
                                                  tg.a_scale, tg.b_scale)
    fit_mask = _fit_mask(omega, omega_fit)
    k_samples = None
    if method == "era":
        k_ds = retardation_kernels(sub, np.arange(0.0, kernel_t_max_s + kernel_dt_s / 2, kernel_dt_s),
                                   omega_ext_max=extension_factor * omega[-1], tail_power=tail_power)
        k_samples = k_ds["K"].transpose("time", *MATRIX_DIMS).values

    pairs = []
    for ii, i in enumerate(dofs):
        for jj, j in enumerate(dofs):
            data = _pair_data(omega, fit_mask, b_mem[:, ii, jj], a_mem[:, ii, jj], b_scale[ii, jj],
                              a_scale[ii, jj], tail_power, extension_factor)
            k_t = None if k_samples is None else (k_samples[:, ii, jj], kernel_dt_s)
            pairs.append(_fit_pair(i, j, data, tolerance, max_order, k_t,
                                   omega_con if ii == jj else None))
    ss = RadiationStateSpace(dofs, tuple(pairs), b_inf_m, c_inf_m, method, float(tolerance),
                             np.array([omega[0], omega[-1]]))
    ss = enforce_passivity(ss, omega_pass, omega, b_mem, a_mem, b_scale)
    return replace(ss, fit_time_s=time.perf_counter() - start)


@dataclass(frozen=True)
class _Targets:
    """Memory targets and pair scales of a dataset on its resolved BEM range."""

    sub: xr.Dataset
    omega: np.ndarray        # resolved BEM frequencies [rad/s]
    b_mem: np.ndarray        # (omega, n, n): B − B∞
    a_mem: np.ndarray        # (omega, n, n): A − A∞ + C∞/ω²
    a_scale: np.ndarray      # (n, n) pair scales of A and B
    b_scale: np.ndarray
    a_inf: np.ndarray


def _targets(ds: xr.Dataset, dofs: Sequence[str], b_inf_m: np.ndarray, c_inf_m: np.ndarray) -> _Targets:
    """Re K = B − B∞ and Im K / ω = A − A∞ + C∞/ω² up to ``omega_resolved_max``."""
    w_max = float(ds.attrs.get("omega_resolved_max", np.inf))
    sub = ds.sel(omega=ds.omega[ds.omega <= w_max * (1 + 1e-12)],
                 influenced_dof=list(dofs), radiating_dof=list(dofs))
    omega = np.asarray(sub.omega.values, dtype=float)
    a_bem = sub["added_mass"].transpose("omega", *MATRIX_DIMS).values
    b_bem = sub["radiation_damping"].transpose("omega", *MATRIX_DIMS).values
    a_inf = _as_matrix(sub["added_mass_inf"], dofs)
    a_scale = pair_scales(np.abs(sub["added_mass"]).max("omega")).transpose(*MATRIX_DIMS).values
    b_scale = pair_scales(np.abs(sub["radiation_damping"]).max("omega")).transpose(*MATRIX_DIMS).values
    return _Targets(sub, omega, b_bem - b_inf_m, a_bem - a_inf + c_inf_m / omega[:, None, None] ** 2,
                    a_scale, b_scale, a_inf)


def fit_radiation_at_speed(ds: xr.Dataset, speed_m_s: float, dofs: Sequence[str] = ("Heave", "Pitch"),
                           tolerance: float = 0.02, max_order: int = 16,
                           omega_fit: np.ndarray | None = None,
                           omega_passivity: np.ndarray | None = None,
                           tail_power: float = DEFAULT_TAIL_POWER,
                           extension_factor: float = DEFAULT_EXTENSION_FACTOR) -> RadiationStateSpace:
    """Passive state-space memory at forward speed, from zero-speed data (STF terms).

    The speed-corrected memory is realized from zero-speed fits of
    K33⁰, K35⁰, K53⁰, K55⁰ with the STF speed terms on the K33⁰ states (see
    docs/model.md, "At speed, the heave states are shared"): its Hermitian part is a
    congruence of the zero-speed one, so it is passive when they are.

    Parameters
    ----------
    ds : xarray.Dataset
        ZERO-speed hydro dataset (DOFs Heave and Pitch), as for
        :func:`ses_sim.hydro.forward_speed.apply_forward_speed`; ``excitation`` and
        ``froude_krylov`` are not needed.
    speed_m_s : float
        Forward speed U [m/s]; 0 gives :func:`fit_radiation` of ``ds``.
    dofs, tolerance, max_order, omega_fit, omega_passivity, tail_power, extension_factor
        As in :func:`fit_radiation`. ``tolerance`` is judged against the STF
        data ``apply_forward_speed(ds, U, tail_power)`` (pair scales of the
        speed-corrected A and B); ``tail_power`` also sets A33(0) of C∞,55.

    Returns
    -------
    RadiationStateSpace
        With ``b_inf``/``c_inf`` the B∞(U)/C∞(U) of the STF data (they stay
        in the equation of motion), ``speed_m_s`` = U, and ``shared`` the
        speed terms. ``pair(i, j)`` holds the zero-speed part's states; its
        errors are those of the whole speed-corrected pair.

    Raises
    ------
    ValueError
        If ``ds`` already holds speed terms, lacks Heave or Pitch, or a pair
        cannot be fitted within ``tolerance``.
    """
    start = time.perf_counter()
    if float(ds.attrs.get("forward_speed", 0.0)) != 0.0:
        raise ValueError("fit_radiation_at_speed takes zero-speed data; pass data from "
                         "apply_forward_speed to fit_radiation instead")
    dofs = tuple(str(d) for d in dofs)
    u = float(speed_m_s)
    if u == 0.0:
        return fit_radiation(ds, dofs=dofs, tolerance=tolerance, max_order=max_order,
                             omega_fit=omega_fit, omega_passivity=omega_passivity,
                             tail_power=tail_power, extension_factor=extension_factor)
    ds_u = _stf_radiation(ds, u, tail_power)
    return _fit_speed(ds, ds_u, u, float(ds_u.attrs["a33_zero_frequency"]), dofs, tolerance,
                      max_order, omega_fit, omega_passivity, tail_power, extension_factor, start)


def _stf_radiation(ds: xr.Dataset, u: float, tail_power: float) -> xr.Dataset:
    """The radiation part of :func:`apply_forward_speed` (no excitation needed)."""
    base = ds[["added_mass", "radiation_damping", "added_mass_inf"]]
    if "froude_krylov" not in ds:
        zeros = xr.zeros_like(ds["added_mass"].isel(radiating_dof=0, drop=True), dtype=complex)
        base = base.assign(excitation=zeros, froude_krylov=zeros)
    else:
        base = base.assign(excitation=ds["excitation"], froude_krylov=ds["froude_krylov"])
    return apply_forward_speed(base, u, tail_power)


def speed_terms(a: np.ndarray, b: np.ndarray, c: np.ndarray,
                speed_m_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Extra pitch input column and pitch output row on a K33⁰ realization (a, b, c).

    Returns (b₅, c₅) = (U a⁻¹ b, −U c a⁻¹): with them the states
    ẋ = a x + b η̇₃ + b₅ η̇₅ give F₃ += c x and F₅ += c₅ x, i.e. the memory
    pairs K35 += U K33⁰(s)/s, K53 −= U K33⁰(s)/s and
    K55 −= U² (K33⁰(s) − s K33⁰′(0))/s² (needs K33⁰(0) = −c a⁻¹ b = 0).
    """
    a_inv = np.linalg.inv(a)
    return speed_m_s * (a_inv @ b), -speed_m_s * (c @ a_inv)


def _speed_weighted(data: _PairData, u: float, tu: _Targets, ih: int, ip: int) -> _PairData:
    """Heave-Heave fit rows weighted by every pair error they feed at speed U.

    A K33⁰ error δ = δr + jωδA gives errors U δA in B35, −U δr/ω² in A35,
    U² δr/ω² in B55 and U² δA/ω² in A55 (each judged on its pair scale at
    speed): at low ω those outweigh the Heave-Heave error itself.
    """
    w, bs = data.omega_fit, data.b_scale
    a_sc, b_sc = tu.a_scale, tu.b_scale
    a_c = min(a_sc[ih, ip], a_sc[ip, ih])
    b_c = min(b_sc[ih, ip], b_sc[ip, ih])
    w_re = np.sqrt(data.w_re**2 + (u * bs / (w**2 * a_c))**2 + (u**2 * bs / (w**2 * b_sc[ip, ip]))**2)
    w_im = np.where(data.w_im > 0, np.sqrt(
        data.w_im**2 + (u * bs / (w * b_c))**2 + (u**2 * bs / (w**3 * a_sc[ip, ip]))**2), 0.0)
    return replace(data, w_re=w_re, w_im=w_im)


def _fit_speed(ds0: xr.Dataset, ds_u: xr.Dataset, u: float, a33_zero: float, dofs: tuple[str, ...],
               tolerance: float, max_order: int, omega_fit: np.ndarray | None,
               omega_passivity: np.ndarray | None, tail_power: float, extension_factor: float,
               start: float) -> RadiationStateSpace:
    """Zero-speed fits plus the STF speed terms on the shared K33⁰ states (docs/model.md)."""
    if HEAVE not in dofs or PITCH not in dofs:
        raise ValueError(f"the forward-speed fit needs DOFs {HEAVE} and {PITCH}, got {list(dofs)}")
    n = len(dofs)
    ih, ip = dofs.index(HEAVE), dofs.index(PITCH)
    omega_pass, omega_con = passivity_grids(omega_passivity)
    b_inf = _as_matrix(ds_u.get("damping_inf"), dofs)
    c_inf = _as_matrix(ds_u.get("stiffness_inf"), dofs)
    t0 = _targets(ds0, dofs, np.zeros((n, n)), np.zeros((n, n)))
    tu = _targets(ds_u, dofs, b_inf, c_inf)
    omega = t0.omega
    fit_mask = _fit_mask(omega, omega_fit)
    # Speed parts of the memory targets (zero in Heave-Heave).
    d_b, d_a = tu.b_mem - t0.b_mem, tu.a_mem - t0.a_mem
    speed_pairs = ((ih, ip), (ip, ih), (ip, ip))

    def data_of(ii: int, jj: int) -> _PairData:
        return _pair_data(omega, fit_mask, t0.b_mem[:, ii, jj], t0.a_mem[:, ii, jj],
                          t0.b_scale[ii, jj], t0.a_scale[ii, jj], tail_power, extension_factor)

    def speed_response(p: PairRealization) -> np.ndarray:
        """(omega, n, n) memory the speed terms on p's states add."""
        k = np.zeros((omega.size, n, n), complex)
        if p.order == 0:
            return k
        b5, c5 = speed_terms(p.a, p.b, p.c, u)
        mats = 1j * omega[:, None, None] * np.eye(p.order) - p.a[None]
        x3 = np.linalg.solve(mats, np.broadcast_to(p.b, (omega.size, p.order))[..., None])[..., 0]
        x5 = np.linalg.solve(mats, np.broadcast_to(b5, (omega.size, p.order))[..., None])[..., 0]
        k[:, ih, ip], k[:, ip, ih], k[:, ip, ip] = x5 @ p.c, x3 @ c5, x5 @ c5
        return k

    def pair_errors(k: np.ndarray, ii: int, jj: int, db: np.ndarray, da: np.ndarray) -> tuple[float, float]:
        return (float(np.max(np.abs(k.real - db)) / tu.b_scale[ii, jj]),
                float(np.max(np.abs(k.imag / omega - da)) / tu.a_scale[ii, jj]))

    data33 = _speed_weighted(data_of(ih, ih), u, tu, ih, ip)
    # K33⁰′(0) = A33(0) − A33∞: the memory's zero-frequency limit matches C∞,55 = −U² A33(0).
    slope0 = (a33_zero - t0.a_inf[ih, ih]) / t0.b_scale[ih, ih]
    error: ValueError | None = None
    for budget in SPEED_BUDGETS:
        def judge33(cand: PairRealization) -> tuple[PairRealization, float]:
            k = speed_response(cand)
            worst = max(max(pair_errors(k[:, ii, jj], ii, jj, d_b[:, ii, jj], d_a[:, ii, jj]))
                        for ii, jj in speed_pairs)
            return cand, max(cand.damping_error, cand.added_mass_error, worst / budget)

        try:
            p33 = _fit_pair(HEAVE, HEAVE, data33, tolerance, max_order, None, omega_con, slope0,
                            judge33, f"its speed terms at {budget:.0%} of the tolerance")
        except ValueError as err:
            error = error or err
            break
        k_speed = speed_response(p33)
        pairs: list[PairRealization] = []
        try:
            for ii, i in enumerate(dofs):
                for jj, j in enumerate(dofs):
                    if (ii, jj) == (ih, ih):
                        pairs.append(p33)
                        continue

                    def judge(cand: PairRealization, ii=ii, jj=jj) -> tuple[PairRealization, float]:
                        k = _pair_response(cand.a, cand.b, cand.c, cand.d, omega) + k_speed[:, ii, jj]
                        eb, ea = pair_errors(k, ii, jj, tu.b_mem[:, ii, jj], tu.a_mem[:, ii, jj])
                        return replace(cand, damping_error=eb, added_mass_error=ea), max(eb, ea)

                    pairs.append(_fit_pair(i, j, data_of(ii, jj), tolerance, max_order, None,
                                           omega_con if ii == jj else None, judge=judge,
                                           judged_as=f"with the speed terms at {u:g} m/s"))
        except ValueError as err:
            error = err
            continue
        b5, c5 = speed_terms(p33.a, p33.b, p33.c, u)
        shared = (SharedStates((HEAVE, HEAVE), ((PITCH, b5),), ((PITCH, c5),)),)
        ss = RadiationStateSpace(dofs, tuple(pairs), b_inf, c_inf, "fdi", float(tolerance),
                                 np.array([omega[0], omega[-1]]), shared=shared, speed_m_s=u)
        ss = enforce_passivity(ss, omega_pass, omega, tu.b_mem, tu.a_mem, tu.b_scale)
        return replace(ss, fit_time_s=time.perf_counter() - start)
    raise error


def _fit_mask(omega: np.ndarray, omega_fit: np.ndarray | None) -> np.ndarray:
    mask = np.ones(omega.size, bool) if omega_fit is None else np.isin(omega, np.asarray(omega_fit, float))
    if mask.sum() < 3:
        raise ValueError("omega_fit must hold at least 3 of the BEM frequencies")
    return mask


def _fit_pair(i: str, j: str, data: _PairData, tolerance: float, max_order: int,
              kernel: tuple[np.ndarray, float] | None,
              omega_con: np.ndarray | None, slope0: float | None = None,
              judge=None, judged_as: str = "") -> PairRealization:
    """Lowest-order accepted realization of one pair (docs/model.md, "Order").

    ``kernel`` (samples, dt) selects ERA; ``omega_con`` (diagonal pairs only)
    the grid on which Re K ≥ 0 is imposed and then required; ``slope0`` a
    K′(0) imposed on the FDI residues (order 0 cannot meet it). ``judge``
    (forward speed) maps a candidate to (candidate with the errors to store,
    error to accept on) in place of max(damping, added-mass error);
    ``judged_as`` names what it judges in the error message.
    """
    best: PairRealization | None = None
    best_err = np.inf
    for order in range(0, max_order + 1):
        if order == 0:
            poles, coef = np.zeros(0, complex), np.zeros(0)
        elif kernel is None:
            try:
                poles, coef = vector_fit(data.omega_fit, data.k_fit, data.w_re, data.w_im, order,
                                          omega_con, slope0)
            except ValueError:      # K′(0) and Re K ≥ 0 infeasible with these poles
                continue
        else:
            poles, coef = era(kernel[0] / data.b_scale, kernel[1], order, omega_con)
        cand = _make_pair(i, j, poles, coef, data)
        if judge is None:
            err = max(cand.damping_error, cand.added_mass_error)
        else:
            cand, err = judge(cand)
        if best is None or err < best_err:
            best, best_err = cand, err
        passive = omega_con is None or cand.order == 0 or np.min(_pair_response(
            cand.a, cand.b, cand.c, cand.d, omega_con).real) >= -PASSIVITY_RTOL * data.b_scale
        if err <= tolerance and passive and (slope0 is None or order > 0):
            return cand
    extra = f" ({judged_as}: worst {best_err:.4f})" if judge is not None else ""
    raise ValueError(
        f"radiation fit of pair {i}-{j} did not reach tolerance {tolerance:g} up to order "
        f"{max_order} with Re K >= 0: best damping error {best.damping_error:.4f}, added-mass error "
        f"{best.added_mass_error:.4f} at order {best.order}{extra}")


# --------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------

def frequency_response(ss: RadiationStateSpace, omega: np.ndarray) -> xr.DataArray:
    """K_fit(jω) of every pair from the realization (:meth:`RadiationStateSpace.response`), labelled.

    Parameters
    ----------
    ss : RadiationStateSpace
        The fit.
    omega : array
        Frequencies [rad/s].

    Returns
    -------
    xarray.DataArray
        Complex (omega, influenced_dof, radiating_dof): Re = B − B∞
        [N s/m ...], Im = ω(A − A∞ + C∞/ω²).
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    return xr.DataArray(ss.response(omega), dims=("omega", *MATRIX_DIMS),
                        coords={"omega": omega, "influenced_dof": list(ss.dofs),
                                "radiating_dof": list(ss.dofs)}, name="memory_response")


def added_mass_damping(ss: RadiationStateSpace, a_inf: xr.DataArray | np.ndarray,
                       omega: np.ndarray) -> tuple[xr.DataArray, xr.DataArray]:
    """A(ω) and B(ω) rebuilt from the fit.

    Parameters
    ----------
    ss : RadiationStateSpace
        The fit.
    a_inf : (n_dof, n_dof) array or DataArray
        A∞ [kg, kg m, kg m^2].
    omega : array
        Frequencies [rad/s], > 0.

    Returns
    -------
    added_mass, radiation_damping : xarray.DataArray
        A = A∞ − C∞/ω² + Im K_fit/ω and B = B∞ + Re K_fit, each (omega,
        influenced_dof, radiating_dof).
    """
    k = frequency_response(ss, omega)
    w = k.omega.values[:, None, None]
    a = _as_matrix(a_inf, ss.dofs)[None] - ss.c_inf[None] / w**2 + k.imag.values / w
    b = ss.b_inf[None] + k.real.values
    return k.real.copy(data=a).rename("added_mass"), k.real.copy(data=b).rename("radiation_damping")


def simulate_response(ss: RadiationStateSpace, t: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Memory force for a velocity history, from rest (reference for tests).

    Parameters
    ----------
    ss : RadiationStateSpace
        The fit.
    t : (nt,) array
        Ascending times [s] from 0.
    velocity : (nt, n_dof) array
        η̇ [m/s, rad/s], interpolated linearly between samples (exact
        first-order-hold discretisation by scipy.signal.lsim).

    Returns
    -------
    (nt, n_dof) array
        F_mem = C_r x + D_r η̇ [N, N m].
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(velocity, dtype=float).reshape(t.size, ss.n_dof)
    a_r, b_r, c_r, d_r = ss.block()
    if ss.n_states == 0:
        return v @ d_r.T
    from scipy.signal import StateSpace, lsim  # here: scipy.signal is slow to import, and runs never need it

    _, y, _ = lsim(StateSpace(a_r, b_r, c_r, d_r), v, t, interp=True)
    return np.asarray(y).reshape(t.size, ss.n_dof)
