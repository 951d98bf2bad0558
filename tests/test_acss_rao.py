"""RAOs of the air-cushion supported barge: ``ses-sim rao acss-barge`` and its linear model.

- the time-domain RAO set (regular head waves, whole periods fitted) at small amplitude
  agrees with the linear frequency-domain model of the same barge;
- ``rao --linear`` writes the linear model as Capytaine stores complex values, its table
  and its figure, and refuses frequencies outside the coupled data.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from conftest import ses_sim_cli
from ses_sim.acss import acss_linear_rao, cached_acss_model, read_acss_data
from ses_sim.acss_config import load_acss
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
