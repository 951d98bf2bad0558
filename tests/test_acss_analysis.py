"""Analysis of the air-cushion supported barge: ``ses-sim rao`` and ``ses-sim stats`` of ``acss-barge``.

- the time-domain RAO set (regular head waves, whole periods fitted) at small amplitude
  agrees with the linear frequency-domain model of the same barge;
- ``rao --linear`` writes the linear model as Capytaine stores complex values, its table
  and its figure, and refuses frequencies outside the coupled data;
- the response spectra of a small irregular sea match the linear model's |RAO|² S within
  the Welch confidence band, and ``stats`` of a barge's log reports them with the ISO
  2631 values at its bow, middle and stern.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from conftest import assert_within_welch_band, ses_sim_cli
from ses_sim import waves
from ses_sim.acss import acss_linear_rao, cached_acss_model, read_acss_data, run_acss
from ses_sim.acss_config import load_acss
from ses_sim.analysis import statistics as st
from ses_sim.analysis.rao import RaoOptions, default_frequencies, rao_set
from ses_sim.hydro.complex_values import merge_complex


@pytest.fixture(scope="module")
def barge():
    vessel = load_acss("acss-barge")
    data, sha256 = read_acss_data(vessel)
    return vessel, cached_acss_model(vessel, data, sha256, RaoOptions().dt_s)


def test_time_domain_raos_of_the_barge_agree_with_its_linear_model(barge):
    """kA 0.002 (a few mm), below, at and above the pitch and heave resonances (4.3, 5.0 rad/s):
    heave and pitch within 4 % of each channel's peak, cushion pressure within 7 %, the bounds of
    the barge's time loop against its frequency-domain model (test_acss_time_domain.py: the
    kernels' added-mass error shows most in the pressure)."""
    vessel, model = barge
    omega = default_frequencies(vessel, 30)
    lin = merge_complex(acss_linear_rao(model, omega))
    pick = [8, 14, 20]
    td = merge_complex(rao_set(vessel, omega[pick], [0.002], RaoOptions(settle_s=20.0), workers=2, progress=False))
    assert (td.status == "completed").all() and td.settled.all()
    assert np.allclose(td.closed_share_cushion, 1.0)  # the walls stay in the water: no leakage
    for name in ("heave", "pitch", "p_cushion"):
        a, b = lin[name].values, td[name].values[:, 0]
        error = np.abs(b - a[pick]) / np.abs(a).max()
        print(f"{name}: |time domain - linear| / peak at {np.round(omega[pick], 2)} rad/s: {np.round(error, 3)}")
        assert error.max() < (0.07 if name == "p_cushion" else 0.04), name


def test_rao_linear_command_writes_the_barges_linear_model(barge, tmp_path):
    vessel, model = barge
    r = ses_sim_cli("rao", "acss-barge", "--linear", "--n-omega", "12", "--out", "b", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    written = xr.load_dataset(tmp_path / "b_linear.nc")
    assert written.heave.dims == ("complex", "omega")
    expected = acss_linear_rao(model, default_frequencies(vessel, 12))
    assert np.array_equal(written.omega.values, expected.omega.values)
    for name in ("heave", "pitch", "p_cushion"):
        assert np.array_equal(written[name].values, expected[name].values), name
    table = (tmp_path / "b_linear.csv").read_text().splitlines()
    assert len(table) == 13 and "p_cushion_abs [Pa/m]" in table[0]
    assert (tmp_path / "b_linear.png").read_bytes().startswith(b"\x89PNG")


def test_rao_of_the_barge_refuses_frequencies_outside_its_data(tmp_path):
    r = ses_sim_cli("rao", "acss-barge", "--linear", "--omega-e", "1", "20", cwd=tmp_path)
    assert r.returncode == 2 and "--omega-e" in r.stderr and "coupled data" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_irregular_response_of_the_barge_matches_its_linear_prediction_within_the_welch_band(barge):
    """JONSWAP Hs 6 mm, Tp 1.4 s (the peak at the pitch and heave resonances), 480 s at 10 ms."""
    vessel, _ = barge
    top = float(read_acss_data(vessel)[0].omega.max())
    # a fine uniform grid of components, so that the sea's response spectrum is |RAO|² S itself
    sea = waves.irregular("jonswap", 0.006, 1.4, seed=3, duration_s=480.0, n_components=2000, omega_max=top)
    run = run_acss(vessel, sea, 480.0, 0.01, ramp_s=10.0, log_rate_hz=50.0)
    assert run.status == "completed", run.message
    stats = st.statistics_of(run.traces, vessel, sea, 30.0, st.barge_stations(vessel), st.barge_channels(vessel),
                             segment_s=40.0)
    assert list(stats.channel.values) == ["wave_origin", "heave", "pitch", "p_cushion", "bow", "middle", "stern"]
    assert_within_welch_band(stats, min_significant=7, m0_rel=0.1)
    # the wave at the origin has the sea's own Hs (4σ; the sea as made, its spectrum cut at the data's top)
    made = waves.sea_statistics(sea)["hs_m"]
    assert float(stats.sel(channel="wave_origin").significant) == pytest.approx(made, rel=0.05)
    # ride quality at the stations (accelerations), not of the motions
    assert float(stats.sel(channel="bow").msdv) > 0.0 and np.isnan(float(stats.sel(channel="heave").msdv))


def test_stats_command_of_a_barge_log(tmp_path):
    r = ses_sim_cli("run", "acss-barge", "--sea", "jonswap", "--hs", "0.006", "--tp", "1.8", "--duration", "90",
                    "--dt", "0.01", "--log-rate", "50", "--out", "b.mcap", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = ses_sim_cli("stats", "b.mcap", "--station", "deck_edge=1.0", "--nc", "b_stats.nc", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ds = xr.load_dataset(tmp_path / "b_stats.nc")
    assert {"p_cushion", "bow", "middle", "stern", "deck_edge"} <= set(ds.channel.values)
    assert float(ds.sel(channel="deck_edge").iso_wk_rms) > 0.0 and "MSDV" in r.stdout
    assert (tmp_path / "b_stats.png").read_bytes().startswith(b"\x89PNG")


def test_rao_command_of_the_barge_with_its_defaults(tmp_path):
    """Its default steepnesses and frequencies keep the waves shallow against the walls: every case runs."""
    r = ses_sim_cli("rao", "acss-barge", "--n-omega", "2", "--settle", "10", "--out", "b", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "6 cases: 6 completed" in r.stdout, r.stdout
    ds = xr.load_dataset(tmp_path / "b.nc")
    assert list(ds.steepness.values) == [0.001, 0.002, 0.004]
    r = ses_sim_cli("rao", "acss-barge", "--omega-e", "0.5", "3", "--n-omega", "3", "--steepness", "0.01",
                    cwd=tmp_path)
    assert r.returncode == 2 and "--steepness" in r.stderr and "walls' bottoms" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
