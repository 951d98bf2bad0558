"""The run summary's statistics, accumulated block by block as the run goes, are those of the whole record."""

from __future__ import annotations

import numpy as np

from ses_sim.summary import RunningStatistics


def test_block_by_block_statistics_equal_the_whole_records():
    rng = np.random.default_rng(7)
    # a pressure-like channel with a large mean (its variance must keep its digits), a signed one, a gap
    rows = np.column_stack([5000.0 + rng.standard_normal(10_000), rng.standard_normal(10_000),
                            np.maximum(rng.standard_normal(10_000), 0.0)])
    t = np.arange(rows.shape[0]) * 0.01
    stats = RunningStatistics(["p", "x", "gap"], after_s=12.345)  # the ramp ends inside a block
    for start in range(0, rows.shape[0], 1024):
        stats.update(t[start:start + 1024], rows[start:start + 1024])
    for whole_run, kept in ((False, rows[t >= 12.345]), (True, rows)):
        ds = stats.dataset(whole_run=whole_run)
        for i, name in enumerate(("p", "x", "gap")):
            x = kept[:, i]
            expected = [x.mean(), x.std(), np.abs(x).max(), x.min(), np.mean(x <= 0.0)]
            np.testing.assert_allclose(ds[name].values, expected, rtol=1e-12, atol=1e-12, err_msg=name)
    assert stats.span_after_s == 12.345
