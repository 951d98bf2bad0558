"""MCAP records of a run log: the file's constants, the Float64MultiArray message
layout, and the record codec shared by :mod:`.writer` and :mod:`.reader`.

Records other than messages are serialised and parsed with the record classes of the
``mcap`` package (:func:`_serialise`, :func:`_parse`); message records are laid out as
numpy structured arrays (:func:`_record_dtype`) and built in bulk as rows of bytes
(:func:`_float64_records`), message indexes are built with numpy
(:func:`_message_index`), and a chunk is decompressed and checked against its size
and CRC (:func:`_chunk_records`).
"""

from __future__ import annotations

import functools
import struct
import zlib
from io import BytesIO

import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream, RecordBuilder
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Chunk

__all__ = ["LIBRARY", "MAGIC", "SCHEMA_NAME", "SCHEMA_TEXT", "TOPIC_PREFIX"]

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


@functools.lru_cache(maxsize=None)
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
        Made once per size: building it costs about as much as filling a block of
        records (:func:`_float64_records`).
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


def _float64_records(channel_id: int, first_sequence: int, log_time: np.ndarray,
                     values: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """MCAP Message records of Float64MultiArrays, laid out as :func:`_record_dtype`.

    Built as one ``(n, itemsize)`` array of bytes, a column range per field: the
    constant head and CDR header broadcast from a one-record template, the sequence,
    the times and the values copied in as bytes. Several times faster than filling
    the fields of a structured array (its unaligned field assignments go element by
    element), and the same bytes.

    Parameters
    ----------
    channel_id : int
        MCAP channel id of the records.
    first_sequence : int
        Sequence number of the first record (stored modulo 2**32).
    log_time : numpy.ndarray
        ``(n,)`` uint64 log times [ns], also the publish times.
    values : numpy.ndarray
        ``(n, c)`` float64 elements of each array.
    out : numpy.ndarray, optional
        uint8 scratch of at least ``n * _record_dtype(c).itemsize`` bytes to build them in
        (a writer's, reused from block to block); else a new array.

    Returns
    -------
    numpy.ndarray
        The ``n`` records back to back, uint8, ``n * _record_dtype(c).itemsize`` bytes.
    """
    n, n_channels = values.shape
    dtype = _record_dtype(n_channels)
    template = np.zeros(1, dtype=dtype)
    template["opcode"] = Opcode.MESSAGE
    template["length"] = dtype.itemsize - 9
    template["channel_id"] = channel_id
    template["cdr"] = (_CDR_LE, 0, 0, n_channels, 0)
    data_at = dtype.fields["data"][1]
    size = n * dtype.itemsize
    out = (np.empty(size, dtype=np.uint8) if out is None else out[:size]).reshape(n, dtype.itemsize)
    out[:, :data_at] = template.view(np.uint8)[:data_at]
    sequence = (np.arange(n, dtype=np.uint64) + np.uint64(first_sequence)).astype("<u4")
    at = dtype.fields["sequence"][1]
    out[:, at : at + 4] = sequence.view(np.uint8).reshape(n, 4)
    times = np.ascontiguousarray(log_time, dtype="<u8").view(np.uint8).reshape(n, 8)
    for field in ("log_time", "publish_time"):
        at = dtype.fields[field][1]
        out[:, at : at + 8] = times
    out[:, data_at:] = np.ascontiguousarray(values, dtype="<f8").view(np.uint8).reshape(n, 8 * n_channels)
    return out.reshape(-1)


def _serialise(record) -> bytes:
    """Bytes of one MCAP record (an instance of an ``mcap.records`` class)."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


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

