"""Waves made by an oscillating uniform pressure on a rectangle moving at constant speed (3-D).

The free-patch counterpart of :mod:`ses_sim.hydro.cushion_waves`: the cushion is a
rectangle x_aft ≤ x ≤ x_fwd (length L), |y| ≤ b/2 (beam b), with no walls, on deep
water, moving at speed U ≥ 0 towards +x, pressure Re{p̂ χ(x, y) e^{+iωt}}. Linear,
inviscid, Rayleigh's radiation condition (ω → ω − iε). This module gives the volume of
water displaced under the patch per unit pressure, V̂/p̂ [m³/Pa] (L b/(ρg) in the static
limit; beam × the 2-D strip's as b → ∞), and its value at ω = 0.

Evaluation
----------
With κ = |k| and D = gκ − (ω − U k_x)², Parseval gives

    V̂/p̂ = (1/4π²ρ) ∬ κ S_L(k_x)² S_b(k_y)² / D dk_x dk_y,   S_ℓ(k) = 2 sin(kℓ/2)/k.

In polar wavenumbers k = κ(cos θ, sin θ), m = κL, Ω = ω√(L/g), F = U/√(gL), a = b/L,
c = cos θ, s = sin θ:

    V̂/p̂ = (L b/ρg) H,    H = (2/π²a) ∫₀^π R(θ)/(c² s²) dθ,
    R(θ) = ∫₀^∞ Σₙ cₙ cos(λₙ m) / (m² D̃(m)) dm,   D̃ = m − (Ω − F c m)²,

with c = (1, −1, −1, ½, ½), λ = (0, |c|, a|s|, |c| + a|s|, ||c| − a|s||)
(4 sin²(|c|m/2) sin²(a|s|m/2) = Σ cₙ cos λₙm, O(m⁴) at m = 0). On each ray D̃ is the 2-D
strip's quadratic on the half-line sgn c with the Froude number F|c|, so the radial
integral is closed-form as in 2-D: partial fractions of 1/(m² D̃) in 1/m², 1/m and
1/(m − r_j) at the two roots (their Rayleigh sides from
:func:`ses_sim.hydro.cushion_waves._half_line_roots`), with the finite parts

    FP∫ Σcₙ cos λₙm / m² = −(π/2) Σ cₙ λₙ,    FP∫ Σcₙ cos λₙm / m = −Σ_{λₙ>0} cₙ (γ + ln λₙ),
    ∫ Σcₙ cos λₙm / (m − r) = Σ_{λₙ>0} cₙ C(λₙ r) − c₀ Log(−r),

(C(z) = ∫₀^∞ cos m/(m − z) dm in E₁ or Si, Ci), whose divergent parts cancel because
Σcₙ = Σcₙλₙ² = 0 and the partial-fraction coefficients of 1/m and 1/(m − r_j) sum to
zero. At ω = 0 (the steady value) 1/(m³(1 − F²c²m)) adds FP∫ Σcₙ cos λₙm / m³ =
½ Σ cₙ λₙ² ln λₙ. Only θ is integrated numerically, by Gauss–Legendre panels
(:func:`_theta_rule`): graded at θ = 0, π/2, π and the diagonals |c| = a|s| (log
singularities of R/(c²s²)); where the two roots of the rays c < 0 merge (Ω F c = −1/4,
the 2-D singularity, which exists for τ = Uω/g > 1/4) R has an integrable
inverse-square-root singularity, removed by the substitution θ = θ* ∓ Δ u²; the large
root's oscillating terms near θ = π/2 are integrated in ψ = 1/c².

Accuracy (tests/test_cushion_patch.py): a brute-force Cartesian double integral agrees
within its own error (1–4e-4); doubling the θ panels changes H by < 1e-6 of its peak
for ``ses35`` at 50 kn over 0–20 rad/s; the static limit to 1e-7. About 0.1 s a
frequency there. NaN for 0 < Ω < :data:`OMEGA_ND_MIN`.
"""

from __future__ import annotations

import numpy as np

from .cushion_waves import GRAVITY, RHO_WATER, _check_strip, _cos_sin_integrals, _half_line_roots, _log_minus

#: cₙ of 4 sin²(A) sin²(B) = Σ cₙ cos λₙm (λ = 0, 2A, 2B, 2A + 2B, |2A − 2B| per unit m).
_COEF = np.array([1.0, -1.0, -1.0, 0.5, 0.5])
#: Gauss–Legendre nodes per θ panel.
PANEL_NODES = 16
#: θ panels per radian per unit of 4 (1 + a) max(Ω², 1), the largest phase of the radial
#: integrand's waves: 0.08 gives < 1e-6 of max|H| over Ω ≤ 34 at a = 0.29 (tests).
NODES_PER_PHASE = 0.08
#: Smallest Ω > 0 evaluated: the partial fractions lose ~1e-8 Ω⁻⁴ of H there (5e-5 at
#: Ω = 0.2); below it NaN (Ω = 0 itself is exact).
OMEGA_ND_MIN = 0.2
#: Fewest uniform θ panels on each piece of [0, π] (:func:`_theta_rule`).
MIN_PANELS = 3
#: Geometric grading of the panels towards each piece's special end: ratio, and how many.
GRADING = 0.25
GRADED_PANELS = 8
STAR_GRADED_PANELS = 5
#: |cos θ| below which the large root's part is integrated in ψ = 1/cos²θ; it is left out
#: below c_min = max(FAST_COS_MIN, (FAST_TAIL/F⁴)^⅓), where its size ~F⁴c² bounds what is
#: left out by ~F⁴c_min³ (c_min = 0.01 for ses35 at 50 kn; at low speed it is never needed).
FAST_COS = 0.3
FAST_COS_MIN = 0.01
FAST_TAIL = 6e-6


def _lambdas(c: np.ndarray, s: np.ndarray, aspect: float) -> np.ndarray:
    ac, bs = np.abs(c), aspect * np.abs(s)
    return np.stack([np.zeros_like(ac), ac, bs, ac + bs, np.abs(ac - bs)], axis=-1)


def _finite_parts(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Finite parts of ∫₀^∞ Σcₙ cos λₙm / mᵖ dm for p = 3, 2, 1 (λ[..., 0] = 0)."""
    pos = lam[..., 1:]
    logs = np.log(pos)
    t3 = 0.5 * np.sum(_COEF[1:] * pos**2 * logs, axis=-1)
    t2 = -0.5 * np.pi * np.sum(_COEF * lam, axis=-1)
    t1 = -np.sum(_COEF[1:] * (np.euler_gamma + logs), axis=-1)
    return t3, t2, t1


def _cos_sum(lam: np.ndarray, r: np.ndarray, side: np.ndarray) -> np.ndarray:
    """Σ_{λₙ>0} cₙ C(λₙ r), C(z) = ∫₀^∞ cos m/(m − z) dm (r's side as in the 2-D module)."""
    z = lam[..., 1:] * r[..., None]
    c_int, _ = _cos_sin_integrals(z, np.broadcast_to(side[..., None], z.shape))
    return np.sum(_COEF[1:] * c_int, axis=-1)


def _pole_part(lam: np.ndarray, r: np.ndarray, side: np.ndarray) -> np.ndarray:
    """∫₀^∞ Σcₙ cos λₙm / (m − r) dm (its ln Λ dropped: it cancels in the partial fractions)."""
    return _cos_sum(lam, r, side) - _COEF[0] * _log_minus(r, side)


def _radial(omega_nd: float, froude: float, theta: np.ndarray, aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """R(θ) of the module docstring on the rays θ (c = cos θ ≠ 0, s ≠ 0), in two parts.

    Returns the rest, and the cosine terms of the large root r₁ ≈ 1/(F c)² (the short
    waves the patch's edges make on rays near θ = π/2: ~F⁴c⁴ in size, oscillating like
    e^{i a/(F c)²}).
    """
    c, s = np.cos(theta), np.sin(theta)
    lam = _lambdas(c, s, aspect)
    t3, t2, t1 = _finite_parts(lam)
    fc = froude * np.abs(c)
    fast = np.zeros(c.shape, complex)
    if omega_nd == 0:
        # 1/(m³(1 − f²m)) = 1/m³ + f²/m² + f⁴/m − f⁴/(m − 1/f²); the steady value is the
        # principal value (the residues of the rays θ and π − θ cancel), the real part.
        rest = t3 + fc**2 * t2 + fc**4 * t1
        if froude > 0:
            fast = -fc**4 * _cos_sum(lam, (1.0 / fc**2).astype(complex), np.ones(c.shape, int)).real
            rest = rest - fc**4 * _COEF[0] * 2.0 * np.log(fc)           # −f⁴ · (−Log(−1/f²)), real part
        return rest.astype(complex), fast.astype(complex)
    if froude == 0:
        # 1/(m²(m − q)) = −1/(q m²) − 1/(q² m) + 1/(q²(m − q)), q = Ω² taken as q − i0
        q = omega_nd**2
        pole = _pole_part(lam, np.full(c.shape, q, complex), -np.ones(c.shape, int))
        return -t2 / q - t1 / q**2 + pole / q**2, fast
    r1, r2, s1, s2 = _half_line_roots(omega_nd, fc, np.where(c > 0, 1, -1))
    prod = r1 * r2
    # −F²c² (m − r₁)(m − r₂) = D̃: 1/(m²D̃) = −(1/F²c²)[1/(r₁r₂m²) + (r₁ + r₂)/((r₁r₂)²m) + Σ b_j/(m − r_j)]
    b1 = 1.0 / (r1**2 * (r1 - r2))
    # the large root's Log(−r₁) term does not oscillate: it stays with the rest
    rest = (t2 / prod + t1 * (r1 + r2) / prod**2 + _pole_part(lam, r2, s2) / (r2**2 * (r2 - r1))
            - b1 * _COEF[0] * _log_minus(r1, s1))
    return -rest / fc**2, -b1 * _cos_sum(lam, r1, s1) / fc**2


def _panels(lo: float, hi: float, n: int, graded: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre on n uniform panels of [lo, hi] and ``graded`` more graded geometrically towards lo."""
    x, w = np.polynomial.legendre.leggauss(PANEL_NODES)
    edges = lo + (hi - lo) * np.unique(np.concatenate([GRADING ** np.arange(1, graded + 1), np.linspace(0, 1, n + 1)]))
    half = 0.5 * np.diff(edges)[:, None]
    return (half * x + 0.5 * (edges[1:] + edges[:-1])[:, None]).ravel(), (half * w).ravel()


def _theta_rule(omega_nd: float, froude: float, aspect: float, resolution: float):
    """Nodes on (0, π) and the weights of the two parts of :func:`_radial` there.

    [0, π] is cut at π/2, at the diagonals |cos θ| = a|sin θ|, at the root-merging ray θ*
    (if any) and where |cos θ| = c₁ (below the diagonal's and θ*'s), and
    each piece again at its middle, so that every piece has one special end: θ = 0, π/2,
    π (log singularities of R/(c²s²)) or θ* (an inverse square root, removed by
    θ = θ* ± Δu²). Panels are uniform for the oscillation and graded geometrically
    towards the special end. The large root's part is taken on these nodes where
    |cos θ| ≥ c₁ and, for c_min ≤ |cos θ| < c₁, on panels uniform in ψ = 1/cos²θ, one
    period of its phase ≈ (1 + a)ψ/F² each; below c_min (:data:`FAST_TAIL`) it is left out.
    """
    tau = omega_nd * froude
    star = np.arccos(-0.25 / tau) if tau > 0.25 else None
    fast = froude > 0
    diagonal = np.arctan2(1.0, aspect)             # |c| = a|s|: λ₄ = 0, a log singularity
    c_min = min(1.0, max(FAST_COS_MIN, (FAST_TAIL / froude**4) ** (1 / 3))) if fast else 1.0
    c_fwd = max(c_min, min(FAST_COS, 0.5 * np.cos(diagonal)))
    # aft, only where the roots are real (|c| < c* = 1/(4ΩF)): beyond, r₁ is not the short wave
    c_aft = min(c_fwd, 0.5 * 0.25 / tau) if star is not None else c_fwd
    per_radian = resolution * NODES_PER_PHASE * (1.0 + aspect) * max(omega_nd**2, 1.0) * 4.0
    if fast:
        per_radian = max(per_radian, resolution * (1.0 + aspect) / (2 * np.pi * froude**2 * c_fwd**3))
    cuts = [0.0, diagonal, 0.5 * np.pi, np.pi - diagonal, np.pi] + ([star] if star is not None else [])
    cuts += [np.arccos(c_fwd), np.arccos(-c_aft)] if fast and c_fwd < 1.0 else []
    cuts = np.sort(cuts)
    nodes, weights = [], []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        mid = 0.5 * (lo + hi)
        for end, far in ((lo, mid), (hi, mid)):
            n = max(MIN_PANELS, int(np.ceil(per_radian * abs(far - end))))
            if end == star:
                # the substitution already removes the singularity; a few graded panels keep
                # the nodes off the merged root itself (r₁ − r₂ ~ u there)
                u, wu = _panels(0.0, 1.0, n, STAR_GRADED_PANELS)
                nodes.append(end + (far - end) * u**2)
                weights.append(2.0 * abs(far - end) * u * wu)
            else:
                u, wu = _panels(0.0, 1.0, n, GRADED_PANELS)
                nodes.append(end + (far - end) * u)
                weights.append(abs(far - end) * wu)
    theta, w_rest = np.concatenate(nodes), np.concatenate(weights)
    if not fast:
        return theta, w_rest, np.zeros_like(w_rest)
    c = np.cos(theta)
    w_fast = np.where(c >= c_fwd, w_rest, 0.0) + np.where(c <= -c_aft, w_rest, 0.0)
    period = 2 * np.pi * froude**2 / (1.0 + aspect)
    extra = [theta]
    wts_rest, wts_fast = [w_rest], [w_fast]
    for sign, c1 in ((1.0, c_fwd), (-1.0, c_aft)):
        lo, hi = 1.0 / c1**2, 1.0 / c_min**2
        if hi <= lo:
            continue
        psi, wpsi = _panels(lo, hi, int(np.ceil(resolution * (hi - lo) / period)), 0)
        cos = sign / np.sqrt(psi)
        extra.append(np.arccos(cos))
        wts_rest.append(np.zeros_like(psi))
        wts_fast.append(wpsi * 0.5 * psi**-1.5 / np.sqrt(1.0 - cos**2))   # |dθ/dψ|
    return np.concatenate(extra), np.concatenate(wts_rest), np.concatenate(wts_fast)


def nondimensional_patch_response(omega_nd, froude: float, aspect: float, *, resolution: float = 1.0) -> np.ndarray:
    """H(Ω, F, a): the displaced volume per unit pressure in units of L b/(ρg).

    Parameters
    ----------
    omega_nd : array_like
        Ω = ω√(L/g) ≥ 0.
    froude : float
        F = U/√(gL) ≥ 0.
    aspect : float
        a = b/L > 0.
    resolution : float
        Multiplies the number of θ panels (1: the default accuracy; tests use 2 to check it).

    Returns
    -------
    complex ndarray
        H, e^{+iωt}; 1 at Ω = F = 0, → the strip's h(Ω, F) as a → ∞ (error ~1/a); real at
        Ω = 0; NaN for 0 < Ω < ``OMEGA_ND_MIN``.
    """
    om = np.atleast_1d(np.asarray(omega_nd, float))
    froude, aspect = float(froude), float(aspect)
    if np.any(om < 0) or froude < 0 or aspect <= 0 or not np.all(np.isfinite(om)):
        raise ValueError("need omega_nd ≥ 0, froude ≥ 0 and aspect > 0, finite")
    out = np.full(om.shape, np.nan, complex)
    for i, o in enumerate(om):
        if 0 < o < OMEGA_ND_MIN:
            continue
        theta, w_rest, w_fast = _theta_rule(o, froude, aspect, resolution)
        rest, fast = _radial(o, froude, theta, aspect)
        q = (w_rest * rest + w_fast * fast) / (np.cos(theta) * np.sin(theta)) ** 2
        out[i] = 2.0 / (np.pi**2 * aspect) * np.sum(q)
    out[om == 0] = out[om == 0].real
    return out.reshape(np.shape(omega_nd))


def patch_volume_transfer(omega_e_rad_s, speed_m_s: float, x_aft_m: float, x_fwd_m: float, beam_m: float, *,
                          rho: float = RHO_WATER, g: float = GRAVITY, resolution: float = 1.0) -> np.ndarray:
    """Displaced water volume under an oscillating rectangular pressure patch, per unit pressure.

    Parameters
    ----------
    omega_e_rad_s : array_like
        Encounter frequencies ω ≥ 0 [rad/s].
    speed_m_s : float
        Forward speed U ≥ 0 [m/s].
    x_aft_m, x_fwd_m : float
        Patch ends in the body frame [m], x_aft_m < x_fwd_m.
    beam_m : float
        Patch beam [m].
    rho, g : float
        Water density [kg/m^3] and gravity [m/s^2].
    resolution : float
        As in :func:`nondimensional_patch_response`.

    Returns
    -------
    complex ndarray
        V̂/p̂ = −∬ ζ̂ dx dy / p̂ over the patch [m^3/Pa] (e^{+iωt}); L b/(ρg) in the static
        limit (the hydrostatic depression −p L b/(ρg) of the surface); the value at ω = 0
        is the steady one (real).
    """
    length = _check_strip(x_aft_m, x_fwd_m)
    w = np.asarray(omega_e_rad_s, float)
    h = nondimensional_patch_response(w * np.sqrt(length / g), float(speed_m_s) / np.sqrt(g * length),
                                      float(beam_m) / length, resolution=resolution)
    return h * length * float(beam_m) / (rho * g)
