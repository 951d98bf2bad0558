"""The subsystem refactor reproduces the model it replaced (issue 7's oracle).

``tests/oracle/oracle.npz`` holds six 20 s ses35 runs made by ``make_oracle.py`` on
the commit it names, before the right-hand side was assembled from subsystems: a
calm free decay, a regular wave, and JONSWAP at 0 and 50 kn with both radiation
models. Every channel the reference has must agree to 1e-10 of its own largest
magnitude: the sums are now formed per subsystem, and the hulls' buoyancy at rest is
the section table's sum (issue 12) instead of the box's closed form, equal to rounding,
so the last bits differ (the most sensitive channel, the bag's feed flow, by ~1e-11).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "oracle"))
import make_oracle  # noqa: E402

REFERENCE = np.load(Path(__file__).parent / "oracle" / "oracle.npz")
TOLERANCE = 1e-10


@pytest.mark.parametrize("case", list(make_oracle.CASES))
def test_refactored_model_reproduces_the_reference(case):
    traces = make_oracle.run_case(case)
    names = [k.split("/", 1)[1] for k in REFERENCE.files if k.startswith(case + "/")]
    assert len(names) == 41
    worst = 0.0
    for name in names:
        ref = REFERENCE[f"{case}/{name}"]
        got = traces[name].values
        assert got.shape == ref.shape, name
        scale = max(np.max(np.abs(ref)), 1e-300)
        err = np.max(np.abs(got - ref)) / scale
        worst = max(worst, err)
        assert err <= TOLERANCE, f"{case}: {name} differs by {err:.2e} of its range"
    print(f"{case}: largest difference {worst:.1e} of a channel's range")
