"""Protobuf ``foxglove.FrameTransform`` payloads of the frame groups.

:func:`frame_transform_records` builds the Message records of a block of poses in
bulk: a serialised template of the constant part (:func:`_frame_tail`) is patched
with each record's timestamp varints and doubles. :func:`_frame_descriptor_set` is
the channel's ``protobuf`` schema.
"""

from __future__ import annotations

import numpy as np
from mcap.opcode import Opcode

from .records import _MSG_HEAD, _MSG_HEAD_DTYPE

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


