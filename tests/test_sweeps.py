"""Sensitivity studies: indices through the pipeline, resume after a kill, determinism across
backends, failing cases, and bad study files."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ses_sim.sweeps.report import indices
from ses_sim.sweeps.runner import read_store, run_study
from ses_sim.sweeps.study import Design, Output, Parameter, Study, load_study, study_cases

#: Ishigami function (a = 7, b = 0.1) on [-π, π]³: analytic first-order and total Sobol'
#: indices (Ishigami & Homma 1990; Saltelli et al. 2008, Global Sensitivity Analysis)
ISHIGAMI_S1 = (0.3139, 0.4424, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437)


def ishigami(study, case, log_dir=None):
    x1, x2, x3 = (v for _, v in case.values)
    return {"status": "completed", "message": "", "y": math.sin(x1) + 7.0 * math.sin(x2) ** 2
            + 0.1 * x3**4 * math.sin(x1)}


def _ishigami_study(n: int) -> Study:
    bounds = [-math.pi, math.pi]
    return Study(name="ishigami", parameters=[Parameter(path=f"x{i}", range=bounds) for i in (1, 2, 3)],
                 outputs=[Output(name="y", statistic="mean", channel="y")],
                 design=Design(method="sobol", n=n, seed=3))


def test_sobol_indices_of_the_ishigami_function_through_the_study_pipeline(tmp_path):
    study = _ishigami_study(1024)
    table = run_study(study, tmp_path / "store", workers=1, progress=False, model=ishigami)
    assert len(table) == 1024 * 5 and (table.status == "completed").all()
    r = indices(study, table)["y"]
    # tolerance 0.03 at N = 1024 (5120 runs); the reported 95 % intervals hold the true values
    assert np.allclose(r["S1"], ISHIGAMI_S1, atol=0.03), r["S1"]
    assert np.allclose(r["ST"], ISHIGAMI_ST, atol=0.03), r["ST"]
    assert np.all(np.abs(np.array(r["S1"]) - ISHIGAMI_S1) <= np.array(r["S1_conf"]))
    assert np.all(np.abs(np.array(r["ST"]) - ISHIGAMI_ST) <= np.array(r["ST_conf"]))


def _study_file(tmp_path: Path, body: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(body)
    return path


SMALL_STUDY = """
name = "small"
vessel = "ses35"
[overrides]
"hydro.draft_tolerance_m" = 0.05
[sea]
kind = "jonswap"
hs_m = 0.4
[run]
duration_s = 20.0
log_rate_hz = 20.0
ramp_s = 5.0
analyse_after_s = 8.0
[design]
method = "grid"
[[parameters]]
path = "stern_seal.c_d"
levels = [0.8, 0.9, 1.0]
[[parameters]]
path = "sea.hs_m"
levels = [0.3, 0.4, 0.5, 0.6]
[[outputs]]
name = "rms_acc_cg"
statistic = "rms"
channel = "acc_cg"
[[outputs]]
name = "wk_bow"
statistic = "iso_wk_rms"
channel = "acc_at_12.0"
[[outputs]]
name = "status"
statistic = "status"
"""


def _cli(*args, cwd, **kw):
    return subprocess.Popen([sys.executable, "-m", "ses_sim", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def _columns(table):
    return table[["key", "index", "stern_seal.c_d", "sea.hs_m", "rms_acc_cg", "wk_bow", "status"]]


def test_a_killed_study_resumes_without_recomputing_and_ends_as_an_uninterrupted_one(tmp_path):
    study_file = _study_file(tmp_path, SMALL_STUDY)
    store = tmp_path / "store"
    proc = _cli("sweep", str(study_file), "--store", str(store), "--workers", "1", "--quiet", cwd=tmp_path,
                start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and len(list((store / "cases").glob("*.parquet"))) < 3:
        time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGKILL)  # the driver dies without a chance to clean up
    proc.wait()
    kept = {f.name: f.stat().st_mtime_ns for f in (store / "cases").glob("*.parquet")}
    assert 3 <= len(kept) < 12
    resumed = _cli("sweep", str(study_file), "--store", str(store), "--resume", "--workers", "2", "--quiet",
                   cwd=tmp_path)
    out, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    # nothing that finished ran again: its row file is the one written before the kill
    assert all((store / "cases" / name).stat().st_mtime_ns == mtime for name, mtime in kept.items())
    table = read_store(store)
    assert len(table) == 12 and (table.status == "completed").all()
    clean = run_study(load_study(study_file), tmp_path / "clean", workers=1, progress=False)
    assert _columns(table).equals(_columns(clean))
    assert (store / "report.md").read_text().count("rms_acc_cg") >= 1


def test_the_same_study_gives_the_same_table_on_every_backend(tmp_path):
    study = load_study(_study_file(tmp_path, SMALL_STUDY))
    one = run_study(study, tmp_path / "one", workers=1, progress=False)
    two = run_study(study, tmp_path / "two", workers=2, progress=False)
    dask = run_study(study, tmp_path / "dask", workers=2, scheduler="local", progress=False)
    assert _columns(one).equals(_columns(two)) and _columns(one).equals(_columns(dask))
    # the keys are those of the resolved cases: a case differing in one value is another case
    assert one.key.is_unique and len(one) == 12
    assert set(one.key) == {c.key for c in study_cases(study)}


def test_a_failing_case_is_recorded_with_its_error_and_the_study_completes(tmp_path):
    body = SMALL_STUDY.replace('path = "stern_seal.c_d"\nlevels = [0.8, 0.9, 1.0]',
                               'path = "mass.zg_m"\nlevels = [1.8, 20.0]')
    table = run_study(load_study(_study_file(tmp_path, body)), tmp_path / "store", workers=2, progress=False)
    assert len(table) == 8
    bad = table[table["mass.zg_m"] == 20.0]
    assert (bad.status == "failed").all() and bad.message.str.contains("statically unstable in pitch").all()
    assert bad.rms_acc_cg.isna().all() and (table[table["mass.zg_m"] == 1.8].status == "completed").all()
    r = indices(load_study(_study_file(tmp_path, body)), table)
    assert r["rms_acc_cg"] == {"failed": 4}


@pytest.mark.parametrize("change, needle", [
    (('path = "stern_seal.c_d"', 'path = "stern_seal.c_dd"'), "stern_seal.c_dd is not a value of the vessel config"),
    (("levels = [0.8, 0.9, 1.0]", "levels = [0.8, 5.0]"), "stern_seal.c_d = 5.0"),
    (('channel = "acc_cg"', 'channel = "acc_cgg"'), "'acc_cgg' is not a channel"),
    (('statistic = "rms"', 'statistic = "rmss"'), "outputs.0.statistic"),
    (('path = "sea.hs_m"', 'path = "sea.hss"'), "sea.hss is not a sea setting"),
])
def test_bad_study_files_are_refused_in_one_line(tmp_path, change, needle):
    path = _study_file(tmp_path, SMALL_STUDY.replace(*change))
    proc = _cli("sweep", str(path), "--store", str(tmp_path / "x"), cwd=tmp_path)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and needle in err, err
    assert not (tmp_path / "x").exists()


def test_built_in_studies_load_and_the_demo_is_small():
    from ses_sim.sweeps.study import builtin_studies, design_matrix

    names = builtin_studies()
    assert "demo" in names
    for name in names:
        load_study(name)  # each is checked like a user's file
    demo = load_study("demo")
    assert len(design_matrix(demo)) <= 20 and demo.run.duration_s <= 30.0


def dies_once(study, case, log_dir=None):
    """An analytic case whose worker is killed the first time case 5 runs (a marker file says so)."""
    marker = Path(os.environ["SES_SIM_TEST_MARKER"])
    if case.index == 5 and not marker.exists():
        marker.write_text("killed")
        os.kill(os.getpid(), signal.SIGKILL)
    return ishigami(study, case)


def test_a_killed_worker_stops_the_study_and_resume_finishes_it(tmp_path, monkeypatch):
    from concurrent.futures.process import BrokenProcessPool

    monkeypatch.setenv("SES_SIM_TEST_MARKER", str(tmp_path / "marker"))
    study = _ishigami_study(8)  # 40 cases
    with pytest.raises(BrokenProcessPool):
        run_study(study, tmp_path / "store", workers=2, progress=False, model=dies_once)
    stored = read_store(tmp_path / "store")
    assert 0 < len(stored) < 40 and 5 not in set(stored["index"])
    table = run_study(study, tmp_path / "store", workers=2, progress=False, model=dies_once, resume=True)
    assert len(table) == 40 and list(table["index"]) == list(range(40))
    clean = run_study(study, tmp_path / "clean", workers=1, progress=False, model=ishigami)
    assert np.array_equal(table.y.values, clean.y.values)


def test_ctrl_c_keeps_the_finished_cases_and_says_how_to_resume(tmp_path):
    study_file = _study_file(tmp_path, SMALL_STUDY)
    store = tmp_path / "store"
    proc = _cli("sweep", str(study_file), "--store", str(store), "--workers", "2", "--quiet", cwd=tmp_path,
                start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and len(list((store / "cases").glob("*.parquet"))) < 2:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the driver and its workers
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "--resume" in err and "Traceback" not in err, err
    kept = len(list((store / "cases").glob("*.parquet")))
    assert kept >= 2
    resumed = _cli("sweep", str(study_file), "--store", str(store), "--resume", "--quiet", cwd=tmp_path)
    out, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert len(read_store(store)) == 12


def test_a_case_key_is_the_same_from_a_source_tree_and_from_an_installed_package(tmp_path):
    """Installed, ``hydro`` and ``seals`` sit inside ``ses_sim`` and the hydro file elsewhere: same keys."""
    import shutil

    from ses_sim.sweeps.study import code_version

    repo = Path(__file__).resolve().parents[1]
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(repo / "ses_sim", tmp_path / "ses_sim", ignore=ignore)
    for sub in ("hydro", "seals"):
        shutil.copytree(repo / sub, tmp_path / "ses_sim" / sub, ignore=ignore)
    study_file = _study_file(tmp_path, SMALL_STUDY)
    probe = ("import ses_sim, sys; from ses_sim.sweeps.study import code_version, load_study, study_cases; "
             f"print(ses_sim.__file__, code_version(), study_cases(load_study({str(study_file)!r}))[0].key)")
    r = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert r.returncode == 0, r.stderr
    where, version, key = r.stdout.split()
    assert Path(where).resolve().is_relative_to(tmp_path.resolve())
    assert version == code_version()
    # the case's key too: its hydro file lies elsewhere, with the same content
    assert key == study_cases(load_study(study_file))[0].key


def test_fractional_factorial_reports_the_real_factors_and_the_dummies(tmp_path):
    # 3 factors: SALib pads the 2-level design to 4 columns; the dummy's effect is the noise level
    study = Study(name="ff", parameters=[Parameter(path=f"x{i}", range=[-math.pi, math.pi]) for i in (1, 2, 3)],
                  outputs=[Output(name="y", statistic="mean", channel="y")], design=Design(method="ff", seed=1))
    table = run_study(study, tmp_path / "store", workers=1, progress=False, model=ishigami)
    from ses_sim.sweeps.report import markdown_report, plot_indices

    r = indices(study, table)["y"]
    assert len(r["ME"]) == 3 and len(r["dummy_ME"]) == 1
    # at x = ±π, sin x = 0 and sin² x = 0: the Ishigami function is flat over this design
    assert np.allclose(r["ME"], 0.0, atol=1e-12)
    assert plot_indices(study, {"y": r}, tmp_path / "ff.png").read_bytes()[:4] == b"\x89PNG"
    assert "Dummy factors" in markdown_report(study, table, {"y": r}, None)


@pytest.mark.parametrize("change, needle", [
    (('name = "rms_acc_cg"', 'name = "key"'), "the name is a column of the table"),
    (('channel = "acc_at_12.0"', 'channel = "acc_at_bow"'), "acc_at_<x> takes a station"),
    (("log_rate_hz = 20.0", "log_rate_hz = 30.0"), "whole number of steps"),
])
def test_study_files_that_would_fail_every_case_are_refused_at_once(tmp_path, change, needle):
    from ses_sim.errors import ConfigError

    with pytest.raises(ConfigError, match=needle):
        load_study(_study_file(tmp_path, SMALL_STUDY.replace(*change)))


def _square(x):
    return x * x


def test_cases_of_one_key_run_together_and_every_result_comes_back_in_its_place():
    from ses_sim.cases import _tasks, run_cases

    # up to 2 a task, of one key, in order: a task fills until it is full, then the key opens another
    assert _tasks(range(7), list("aabacbb"), lambda c: c, 2) == [[0, 1], [2, 5], [3], [4], [6]]
    assert _tasks(range(3), list("aaa"), None, 4) == [[0], [1], [2]]
    cases = list(range(40))
    for workers in (1, 2):
        assert run_cases(_square, cases, workers=workers, progress=False, affinity=lambda c: c % 3) == [
            c * c for c in cases]


def test_a_run_whose_wave_table_comes_from_the_cache_is_the_same_to_the_last_bit(monkeypatch):
    """Cases that share a sea (and the craft's wave terms) share its wave table, made once in a worker."""
    from ses_sim import run as run_module
    from ses_sim.config import load_vessel, with_value
    from ses_sim.run import RunOptions, head_sea, simulate

    vessel = with_value(load_vessel("ses35"), "hydro.draft_tolerance_m", 0.05, "test")
    other = with_value(vessel, "stern_seal.c_d", 0.8, "test")
    options = RunOptions(duration_s=20.0, log_rate_hz=20.0, ramp_s=5.0, progress=False)
    sea = head_sea(vessel, "jonswap", options, hs_m=0.4, seed=3)
    run_module._TABLES.clear()
    simulate(other, sea, options)  # makes the table: another craft, the same sea and wave terms
    kept = dict(run_module._TABLES)
    assert kept
    cached = simulate(vessel, sea, options)
    assert all(run_module._TABLES[k] is kept[k] for k in kept)  # read, not made again
    monkeypatch.setattr(run_module, "TABLE_CACHE_BYTES", 0)  # nothing kept: the table made afresh
    fresh = simulate(vessel, sea, options)
    assert cached.status == fresh.status == "completed"
    assert np.array_equal(cached.traces.to_array().values, fresh.traces.to_array().values)
