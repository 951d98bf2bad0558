"""Bad input gets one line naming the field, the value and the fix, exit status 2, and no traceback.

Table-driven over the classes of issue 9: the vessel config (non-finite, huge,
coerced, misspelt, out-of-range values), the ``run`` options, hydro files, logs and
output paths. Each case runs the CLI's ``main`` in this process (a traceback would
raise here) and checks its stderr; the destroying commands are checked to leave their
input byte-identical.
"""

from __future__ import annotations

import hashlib
import shutil
from importlib import resources
from pathlib import Path

import pytest
import xarray as xr

from ses_sim.cli import main

SES35 = Path(str(resources.files("ses_sim.vessels") / "ses35.toml"))
HYDRO = SES35.with_name("ses35.hydro.nc")


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A folder with a copy of ses35 (TOML and hydro file), the working directory of the case."""
    shutil.copy(SES35, tmp_path / "v.toml")
    shutil.copy(HYDRO, tmp_path / HYDRO.name)
    (tmp_path / "junk.bin").write_bytes(b"\x00\x01 not what it says \xff" * 50)
    (tmp_path / "notes.txt").write_text("my notes\n")
    with xr.open_dataset(HYDRO) as ds:  # a NetCDF whose frequency coordinate has another name
        ds.rename({"omega": "frequency"}).to_netcdf(tmp_path / "renamed.nc")
    from ses_sim.hydro.dataset import read_hydro, write_hydro

    flipped = read_hydro(HYDRO)  # the same data with the sign of A∞ flipped
    flipped["added_mass_inf"] = -flipped["added_mass_inf"]
    write_hydro(flipped, tmp_path / "negative_ainf.nc")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _vessel_with(work: Path, old: str, new: str) -> str:
    text = (work / "v.toml").read_text()
    assert old in text, old
    (work / "bad.toml").write_text(text.replace(old, new, 1))
    return "bad.toml"


def _ok_log(work: Path) -> str:
    assert main(["run", "v.toml", "--duration", "1", "--quiet", "--out", "ok.mcap"]) == 0
    return "ok.mcap"


CONFIG = {  # name: (text in ses35.toml, replacement, words the message must hold)
    "mass nan": ("mass_kg = 140000.0", "mass_kg = nan", ["mass.mass_kg", "finite", "nan"]),
    "mass inf": ("mass_kg = 140000.0", "mass_kg = inf", ["mass.mass_kg", "finite"]),
    "mass string": ("mass_kg = 140000.0", 'mass_kg = "140000"', ["mass.mass_kg", "'140000'"]),
    "mass huge": ("mass_kg = 140000.0", "mass_kg = 1e300", ["mass.mass_kg", "1e+300"]),
    "mass negative": ("mass_kg = 140000.0", "mass_kg = -5.0", ["mass.mass_kg", "-5.0"]),
    "zg nan": ("zg_m = 1.8", "zg_m = nan", ["mass.zg_m", "finite"]),
    "zg huge": ("zg_m = 1.8", "zg_m = 1e300", ["mass.zg_m", "1e+300"]),
    "kyy huge": ("kyy_m = 8.75", "kyy_m = 3e237", ["mass.kyy_m"]),
    "edge nan": ("edge_height_m = 0.14\nfinger", "edge_height_m = nan\nfinger", ["bow_seal.edge_height_m", "finite"]),
    "rho water inf": ("rho_water_kg_m3 = 1025.0", "rho_water_kg_m3 = inf", ["environment.rho_water_kg_m3"]),
    "feed area inf": ("feed_hole_area_m2 = 0.49", "feed_hole_area_m2 = inf", ["stern_seal.feed_hole_area_m2"]),
    "rpm inf": ("dq_dp_m3_s_pa = -0.0143", "dq_dp_m3_s_pa = -0.0143\nrpm_ratio = inf", ["fans.0.rpm_ratio"]),
    "fan table nan": ("q0_m3_s = 150.0\np0_pa = 4903.0\ndq_dp_m3_s_pa = -0.0143",
                      "q_m3_s = [100.0, nan]\np_pa = [5000.0, 0.0]", ["fans.0.q_m3_s", "finite"]),
    "spacing huge": ("spacing_m = 8.56", "spacing_m = 2.8e16", ["hull.spacing_m", "2.8e+16"]),
    "speed huge": ("speed_kn = 50.0", "speed_kn = 500.0", ["operation.speed_kn", "500.0"]),
    "misspelt key": ("mass_kg = 140000.0", "mas_kg = 140000.0", ["mass.mass_kg", "missing", "'mas_kg'"]),
    "unknown key": ("kyy_m = 8.75", "kyy_m = 8.75\nkxx_m = 3.0", ["mass.kxx_m", "unknown key"]),
    "wrong kind": ('model = "finger"', 'model = "curtain"', ["bow_seal.model", "'curtain'"]),
    "valve off the cushion": ("x_m = 9.0", "x_m = 30.0", ["ride_control.valves.0", "x_m"]),
    "valve bias past max": ("bias_area_m2 = 0.08", "bias_area_m2 = 0.8", ["bias_area_m2", "max_area_m2"]),
    "not toml": ("[mass]", "[mass", ["not valid TOML"]),
    "wet deck under water": ("wet_deck_height_m = 1.512", "wet_deck_height_m = -0.2", ["cushion.wet_deck_height_m", "below the waterline"]),
    "seal edge below the keel": ("edge_height_m = 0.14\nfinger", "edge_height_m = -0.9\nfinger", ["bow_seal.edge_height_m", "keel"]),
    "bag smaller than what it takes": ("bag_volume_m3 = 17.0", "bag_volume_m3 = 7.0", ["stern_seal.bag_volume_m3", "8.0"]),
    "hull kind unknown": ('kind = "box"', 'kind = "catamaran"', ["hull.kind", "'catamaran'"]),
    "wigley without a beam": ('kind = "box"\nlength_m = 35.0\nbeam_m = 0.56', 'kind = "wigley"\nlength_m = 35.0',
                              ["hull", "beam_m", "wigley hull needs it"]),
    "box with a mesh file": ('kind = "box"', 'kind = "box"\nmesh_file = "hull.stl"', ["hull", "mesh_file", "not used"]),
    "mesh file missing": ('kind = "box"\nlength_m = 35.0\nbeam_m = 0.56\ndraft_m = 0.70\nx_aft_m = -17.5',
                          'kind = "mesh"\nmesh_file = "nothere.stl"', ["hull.mesh_file", "nothere.stl", "not found"]),
    "mesh file not a mesh": ('kind = "box"\nlength_m = 35.0\nbeam_m = 0.56\ndraft_m = 0.70\nx_aft_m = -17.5',
                             'kind = "mesh"\nmesh_file = "notes.txt"', ["hull.mesh_file", "notes.txt", "readable mesh"]),
    "sections ragged": ('kind = "box"\nlength_m = 35.0\nbeam_m = 0.56\ndraft_m = 0.70\nx_aft_m = -17.5',
                        'kind = "sections"\nsections = {x_m = [-17.5, 17.5], z_m = [-0.7, 1.5], '
                        'half_breadth_m = [[0.28, 0.28], [0.28]]}', ["hull.sections", "half_breadth_m", "one row per station"]),
    "sections hull inside the cushion": ('kind = "box"\nlength_m = 35.0\nbeam_m = 0.56\ndraft_m = 0.70\nx_aft_m = -17.5',
                                         'kind = "sections"\nsections = {x_m = [-17.5, 17.5], z_m = [-0.7, 1.5], '
                                         'half_breadth_m = [[0.5, 0.5], [0.5, 0.5]]}', ["cushion.beam_m", "inner sides"]),
    "hydro file missing": ('file = "ses35.hydro.nc"', 'file = "nothere.nc"', ["hydro.file", "nothere.nc", "hydro build"]),
    "hydro file corrupt": ('file = "ses35.hydro.nc"', 'file = "junk.bin"', ["hydro.file", "junk.bin", "rebuild"]),
    "hydro file with a negative added mass": ('file = "ses35.hydro.nc"', 'file = "negative_ainf.nc"', ["A∞ is not physical", "A33∞"]),
    "hydro file without omega": ('file = "ses35.hydro.nc"', 'file = "renamed.nc"', ["hydro.file", "'omega'"]),
}


@pytest.mark.parametrize("case", list(CONFIG))
def test_bad_vessel_config(case, work, capsys):
    old, new, words = CONFIG[case]
    path = _vessel_with(work, old, new)
    assert main(["run", path, "--duration", "1", "--quiet", "--out", "x.mcap"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("ses-sim: error: ") and all(w in line for w in words), line
    assert not (work / "x.mcap").exists()


CLI = {  # name: (options of `run`, words the message must hold)
    "duration inf": (["--duration", "inf"], ["--duration", "inf"]),
    "duration negative": (["--duration", "-1"], ["--duration", "-1"]),
    "duration zero": (["--duration", "0"], ["--duration"]),
    "speed nan": (["--speed-kn", "nan"], ["--speed-kn", "nan"]),
    "speed huge": (["--speed-kn", "500"], ["--speed-kn", "500"]),
    "speed negative": (["--speed-kn", "-3"], ["--speed-kn"]),
    "hs inf": (["--hs", "inf"], ["--hs"]),
    "gamma zero": (["--gamma", "0"], ["--gamma"]),
    "tp tiny": (["--tp", "0.1"], ["--tp"]),
    "seed negative": (["--seed", "-1"], ["--seed"]),
    "seed enormous": (["--seed", "1" + "0" * 400], ["--seed"]),
    "out and rerun recording the same file": (["--out", "same.rrd", "--rerun", "save"], ["--rerun save", "same.rrd"]),
    "dt tiny": (["--dt", "1e-7"], ["--dt"]),
    "dt huge": (["--dt", "5"], ["--dt"]),
    "ramp nan": (["--ramp", "nan"], ["--ramp"]),
    "ramp inf": (["--ramp", "inf"], ["--ramp"]),
    "too many steps": (["--duration", "1e6", "--dt", "1e-5"], ["steps"]),
    "log rate zero": (["--log-rate", "0"], ["--log-rate"]),
    "log rate off the steps": (["--log-rate", "33"], ["--log-rate"]),
    "regular height zero": (["--sea", "regular", "--height", "0"], ["--height"]),
    "initial heave huge": (["--initial-heave", "50"], ["--initial-heave"]),
    "initial pitch huge": (["--initial-pitch", "90"], ["--initial-pitch"]),
    "spectrum cut too low": (["--tp", "1.2"], ["keeps", "energy", "--accept-spectrum-cut"]),
    "breaking wave": (["--sea", "regular", "--height", "10", "--period", "3"], ["H/λ", "breaking", "--height"]),
    "breaking wave, shorter": (["--sea", "regular", "--height", "3", "--period", "3"], ["H/λ", "breaking"]),
    "sea the step cannot carry": (["--sea", "regular", "--height", "0.02", "--period", "0.6", "--dt", "0.05", "--log-rate", "20"], ["omega"]),
}


@pytest.mark.parametrize("case", list(CLI))
def test_bad_run_option(case, work, capsys):
    options, words = CLI[case]
    assert main(["run", "v.toml", "--quiet", "--out", "x.mcap", *options]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("ses-sim: error: ") and all(w in line for w in words), line
    assert not (work / "x.mcap").exists()


def test_a_low_cut_can_be_accepted_and_the_summary_shows_what_was_realised(work, capsys):
    assert main(["run", "v.toml", "--tp", "1.2", "--accept-spectrum-cut", "--duration", "60", "--quiet",
                 "--out", "x.mcap"]) == 0
    from ses_sim import waves

    out = capsys.readouterr().out
    line = next(l for l in out.splitlines() if "sea as made / asked" in l)
    made, asked = (float(x) for x in line.split("Hs ")[1].split(" m")[0].split(" / "))
    # by hand: the spectrum's Hs is the one asked for, and the cut keeps the share of m0
    # below the cut frequency, which the refusal reported as 9 %
    assert asked == pytest.approx(0.5, rel=1e-3)
    share = waves.energy_share_below("jonswap", 0.5, 1.2, 3.3, 4.60)
    assert made == pytest.approx(asked * share**0.5, rel=0.05) and made < 0.4 * asked
    assert "wave height 4σ at the CG" in out


def test_ride_control_on_without_valves(work, capsys):
    text = (work / "v.toml").read_text()
    start = text.index("[[ride_control.valves]]")
    (work / "novalves.toml").write_text(text[:start] + text[text.index("[operation]"):])
    assert main(["run", "novalves.toml", "--ride-control", "on", "--quiet", "--out", "x.mcap"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--ride-control on" in line and "no vent valves" in line


FILES = {  # name: (command, words)
    "vessel file missing": (["run", "nothere.toml"], ["nothere.toml"]),
    "vessel file not UTF-8": (["run", "latin1.toml"], ["latin1.toml", "UTF-8"]),
    "replay of a missing log": (["replay", "nothere.mcap", "--save", "x.rrd"], ["nothere.mcap"]),
    "replay of a file that is no log": (["replay", "notes.txt", "--save", "x.rrd"], ["notes.txt", "MCAP"]),
    "run --from a file that is no log": (["run", "--from", "notes.txt", "--out", "x.mcap"], ["notes.txt"]),
    "run --from a missing log": (["run", "--from", "nothere.mcap", "--out", "x.mcap"], ["nothere.mcap"]),
    "inspect a missing hydro file": (["hydro", "inspect", "nothere.nc"], ["nothere.nc"]),
    "inspect a hydro file without omega": (["hydro", "inspect", "renamed.nc"], ["renamed.nc", "'omega'"]),
    "inspect a file that is no NetCDF": (["hydro", "inspect", "junk.bin"], ["junk.bin"]),
    "inspect with an endless kernel": (["hydro", "inspect", "ses35.hydro.nc", "--kernel-duration", "inf"], ["--kernel-duration"]),
    "build over the shipped hydro file": (["hydro", "build", "ses35"], ["built-in", "--out"]),
    "out is the vessel file": (["run", "v.toml", "--out", "v.toml", "--duration", "1"], ["--out", "input"]),
    "out is the hydro file": (["run", "v.toml", "--out", "ses35.hydro.nc", "--duration", "1"], ["--out", "input"]),
    "out is another kind of file": (["run", "v.toml", "--out", "notes.txt", "--duration", "1"], ["--out", "not a run log"]),
    "out is a folder": (["run", "v.toml", "--out", ".", "--duration", "1"], ["--out"]),
    "out is empty": (["run", "v.toml", "--out", "", "--duration", "1"], ["--out"]),
    "out is a device": (["run", "v.toml", "--out", "/dev/full", "--duration", "1"], ["--out", "/dev/full"]),
    "out in a missing folder": (["run", "v.toml", "--out", "nodir/x.mcap", "--duration", "1"], ["--out", "nodir"]),
    "out where nothing can be written": (["run", "v.toml", "--out", "/proc/x.mcap", "--duration", "1"], ["/proc"]),
    "replay save over its log": (["replay", "LOG", "--save", "LOG"], ["--save", "input"]),
    "replay save into a missing folder": (["replay", "LOG", "--save", "nodir/x.rrd"], ["--save", "nodir"]),
    "replay save over a vessel file": (["replay", "LOG", "--save", "v.toml"], ["--save", "not a Rerun"]),
    "inspect png into a missing folder": (["hydro", "inspect", "ses35.hydro.nc", "--png", "nodir/x.png"], ["--png"]),
    "build into a missing folder": (["hydro", "build", "v.toml", "--out", "nodir/x.nc"], ["--out", "nodir"]),
}


@pytest.mark.parametrize("case", list(FILES))
def test_bad_file_or_path(case, work, capsys):
    command, words = FILES[case]
    (work / "latin1.toml").write_bytes((work / "v.toml").read_text().replace("Faltinsen", "Fältinsen").encode("latin-1"))
    if "LOG" in command:
        log = _ok_log(work)
        capsys.readouterr()
        command = [log if c == "LOG" else c for c in command]
    before = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in work.iterdir() if p.is_file()}
    assert main(command) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("ses-sim: error: ") and all(w in line for w in words), line
    # nothing the command was given, or found there, was changed
    after = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in work.iterdir() if p.is_file()}
    assert {k: v for k, v in after.items() if k in before} == before


def test_inspect_writes_its_figure_in_the_working_folder(work, capsys):
    """Not beside its input, which for a shipped file is inside the installed package."""
    package = HYDRO.parent
    listing = sorted(p.name for p in package.iterdir())
    assert main(["hydro", "inspect", str(HYDRO)]) == 0
    assert (work / "ses35.hydro.png").read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in package.iterdir()) == listing


def test_an_older_log_is_replaced_only_by_a_complete_one(work):
    from ses_sim import load_vessel, waves
    from ses_sim.run import RunOptions, simulate

    log = _ok_log(work)
    old = (work / log).read_bytes()

    def failing_viewer(time_s, rows):
        raise RuntimeError("the viewer went away")

    with pytest.raises(RuntimeError, match="viewer"):  # a run that fails half-way ...
        simulate(load_vessel("ses35"), waves.regular(0.3, 4.0), RunOptions(duration_s=30.0, progress=False),
                 log_path=work / log, on_block=failing_viewer)
    assert (work / log).read_bytes() == old  # ... leaves the older log as it was
    assert not list(work.glob("*partial*"))
    assert main(["run", "v.toml", "--duration", "2", "--quiet", "--out", log]) == 0  # a complete one replaces it
    assert (work / log).read_bytes() != old
    assert not list(work.glob("*partial*"))


def test_a_run_failing_at_a_new_path_keeps_its_log_there(work):
    """No older log: the log so far moves to the path asked for, readable, and no partial file is left."""
    import warnings

    from ses_sim import load_vessel, waves
    from ses_sim.mcap_log import read_log
    from ses_sim.run import RunOptions, simulate

    blocks = []

    def failing_viewer(time_s, rows):
        blocks.append(time_s[-1])
        if len(blocks) == 3:
            raise RuntimeError("the viewer went away")

    with pytest.raises(RuntimeError, match="viewer"):
        simulate(load_vessel("ses35"), waves.regular(0.3, 4.0), RunOptions(duration_s=300.0, progress=False),
                 log_path=work / "new.mcap", on_block=failing_viewer)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # not closed: read to its last complete chunk
        ds = read_log(work / "new.mcap")
    assert 0.0 < float(ds.time.values[-1]) <= blocks[-1] + 1e-9 and ds.heave.size == ds.time.size
    assert not list(work.glob("*partial*"))


def test_a_full_disk_is_one_line_and_keeps_the_log(tmp_path, capsys):
    """The disk fills up during a run: one line, exit 2, and the log so far stays readable."""
    import subprocess
    import warnings

    from ses_sim.mcap_log import read_log

    disk = tmp_path / "small_disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("a 2 MB tmpfs cannot be mounted here (needs root): no full disk to run onto")
    try:
        out = disk / "run.mcap"  # a 300 s log is about 10 MB
        assert main(["run", "--duration", "300", "--quiet", "--out", str(out)]) == 2
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert "No space left on device" in line and str(out) in line and "kept" in line
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # incomplete: read to its last complete chunk
            ds = read_log(out)
        assert 10.0 < float(ds.time.values[-1]) < 300.0 and ds.heave.size == ds.time.size
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)


def test_a_read_only_folder_is_refused_before_any_work(work, tmp_path, capsys):
    """A folder on a read-only file system (which root cannot write either): one line naming it, for each
    command that writes there, and nothing written."""
    import subprocess

    folder = tmp_path / "read_only"
    folder.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(folder)],
                      capture_output=True).returncode:
        pytest.skip("a read-only tmpfs cannot be mounted here (needs root)")
    try:
        log = _ok_log(work)
        capsys.readouterr()
        for command in (["run", "v.toml", "--duration", "1", "--quiet", "--out", str(folder / "x.mcap")],
                        ["replay", log, "--save", str(folder / "x.rrd")],
                        ["hydro", "inspect", HYDRO.name, "--png", str(folder / "x.png")]):
            assert main(command) == 2, command
            (line,) = capsys.readouterr().err.strip().splitlines()
            assert line.startswith("ses-sim: error: ") and str(folder) in line and "not writable" in line, line
        assert not list(folder.iterdir())
    finally:
        subprocess.run(["umount", str(folder)], capture_output=True)
