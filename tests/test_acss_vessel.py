"""The air-cushion supported barge as a vessel file: ``acss-barge`` and ``acss-barge-2``.

- the built-in files hold Pinkster et al.'s (1998) barge, and their shipped coupled data
  are what the project's own build makes of them (a fresh Capytaine solve);
- ``ses-sim run acss-barge`` in a regular wave writes an MCAP log whose record is the
  vessel file and the sea, and whose heave and pitch are the frequency-domain model's;
  ``ses-sim replay`` makes its Rerun recording; a run does not import Capytaine;
- bad input and the ship's options of the commands are refused in one line.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest

from conftest import ses_sim_cli as _cli
from ses_sim.acss import acss_model, build_acss_data, decay_fit, read_acss_data, simulate_acss, static_deflection
from ses_sim.acss_config import acss_from_toml, load_acss
from ses_sim.analysis.harmonics import harmonic_fit, whole_periods
from ses_sim.config import builtin_vessels
from ses_sim.hydro import cushion_modes as cm
from ses_sim.hydro.dataset import read_hydro
from ses_sim.mcap_log import read_log, read_metadata
from ses_sim.waves import sea_from_record


def ses_sim_cli(*args, cwd=None):
    r = _cli(*args, cwd=cwd)
    return r.returncode, r.stdout, r.stderr


@pytest.mark.parametrize("name, n_cushions", [("acss-barge", 1), ("acss-barge-2", 2)])
def test_built_in_barges_are_the_seed_model_and_their_data_the_projects_own_build(name, n_cushions, tmp_path):
    vessel = load_acss(name)
    assert vessel.structure() == cm.AcssBarge.pinkster_1998(n_cushions)
    shipped, _ = read_acss_data(vessel)
    rebuilt = read_hydro(build_acss_data(vessel, tmp_path / "rebuilt.nc", progress=False))
    for var in ("added_mass", "radiation_damping", "added_mass_inf", "excitation", "hydrostatic_stiffness",
                "air_volume_change", "mode_shape"):
        # entries that are zero by symmetry come out as BEM round-off (~1e-12), which
        # differs between CPUs: the absolute floor is relative to the variable's size
        floor = 1e-10 * float(np.max(np.abs(shipped[var].values)))
        np.testing.assert_allclose(rebuilt[var].values, shipped[var].values, rtol=1e-8, atol=floor, err_msg=var)


def test_the_ships_list_and_the_whole_list(tmp_path):
    assert "acss-barge" not in builtin_vessels() and {"acss-barge", "acss-barge-2"} <= set(builtin_vessels(None))
    code, out, err = ses_sim_cli("vessels", cwd=tmp_path)
    assert code == 0 and "acss-barge-2" in out and "ses35" in out, err


def test_run_writes_a_log_of_the_case_with_the_frequency_domain_motions(tmp_path):
    omega, height = 3.5, 0.004                     # kA 0.0025
    period = 2 * np.pi / omega
    code, out, err = ses_sim_cli("run", "acss-barge", "--sea", "regular", "--height", str(height), "--period",
                                 repr(period), "--duration", "50", "--dt", "0.01", "--out", "barge.mcap",
                                 cwd=tmp_path)
    assert code == 0, err
    assert "pitch" in out and "log written: barge.mcap" in out
    meta = read_metadata(tmp_path / "barge.mcap")
    vessel = load_acss("acss-barge")
    assert meta["vessel"]["kind"] == "acss" and meta["vessel"]["source_toml"] == vessel.source_text
    logged = acss_from_toml(meta["vessel"]["toml"])          # loads without the vessel file's folder
    assert logged.structure() == vessel.structure() and logged.hydro_path().is_absolute()
    # the same data file (the run's package may be installed elsewhere than the tests' source tree)
    assert logged.hydro_path().read_bytes() == vessel.hydro_path().read_bytes()
    assert meta["hydro"]["sha256"] == hashlib.sha256(vessel.hydro_path().read_bytes()).hexdigest()
    sea = sea_from_record(meta["sea"])
    assert sea.kind == "regular" and sea.amplitude[0] == pytest.approx(height / 2)
    assert sea.omega[0] == pytest.approx(omega)
    log = read_log(tmp_path / "barge.mcap")
    t = log.time.values
    window = whole_periods(t, omega, t[-1], 20)
    fd = cm.response(read_acss_data(vessel)[0], [omega]).rao.sel(wave_direction=cm.HEAD_SEAS).isel(omega=0)
    for channel, dof in (("heave", "Heave"), ("pitch", "Pitch")):
        first = harmonic_fit(t[window], log[channel].values[window], omega, 3).first / (height / 2)
        assert abs(first - complex(fd.sel(dof=dof))) < 0.02 * abs(complex(fd.sel(dof=dof))), channel
    # the replay takes it (its scene: tests/test_acss_replay.py; stats: tests/test_acss_analysis.py)
    code, out, err = ses_sim_cli("replay", "barge.mcap", "--save", "barge.rrd", cwd=tmp_path)
    assert code == 0 and (tmp_path / "barge.rrd").read_bytes()[:4] == b"RRF2", err
    # --from runs the same case again, bit for bit
    code, _, err = ses_sim_cli("run", "--from", "barge.mcap", "--out", "again.mcap", cwd=tmp_path)
    assert code == 0, err
    again = read_log(tmp_path / "again.mcap")
    for name in log.data_vars:
        np.testing.assert_array_equal(again[name].values, log[name].values, err_msg=name)


def _copy(tmp_path, edit):
    vessel = load_acss("acss-barge")
    text = edit(vessel.source_text.replace('file = "acss-barge.modes.nc"', f'file = "{vessel.hydro_path()}"'))
    path = tmp_path / "barge.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("args, expected", [
    (("--sea", "jonswap", "--hs", "0.01", "--tp", "0.6"), "keeps 1% of its energy"),
    (("--speed-kn", "3"), "--speed-kn: not an option"),
    (("--sea", "regular", "--period", "30"), "leave the BEM data"),
    (("--sea", "regular", "--height", "0.5", "--period", "1.0"), "breaking limit"),
    (("--duration", "nan"), "--duration"),
    (("--initial-pitch", "20"), "opens the gap under a wall of the cushion"),
    (("--sea", "regular", "--height", "0.4", "--period", "20"), "would uncover the walls' bottoms"),
    (("--dt", "0.03", "--initial-heave", "0.01"), "--dt: 0.03 s is above what RK4 carries"),
])
def test_bad_run_options_are_refused_in_one_line(args, expected, tmp_path):
    code, out, err = ses_sim_cli("run", "acss-barge", *args, "--out", "x.mcap", cwd=tmp_path)
    assert code == 2 and expected in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize("edit, expected", [
    (lambda t: t.replace("n_x = 2", "n_x = 3"), "was solved with n_x = 2"),
    (lambda t: t.replace("kg_m = 0.30", "kg_m = 0.31"), "another barge (kg_m differ)"),
    (lambda t: t.replace("kxx_m = 0.223", "kxx_m = 0.223\nkzz_m = 0.3"), "barge.kzz_m: unknown key"),
    (lambda t: t.replace("inner_level_m = 0.05", "inner_level_m = 0.2"), "inner_level_m=0.2 must be above"),
    (lambda t: t.replace("n_cushions = 1", "n_cushions = 3"), "barge.n_cushions"),
    (lambda t: t.replace("kernel_duration_s = 10.0", "kernel_duration_s = 0.1"), "hydro.kernel_duration_s"),
    (lambda t: t.replace("kernel_duration_s = 10.0", "kernel_duration_s = 2.0"), "has not decayed"),
    (lambda t: t.replace("d_omega_rad_s = 0.2", "d_omega_rad_s = 5.0"), "the kernels need at least"),
    (lambda t: t.replace("d_omega_rad_s = 0.2", "d_omega_rad_s = 0.25"), "solved at other frequencies"),
])
def test_bad_vessel_files_are_refused_in_one_line(edit, expected, tmp_path):
    path = _copy(tmp_path, edit)
    code, out, err = ses_sim_cli("run", str(path), "--sea", "calm", "--duration", "1", "--out", "x.mcap",
                                 cwd=tmp_path)
    assert code == 2 and expected in err and "Traceback" not in err, err


def test_ship_options_of_the_rao_command_are_refused_for_the_barge_in_one_line(tmp_path):
    code, _, err = ses_sim_cli("rao", "acss-barge", "--linear", "--speed-kn", "10", cwd=tmp_path)
    assert code == 2 and "--speed-kn" in err and "air-cushion supported structure" in err, err
    assert len(err.strip().splitlines()) == 1 and not list(tmp_path.iterdir())


def test_modes_switched_off_in_the_file_run_the_rigid_surface(tmp_path):
    vessel = acss_from_toml(load_acss("acss-barge").source_text.replace("enabled = true", "enabled = false"),
                            source_path=load_acss("acss-barge").source_path)
    data, _ = read_acss_data(vessel)
    assert list(data.radiating_dof.values) == ["Heave", "Roll", "Pitch"]
    assert dataclasses.asdict(cm.barge_of(data)) == dataclasses.asdict(vessel.structure())


def test_a_run_of_a_shipped_barge_does_not_import_capytaine(tmp_path):
    import subprocess
    import sys

    probe = ("import sys; from ses_sim.acss import run_acss; from ses_sim.acss_config import load_acss; "
             "from ses_sim.waves import calm; run = run_acss(load_acss('acss-barge'), calm(), 0.5, 0.01); "
             "print(run.status, 'capytaine' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0 and r.stdout.split() == ["completed", "False"], r.stderr


def test_hydro_inspect_reports_the_coupled_data(tmp_path):
    vessel = load_acss("acss-barge")
    data, _ = read_acss_data(vessel)
    r = _cli("hydro", "inspect", str(vessel.hydro_path()), "--png", "modes.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    nf = cm.natural_frequencies(data, ("Heave", "Roll", "Pitch"))
    rigid = cm.natural_frequencies(cm.without_modes(data), ("Heave",))
    heave = f"Heave {float(nf.omega_n.sel(rigid_dof='Heave')):.3f} / {float(rigid.omega_n.sel(rigid_dof='Heave')):.3f}"
    assert heave in r.stdout and "Ogilvie added-mass error" in r.stdout and "cushion_x2y1" in r.stdout, r.stdout
    assert (tmp_path / "modes.png").read_bytes()[:4] == b"\x89PNG"


def test_an_irregular_sea_is_the_spectrum_asked_for(tmp_path):
    code, out, err = ses_sim_cli("run", "acss-barge", "--sea", "jonswap", "--hs", "0.01", "--tp", "1.8",
                                 "--duration", "200", "--out", "j.mcap", cwd=tmp_path)
    assert code == 0, err
    meta = read_metadata(tmp_path / "j.mcap")
    sea = sea_from_record(meta["sea"])
    data, _ = read_acss_data(load_acss("acss-barge"))
    assert sea.kind == "jonswap" and sea.omega.max() <= float(data.omega.max())
    # the logged wave at the origin is the sea's: 4 sigma within 5 % of Hs (200 s, after the ramp)
    wave = read_log(tmp_path / "j.mcap").wave_origin.sel(time=slice(10.0, None)).values
    assert 4 * wave.std() == pytest.approx(0.01, rel=0.05)


@pytest.mark.parametrize("name, n_cushions", [("acss-barge", 1), ("acss-barge-2", 2)])
def test_the_shipped_data_give_what_the_vessel_files_say(name, n_cushions):
    """Their provenance: free decays within 4 % of Table I (the time domain, the shipped coupled data)."""
    table_i = {1: {"Heave": 5.00, "Roll": 2.96, "Pitch": 4.33}, 2: {"Heave": 5.00, "Roll": 2.97, "Pitch": 4.97}}
    vessel = load_acss(name)
    assert "within 4 %" in vessel.provenance["modes"]
    data, _ = read_acss_data(vessel)
    model = acss_model(data, 0.01, vessel.hydro.kernel_duration_s)
    for dof, state, value in (("Heave", "heave", 0.005), ("Pitch", "pitch", 0.005), ("Roll", "roll", 0.01)):
        run = simulate_acss(model, 20.0, initial=static_deflection(data, dof, value))
        omega_n, _ = decay_fit(run.traces.time.values, run.traces[state].values)
        assert omega_n == pytest.approx(table_i[n_cushions][dof], rel=0.04), (dof, omega_n)


def test_a_run_that_leaves_the_physical_range_stops_in_one_line_and_keeps_its_log(tmp_path):
    code, _, err = ses_sim_cli("run", "acss-barge", "--sea", "regular", "--height", "0.08", "--period", "1.46",
                               "--duration", "30", "--out", "r.mcap", cwd=tmp_path)
    assert code == 2 and "the pitch left the physical range" in err and len(err.strip().splitlines()) == 1, err
    log = read_log(tmp_path / "r.mcap")
    assert 0 < float(log.time[-1]) < 30 and float(np.abs(log["pitch"]).max()) > 0.1


def test_a_barge_run_failing_half_way_keeps_the_log_it_wrote(tmp_path, monkeypatch):
    """The barge's log is written as the run goes (chunk by chunk), as a ship's: a run that fails
    after two chunks leaves at the path a readable log of those chunks, and no partial file."""
    import warnings

    from ses_sim import acss
    from ses_sim.acss import run_acss
    from ses_sim.waves import regular

    written = []
    write_block = acss.AcssLogWriter.write_block

    def failing(self, time_s, rows):
        if len(written) == 2:
            raise RuntimeError("the disk went away")
        written.append(float(time_s[-1]))
        write_block(self, time_s, rows)

    monkeypatch.setattr(acss.AcssLogWriter, "write_block", failing)
    with pytest.raises(RuntimeError, match="disk"):
        run_acss(load_acss("acss-barge"), regular(0.002, 2 * np.pi / 4.3), 40.0, 0.01, log_path=tmp_path / "b.mcap")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # not closed: read to its last complete chunk
        log = read_log(tmp_path / "b.mcap")
    assert len(written) == 2 and 0.0 < float(log.time.values[-1]) <= written[-1] + 1e-9
    assert log.heave.size == log.time.size and "status" not in read_metadata(tmp_path / "b.mcap")
    assert not list(tmp_path.glob("*partial*"))


def test_an_interrupted_barge_run_closes_its_log_as_a_ship_s(tmp_path, monkeypatch):
    """Ctrl-C after two chunks: the run returns "interrupted" with its traces so far, and its log is
    closed at the path with those chunks and the status."""
    from ses_sim import acss
    from ses_sim.acss import run_acss
    from ses_sim.waves import regular

    written = []
    write_block = acss.AcssLogWriter.write_block

    def interrupted(self, time_s, rows):
        if len(written) == 2:
            raise KeyboardInterrupt
        written.append(float(time_s[-1]))
        write_block(self, time_s, rows)

    monkeypatch.setattr(acss.AcssLogWriter, "write_block", interrupted)
    run = run_acss(load_acss("acss-barge"), regular(0.002, 2 * np.pi / 4.3), 40.0, 0.01, log_path=tmp_path / "b.mcap")
    assert run.status == "interrupted" and "interrupted at t =" in run.message
    log = read_log(tmp_path / "b.mcap")                     # closed: no warning of a cut file
    assert float(log.time.values[-1]) == pytest.approx(written[-1]) and log.time.size == round(written[-1] / 0.01) + 1
    assert read_metadata(tmp_path / "b.mcap")["status"]["status"] == "interrupted"
