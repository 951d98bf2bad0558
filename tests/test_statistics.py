"""Irregular-sea statistics: the Welch band, levels and periods, the encounter spectrum, and a run
against the linear model's |RAO|² S."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from conftest import assert_within_welch_band, ses_sim_cli
from ses_sim import waves
from ses_sim.analysis import statistics as st
from ses_sim.config import load_vessel, with_value
from ses_sim.run import RunOptions, simulate


def test_welch_band_holds_the_true_spectrum_at_its_confidence():
    rng = np.random.default_rng(7)
    fs, sigma = 20.0, 0.3
    x = rng.normal(0.0, sigma, 200_000)
    w, s, lo, hi, nu = st.welch_spectrum(x, fs, segment_s=50.0, confidence=0.95)
    true = sigma**2 / (math.pi * fs)  # one-sided white noise, per rad/s
    inside = np.mean((lo[1:-1] <= true) & (true <= hi[1:-1]))
    assert inside == pytest.approx(0.95, abs=0.02)
    # the variance is the area under the spectrum
    assert np.trapezoid(s, w) == pytest.approx(sigma**2, rel=0.01)
    # the equivalent degrees of freedom themselves (Percival & Walden: 2 for one segment, → 36K/19)
    assert st.welch_degrees_of_freedom(1) == 2.0
    assert st.welch_degrees_of_freedom(10) == pytest.approx(3600 / 189)


def test_levels_and_zero_crossing_period_of_a_sinusoid():
    t = np.arange(0.0, 600.0, 0.05)
    x = 2.0 + 0.5 * np.sin(2 * math.pi * t / 7.3 + 0.3)
    lv = st.levels(t, x)
    assert lv["tz_s"] == pytest.approx(7.3, rel=1e-4)
    assert lv["rms"] == pytest.approx(0.5 / math.sqrt(2), rel=1e-3)
    assert lv["significant"] == pytest.approx(4 * lv["rms"]) and lv["mean"] == pytest.approx(2.0, abs=1e-3)
    assert lv["max_excursion"] == pytest.approx(0.5, rel=2e-3)  # about the sample mean (82.2 periods)


def test_encounter_spectrum_keeps_the_variance():
    vessel = load_vessel("ses35")  # 50 kn: the Jacobian 1 + 2ωU/g reaches ~20 across the spectrum
    sea = waves.irregular("jonswap", 1.0, 7.0, duration_s=600.0, omega_max=3.0)
    g, u = vessel.environment.g_m_s2, vessel.speed_m_s
    we = np.linspace(1e-4, 3.0 + 9.0 * u / g * 1.01, 400_001)
    omega, density = st.wave_spectrum_at_encounter(sea, u, we, g)
    p = sea.parameters
    w = np.linspace(p["omega_min_rad_s"], p["omega_max_rad_s"], 200_001)
    m0 = np.trapezoid(waves.jonswap_spectrum(w, 1.0, 7.0, 3.3), w)
    assert np.trapezoid(density, we) == pytest.approx(m0, rel=1e-3)


def test_station_acceleration_is_heave_minus_x_pitch():
    t = np.arange(5.0)
    tr = xr.Dataset({"heave_acceleration": ("time", np.ones(5)), "pitch_acceleration": ("time", 0.1 * t)},
                    coords={"time": t})
    assert np.allclose(st.station_acceleration(tr, 10.0), 1.0 - t)  # pitch bow down lowers the bow


def test_irregular_response_matches_the_linear_prediction_within_the_welch_band():
    vessel = with_value(load_vessel("ses35"), "operation.speed_kn", 0.0, "test")
    options = RunOptions(duration_s=1800.0, log_rate_hz=20.0, progress=False)
    # a fine uniform grid of components, so that the sea's response spectrum is |RAO|² S itself
    sea = waves.irregular("jonswap", 0.1, 6.0, seed=3, duration_s=1800.0, n_components=3000, omega_max=4.7)
    result = simulate(vessel, sea, options)
    stats = st.statistics_of(result.traces, vessel, sea, after_s=60.0,
                             channels=("wave_cg", "heave", "pitch", "p_cushion", "acc_cg"), segment_s=150.0)
    assert_within_welch_band(stats, min_significant=15, m0_rel=0.06)
    # the wave at the CG has the sea's own Hs (4σ)
    assert float(stats.sel(channel="wave_cg").significant) == pytest.approx(0.1, rel=0.05)
    # ride quality is given for the accelerations only
    assert np.isfinite(float(stats.sel(channel="acc_cg").msdv)) and np.isnan(float(stats.sel(channel="heave").vdv))


def test_stats_command(tmp_path):
    def cli(*args):
        return ses_sim_cli(*args, cwd=tmp_path)

    r = cli("run", "ses35", "--duration", "200", "--log-rate", "20", "--quiet", "--out", "r.mcap")
    assert r.returncode == 0, r.stderr
    r = cli("stats", "r.mcap", "--station", "bridge=8.5", "--nc", "r_stats.nc")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "r_stats.png").read_bytes()[:4] == b"\x89PNG"
    ds = xr.load_dataset(tmp_path / "r_stats.nc")
    assert "bridge" in ds.channel.values and "acc_bow" in ds.channel.values
    bridge, cg = ds.sel(channel="bridge"), ds.sel(channel="acc_cg")
    assert 0.0 < float(bridge.iso_wk_rms) and float(bridge.vdv) > 0.0 and float(cg.msdv) > 0.0
    assert "bridge" in r.stdout and "MSDV" in r.stdout
    for bad, needle in ((["--station", "bridge"], "--station"), (["--after", "-1"], "--after"),
                        (["--png", "r.mcap"], "--png")):
        r = cli("stats", "r.mcap", *bad)
        assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, r.stderr
