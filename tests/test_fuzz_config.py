"""Fuzzing (Hypothesis): any perturbation of the shipped vessel's numbers or of the run options
ends in a completed run (exit 0) or a clean refusal (exit 2, one line, no traceback).

Each example scales or replaces one to three numeric fields of ``ses35.toml`` (by
large factors, sign flips, zero, non-finite values) and draws a few ``run`` options,
then runs ``ses-sim run`` in this process for a fraction of a second. Bounded to
``FUZZ_EXAMPLES`` examples so that the suite stays within its time.
"""

from __future__ import annotations

import math
import re
import tomllib
from importlib import resources

import hypothesis.strategies as st
import tomli_w
from hypothesis import HealthCheck, event, given, settings

from ses_sim.cli import main

FUZZ_EXAMPLES = 300
SES35_TEXT = (resources.files("ses_sim.vessels") / "ses35.toml").read_text()
HYDRO = str(resources.files("ses_sim.vessels") / "ses35.hydro.nc")


def _numeric_paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _numeric_paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _numeric_paths(v, prefix + (i,))
    elif isinstance(node, float) and not isinstance(node, bool):
        yield prefix


BASE = tomllib.loads(SES35_TEXT)
BASE["hydro"]["file"] = HYDRO
PATHS = sorted(_numeric_paths(BASE), key=str)

values = st.one_of(
    st.sampled_from([0.0, -1.0, math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300]),
    st.floats(-1e6, 1e6, allow_nan=False),
)
factors = st.sampled_from([0.98, 1.02, 0.9, 1.1, 0.5, 2.0, 0.0, 10.0, -1.0, 1e6])
edit = st.tuples(st.sampled_from(PATHS), st.one_of(st.tuples(st.just("set"), values),
                                                    st.tuples(st.just("scale"), factors)))
# mostly good options, so that most examples reach the run with their perturbed vessel
options = st.fixed_dictionaries({
    "--duration": st.sampled_from(["0.2"] * 6 + ["0.5", "inf", "-1", "nan"]),
    "--speed-kn": st.sampled_from(["50"] * 6 + ["0", "20", "nan", "150", "-5"]),
    "--hs": st.sampled_from(["0.5"] * 6 + ["2", "0", "inf"]),
    "--tp": st.sampled_from(["6"] * 6 + ["3", "0.1", "nan"]),
})
edits = st.lists(st.one_of(edit, edit.map(lambda e: (e[0], ("scale", 1.01)))), min_size=1, max_size=3)


def _set(data, path, op):
    node = data
    for key in path[:-1]:
        node = node[key]
    kind, value = op
    node[path[-1]] = value if kind == "set" else node[path[-1]] * value


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=edits, opts=options)
def test_any_perturbation_runs_or_is_refused_cleanly(tmp_path, capsys, edits, opts):
    data = tomllib.loads(tomli_w.dumps(BASE))
    for path, op in edits:
        _set(data, path, op)
    vessel = tmp_path / "fuzz.toml"
    vessel.write_text(tomli_w.dumps(data))
    argv = ["run", str(vessel), "--quiet", "--out", str(tmp_path / "fuzz.mcap")]
    for k, v in opts.items():
        argv += [k, v]
    code = main(argv)
    err = capsys.readouterr().err.strip()
    event(f"exit {code}")
    assert code in (0, 2), (edits, opts, err)
    if code == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("ses-sim: error: "), (edits, opts, err)
        assert "Traceback" not in err and not re.search(r"\b\w+Error\b(?!:)", lines[0]), lines[0]


# the cushion fills the clear space between the hulls exactly: a per mille more of it,
# or of a hull, or less spacing, is rightly refused
TIGHT_FIT = {("cushion", "beam_m"), ("hull", "beam_m"), ("hull", "spacing_m")}


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from([p for p in PATHS if p not in TIGHT_FIT]), factor=st.sampled_from([0.999, 1.001]))
def test_a_mild_change_still_runs(tmp_path, capsys, path, factor):
    """The checks must not refuse the shipped vessel a per mille off: the refusals above are not blanket ones."""
    data = tomllib.loads(tomli_w.dumps(BASE))
    _set(data, path, ("scale", factor))
    vessel = tmp_path / "mild.toml"
    vessel.write_text(tomli_w.dumps(data))
    code = main(["run", str(vessel), "--duration", "0.2", "--quiet", "--out", str(tmp_path / "mild.mcap")])
    assert code == 0, (path, factor, capsys.readouterr().err)

