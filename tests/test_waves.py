"""Tests of ses_sim.waves: spectra, sampling, head-sea kinematics, wave table."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, signal

from ses_sim import waves
from ses_sim.subsystem import WaveTerm

G = 9.81
X_POINTS = {"cg": 0.0, "bow_seal": 14.0, "stern_seal": -13.0}
CUSHION = (-13.0, 14.0, 7.5)  # x_aft, x_fwd, beam [m]
TERMS = (
    *(WaveTerm(f"zeta_{k}", "elevation", x_m=x) for k, x in X_POINTS.items()),
    WaveTerm("cushion_integral", "area_integral", x_aft_m=CUSHION[0], x_fwd_m=CUSHION[1], beam_m=CUSHION[2]),
    WaveTerm("f_exc_heave", "excitation", dof=0),
    WaveTerm("f_exc_pitch", "excitation", dof=1),
)
COL = {t.name: i for i, t in enumerate(TERMS)}


def _moments(spectrum, orders=(0, 2)):
    """Moments of a spectrum callable over (0, ∞) by adaptive quadrature."""
    return [integrate.quad(lambda w: w**n * spectrum(w), 0.0, np.inf, limit=400,
                           epsabs=0.0, epsrel=1e-11)[0] for n in orders]


def _dnv_tz_over_tp(gamma: float) -> float:
    """DNV-RP-C205 (§3.5.5) fit of Tz/Tp for a JONSWAP spectrum, 1 ≤ γ < 7."""
    return 0.6673 + 0.05037 * gamma - 0.006230 * gamma**2 + 0.0003341 * gamma**3


def _up_crossing_times(t, z):
    """Zero up-crossing times by linear interpolation."""
    i = np.nonzero((z[:-1] < 0.0) & (z[1:] >= 0.0))[0]
    return t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])


# ---------------------------------------------------------------- spectra
@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_jonswap_hs_is_exact(gamma):
    (m0,) = _moments(lambda w: waves.jonswap_spectrum(w, 2.5, 9.0, gamma), (0,))
    assert 4.0 * math.sqrt(m0) == pytest.approx(2.5, rel=1e-9)


def test_pierson_moskowitz_hs_and_jonswap_limit():
    (m0,) = _moments(lambda w: waves.pierson_moskowitz_spectrum(w, 3.0, 11.0), (0,))
    assert 4.0 * math.sqrt(m0) == pytest.approx(3.0, rel=1e-10)
    w = np.linspace(0.0, 5.0, 501)
    np.testing.assert_allclose(waves.jonswap_spectrum(w, 3.0, 11.0, 1.0),
                               waves.pierson_moskowitz_spectrum(w, 3.0, 11.0), rtol=1e-12)


def test_jonswap_point_values():
    """Against an independent transcription of DNV-RP-C205 §3.5.5 (A_γ = 1 − 0.287 ln γ)."""
    hs, tp, gamma = 2.0, 8.0, 3.3
    wp = 2.0 * math.pi / tp
    for nu in (0.8, 0.95, 1.0, 1.1, 1.3, 2.0):
        w = nu * wp
        sigma = 0.07 if w <= wp else 0.09
        s_pm = 5.0 / 16.0 * hs**2 * wp**4 * w**-5 * math.exp(-1.25 * (w / wp) ** -4)
        expected = ((1.0 - 0.287 * math.log(gamma)) * s_pm
                    * gamma ** math.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2))
        # the exact normalisation is 0.24 % below DNV's approximate A_γ
        assert waves.jonswap_spectrum(w, hs, tp, gamma) == pytest.approx(expected, rel=4e-3)


def test_spectra_peak_at_tp():
    wp = 2.0 * math.pi / 8.0
    w = np.linspace(0.2, 3.0, 280001)
    for s in (waves.jonswap_spectrum(w, 2.0, 8.0, 3.3),
              waves.pierson_moskowitz_spectrum(w, 2.0, 8.0)):
        assert w[np.argmax(s)] == pytest.approx(wp, abs=2e-5)


def test_tz_over_tp_ratios():
    """JONSWAP γ=3.3: Tz/Tp ≈ 0.778 (DNV-RP-C205 fit); PM: exactly (1.25π)^-1/4 ≈ 0.710."""
    tp = 8.0
    m0, m2 = _moments(lambda w: waves.jonswap_spectrum(w, 2.0, tp, 3.3))
    ratio_j = 2.0 * math.pi * math.sqrt(m0 / m2) / tp
    assert ratio_j == pytest.approx(_dnv_tz_over_tp(3.3), rel=5e-3)
    assert ratio_j == pytest.approx(0.78, abs=0.005)
    m0, m2 = _moments(lambda w: waves.pierson_moskowitz_spectrum(w, 2.0, tp))
    ratio_pm = 2.0 * math.pi * math.sqrt(m0 / m2) / tp
    # m2/m0 = ω_p² √1.25 Γ(1/2) = ω_p² √(1.25π) for the PM form.
    assert ratio_pm == pytest.approx((1.25 * math.pi) ** -0.25, rel=1e-7)
    assert ratio_pm == pytest.approx(_dnv_tz_over_tp(1.0), rel=5e-3)


def test_spectral_moment_helpers():
    w = np.linspace(0.01, 40.0, 400001)
    s = waves.pierson_moskowitz_spectrum(w, 2.0, 8.0)
    m0, m2 = waves.spectral_moments(w, s, (0, 2))
    assert 4.0 * math.sqrt(m0) == pytest.approx(2.0, rel=1e-4)
    assert waves.zero_crossing_period(w, s) == pytest.approx(8.0 * (1.25 * math.pi) ** -0.25,
                                                             rel=2e-3)


# ------------------------------------------------------------ dispersion
def test_finite_depth_dispersion():
    omega = np.array([0.0, 0.1, 0.5, 1.0, 3.0])
    for depth in (2.0, 20.0, 200.0):
        k = waves.wavenumber(omega, G, depth)
        np.testing.assert_allclose(G * k * np.tanh(k * depth), omega**2, rtol=1e-12, atol=1e-15)
    # shallow limit k → ω/√(gh), deep limit k → ω²/g
    assert waves.wavenumber(0.01, G, 5.0) == pytest.approx(0.01 / math.sqrt(G * 5.0), rel=1e-4)
    assert waves.wavenumber(3.0, G, 200.0) == pytest.approx(9.0 / G, rel=1e-12)
    assert waves.regular(1.0, 10.0, depth_m=10.0).wavenumber[0] > 4.0 * math.pi**2 / (G * 100.0)


# --------------------------------------------------------- irregular sea
def test_jonswap_record_matches_spectrum():
    """3 h record at one point (U = 0): Welch spectrum vs the formula."""
    hs, tp = 2.0, 8.0
    wp = 2.0 * math.pi / tp
    comps = waves.irregular("jonswap", hs, tp, gamma=3.3, seed=1, duration_s=10800.0)
    dt = 0.25
    t = np.arange(0.0, 10800.0, dt)
    z = waves.elevation(comps, 0.0, t, 0.0)
    f, p = signal.welch(z, fs=1.0 / dt, nperseg=2048)
    omega, s = 2.0 * math.pi * f, p / (2.0 * math.pi)  # one-sided, per rad/s
    m0, m2 = waves.spectral_moments(omega, s, (0, 2))
    tz_formula = 2.0 * math.pi * math.sqrt(
        np.divide(*_moments(lambda w: waves.jonswap_spectrum(w, hs, tp, 3.3))))
    assert 4.0 * math.sqrt(m0) == pytest.approx(hs, rel=0.05)
    assert 2.0 * math.pi * math.sqrt(m0 / m2) == pytest.approx(tz_formula, rel=0.03)
    smoothed = np.convolve(s, np.ones(3) / 3.0, mode="same")
    assert 2.0 * math.pi / omega[np.argmax(smoothed)] == pytest.approx(tp, rel=0.05)
    theory = waves.jonswap_spectrum(omega, hs, tp, 3.3)
    band = theory > 0.05 * theory.max()
    rms = np.sqrt(np.mean((smoothed[band] - theory[band]) ** 2)) / theory.max()
    assert rms < 0.06  # 0.015-0.037 over seeds 0-7
    # PM of the same Hs, Tp (peak 2.2× lower) would fail the shape check (rms 0.14-0.18).
    pm = waves.pierson_moskowitz_spectrum(omega, hs, tp)
    assert np.sqrt(np.mean((smoothed[band] - pm[band]) ** 2)) / theory.max() > 0.10
    assert comps.parameters["method"] == "equal_weight"
    assert s[np.argmin(abs(omega - wp))] > 0.5 * theory.max()


def test_sampling_choice_and_non_repetition():
    short = waves.irregular("jonswap", 2.0, 8.0, duration_s=300.0)
    assert short.parameters["method"] == "uniform"
    dw = np.diff(short.omega)
    np.testing.assert_allclose(dw, dw[0], rtol=1e-9)
    assert dw[0] <= 2.0 * math.pi / 300.0
    # discrete variance = Hs²/16 up to the band truncation, Tz within 1 %
    m0 = 0.5 * np.sum(short.amplitude**2)
    assert 4.0 * math.sqrt(m0) == pytest.approx(2.0, rel=2e-3)
    tz = 2.0 * math.pi * math.sqrt(m0 / (0.5 * np.sum(short.amplitude**2 * short.omega**2)))
    assert tz == pytest.approx(_dnv_tz_over_tp(3.3) * 8.0, rel=0.01)

    long = waves.irregular("jonswap", 2.0, 8.0, duration_s=10800.0)
    assert long.parameters["method"] == "equal_weight"
    assert long.n_components == waves.UNIFORM_GRID_MAX_COMPONENTS
    m0 = 0.5 * np.sum(long.amplitude**2)
    assert 4.0 * math.sqrt(m0) == pytest.approx(2.0, rel=2e-3)
    tz = 2.0 * math.pi * math.sqrt(m0 / (0.5 * np.sum(long.amplitude**2 * long.omega**2)))
    assert tz == pytest.approx(_dnv_tz_over_tp(3.3) * 8.0, rel=0.01)

    # At speed the encounter spacing Δω_e = Δω(1 + U/c_g) sets the repeat period.
    assert waves.irregular("jonswap", 2.0, 8.0, duration_s=60.0).parameters["method"] == "uniform"
    fast = waves.irregular("jonswap", 2.0, 8.0, duration_s=60.0, speed_m_s=20.0)
    assert fast.parameters["method"] == "equal_weight"
    slow = waves.irregular("jonswap", 2.0, 8.0, duration_s=20.0, speed_m_s=5.0)
    assert slow.parameters["method"] == "uniform"
    assert np.max(np.diff(waves.encounter_frequency(slow, 5.0))) <= 2.0 * math.pi / 20.0


def test_seed_reproducibility():
    t = np.linspace(0.0, 200.0, 4001)
    for duration in (300.0, 10800.0):  # both sampling methods
        a = waves.irregular("jonswap", 2.0, 8.0, seed=7, duration_s=duration)
        b = waves.irregular("jonswap", 2.0, 8.0, seed=7, duration_s=duration)
        c = waves.irregular("jonswap", 2.0, 8.0, seed=8, duration_s=duration)
        for name in ("omega", "amplitude", "phase", "wavenumber"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
        za, zb, zc = (waves.elevation(x, 3.0, t, 10.0) for x in (a, b, c))
        assert np.array_equal(za, zb)
        assert np.max(np.abs(za - zc)) > 0.1


def test_irregular_pm_and_calm():
    pm = waves.irregular("pm", 1.5, 7.0, duration_s=600.0)
    assert pm.kind == "pm"
    assert 4.0 * math.sqrt(0.5 * np.sum(pm.amplitude**2)) == pytest.approx(1.5, rel=2e-3)
    calm = waves.calm()
    assert calm.n_components == 0
    assert np.all(waves.elevation(calm, np.array([0.0, 5.0]), 3.0, 10.0) == 0.0)
    with pytest.raises(ValueError):
        waves.irregular("tma", 1.0, 7.0)


# ------------------------------------------------------- head-sea kinematics
def test_regular_head_wave_reaches_bow_first():
    comps = waves.regular(1.0, 8.0, phase_rad=0.3)
    omega, k = comps.omega[0], comps.wavenumber[0]
    x_bow, x_stern = 14.0, -13.0
    t = np.arange(8000) * 0.01  # 10 whole periods
    phasor = {x: 2.0 * np.mean(waves.elevation(comps, x, t, 0.0) * np.exp(-1j * omega * t))
              for x in (x_bow, x_stern)}
    lead = np.angle(phasor[x_bow] / phasor[x_stern])
    assert lead == pytest.approx(k * (x_bow - x_stern), abs=1e-6)
    assert abs(phasor[x_bow]) == pytest.approx(0.5, rel=1e-6)
    # the same as a time lead: the stern sees the bow's crest (x_b − x_s)/c later
    c = omega / k
    crest_bow = _up_crossing_times(t, waves.elevation(comps, x_bow, t, 0.0))[2]
    crest_stern = _up_crossing_times(t, waves.elevation(comps, x_stern, t, 0.0))
    delay = crest_stern[crest_stern > crest_bow][0] - crest_bow
    assert delay == pytest.approx((x_bow - x_stern) / c, abs=1e-5)


def test_encounter_frequency_at_speed():
    comps = waves.regular(1.0, 6.0)
    speed = 12.0
    t = np.arange(0.0, 300.0, 0.002)
    up = _up_crossing_times(t, waves.elevation(comps, 5.0, t, speed))
    measured = 2.0 * math.pi * (len(up) - 1) / (up[-1] - up[0])
    omega, k = comps.omega[0], comps.wavenumber[0]
    assert measured == pytest.approx(omega + k * speed, rel=1e-7)


# ------------------------------------------------------------- wave table
def _sea():
    return waves.irregular("jonswap", 2.0, 7.0, seed=3, duration_s=200.0, n_components=60)


def _excitation(comps):
    # Smooth, frequency-dependent and complex, so a wrong frequency or phase shows.
    w = comps.omega
    return np.stack([(3e5 + 1e5j) * np.exp(-0.3 * w) + 2e4j * w,
                     (-1e6 + 4e6j) / (1.0 + w**2)], axis=1)


def test_wave_table_layout():
    comps = _sea()
    table = waves.wave_table(comps, 10.0, 0.01, 50, TERMS, None, 0.0)
    assert table.columns.shape == (101, waves.PHASOR_GROUP)
    assert table.columns.dtype == np.float64 and table.columns.flags.c_contiguous
    np.testing.assert_array_equal(table.time, np.arange(101) * 0.005)
    assert np.all(table.columns[:, [COL["f_exc_heave"], COL["f_exc_pitch"]]] == 0.0)  # no excitation given
    calm = waves.wave_table(waves.calm(), 10.0, 0.01, 5, TERMS, None, 2.0)
    assert np.all(calm.columns == 0.0)
    with pytest.raises(ValueError, match="rectangle"):
        waves.wave_table(comps, 10.0, 0.01, 5, (WaveTerm("c", "area_integral", x_aft_m=1.0, x_fwd_m=0.0,
                                                         beam_m=1.0),), None, 0.0)
    with pytest.raises(ValueError, match="kind"):
        waves.wave_table(comps, 10.0, 0.01, 5, (WaveTerm("c", "slope", x_m=1.0),), None, 0.0)


def test_wave_table_takes_any_number_of_terms():
    """Terms past the first six: each column as if alone, the padding zero."""
    comps = _sea()
    extra = tuple(WaveTerm(f"zeta_{i}", "elevation", x_m=-10.0 + 3.0 * i) for i in range(8))
    table = waves.wave_table(comps, 12.0, 0.02, 600, TERMS + extra, _excitation(comps), 3.0)
    assert table.columns.shape == (1201, 3 * waves.PHASOR_GROUP)  # 14 terms, padded to 18
    alone = waves.wave_table(comps, 12.0, 0.02, 600, TERMS, _excitation(comps), 3.0)
    assert np.array_equal(table.columns[:, : len(TERMS)], alone.columns[:, : len(TERMS)])
    for i, term in enumerate(extra):
        direct = waves.elevation(comps, term.x_m, table.time, 12.0, 3.0)
        err = np.max(np.abs(table.columns[:, len(TERMS) + i] - direct)) / np.max(np.abs(direct))
        assert err < 1e-9
    assert np.all(table.columns[:, len(TERMS) + len(extra):] == 0.0)  # the padding


@pytest.mark.parametrize("speed", [0.0, 15.0])
def test_wave_table_matches_direct_sum(speed):
    comps = _sea()
    exc = _excitation(comps)
    n_steps = 3000  # 6001 rows: many phasor re-normalisation blocks
    table = waves.wave_table(comps, speed, 0.02, n_steps, TERMS, exc, 7.0)
    t = table.time
    r = waves.ramp(t, 7.0)[0]
    for key, x in X_POINTS.items():
        col = COL[f"zeta_{key}"]
        direct = waves.elevation(comps, x, t, speed, 7.0)
        err = np.max(np.abs(table.columns[:, col] - direct)) / np.max(np.abs(direct))
        assert err < 1e-9
    phase = np.outer(t, waves.encounter_frequency(comps, speed)) + comps.phase
    phasors = comps.amplitude * np.exp(1j * phase)
    for col, dof in ((COL["f_exc_heave"], 0), (COL["f_exc_pitch"], 1)):
        direct = r * np.real(phasors @ exc[:, dof])
        err = np.max(np.abs(table.columns[:, col] - direct)) / np.max(np.abs(direct))
        assert err < 1e-9


def test_block_basis_reproduces_the_rotations():
    """The factors of a block give e^{iθl} within the stated tolerance: a wide band (as many terms
    as the remainder bound asks), one frequency and a repeated one (a band of zero width: one term)."""
    from ses_sim.waves.table import _BLOCK, BASIS_TOLERANCE, _block_basis

    for theta, most in ((np.linspace(0.001, 0.15, 300), 50), (np.array([0.07]), 1), (np.array([0.02, 0.02]), 1)):
        basis, q_re, q_im = _block_basis(theta)
        rank = q_re.shape[0]
        assert basis.shape == (_BLOCK, 2 * rank) and rank <= most
        p = basis[:, :rank] - 1j * basis[:, rank:]
        exact = np.exp(1j * np.outer(np.arange(_BLOCK), theta))
        assert np.max(np.abs(p @ (q_re + 1j * q_im) - exact)) < BASIS_TOLERANCE


@pytest.mark.parametrize("first_block", [1, 4200])
def test_table_rows_are_their_blocks_exact_rotations(first_block):
    """Early and three hours into a run, every row of a chunk against its block's first-row
    phasors rotated exactly: within BASIS_TOLERANCE of each column's sum of |a_j C_mj|, beyond
    the rounding of the phases ω_e t + ε themselves (eps ω_e t rad, 2e-10 at 3 hours), which
    both sides share up to how they round."""
    from ses_sim.waves.table import _BLOCK, BASIS_TOLERANCE

    comps = _sea()
    exc = _excitation(comps)
    first = first_block * waves.CHUNK_STEP_MULTIPLE  # t = 2.56 s and 10752 s at dt = 0.01 s
    table = waves.wave_table(comps, 12.0, 0.01, 3 * waves.CHUNK_STEP_MULTIPLE + 7, TERMS, exc, 0.0,
                             first_step=first)
    coef = waves.column_coefficients(comps, TERMS, exc)[: len(TERMS)]
    omega_e, h = waves.encounter_frequency(comps, 12.0), 0.005
    rows = np.arange(table.time.size)
    start = rows // _BLOCK * _BLOCK
    anchor = comps.amplitude * np.exp(1j * (omega_e * ((2 * first + start) * h)[:, None] + comps.phase))
    exact = ((anchor * np.exp(1j * omega_e * ((rows - start) * h)[:, None])) @ coef.T).real
    scale = np.abs(comps.amplitude * coef).sum(axis=1)
    err = np.max(np.abs(table.columns[:, : len(TERMS)] - exact), axis=0) / scale
    phase_rounding = np.finfo(float).eps * omega_e.max() * table.time[-1]
    assert np.all(err < BASIS_TOLERANCE + phase_rounding), err


def test_wave_table_does_not_depend_on_the_blas_threads():
    """The same numbers with one BLAS thread and with two: a run repeats bit for bit in any process
    (a study's backends, ``--from``); factors made through LAPACK's QR or SVD would not."""
    probe = ("import hashlib, sys; sys.path.insert(0, 'tests'); import test_waves as t; from ses_sim import waves; "
             "c = t._sea(); print(hashlib.sha1(waves.wave_table(c, 12.0, 0.01, 600, t.TERMS, t._excitation(c), "
             "3.0).columns.tobytes()).hexdigest())")
    digests = set()
    for threads in ("1", "2"):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads, "MKL_NUM_THREADS": threads}
        done = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=300,
                              cwd=Path(__file__).parents[1])
        assert done.returncode == 0, done.stderr
        digests.add(done.stdout.strip())
    assert len(digests) == 1


def test_cushion_integral_vs_quadrature():
    comps = _sea()
    speed = 15.0
    table = waves.wave_table(comps, speed, 0.05, 400, TERMS, None, 5.0)
    x_aft, x_fwd, beam = CUSHION
    nodes, weights = np.polynomial.legendre.leggauss(200)
    x = 0.5 * (x_fwd - x_aft) * nodes + 0.5 * (x_fwd + x_aft)
    rows = np.arange(0, 801, 37)
    zeta = waves.elevation(comps, x[None, :], table.time[rows, None], speed, 5.0)
    quad = beam * 0.5 * (x_fwd - x_aft) * zeta @ weights
    got = table.columns[rows, COL["cushion_integral"]]
    assert np.max(np.abs(got - quad)) < 1e-9 * np.max(np.abs(quad))


def test_cushion_integral_long_wave_limit():
    """k → 0: the water under the cushion heaves as a whole, ∬ζ dS = B L ζ."""
    comps = waves.WaveComponents(omega=np.array([0.8]), amplitude=np.array([0.4]),
                                 phase=np.array([1.0]), wavenumber=np.array([0.0]))
    table = waves.wave_table(comps, 5.0, 0.1, 100, TERMS, None, 0.0)
    x_aft, x_fwd, beam = CUSHION
    np.testing.assert_allclose(table.columns[:, COL["cushion_integral"]],
                               beam * (x_fwd - x_aft) * table.columns[:, COL["zeta_cg"]],
                               rtol=1e-12, atol=1e-12)


def test_ramp():
    comps = waves.regular(1.0, 10.0)
    ramp_s = 5.0
    table = waves.wave_table(comps, 0.0, 0.01, 1000, TERMS, np.array([[1e5 + 0j, 2e5 + 0j]]), ramp_s)
    assert np.all(table.columns[0] == 0.0)
    r, rdot = waves.ramp(table.time, ramp_s)
    assert r[0] == 0.0 and r[-1] == 1.0 and rdot[-1] == 0.0
    assert waves.ramp(2.5, ramp_s)[1] == pytest.approx(math.pi / 10.0)
    # after the ramp the table equals the un-ramped direct sum
    after = table.time > ramp_s
    np.testing.assert_allclose(table.columns[after, COL["zeta_cg"]],
                               waves.elevation(comps, 0.0, table.time[after], 0.0), atol=1e-12)


def test_chunked_table_is_the_whole_table_bit_for_bit():
    """A run makes its table chunk by chunk; the chunks must hold exactly the whole table's numbers."""
    comps = _sea()
    exc = _excitation(comps)
    step = waves.CHUNK_STEP_MULTIPLE
    n_steps = 7 * step + 13  # a last chunk that is not whole
    whole = waves.wave_table(comps, 12.0, 0.01, n_steps, TERMS, exc, 9.0)  # the ramp spans chunks
    rows = []
    for first in range(0, n_steps, 2 * step):
        n = min(2 * step, n_steps - first)
        chunk = waves.wave_table(comps, 12.0, 0.01, n, TERMS, exc, 9.0, first_step=first)
        assert np.array_equal(chunk.time, whole.time[2 * first : 2 * (first + n) + 1])
        rows.append(chunk.columns if first + n == n_steps else chunk.columns[:-1])
    assert np.array_equal(np.concatenate(rows), whole.columns)
    with pytest.raises(ValueError, match="multiple"):
        waves.wave_table(comps, 12.0, 0.01, 10, TERMS, exc, 9.0, first_step=step + 1)


@pytest.mark.parametrize("radiation", ["state-space", "convolution"])
def test_run_record_does_not_depend_on_the_chunk_length(radiation):
    """Nor on the velocity history sliding under the 20 s kernel window (the convolution, chunks of 1 s)."""
    from ses_sim.config import load_vessel, with_value
    from ses_sim.run import RunOptions, irregular_head_sea, simulate

    vessel = with_value(load_vessel("ses35"), "hydro.radiation", radiation, "test")
    sea = irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=2, options=RunOptions(duration_s=30.0))
    # a 19.1 s kernel (3820 steps) logged every 8th step (25 Hz at 5 ms): the window's slide is rounded
    # down to a log step
    vessel = with_value(vessel, "hydro.kernel_duration_s", 19.1, "test")
    one = simulate(vessel, sea, RunOptions(duration_s=30.0, chunk_s=100.0, log_rate_hz=25.0, progress=False)).traces
    many = simulate(vessel, sea, RunOptions(duration_s=30.0, chunk_s=1.0, log_rate_hz=25.0, progress=False)).traces
    for name in one.data_vars:
        assert np.array_equal(one[name].values, many[name].values), name


@pytest.mark.parametrize("spectrum, tp, duration, n", [("jonswap", 8.0, 200.0, 400), ("jonswap", 8.0, 3600.0, None),
                                                       ("pm", 10.0, 10800.0, None)])
def test_the_peak_period_as_made_is_the_one_asked_for(spectrum, tp, duration, n):
    """Tp of the components (uniform grid, or one per equal-energy bin) within 3 % of the spectrum's."""
    sea = waves.irregular(spectrum, 1.0, tp, seed=2, duration_s=duration, n_components=n)
    assert waves.sea_statistics(sea)["tp_s"] == pytest.approx(tp, rel=0.03)
    assert waves.sea_statistics(waves.regular(1.0, 5.0))["tp_s"] == pytest.approx(5.0)
