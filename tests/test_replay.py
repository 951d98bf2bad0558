"""Tests of ses_sim.replay: the Rerun recording of a run log.

The .rrd files are read back with rerun-sdk's own reader (``rerun.chunk.RrdReader``):
the recording store for the entities and values, the blueprint store for the layout.
"""

from __future__ import annotations

import itertools
import json
import math
import warnings

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from ses_sim import replay, replay_scene, waves
from ses_sim.log_channels import PANEL_TITLES, SCALARS, SEAL_SHAPE, SEAL_SHAPE_NAMES, SealGeometry
from ses_sim.config import load_vessel
from ses_sim.equilibrium import solve_equilibrium
from ses_sim.hull_geometry import section_table
from ses_sim.hydro import geometry as geo
from ses_sim.mcap_log import read_log
from ses_sim.model import assemble
from ses_sim.run import RunOptions, simulate
from conftest import rrd_chunks as _chunks, rrd_static as _static, rrd_temporal as _temporal

DURATION_S = 6.0
WAVE = dict(height_m=0.6, period_s=3.0)
#: the ses35 layout: the channels a run logs and the panels they declare
LAYOUT = assemble(load_vessel("ses35")).layout
PANELS = list(dict.fromkeys([*PANEL_TITLES, *(c.panel for c in LAYOUT.channels)]))


@pytest.fixture(scope="module")
def vessel():
    return load_vessel("ses35")


@pytest.fixture(scope="module")
def run_log(tmp_path_factory, vessel):
    """A short run in a regular head sea (the ramp is short so that the hull moves)."""
    path = tmp_path_factory.mktemp("replay") / "run.mcap"
    sea = waves.regular(WAVE["height_m"], WAVE["period_s"], g=vessel.environment.g_m_s2)
    result = simulate(vessel, sea, RunOptions(duration_s=DURATION_S, ramp_s=1.0, progress=False),
                      log_path=path)
    return path, result


@pytest.fixture(scope="module")
def rrd(run_log, tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    assert replay.replay_to_rrd(run_log[0], path) == path
    return path


def test_rrd_has_the_entities_and_one_recording(rrd, run_log):
    reader = RrdReader(rrd)
    recordings = reader.recordings()
    assert [r.application_id for r in recordings] == [replay.APPLICATION_ID]
    entities = {c.entity_path for c in _chunks(rrd)}
    scene = {"/world", "/world/hull", "/world/hull/demihull_port", "/world/hull/demihull_starboard",
             "/world/hull/wet_deck", "/world/hull/bag", "/world/hull/bow_seal", "/world/water",
             "/world/bow_gap", "/world/stern_gap"}
    assert scene <= entities
    ds = read_log(run_log[0], groups=[SCALARS])
    # Grouped as the log says, which is the panel each subsystem declares for its channel.
    assert all(ds[c.name].attrs["subsystem"] == c.panel for c in LAYOUT.channels)
    plots = {f"/plots/{ds[name].attrs['subsystem']}/{name}" for name in LAYOUT.channel_names}
    assert plots <= entities
    # Every channel of the run has a subsystem of its own (none falls into "other").
    assert not any(e.startswith("/plots/other/") for e in entities)


def test_rrd_has_the_default_blueprint(rrd, vessel):
    blueprints = RrdReader(rrd).blueprints()
    assert len(blueprints) == 1
    views, eyes = {}, []
    for chunk in _chunks(rrd, store=blueprints[0]):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            # Each component is a list of one value per row.
            (kind,) = batch.column("ViewBlueprint:class_identifier").to_pylist()[0]
            (origin,) = batch.column("ViewBlueprint:space_origin").to_pylist()[0]
            views[origin.lstrip("/")] = kind
        if "EyeControls3D:position" in batch.schema.names:
            (position,) = batch.column("EyeControls3D:position").to_pylist()[0]
            (target,) = batch.column("EyeControls3D:look_target").to_pylist()[0]
            eyes.append((position, target))
    expected = {"world": "3D"} | {f"plots/{s}": "TimeSeries" for s in PANELS}
    assert views == expected
    # The 3-D camera looks forward along the cushion from astern, below the wet deck
    # (from above it the deck hides the bag) and inboard of the hulls (from outside
    # them a hull hides part of the bow finger row at the far end of the tunnel).
    assert len(eyes) == 1
    (x, y, z), (x_target, _, _) = eyes[0]
    hull, cushion = vessel.hull, vessel.cushion
    assert x < hull.x_aft_m < x_target
    assert 0.0 < z < cushion.wet_deck_height_m
    assert abs(y) < 0.5 * (hull.spacing_m - hull.beam_m)


def test_sim_time_is_a_duration_timeline_with_every_sample(rrd, run_log):
    ds = read_log(run_log[0], groups=[SCALARS])
    t, values = _temporal(rrd, "/plots/pressures/p_cushion", "Scalars:scalars")
    np.testing.assert_allclose(t, ds["time"].values, atol=1e-9)
    np.testing.assert_array_equal(np.array(values)[:, 0], ds["p_cushion"].values)
    batch = next(c for c in _chunks(rrd, "/world/hull") if not c.is_static).to_record_batch()
    assert str(batch.schema.field("sim_time").type) == "duration[ns]"


def test_hull_transform_moves_the_bow_by_heave_and_pitch(rrd, run_log, vessel):
    ds = read_log(run_log[0], groups=[SCALARS])
    t, quats = _temporal(rrd, "/world/hull", "Transform3D:quaternion")
    _, trans = _temporal(rrd, "/world/hull", "Transform3D:translation")
    i = int(np.argmax(np.abs(ds["pitch"].values)))  # the largest pitch of the run
    heave, pitch = float(ds["heave"][i]), float(ds["pitch"][i])
    assert abs(pitch) > 1e-3
    j = int(np.argmin(np.abs(t - float(ds["time"][i]))))
    qx, qy, qz, qw = quats[j][0]
    # Rotate the bow point (x_bow, 0, 0) by the quaternion, then translate.
    x_bow = (vessel.hull.x_aft_m + vessel.hull.length_m)
    v = np.array([x_bow, 0.0, 0.0])
    u, w = np.array([qx, qy, qz]), qw
    rotated = v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))
    bow = rotated + np.array(trans[j][0])
    # float32 storage: relative 1e-7 of 17.5 m.
    assert bow[2] == pytest.approx(heave - x_bow * math.sin(pitch), abs=1e-5)
    assert bow[0] == pytest.approx(x_bow * math.cos(pitch), abs=1e-5)
    # Bow down for positive pitch: the sign convention of docs/model.md (Conventions).
    assert (bow[2] - heave) * pitch < 0


def test_series_names_carry_units_and_the_pitch_sign(rrd):
    assert _static(rrd, "/plots/motions/pitch", "SeriesLines:names") == ["pitch [rad] (bow down +)"]
    assert _static(rrd, "/plots/pressures/p_cushion", "SeriesLines:names") == ["p_cushion [Pa]"]
    assert _static(rrd, "/plots/flows/q_leak_bow", "SeriesLines:names") == ["q_leak_bow [m^3/s]"]


def test_water_surface_is_the_logged_sea(rrd, run_log, vessel):
    """The mesh vertices are the regular wave summed independently (waves.elevation)."""
    ds = read_log(run_log[0], groups=[SCALARS])
    sea_meta = json.loads(ds.attrs["sea"])
    sea = waves.regular(WAVE["height_m"], WAVE["period_s"], g=vessel.environment.g_m_s2)
    t, vertices = _temporal(rrd, "/world/water", "Mesh3D:vertex_positions")
    j = t.size // 2
    xyz = np.array(vertices[j])
    expected = waves.elevation(sea, xyz[:, 0], t[j], float(sea_meta["speed_m_s"]), ramp_s=1.0)
    assert np.ptp(expected) > 0.3  # the surface is not flat along the hull
    np.testing.assert_allclose(xyz[:, 2], expected, atol=1e-5)
    # The strip covers both hulls and reaches past both ends.
    assert xyz[:, 0].min() < vessel.hull.x_aft_m and xyz[:, 0].max() > (vessel.hull.x_aft_m + vessel.hull.length_m)
    assert xyz[:, 1].max() > 0.5 * vessel.hull.spacing_m + 0.5 * vessel.hull.beam_m


def test_bow_gap_segment_has_the_logged_length(rrd, run_log):
    ds = read_log(run_log[0], groups=[SCALARS])
    t, strips = _temporal(rrd, "/world/bow_gap", "LineStrips3D:strips")
    lengths = np.array([s[0][0][2] - s[0][1][2] for s in strips])
    np.testing.assert_allclose(lengths, ds["gap_bow"].values, atol=1e-5)
    assert ds["gap_bow"].values.max() > 0.05


def test_meshes_are_at_the_equilibrium_pose(vessel):
    geometry = replay_scene.SceneGeometry.from_vessel(vessel, heave_eq_m=0.1, trim_eq_rad=0.01)
    vertices = geometry.meshes["demihull_port"][0]
    h, c = vessel.hull, vessel.cushion
    # y to port: the port hull lies at positive y, between the two hull sides.
    assert vertices[:, 1].min() == pytest.approx(0.5 * h.spacing_m - 0.5 * h.beam_m)
    assert vertices[:, 1].max() == pytest.approx(0.5 * h.spacing_m + 0.5 * h.beam_m)
    # Keel at the bow: design draft, raised by the heave, lowered by the bow-down trim.
    bow_keel = vertices[np.argmax(vertices[:, 0] - vertices[:, 2])]
    assert bow_keel[2] == pytest.approx(0.1 - (h.x_aft_m + h.length_m) * math.sin(0.01) - h.draft_m * math.cos(0.01))
    tip = geometry.bow_edge
    assert tip[2] == pytest.approx(0.1 + vessel.bow_seal.edge_height_m * math.cos(0.01)
                                   - c.x_fwd_m * math.sin(0.01))


def _enclosed_volume(vertices, triangles):
    """Volume [m3] of a drawn mesh, checked closed and outward once its faces' shared corners are merged."""
    merged, inverse = np.unique(np.round(vertices, 9), axis=0, return_inverse=True)
    t = inverse.reshape(-1)[triangles]
    t = t[(t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 2] != t[:, 0])]
    geo.check_closed_mesh(merged, t, "drawn mesh")
    p = merged[t]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum()) / 6.0


def test_a_box_hull_is_drawn_as_its_box(vessel, run_log, rrd):
    """ses35: each side hull and the wet deck are the 6-quad box they have always been, and logged as such."""
    geometry = replay_scene.SceneGeometry.from_vessel(vessel)
    h, c = vessel.hull, vessel.cushion
    x = (h.x_aft_m, h.x_aft_m + h.length_m)
    z_top = c.wet_deck_height_m + replay_scene.DECK_THICKNESS_M
    inner = 0.5 * (h.spacing_m - h.beam_m)
    boxes = {"demihull_port": (x, (inner, inner + h.beam_m), (-h.draft_m, z_top)),
             "demihull_starboard": (x, (-inner - h.beam_m, -inner), (-h.draft_m, z_top)),
             "wet_deck": (x, (-inner, inner), (c.wet_deck_height_m, z_top))}
    for name, bounds in boxes.items():
        vertices, normals, triangles, _ = geometry.meshes[name]
        assert vertices.shape == (24, 3) and triangles.shape == (12, 3)
        corners = {tuple(round(float(q), 9) for q in corner) for corner in itertools.product(*bounds)}
        assert {tuple(round(float(q), 9) for q in v) for v in vertices} == corners
        # Flat faces: every normal is an outward unit axis.
        centre = np.array([np.mean(b) for b in bounds])
        np.testing.assert_allclose(np.sort(np.abs(normals), axis=1), [[0.0, 0.0, 1.0]] * 24, atol=1e-12)
        assert np.all(np.einsum("ij,ij->i", normals, vertices - centre) > 0.0)
        size = [b[1] - b[0] for b in bounds]
        assert _enclosed_volume(vertices, triangles) == pytest.approx(np.prod(size), rel=1e-12)
    # The recording holds these meshes, at the run's equilibrium pose.
    eq = json.loads(read_log(run_log[0], groups=[SCALARS]).attrs["equilibrium"])
    heave, trim = float(eq["heave_m"]), float(eq["trim_rad"])
    assert heave != 0.0
    posed = replay_scene.SceneGeometry.from_vessel(vessel, heave, trim)
    logged = np.array(_static(rrd, "/world/hull/demihull_port", "Mesh3D:vertex_positions"))
    np.testing.assert_allclose(logged, posed.meshes["demihull_port"][0], atol=1e-5)


def test_a_wigley_hull_is_drawn_in_its_own_shape():
    """ses35w: the drawn side hulls lie on the Wigley surface, to within the table's station and level spacing."""
    wigley = load_vessel("ses35w")
    h, c = wigley.hull, wigley.cushion
    table = section_table(wigley)
    geometry = replay_scene.SceneGeometry.from_vessel(wigley)
    x_mid, x_fwd = h.x_aft_m + 0.5 * h.length_m, h.x_aft_m + h.length_m
    z_top = c.wet_deck_height_m + replay_scene.DECK_THICKNESS_M
    for name, side in (("demihull_port", 1.0), ("demihull_starboard", -1.0)):
        vertices, normals, triangles, _ = geometry.meshes[name]
        x, z = vertices[:, 0], vertices[:, 2]
        drawn = np.abs(vertices[:, 1] - side * 0.5 * h.spacing_m)     # from the hull's own centreplane
        # The half-breadth of a vertex is a mean of the true one over the cells next to it: within the
        # Wigley's least and greatest over half a station slice and one level cell either side of it.
        # The form is a product of a factor in x (greatest at midship) and one rising with z.
        x_lo = np.maximum(x - 0.5 * table.slice_m, h.x_aft_m) - x_mid
        x_hi = np.minimum(x + 0.5 * table.slice_m, x_fwd) - x_mid
        x_near = np.clip(0.0, x_lo, x_hi)
        z_lo, z_hi = np.maximum(z - table.dz_m, -h.draft_m), z + table.dz_m

        def true(xs, zs):
            return geo.wigley_half_breadth(xs, zs, h.length_m, h.beam_m, h.draft_m)

        far = np.where(np.abs(x_lo) > np.abs(x_hi), x_lo, x_hi)
        assert np.all(drawn >= true(far, z_lo) - 1e-9)
        assert np.all(drawn <= true(x_near, z_hi) + 1e-9)
        # Its ends: fine at the bow and the stern (the box drawing was the full beam there), full at midship.
        ends = np.isclose(np.abs(x - x_mid), 0.5 * h.length_m)
        assert 2.0 * drawn[ends].max() < 0.1 * h.beam_m
        assert 2.0 * drawn.max() == pytest.approx(h.beam_m, rel=1e-3)
        assert x.min() == pytest.approx(h.x_aft_m) and x.max() == pytest.approx(x_fwd)
        assert z.min() == pytest.approx(-h.draft_m) and z.max() == pytest.approx(z_top)
        # A closed hull holding the Wigley's volume: (4/9) L B T below the waterline, (2/3) L B above it.
        wigley_volume = h.length_m * h.beam_m * (4.0 / 9.0 * h.draft_m + 2.0 / 3.0 * z_top)
        assert _enclosed_volume(vertices, triangles) == pytest.approx(wigley_volume, rel=2e-3)
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    # The wet deck reaches the hulls' inner sides as they narrow towards the ends.
    deck = geometry.meshes["wet_deck"][0]
    at_bow = np.isclose(deck[:, 0], x_fwd)
    assert 0.5 * h.spacing_m - 0.05 * h.beam_m < np.abs(deck[at_bow, 1]).max() <= 0.5 * h.spacing_m
    assert np.abs(deck[:, 1]).min() == pytest.approx(0.5 * (h.spacing_m - h.beam_m), rel=1e-3)


def test_scene_is_thinned_but_plots_keep_every_sample(run_log, vessel, tmp_path):
    ds = read_log(run_log[0], groups=[SCALARS])
    path = tmp_path / "thin.rrd"
    rec = rr.RecordingStream(replay.APPLICATION_ID)
    rec.save(path)
    replay.build_recording(ds, vessel, rec, max_scene_frames=100)
    rec.flush()
    rec.disconnect()
    t_hull, _ = _temporal(path, "/world/hull", "Transform3D:quaternion")
    t_plot, _ = _temporal(path, "/plots/motions/heave", "Scalars:scalars")
    assert t_plot.size == ds.sizes["time"]
    assert 50 < t_hull.size <= 100
    np.testing.assert_allclose(t_hull, ds["time"].values[:: -(-ds.sizes["time"] // 100)], atol=1e-9)


def test_unmatched_sea_falls_back_to_the_logged_points(run_log, vessel, tmp_path):
    """A sea that does not reproduce the log is not drawn: the line through the log is."""
    ds = read_log(run_log[0], groups=[SCALARS])
    sea = json.loads(ds.attrs["sea"])
    sea["omega"] = json.dumps([w / 1.1 for w in json.loads(sea["omega"])])  # a longer period than ran
    ds.attrs["sea"] = json.dumps(sea)
    path = tmp_path / "fallback.rrd"
    rec = rr.RecordingStream(replay.APPLICATION_ID)
    rec.save(path)
    with pytest.warns(RuntimeWarning, match="logged wave elevations"):
        replay.build_recording(ds, vessel, rec)
    rec.flush()
    rec.disconnect()
    t, vertices = _temporal(path, "/world/water", "Mesh3D:vertex_positions")
    j = t.size // 2
    xyz = np.array(vertices[j])
    nodes = [vessel.cushion.x_aft_m, 0.0, vessel.cushion.x_fwd_m]
    logged = [float(ds[c][j]) for c in ("wave_stern_seal", "wave_cg", "wave_bow_seal")]
    np.testing.assert_allclose(xyz[:, 2], np.interp(xyz[:, 0], nodes, logged), atol=1e-5)


def test_live_rerun_saves_the_blocks_it_is_sent(run_log, vessel, tmp_path):
    _, result = run_log
    ds = result.traces
    rows = np.column_stack([ds[name].values for name in LAYOUT.channel_names])
    t = ds["time"].values
    path = tmp_path / "live.rrd"
    equilibrium = solve_equilibrium(assemble(vessel))
    sea = waves.regular(WAVE["height_m"], WAVE["period_s"], g=vessel.environment.g_m_s2)
    half = t.size // 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the exact sea must match the rows
        with replay.LiveRerun(vessel, equilibrium, sea, ramp_s=1.0, save_path=path) as live:
            live.send(t[:half], rows[:half])
            live.send(t[half:], rows[half:])
    times, values = _temporal(path, "/plots/motions/heave", "Scalars:scalars")
    np.testing.assert_allclose(times, t, atol=1e-9)
    np.testing.assert_array_equal(np.array(values)[:, 0], ds["heave"].values)
    assert len(RrdReader(path).blueprints()) == 1
    t_hull, _ = _temporal(path, "/world/hull", "Transform3D:translation")
    assert t_hull.size == t.size // 2 + 1  # 100 Hz rows, the scene at 50 Hz
    with pytest.raises(ValueError, match="rows of shape"):
        live.send(t[:3], rows[:3, :5])


def test_replay_mode_is_checked(run_log):
    with pytest.raises(ValueError, match="mode"):
        replay.replay(run_log[0], mode="print")


def _posed(xz, y, heave_m, trim_rad):
    """Points (..., 2) x, z of the vessel config at y, at the equilibrium pose: (..., 3)."""
    x, z = xz[..., 0], xz[..., 1]
    c, s = math.cos(trim_rad), math.sin(trim_rad)
    return np.stack([c * x + s * z, np.broadcast_to(y, x.shape), -s * x + c * z + heave_m], axis=-1)


def _stations(strips, n_stations):
    """(n, n_stations · k, 3) serpentine strips -> (n, n_stations, k, 3), each station forward."""
    st = np.asarray(strips).reshape(len(strips), n_stations, -1, 3).copy()
    st[:, 1::2] = st[:, 1::2, ::-1].copy()
    return st


def test_seal_strips_are_the_seal_points_at_the_equilibrium_pose(vessel):
    heave_eq, trim_eq = 0.1, 0.01
    geometry = replay_scene.SceneGeometry.from_vessel(vessel, heave_eq_m=heave_eq, trim_eq_rad=trim_eq)
    immersion, contact = np.array([0.0, 0.2]), np.array([0.0, 1.5])
    fingers, bag = geometry.seal_strips(immersion, contact)
    p = SealGeometry.from_vessel(vessel).points(immersion, contact).reshape(2, 7, 2)
    half = 0.5 * vessel.cushion.beam_m
    for strips, n, xz in ((fingers, replay_scene.FINGER_STATIONS, p[:, :3]),
                          (bag, replay_scene.BAG_STATIONS, p[:, 3:])):
        ys = np.linspace(-half, half, n)
        st = _stations(strips, n)
        assert st.shape == (2, n, xz.shape[1], 3)
        for i, y in enumerate(ys):
            np.testing.assert_allclose(st[:, i], _posed(xz, y, heave_eq, trim_eq), atol=1e-12)
    # At rest the centre finger's tip and the centre bag's lower edge are the gap tops.
    np.testing.assert_allclose(_stations(fingers, replay_scene.FINGER_STATIONS)[0, 4, 2], geometry.bow_edge)
    np.testing.assert_allclose(_stations(bag, replay_scene.BAG_STATIONS)[0, 1, 1], geometry.stern_edge)


def test_seal_outlines_are_the_logged_seal_shape(rrd, run_log, vessel):
    """The drawn outlines are the log's seal_shape group, at the equilibrium pose."""
    ds = read_log(run_log[0], groups=[SCALARS, SEAL_SHAPE])
    eq = json.loads(ds.attrs["equilibrium"])
    heave_eq, trim_eq = float(eq["heave_m"]), float(eq["trim_rad"])
    logged = np.column_stack([ds[n].values for n in SEAL_SHAPE_NAMES]).reshape(-1, 7, 2)
    # The run immerses the fingers and puts the bag on the water: the outlines move.
    assert np.ptp(logged[:, 2, 0]) > 0.05 and np.ptp(logged[:, 5, 0]) > 0.1
    t_seal = ds["time_seal_shape"].values
    half = 0.5 * vessel.cushion.beam_m
    for entity, n, xz in (("/world/hull/bow_seal", replay_scene.FINGER_STATIONS, logged[:, :3]),
                          ("/world/hull/bag", replay_scene.BAG_STATIONS, logged[:, 3:])):
        t, strips = _temporal(rrd, entity, "LineStrips3D:strips")
        j = np.searchsorted(t, t_seal - 1e-6)
        np.testing.assert_allclose(t[j], t_seal, atol=1e-9)  # a scene frame at every outline
        st = _stations([strips[i][0] for i in j], n)
        for i, y in enumerate(np.linspace(-half, half, n)):
            np.testing.assert_allclose(st[:, i], _posed(xz, y, heave_eq, trim_eq), atol=1e-5)


def test_plots_follow_the_subsystems_of_the_log(run_log, vessel, tmp_path):
    ds = read_log(run_log[0], groups=[SCALARS])
    ds["p_bag"].attrs["subsystem"] = "bag_air"  # the log's grouping wins over the table
    del ds["pitch"].attrs["subsystem"]  # none in the log: "other"
    ds["extra"] = ds["heave"].copy()
    ds["extra"].attrs = {"units": "m"}  # none either: "other"
    # built-in panels first, then the others in order of appearance (p_bag precedes the valves)
    assert replay._subsystems_of(ds) == [*PANEL_TITLES, "bag_air", "ride_control", "other"]
    path = tmp_path / "grouped.rrd"
    rec = rr.RecordingStream(replay.APPLICATION_ID)
    rec.save(path)
    replay.build_recording(ds, vessel, rec)
    rec.flush()
    rec.disconnect()
    entities = {c.entity_path for c in _chunks(path)}
    assert {"/plots/bag_air/p_bag", "/plots/motions/heave", "/plots/other/pitch", "/plots/other/extra"} <= entities
    assert "/plots/pressures/p_bag" not in entities
