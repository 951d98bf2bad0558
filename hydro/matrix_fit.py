"""Common-pole state-space fit of a coupled radiation memory matrix (the barge's rigid DOFs and lid modes).

The pair fits of :mod:`ses_sim.hydro.state_space` give every DOF pair its own poles; the
lid modes' pairs of a coupled walls-and-lid solve do not reach their tolerance that way.
Here one vector fit (Gustavsen & Semlyen 1999, :mod:`ses_sim.hydro.vector_fitting`) of all
the entries of the memory matrix

``K_ij(jω) = B_ij(ω) − B∞_ij + jω (A_ij(ω) − A∞_ij)``

shares one pole set, with residues per entry. Every entry is fitted: the coupled data
are not symmetric (rigid-mode pairs such as Heave-piston differ from piston-Heave by
12-25 % of their scale on the CI mesh), so the residues are not made symmetric. The poles are relocated
from the entries together (the fast QR form of Deschrijver et al. 2008: each entry's
least squares reduced to the rows of σ's coefficients, those rows stacked); the
residues are then least squares per entry with K(0) = 0. The rows, weights and the
damping tail above the last BEM frequency are those of the pair fits
(:func:`ses_sim.hydro.state_space._pair_data`), and the errors are judged as theirs:
max |B_fit − B| and max |A_fit − A| over the BEM range, over the entry's pair scale
(:func:`ses_sim.hydro.kernels.pair_scales`).

The realisation repeats the pole block once per input DOF: the states of input j are
``ẋ_j = A_p x_j + b_p q̇_j`` and the memory force on DOF i is ``Σ_j c_ij · x_j``;
``n_poles × n_dof`` states, ``A_r`` block diagonal with bandwidth 1.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import xarray as xr

from .dataset import MATRIX_DIMS
from .kernels import DEFAULT_EXTENSION_FACTOR, DEFAULT_TAIL_POWER
from .passivity import MATRIX_PASSIVITY_OMEGA, MATRIX_PASSIVITY_TOLERANCE, PASSIVITY_OMEGA, _min_eig_ratio, enforce_matrix_passivity
from .state_space import _fit_mask, _pair_data, _targets
from .vector_fitting import (VF_ITERATIONS, _static_constraints, basis, constrained_lstsq, realize, relocated_poles,
                             same_poles, starting_poles, weighted_rows)

#: default acceptance of the matrix fit: the worst entry's B error over its pair scale (the CI mesh's
#: 9-DOF barge reaches 0.057 at 12 poles; the lid modes' damping peaks at the top of the BEM range)
MATRIX_FIT_TOLERANCE = 0.06
#: and its A error: the data's A∞ is not quite that of their B (Kramers–Kronig), which leaves an offset
#: in A − A∞ no pole set removes; the kernels' Ogilvie check shows the same (up to 0.10 on the CI mesh)
MATRIX_FIT_ADDED_MASS_TOLERANCE = 0.10
#: largest number of poles (real states per input DOF) tried
MATRIX_FIT_MAX_ORDER = 30
#: weight of the damping tail's rows (B ∝ ω^−n above the last BEM frequency) against the BEM rows'; 1 is
#: the pair fits' (and the kernels' assumption, which the convolution runs). At full weight the tail,
#: extrapolated from the last BEM value of entries that change sign near the top of the band (sloshing
#: lid modes), stalls the 5- and 15-mode sets at B 0.18 (x3y0-Pitch at 7.2-7.8 rad/s) and adds the
#: KK-offset of that assumed damping to A; without it the fit is within 0.01 in the band but 16-100 times
#: the in-band peak just above it. At 0.1 it is a soft prior: 5 modes B 0.054 / A 0.086 at 12 poles, the
#: fit above the band within 1.3 times the in-band peak; but the 9-DOF test set's pitch in 4.3 rad/s head
#: waves then differs from the convolution's by 2.7 % of its peak, so the default keeps the kernels' tail.
MATRIX_FIT_TAIL_WEIGHT = 1.0


@dataclass(frozen=True, eq=False)
class MatrixRealization:
    """A common-pole realisation of a symmetric memory matrix.

    Attributes
    ----------
    dofs : tuple of str
        DOF order of the velocity input and the force output.
    poles : complex array
        Upper poles [1/s] (:func:`ses_sim.hydro.vector_fitting.upper_poles`), all stable.
    residues : (n_dof, n_dof, n_poles) float array
        Real basis coefficients of each entry [kernel units, N/(m/s)/s for Heave-Heave],
        symmetric in the first two axes.
    damping_error, added_mass_error : (n_dof, n_dof) float arrays
        max |B_fit − B| and max |A_fit − A| over the BEM range, over each entry's pair scale.
    tolerance, added_mass_tolerance : float
        The acceptance of the B and the A errors the order was grown to.
    omega_judged : (2,) array
        First and last BEM frequency judged [rad/s].
    passivity_ratio : float
        Smallest over largest eigenvalue of the (diagonally scaled) Hermitian part of the
        fit's K on ``PASSIVITY_OMEGA`` (negative: not passive somewhere).
    fit_time_s : float
        Wall time of the fit [s].
    """

    dofs: tuple[str, ...]
    poles: np.ndarray
    residues: np.ndarray
    damping_error: np.ndarray
    added_mass_error: np.ndarray
    tolerance: float
    added_mass_tolerance: float
    omega_judged: np.ndarray
    passivity_ratio: float = np.nan
    fit_time_s: float = 0.0

    @property
    def n_dof(self) -> int:
        return len(self.dofs)

    @property
    def order(self) -> int:
        """Real states per input DOF (the pole set's size)."""
        return int(self.residues.shape[2])

    @property
    def n_states(self) -> int:
        return self.order * self.n_dof

    @property
    def max_error(self) -> float:
        """The worst of both errors, each over its tolerance: at most 1 when accepted."""
        return float(max(self.damping_error.max() / self.tolerance,
                         self.added_mass_error.max() / self.added_mass_tolerance))

    def block(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A_r, B_r, C_r, D_r)``: ``A_r`` [1/s] block diagonal (the pole block once per input DOF),
        ``B_r`` (n_s, n_dof) the velocity of DOF j into its block, ``C_r`` (n_dof, n_s) the residues,
        ``D_r`` zero (the fit is strictly proper)."""
        a_p, b_p = realize(self.poles)
        n, m = self.n_dof, self.order
        a_r = np.kron(np.eye(n), a_p)
        b_r = np.kron(np.eye(n), b_p[:, None])
        c_r = self.residues.reshape(n, n * m)          # row i, block j: c_ij
        return (np.ascontiguousarray(a_r), np.ascontiguousarray(b_r), np.ascontiguousarray(c_r),
                np.zeros((n, n)))

    def packed(self) -> np.ndarray:
        """``[[A_r, B_r], [C_r, D_r]]``, the integrator's ``radiation_ss`` layout."""
        a_r, b_r, c_r, d_r = self.block()
        return np.ascontiguousarray(np.block([[a_r, b_r], [c_r, d_r]]))

    def response(self, omega: np.ndarray) -> np.ndarray:
        """K_fit(jω), (omega, n_dof, n_dof) complex: Re = B − B∞, Im = ω(A − A∞); ``omega`` [rad/s]."""
        phi = basis(1j * np.atleast_1d(np.asarray(omega, dtype=float)), self.poles)
        return np.einsum("wk,ijk->wij", phi, self.residues)

    def errors(self) -> xr.Dataset:
        """``damping_error`` and ``added_mass_error`` per entry (influenced_dof, radiating_dof)."""
        coords = {"influenced_dof": list(self.dofs), "radiating_dof": list(self.dofs)}
        return xr.Dataset({"damping_error": (MATRIX_DIMS, self.damping_error, {"units": "1"}),
                           "added_mass_error": (MATRIX_DIMS, self.added_mass_error, {"units": "1"})},
                          coords=coords, attrs={"order": self.order, "n_states": self.n_states})


def _common_poles(omega: np.ndarray, k: np.ndarray, w_re: np.ndarray, w_im: np.ndarray, order: int) -> np.ndarray:
    """Pole relocation over every entry together: ``k`` (n_entry, m) complex, scaled to O(1).

    σ(s) k_e(s) ≈ Σ c_e φ, σ = 1 + Σ c̃ φ: per entry, the QR of its rows
    [φ, −k_e φ] leaves the rows in c̃ alone (R₂₂ c̃ = Q₂ᵀ rhs), which are stacked over
    the entries and solved for the common c̃.
    """
    s = 1j * omega
    poles = starting_poles(omega, order)
    for _ in range(VF_ITERATIONS):
        phi = basis(s, poles)
        n = phi.shape[1]
        rows, rhs_all = [], []
        for k_e, wr, wi in zip(k, w_re, w_im):
            r, rhs = weighted_rows(np.hstack([phi, -k_e[:, None] * phi]), k_e, wr, wi)
            scale = np.linalg.norm(r, axis=0)
            scale[scale == 0] = 1.0
            q, u = np.linalg.qr(r / scale)
            rows.append(u[n:, n:] * scale[n:])
            rhs_all.append(q[:, n:].T @ rhs)
        c_sigma = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs_all), rcond=None)[0]
        new = relocated_poles(poles, c_sigma)
        converged = same_poles(new, poles)
        poles = new
        if converged:
            break
    return poles


def fit_memory_matrix(ds: xr.Dataset, dofs: Sequence[str] | None = None, tolerance: float = MATRIX_FIT_TOLERANCE,
                      added_mass_tolerance: float = MATRIX_FIT_ADDED_MASS_TOLERANCE, max_order: int = MATRIX_FIT_MAX_ORDER, min_order: int = 2,
                      tail_power: float = DEFAULT_TAIL_POWER,
                      extension_factor: float = DEFAULT_EXTENSION_FACTOR,
                      tail_weight: float = MATRIX_FIT_TAIL_WEIGHT, passive: bool = False) -> MatrixRealization:
    """Common-pole fit of the coupled memory matrix of a hydro dataset, its order grown to ``tolerance``.

    Parameters
    ----------
    ds : xarray.Dataset
        ``added_mass``, ``radiation_damping`` (omega, influenced_dof, radiating_dof) and
        ``added_mass_inf`` (e.g. :func:`ses_sim.hydro.cushion_modes.solve_cushion_modes`);
        ``damping_inf`` is subtracted if present. Judged up to ``omega_resolved_max``.
    dofs : sequence of str, optional
        Default: every radiating DOF of ``ds``.
    tolerance, added_mass_tolerance : float
        Largest accepted B and A error of any entry over its pair scale.
    max_order, min_order : int
        Range of pole-set sizes (real states per input DOF) tried, in steps of 2.
    tail_power, extension_factor : float
        The damping tail ``B ∝ ω^−tail_power`` above the last BEM frequency up to
        ``extension_factor`` times it, as the kernels and the pair fits assume.
    tail_weight : float
        Weight of those tail rows against the BEM rows (``MATRIX_FIT_TAIL_WEIGHT``; 1: the pair fits').
    passive : bool
        Perturb the accepted fit's residues least (in its weighted rows) until the Hermitian part of
        K is positive semi-definite on ``MATRIX_PASSIVITY_OMEGA`` within ``MATRIX_PASSIVITY_TOLERANCE``
        (:func:`ses_sim.hydro.passivity.enforce_matrix_passivity`); the errors are then the enforced
        fit's, judged again against the tolerances (the BEM data are themselves indefinite by up
        to 2 % in the band, so this costs accuracy).

    Returns
    -------
    MatrixRealization
        The lowest order within ``tolerance`` (enforced, with ``passive``).

    Raises
    ------
    ValueError
        If no order up to ``max_order`` reaches ``tolerance``: the message gives the best
        error, its entry and order.
    """
    start = time.perf_counter()
    dofs = tuple(str(d) for d in (ds.radiating_dof.values if dofs is None else dofs))
    n = len(dofs)
    zeros = np.zeros((n, n))
    b_inf = (ds["damping_inf"].sel(influenced_dof=list(dofs), radiating_dof=list(dofs))
             .transpose(*MATRIX_DIMS).values if "damping_inf" in ds else zeros)
    tg = _targets(ds, dofs, b_inf, zeros)
    omega = tg.omega
    mask = _fit_mask(omega, None)
    entries = [(i, j) for i in range(n) for j in range(n)]
    rows = [_pair_data(omega, mask, tg.b_mem[:, i, j], tg.a_mem[:, i, j], tg.b_scale[i, j], tg.a_scale[i, j],
                       tail_power, extension_factor) for i, j in entries]
    w_fit = rows[0].omega_fit
    k = np.array([r.k_fit for r in rows])
    w_re, w_im = np.array([r.w_re for r in rows]), np.array([r.w_im for r in rows])
    w_re[:, omega.size:] *= tail_weight                  # the tail rows follow the BEM rows
    best: MatrixRealization | None = None
    for order in range(min_order, max_order + 1, 2):
        poles = _common_poles(w_fit, k, w_re, w_im, order)
        phi = basis(1j * w_fit, poles)
        g_eq = _static_constraints(poles)
        residues = np.zeros((n, n, phi.shape[1]))
        for (i, j), r, k_e, wr, wi in zip(entries, rows, k, w_re, w_im):
            residues[i, j] = constrained_lstsq(*weighted_rows(phi, k_e, wr, wi), g_eq) * r.b_scale
        fit = _judged(dofs, poles, residues, tg, tolerance, added_mass_tolerance)
        if passive:
            fit = _enforced(fit, phi, k, w_re, w_im, rows, g_eq, tg)
        if best is None or fit.max_error < best.max_error:
            best = fit
        if fit.max_error <= 1.0:
            break
    if best.max_error > 1.0:
        worst = np.unravel_index(np.argmax(np.maximum(best.damping_error, best.added_mass_error)), (n, n))
        raise ValueError(f"memory matrix fit did not reach tolerances {tolerance:g} (B), {added_mass_tolerance:g} (A) "
                         f"up to order {max_order}: best B {best.damping_error.max():.4f}, A "
                         f"{best.added_mass_error.max():.4f} at order {best.order} (worst entry "
                         f"{dofs[worst[0]]}-{dofs[worst[1]]})")
    ratio = _min_eig_ratio(best.response(MATRIX_PASSIVITY_OMEGA if passive else PASSIVITY_OMEGA), _scales(best))
    return replace(best, passivity_ratio=ratio, fit_time_s=time.perf_counter() - start)


def _scales(fit: MatrixRealization) -> np.ndarray:
    """Peak |Re K_ii| of the fit over the judged range: the Hermitian part's diagonal scaling."""
    scales = np.abs(np.diagonal(fit.response(np.linspace(*fit.omega_judged, 200)).real, axis1=1, axis2=2)).max(0)
    return np.where(scales > 0, scales, 1.0)


def _enforced(fit: MatrixRealization, phi, k, w_re, w_im, rows, g_eq, tg) -> MatrixRealization:
    """The fit made passive by :func:`ses_sim.hydro.passivity.enforce_matrix_passivity`, judged again."""
    n = fit.n_dof

    def response(omega, residues):
        basis_w = basis(1j * omega, fit.poles)
        if residues is None:
            return np.repeat(basis_w[:, None, :], n, axis=1)
        return np.einsum("wk,ijk->wij", basis_w, residues)

    fit_rows = [weighted_rows(phi, k_e, wr, wi)[0] / r.b_scale for r, k_e, wr, wi in zip(rows, k, w_re, w_im)]
    residues, ratio, _ = enforce_matrix_passivity(response, fit.residues, fit_rows, g_eq, _scales(fit),
                                                  MATRIX_PASSIVITY_OMEGA, MATRIX_PASSIVITY_TOLERANCE)
    return replace(_judged(fit.dofs, fit.poles, residues, tg, fit.tolerance, fit.added_mass_tolerance),
                   passivity_ratio=ratio)


def _judged(dofs, poles, residues, tg, tolerance: float, added_mass_tolerance: float) -> MatrixRealization:
    """The realisation with its per-entry errors on the BEM range."""
    fit = MatrixRealization(dofs, poles, residues, np.zeros(0), np.zeros(0), float(tolerance),
                            float(added_mass_tolerance), np.array([tg.omega[0], tg.omega[-1]]))
    k = fit.response(tg.omega)
    eb = np.abs(k.real - tg.b_mem).max(axis=0) / tg.b_scale
    ea = np.abs(k.imag / tg.omega[:, None, None] - tg.a_mem).max(axis=0) / tg.a_scale
    return replace(fit, damping_error=eb, added_mass_error=ea)
