"""Tests of ses_sim.mcap_log and ses_sim.log_channels: MCAP run logs of
Float64MultiArray CDR messages and foxglove.FrameTransform protobufs."""

import json
import os
import shutil
import struct
import subprocess
import time
import warnings

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Chunk, MessageIndex
from mcap.stream_reader import StreamReader, breakup_chunk

from ses_sim.config import load_vessel
from ses_sim.model import assemble
from ses_sim.log_channels import (
    DIAGNOSTICS_CHANNELS,
    HULL_POSE,
    SCALARS,
    SEAL_SHAPE_NAMES,
    PANEL_TITLES,
    RunLogWriter,
    SealGeometry,
    hull_pose,
    log_groups,
    pose_quaternions,
)
from ses_sim.mcap_log import (
    FRAME_SCHEMA_NAME,
    POSE_FIELDS,
    SCHEMA_NAME,
    SCHEMA_TEXT,
    LogFileError,
    LogWriter,
    frame_transform_records,
    read_log,
)

#: the ses35 layout: its channels are what a run logs
LAYOUT = assemble(load_vessel("ses35")).layout

NAMES = ["x", "z", "theta", "p_cushion"]
UNITS = ["m", "m", "rad", "Pa"]
META = {"vessel": {"toml": 'name = "demo"\n'}, "versions": {"ses_sim": "0.1.0"}}


def _write(path, n=1000, block=137, chunk_size=4096, seed=1):
    """Write ``n`` samples at 100 Hz in blocks; return times [s] and values."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    v = rng.standard_normal((n, len(NAMES)))
    with LogWriter(path, {"state": (NAMES, UNITS)}, META, chunk_size=chunk_size) as w:
        for k in range(0, n, block):
            w.write("state", t[k : k + block], v[k : k + block])
    return t, v


def _values(ds, names=NAMES):
    return np.stack([ds[name].values for name in names], axis=1)


def _ns(seconds):
    return np.rint(np.asarray(seconds) * 1e9).astype(np.int64)


def test_round_trip_bit_identical(tmp_path):
    path = tmp_path / "run.mcap"
    t, v = _write(path)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == len(t)
    assert len(summary.chunk_indexes) > 3  # several chunks, blocks split across them

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a closed log must not warn
        ds = read_log(path)
    assert list(ds.data_vars) == NAMES
    assert np.array_equal(_values(ds), v)  # bit-identical
    assert np.array_equal(_ns(ds["time"].values), _ns(t))
    assert ds["time"].attrs["units"] == "s"
    assert [ds[n].attrs["units"] for n in NAMES] == UNITS
    assert all(ds[n].attrs["group"] == "state" for n in NAMES)
    assert {k: json.loads(ds.attrs[k]) for k in META} == META


def test_groups_with_different_rates(tmp_path):
    path = tmp_path / "two.mcap"
    fast_t, slow_t = np.arange(50) * 0.01, np.arange(5) * 0.1
    fast_v, slow_v = np.random.default_rng(2).standard_normal((50, 2)), np.ones((5, 1))
    with LogWriter(path, {"fast": (["a", "b"], ["m", "s"]), "slow": (["c"], ["N"])},
                   chunk_size=256) as w:
        w.write("fast", fast_t[:20], fast_v[:20])
        w.write("slow", slow_t, slow_v)
        w.write("fast", fast_t[20:], fast_v[20:])
    ds = read_log(path)
    # The first group keeps ``time``; the slower one gets its own coordinate.
    assert np.array_equal(_ns(ds["time"]), _ns(fast_t))
    assert np.array_equal(_ns(ds["time_slow"]), _ns(slow_t))
    assert ds["a"].dims == ("time",) and ds["c"].dims == ("time_slow",)
    assert np.array_equal(_values(ds, ["a", "b"]), fast_v)
    only = read_log(path, groups=["slow"])
    assert list(only.data_vars) == ["c"] and only["c"].dims == ("time",)
    assert only["c"].attrs["units"] == "N"


def test_out_of_order_blocks_are_sorted(tmp_path):
    path = tmp_path / "order.mcap"
    t, v = np.arange(10) * 0.5, np.arange(40.0).reshape(10, 4)
    with LogWriter(path, {"state": (NAMES, UNITS)}) as w:
        w.write("state", t[5:], v[5:])
        w.write("state", t[:5], v[:5])
    ds = read_log(path)
    assert np.array_equal(_ns(ds["time"]), _ns(t))
    assert np.array_equal(_values(ds), v)


def test_message_layout_and_cdr_bytes(tmp_path):
    path = tmp_path / "one.mcap"
    values = np.array([[1.5, -2.0, np.pi, 1e5], [0.0, 1.0, 2.0, 3.0]])
    # 9999999.6 ns must round to 10 ms, not truncate.
    times = np.array([0.0, 0.0099999996])
    with LogWriter(path, {"state": (NAMES, UNITS)}) as w:
        w.write("state", times, values)
    with open(path, "rb") as f:
        msgs = list(make_reader(f).iter_messages())
    assert len(msgs) == 2
    schema, channel, message = msgs[0]
    assert (schema.name, schema.encoding) == (SCHEMA_NAME, "ros2msg")
    assert schema.data.decode() == SCHEMA_TEXT
    assert channel.topic == "/ses/state" and channel.message_encoding == "cdr"
    assert channel.metadata == {"names": ",".join(NAMES), "units": ",".join(UNITS)}
    assert [m.log_time for _, _, m in msgs] == [0, 10_000_000]
    assert [m.publish_time for _, _, m in msgs] == [0, 10_000_000]
    assert [m.sequence for _, _, m in msgs] == [0, 1]
    # Encapsulation (CDR LE), dim count, data_offset, length, pad to 8, float64s.
    expected = (bytes([0, 1, 0, 0]) + struct.pack("<III", 0, 0, 4) + bytes(4)
                + values[0].astype("<f8").tobytes())
    assert message.data == expected


def test_cdr_and_schema_match_rosbags(tmp_path):
    rosbags = pytest.importorskip("rosbags.typesys")
    store = rosbags.get_typestore(rosbags.Stores.ROS2_HUMBLE)
    text, _ = store.generate_msgdef(SCHEMA_NAME, ros_version=2)
    assert SCHEMA_TEXT == text
    path = tmp_path / "one.mcap"
    values = np.random.default_rng(3).standard_normal((3, 4))
    with LogWriter(path, {"state": (NAMES, UNITS)}) as w:
        w.write("state", np.arange(3.0), values)
    with open(path, "rb") as f:
        payloads = [m.data for _, _, m in make_reader(f).iter_messages()]
    msg_t = store.types[SCHEMA_NAME]
    layout_t = store.types["std_msgs/msg/MultiArrayLayout"]
    for row, payload in zip(values, payloads):
        ref = store.serialize_cdr(msg_t(layout=layout_t(dim=[], data_offset=0), data=row),
                                  SCHEMA_NAME)
        assert payload == bytes(ref)
        assert np.array_equal(store.deserialize_cdr(payload, SCHEMA_NAME).data, row)


def test_message_indexes_point_at_their_messages(tmp_path):
    path = tmp_path / "run.mcap"
    t, _ = _write(path, n=300, chunk_size=2048)
    seen = []
    by_offset = None  # message records of the last chunk, by offset in the chunk
    with open(path, "rb") as f:
        for record in StreamReader(f, emit_chunks=True).records:
            if isinstance(record, Chunk):
                by_offset, pos = {}, 0
                # The chunks hold only messages, in order: 9 + 22 header bytes each.
                for message in breakup_chunk(record, validate_crc=True):
                    by_offset[pos] = message
                    pos += 9 + 22 + len(message.data)
            elif isinstance(record, MessageIndex):
                for log_time, offset in record.records:
                    assert by_offset[offset].log_time == log_time
                    seen.append(log_time)
    assert sorted(seen) == list(_ns(t))


def test_unclosed_writer_reads_finished_chunks(tmp_path):
    """A run killed mid-way: the chunks already written read back, with a warning."""
    path = tmp_path / "killed.mcap"
    rng = np.random.default_rng(4)
    v = rng.standard_normal((510, 4))  # 20 full chunks of 25 samples, 10 pending
    w = LogWriter(path, {"state": (NAMES, UNITS)}, META, chunk_size=2048)
    w.write("state", np.arange(510) * 0.01, v)
    assert not path.exists()  # written beside the path until it ends
    (partial,) = tmp_path.glob("killed.*.partial.mcap")
    with pytest.warns(RuntimeWarning, match="incomplete"):
        ds = read_log(partial)
    n = ds.sizes["time"]
    assert n == 500
    assert np.array_equal(_values(ds), v[:n])
    assert json.loads(ds.attrs["vessel"]) == META["vessel"]
    w.close()
    w.close()  # idempotent
    assert np.array_equal(_values(read_log(path)), v) and not partial.exists()
    with pytest.raises(ValueError, match="closed"):
        w.write("state", np.zeros(1), np.zeros((1, 4)))


def test_cut_in_last_chunk_reads_the_earlier_chunks(tmp_path):
    path = tmp_path / "run.mcap"
    t, v = _write(path)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    last = max(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    n_before = sum(count for c in summary.chunk_indexes if c is not last
                   for count in [_chunk_message_count(path, c)])
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: last.chunk_start_offset + last.chunk_length // 2])
    with pytest.warns(RuntimeWarning, match="incomplete"):
        ds = read_log(cut)
    assert ds.sizes["time"] == n_before
    assert np.array_equal(_values(ds), v[:n_before])
    assert np.array_equal(_ns(ds["time"]), _ns(t[:n_before]))


def _chunk_message_count(path, chunk_index):
    with open(path, "rb") as f:
        f.seek(chunk_index.chunk_start_offset)
        record = next(StreamReader(f, skip_magic=True, emit_chunks=True).records)
    return len(breakup_chunk(record))


@pytest.mark.parametrize("n_cut", [10, 30, 200])
def test_finished_file_with_tail_cut_off(tmp_path, n_cut):
    """Cutting into the footer/summary loses no samples."""
    path = tmp_path / "run.mcap"
    _, v = _write(path)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:-n_cut])
    with pytest.warns(RuntimeWarning, match="incomplete"):
        ds = read_log(cut)
    assert np.array_equal(_values(ds), v)
    assert json.loads(ds.attrs["versions"]) == META["versions"]


def test_context_manager_closes_on_exception(tmp_path):
    path = tmp_path / "failed.mcap"
    with pytest.raises(RuntimeError, match="diverged"):
        with LogWriter(path, {"state": (NAMES, UNITS)}) as w:
            w.write("state", np.arange(3.0), np.ones((3, 4)))
            raise RuntimeError("diverged")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = read_log(path)
    assert ds.sizes["time"] == 3


def test_missing_and_corrupt_files(tmp_path):
    missing = tmp_path / "nope.mcap"
    with pytest.raises(FileNotFoundError, match="nope.mcap"):
        read_log(missing)
    text = tmp_path / "notes.mcap"
    text.write_text("hello, not an mcap file\n")
    with pytest.raises(ValueError, match="not an MCAP file.*notes.mcap"):
        read_log(text)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(LogFileError, match="empty.mcap"):
        read_log(empty)

    # A complete chunk with damaged bytes is corruption, not truncation: it is skipped,
    # with a warning naming the file and the time it held (its neighbours are read)
    path = tmp_path / "run.mcap"
    _write(path)
    with open(path, "rb") as f:
        first = make_reader(f).get_summary().chunk_indexes[0]
    data = bytearray(path.read_bytes())
    middle = first.chunk_start_offset + first.chunk_length // 2
    data[middle : middle + 8] = bytes(b ^ 0xFF for b in data[middle : middle + 8])
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.warns(RuntimeWarning, match="bad.mcap: a corrupt chunk was skipped"):
        damaged = read_log(bad)
    assert damaged.sizes["time"] < read_log(path).sizes["time"]
    with pytest.raises(LogFileError, match="no log group"):
        read_log(path, groups=["hull"])


def test_writer_rejects_bad_input(tmp_path):
    path = tmp_path / "x.mcap"
    with pytest.raises(ValueError, match="units"):
        LogWriter(path, {"state": (["a", "b"], ["m"])})
    with pytest.raises(ValueError, match="comma"):
        LogWriter(path, {"state": (["a,b"], ["m"])})
    with pytest.raises(ValueError, match="duplicated"):
        LogWriter(path, {"s1": (["a"], ["m"]), "s2": (["a"], ["m"])})
    with pytest.raises(ValueError, match="group name"):
        LogWriter(path, {"bad/name": (["a"], ["m"])})
    with pytest.raises(TypeError, match="str"):
        LogWriter(path, {"state": (["a"], ["m"])}, {"vessel": {"length": 30.0}})
    assert not path.exists()  # nothing created for a rejected configuration
    with LogWriter(path, {"state": (["a", "b"], ["m", "m"])}) as w:
        with pytest.raises(ValueError, match="shape"):
            w.write("state", np.arange(3.0), np.ones((3, 3)))
        with pytest.raises(ValueError, match=">= 0"):
            w.write("state", np.array([-1.0]), np.ones((1, 2)))
        with pytest.raises(KeyError, match="unknown"):
            w.write("hull", np.arange(1.0), np.ones((1, 2)))


def test_the_latest_time_a_log_takes_fits_its_uint64_nanoseconds(tmp_path):
    """Log times are uint64 nanoseconds, which end at 1.8e10 s: the writer takes times
    up to 2**34 s (1.7e10 s) and refuses later ones, instead of wrapping them."""
    path = tmp_path / "late.mcap"
    late = np.array([0.0, 2.0**34 - 1.0])
    with LogWriter(path, {"state": (["a"], ["m"])}) as w:
        w.write("state", late, np.ones((2, 1)))
        for too_late in (2.0**34, 1.9e10, 2.0**35 - 1.0):
            with pytest.raises(ValueError, match="< 17179869184 s"):
                w.write("state", np.array([too_late]), np.ones((1, 1)))
    with open(path, "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages()]
    # to float64's rounding of the time in seconds (a few µs at 1.7e10 s), not wrapped
    assert times[0] == 0 and abs(times[1] - (2**34 - 1) * 10**9) <= 1e-15 * 2**34 * 10**9


@pytest.mark.slow
def test_one_hour_at_100hz_is_fast(tmp_path):
    """360,000 samples of 30 channels: write and read well under 5 s each."""
    n, c = 360_000, 30
    names, units = [f"c{i}" for i in range(c)], ["m"] * c
    v = np.random.default_rng(5).standard_normal((n, c))
    t = np.arange(n) * 0.01
    path = tmp_path / "hour.mcap"
    start = time.perf_counter()
    with LogWriter(path, {"state": (names, units)}) as w:
        for k in range(0, n, 1000):
            w.write("state", t[k : k + 1000], v[k : k + 1000])
    t_write = time.perf_counter() - start
    start = time.perf_counter()
    ds = read_log(path)
    t_read = time.perf_counter() - start
    assert np.array_equal(_values(ds, names), v)
    assert t_write < 5.0 and t_read < 5.0, (t_write, t_read, os.path.getsize(path))


# ------------------------------------------------------------------ frame transforms


def _reference_frame_transform(t_ns, translation, quaternion, parent="world", child="hull"):
    """The same message built and serialised by protobuf itself."""
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform

    msg = FrameTransform(parent_frame_id=parent, child_frame_id=child)
    msg.timestamp.seconds, msg.timestamp.nanos = divmod(int(t_ns), 1_000_000_000)
    msg.translation.x, msg.translation.y, msg.translation.z = map(float, translation)
    (msg.rotation.x, msg.rotation.y, msg.rotation.z,
     msg.rotation.w) = map(float, quaternion)
    return msg


def _split_records(data, ends):
    ends = ends.astype(np.int64)
    return [data[a:b] for a, b in zip(np.concatenate([[0], ends[:-1]]), ends)]


def test_frame_transform_bytes_match_the_protobuf_serializer():
    """Every timestamp varint size (0 to 5 bytes for seconds and nanos)."""
    rng = np.random.default_rng(7)
    seconds = np.array([0, 0, 1, 127, 128, 16383, 16384, 2**21, 2**28, 2**34 - 1] * 3)
    nanos = np.array([0, 1, 127, 128, 2**14, 2**21, 2**28, 999_999_999, 10_000_000, 0] * 3)
    t_ns = (seconds * 1_000_000_000 + nanos).astype(np.uint64)
    n = t_ns.size
    translation = rng.standard_normal((n, 3))
    quaternion = rng.standard_normal((n, 4))
    data, ends = frame_transform_records(5, 40, t_ns, translation, quaternion, "world", "hull")
    records = _split_records(data, ends)
    assert sum(map(len, records)) == len(data)
    for k, record in enumerate(records):
        opcode, length, channel_id, sequence, log_time, publish_time = struct.unpack_from(
            "<BQHIQQ", record)
        assert (opcode, length, channel_id, sequence) == (0x05, len(record) - 9, 5, 40 + k)
        assert log_time == publish_time == t_ns[k]
        ref = _reference_frame_transform(t_ns[k], translation[k], quaternion[k])
        assert record[31:] == ref.SerializeToString(), k


def test_zero_doubles_parse_as_the_serializer_leaves_them_out():
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform

    t_ns = np.array([0, 20_000_000], dtype=np.uint64)
    translation, quaternion = hull_pose(np.array([0.0, 0.1]), np.array([0.0, -0.2]))
    data, ends = frame_transform_records(1, 0, t_ns, translation, quaternion, "world", "hull")
    for k, record in enumerate(_split_records(data, ends)):
        parsed = FrameTransform.FromString(record[31:])
        assert parsed == _reference_frame_transform(t_ns[k], translation[k], quaternion[k])


def test_pose_convention_bow_down_for_positive_pitch():
    """The logged rotation maps a hull point (x, 0, 0) to z = η3 − x sin η5."""
    from scipy.spatial.transform import Rotation

    heave, pitch = np.array([0.3, -0.2, 0.0]), np.array([0.05, -0.1, 0.7])
    translation, quaternion = hull_pose(heave, pitch)
    assert np.allclose(np.linalg.norm(quaternion, axis=1), 1.0)
    x = 12.0
    bow = Rotation.from_quat(quaternion).apply([x, 0.0, 0.0]) + translation  # xyzw
    assert np.allclose(bow[:, 2], heave - x * np.sin(pitch), atol=1e-12)
    assert np.allclose(bow[:, 0], x * np.cos(pitch), atol=1e-12)
    assert bow[0, 2] < heave[0]  # positive pitch puts the bow down
    assert np.array_equal(pose_quaternions(pitch), quaternion)


# ------------------------------------------------------------------ run logs


def _rows(n, seed=11):
    """Random output rows with plausible seal channels (immersion, contact >= 0)."""
    rng = np.random.default_rng(seed)
    rows = rng.standard_normal((n, LAYOUT.n_out))
    rows[:, LAYOUT.out("pitch")] *= 0.05
    rows[:, LAYOUT.out("bow_immersion")] = np.abs(rows[:, LAYOUT.out("bow_immersion")]) * 0.1
    rows[:, LAYOUT.out("bag_contact_length")] = np.abs(rows[:, LAYOUT.out("bag_contact_length")])
    return rows


@pytest.fixture(scope="module")
def run_log(tmp_path_factory, ses35):
    """A 25.03 s run log at 100 Hz, written in 10 s blocks like the run loop."""
    path = tmp_path_factory.mktemp("runlog") / "run.mcap"
    n, block = 2504, 1000
    t, rows = np.arange(n) * 0.01, _rows(n)
    seals = SealGeometry.from_vessel(ses35)
    meta = {"run": {"seed": "3"}, "hydro": {"sha256": "ab" * 32}}
    with RunLogWriter(path, meta, seals, LAYOUT.channels, log_rate_hz=100.0, seal_rate_hz=10.0,
                      chunk_size=1 << 16) as w:
        for k in range(0, n, block):
            w.write_block(t[k : k + block], rows[k : k + block])
            w.write_diagnostics(t[min(k + block, n) - 1], 0.25, 2000, 10.0)
    return path, t, rows, seals


def test_run_log_round_trip(run_log):
    path, t, rows, seals = run_log
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = read_log(path, poses=True)
    names = list(LAYOUT.channel_names)
    assert np.array_equal(_values(ds, names), rows)  # bit-identical, same index
    assert f"{HULL_POSE}_tz" not in read_log(path)  # poses only on request
    only = read_log(path, groups=[HULL_POSE])
    assert list(only.data_vars) == [f"{HULL_POSE}_{f}" for f in POSE_FIELDS]
    assert np.array_equal(_ns(ds["time"]), _ns(t))
    for ch in LAYOUT.channels:
        a = ds[ch.name].attrs
        assert (a["units"], a["long_name"], a["group"]) == (ch.units, ch.description, SCALARS)
        assert a["subsystem"] == ch.panel
    assert ds["heave"].attrs["subsystem"] == "motions"
    assert ds["f_radiation_pitch"].attrs["subsystem"] == "moments"

    # Pose at every sample, bit-identical to what hull_pose gives.
    translation, quaternion = hull_pose(rows[:, LAYOUT.out("heave")], rows[:, LAYOUT.out("pitch")])
    pose = np.stack([ds[f"{HULL_POSE}_{f}"].values for f in POSE_FIELDS], axis=1)
    assert ds[f"{HULL_POSE}_tz"].dims == ("time",)
    assert np.array_equal(pose, np.concatenate([translation, quaternion], axis=1))

    # Seal outlines at every 10th sample, counted across the blocks.
    every = slice(None, None, 10)
    assert np.array_equal(_ns(ds["time_seal_shape"]), _ns(t[every]))
    shapes = _values(ds, list(SEAL_SHAPE_NAMES))
    expected = seals.points(rows[every, LAYOUT.out("bow_immersion")], rows[every, LAYOUT.out("bag_contact_length")])
    assert np.array_equal(shapes, expected)

    # Diagnostics once per block, with cumulative counters.
    d = _values(ds, [c[0] for c in DIAGNOSTICS_CHANNELS])
    assert np.array_equal(_ns(ds["time_diagnostics"]), _ns([9.99, 19.99, 25.03]))
    assert np.array_equal(d[:, 1], [2000, 2000, 2000])
    assert np.array_equal(d[:, 3], [2000, 4000, 6000])
    assert np.allclose(d[:, 2], 40.0) and np.allclose(d[:, 4], [0.25, 0.5, 0.75])
    assert np.all(np.diff(d[:, 5]) > 0)  # log write time accumulates

    assert json.loads(ds.attrs["run"]) == {"seed": "3"}
    assert json.loads(ds.attrs["hydro"])["sha256"] == "ab" * 32
    log = json.loads(ds.attrs["log"])
    assert json.loads(log["seal_rate_hz"]) == 10.0


def test_logged_pose_decoded_by_protobuf_puts_the_bow_at_heave_minus_x_pitch(run_log):
    """Independent path: mcap's reader, the schema's FileDescriptorSet, protobuf."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    from scipy.spatial.transform import Rotation

    path, t, rows, _ = run_log
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        msgs = list(reader.iter_messages(topics=[f"/ses/{HULL_POSE}"]))
    schema = msgs[0][0]
    assert (schema.name, schema.encoding) == (FRAME_SCHEMA_NAME, "protobuf")
    assert msgs[0][1].message_encoding == "protobuf"
    pool = descriptor_pool.DescriptorPool()
    for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(file)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(FRAME_SCHEMA_NAME))
    decoded = [cls.FromString(m.data) for _, _, m in msgs]
    assert summary.statistics.channel_message_counts[msgs[0][1].id] == len(t)
    assert [m.log_time for _, _, m in msgs] == list(_ns(t))
    assert [p.timestamp.seconds * 10**9 + p.timestamp.nanos for p in decoded] == list(_ns(t))
    assert {(p.parent_frame_id, p.child_frame_id) for p in decoded} == {("world", "hull")}
    q = np.array([[p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w] for p in decoded])
    tr = np.array([[p.translation.x, p.translation.y, p.translation.z] for p in decoded])
    heave, pitch = rows[:, LAYOUT.out("heave")], rows[:, LAYOUT.out("pitch")]
    for x in (14.0, -14.0):
        point = Rotation.from_quat(q).apply([x, 0.0, 0.0]) + tr
        assert np.allclose(point[:, 2], heave - x * np.sin(pitch), rtol=0, atol=1e-12)


def test_log_groups_cover_every_channel_of_the_layout():
    names, units, extra = log_groups(LAYOUT.channels, LAYOUT.panel_titles)[SCALARS]
    assert names == list(LAYOUT.channel_names) and units == [c.units for c in LAYOUT.channels]
    assert extra["subsystems"].split(",") == [c.panel for c in LAYOUT.channels]
    titles = json.loads(extra["panel_titles"])
    # every panel a channel names is titled: the built-in ones and those a subsystem adds
    assert list(titles) == list(dict.fromkeys(c.panel for c in LAYOUT.channels))
    assert titles["ride_control"] == LAYOUT.panel_titles["ride_control"]
    assert all(titles[p] == t for p, t in PANEL_TITLES.items())


def test_seal_outline_geometry(ses35):
    seals = SealGeometry.from_vessel(ses35)
    cot = 1.0 / np.tan(np.radians(ses35.bow_seal.finger_angle_deg))
    p = seals.points(np.array([0.0, 0.2]), np.array([0.0, 1.5])).reshape(2, 7, 2)
    fe = (ses35.cushion.x_fwd_m, ses35.bow_seal.edge_height_m)
    # At rest the finger line runs from the wet deck to its tip at the cushion edge.
    assert np.allclose(p[0, 0], (fe[0] + (ses35.cushion.wet_deck_height_m - fe[1]) * cot,
                                 ses35.cushion.wet_deck_height_m))
    assert np.allclose(p[0, 1], fe) and np.allclose(p[0, 2], fe)
    # Immersed 0.2 m: it meets the water 0.2 cot τ forward; the finger keeps its length.
    assert np.allclose(p[1, 1], (fe[0] + 0.2 * cot, fe[1] + 0.2))
    length = lambda q: np.linalg.norm(q[0] - q[1]) + np.linalg.norm(q[1] - q[2])  # noqa: E731
    assert np.isclose(length(p[1]), length(p[0]))
    # The bag bottom lies on the water over the contact length, aft of its edge.
    assert np.isclose(p[1, 4, 0] - p[1, 5, 0], 1.5)
    assert p[1, 4, 1] == p[1, 5, 1] > ses35.stern_seal.edge_height_m
    assert np.isclose(p[1, 6, 0], ses35.hull.x_aft_m)


def test_frame_group_rejects_bad_input(tmp_path):
    path = tmp_path / "f.mcap"
    with pytest.raises(ValueError, match="frame ids"):
        LogWriter(path, {"state": (["a"], ["m"])}, frames={"pose": ("world",)})
    with pytest.raises(ValueError, match="frame group"):
        LogWriter(path, {"pose": (["a"], ["m"])}, frames={"pose": ("world", "hull")})
    with LogWriter(path, {"state": (["a"], ["m"])}, frames={"pose": ("world", "hull")}) as w:
        with pytest.raises(ValueError, match="quaternion"):
            w.write_frames("pose", np.zeros(2), np.zeros((2, 3)), np.zeros((2, 3)))
        with pytest.raises(KeyError, match="write_frames"):
            w.write("pose", np.zeros(1), np.zeros((1, 1)))
        with pytest.raises(KeyError, match="unknown frame group"):
            w.write_frames("state", np.zeros(1), np.zeros((1, 3)), np.zeros((1, 4)))


def _rerun():
    exe = shutil.which("rerun")
    if exe is None:
        pytest.skip("rerun CLI (rerun-sdk) not installed")
    pytest.importorskip("rerun")
    return exe


def test_rerun_converter_gives_scalars_and_a_moving_hull_frame(run_log, tmp_path):
    """``rerun mcap convert``: Scalars per sample, Transform3D world <- hull."""
    exe = _rerun()
    from rerun.chunk import RrdReader

    path, t, rows, _ = run_log
    rrd = tmp_path / "run.rrd"
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    subprocess.run([exe, "analytics", "disable"], capture_output=True, env=env)
    r = subprocess.run([exe, "mcap", "convert", str(path), "-o", str(rrd),
                        "--timeline-type", "duration"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    scalars, poses = {}, {}
    for chunk in RrdReader(rrd).stream():
        table = chunk.to_record_batch().to_pydict()
        if chunk.entity_path == f"/ses/{SCALARS}" and "Scalars:scalars" in table:
            for when, value in zip(table["message_log_time"], table["Scalars:scalars"]):
                scalars[when.value] = value
        if chunk.entity_path == f"/ses/{HULL_POSE}" and "Transform3D:quaternion" in table:
            for k, when in enumerate(table["message_log_time"]):
                poses[when.value] = (table["Transform3D:parent_frame"][k][0],
                                     table["Transform3D:child_frame"][k][0],
                                     table["Transform3D:translation"][k][0],
                                     table["Transform3D:quaternion"][k][0])
    # Every sample on a duration timeline in ns from the run start (not 1970 dates).
    assert sorted(scalars) == list(_ns(t)) and sorted(poses) == list(_ns(t))
    got = np.array([scalars[k] for k in _ns(t)])
    assert np.array_equal(got, rows)  # Rerun keeps the float64 scalars exactly
    parent, child, translation, quaternion = zip(*(poses[k] for k in _ns(t)))
    assert set(parent) == {"world"} and set(child) == {"hull"}
    expected_t, expected_q = hull_pose(rows[:, LAYOUT.out("heave")], rows[:, LAYOUT.out("pitch")])
    # Rerun stores the transform as float32.
    assert np.allclose(np.array(translation), expected_t, rtol=1e-6, atol=1e-7)
    assert np.allclose(np.array(quaternion), expected_q, rtol=1e-6, atol=1e-7)


def _chunk_offsets(path):
    """(start of body, length) of every chunk record of an MCAP file."""
    data = path.read_bytes()
    pos, out = 8, []
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if opcode == 0x06:
            out.append((pos + 9, length))
        pos += 9 + length
    return out


def test_one_flipped_byte_loses_one_chunk_only(tmp_path):
    """A corrupt chunk is skipped with a warning naming its time span; every intact chunk is read."""
    from ses_sim import load_vessel, waves
    from ses_sim.replay import replay_to_rrd
    from ses_sim.run import RunOptions, simulate

    path = tmp_path / "run.mcap"
    simulate(load_vessel("ses35"), waves.regular(0.3, 4.0), RunOptions(duration_s=200.0, progress=False),
             log_path=path)
    whole = read_log(path)
    chunks = _chunk_offsets(path)
    assert len(chunks) >= 5
    start, length = chunks[len(chunks) // 2]
    damaged = bytearray(path.read_bytes())
    damaged[start + length // 2] ^= 0xFF
    bad = tmp_path / "damaged.mcap"
    bad.write_bytes(bytes(damaged))
    with pytest.warns(RuntimeWarning, match=r"corrupt chunk was skipped.*samples from [0-9.]+ s to [0-9.]+ s are lost"):
        ds = read_log(bad)
    t_all, t_kept = whole.time.values, ds.time.values
    assert 0 < t_all.size - t_kept.size < t_all.size / 3  # one chunk's samples are gone, no more
    kept = np.isin(t_all, t_kept)
    np.testing.assert_array_equal(ds.heave.values, whole.heave.values[kept])
    # the lost samples are one contiguous span
    lost = np.flatnonzero(~kept)
    assert np.all(np.diff(lost) == 1)
    # and the replay reads the same way
    with pytest.warns(RuntimeWarning, match="corrupt chunk"):
        assert replay_to_rrd(bad, tmp_path / "damaged.rrd").stat().st_size > 0


def test_a_failed_log_leaves_a_log_another_writer_closed_at_the_path_since(tmp_path):
    """Two writers of one new path: the one that fails after the other closed does not replace its log."""
    path = tmp_path / "run.mcap"
    a = LogWriter(path, {"state": (NAMES, UNITS)}, META, chunk_size=2048)
    b = LogWriter(path, {"state": (NAMES, UNITS)}, META, chunk_size=2048)
    v = np.random.default_rng(5).standard_normal((300, 4))
    b.write("state", np.arange(300) * 0.01, v)
    a.write("state", np.arange(10) * 0.01, v[:10])
    b.close()
    a.abort()
    assert np.array_equal(_values(read_log(path)), v)  # b's complete log
    assert not list(tmp_path.glob("*partial*"))


def test_a_failure_inside_the_context_aborts_and_keeps_the_older_log(tmp_path):
    path = tmp_path / "run.mcap"
    t, v = _write(path)
    older = path.read_bytes()
    with pytest.raises(KeyboardInterrupt):
        with LogWriter(path, {"state": (NAMES, UNITS)}, META, chunk_size=2048) as w:
            w.write("state", np.arange(50) * 0.01, v[:50])
            raise KeyboardInterrupt
    assert path.read_bytes() == older and not list(tmp_path.glob("*partial*"))


def test_a_log_whose_rename_fails_stays_under_its_partial_name(tmp_path):
    """After a failure the path became a folder: the first error is the one raised, the log so far stays."""
    import warnings

    path = tmp_path / "run.mcap"
    w = LogWriter(path, {"state": (NAMES, UNITS)}, META, chunk_size=2048)
    v = np.random.default_rng(6).standard_normal((300, 4))
    w.write("state", np.arange(300) * 0.01, v)
    path.mkdir()
    (path / "x").write_text("not empty")  # a folder os.replace cannot take
    w.abort()
    assert path.is_dir()
    (partial,) = tmp_path.glob("run.*.partial.mcap")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert read_log(partial).sizes["time"] > 0


def test_a_chunk_s_records_are_taken_in_runs_of_one_channel_and_length():
    """The reader's record walk: consecutive messages of one channel and length form one run, a new
    channel or length (the pose messages' timestamp varints) starts another, and a record that
    overruns the chunk is corruption."""
    from mcap.exceptions import McapError

    from ses_sim.mcap_log.reader import _split_chunk

    def message(channel: int, length: int, fill: int) -> bytes:
        return struct.pack("<BQH", 5, length, channel) + bytes([fill]) * (length - 2)

    records = [message(1, 20, 1), message(1, 20, 2), message(2, 20, 3), message(1, 30, 4), message(1, 30, 5),
               message(1, 20, 6)]
    runs: dict = {}
    _split_chunk(memoryview(b"".join(records)), {}, {}, runs)
    assert {k: [(n, bytes(b)) for n, b in v] for k, v in runs.items()} == {
        1: [(20, records[0] + records[1]), (30, records[3] + records[4]), (20, records[5])],
        2: [(20, records[2])]}
    with pytest.raises(McapError, match="overruns"):
        _split_chunk(memoryview(b"".join(records) + struct.pack("<BQ", 5, 1000) + b"xx"), {}, {}, {})
