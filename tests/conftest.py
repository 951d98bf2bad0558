"""Shared fixtures: vessel dictionaries derived from the built-in ``ses35``, and the CLI in a subprocess."""

from __future__ import annotations

import copy
import subprocess
import sys
import tomllib
from importlib import resources

import numpy as np
import pytest

from ses_sim.config import Vessel, load_vessel, vessel_from_dict


def ses35_dict() -> dict:
    return tomllib.loads((resources.files("ses_sim.vessels") / "ses35.toml").read_text())


def faltinsen_cushion(h_b_m: float = 2.0) -> Vessel:
    """Faltinsen's closed-cushion example: 200 t on a 40 m x 10 m cushion, air height h_b.

    Hull hydrodynamics off, no fans, both seals sealed, bag closed: a pure air spring.
    The wet deck is put so that the air height above the depressed inner water is h_b.
    """
    d = ses35_dict()
    d["name"] = "faltinsen-cushion"
    d["mass"] = {"mass_kg": 200e3, "kyy_m": 10.0, "zg_m": 0.0}
    d["hull"].update(length_m=44.0, x_aft_m=-22.0, spacing_m=10.56)
    d["hydro"] = {"enabled": False}
    p_c0 = 200e3 * 9.81 / 400.0
    d["cushion"] = {"x_aft_m": -20.0, "x_fwd_m": 20.0, "beam_m": 10.0,
                    "wet_deck_height_m": h_b_m - p_c0 / (1025.0 * 9.81)}
    d["bow_seal"].update(sealed=True, edge_height_m=0.3)
    d["stern_seal"].update(sealed=True, edge_height_m=0.3, feed_hole_area_m2=0.0, cushion_volume_taken_m3=0.0)
    d["fans"] = []
    return vessel_from_dict(d, source="faltinsen")


@pytest.fixture
def fresh_setup_cache(monkeypatch, tmp_path):
    """The disk cache in a fresh folder (sharing only the compiled modules), and nothing solved, fitted or
    read in this process: as a fresh process on a new machine."""
    from ses_sim import equilibrium, hull, paths

    generated = paths.cache_dir() / "generated"
    generated.mkdir(parents=True, exist_ok=True)
    (tmp_path / "generated").symlink_to(generated, target_is_directory=True)
    monkeypatch.setenv("SES_SIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(hull, "_FITS", {})
    monkeypatch.setattr(hull, "_READ", {})
    monkeypatch.setattr(equilibrium, "_SOLVED", {})
    return tmp_path


@pytest.fixture(scope="session")
def ses35() -> Vessel:
    return load_vessel("ses35")


def modified_ses35(**sections) -> Vessel:
    d = copy.deepcopy(ses35_dict())
    for k, v in sections.items():
        if isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k].update(v)
        else:
            d[k] = v
    path = str(resources.files("ses_sim.vessels") / "ses35.toml")
    return vessel_from_dict(d, source="ses35-modified", source_path=path)


def ses_sim_cli(*args, cwd=None, timeout=600):
    """``ses-sim ARGS`` in a fresh interpreter: its exit status, stdout and stderr."""
    return subprocess.run([sys.executable, "-m", "ses_sim", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout)


def rrd_chunks(path, entity=None, store=None):
    """The chunks of a Rerun ``.rrd`` (rerun-sdk's own reader), of one entity or all."""
    from rerun.chunk import RrdReader

    chunks = RrdReader(path).stream(store=store).to_chunks()
    return [c for c in chunks if entity is None or c.entity_path == entity]


def rrd_temporal(path, entity, component):
    """(times [s], values as a Python list per row) of one component of an entity of an ``.rrd``."""
    times, values = [], []
    for chunk in rrd_chunks(path, entity):
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        times.append(batch.column("sim_time").cast("int64").to_numpy() / 1e9)
        values.extend(batch.column(component).to_pylist())
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order], [values[i] for i in order]


def rrd_static(path, entity, component):
    """The static value of one component of an entity of an ``.rrd``."""
    for chunk in rrd_chunks(path, entity):
        batch = chunk.to_record_batch()
        if chunk.is_static and component in batch.schema.names:
            return batch.column(component).to_pylist()[0]
    raise AssertionError(f"no static {component} on {entity}")


def assert_within_welch_band(stats, min_significant: int, m0_rel: float) -> None:
    """Each channel's linear prediction |RAO|² S lies within the Welch confidence band at ≥ 90 % of the
    frequencies where it is above 5 % of its peak (at least ``min_significant`` of them), and the
    variances agree within ``m0_rel`` where the prediction exists."""
    for name in stats.channel.values:
        c = stats.sel(channel=name)
        lin = c.linear_spectrum.values
        significant = np.isfinite(lin) & (lin > 0.05 * np.nanmax(lin))
        assert significant.sum() >= min_significant, (name, significant.sum())
        inside = (lin >= c.spectrum_lower.values) & (lin <= c.spectrum_upper.values)
        assert inside[significant].mean() >= 0.9, (name, inside[significant].mean())
        m0_td = np.trapezoid(np.where(np.isfinite(lin), c.spectrum.values, 0.0), stats.omega_e.values)
        m0_lin = np.trapezoid(np.nan_to_num(lin), stats.omega_e.values)
        assert abs(m0_td / m0_lin - 1.0) <= m0_rel, (name, m0_td / m0_lin)


def small_regular_wave_run(vessel: Vessel, omega_e: float, amplitude_m: float = 0.002):
    """A small regular head wave met at ``omega_e`` [rad/s] (40 s at dt 2 ms, 10 s ramp): the
    whole periods of its traces after the ramp, the cushion pressure's first harmonic there,
    and that of the linear model (``linear_rao``), both per metre of wave amplitude.

    Returns ``(traces, window, p_first, p_linear)``.
    """
    from ses_sim import waves
    from ses_sim.analysis.harmonics import harmonic_fit, whole_periods
    from ses_sim.analysis.linear import linear_rao
    from ses_sim.analysis.rao import wave_frequency_of
    from ses_sim.run import RunOptions, simulate

    omega = float(wave_frequency_of(omega_e, vessel.speed_m_s, vessel.environment.g_m_s2))
    lin = linear_rao(vessel, [omega], above_data="tail")
    p_lin = complex(lin.p_cushion.sel(complex="re").item(), lin.p_cushion.sel(complex="im").item())
    run = simulate(vessel, waves.regular(2 * amplitude_m, 2 * np.pi / omega),
                   RunOptions(duration_s=40.0, dt_s=0.002, ramp_s=10.0, progress=False, keep_traces=True))
    assert run.status == "completed", run.message
    tr = run.traces
    t = tr.time.values
    window = whole_periods(t, omega_e, t[-1], 40)
    p = harmonic_fit(t[window], tr.p_cushion.values[window], omega_e, 3).first / amplitude_m
    return tr, window, p, p_lin
