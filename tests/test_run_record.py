"""A run that a study can trust: the log records the case that ran, and a run returns a status.

* ``run ses35 --speed-kn 20`` logs a vessel record that says 20 kn and loads back to
  an equal ``Vessel``; the original file text is kept beside it;
* a vessel made in Python logs as loadable TOML;
* ``run --from`` repeats a logged case bit for bit, and refuses to overwrite its input;
* a run that leaves the physical range returns status diverged, the cause, and its
  traces up to the stop (the log kept and readable);
* installed, the package exposes one top-level name, and running a shipped vessel
  does not import Capytaine.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from conftest import ses35_dict
from ses_sim import waves
from ses_sim.config import load_vessel, resolved_toml, vessel_from_dict, vessel_from_toml
from ses_sim.errors import ConfigError
from conftest import ses_sim_cli
from ses_sim.mcap_log import read_log, read_metadata
from ses_sim.run import COMPLETED, DIVERGED, RunOptions, case_from_log, simulate


def _same_vessel(a, b) -> bool:
    """Equal as configured (the file they came from aside)."""
    return a.model_dump() == b.model_dump()


@pytest.fixture(scope="module")
def logged_at_20_kn(tmp_path_factory):
    path = tmp_path_factory.mktemp("record") / "run20.mcap"
    r = ses_sim_cli("run", "ses35", "--speed-kn", "20", "--sea", "regular", "--height", "0.3", "--period", "4",
                    "--duration", "12", "--ramp", "2", "--quiet", "--out", str(path))
    assert r.returncode == 0, r.stderr
    return path


def test_vessel_record_is_the_vessel_that_ran(logged_at_20_kn):
    meta = read_metadata(logged_at_20_kn)
    ran = vessel_from_toml(meta["vessel"]["toml"])
    assert ran.operation.speed_kn == 20.0
    expected = load_vessel("ses35")
    expected = expected.model_copy(update={"operation": expected.operation.model_copy(update={"speed_kn": 20.0})})
    # the record writes the hydro file as an absolute path; otherwise it is the vessel
    expected = expected.model_copy(update={"hydro": expected.hydro.model_copy(
        update={"file": str(expected.hydro_path().resolve())})})
    assert _same_vessel(ran, expected)
    # the original file text is kept for provenance: it still says 50 kn
    assert 'speed_kn = 50.0' in meta["vessel"]["source_toml"]
    assert meta["vessel"]["source_toml"] == (expected.source_path and open(expected.source_path).read())


def test_vessel_made_in_python_logs_as_loadable_toml(tmp_path):
    d = ses35_dict()
    d["mass"]["mass_kg"] = 141000.0
    d["hydro"]["file"] = str(load_vessel("ses35").hydro_path())
    vessel = vessel_from_dict(d, source="python")
    path = tmp_path / "python.mcap"
    result = simulate(vessel, waves.calm(), RunOptions(duration_s=2.0, progress=False), log_path=path)
    assert result.status == COMPLETED
    record = read_metadata(path)["vessel"]
    assert record["source_toml"] == ""  # no file behind it
    loaded = vessel_from_toml(record["toml"])
    assert loaded.mass.mass_kg == 141000.0 and _same_vessel(loaded, vessel)
    assert vessel_from_toml(resolved_toml(loaded)) == loaded  # the record is a fixed point


def test_run_from_a_log_repeats_it_bit_for_bit(logged_at_20_kn, tmp_path):
    again = tmp_path / "again.mcap"
    r = ses_sim_cli("run", "--from", str(logged_at_20_kn), "--quiet", "--out", str(again))
    assert r.returncode == 0, r.stderr
    a, b = read_log(logged_at_20_kn), read_log(again)
    channels = [v for v in a.data_vars if not v.startswith("diag_")]  # wall times differ
    assert len(channels) > 40
    for name in channels:
        assert np.array_equal(a[name].values, b[name].values), name
    vessel, sea, options = case_from_log(logged_at_20_kn)
    assert vessel.operation.speed_kn == 20.0 and sea.kind == "regular" and options.duration_s == 12.0
    before = logged_at_20_kn.read_bytes()
    r = ses_sim_cli("run", "--from", str(logged_at_20_kn), "--quiet", "--out", str(logged_at_20_kn))
    assert r.returncode == 2 and "--out" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert logged_at_20_kn.read_bytes() == before


def test_divergence_returns_status_message_and_traces(tmp_path):
    """A wave too big for the craft drives it out of its range: the run returns, it does not raise."""
    path = tmp_path / "diverged.mcap"
    options = RunOptions(duration_s=60.0, ramp_s=5.0, progress=False)
    sea = waves.regular(2.5, 6.0)
    result = simulate(load_vessel("ses35"), sea, options, log_path=path)
    assert result.status == DIVERGED and not result.success
    t_stop = result.time_s
    assert 0.0 < t_stop < options.duration_s
    cause = result.message.split(": ", 1)[1]
    assert result.message.startswith(f"run stopped at t = {t_stop:.3f} s: ") and "log kept" in result.message
    assert any(cause.startswith(m) for m in result.equilibrium.model.layout.status_messages().values())
    tr = result.traces  # traces up to the stop, finite, and the same as the log kept
    assert t_stop - 1.0 / options.log_rate_hz <= tr.time.values[-1] <= t_stop
    assert np.all(np.isfinite(tr.heave.values)) and np.ptp(tr.heave.values) > 0.1
    np.testing.assert_array_equal(read_log(path).heave.values, tr.heave.values)
    # the CLI says the same in one line, exit 2
    out = tmp_path / "cli.mcap"
    r = ses_sim_cli("run", "--sea", "regular", "--height", "2.5", "--period", "6", "--ramp", "5",
                    "--duration", "60", "--quiet", "--out", str(out))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [f"ses-sim: error: {result.message.replace(str(path), str(out))}"]


def test_statically_unstable_craft_is_refused_with_its_stiffness(tmp_path):
    """ses35 with its CG 20 m up: gravity's −m g z_G outweighs the waterplane and the cushion."""
    v = load_vessel("ses35")
    unstable = v.model_copy(update={"mass": v.mass.model_copy(update={"zg_m": 20.0})})
    with pytest.raises(ConfigError, match=r"statically unstable in pitch .*-m g z_G = -2\.75e\+07 N m"):
        simulate(unstable, waves.calm(), RunOptions(duration_s=1.0, progress=False))
    # by hand: the waterplane of the two box hulls, ρ g 2B L³/12 = 4.0e7 N m/rad, outweighs
    # gravity's 2.75e7 N m: at rest in the water the same craft is stable and runs; at
    # 50 kn the Munk moment of the hulls (C∞,55 = −U² A33(0)) tips it over
    h, env = v.hull, v.environment
    waterplane = env.rho_water_kg_m3 * env.g_m_s2 * 2 * h.beam_m * h.length_m ** 3 / 12
    assert waterplane > v.mass.mass_kg * env.g_m_s2 * 20.0
    at_rest = unstable.model_copy(update={"operation": unstable.operation.model_copy(update={"speed_kn": 0.0})})
    assert simulate(at_rest, waves.calm(), RunOptions(duration_s=1.0, progress=False)).status == "completed"


def test_one_top_level_name_and_no_capytaine_for_a_shipped_run(tmp_path):
    probe = (
        "import importlib, sys\n"
        "for name in ('hydro', 'seals'):\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except ModuleNotFoundError:\n"
        "        pass\n"
        "    else:\n"
        "        raise SystemExit(f'{name} is importable as a top-level name')\n"
        "import ses_sim.hydro.dataset, ses_sim.seals.finger\n"
        "from ses_sim import load_vessel, simulate, RunOptions, waves\n"
        "r = simulate(load_vessel('ses35'), waves.regular(0.3, 4.0), RunOptions(duration_s=2.0, progress=False))\n"
        "assert r.status == 'completed', r.message\n"
        "print('capytaine' in sys.modules)\n"
    )
    # from another folder, so that only what is installed is importable
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


def test_hydro_build_without_capytaine_says_how_to_install_it(tmp_path):
    blocked = ("import sys; sys.modules['capytaine'] = None\n"  # as if it were not installed
               "from ses_sim.cli import main\n"
               f"sys.exit(main(['hydro', 'build', 'ses35', '--out', {str(tmp_path / 'x.nc')!r}]))")
    r = subprocess.run([sys.executable, "-c", blocked], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    (line,) = r.stderr.strip().splitlines()
    assert 'pip install "ses-sim[bem]"' in line
    assert not (tmp_path / "x.nc").exists()
