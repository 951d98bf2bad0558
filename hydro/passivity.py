"""Passivity of a fitted radiation memory: the check, and the diagonal fix of a small violation.

The memory absorbs energy (radiates waves) iff the Hermitian part of K(jω) is positive
semi-definite at every ω (docs/model.md, Radiation, State-space realisation).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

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
    s = 1.0 / np.sqrt(scales)
    h = 0.5 * (k + np.conj(np.swapaxes(k, 1, 2))) * s[None, :, None] * s[None, None, :]
    return np.linalg.eigvalsh(h)


def _min_eig_ratio(k: np.ndarray, scales: np.ndarray) -> float:
    """Smallest over largest eigenvalue of the scaled Hermitian part over all ω."""
    eig = _hermitian_eigs(k, scales)
    return float(eig.min()) / (float(eig.max()) if eig.max() > 0 else 1.0)


def _scaled_hermitian_eigs(ss: RadiationStateSpace, omega: np.ndarray) -> np.ndarray:
    """Eigenvalues (omega, n_dof) of the scaled Hermitian part of the fit."""
    return _hermitian_eigs(ss.response(omega), _diagonal_scales(ss))
