"""RAO sets: the case runner, the ``ses-sim rao`` command and its outputs, and the nonlinear runs."""

from __future__ import annotations


import numpy as np
import pytest
import xarray as xr

from conftest import ses_sim_cli
from ses_sim.hydro.complex_values import merge_complex
from ses_sim.analysis.linear import linear_rao, natural_modes
from ses_sim.analysis.rao import RaoOptions, rao_set, wave_frequency_of
from ses_sim.cases import CaseFailure, run_cases
from ses_sim.config import load_vessel
from ses_sim.errors import ConfigError


def _square_or_refuse(x):
    if x < 0:
        raise ConfigError(f"case {x}: negative")
    return x * x


@pytest.mark.parametrize("workers", [1, 2])
def test_case_runner_keeps_the_order_and_reports_failures_in_place(workers):
    seen = []
    out = run_cases(_square_or_refuse, [3, -1, 2, 5], workers=workers, progress=False,
                    on_result=lambda i, r: seen.append(i))
    assert out[0] == 9 and out[2] == 4 and out[3] == 25
    assert isinstance(out[1], CaseFailure) and out[1].index == 1 and "negative" in out[1].message
    assert sorted(seen) == [0, 1, 2, 3]


def test_rao_linear_command_writes_what_the_function_gives(tmp_path):
    r = ses_sim_cli("rao", "ses35", "--linear", "--n-omega", "6", "--out", str(tmp_path / "lin"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ds = xr.load_dataset(tmp_path / "lin_linear.nc")
    assert ds.heave.dims == ("complex", "omega") and list(ds.complex.values) == ["re", "im"]
    again = merge_complex(linear_rao(load_vessel("ses35"), ds.omega.values, above_data="tail"))
    assert np.allclose(merge_complex(ds).heave.values, again.heave.values, rtol=1e-12, atol=0)
    assert (tmp_path / "lin_linear.png").read_bytes()[:4] == b"\x89PNG"
    table = (tmp_path / "lin_linear.csv").read_text().splitlines()
    assert table[0].startswith("model,") and len(table) == 1 + 6
    # the default range runs from 0.3 rad/s past the cushion resonance: the cushion pressure's
    # peak lies inside it, with the range going on beyond (to 1.5 x the resonance)
    assert ds.omega_e.values[0] == pytest.approx(0.3)
    peak = int(np.argmax(np.abs(merge_complex(ds).p_cushion.values)))
    assert 0 < peak < ds.omega.size - 1 and ds.omega_e.values[-1] > 1.3 * ds.omega_e.values[peak]
    assert ds.hull_from_bem.values[0] and not ds.hull_from_bem.values[-1]


def test_rao_command_time_domain_set(tmp_path):
    r = ses_sim_cli("rao", "ses35", "--omega-e", "1.0", "3.0", "--n-omega", "3", "--steepness", "0.002", "0.004",
             "--settle", "20", "--window-periods", "4", "--quiet", "--out", str(tmp_path / "set"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ds = merge_complex(xr.load_dataset(tmp_path / "set.nc"))
    assert ds.heave.dims == ("omega", "steepness") and ds.heave.shape == (3, 2)
    lin = merge_complex(xr.load_dataset(tmp_path / "set.nc", group="linear"))
    assert np.allclose(lin.omega.values, ds.omega.values) and lin.heave.dims == ("omega",)
    assert not (tmp_path / "set_linear.nc").exists()  # the name `rao --linear` writes is not taken
    assert (ds.status == "completed").all()
    assert np.allclose(ds.omega_e.values, [1.0, 2.0, 3.0])
    # the amplitude is kA / k of each wave
    k = ds.omega.values**2 / 9.81
    assert np.allclose(ds.amplitude.values, ds.steepness.values[None, :] / k[:, None])
    rows = (tmp_path / "set.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * 2 + 3
    assert "3 completed" not in r.stdout and "6 cases: 6 completed" in r.stdout


@pytest.mark.parametrize("args, needle", [
    (["--steepness", "0.5"], "--steepness"),
    (["--steepness", "nan"], "--steepness"),
    (["--omega-e", "3", "1"], "--omega-e"),
    (["--n-omega", "0"], "--n-omega"),
    (["--omega-e", "0.01", "4", "--linear"], "hydro data"),
])
def test_rao_command_refuses_bad_input_in_one_line(tmp_path, args, needle):
    r = ses_sim_cli("rao", "ses35", *args, "--out", str(tmp_path / "x"), cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and needle in r.stderr, r.stderr


def test_rao_command_does_not_overwrite_another_file(tmp_path):
    csv = tmp_path / "craft_rao_linear.csv"
    csv.write_text("not a table of ours\n")
    r = ses_sim_cli("rao", "ses35", "--linear", "--out", str(tmp_path / "craft_rao"), cwd=tmp_path)
    assert r.returncode == 2 and "exists and is not a table (CSV)" in r.stderr
    assert csv.read_text() == "not a table of ours\n"
    assert not (tmp_path / "craft_rao_linear.nc").exists()  # refused before any work


def test_large_waves_at_the_resonances_run_or_stop_in_the_physical_range():
    """kA 0.01 to 0.10 at 50 kn at the heave-pitch and cushion resonances (reported, not tuned).

    No case may fail or go non-finite: each completes, or stops where the model leaves its
    physical range (the wet deck in the water, a keel out of it), saying so. The mean sinkage is reported;
    at small amplitude it is second order in the wave amplitude.
    """
    vessel = load_vessel("ses35")
    g, u = vessel.environment.g_m_s2, vessel.speed_m_s
    we = np.linspace(0.5, 4.7, 85)
    lin = merge_complex(linear_rao(vessel, wave_frequency_of(we, u, g)))
    heave_pitch = float(we[np.argmax(np.abs(lin.pitch.values))])
    cushion = max(m[0].imag for m in natural_modes(vessel))
    assert 7.0 < cushion < 11.0 and 1.0 < heave_pitch < 2.5
    omega = wave_frequency_of(np.array([heave_pitch, cushion]), u, g)
    steepness = np.array([0.01, 0.02, 0.04, 0.06, 0.08, 0.10])
    ds = merge_complex(rao_set(vessel, omega, steepness, RaoOptions(settle_s=40.0), workers=2, progress=False))
    status = ds.status.values
    assert set(status.ravel()) <= {"completed", "diverged"}
    for s, m in zip(status.ravel(), ds.message.values.ravel()):
        assert s == "completed" or "wet deck entered the water" in m or "a keel left the water" in m, m
    done = status == "completed"
    assert np.all(np.isfinite(ds.heave_mean.values[done]))
    # at the cushion resonance every steepness runs, and the craft rises on its cushion
    assert done[1].all() and np.all(ds.heave_mean.values[1] > 0.0)
    print("sinkage [m] against kA", dict(zip(steepness, np.round(ds.heave_mean.values, 3).tolist())))

    small = merge_complex(rao_set(vessel, omega[1:], [0.0025, 0.005], RaoOptions(settle_s=40.0), workers=2,
                                  progress=False))
    ratio = float(small.heave_mean.values[0, 1] / small.heave_mean.values[0, 0])
    assert ratio == pytest.approx(4.0, rel=0.1)  # doubling the amplitude quadruples a second-order mean
