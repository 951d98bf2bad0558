"""Tests of ses_sim.acss_replay: the Rerun recording of an air-cushion supported barge's run log.

The .rrd files are read back with rerun-sdk's own reader (``rerun.chunk.RrdReader``; 0.41
has no ``rerun.dataframe``), as in tests/test_replay.py. The expected values are made
here independently of the module: the inner water from the data's mode shapes and the
logged modes, the outer water from the regular wave (``waves.elevation``), the barge's
pose from the small-angle rise ``heave + y roll − x pitch`` of the model.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from ses_sim import acss_replay as ar
from ses_sim import waves
from ses_sim.acss import read_acss_data, run_acss, static_deflection
from ses_sim.acss_config import load_acss
from ses_sim.config import load_vessel
from ses_sim.errors import ConfigError
from ses_sim.hydro.acss_barge import barge_of
from ses_sim.mcap_log import read_log, read_metadata
from ses_sim.replay import APPLICATION_ID
from ses_sim.run import RunOptions, simulate
from conftest import rrd_chunks as _chunks, rrd_static as _static, rrd_temporal as _temporal

HEIGHT_M, PERIOD_S, RAMP_S, DURATION_S, DT_S = 0.004, 1.8, 2.0, 10.0, 0.01
ROLL0_RAD = 0.01  #: a roll decay on top of the head wave, so that the log rolls as well as pitches


@pytest.fixture(scope="module")
def vessel():
    return load_acss("acss-barge")


@pytest.fixture(scope="module")
def data(vessel):
    return read_acss_data(vessel)[0]


@pytest.fixture(scope="module")
def barge_log(tmp_path_factory, vessel, data):
    path = tmp_path_factory.mktemp("acss_replay") / "b.mcap"
    run = run_acss(vessel, waves.regular(HEIGHT_M, PERIOD_S), DURATION_S, DT_S, log_path=path, ramp_s=RAMP_S,
                   initial=static_deflection(data, "Roll", ROLL0_RAD))
    assert run.status == "completed"
    return path


@pytest.fixture(scope="module")
def ds(barge_log):
    return read_log(barge_log)


@pytest.fixture(scope="module")
def rrd(barge_log, tmp_path_factory):
    path = tmp_path_factory.mktemp("acss_rrd") / "b.rrd"
    assert ar.acss_replay_to_rrd(barge_log, path) == path
    return path


def _frame(t, time_s):
    """Index of the scene frame at ``time_s``."""
    j = int(np.argmin(np.abs(t - time_s)))
    assert abs(t[j] - time_s) < 1e-6
    return j


def _mode_sum(data, ds, i):
    """z [m] of the inner water at each lid panel at log sample i: −h + Σ_k q_k f_k, summed here."""
    barge = barge_of(data)
    z = np.full(data.sizes["lid_panel"], -barge.inner_level_m)
    for k, mode in enumerate(data.mode.values):
        z += float(ds[f"mode_{mode}"][i]) * data["mode_shape"].values[k]
    return z


# ------------------------------------------------------------------------ the recording

def test_rrd_has_the_entities_one_recording_and_the_logs_panels(rrd, ds):
    recordings = RrdReader(rrd).recordings()
    assert [r.application_id for r in recordings] == [APPLICATION_ID]
    entities = {c.entity_path for c in _chunks(rrd)}
    scene = {"/world", "/world/barge", "/world/barge/side_port", "/world/barge/side_starboard",
             "/world/barge/end_aft", "/world/barge/end_fore", "/world/inner_water/cushion", "/world/water"}
    assert scene <= entities
    assert "/world/barge/bulkhead" not in entities  # one cushion: no bulkhead
    # every channel of the log, under the panel (MCAP group) the log put it in
    plots = {f"/plots/{ds[name].attrs['group']}/{name}" for name in ds.data_vars}
    assert {e for e in entities if e.startswith("/plots/")} == plots
    assert "/plots/modes/mode_cushion_x1y0" in plots and "/plots/motions/roll" in plots


def test_blueprint_has_the_scene_and_a_view_per_panel(rrd, ds):
    (blueprint,) = RrdReader(rrd).blueprints()
    views = {}
    for chunk in _chunks(rrd, store=blueprint):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            (kind,) = batch.column("ViewBlueprint:class_identifier").to_pylist()[0]
            (origin,) = batch.column("ViewBlueprint:space_origin").to_pylist()[0]
            views[origin.lstrip("/")] = kind
    groups = {ds[v].attrs["group"] for v in ds.data_vars}
    assert views == {"world": "3D"} | {f"plots/{g}": "TimeSeries" for g in groups}


def test_plots_have_every_sample_and_named_units_and_signs(rrd, ds):
    t, values = _temporal(rrd, "/plots/pressures/p_cushion", "Scalars:scalars")
    np.testing.assert_allclose(t, ds["time"].values, atol=1e-9)
    np.testing.assert_array_equal(np.array(values)[:, 0], ds["p_cushion"].values)
    assert _static(rrd, "/plots/motions/roll", "SeriesLines:names") == ["roll [rad] (port up +)"]
    assert _static(rrd, "/plots/motions/pitch", "SeriesLines:names") == ["pitch [rad] (bow down +)"]
    assert _static(rrd, "/plots/modes/mode_cushion_piston", "SeriesLines:names") == ["mode_cushion_piston [m]"]
    batch = next(c for c in _chunks(rrd, "/world/barge") if not c.is_static).to_record_batch()
    assert str(batch.schema.field("sim_time").type) == "duration[ns]"


def test_inner_surface_is_the_mode_sum_of_the_logged_modes(rrd, ds, data):
    barge = barge_of(data)
    t, vertices = _temporal(rrd, "/world/inner_water/cushion", "Mesh3D:vertex_positions")
    np.testing.assert_allclose(t, ds["time"].values, atol=1e-9)  # 1001 samples: a frame each
    i = int(np.argmin(np.abs(ds["time"].values - 7.3)))
    xyz = np.array(vertices[_frame(t, float(ds["time"][i]))])
    expected = _mode_sum(data, ds, i)
    # the modes other than the piston move the surface: it is not flat
    assert np.ptp(expected) > 1e-4
    lid_x, lid_y = data["lid_x"].values, data["lid_y"].values
    for p in range(lid_x.size):
        at = np.flatnonzero((np.abs(xyz[:, 0] - lid_x[p]) < 1e-6) & (np.abs(xyz[:, 1] - lid_y[p]) < 1e-6))
        assert at.size == 1, f"lid panel {p}: {at.size} vertices at its centre"
        assert xyz[at[0], 2] == pytest.approx(expected[p], abs=1e-7)
    # it reaches the walls' inner faces, and nothing lies outside the cushion
    (x0, x1, y0, y1), = barge.cushion_plans()
    assert xyz[:, 0].min() == pytest.approx(x0, abs=1e-6) and xyz[:, 0].max() == pytest.approx(x1, abs=1e-6)
    assert xyz[:, 1].min() == pytest.approx(y0, abs=1e-6) and xyz[:, 1].max() == pytest.approx(y1, abs=1e-6)
    # each rim vertex has the height of the panel nearest to it
    rim = np.flatnonzero(np.isclose(xyz[:, 0], x0, atol=1e-6) | np.isclose(xyz[:, 0], x1, atol=1e-6)
                         | np.isclose(xyz[:, 1], y0, atol=1e-6) | np.isclose(xyz[:, 1], y1, atol=1e-6))
    assert rim.size == 2 * (len(set(lid_x.round(9))) + 2) + 2 * len(set(lid_y.round(9)))
    for v in rim:
        p = np.argmin(np.hypot((lid_x - xyz[v, 0]) / np.ptp(lid_x), (lid_y - xyz[v, 1]) / np.ptp(lid_y)))
        assert xyz[v, 2] == pytest.approx(expected[p], abs=1e-7)


def test_inner_surface_triangles_cover_the_cushion_once(rrd, data):
    """The static triangles tile the cushion's plan: their plan areas add up to it, none upside down."""
    triangles = np.array(_static(rrd, "/world/inner_water/cushion", "Mesh3D:triangle_indices"))
    _, vertices = _temporal(rrd, "/world/inner_water/cushion", "Mesh3D:vertex_positions")
    xy = np.array(vertices[0])[:, :2]
    a, b, c = xy[triangles[:, 0]], xy[triangles[:, 1]], xy[triangles[:, 2]]
    area = 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    assert np.all(area > 0.0)  # counter-clockwise from above: normals up
    (x0, x1, y0, y1), = barge_of(data).cushion_plans()
    assert area.sum() == pytest.approx((x1 - x0) * (y1 - y0), rel=1e-6)


def test_walls_follow_the_logged_heave_roll_and_pitch(rrd, ds, data):
    barge = barge_of(data)
    t, quats = _temporal(rrd, "/world/barge", "Transform3D:quaternion")
    _, trans = _temporal(rrd, "/world/barge", "Transform3D:translation")
    i = int(np.argmax(np.abs(ds["pitch"].values)))  # the largest pitch of the run
    heave, roll, pitch = (float(ds[c][i]) for c in ("heave", "roll", "pitch"))
    assert abs(pitch) > 1e-3 and abs(roll) > 1e-3
    j = _frame(t, float(ds["time"][i]))
    (qx, qy, qz, qw), = quats[j]
    u, w = np.array([qx, qy, qz]), qw
    # the port wall's static mesh: a box from the wall bottoms to the deck's underside
    port = np.array(_static(rrd, "/world/barge/side_port", "Mesh3D:vertex_positions"))
    np.testing.assert_allclose(port.min(axis=0), [-barge.length_m / 2, barge.beam_m / 2 - barge.side_wall_m,
                                                  -barge.draft_m], atol=1e-6)
    np.testing.assert_allclose(port.max(axis=0), [barge.length_m / 2, barge.beam_m / 2,
                                                  barge.air_height_m - barge.inner_level_m], atol=1e-6)
    for v in port:
        world = v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v)) + np.array(trans[j][0])
        rise = world[2] - v[2]
        # the model's small-angle rise, to second order in the angles (|θ|² L ~ 3e-4 · 2.5 m)
        assert rise == pytest.approx(heave + v[1] * roll - v[0] * pitch, abs=2 * (roll**2 + pitch**2) * 2.5)
    # the rotation centre (the CG of the data) rises by the heave alone
    centre = np.array([0.0, 0.0, float(data.attrs["rotation_center_z_m"])])
    moved = centre + 2 * w * np.cross(u, centre) + 2 * np.cross(u, np.cross(u, centre)) + np.array(trans[j][0])
    np.testing.assert_allclose(moved, centre + [0.0, 0.0, heave], atol=1e-6)


def test_barge_pose_signs_port_up_and_bow_down(data):
    """Positive roll lifts the port side, positive pitch lowers the bow; exact small-angle rise."""
    scene = ar.AcssScene.from_data(data)
    for heave, roll, pitch in ((0.003, 0.02, 0.0), (-0.002, 0.0, 0.01), (0.0, -0.015, 0.02)):
        translation, quaternion = scene.barge_pose(np.array([heave]), np.array([roll]), np.array([pitch]))
        points = np.array([[1.25, 0.39, -0.15], [-1.25, -0.39, 0.13], [0.0, 0.3, 0.0]])
        u, w = quaternion[0, :3], quaternion[0, 3]
        assert np.linalg.norm(quaternion[0]) == pytest.approx(1.0)
        world = points + 2 * w * np.cross(u, points) + 2 * np.cross(u, np.cross(u, points)) + translation[0]
        rise = world[:, 2] - points[:, 2]
        np.testing.assert_allclose(rise, heave + points[:, 1] * roll - points[:, 0] * pitch,
                                   atol=(roll**2 + pitch**2) * 1.5)
    # bow down for positive pitch, port up for positive roll
    _, q = scene.barge_pose(np.zeros(1), np.array([0.0]), np.array([0.01]))
    assert q[0, 1] > 0 and q[0, 0] == 0.0
    _, q = scene.barge_pose(np.zeros(1), np.array([0.01]), np.array([0.0]))
    assert q[0, 0] > 0 and q[0, 1] == 0.0


def test_outer_water_is_the_logged_sea_with_a_hole_for_the_barge(rrd, ds, data):
    barge = barge_of(data)
    sea = waves.regular(HEIGHT_M, PERIOD_S)
    t, vertices = _temporal(rrd, "/world/water", "Mesh3D:vertex_positions")
    j = _frame(t, 6.0)
    xyz = np.array(vertices[j])
    expected = waves.elevation(sea, xyz[:, 0], t[j], 0.0, ramp_s=RAMP_S)
    assert np.ptp(expected) > 0.9 * HEIGHT_M  # the grid spans more than half a wavelength
    np.testing.assert_allclose(xyz[:, 2], expected, atol=1e-7)
    # the logged wave at the origin is the same sea (the rebuilt surface passed its check)
    i = int(np.argmin(np.abs(ds["time"].values - 6.0)))
    assert float(ds["wave_origin"][i]) == pytest.approx(float(waves.elevation(sea, 0.0, 6.0, 0.0, RAMP_S)), abs=1e-9)
    # the grid reaches past the barge on every side, and no triangle lies inside its plan
    assert xyz[:, 0].min() < -barge.length_m and xyz[:, 0].max() > barge.length_m
    assert xyz[:, 1].min() < -barge.beam_m and xyz[:, 1].max() > barge.beam_m
    triangles = np.array(_static(rrd, "/world/water", "Mesh3D:triangle_indices"))
    centroid = xyz[triangles].mean(axis=1)
    inside = (np.abs(centroid[:, 0]) < barge.length_m / 2) & (np.abs(centroid[:, 1]) < barge.beam_m / 2)
    assert triangles.shape[0] > 0 and not inside.any()


def test_scene_is_thinned_but_plots_keep_every_sample(barge_log, ds, data, tmp_path):
    path = tmp_path / "thin.rrd"
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.save(path)
    ar.build_acss_recording(ds, read_metadata(barge_log), data, rec, max_scene_frames=100)
    rec.flush()
    rec.disconnect()
    n = ds.sizes["time"]  # 1001
    stride = -(-n // 100)
    for entity, component in (("/world/barge", "Transform3D:translation"),
                              ("/world/inner_water/cushion", "Mesh3D:vertex_positions"),
                              ("/world/water", "Mesh3D:vertex_positions")):
        t, _ = _temporal(path, entity, component)
        assert t.size <= 100
        np.testing.assert_allclose(t, ds["time"].values[::stride], atol=1e-9)
    t_plot, _ = _temporal(path, "/plots/motions/heave", "Scalars:scalars")
    assert t_plot.size == n


def test_unmatched_sea_falls_back_to_flat_water_at_the_logged_wave(barge_log, ds, data, tmp_path):
    meta = read_metadata(barge_log)
    sea = dict(meta["sea"])
    sea["amplitude"] = json.dumps([2 * HEIGHT_M])  # not the logged sea
    path = tmp_path / "flat.rrd"
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.save(path)
    with pytest.warns(RuntimeWarning, match="wave_origin"):
        ar.build_acss_recording(ds, {**meta, "sea": sea}, data, rec)
    rec.flush()
    rec.disconnect()
    t, vertices = _temporal(path, "/world/water", "Mesh3D:vertex_positions")
    j = _frame(t, 6.0)
    z = np.array(vertices[j])[:, 2]
    i = int(np.argmin(np.abs(ds["time"].values - 6.0)))
    np.testing.assert_allclose(z, float(ds["wave_origin"][i]), atol=1e-9)


def test_metadata_from_the_dataset_when_none_is_given(barge_log, ds, data, tmp_path):
    """``meta=None`` and ``data=None``: the records of ``ds.attrs`` and the vessel file's data file."""
    path = tmp_path / "attrs.rrd"
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.save(path)
    ar.build_acss_recording(ds, None, None, rec, max_scene_frames=10)
    rec.flush()
    rec.disconnect()
    t, vertices = _temporal(path, "/world/inner_water/cushion", "Mesh3D:vertex_positions")
    i = int(np.flatnonzero(np.isclose(ds["time"].values, t[5]))[0])
    z = np.sort(np.array(vertices[5])[:, 2])
    assert np.all(np.isin(np.round(z, 7), np.round(_mode_sum(data, ds, i), 7)))


# ------------------------------------------------------------------------ two cushions, the data

def test_two_cushions_each_surface_is_its_own_mode_sum():
    data = read_acss_data(load_acss("acss-barge-2"))[0]
    barge = barge_of(data)
    scene = ar.AcssScene.from_data(data)
    assert set(scene.walls) == {"side_starboard", "side_port", "end_aft", "end_fore", "bulkhead"}
    bulkhead = scene.walls["bulkhead"][0]
    np.testing.assert_allclose(bulkhead[:, 0].min(), -barge.bulkhead_m / 2)
    np.testing.assert_allclose(bulkhead[:, 0].max(), barge.bulkhead_m / 2)
    assert [s.cushion for s in scene.surfaces] == ["aft", "fore"]
    rng = np.random.default_rng(1)
    q = rng.normal(0.0, 0.002, size=(3, data.sizes["mode"]))
    shape = data["mode_shape"].values
    lid_x, lid_y, owner = data["lid_x"].values, data["lid_y"].values, data["lid_cushion"].values
    for c, (surface, (x0, x1, y0, y1)) in enumerate(zip(scene.surfaces, barge.cushion_plans())):
        xyz = scene.inner_vertices(surface, q)
        assert xyz.shape == (3, surface.n_vertices, 3)
        assert xyz[0, :, 0].min() == pytest.approx(x0) and xyz[0, :, 0].max() == pytest.approx(x1)
        for p in np.flatnonzero(owner == c):
            (v,) = np.flatnonzero(np.isclose(xyz[0, :, 0], lid_x[p]) & np.isclose(xyz[0, :, 1], lid_y[p]))
            # the sum over every mode, both cushions': the other cushion's modes are zero here
            np.testing.assert_allclose(xyz[:, v, 2], -barge.inner_level_m + q @ shape[:, p], atol=1e-15)
        # a mode of the other cushion does not move this surface
        other = [k for k, m in enumerate(data.mode.values) if not str(m).startswith(surface.cushion)]
        moved = np.zeros_like(q)
        moved[:, other] = q[:, other]
        np.testing.assert_allclose(scene.inner_vertices(surface, moved)[..., 2], -barge.inner_level_m, atol=1e-15)


def test_a_lid_that_is_not_a_uniform_grid_is_refused(data):
    barge = barge_of(data)
    x, y = data["lid_x"].values.copy(), data["lid_y"].values.copy()
    x[3] += 0.3 * (x.max() - x.min()) / 20  # a panel off its cell's centre
    with pytest.raises(ValueError, match="uniform grid"):
        ar.InnerSurface.from_lid("cushion", barge.cushion_plans()[0], x, y, np.arange(x.size))


def test_data_of_a_log_falls_back_to_the_built_in_and_warns_on_another_file(barge_log, data):
    meta = read_metadata(barge_log)
    moved = {**meta, "vessel": {**meta["vessel"], "source_path": "/nowhere/acss-barge.toml"}}
    found = ar.acss_data_of_log(moved)
    np.testing.assert_array_equal(found["mode_shape"].values, data["mode_shape"].values)
    other = {**meta, "hydro": {**meta["hydro"], "sha256": "0" * 64}}
    with pytest.warns(RuntimeWarning, match="sha256"):
        ar.acss_data_of_log(other)


# ------------------------------------------------------------------------ refusals

@pytest.fixture(scope="module")
def ship_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("ship") / "ses35.mcap"
    simulate(load_vessel("ses35"), waves.calm(), RunOptions(duration_s=0.2, progress=False), log_path=path)
    return path


def test_a_ship_log_is_refused_in_one_line(ship_log, tmp_path):
    out = tmp_path / "ship.rrd"
    with pytest.raises(ConfigError) as err:
        ar.acss_replay_to_rrd(ship_log, out)
    message = str(err.value)
    assert "\n" not in message and "ses35" in message and "ses-sim replay" in message
    assert str(ship_log) in message
    assert not out.exists()
    with pytest.raises(ConfigError, match="not of an air-cushion"):
        ar.build_acss_recording(read_log(ship_log), None, None, rr.RecordingStream(APPLICATION_ID))
    with pytest.raises(ConfigError, match="not of an air-cushion"):
        ar.acss_replay(ship_log, mode="save", save_path=out)


def test_replay_mode_is_checked(barge_log):
    with pytest.raises(ValueError, match="mode"):
        ar.acss_replay(barge_log, mode="print")


def test_save_mode_writes_beside_the_log(barge_log, tmp_path):
    out = ar.acss_replay(barge_log, mode="save", save_path=tmp_path / "saved.rrd")
    assert out == tmp_path / "saved.rrd"
    t, _ = _temporal(out, "/world/barge", "Transform3D:translation")
    assert t.size == read_log(barge_log).sizes["time"]
    assert math.isclose(t[-1], DURATION_S, abs_tol=1e-9)
