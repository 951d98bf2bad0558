"""Protobuf ``foxglove.FrameTransform`` payloads of the frame groups.

:func:`frame_transform_records` builds the Message records of a block of poses in
bulk (a numba loop, :func:`_pack_frame_records`): a serialised template of the
constant part (:func:`_frame_tail`) is copied after each record's timestamp varints
and patched with its doubles. :func:`_frame_descriptor_set` is
the channel's ``protobuf`` schema.
"""

from __future__ import annotations

import functools

import numba
import numpy as np
from mcap.opcode import Opcode

from .records import _MSG_HEAD

__all__ = ["FRAME_SCHEMA_NAME", "POSE_FIELDS", "frame_transform_records"]

FRAME_SCHEMA_NAME = "foxglove.FrameTransform"
#: Suffixes of the variables :func:`read_log` makes of a frame group ``<group>_<f>``:
#: translation [m] and rotation quaternion (x, y, z, w) [1].
POSE_FIELDS = ("tx", "ty", "tz", "qx", "qy", "qz", "qw")
# Protobuf wire tags (field number << 3 | wire type) of foxglove.FrameTransform:
# timestamp = 1, parent_frame_id = 2, child_frame_id = 3 (length-delimited),
# translation = 4 (Vector3 x, y, z = 1..3, doubles), rotation = 5 (Quaternion
# x, y, z, w = 1..4, doubles); Timestamp seconds = 1, nanos = 2 (varints).
_PB_TIMESTAMP, _PB_SECONDS, _PB_NANOS = 0x0A, 0x08, 0x10
_PB_DOUBLE_TAGS = (0x09, 0x11, 0x19, 0x21)
_MESSAGE = int(Opcode.MESSAGE)  # a plain int: a constant in the numba loop
# Timestamps are limited to 2**34 s (544 years): in nanoseconds below 2**64 (the MCAP
# log time is a uint64; 2**35 s would overflow it), and a varint of 5 bytes at most.
_MAX_SECONDS = 1 << 34
# The widest timestamp field: its tag and length, and tag and varint of seconds and of
# nanos (5 bytes each).
_TIMESTAMP_MAX = 2 + 2 * (1 + 5)


@functools.lru_cache(maxsize=16)
def _frame_tail(parent: str, child: str) -> np.ndarray:
    """Constant part of a FrameTransform payload after its timestamp (made once per pair of frames, read-only).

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
    tail.flags.writeable = False
    return tail


@numba.njit(cache=True)
def _put_varint(out: np.ndarray, at: int, value: int) -> int:
    """Write ``value`` (>= 0) as a protobuf varint at ``out[at]``; returns the end."""
    while value >= 0x80:
        out[at] = (value & 0x7F) | 0x80  # low 7 bits, more to come
        value >>= 7
        at += 1
    out[at] = value
    return at + 1


@numba.njit(cache=True)
def _pack_frame_records(out: np.ndarray, ends: np.ndarray, channel_id: int, first_sequence: int,
                        seconds: np.ndarray, nanos: np.ndarray, time_bytes: np.ndarray,
                        value_bytes: np.ndarray, tail: np.ndarray, value_at: np.ndarray) -> int:
    """Write the records of :func:`frame_transform_records` one after the other into ``out``.

    The records differ in size only by the timestamp varints, so they are written in
    one pass, byte by byte (numpy would lay them out at their widest and compact
    them with a mask: twice the time). Returns the bytes written; ``ends`` gets the
    end offset of each record.
    """
    p = 0
    for i in range(seconds.size):
        # The timestamp first, as its size sets the record length; proto3 leaves zero
        # scalars out, as the reference serializer does.
        q = p + _MSG_HEAD + 2
        if seconds[i]:
            out[q] = _PB_SECONDS
            q = _put_varint(out, q + 1, seconds[i])
        if nanos[i]:
            out[q] = _PB_NANOS
            q = _put_varint(out, q + 1, nanos[i])
        length = q + tail.size - p - 9  # the record after its opcode and length
        sequence = (first_sequence + i) & 0xFFFFFFFF
        out[p] = _MESSAGE
        for k in range(8):
            out[p + 1 + k] = (length >> (8 * k)) & 0xFF
            out[p + 15 + k] = time_bytes[i, k]  # log time
            out[p + 23 + k] = time_bytes[i, k]  # publish time
        for k in range(2):
            out[p + 9 + k] = (channel_id >> (8 * k)) & 0xFF
        for k in range(4):
            out[p + 11 + k] = (sequence >> (8 * k)) & 0xFF
        out[p + _MSG_HEAD] = _PB_TIMESTAMP
        out[p + _MSG_HEAD + 1] = q - (p + _MSG_HEAD + 2)
        for k in range(tail.size):
            out[q + k] = tail[k]
        for f in range(value_at.size):
            for k in range(8):
                out[q + value_at[f] + k] = value_bytes[i, 8 * f + k]
        p = q + tail.size
        ends[i] = p
    return p


def frame_records_bound(n: int, parent: str, child: str) -> int:
    """The most bytes :func:`frame_transform_records` writes for ``n`` poses between these frames."""
    return n * (_MSG_HEAD + _TIMESTAMP_MAX + _frame_tail(parent, child).dtype.itemsize)


def frame_transform_records(
    channel_id: int,
    first_sequence: int,
    log_time_ns: np.ndarray,
    translation: np.ndarray,
    quaternion: np.ndarray,
    parent: str,
    child: str,
    out: np.ndarray | None = None,
) -> tuple[bytes | np.ndarray, np.ndarray]:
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
        ``(n,)`` uint64 log times [ns], below 2**34 s.
    translation : numpy.ndarray
        ``(n, 3)`` translation of the child frame origin in the parent frame [m].
    quaternion : numpy.ndarray
        ``(n, 4)`` rotation from child to parent frame, (x, y, z, w) [1].
    parent, child : str
        Frame ids.
    out : numpy.ndarray, optional
        uint8 scratch of at least :func:`frame_records_bound` bytes to build them in (a
        writer's, reused from block to block): the records are then a view of it.

    Returns
    -------
    (bytes or numpy.ndarray, numpy.ndarray)
        The records back to back (bytes, or the view of ``out``), and the ``(n,)`` uint64
        offset of the end of each record [bytes] (the timestamp varints make the records
        differ in size).
    """
    n = log_time_ns.size
    times = np.ascontiguousarray(log_time_ns, dtype="<u8")
    seconds, nanos = np.divmod(times, np.uint64(1_000_000_000))
    tail = _frame_tail(parent, child)
    value_at = np.array([tail.dtype.fields[f][1] for f in POSE_FIELDS], dtype=np.int64)
    values = np.concatenate([translation, quaternion], axis=1).astype("<f8")
    scratch = np.empty(frame_records_bound(n, parent, child), dtype=np.uint8) if out is None else out
    ends = np.empty(n, dtype=np.uint64)
    size = _pack_frame_records(scratch, ends, channel_id, first_sequence, seconds.astype(np.int64),
                               nanos.astype(np.int64), times.view(np.uint8).reshape(n, 8),
                               values.view(np.uint8).reshape(n, 8 * len(POSE_FIELDS)),
                               tail.reshape(1).view(np.uint8), value_at)
    return (scratch[:size].tobytes() if out is None else scratch[:size]), ends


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


