"""Run logs as MCAP files (docs/model.md, Logs).

One MCAP file per simulation run, written incrementally in zstd-compressed chunks.
Each logged sample of a channel group is one ROS 2 ``std_msgs/msg/Float64MultiArray``
message (CDR) on topic ``/ses/<group>``, so Foxglove and Rerun open the file as is.
The channel names and units of a group are in its MCAP channel metadata (keys
``names`` and ``units``, comma-separated, same order as the array elements; any
further keys given, e.g. ``subsystems``, are stored alongside); the run
configuration and versions are MCAP metadata records. A *frame group* carries
rigid-body poses as protobuf ``foxglove.FrameTransform`` messages on
``/ses/<group>``, which both viewers show as a moving frame.

Why not ``mcap.writer.Writer.add_message`` / ``McapReader.iter_messages``: they cost
about 6-10 us per message in Python, which for a 100 Hz log is comparable to the
integration itself. Here a whole block of samples becomes message records in one
numpy structured array, and reading decodes every message of a channel with one
``np.frombuffer``. The records other than messages are serialised with the record
classes of the ``mcap`` package, so the file layout follows the MCAP specification:
header, schemas, channels, metadata (outside chunks, so that even a truncated file
keeps them), then chunks each followed by its message indexes, and on
:meth:`LogWriter.close` the data end, the summary (schemas, channels, statistics,
chunk and metadata indexes, summary offsets) and the footer.

A run killed before :meth:`LogWriter.close` leaves a file without summary or footer;
:func:`read_log` still reads every chunk that was completely written, and warns.
"""

from __future__ import annotations

import json
import os
import re
import struct
import warnings
import zlib
from collections.abc import Sequence
from io import BytesIO
from types import TracebackType

import numpy as np
import xarray as xr
import zstandard
from mcap.data_stream import ReadDataStream, RecordBuilder
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from ses_sim.errors import SesSimError

__all__ = [
    "FRAME_SCHEMA_NAME",
    "LogFileError",
    "LogWriter",
    "POSE_FIELDS",
    "SCHEMA_NAME",
    "SCHEMA_TEXT",
    "frame_transform_records",
    "read_log",
]

MAGIC = b"\x89MCAP0\r\n"
SCHEMA_NAME = "std_msgs/msg/Float64MultiArray"
# Complete ros2msg definition: the root type, then each dependency after an
# 80 '=' line and "MSG: <package>/<Type>" (rosbag2 "message_definition_encoding";
# identical to what rosbags' generate_msgdef gives). Types are package-qualified so
# that no parser has to resolve a relative name.
SCHEMA_TEXT = (
    "std_msgs/MultiArrayLayout layout\n"
    "float64[] data\n"
    + "=" * 80
    + "\nMSG: std_msgs/MultiArrayLayout\n"
    "std_msgs/MultiArrayDimension[] dim\n"
    "uint32 data_offset\n"
    + "=" * 80
    + "\nMSG: std_msgs/MultiArrayDimension\n"
    "string label\n"
    "uint32 size\n"
    "uint32 stride\n"
)
TOPIC_PREFIX = "/ses/"
LIBRARY = "ses-sim mcap_log"

# CDR encapsulation header 00 01 00 00 (CDR, little endian), read as a LE uint32.
_CDR_LE = 0x0100
_GROUP_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")

FRAME_SCHEMA_NAME = "foxglove.FrameTransform"
#: Suffixes of the variables :func:`read_log` makes of a frame group ``<group>_<f>``:
#: translation [m] and rotation quaternion (x, y, z, w) [1].
POSE_FIELDS = ("tx", "ty", "tz", "qx", "qy", "qz", "qw")
# Bytes of a Message record before its payload: opcode, length, channel id,
# sequence, log time, publish time.
_MSG_HEAD = 1 + 8 + 2 + 4 + 8 + 8
_MSG_HEAD_DTYPE = np.dtype(
    [
        ("opcode", "u1"),
        ("length", "<u8"),
        ("channel_id", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)
# Protobuf wire tags (field number << 3 | wire type) of foxglove.FrameTransform:
# timestamp = 1, parent_frame_id = 2, child_frame_id = 3 (length-delimited),
# translation = 4 (Vector3 x, y, z = 1..3, doubles), rotation = 5 (Quaternion
# x, y, z, w = 1..4, doubles); Timestamp seconds = 1, nanos = 2 (varints).
_PB_TIMESTAMP, _PB_SECONDS, _PB_NANOS = 0x0A, 0x08, 0x10
_PB_DOUBLE_TAGS = (0x09, 0x11, 0x19, 0x21)
# Varint widths kept for the timestamp: 5 bytes hold 2**35 s (1089 years) and any
# nanos < 1e9.
_VARINT_MAX = 5
_MAX_SECONDS = 1 << 35
# A varint needs k + 1 bytes from 2**(7 k) on.
_VARINT_LIMITS = np.array([1 << (7 * k) for k in range(1, _VARINT_MAX)], dtype=np.uint64)


def _frame_tail(parent: str, child: str) -> np.ndarray:
    """Constant part of a FrameTransform payload after its timestamp.

    The frame ids are fixed per channel and every double is written, also when it
    is zero (proto3 parsers read an explicit 0.0 as the default), so this part has a
    fixed size and the doubles sit at fixed offsets from the end of the record.

    Returns
    -------
    numpy.ndarray
        0-d structured array: ``ids`` (the two string fields), the Vector3 and
        Quaternion field headers ``t_head``/``q_head``, and per double of
        :data:`POSE_FIELDS` its tag ``k_<f>`` and its little-endian value ``<f>``
        (zero here).
    """
    ids = b"".join(
        bytes([tag, len(text.encode())]) + text.encode()
        for tag, text in ((0x12, parent), (0x1A, child))
    )
    fields: list[tuple] = [("ids", "u1", (len(ids),)), ("t_head", "u1", (2,))]
    for i, f in enumerate(POSE_FIELDS):
        if i == 3:
            fields.append(("q_head", "u1", (2,)))
        fields += [(f"k_{f}", "u1"), (f, "<f8")]
    tail = np.zeros((), dtype=np.dtype(fields))
    tail["ids"] = np.frombuffer(ids, dtype="u1")
    tail["t_head"] = (0x22, 3 * 9)
    tail["q_head"] = (0x2A, 4 * 9)
    for f, tag in zip(POSE_FIELDS, _PB_DOUBLE_TAGS[:3] + _PB_DOUBLE_TAGS):
        tail[f"k_{f}"] = tag
    return tail


def _varint_bytes(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Protobuf varint encoding of non-negative integers below 2**35.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``(n, _VARINT_MAX)`` uint8 bytes (valid up to each row's length) and the
        ``(n,)`` minimal lengths [bytes].
    """
    v = values.astype(np.uint64)
    length = 1 + np.searchsorted(_VARINT_LIMITS, v, side="right")
    out = np.empty((v.size, _VARINT_MAX), dtype=np.uint8)
    for k in range(_VARINT_MAX):
        # Low 7 bits of the group, and the continuation bit on all but the last.
        out[:, k] = (v >> np.uint64(7 * k)).astype(np.uint8) & 0x7F
        out[:, k] |= (length > k + 1).astype(np.uint8) << 7
    return out, length


def frame_transform_records(
    channel_id: int,
    first_sequence: int,
    log_time_ns: np.ndarray,
    translation: np.ndarray,
    quaternion: np.ndarray,
    parent: str,
    child: str,
) -> tuple[bytes, np.ndarray]:
    """MCAP Message records of ``foxglove.FrameTransform`` protobufs, built in bulk.

    Byte for byte what ``FrameTransform.SerializeToString`` gives when no double is
    zero (the serializer leaves zero doubles out; here they are written, which
    parsers read the same). The timestamp is the log time.

    Parameters
    ----------
    channel_id : int
        MCAP channel id of the records.
    first_sequence : int
        Sequence number of the first record.
    log_time_ns : numpy.ndarray
        ``(n,)`` uint64 log times [ns], below 2**35 s.
    translation : numpy.ndarray
        ``(n, 3)`` translation of the child frame origin in the parent frame [m].
    quaternion : numpy.ndarray
        ``(n, 4)`` rotation from child to parent frame, (x, y, z, w) [1].
    parent, child : str
        Frame ids.

    Returns
    -------
    (bytes, numpy.ndarray)
        The records back to back, and the ``(n,)`` uint64 offset of the end of each
        record [bytes] (the timestamp varints make the records differ in size).
    """
    n = log_time_ns.size
    seconds, nanos = np.divmod(log_time_ns.astype(np.uint64), np.uint64(1_000_000_000))
    s_bytes, s_len = _varint_bytes(seconds)
    n_bytes, n_len = _varint_bytes(nanos)
    # proto3 leaves zero scalars out, as the reference serializer does.
    s_len[seconds == 0] = 0
    n_len[nanos == 0] = 0
    ts_len = (s_len > 0) * (1 + s_len) + (n_len > 0) * (1 + n_len)
    tail = _frame_tail(parent, child)
    payload = 2 + ts_len + tail.dtype.itemsize

    # Every record is laid out at its widest in one row of bytes; a mask then drops
    # the varint bytes a record does not use, and boolean indexing concatenates the
    # rows. Columns: message head, timestamp head (2), seconds tag and varint,
    # nanos tag and varint, tail.
    c_ts = _MSG_HEAD
    c_s = c_ts + 3
    c_n = c_s + _VARINT_MAX + 1
    c_tail = c_n + _VARINT_MAX
    width = c_tail + tail.dtype.itemsize
    rows = np.empty((n, width), dtype=np.uint8)
    rows[:, c_tail:] = tail.reshape(1).view(np.uint8)
    head = np.empty(n, dtype=_MSG_HEAD_DTYPE)
    head["opcode"] = Opcode.MESSAGE
    head["length"] = _MSG_HEAD - 9 + payload
    head["channel_id"] = channel_id
    head["sequence"] = np.arange(n, dtype=np.uint64) + first_sequence
    head["log_time"] = log_time_ns
    head["publish_time"] = log_time_ns
    rows[:, :c_ts] = head.view(np.uint8).reshape(n, _MSG_HEAD)
    rows[:, c_ts] = _PB_TIMESTAMP
    rows[:, c_ts + 1] = ts_len
    rows[:, c_s - 1] = _PB_SECONDS
    rows[:, c_s : c_s + _VARINT_MAX] = s_bytes
    rows[:, c_n - 1] = _PB_NANOS
    rows[:, c_n : c_n + _VARINT_MAX] = n_bytes
    values = np.concatenate([translation, quaternion], axis=1).astype("<f8")
    for i, f in enumerate(POSE_FIELDS):
        at = c_tail + tail.dtype.fields[f][1]
        rows[:, at : at + 8] = values[:, i : i + 1].view(np.uint8)

    col = np.arange(_VARINT_MAX)
    keep = np.ones((n, width), dtype=bool)
    keep[:, c_s - 1] = s_len > 0
    keep[:, c_s : c_s + _VARINT_MAX] = col < s_len[:, None]
    keep[:, c_n - 1] = n_len > 0
    keep[:, c_n : c_n + _VARINT_MAX] = col < n_len[:, None]
    return rows[keep].tobytes(), np.cumsum(_MSG_HEAD + payload, dtype=np.uint64)


def _frame_descriptor_set() -> bytes:
    """``foxglove.FrameTransform`` as a serialised FileDescriptorSet (its file and
    the files it imports), the MCAP ``protobuf`` schema encoding."""
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
    from google.protobuf.descriptor_pb2 import FileDescriptorSet

    fds = FileDescriptorSet()
    seen: set[str] = set()

    def add(file_descriptor) -> None:
        # Dependencies first, each once, as protobuf's descriptor pool needs them.
        for dep in file_descriptor.dependencies:
            if dep.name not in seen:
                seen.add(dep.name)
                add(dep)
        file_descriptor.CopyToProto(fds.file.add())

    add(FrameTransform.DESCRIPTOR.file)
    return fds.SerializeToString()


class LogFileError(SesSimError, ValueError):
    """A log file is not an MCAP file, or not one written by :class:`LogWriter`."""


def _record_dtype(n_channels: int) -> np.dtype:
    """Packed layout of one MCAP Message record holding a Float64MultiArray.

    Parameters
    ----------
    n_channels : int
        Number of float64 elements in ``data``.

    Returns
    -------
    numpy.dtype
        Structured dtype, unaligned, whose itemsize is the full record size [bytes].
    """
    return np.dtype(
        _MSG_HEAD_DTYPE.descr
        + [
            # The CDR payload: encapsulation, dim count 0, data_offset 0, data
            # length, then 4 bytes of padding so that the float64s sit 8-aligned
            # relative to the end of the encapsulation header, as CDR aligns.
            ("cdr", "<u4", (5,)),
            ("data", "<f8", (n_channels,)),
        ]
    )


def _serialise(record) -> bytes:
    """Bytes of one MCAP record (an instance of an ``mcap.records`` class)."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


def _check_str_dict(name: str, data: dict[str, str]) -> None:
    if not isinstance(name, str) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in data.items()
    ):
        raise TypeError(f"metadata {name!r}: the name, keys and values must be str")


class LogWriter:
    """Incremental writer of one run log.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; overwritten.
    groups : dict of str to (sequence of str, sequence of str) or (..., ..., dict)
        Group name -> (channel names, channel units[, further channel metadata]).
        A group name is a letter then letters, digits or ``_``; it becomes topic
        ``/ses/<group>``. Channel names must be unique over all groups, and neither
        names nor units may contain commas. The optional dict of str to str is
        stored in the channel metadata next to ``names`` and ``units``.
    metadata : dict of str to dict of str to str, optional
        Metadata records to write at once, e.g. ``{"vessel": {"toml": text}}``.
    chunk_size : int, optional
        Uncompressed chunk size [bytes] at which a chunk is compressed and written.
        Samples still in the unfinished chunk are lost if the process dies.
    frames : dict of str to (str, str), optional
        Frame groups: group name -> (parent frame id, child frame id), written with
        :meth:`write_frames` as ``foxglove.FrameTransform`` on ``/ses/<group>``.
    compression_level : int, optional
        zstd level of the chunks. The default 1 compresses float64 samples about as
        well as level 3 at about twice the speed (benchmarks/bench_log.py).

    Notes
    -----
    Use as a context manager: the log is closed (summary and footer written) also
    when the run raises, so a run failing half-way leaves a complete file.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        groups: dict[str, tuple],
        metadata: dict[str, dict[str, str]] | None = None,
        chunk_size: int = 1 << 20,
        frames: dict[str, tuple[str, str]] | None = None,
        compression_level: int = 1,
    ) -> None:
        frames = dict(frames or {})
        if not groups:
            raise ValueError("LogWriter needs at least one channel group")
        if chunk_size <= 0:
            raise ValueError(f"chunk_size must be positive, got {chunk_size}")
        seen: set[str] = set()
        extras: dict[str, dict[str, str]] = {}
        for group, spec in groups.items():
            names, units, *rest = spec
            extra = rest[0] if rest else {}
            if not _GROUP_RE.match(group):
                raise ValueError(f"invalid group name {group!r}")
            if len(names) == 0 or len(names) != len(units):
                raise ValueError(
                    f"group {group!r}: need as many units as names (and at least one)"
                )
            for text in (*names, *units):
                if "," in text:
                    raise ValueError(f"group {group!r}: comma in {text!r}")
            for name in names:
                if name in seen or name == "time" or name.startswith("time_"):
                    raise ValueError(f"group {group!r}: channel name {name!r} is "
                                     "duplicated or reserved for a time coordinate")
                seen.add(name)
            _check_str_dict(group, extra)
            if {"names", "units"} & set(extra):
                raise ValueError(f"group {group!r}: names and units are given apart")
            extras[group] = dict(extra)
        for group, ids in frames.items():
            if not _GROUP_RE.match(group) or group in groups:
                raise ValueError(f"invalid or duplicated frame group name {group!r}")
            if len(ids) != 2 or not all(
                isinstance(i, str) and 0 < len(i.encode()) < 128 for i in ids
            ):
                raise ValueError(f"frame group {group!r}: need (parent, child) frame "
                                 "ids of 1 to 127 bytes")
        for name, data in (metadata or {}).items():
            _check_str_dict(name, data)

        self._chunk_size = chunk_size
        self._compressor = zstandard.ZstdCompressor(level=compression_level)
        # A file already at the path (an older log) is replaced only when the new one is
        # complete: until close() the log is written beside it. A new path is written
        # directly, so that a run killed half-way leaves a readable log there.
        self._path = os.fspath(path)
        self._writing = self._path
        if os.path.exists(self._path):
            head, tail = os.path.split(self._path)
            self._writing = os.path.join(head, f".{tail}.{os.getpid()}.partial")
        self._file = open(self._writing, "wb")
        self._closed = False
        # Per group: channel id, record dtype, samples written so far.
        self._ids: dict[str, int] = {}
        self._dtypes: dict[str, np.dtype] = {}
        self._frames = frames
        self._sequence: dict[str, int] = {}
        self._schemas = [
            Schema(id=1, name=SCHEMA_NAME, encoding="ros2msg", data=SCHEMA_TEXT.encode())
        ]
        if frames:
            self._schemas.append(Schema(id=2, name=FRAME_SCHEMA_NAME, encoding="protobuf",
                                        data=_frame_descriptor_set()))
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._message_counts: dict[int, int] = {}
        self._t_min: int | None = None
        self._t_max = 0
        self._reset_chunk()

        self._file.write(MAGIC)
        self._file.write(_serialise(Header(profile="", library=LIBRARY)))
        for schema in self._schemas:
            self._file.write(_serialise(schema))
        specs = [
            (group, "cdr", 1, {"names": ",".join(spec[0]), "units": ",".join(spec[1]),
                               **extras[group]})
            for group, spec in groups.items()
        ] + [
            (group, "protobuf", 2, {"parent_frame_id": parent, "child_frame_id": child})
            for group, (parent, child) in frames.items()
        ]
        for channel_id, (group, encoding, schema_id, meta) in enumerate(specs, start=1):
            channel = Channel(
                id=channel_id,
                topic=TOPIC_PREFIX + group,
                message_encoding=encoding,
                schema_id=schema_id,
                metadata=meta,
            )
            self._channels.append(channel)
            self._file.write(_serialise(channel))
            self._ids[group] = channel_id
            if encoding == "cdr":
                self._dtypes[group] = _record_dtype(len(groups[group][0]))
            self._sequence[group] = 0
            self._message_counts[channel_id] = 0
        for name, data in (metadata or {}).items():
            self.add_metadata(name, data)
        # Even a run killed before its first chunk leaves the channels and metadata.
        self._file.flush()

    def _reset_chunk(self) -> None:
        self._parts: list[bytes] = []
        self._size = 0
        # Per channel id: (log times [ns], offsets in the chunk [bytes]) per part.
        self._index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}

    def _log_times(self, group: str, time_s: np.ndarray, n_rows: int) -> np.ndarray:
        """Checked log times [ns] of a block of ``n_rows`` samples."""
        if self._closed:
            raise ValueError("write on a closed LogWriter")
        time_s = np.asarray(time_s, dtype=np.float64).reshape(-1)
        if time_s.size != n_rows:
            raise ValueError(f"group {group!r}: {time_s.size} times for {n_rows} samples")
        if time_s.size and not (
            np.all(np.isfinite(time_s)) and time_s.min() >= 0.0
            and time_s.max() < _MAX_SECONDS
        ):
            raise ValueError(f"group {group!r}: times must be finite, >= 0 and "
                             f"< {_MAX_SECONDS} s")
        return np.rint(time_s * 1e9).astype(np.uint64)

    def write(self, group: str, time_s: np.ndarray, values: np.ndarray) -> None:
        """Append a block of samples of one group.

        Parameters
        ----------
        group : str
            Group name given to the constructor.
        time_s : numpy.ndarray
            ``(n_samples,)`` sim times from run start [s], >= 0; stored rounded to
            integer nanoseconds.
        values : numpy.ndarray
            ``(n_samples, n_channels)`` values in the group's channel order and
            units.
        """
        if group not in self._dtypes:
            hint = ": a frame group, use write_frames" if group in self._frames else (
                f"; known: {list(self._dtypes)}")
            raise KeyError(f"unknown log group {group!r}{hint}")
        values = np.asarray(values, dtype=np.float64)
        dtype = self._dtypes[group]
        n_channels = dtype["data"].shape[0]
        if values.ndim != 2 or values.shape[1] != n_channels:
            raise ValueError(f"group {group!r}: values of shape {values.shape}, "
                             f"expected (n, {n_channels})")
        log_time = self._log_times(group, time_s, values.shape[0])
        n = log_time.size
        if n == 0:
            return
        rec = np.empty(n, dtype=dtype)
        rec["opcode"] = Opcode.MESSAGE
        rec["length"] = dtype.itemsize - 9
        rec["channel_id"] = self._ids[group]
        rec["sequence"] = np.arange(n, dtype=np.uint64) + self._sequence[group]
        rec["log_time"] = log_time
        rec["publish_time"] = log_time
        rec["cdr"] = (_CDR_LE, 0, 0, n_channels, 0)
        rec["data"] = values
        ends = np.arange(1, n + 1, dtype=np.uint64) * np.uint64(dtype.itemsize)
        self._append(group, log_time, rec.tobytes(), ends)

    def write_frames(
        self,
        group: str,
        time_s: np.ndarray,
        translation: np.ndarray,
        quaternion: np.ndarray,
    ) -> None:
        """Append a block of poses of one frame group.

        Parameters
        ----------
        group : str
            Frame group name given to the constructor.
        time_s : numpy.ndarray
            ``(n,)`` sim times from run start [s], >= 0; also the message timestamp.
        translation : numpy.ndarray
            ``(n, 3)`` child frame origin in the parent frame [m].
        quaternion : numpy.ndarray
            ``(n, 4)`` rotation from the child to the parent frame, (x, y, z, w).
        """
        if group not in self._frames:
            raise KeyError(f"unknown frame group {group!r}; known: {list(self._frames)}")
        translation = np.asarray(translation, dtype=np.float64)
        quaternion = np.asarray(quaternion, dtype=np.float64)
        n = translation.shape[0] if translation.ndim == 2 else -1
        if translation.shape != (n, 3) or quaternion.shape != (n, 4):
            raise ValueError(f"frame group {group!r}: translation {translation.shape} "
                             f"and quaternion {quaternion.shape}, expected (n, 3), (n, 4)")
        log_time = self._log_times(group, time_s, n)
        if n == 0:
            return
        parent, child = self._frames[group]
        data, ends = frame_transform_records(
            self._ids[group], self._sequence[group], log_time, translation, quaternion,
            parent, child,
        )
        self._append(group, log_time, data, ends)

    def _append(self, group: str, log_time: np.ndarray, data: bytes, ends: np.ndarray) -> None:
        """Add message records to the pending chunk, writing chunks as they fill.

        Parameters
        ----------
        group : str
            Group of the records.
        log_time : numpy.ndarray
            ``(n,)`` log times [ns].
        data : bytes
            The ``n`` records back to back.
        ends : numpy.ndarray
            ``(n,)`` uint64 end offset of each record in ``data`` [bytes].
        """
        n = log_time.size
        channel_id = self._ids[group]
        self._sequence[group] += n
        self._message_counts[channel_id] += n
        t_lo, t_hi = int(log_time.min()), int(log_time.max())
        self._t_min = t_lo if self._t_min is None else min(self._t_min, t_lo)
        self._t_max = max(self._t_max, t_hi)
        starts = np.concatenate([np.zeros(1, dtype=np.uint64), ends[:-1]])

        # Split the block so that each chunk just reaches chunk_size.
        start = 0
        while start < n:
            base = int(starts[start])
            room = self._chunk_size - self._size
            # The first record ending at or past the room closes the chunk.
            stop = min(n, start + 1 + int(np.searchsorted(ends[start:] - base, room)))
            offsets = starts[start:stop] - base + np.uint64(self._size)
            self._index.setdefault(channel_id, []).append((log_time[start:stop], offsets))
            self._parts.append(data[base : int(ends[stop - 1])])
            self._size += int(ends[stop - 1]) - base
            start = stop
            if self._size >= self._chunk_size:
                self._write_chunk()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write one MCAP metadata record.

        Parameters
        ----------
        name : str
            Record name, e.g. ``"vessel"``; a later record of the same name wins in
            :func:`read_log`.
        data : dict of str to str
            Key-value pairs.
        """
        if self._closed:
            raise ValueError("add_metadata on a closed LogWriter")
        _check_str_dict(name, data)
        blob = _serialise(Metadata(name=name, metadata=dict(data)))
        self._metadata_indexes.append(
            MetadataIndex(offset=self._file.tell(), length=len(blob), name=name)
        )
        self._file.write(blob)

    def _write_chunk(self) -> None:
        """Compress the pending messages into a Chunk record and its message indexes."""
        if not self._parts:
            return
        data = b"".join(self._parts)
        times = [t for parts in self._index.values() for t, _ in parts]
        t_start = int(min(t.min() for t in times))
        t_end = int(max(t.max() for t in times))
        compressed = self._compressor.compress(data)
        chunk_start = self._file.tell()
        blob = _serialise(
            Chunk(
                compression="zstd",
                data=compressed,
                message_start_time=t_start,
                message_end_time=t_end,
                uncompressed_crc=zlib.crc32(data),
                uncompressed_size=len(data),
            )
        )
        self._file.write(blob)
        index_start = self._file.tell()
        index_offsets: dict[int, int] = {}
        for channel_id, parts in self._index.items():
            index_offsets[channel_id] = self._file.tell()
            self._file.write(_message_index(channel_id, parts))
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=t_start,
                message_end_time=t_end,
                chunk_start_offset=chunk_start,
                chunk_length=len(blob),
                message_index_offsets=index_offsets,
                message_index_length=self._file.tell() - index_start,
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        # Hand the chunk to the OS now: a killed process keeps every finished chunk.
        self._file.flush()
        self._reset_chunk()

    def close(self) -> None:
        """Write the last chunk, the summary and the footer, and close the file.

        Calling it again does nothing.
        """
        if self._closed:
            return
        self._closed = True
        try:
            self._write_chunk()
            self._file.write(_serialise(DataEnd(data_section_crc=0)))
            self._write_summary()
        finally:
            self._file.close()
        if self._writing != self._path:
            os.replace(self._writing, self._path)

    def abort(self) -> None:
        """Stop writing after a failure: an older log at the path stays as it was.

        The partial file beside it is removed; a log written directly (to a new path)
        is closed and kept, readable up to its last complete chunk.
        """
        if self._closed:
            return
        self._closed = True
        self._file.close()
        if self._writing != self._path:
            os.unlink(self._writing)

    def _write_summary(self) -> None:
        summary_start = self._file.tell()
        statistics = Statistics(
            message_count=sum(self._message_counts.values()),
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=0,
            metadata_count=len(self._metadata_indexes),
            chunk_count=len(self._chunk_indexes),
            message_start_time=self._t_min or 0,
            message_end_time=self._t_max,
            channel_message_counts=self._message_counts,
        )
        groups = [
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        summary = bytearray()
        offsets = []
        for opcode, records in groups:
            if records:
                group_start = summary_start + len(summary)
                summary += b"".join(_serialise(r) for r in records)
                offsets.append(
                    SummaryOffset(
                        group_opcode=opcode,
                        group_start=group_start,
                        group_length=summary_start + len(summary) - group_start,
                    )
                )
        offset_start = summary_start + len(summary)
        summary += b"".join(_serialise(o) for o in offsets)
        # The footer CRC covers the summary and the footer up to its CRC field.
        footer_head = struct.pack(
            "<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, offset_start
        )
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._file.write(summary)
        self._file.write(
            _serialise(
                Footer(
                    summary_start=summary_start,
                    summary_offset_start=offset_start,
                    summary_crc=crc,
                )
            )
        )
        self._file.write(MAGIC)

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _message_index(channel_id: int, parts: list[tuple[np.ndarray, np.ndarray]]) -> bytes:
    """MessageIndex record: (log time, offset) pairs sorted by log time."""
    times = np.concatenate([t for t, _ in parts])
    offsets = np.concatenate([o for _, o in parts])
    order = np.argsort(times, kind="stable")
    entries = np.empty((times.size, 2), dtype="<u8")
    entries[:, 0] = times[order]
    entries[:, 1] = offsets[order]
    body = entries.tobytes()
    head = struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 2 + 4 + len(body), channel_id,
                       len(body))
    return head + body


# ----------------------------------------------------------------------------- reading

# Samples per block of the transposing copy in the reader.
_TRANSPOSE_ROWS = 4096
# The first fields of every Message record, to find runs of them with numpy.
_MSG_START = np.dtype([("opcode", "u1"), ("length", "<u8"), ("channel_id", "<u2")])


def _chunk_records(chunk: Chunk) -> bytes:
    """Uncompressed records of a complete chunk; McapError if it is corrupt."""
    if chunk.compression == "zstd":
        try:
            data = zstandard.ZstdDecompressor().decompress(
                chunk.data, max_output_size=chunk.uncompressed_size
            )
        except zstandard.ZstdError as exc:
            raise McapError(f"chunk does not decompress: {exc}") from None
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise McapError(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size or (
        chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc
    ):
        raise McapError("chunk size or CRC mismatch")
    return data


def _parse(body: bytes | memoryview, cls):
    """Parse the body of a non-message record with its ``mcap.records`` class."""
    return cls.read(ReadDataStream(BytesIO(body)))


def read_log(
    path: str | os.PathLike, groups: Sequence[str] | None = None, poses: bool = False
) -> xr.Dataset:
    """Read a run log into one dataset.

    Parameters
    ----------
    path : str or os.PathLike
        MCAP file written by :class:`LogWriter`. A file without summary or footer
        (run killed, or file cut) is read up to its last complete chunk, with a
        ``RuntimeWarning``; a chunk that is corrupt (it does not decompress, or its
        CRC does not match) is skipped with a ``RuntimeWarning`` naming the time span
        it held, and the others are read.
    groups : sequence of str, optional
        Groups to read (Float64MultiArray and frame groups), in this order. By
        default every Float64MultiArray group, in the order they were registered,
        and the frame groups too if ``poses``.
    poses : bool, optional
        With ``groups=None``, read the frame groups as well.

    Returns
    -------
    xarray.Dataset
        One data variable per channel (attrs ``units``, ``group``, and
        ``subsystem`` / ``long_name`` where the channel metadata has
        ``subsystems`` / ``long_names``), sorted by time. A frame group gives the
        variables ``<group>_tx``, ``_ty``, ``_tz`` [m] and ``<group>_qx``, ``_qy``,
        ``_qz``, ``_qw`` [1] (:data:`POSE_FIELDS`). The first group read has the
        coordinate ``time`` [s]; each later group shares it if it has the same
        sample times, else has its own ``time_<group>`` [s]. ``attrs`` hold each
        MCAP metadata record as a JSON object string under its name, e.g.
        ``json.loads(ds.attrs["vessel"])["toml"]``.

    Raises
    ------
    FileNotFoundError
        No such file.
    LogFileError
        Not an MCAP file, a channel not in the layout of :class:`LogWriter`, or an
        unknown group requested (also a ``ValueError``).
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"log file not found: {path}")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    metadata: dict[str, dict[str, str]] = {}
    runs: dict[int, list[tuple[int, memoryview]]] = {}
    lost: list[tuple[float, float]] = []
    complete = False
    # The data section is walked record by record rather than through the summary
    # (which a killed run lacks) or mcap's StreamReader (which parses every message
    # index entry in Python). A record cut short is where a killed run stopped
    # writing; a complete but malformed record is corruption.
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise LogFileError(f"not an MCAP file: {path}")
        while not complete:
            head = f.read(9)
            if len(head) < 9:
                break
            opcode, length = struct.unpack("<BQ", head)
            body = f.read(length)
            if len(body) < length:
                break
            try:
                if opcode == Opcode.SCHEMA:
                    schema = _parse(body, Schema)
                    schemas[schema.id] = schema
                elif opcode == Opcode.CHANNEL:
                    channel = _parse(body, Channel)
                    channels[channel.id] = channel
                elif opcode == Opcode.METADATA:
                    record = _parse(body, Metadata)
                    metadata[record.name] = record.metadata
                elif opcode == Opcode.CHUNK:
                    chunk = _parse(body, Chunk)
                    try:
                        data = _chunk_records(chunk)
                        _split_chunk(memoryview(data), schemas, channels, runs)
                    except (McapError, struct.error, UnicodeDecodeError) as exc:
                        # one damaged chunk loses its own span only: the others are intact
                        lost.append((chunk.message_start_time / 1e9, chunk.message_end_time / 1e9))
                        warnings.warn(f"{path}: a corrupt chunk was skipped ({exc}): samples from "
                                      f"{lost[-1][0]:.3f} s to {lost[-1][1]:.3f} s are lost", RuntimeWarning,
                                      stacklevel=2)
                elif opcode == Opcode.FOOTER:
                    complete = True
            except (McapError, struct.error, UnicodeDecodeError) as exc:
                raise LogFileError(f"corrupt MCAP record (opcode {opcode:#x}) in "
                                   f"{path}: {exc}") from None
    if not complete:
        warnings.warn(f"{path}: log is incomplete (run not closed); read its "
                      "complete chunks only", RuntimeWarning, stacklevel=2)
    return _to_dataset(path, groups, poses, schemas, channels, metadata, runs)


def read_metadata(path: str | os.PathLike) -> dict[str, dict[str, str]]:
    """The MCAP metadata records of a run log (vessel, sea, run, ...), without reading its data.

    Works on an incomplete log (a killed run) too: the records are written first.

    Raises
    ------
    LogFileError
        No such file, or not an MCAP file (also a ``ValueError``).
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise LogFileError(f"log file not found: {path}")
    metadata: dict[str, dict[str, str]] = {}
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise LogFileError(f"not an MCAP file: {path}")
        while True:
            head = f.read(9)
            if len(head) < 9:
                break
            opcode, length = struct.unpack("<BQ", head)
            if opcode == Opcode.METADATA:
                body = f.read(length)
                if len(body) < length:
                    break
                try:
                    record = _parse(body, Metadata)
                except (McapError, struct.error, UnicodeDecodeError) as exc:
                    raise LogFileError(f"corrupt MCAP metadata record in {path}: {exc}") from None
                metadata[record.name] = record.metadata
            elif opcode in (Opcode.FOOTER, Opcode.DATA_END):
                break
            else:
                f.seek(length, os.SEEK_CUR)
    return metadata


def _split_chunk(
    data: memoryview,
    schemas: dict[int, Schema],
    channels: dict[int, Channel],
    runs: dict[int, list[tuple[int, memoryview]]],
) -> None:
    """Sort the records of a chunk: runs of equal-size messages go to ``runs``.

    ``runs[channel_id]`` gets ``(record length, bytes of the run)``. A run is found
    with numpy by checking, at a stride of one record, that the records that follow
    are messages of the same channel and length; each prefix record that passes
    fixes the start of the next, so the run is exact.
    """
    pos, end = 0, len(data)
    while pos + 9 <= end:
        opcode, length = struct.unpack_from("<BQ", data, pos)
        stop = pos + 9 + length
        if stop > end:
            raise McapError("record overruns its chunk")
        if opcode == Opcode.MESSAGE:
            step = 9 + length
            first = np.ndarray((), _MSG_START, buffer=data, offset=pos)
            n_max = (end - pos) // step
            heads = np.ndarray(
                (n_max,), _MSG_START, buffer=data, offset=pos, strides=(step,)
            )
            same = (
                (heads["opcode"] == Opcode.MESSAGE)
                & (heads["length"] == length)
                & (heads["channel_id"] == first["channel_id"])
            )
            n_run = n_max if same.all() else int(np.argmin(same))
            stop = pos + n_run * step
            runs.setdefault(int(first["channel_id"]), []).append((length, data[pos:stop]))
        elif opcode == Opcode.SCHEMA:
            schema = _parse(data[pos + 9 : stop], Schema)
            schemas[schema.id] = schema
        elif opcode == Opcode.CHANNEL:
            channel = _parse(data[pos + 9 : stop], Channel)
            channels[channel.id] = channel
        pos = stop


def _decode_arrays(path: str, channel: Channel, channel_runs: list) -> tuple:
    """Channel names, units, per-channel attrs, log times [ns] and ``(c, n)`` values
    of a Float64MultiArray group."""
    if "names" not in channel.metadata or "units" not in channel.metadata:
        raise LogFileError(f"{path}: channel {channel.topic} has no names/units")
    names = channel.metadata["names"].split(",")
    units = channel.metadata["units"].split(",")
    attrs: list[dict[str, str]] = [{"units": u} for u in units]
    if "subsystems" in channel.metadata:
        for a, sub in zip(attrs, channel.metadata["subsystems"].split(",")):
            a["subsystem"] = sub
    if "long_names" in channel.metadata:
        for a, long_name in zip(attrs, json.loads(channel.metadata["long_names"])):
            a["long_name"] = long_name
    dtype = _record_dtype(len(names))
    rec = np.frombuffer(b"".join(r for _, r in channel_runs), dtype=dtype)
    if any(length != dtype.itemsize - 9 for length, _ in channel_runs) or np.any(
        rec["cdr"][:, :4] != (_CDR_LE, 0, 0, len(names))
    ):
        raise LogFileError(f"{path}: {channel.topic} messages are not little-endian "
                           f"CDR {len(names)}-element Float64MultiArrays with an "
                           "empty layout")
    # One contiguous array per channel, copied straight from the records (several
    # times faster than copying the (n, c) block first) in row blocks that stay in
    # cache (about twice as fast as one transposing copy).
    data = rec["data"]
    columns = np.empty((len(names), rec.size))
    for start in range(0, rec.size, _TRANSPOSE_ROWS):
        columns[:, start : start + _TRANSPOSE_ROWS] = data[start : start + _TRANSPOSE_ROWS].T
    return names, attrs, rec["log_time"], columns


def _decode_frames(path: str, group: str, channel: Channel, channel_runs: list) -> tuple:
    """Variable names, attrs, log times [ns] and ``(7, n)`` poses of a frame group.

    Only the fixed tail of :func:`frame_transform_records` is decoded, with one
    numpy view per record size (the timestamp varints vary the size).
    """
    try:
        tail = _frame_tail(channel.metadata["parent_frame_id"],
                           channel.metadata["child_frame_id"])
    except KeyError:
        raise LogFileError(f"{path}: frame channel {channel.topic} has no frame ids") from None
    constant = [f for f in tail.dtype.names if f not in POSE_FIELDS]
    # Records of one size are decoded together, whatever their order (the caller
    # sorts by time): a few sizes, against thousands of runs.
    by_length: dict[int, list[memoryview]] = {}
    for length, run in channel_runs:
        by_length.setdefault(length, []).append(run)
    times, values = [], []
    for length, parts in by_length.items():
        gap = length + 9 - _MSG_HEAD - tail.dtype.itemsize
        if gap < 2:
            raise LogFileError(f"{path}: {channel.topic} messages too short")
        dtype = np.dtype([("head", _MSG_HEAD_DTYPE), ("ts", "u1", (gap,)),
                          ("tail", tail.dtype)])
        rec = np.frombuffer(b"".join(parts), dtype=dtype)
        if np.any(rec["ts"][:, 0] != _PB_TIMESTAMP) or any(
            np.any(rec["tail"][f] != tail[f]) for f in constant
        ):
            raise LogFileError(f"{path}: {channel.topic} messages are not FrameTransforms "
                               "as LogWriter writes them")
        times.append(rec["head"]["log_time"])
        values.append(np.stack([rec["tail"][f] for f in POSE_FIELDS]))
    names = [f"{group}_{f}" for f in POSE_FIELDS]
    attrs = [{"units": "m" if f.startswith("t") else "1"} for f in POSE_FIELDS]
    if not times:
        return names, attrs, np.zeros(0, np.uint64), np.zeros((len(POSE_FIELDS), 0))
    return names, attrs, np.concatenate(times), np.concatenate(values, axis=1)


def _to_dataset(
    path: str,
    groups: Sequence[str] | None,
    poses: bool,
    schemas: dict[int, Schema],
    channels: dict[int, Channel],
    metadata: dict[str, dict[str, str]],
    runs: dict[int, list[tuple[int, memoryview]]],
) -> xr.Dataset:
    known = (SCHEMA_NAME, FRAME_SCHEMA_NAME)
    by_group = {
        c.topic[len(TOPIC_PREFIX) :]: c
        for c in sorted(channels.values(), key=lambda c: c.id)
        if c.topic.startswith(TOPIC_PREFIX)
        and c.schema_id in schemas
        and schemas[c.schema_id].name in known
    }
    if groups is None:
        wanted = [g for g, c in by_group.items()
                  if poses or schemas[c.schema_id].name == SCHEMA_NAME]
    else:
        wanted = list(groups)
    missing = [g for g in wanted if g not in by_group]
    if missing:
        raise LogFileError(f"{path}: no log group {missing}; found {list(by_group)}")

    coords, data_vars = {}, {}
    first_times = None
    for group in wanted:
        channel = by_group[group]
        channel_runs = runs.get(channel.id, [])
        if schemas[channel.schema_id].name == SCHEMA_NAME:
            names, attrs, log_time, columns = _decode_arrays(path, channel, channel_runs)
        else:
            names, attrs, log_time, columns = _decode_frames(path, group, channel,
                                                             channel_runs)
        if np.any(np.diff(log_time.astype(np.int64)) < 0):
            order = np.argsort(log_time, kind="stable")
            log_time, columns = log_time[order], columns[:, order]
        # The first group read sets ``time``; a group sampled at other times (a
        # lower rate) gets its own coordinate.
        if first_times is None:
            first_times = log_time
        dim = "time" if np.array_equal(log_time, first_times) else f"time_{group}"
        coords[dim] = (dim, log_time / 1e9, {"units": "s"})
        for name, attr, column in zip(names, attrs, columns):
            if name in data_vars:
                raise LogFileError(f"{path}: channel {name!r} in two groups")
            data_vars[name] = (dim, column, {**attr, "group": group})
    attrs = {name: json.dumps(data) for name, data in metadata.items()}
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)
