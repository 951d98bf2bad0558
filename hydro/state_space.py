"""State-space realization of the radiation memory (docs/model.md, Radiation).

The convolution ``∫₀ᵗ K(t−τ) η̇(τ) dτ`` of the Cummins equation is replaced by
extra states integrated inside the Runge–Kutta step::

    ẋ = A_r x + B_r η̇,      F_mem = C_r x + D_r η̇.

Each DOF pair (i, j) gets its own SISO realization of the memory transfer
function (force on DOF i from velocity of DOF j), whose frequency response is

    K_ij(jω) = B_ij(ω) − B∞_ij + jω (A_ij(ω) − A∞_ij + C∞_ij/ω²).

At zero speed B∞ = C∞ = 0 and this is the classic K(jω) = B(ω) + jω(A(ω) − A∞)
(in the ``e^{+iωt}`` convention of ses_sim.hydro.dataset: ∫K(t)e^{−iωt}dt = ∫K cos −
i∫K sin, and ∫K sin = −ω(A − A∞) by the Ogilvie relation). The optional C∞
term is the forward-speed restoring part (``C∞,55 = −U²A33(0)``, see
ses_sim.hydro.forward_speed): the STF added mass carries a −C∞/ω² part that the
memory must not reproduce, so it is added back before the fit;
``added_mass_damping`` subtracts it again.

Structure of K(s)
-----------------
- K(s) → 0 as s → ∞ (A → A∞, B → B∞): strictly proper, D = 0, relative
  degree 1 (K(s) ≈ K(t=0⁺)/s).
- K(0) = 0: B(0) = 0 for a surface-piercing body in deep water and
  ω(A − A∞) → 0, i.e. ∫₀^∞ K(t) dt = 0. It is imposed exactly as a linear
  constraint on the residues, so the fit has a zero at s = 0.

Method
------
``method="fdi"`` (default) fits K(jω) in the frequency domain, as Perez &
Fossen's FDI does, by vector fitting (Gustavsen & Semlyen 1999): iterative
pole relocation, i.e. the Sanathanan–Koerner iteration written in a
partial-fraction basis, which stays well conditioned at orders where the
polynomial numerator/denominator form does not.

- Rows are weighted as the fit is judged: Re rows by 1/max|B|, Im rows by
  1/(ω max|A|), since an Im error δ is an added-mass error δ/ω.
- Above the last BEM frequency ω_c the damping tail of
  :func:`ses_sim.hydro.kernels.retardation_kernels` (B ∝ ω⁻³ up to 5 ω_c, the same
  stated assumption) is appended as Re-only rows. Without it the poles know
  nothing above the mesh cap and the fit's Re K turns negative there.
- Unstable poles are reflected into the left half-plane at every relocation.
- With the poles fixed, K is linear in the residues, so the final residues
  solve a least-squares problem with linear constraints: K(0) = 0 exactly,
  and Re K_ii(jω) ≥ 0 on a log grid of 1e-3–1e3 rad/s (Lawson–Hanson
  LSI → NNLS). That is what makes a diagonal fit passive. An unconstrained
  fit of ses35 goes negative below 0.2 rad/s (the ω² term of Re K at 0) and
  above ~7 rad/s (K̇(0⁺) > 0).

``method="era"`` samples K(t) from :func:`ses_sim.hydro.kernels.retardation_kernels`
and realizes it by the Eigensystem Realization Algorithm (Kung's Hankel
SVD); its residues get the same Re K ≥ 0 constraint. It is a cross-check,
not the default. On zero-speed ses35 at a 2 % tolerance both methods choose
orders 7 (heave) and 6 (pitch), with errors B 1.6 %/1.8 %, A 0.4 %/1.1 % (FDI)
against B 1.5 %/1.8 %, A 0.6 %/1.8 % (ERA); a 1 % tolerance takes orders 10
and 13 (23 states), and 16 states at 50 kn; the run's default 0.5 % takes 28
states at 0 kn and 21 at 50 kn (the tolerance that keeps the time-domain RAOs
within 0.5 % of the linear model's, tests/test_linear_model.py). ERA is the worse on the worst pair,
because a Hankel fit of K(t) weights neither the added-mass error nor
K(0) = 0, and it reproduces the window taper and the Ogilvie misfit of the
kernel. It is also ~3× slower (the kernel transform), and it cannot take
B∞/C∞ (forward speed).

Order and acceptance
--------------------
For each pair the order grows from 0 (K ≡ 0, which is what a coupling that
vanishes by symmetry needs) until the A and B rebuilt from the fit are within
``tolerance`` over the resolved BEM range, judged like
:func:`ses_sim.hydro.kernels.ogilvie_check`: max |rebuilt − BEM| / pair scale from
:func:`ses_sim.hydro.kernels.pair_scales`. A diagonal pair must also keep
Re K_ii(jω) ≥ 0 on the dense passivity grid; otherwise the search goes on.
If no order up to ``max_order`` qualifies, ValueError names the pair and the
best error reached.

Passivity of the whole n_dof × n_dof memory (Hermitian part of K(jω) PSD) is
then checked; a small violation is removed by a diagonal D_r perturbation
(a constant extra damping) when that keeps every pair within tolerance,
otherwise it is reported in ``RadiationStateSpace.passivity``.

Forward speed (shared heave states)
-----------------------------------
With the STF terms of ses_sim.hydro.forward_speed and the B∞/C∞ split there
(B∞,35 = −B∞,53 = U A33∞, C∞,55 = −U² A33(0)), the memory pairs at speed U
are, with K33⁰(s) = B33⁰ + s(A33⁰ − A33∞) at s = jω:

- K35 = K35⁰ + U(A33⁰ − A33∞) − jU B33⁰/ω = K35⁰ + U K33⁰(s)/s,
- K53 = K53⁰ − U K33⁰(s)/s,
- K55 = K55⁰ + U²[B33⁰ + jω(A33⁰ − A33(0))]/ω²
  = K55⁰ − U² (K33⁰(s) − s K33⁰′(0))/s², with K33⁰′(0) = A33(0) − A33∞,
- K33 = K33⁰.

For symmetric zero-speed couplings this is K = Rᵀ(−s) K⁰ R(s) with
R = [[1, U/s], [0, 1]]; on s = jω, Rᵀ(−s) = Rᴴ, so the Hermitian part at speed
is the congruence Rᴴ H⁰ R of the zero-speed one: passive iff H⁰ is (this is
the cancellation det H = det H⁰ of the data). Fitting the four speed pairs
separately loses it (ses35 at 50 kn: min eigenvalue ratio −6e-2 at 0.01 rad/s
with 30 states). :func:`fit_radiation_at_speed` keeps it exactly:

- the zero-speed pairs are fitted, K33⁰ (a, b, c) with K33⁰(0) = 0 and
  K33⁰′(0) = A33(0) − A33∞ (the sum-rule value behind C∞,55) imposed, and its
  rows weighted by every speed-pair error a K33⁰ error feeds (U δA in B35,
  U δB/ω² in A35, U² δB/ω² in B55, U² δA/ω² in A55);
- the speed terms reuse the K33⁰ states: ẋ = a x + b η̇₃ + U a⁻¹b η̇₅,
  F₃ += c x, F₅ += −U c a⁻¹ x. Since a⁻¹ commutes with (sI − a)⁻¹ and
  c a⁻¹ b = −K33⁰(0) = 0, the extra column and row give exactly U K33⁰/s,
  −U K33⁰/s and −U² c a⁻²(sI − a)⁻¹ b = −U² (K33⁰ − sK33⁰′(0))/s²; no state is
  added (ses35 at 50 kn and tolerance 0.01: 12 + 4 = 16 states);
- every pair is judged against the STF data (pair scales at speed); the
  K33⁰ order grows until its speed terms are within a share of the
  tolerance (``SPEED_BUDGETS``) and the pitch pairs then fit too.

A zero-speed D_33 (passivity fix) would need U D/s terms, i.e. an integrator;
it is not carried into the speed terms (the whole model is checked anyway).

Use in the integrator
---------------------
:meth:`RadiationStateSpace.block` gives plain float64 arrays (block
diagonal A_r; n_s = 21 for ses35 at 50 kn and the default tolerance, 28 at 0 kn) to append x to the RK4 state vector:
every stage evaluates ẋ = A_r x + B_r η̇ and F_mem = C_r x + D_r η̇ with the
stage's own η̇, so the memory is never frozen across stages. At forward
speed the B∞ η̇ and C∞ η terms stay in the equation of motion; only
K from B − B∞ (and A − A∞ + C∞/ω²) is in the states.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import xarray as xr
from scipy.linalg import null_space
from scipy.optimize import nnls
from scipy.signal import StateSpace, lsim

from .dataset import MATRIX_DIMS
from .forward_speed import HEAVE, PITCH, ZERO_SPEED_NAMES, apply_forward_speed, zero_speed_radiation
from .kernels import DEFAULT_EXTENSION_FACTOR, DEFAULT_TAIL_POWER, pair_scales, retardation_kernels

#: Default dense grid of the passivity check [rad/s]: 2000 log-spaced points.
PASSIVITY_OMEGA = np.geomspace(0.01, 50.0, 2000)
#: Number of tail rows appended above the last BEM frequency (FDI).
N_TAIL_POINTS = 40
#: Extra grid on which fits keep Re K_ii ≥ 0 [rad/s].
PASSIVITY_CONSTRAINT_OMEGA = np.geomspace(1e-3, 1e3, 4000)
#: Relative eigenvalue below which the Hermitian part counts as indefinite
#: (min eigenvalue / max eigenvalue, after diagonal scaling; round-off guard).
PASSIVITY_RTOL = 1e-9
#: Smallest |Re p| / |p| a pole may have: a reflected pole on the imaginary
#: axis would be marginally stable, so it is pushed this far into the LHP.
MIN_POLE_DAMPING = 1e-6
#: Shares of the tolerance the Heave-Heave fit may spend on the speed terms it
#: carries, tried in turn until the pitch pairs also fit (forward speed).
SPEED_BUDGETS = (1.0, 0.7, 0.5)
#: Variables of a hydro dataset the fit reads (with its attrs): what the fit cache
#: of ses_sim.hull keys on.
FIT_VARIABLES = ("omega", "added_mass", "radiation_damping", "added_mass_inf", "damping_inf",
                 "stiffness_inf", *ZERO_SPEED_NAMES.values())
#: Pole relocation iterations of vector fitting. Exact rational data settles in a
#: few; approximate BEM data keeps wandering at round-off level, so this caps the cost.
VF_ITERATIONS = 30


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
# Pole-residue algebra in the real partial-fraction basis of vector fitting
# --------------------------------------------------------------------------

def _upper_poles(poles: np.ndarray) -> np.ndarray:
    """Real poles and the Im > 0 member of each conjugate pair.

    Eigenvalues of a real matrix come in exact conjugate pairs; imaginary
    parts at round-off level are treated as real poles.
    """
    poles = np.asarray(poles, dtype=complex)
    real = np.abs(poles.imag) <= 1e-10 * np.maximum(np.abs(poles), 1e-300)
    return np.concatenate([poles[real].real.astype(complex), poles[~real & (poles.imag > 0)]])


def _basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Real-coefficient partial-fraction basis at complex frequencies s.

    A real pole p gives 1/(s − p); a complex pair (p, p̄) gives
    1/(s − p) + 1/(s − p̄) and j/(s − p) − j/(s − p̄), so real coefficients
    (c′, c″) mean the residue c′ + jc″ at p and its conjugate at p̄.
    """
    cols = []
    for p in poles:
        if p.imag == 0:
            cols.append(1.0 / (s - p))
        else:
            cols.append(1.0 / (s - p) + 1.0 / (s - np.conj(p)))
            cols.append(1j / (s - p) - 1j / (s - np.conj(p)))
    return np.array(cols).T.reshape(np.size(s), -1)


def _realize(poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real (A, b) whose c-weighted output is the basis of :func:`_basis`.

    c (sI − A)⁻¹ b = Σ c_k φ_k(s) with a 1×1 block [p], b = 1 per real pole,
    and [[σ, ω], [−ω, σ]], b = (2, 0) per complex pair p = σ + jω.
    """
    n = sum(1 if p.imag == 0 else 2 for p in poles)
    a = np.zeros((n, n))
    b = np.zeros(n)
    k = 0
    for p in poles:
        if p.imag == 0:
            a[k, k] = p.real
            b[k] = 1.0
            k += 1
        else:
            a[k:k + 2, k:k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
            b[k] = 2.0
            k += 2
    return a, b


def _stabilize(poles: np.ndarray) -> np.ndarray:
    """Reflect right-half-plane poles, and keep every pole off the jω axis."""
    re = -np.abs(poles.real)
    re = np.minimum(re, -MIN_POLE_DAMPING * np.abs(poles))
    return re + 1j * poles.imag


def _weighted_rows(m: np.ndarray, y: np.ndarray, w_re: np.ndarray,
                   w_im: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real least-squares rows of a complex fit, real and imaginary parts weighted apart."""
    return (np.vstack([m.real * w_re[:, None], m.imag * w_im[:, None]]),
            np.concatenate([y.real * w_re, y.imag * w_im]))


def _constrained_lstsq(r: np.ndarray, rhs: np.ndarray, g_eq: np.ndarray,
                       g_ineq: np.ndarray | None = None,
                       h_eq: np.ndarray | None = None) -> np.ndarray:
    """x minimising ‖r x − rhs‖ subject to g_eq x = h_eq and g_ineq x ≥ 0.

    The equalities (K(0) = 0, ...; h_eq = 0 by default) are eliminated
    through a particular solution plus the null space of g_eq; columns are
    normalised because basis functions of slow and fast poles differ in size
    by orders of magnitude. The inequalities (Re K ≥ 0 on a grid) make a
    least-squares problem with linear inequality constraints, solved exactly
    by Lawson & Hanson's reduction to a least-distance problem and NNLS
    (ch. 23 of "Solving Least Squares Problems"): no tuning. With h_eq = 0 a
    feasible x always exists (x = 0); otherwise an infeasible problem raises
    ValueError.
    """
    n = r.shape[1]
    has_eq = g_eq.size and np.any(g_eq)
    nsp = null_space(g_eq) if has_eq else np.eye(n)
    x_p = np.zeros(n)
    if has_eq and h_eq is not None and np.any(h_eq):
        x_p = np.linalg.lstsq(g_eq, np.asarray(h_eq, float), rcond=None)[0]
    rhs = rhs - r @ x_p
    r2 = r @ nsp
    scale = np.linalg.norm(r2, axis=0)
    scale[scale == 0] = 1.0
    r2 = r2 / scale
    if g_ineq is None:
        z = np.linalg.lstsq(r2, rhs, rcond=None)[0]
        return x_p + nsp @ (z / scale)
    q, u = np.linalg.qr(r2)
    e = (g_ineq @ nsp / scale) @ np.linalg.inv(u)
    h = -g_ineq @ x_p
    norm = np.maximum(np.linalg.norm(e, axis=1), 1e-300)
    e /= norm[:, None]
    h /= norm
    # With ζ = u x − qᵀrhs the problem is min ‖ζ‖ s.t. e ζ ≥ f (least distance);
    # its dual is the NNLS below, whose residual gives ζ.
    y0 = q.T @ rhs
    f = h - e @ y0
    mat = np.vstack([e.T, f[None, :]])
    target = np.zeros(mat.shape[0])
    target[-1] = 1.0
    sol, _ = nnls(mat, target, maxiter=50 * mat.shape[1])
    res = mat @ sol - target
    if abs(res[-1]) < 1e-12:
        raise ValueError("inequality constraints are infeasible with the equality constraints")
    zeta = -res[:-1] / res[-1]
    x = np.linalg.solve(u, zeta + y0)
    return x_p + nsp @ (x / scale)


def _static_constraints(poles: np.ndarray, n_extra: int = 0) -> np.ndarray:
    """Row imposing K(0) = 0 on the basis coefficients (zero-padded by n_extra)."""
    g0 = _basis(np.array([0j]), poles)[0].real
    return np.concatenate([g0, np.zeros(n_extra)])[None, :]


def _slope_at_zero_row(poles: np.ndarray) -> np.ndarray:
    """dK/ds at s = 0 in the basis coefficients: the basis of −1/(s − p)² at 0.

    A real pole gives −1/p²; a pair gives −2 Re(1/p²) and +2 Im(1/p²). For a
    memory K(jω) = B + jω(A − A∞) with B = o(ω), K′(0) = A(0) − A∞.
    """
    cols = []
    for p in poles:
        q = 1.0 / p**2
        cols.extend([-q.real] if p.imag == 0 else [-2.0 * q.real, 2.0 * q.imag])
    return np.array(cols, dtype=float)


def _passivity_rows(poles: np.ndarray, omega: np.ndarray | None) -> np.ndarray | None:
    """Rows of Re K(jω) in the basis coefficients, on the constraint grid."""
    return None if omega is None else _basis(1j * omega, poles).real


def _vector_fit(omega: np.ndarray, k: np.ndarray, w_re: np.ndarray, w_im: np.ndarray,
                order: int, omega_con: np.ndarray | None,
                slope0: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vector fitting of K(jω) with K(∞) = 0, K(0) = 0 and optionally Re K ≥ 0.

    Parameters
    ----------
    omega : (m,) array
        Fit frequencies [rad/s].
    k : (m,) complex array
        Memory response, scaled to O(1).
    w_re, w_im : (m,) arrays
        Row weights of the real and imaginary parts.
    order : int
        Number of poles (states), ≥ 1.
    omega_con : array or None
        Grid [rad/s] on which the final residues must keep Re K ≥ 0.
    slope0 : float or None
        If given, the final residues also satisfy K′(0) = slope0 (scaled like
        k): the zero-frequency added mass A(0) − A∞ of the forward-speed fit.

    Returns
    -------
    poles : complex array
        Upper poles (see :func:`_upper_poles`), all in the open LHP.
    coef : float array
        Real basis coefficients, one per state.
    """
    s = 1j * omega
    # Gustavsen's start: lightly damped pairs spread over the band (plus a
    # real pole for odd orders), so every resonance has a pole near it.
    n_pairs = order // 2
    beta = np.linspace(omega[0], omega[-1], n_pairs)
    poles = list(-0.01 * beta + 1j * beta)
    if order % 2:
        poles.append(complex(-np.mean(omega), 0.0))
    poles = np.array(poles, dtype=complex)
    for _ in range(VF_ITERATIONS):
        phi = _basis(s, poles)
        n = phi.shape[1]
        # σ(s)K(s) ≈ Σ c φ, σ = 1 + Σ c̃ φ: linear in (c, c̃) (SK linearisation).
        r, rhs = _weighted_rows(np.hstack([phi, -k[:, None] * phi]), k, w_re, w_im)
        x = _constrained_lstsq(r, rhs, _static_constraints(poles, n))
        a, b = _realize(poles)
        # The zeros of σ are the relocated poles.
        zeros = np.linalg.eigvals(a - np.outer(b, x[n:]))
        new = _upper_poles(_stabilize(zeros))
        converged = new.size == poles.size and np.allclose(
            np.sort_complex(new), np.sort_complex(poles), rtol=1e-10, atol=0)
        poles = new
        if converged:
            break
    r, rhs = _weighted_rows(_basis(s, poles), k, w_re, w_im)
    g_eq, h_eq = _static_constraints(poles), np.zeros(1)
    if slope0 is not None:
        g_eq = np.vstack([g_eq, _slope_at_zero_row(poles)[None, :]])
        h_eq = np.array([0.0, slope0])
    coef = _constrained_lstsq(r, rhs, g_eq, _passivity_rows(poles, omega_con), h_eq)
    return poles, coef


def _era(k_t: np.ndarray, dt: float, order: int,
         omega_con: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Eigensystem realization of sampled K(t) = C e^{At} B; poles and basis coefficients.

    The Hankel matrix of K(k dt) is factorised by SVD (Kung), the discrete
    poles λ = e^{p dt} are taken to continuous time and any unstable one is
    reflected; the residues of K(t) = Σ r e^{pt} are then least squares on
    the samples (so a reflected pole still gets its best residue), with
    Re K ≥ 0 on ``omega_con`` if given.
    """
    m = (k_t.size - 1) // 2
    idx = np.arange(m)[:, None] + np.arange(m)[None, :]
    h0, h1 = k_t[idx], k_t[idx + 1]
    u, sv, vt = np.linalg.svd(h0)
    sq = np.sqrt(sv[:order])
    ad = (u[:, :order].T @ h1 @ vt[:order].T) / np.outer(sq, sq)
    lam = np.linalg.eigvals(ad).astype(complex)
    poles = _upper_poles(_stabilize(np.log(lam) / dt))
    t = np.arange(k_t.size) * dt
    # Time-domain twin of _basis: real pole e^{pt}; pair 2Re e^{pt}, −2Im e^{pt}.
    cols = []
    for p in poles:
        e = np.exp(p * t)
        cols.extend([e.real] if p.imag == 0 else [2 * e.real, -2 * e.imag])
    coef = _constrained_lstsq(np.array(cols).T, k_t, np.zeros((0, len(cols))),
                              _passivity_rows(poles, omega_con))
    return poles, coef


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
    a, b = _realize(poles)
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
        module docstring for why FDI is the default.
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
    omega_pass, omega_con = _passivity_grids(omega_passivity)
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
    ss = _enforce_passivity(ss, omega_pass, omega, b_mem, a_mem, b_scale)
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


def _passivity_grids(omega_passivity: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The check grid, and the grid on which fits keep Re K_ii ≥ 0.

    Re K_ii ≥ 0 is imposed on the check grid and on a wider, denser one: the
    ends (1e-3 and 1e3 rad/s) pin the ω² terms of Re K at 0 and at ∞, which
    is where an unconstrained fit goes negative outside the BEM data.
    """
    omega_pass = PASSIVITY_OMEGA if omega_passivity is None else np.asarray(omega_passivity, float)
    return omega_pass, np.union1d(omega_pass, PASSIVITY_CONSTRAINT_OMEGA)


def fit_radiation_at_speed(ds: xr.Dataset, speed_m_s: float, dofs: Sequence[str] = ("Heave", "Pitch"),
                           tolerance: float = 0.02, max_order: int = 16,
                           omega_fit: np.ndarray | None = None,
                           omega_passivity: np.ndarray | None = None,
                           tail_power: float = DEFAULT_TAIL_POWER,
                           extension_factor: float = DEFAULT_EXTENSION_FACTOR) -> RadiationStateSpace:
    """Passive state-space memory at forward speed, from zero-speed data (STF terms).

    The speed-corrected memory is realized from zero-speed fits of
    K33⁰, K35⁰, K53⁰, K55⁰ with the STF speed terms on the K33⁰ states (see
    the module docstring, "Forward speed"): its Hermitian part is a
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
    """Zero-speed fits plus the STF speed terms on the shared K33⁰ states (module docstring)."""
    if HEAVE not in dofs or PITCH not in dofs:
        raise ValueError(f"the forward-speed fit needs DOFs {HEAVE} and {PITCH}, got {list(dofs)}")
    n = len(dofs)
    ih, ip = dofs.index(HEAVE), dofs.index(PITCH)
    omega_pass, omega_con = _passivity_grids(omega_passivity)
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
        ss = _enforce_passivity(ss, omega_pass, omega, tu.b_mem, tu.a_mem, tu.b_scale)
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
    """Lowest-order accepted realization of one pair (see module docstring).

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
                poles, coef = _vector_fit(data.omega_fit, data.k_fit, data.w_re, data.w_im, order,
                                          omega_con, slope0)
            except ValueError:      # K′(0) and Re K ≥ 0 infeasible with these poles
                continue
        else:
            poles, coef = _era(kernel[0] / data.b_scale, kernel[1], order, omega_con)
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


def _enforce_passivity(ss: RadiationStateSpace, omega_pass: np.ndarray, omega: np.ndarray,
                       b_mem: np.ndarray, a_mem: np.ndarray, b_scale: np.ndarray) -> RadiationStateSpace:
    """Check passivity; fix a small violation by a diagonal D_r if it stays in tolerance.

    In the diagonally scaled coordinates of :func:`is_passive`, adding δI to
    the Hermitian part lifts its smallest eigenvalue by δ; unscaled, that is
    D_ii += δ · scale_i (a frequency-independent extra damping on each DOF).
    The warning says whether the BEM data are themselves indefinite: then no
    fit can be passive. At forward speed (STF) the data are only marginally
    PSD: the speed terms cancel in det H = B33⁰ B55⁰, which is tiny at low
    frequency, so separate fits of the four pairs (``share_speed_states=False``),
    each within tolerance, miss the cancellation and end up indefinite below
    the BEM range (ses35 at 50 kn: −6e-2 at 0.01 rad/s, reported); the shared
    heave states of :func:`fit_radiation_at_speed` keep it by construction.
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
    k_fit = np.diagonal(frequency_response(fixed, omega).values.real, axis1=1, axis2=2)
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


# --------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------

def frequency_response(ss: RadiationStateSpace, omega: np.ndarray) -> xr.DataArray:
    """K_fit(jω) of every pair from the realization.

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
    n = ss.n_dof
    k = np.zeros((omega.size, n, n), dtype=complex)
    k += ss.block()[3][None]
    for a, b, c in ss.state_groups():
        mats = 1j * omega[:, None, None] * np.eye(a.shape[0]) - a[None]
        k += c[None] @ np.linalg.solve(mats, np.broadcast_to(b, (omega.size, *b.shape)))
    return xr.DataArray(k, dims=("omega", *MATRIX_DIMS),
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


def _diagonal_scales(ss: RadiationStateSpace) -> np.ndarray:
    """Peak |Re K_ii| over the judged range, used to make the matrix unit-free."""
    omega = np.linspace(*ss.omega_judged, 200)
    k = frequency_response(ss, omega).values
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
    return _hermitian_eigs(frequency_response(ss, omega).values, _diagonal_scales(ss))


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
    _, y, _ = lsim(StateSpace(a_r, b_r, c_r, d_r), v, t, interp=True)
    return np.asarray(y).reshape(t.size, ss.n_dof)
