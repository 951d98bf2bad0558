"""Memory bounded by the chunk, not the duration: a 3-hour CLI run stays under 400 MB.

The wave table is made chunk by chunk, the summary is accumulated as the run goes and
the CLI keeps no traces, so the peak resident memory of ``ses-sim run --duration
10800`` (1 080 000 logged samples of every channel) must stay under the project's
400 MB. With the whole wave table (207 MB) and the traces in memory it was 1 GB.
(``--keel-emergence report``: in this sea the linear hull model's keel leaves the water
at t = 1610 s, which would stop the run there.)
"""

from __future__ import annotations

import subprocess
import sys

PEAK_RSS_LIMIT_MB = 400.0


# A wrapper process runs the CLI as its only child and reports that child's peak
# (RUSAGE_CHILDREN of this test process would be the largest of every child it ran).
WRAPPER = """
import resource, subprocess, sys
r = subprocess.run([sys.executable, "-m", "ses_sim", "run", "--duration", "10800", "--keel-emergence", "report", "--quiet", "--out", sys.argv[1]],
                   capture_output=True, text=True)
sys.stderr.write(r.stderr)
print(r.returncode, r.stdout.count("10800 s simulated"), resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def test_three_hour_cli_run_peak_memory(tmp_path):
    out = tmp_path / "three_hours.mcap"
    r = subprocess.run([sys.executable, "-c", WRAPPER, str(out)], capture_output=True, text=True, timeout=600)
    code, summaries, peak_kb = (int(x) for x in r.stdout.split())
    assert code == 0 and summaries == 1, r.stderr
    peak_mb = peak_kb / 1024.0  # Linux reports kB
    print(f"peak RSS of the 3-hour run: {peak_mb:.0f} MB")
    assert peak_mb < PEAK_RSS_LIMIT_MB
    assert out.stat().st_size > 100e6  # the whole log is there
