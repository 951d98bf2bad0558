"""Passivity of a fitted radiation memory: the check, and the diagonal fix of a small violation.

The memory absorbs energy (radiates waves) iff the Hermitian part of K(jω) is positive
semi-definite at every ω (docs/model.md, Radiation, State-space realisation).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg import null_space

from .vector_fitting import least_distance

if TYPE_CHECKING:
    from .state_space import RadiationStateSpace

#: Default dense grid of the passivity check [rad/s]: 2000 log-spaced points.
PASSIVITY_OMEGA = np.geomspace(0.01, 50.0, 2000)
#: Extra grid on which fits keep Re K_ii ≥ 0 [rad/s].
PASSIVITY_CONSTRAINT_OMEGA = np.geomspace(1e-3, 1e3, 4000)
#: Relative eigenvalue below which the Hermitian part counts as indefinite
#: (min eigenvalue / max eigenvalue, after diagonal scaling; round-off guard).
PASSIVITY_RTOL = 1e-9


@dataclass(frozen=True)
class PassivityReport:
    """Outcome of :func:`is_passive`.

    Attributes
    ----------
    passive : bool
        Hermitian part PSD at every grid point (within ``PASSIVITY_RTOL``).
    min_eigenvalue_ratio : float
        Smallest eigenvalue over the grid divided by the largest, of the
        diagonally scaled Hermitian part (negative if indefinite somewhere).
    omega_at_min : float
        Frequency of that smallest eigenvalue [rad/s].
    d_perturbation : tuple of float
        Diagonal feed-through D_ii of the fit [N s/m, N m s/rad ...]: the
        constant damping the passivity fix added, zeros if none was needed.
    """

    passive: bool
    min_eigenvalue_ratio: float
    omega_at_min: float
    d_perturbation: tuple[float, ...] = ()


def is_passive(ss: RadiationStateSpace, omega_dense: np.ndarray = PASSIVITY_OMEGA) -> PassivityReport:
    """Check that the Hermitian part of K_fit(jω) is positive semi-definite.

    The memory absorbs energy (radiates waves) iff Re(v̄ᵀ K(jω) v) ≥ 0 for
    every velocity amplitude vector v. The n_dof × n_dof matrix mixes units,
    so it is scaled by S = diag(1/sqrt(max Re K_ii)) first: congruence keeps
    the sign of every eigenvalue, and the reported ratio becomes unit-free.

    Parameters
    ----------
    ss : RadiationStateSpace
        The fit.
    omega_dense : array, optional
        Frequencies [rad/s]; default 2000 log-spaced points 0.01–50 rad/s.

    Returns
    -------
    PassivityReport
        ``passive`` when min eigenvalue ≥ −PASSIVITY_RTOL · max eigenvalue.
    """
    omega_dense = np.asarray(omega_dense, dtype=float)
    eig = _scaled_hermitian_eigs(ss, omega_dense)
    lo = np.unravel_index(np.argmin(eig), eig.shape)
    top = float(eig.max()) if eig.max() > 0 else 1.0
    ratio = float(eig[lo]) / top
    return PassivityReport(ratio >= -PASSIVITY_RTOL, ratio, float(omega_dense[lo[0]]),
                           tuple(p.d for p in ss.pairs[::ss.n_dof + 1]))


def enforce_passivity(ss: RadiationStateSpace, omega_pass: np.ndarray, omega: np.ndarray,
                      b_mem: np.ndarray, a_mem: np.ndarray, b_scale: np.ndarray) -> RadiationStateSpace:
    """Check passivity; fix a small violation by a diagonal D_r if it stays in tolerance.

    Parameters
    ----------
    ss : RadiationStateSpace
        The fit.
    omega_pass : array
        Grid of the check [rad/s].
    omega, b_mem, a_mem, b_scale : arrays
        The judged BEM frequencies [rad/s], the memory targets B − B∞ and
        A − A∞ + C∞/ω² there (omega, n_dof, n_dof), and the pair scales of B
        (n_dof, n_dof), which judge the fixed fit's damping errors.

    Returns
    -------
    RadiationStateSpace
        With its ``passivity`` report; with D_ii += δ · scale_i (the constant
        damping that lifts the scaled Hermitian part by δ) if that made it
        passive within tolerance. Otherwise unchanged, and a RuntimeWarning
        says whether the data are themselves indefinite (then no fit can be
        passive).
    """
    report = is_passive(ss, omega_pass)
    if report.passive:
        return replace(ss, passivity=report)
    # Only couplings can cause this: diagonal fits keep Re K_ii ≥ 0 by construction.
    delta = -_scaled_hermitian_eigs(ss, omega_pass).min() * (1 + 1e-6)
    d_add = delta * _diagonal_scales(ss)
    pairs = list(ss.pairs)
    for k in range(ss.n_dof):
        p = pairs[k * ss.n_dof + k]
        pairs[k * ss.n_dof + k] = replace(p, d=float(p.d + d_add[k]))
    fixed = replace(ss, pairs=tuple(pairs))
    # Diagonal B errors of the whole model (shared speed states included).
    k_fit = np.diagonal(fixed.response(omega).real, axis1=1, axis2=2)
    b_err = np.max(np.abs(k_fit - np.diagonal(b_mem, axis1=1, axis2=2)), axis=0) / np.diag(b_scale)
    for k in range(ss.n_dof):
        pairs[k * ss.n_dof + k] = replace(pairs[k * ss.n_dof + k], damping_error=float(b_err[k]))
    fixed = replace(fixed, pairs=tuple(pairs))
    if max(p.damping_error for p in fixed.pairs) <= ss.tolerance:
        return replace(fixed, passivity=is_passive(fixed, omega_pass))
    k_data = b_mem + 1j * omega[:, None, None] * a_mem
    data_ratio = _min_eig_ratio(k_data, _diagonal_scales(ss))
    warnings.warn(f"radiation memory is not passive (min eigenvalue ratio "
                  f"{report.min_eigenvalue_ratio:.3g} at {report.omega_at_min:.3g} rad/s) and a "
                  f"diagonal D fix would exceed the tolerance; the BEM data's own ratio over "
                  f"{omega[0]:g}-{omega[-1]:g} rad/s is {data_ratio:.3g}", RuntimeWarning, stacklevel=3)
    return replace(ss, passivity=report)


def passivity_grids(omega_passivity: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The check grid, and the grid on which fits keep Re K_ii ≥ 0.

    Re K_ii ≥ 0 is imposed on the check grid and on a wider, denser one: the
    ends (1e-3 and 1e3 rad/s) pin the ω² terms of Re K at 0 and at ∞, which
    is where an unconstrained fit goes negative outside the BEM data.
    """
    omega_pass = PASSIVITY_OMEGA if omega_passivity is None else np.asarray(omega_passivity, float)
    return omega_pass, np.union1d(omega_pass, PASSIVITY_CONSTRAINT_OMEGA)


def _diagonal_scales(ss: RadiationStateSpace) -> np.ndarray:
    """Peak |Re K_ii| over the judged range, used to make the matrix unit-free."""
    omega = np.linspace(*ss.omega_judged, 200)
    k = ss.response(omega)
    peaks = np.abs(np.diagonal(k.real, axis1=1, axis2=2)).max(axis=0)
    return np.where(peaks > 0, peaks, 1.0)


def _hermitian_eigs(k: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """Eigenvalues (omega, n_dof) of S (K + Kᴴ)/2 S, S = diag(1/sqrt(scale_i))."""
    return np.linalg.eigvalsh(_scaled_hermitian(k, 1.0 / np.sqrt(scales)))


def _min_eig_ratio(k: np.ndarray, scales: np.ndarray) -> float:
    """Smallest over largest eigenvalue of the scaled Hermitian part over all ω."""
    eig = _hermitian_eigs(k, scales)
    return float(eig.min()) / (float(eig.max()) if eig.max() > 0 else 1.0)


def _scaled_hermitian_eigs(ss: RadiationStateSpace, omega: np.ndarray) -> np.ndarray:
    """Eigenvalues (omega, n_dof) of the scaled Hermitian part of the fit."""
    return _hermitian_eigs(ss.response(omega), _diagonal_scales(ss))


#: Grid of the matrix fits' passivity: the check grid and the wider one of the pair fits (1e-3 to 1e3 rad/s)
MATRIX_PASSIVITY_OMEGA = np.union1d(PASSIVITY_OMEGA, PASSIVITY_CONSTRAINT_OMEGA)
#: Accepted smallest over largest eigenvalue of the scaled Hermitian part of an enforced matrix fit
MATRIX_PASSIVITY_TOLERANCE = 1e-3
#: The enforcement lifts each violating eigenvalue λ < 0 to +margin · |λ| (a margin against the
#: linearisation's error, so that a few passes suffice; relative, so that it stays feasible where
#: K is small, near ω = 0 and ω → ∞)
MATRIX_PASSIVITY_MARGIN = 0.5
#: Largest number of linearised passes of :func:`enforce_matrix_passivity`
MATRIX_PASSIVITY_PASSES = 12


def enforce_matrix_passivity(response, residues: np.ndarray, rows: list[np.ndarray], g_eq: np.ndarray,
                             scales: np.ndarray, omega_pass: np.ndarray = MATRIX_PASSIVITY_OMEGA,
                             tolerance: float = MATRIX_PASSIVITY_TOLERANCE,
                             margin: float = MATRIX_PASSIVITY_MARGIN,
                             passes: int = MATRIX_PASSIVITY_PASSES) -> tuple[np.ndarray, float, int]:
    """Residues of a matrix fit perturbed least in its fit rows so that its Hermitian part is PSD.

    The Hermitian part H(ω) = S (K + Kᴴ)/2 S (S = diag(1/sqrt(scale_i))) of a fit
    ``K_ij(jω) = Σ_k φ_jk(jω) r_ijk`` is linear in the residues, and an eigenvalue λ with
    unit eigenvector v moves by Re(uᴴ ΔK u), u = S v, to first order. Each pass takes the
    local minima over ``omega_pass`` of every eigenvalue below −tolerance/10 × the largest
    and asks each negative eigenvalue λ there to reach +``margin`` · |λ| (keeping the frequencies of the earlier passes, re-linearised), and solves the
    least-squares change of the fit rows under those linear inequalities (with the
    equalities ``g_eq`` kept, K(0) = 0): a least-distance problem in the whitened
    residues, solved exactly as :func:`ses_sim.hydro.vector_fitting.constrained_lstsq`
    solves its own (NNLS of the dual). Passes stop when the smallest eigenvalue over the
    grid is at least −``tolerance`` × the largest.

    Parameters
    ----------
    response : callable
        ``response(omega, residues)`` → (omega, n, n) complex K of the fit, and
        ``response(omega, None)`` → the basis (omega, n_col, n_basis) of each input column j
        (φ_j; the same for every column of a common-pole fit).
    residues : (n, n, n_basis) float array
        The fit's real basis coefficients.
    rows : list of (n_rows, n_basis) arrays, one per entry (i, j) in row-major order
        The entry's weighted least-squares rows in the residues (the fit's own, so that the
        objective is the change of the fit's weighted residual).
    g_eq : (n_eq, n_basis) array
        Equalities every entry's change keeps (g_eq Δr = 0).
    scales : (n,) array
        Diagonal scaling of the Hermitian part (peak Re K_ii).
    omega_pass : array
        Grid [rad/s].
    tolerance, margin : float
        Accepted smallest eigenvalue over the largest; the share of |λ| a violation is lifted above 0.
    passes : int
        Largest number of linearised passes.

    Returns
    -------
    residues : array
        The perturbed residues (the input if it was passive already).
    ratio : float
        Smallest over largest eigenvalue on ``omega_pass`` after the passes.
    n_passes : int
        Passes made (0: passive as fitted).
    """
    n = residues.shape[0]
    s = 1.0 / np.sqrt(scales)
    nsp = null_space(g_eq) if np.any(g_eq) else np.eye(residues.shape[2])
    # whitening of each entry's change Δr = nsp · inv(u_e) · z_e: ‖rows_e Δr‖ = ‖z_e‖
    maps = []
    for r in rows:
        m = r @ nsp
        col = np.linalg.norm(m, axis=0)
        col[col == 0] = 1.0
        u = np.linalg.qr(m / col, mode="r")
        maps.append(nsp @ (np.linalg.inv(u) / col[:, None]))
    omega_pass = np.asarray(omega_pass, dtype=float)
    phi_all = response(omega_pass, None)
    kept: list[int] = []
    ratio = np.nan
    for n_pass in range(passes + 1):
        h = _scaled_hermitian(response(omega_pass, residues), s)
        eig, vec = np.linalg.eigh(h)
        top = float(eig.max())
        ratio = float(eig.min()) / top
        if ratio >= -tolerance:
            return residues, ratio, n_pass
        if n_pass == passes:
            break
        low = eig < -0.1 * tolerance * top
        for k in range(n):
            e = eig[:, k]
            minima = np.flatnonzero(low[:, k] & (e <= np.r_[np.inf, e[:-1]]) & (e <= np.r_[e[1:], np.inf]))
            kept.extend(int(w) for w in minima)
        kept = sorted(set(kept))
        e_rows, f = [], []
        for w in kept:
            for k in np.flatnonzero(eig[w] < 0):
                u = s * vec[w, :, k]
                # Re(ū_i u_j φ_jb) per entry (i, j) and basis b
                coef = (np.conj(u)[:, None, None] * u[None, :, None] * phi_all[w][None, :, :]).real
                e_rows.append(np.concatenate([coef[i, j] @ maps[i * n + j] for i in range(n) for j in range(n)]))
                f.append(-(1.0 + margin) * eig[w, k])
        e_mat = np.array(e_rows)
        norm = np.maximum(np.linalg.norm(e_mat, axis=1), 1e-300)
        z = least_distance(e_mat / norm[:, None], np.array(f) / norm)
        m_basis = maps[0].shape[1]
        residues = residues + np.array([maps[e] @ z[e * m_basis:(e + 1) * m_basis] for e in range(n * n)]
                                       ).reshape(residues.shape)
    return residues, ratio, passes


def _scaled_hermitian(k: np.ndarray, s: np.ndarray) -> np.ndarray:
    """S (K + Kᴴ)/2 S, S = diag(s)."""
    return 0.5 * (k + np.conj(np.swapaxes(k, 1, 2))) * s[None, :, None] * s[None, None, :]
