"""Reference traces of the model before the subsystem refactor (issue 7's oracle).

Run once on the commit named in ``oracle.npz``'s ``commit`` entry:
``python tests/oracle/make_oracle.py``. The test ``tests/test_oracle.py`` runs the
same cases on today's code and compares every channel the reference has.
The cases are short (20 s at 20 Hz) so that the file stays small.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from ses_sim import waves
from ses_sim.config import load_vessel
from ses_sim.run import RunOptions, irregular_head_sea, simulate

DURATION_S = 20.0
LOG_RATE_HZ = 20.0
DT_S = 0.005

#: name -> (speed [kn], radiation model, sea, initial heave [m], initial pitch [rad])
CASES = {
    "calm_decay": (50.0, "state-space", "calm", 0.05, 0.004),
    "regular": (50.0, "state-space", "regular", 0.0, 0.0),
    "jonswap_0kn_ss": (0.0, "state-space", "jonswap", 0.0, 0.0),
    "jonswap_0kn_conv": (0.0, "convolution", "jonswap", 0.0, 0.0),
    "jonswap_50kn_ss": (50.0, "state-space", "jonswap", 0.0, 0.0),
    "jonswap_50kn_conv": (50.0, "convolution", "jonswap", 0.0, 0.0),
}


def case_vessel(speed_kn: float, radiation: str):
    v = load_vessel("ses35")
    return v.model_copy(update={
        "operation": v.operation.model_copy(update={"speed_kn": speed_kn}),
        # the reference was made at the then default fit tolerance
        "hydro": v.hydro.model_copy(update={"radiation": radiation, "state_space_tolerance": 0.01}),
    })


def case_sea(vessel, kind: str):
    if kind == "calm":
        return waves.calm()
    if kind == "regular":
        return waves.regular(0.3, 5.0, g=vessel.environment.g_m_s2)
    return irregular_head_sea(vessel, "jonswap", 0.5, 6.0, seed=1, options=case_options(0.0, 0.0))


def case_options(heave: float, pitch: float) -> RunOptions:
    return RunOptions(duration_s=DURATION_S, dt_s=DT_S, log_rate_hz=LOG_RATE_HZ, ramp_s=5.0,
                      initial_heave_m=heave, initial_pitch_rad=pitch, progress=False)


def run_case(name: str):
    speed, radiation, sea_kind, heave, pitch = CASES[name]
    v = case_vessel(speed, radiation)
    return simulate(v, case_sea(v, sea_kind), case_options(heave, pitch)).traces


def main() -> None:
    out = {}
    for name in CASES:
        tr = run_case(name)
        for var in tr.data_vars:
            out[f"{name}/{var}"] = tr[var].values
        print(name, "done", flush=True)
    here = Path(__file__).parent
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True).stdout.strip()
    np.savez_compressed(here / "oracle.npz", commit=np.array(commit), **out)


if __name__ == "__main__":
    main()
