"""Vector fitting in a real partial-fraction basis, and the Eigensystem Realization Algorithm.

Pole-residue algebra of the state-space fits of ses_sim.hydro.state_space (radiation
memory) and ses_sim.hydro.cushion_waves: the basis and its real realization, pole
relocation (Gustavsen & Semlyen 1999), least squares under linear equality and
inequality constraints (Lawson & Hanson), and ERA (Kung) on sampled kernels
(docs/model.md, Radiation, State-space realisation). Frequencies are in rad/s, poles
in 1/s; the fitted responses are scaled to O(1) by the caller.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import null_space
from scipy.optimize import nnls

#: Smallest |Re p| / |p| a pole may have: a reflected pole on the imaginary
#: axis would be marginally stable, so it is pushed this far into the LHP.
MIN_POLE_DAMPING = 1e-6
#: Pole relocation iterations of vector fitting. Exact rational data settles in a
#: few; approximate BEM data keeps wandering at round-off level, so this caps the cost.
VF_ITERATIONS = 30


def upper_poles(poles: np.ndarray) -> np.ndarray:
    """Real poles and the Im > 0 member of each conjugate pair.

    Eigenvalues of a real matrix come in exact conjugate pairs; imaginary
    parts at round-off level are treated as real poles.
    """
    poles = np.asarray(poles, dtype=complex)
    real = np.abs(poles.imag) <= 1e-10 * np.maximum(np.abs(poles), 1e-300)
    return np.concatenate([poles[real].real.astype(complex), poles[~real & (poles.imag > 0)]])


def basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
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


def realize(poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real (A, b) whose c-weighted output is the basis of :func:`basis`.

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


def stabilize(poles: np.ndarray) -> np.ndarray:
    """Reflect right-half-plane poles, and keep every pole off the jω axis."""
    re = -np.abs(poles.real)
    re = np.minimum(re, -MIN_POLE_DAMPING * np.abs(poles))
    return re + 1j * poles.imag


def weighted_rows(m: np.ndarray, y: np.ndarray, w_re: np.ndarray,
                   w_im: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real least-squares rows of a complex fit, real and imaginary parts weighted apart."""
    return (np.vstack([m.real * w_re[:, None], m.imag * w_im[:, None]]),
            np.concatenate([y.real * w_re, y.imag * w_im]))


def constrained_lstsq(r: np.ndarray, rhs: np.ndarray, g_eq: np.ndarray,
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
    # With ζ = u x − qᵀrhs the problem is min ‖ζ‖ s.t. e ζ ≥ f (least distance).
    y0 = q.T @ rhs
    zeta = least_distance(e, h - e @ y0)
    x = np.linalg.solve(u, zeta + y0)
    return x_p + nsp @ (x / scale)


def least_distance(e: np.ndarray, f: np.ndarray) -> np.ndarray:
    """ζ of least ‖ζ‖ with e ζ ≥ f (Lawson & Hanson's least-distance problem).

    Its dual is an NNLS, whose residual gives ζ. Rows of ``e`` should be of O(1) norm.
    Raises ValueError if the constraints are infeasible.
    """
    mat = np.vstack([e.T, f[None, :]])
    target = np.zeros(mat.shape[0])
    target[-1] = 1.0
    sol, _ = nnls(mat, target, maxiter=50 * mat.shape[1])
    res = mat @ sol - target
    if abs(res[-1]) < 1e-12:
        raise ValueError("inequality constraints are infeasible with the equality constraints")
    return -res[:-1] / res[-1]


def _static_constraints(poles: np.ndarray, n_extra: int = 0) -> np.ndarray:
    """Row imposing K(0) = 0 on the basis coefficients (zero-padded by n_extra)."""
    g0 = basis(np.array([0j]), poles)[0].real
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
    return None if omega is None else basis(1j * omega, poles).real


def starting_poles(omega: np.ndarray, order: int) -> np.ndarray:
    """Gustavsen's start of a vector fit of ``order`` states over the band ``omega`` [rad/s].

    Lightly damped pairs spread over the band (plus a real pole for odd orders), so
    every resonance has a pole near it; upper poles [1/s] as :func:`upper_poles` gives.
    """
    n_pairs = order // 2
    beta = np.linspace(omega[0], omega[-1], n_pairs)
    poles = list(-0.01 * beta + 1j * beta)
    if order % 2:
        poles.append(complex(-np.mean(omega), 0.0))
    return np.array(poles, dtype=complex)


def relocated_poles(poles: np.ndarray, sigma_coef: np.ndarray) -> np.ndarray:
    """The zeros of σ(s) = 1 + Σ c̃ φ(s), stabilised: the poles of the next relocation step.

    ``sigma_coef`` are the real basis coefficients c̃ of σ on ``poles`` (one per state).
    """
    a, b = realize(poles)
    return upper_poles(stabilize(np.linalg.eigvals(a - np.outer(b, sigma_coef))))


def same_poles(new: np.ndarray, old: np.ndarray) -> bool:
    """Whether a relocation step left the pole set unchanged (to 1e-10 relative): converged."""
    return new.size == old.size and np.allclose(np.sort_complex(new), np.sort_complex(old), rtol=1e-10, atol=0)


def vector_fit(omega: np.ndarray, k: np.ndarray, w_re: np.ndarray, w_im: np.ndarray,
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
        Upper poles (see :func:`upper_poles`), all in the open LHP.
    coef : float array
        Real basis coefficients, one per state.
    """
    s = 1j * omega
    poles = starting_poles(omega, order)
    for _ in range(VF_ITERATIONS):
        phi = basis(s, poles)
        n = phi.shape[1]
        # σ(s)K(s) ≈ Σ c φ, σ = 1 + Σ c̃ φ: linear in (c, c̃) (SK linearisation).
        r, rhs = weighted_rows(np.hstack([phi, -k[:, None] * phi]), k, w_re, w_im)
        x = constrained_lstsq(r, rhs, _static_constraints(poles, n))
        new = relocated_poles(poles, x[n:])
        converged = same_poles(new, poles)
        poles = new
        if converged:
            break
    r, rhs = weighted_rows(basis(s, poles), k, w_re, w_im)
    g_eq, h_eq = _static_constraints(poles), np.zeros(1)
    if slope0 is not None:
        g_eq = np.vstack([g_eq, _slope_at_zero_row(poles)[None, :]])
        h_eq = np.array([0.0, slope0])
    coef = constrained_lstsq(r, rhs, g_eq, _passivity_rows(poles, omega_con), h_eq)
    return poles, coef


def era(k_t: np.ndarray, dt: float, order: int,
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
    poles = upper_poles(stabilize(np.log(lam) / dt))
    t = np.arange(k_t.size) * dt
    # Time-domain twin of basis: real pole e^{pt}; pair 2Re e^{pt}, −2Im e^{pt}.
    cols = []
    for p in poles:
        e = np.exp(p * t)
        cols.extend([e.real] if p.imag == 0 else [2 * e.real, -2 * e.imag])
    coef = constrained_lstsq(np.array(cols).T, k_t, np.zeros((0, len(cols))),
                              _passivity_rows(poles, omega_con))
    return poles, coef
