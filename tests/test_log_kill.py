"""A run killed with SIGKILL half-way leaves a log whose finished chunks read back.

The log is written beside its path, as ``STEM.PID-N.partial.mcap``, and renamed into place
when it ends; a killed process cannot rename, so the path keeps what it held.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from ses_sim.config import load_vessel
from ses_sim.model import assemble

LAYOUT = assemble(load_vessel("ses35")).layout
from ses_sim.log_channels import HULL_POSE, hull_pose
from ses_sim.mcap_log import MAGIC, POSE_FIELDS, read_log

pytestmark = pytest.mark.skipif(os.name != "posix", reason="needs SIGKILL")

BLOCK = 100  # samples per write_block: 1 s at 100 Hz
CHUNK = 1 << 16  # bytes
# A scalars message is 31 bytes of record head, 20 of CDR head and 8 per channel, so
# an unfinished chunk holds at most this many samples.
MAX_SAMPLES_PER_CHUNK = CHUNK // (31 + 20 + 8 * LAYOUT.n_out) + 1

CHILD = textwrap.dedent(
    f"""
    import sys, time
    import numpy as np
    from ses_sim import load_vessel
    from ses_sim.log_channels import RunLogWriter, SealGeometry
    from ses_sim.model import assemble

    vessel = load_vessel("ses35")
    layout = assemble(vessel).layout
    seals = SealGeometry.from_vessel(vessel)
    # No context manager and no close: only the kill ends this run.
    w = RunLogWriter(sys.argv[1], {{"run": {{"seed": "9"}}}}, seals, layout.channels, 100.0, chunk_size={CHUNK})
    for k in range(100_000):
        rows = np.random.default_rng(k).standard_normal(({BLOCK}, layout.n_out))
        w.write_block((k * {BLOCK} + np.arange({BLOCK})) * 0.01, rows)
        w.write_diagnostics((k + 1) * {BLOCK} * 0.01, 0.01, 200, 1.0)
        print(k + 1, flush=True)
        time.sleep(0.002)
    """
)


def _expected_rows(n_blocks: int) -> np.ndarray:
    return np.concatenate(
        [np.random.default_rng(k).standard_normal((BLOCK, LAYOUT.n_out)) for k in range(n_blocks)]
    )


def test_sigkilled_run_leaves_a_readable_log(tmp_path):
    path = tmp_path / "killed.mcap"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
         os.environ.get("PYTHONPATH", "")])}
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE,
                             text=True, env=env)
    try:
        for line in child.stdout:
            announced = int(line)
            if announced >= 15:
                break
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == -signal.SIGKILL
    assert not path.exists()
    (path,) = tmp_path.glob(f"killed.{child.pid}-*.partial.mcap")
    assert not path.read_bytes().endswith(MAGIC)  # no footer: killed, not closed

    with pytest.warns(RuntimeWarning, match="incomplete"):
        ds = read_log(path, poses=True)
    n = ds.sizes["time"]
    # Everything announced is there, but for at most the unfinished chunk.
    assert announced * BLOCK - MAX_SAMPLES_PER_CHUNK <= n
    rows = _expected_rows(-(-n // BLOCK))[:n]
    names = list(LAYOUT.channel_names)
    assert np.array_equal(np.stack([ds[c].values for c in names], axis=1), rows)
    assert np.array_equal(np.rint(ds["time"].values * 100), np.arange(n))
    # The poses of the finished chunks read back too. A block's poses follow its
    # scalars, so the cut leaves no more poses than scalars.
    pose = np.stack([ds[f"{HULL_POSE}_{f}"].values for f in POSE_FIELDS], axis=1)
    m = pose.shape[0]
    assert announced * BLOCK - 2 * MAX_SAMPLES_PER_CHUNK <= m <= n
    translation, quaternion = hull_pose(rows[:m, LAYOUT.out("heave")], rows[:m, LAYOUT.out("pitch")])
    assert np.array_equal(pose, np.concatenate([translation, quaternion], axis=1))
    assert json.loads(ds.attrs["run"]) == {"seed": "9"}

    # Rerun's importer recovers the footerless file as well.
    exe = shutil.which("rerun")
    if exe is not None:
        rrd = tmp_path / "killed.rrd"
        r = subprocess.run([exe, "mcap", "convert", str(path), "-o", str(rrd), "--recover",
                            "--timeline-type", "duration"], capture_output=True, text=True,
                           env={**os.environ, "RERUN_ANALYTICS": "0"})
        assert r.returncode == 0, r.stderr
        assert rrd.stat().st_size > 0


def test_killed_ses_sim_run_keeps_its_finished_chunks(tmp_path):
    """A real `ses-sim run` SIGKILLed mid-run over an older log: the older log is as it was, and the
    partial log beside it reads back from t = 0 up to near the kill."""
    import time

    out = tmp_path / "killed.mcap"
    assert subprocess.run([sys.executable, "-m", "ses_sim", "run", "--duration", "1", "--quiet", "--out", str(out)],
                          capture_output=True).returncode == 0
    older = out.read_bytes()
    # a long record at a fine step: the kill comes after ~3 MB of a log of tens of MB
    cmd = [sys.executable, "-m", "ses_sim", "run", "--duration", "3600", "--dt", "0.0025",
           "--quiet", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    def partial():
        found = list(tmp_path.glob(f"killed.{proc.pid}-*.partial.mcap"))
        return found[0] if found else None

    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and (partial() is None or partial().stat().st_size < 3_000_000):
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    assert out.read_bytes() == older  # never half-replaced
    with pytest.warns(RuntimeWarning, match="incomplete"):
        ds = read_log(partial())
    t = ds.time.values
    assert t[0] == 0.0 and 1.0 < t[-1] < 3600.0
    assert np.all(np.abs(np.diff(t) - 0.01) < 1e-9)  # no sample lost inside what was read
    assert np.all(np.isfinite(ds.heave.values)) and "vessel" in ds.attrs
