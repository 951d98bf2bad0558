"""The command line: a short default run, the listing commands, and bad input."""

import subprocess
import sys
import tomllib

import pytest

from conftest import ses35_dict
from ses_sim.equilibrium import solve_equilibrium
from ses_sim.mcap_log import read_log
from ses_sim.model import assemble

REQUIRED_CHANNELS = (
    "heave pitch heave_velocity pitch_rate p_cushion p_bag wave_cg wave_bow_seal wave_stern_seal gap_bow "
    "gap_stern q_fan_cushion q_fan_bag q_leak_bow q_leak_stern q_bag_to_cushion acc_bow acc_cg acc_stern "
    "air_mass_cushion air_mass_bag"
).split()


def ses_sim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ses_sim", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def _write_toml(path, d):
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, dict):
            return "{" + ", ".join(f"{kk} = {value(vv)}" for kk, vv in v.items()) + "}"
        if isinstance(v, list):
            return "[" + ", ".join(value(vv) for vv in v) + "]"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in d.items() if not isinstance(v, (dict, list))]
    for k, v in d.items():
        if isinstance(v, dict):
            lines += [f"[{k}]"] + [f"{kk} = {value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list):
            for item in v:
                lines += [f"[[{k}]]"] + [f"{kk} = {value(vv)}" for kk, vv in item.items()]
    path.write_text("\n".join(lines) + "\n")
    tomllib.loads(path.read_text())  # the helper itself must write valid TOML
    return path


def test_short_run_writes_a_log_with_the_channels(tmp_path):
    out = tmp_path / "run.mcap"
    r = ses_sim("run", "--duration", "5", "--quiet", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "cushion pressure" in r.stdout and "vertical acc. bow" in r.stdout
    ds = read_log(out)
    for name in REQUIRED_CHANNELS:
        assert name in ds, name
        assert ds[name].attrs["units"]
    assert ds.sizes["time"] == 501
    assert "ses35" in ds.attrs["vessel"] and "versions" in ds.attrs and "sea" in ds.attrs


def test_vessels_and_show():
    r = ses_sim("vessels")
    assert r.returncode == 0 and "ses35" in r.stdout
    r = ses_sim("show", "ses35")
    assert r.returncode == 0
    assert "static equilibrium" in r.stdout and "[cushion]" in r.stdout


def _bad_case(tmp_path, edit):
    d = ses35_dict()
    d["hydro"]["file"] = str((tmp_path / ".." / "x").resolve())  # replaced below where it matters
    d["hydro"].pop("file")
    d["hydro"]["enabled"] = False
    edit(d)
    return _write_toml(tmp_path / "bad.toml", d)


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda d: d["mass"].update(mass_kg=-140000.0), "mass.mass_kg"),
        (lambda d: d["cushion"].update(x_aft_m=-20.0), "cushion.x_aft_m"),
        (lambda d: d["stern_seal"].update(bag_volum_m3=3.0), "stern_seal.bag_volum_m3"),
        (lambda d: d["hydro"].update(enabled=True, file="does_not_exist.nc"), "hydro.file"),
    ],
    ids=["negative-mass", "cushion-longer-than-hull", "unknown-key", "missing-hydro-file"],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, edit, field):
    path = _bad_case(tmp_path, edit)
    r = ses_sim("run", str(path), "--duration", "1", "--quiet", "--out", str(tmp_path / "x.mcap"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert field in lines[0] and "Traceback" not in r.stderr


def test_bad_command_line_values(tmp_path):
    r = ses_sim("run", "--dt", "-1", "--quiet", "--out", str(tmp_path / "x.mcap"))
    assert r.returncode == 2 and "--dt" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = ses_sim("run", "no_such_vessel", "--quiet")
    assert r.returncode == 2 and "no_such_vessel" in r.stderr
    r = ses_sim("run", "--quiet", "--out", str(tmp_path / "no_dir" / "x.mcap"))
    assert r.returncode == 2 and "--out" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = ses_sim("run", "--quiet", "--ramp", "-1", "--out", str(tmp_path / "x.mcap"))
    assert r.returncode == 2 and "--ramp" in r.stderr


def test_sea_too_fast_for_the_time_step_is_refused(ses35):
    from ses_sim import waves
    from ses_sim.errors import ConfigError
    from ses_sim.run import RunOptions, simulate

    # the default spectrum reaches 10 ω_p: at 50 kn those waves are met at ~200 rad/s
    sea = waves.irregular("jonswap", 0.5, 6.0, seed=1, duration_s=10, speed_m_s=ses35.speed_m_s)
    with pytest.raises(ConfigError, match="omega_max"):
        simulate(ses35, sea, RunOptions(duration_s=1.0, progress=False))


@pytest.mark.parametrize("speed_kn, dt", [(0.0, 0.005), (20.0, 0.005), (50.0, 0.002)])
def test_default_sea_fits_any_speed_and_step(ses35, speed_kn, dt):
    """The default irregular sea is cut to what the step and the BEM range carry."""
    from ses_sim.hull import load_hull_hydrodynamics
    from ses_sim.run import RunOptions, default_omega_max, irregular_head_sea

    v = ses35.model_copy(update={"operation": ses35.operation.model_copy(update={"speed_kn": speed_kn})})
    sea = irregular_head_sea(v, "jonswap", 0.5, 6.0, options=RunOptions(dt_s=dt))
    hydro = load_hull_hydrodynamics(v, solve_equilibrium(assemble(v)))
    assert sea.omega.max() <= min(float(hydro.data.omega.max()), default_omega_max(dt, v.speed_m_s)) + 1e-12
    assert sea.omega.max() > 2.5  # still covers the spectrum past 2.4 ω_p


def test_hydro_inspect_reports_and_draws(tmp_path):
    from importlib import resources

    src = resources.files("ses_sim.vessels") / "ses35.hydro.nc"
    png = tmp_path / "ses35.png"
    r = ses_sim("hydro", "inspect", str(src), "--png", str(png))
    assert r.returncode == 0, r.stderr
    assert "Heave-Heave" in r.stdout and "state-space radiation fit" in r.stdout and "passive: True" in r.stdout
    assert png.stat().st_size > 50_000


def test_hydro_inspect_bad_file_is_one_line(tmp_path):
    import numpy as np
    from importlib import resources

    from ses_sim.hydro.dataset import read_hydro, write_hydro

    ds = read_hydro(resources.files("ses_sim.vessels") / "ses35.hydro.nc")
    ds["radiation_damping"][5, 0, 0] = np.nan
    bad = tmp_path / "nan.nc"
    write_hydro(ds, bad)
    r = ses_sim("hydro", "inspect", str(bad), "--png", str(tmp_path / "x.png"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "radiation_damping" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "junk.nc").write_text("not netcdf")
    r = ses_sim("hydro", "inspect", str(tmp_path / "junk.nc"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_run_rerun_and_replay_save(tmp_path):
    from rerun.chunk import RrdReader  # noqa: F401  (rerun-sdk's own reader is what the replay tests use)

    out = tmp_path / "run.mcap"
    r = ses_sim("run", "--duration", "3", "--quiet", "--rerun", "save", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert out.with_suffix(".rrd").stat().st_size > 10_000
    rrd = tmp_path / "replay.rrd"
    r = ses_sim("replay", str(out), "--save", str(rrd))
    assert r.returncode == 0, r.stderr
    v = subprocess.run(["rerun", "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120)
    assert v.returncode == 0, v.stderr
    r = ses_sim("replay", str(tmp_path / "missing.mcap"), "--save", str(rrd))
    assert r.returncode == 2 and "missing.mcap" in r.stderr


def _vessel_with_hydro_file(tmp_path, hydro_file):
    d = ses35_dict()
    d["hydro"]["file"] = str(hydro_file)
    return _write_toml(tmp_path / "v.toml", d)


def test_corrupt_hydro_file_in_the_default_sea_is_one_line(tmp_path):
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    r = ses_sim("run", str(_vessel_with_hydro_file(tmp_path, junk)), "--duration", "1", "--quiet",
                "--out", str(tmp_path / "x.mcap"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "hydro.file" in r.stderr


def test_hydro_file_without_froude_krylov_at_speed_is_one_line(tmp_path):
    from importlib import resources

    from ses_sim.hydro.dataset import read_hydro, write_hydro

    ds = read_hydro(resources.files("ses_sim.vessels") / "ses35.hydro.nc").drop_vars("froude_krylov")
    f = tmp_path / "no_fk.nc"
    write_hydro(ds, f)
    r = ses_sim("run", str(_vessel_with_hydro_file(tmp_path, f)), "--sea", "regular", "--duration", "1",
                "--quiet", "--out", str(tmp_path / "x.mcap"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "hydro.file" in r.stderr


def test_hydro_inspect_refuses_a_negative_speed(tmp_path):
    from importlib import resources

    src = resources.files("ses_sim.vessels") / "ses35.hydro.nc"
    r = ses_sim("hydro", "inspect", str(src), "--speed-kn", "-10", "--png", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "--speed-kn" in r.stderr
