"""Reading a run log: :func:`read_log`, :func:`read_metadata`, :class:`LogFileError`.

The data section is walked record by record, so a file without summary or footer (a
killed run, a cut file) is read up to its last complete chunk and a corrupt chunk is
skipped; both with a ``RuntimeWarning``.
"""

from __future__ import annotations

import json
import os
import struct
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numba
import numpy as np
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Metadata, Schema

from ses_sim.errors import SesSimError

from .frames import _PB_TIMESTAMP, FRAME_SCHEMA_NAME, POSE_FIELDS, _frame_tail
from .records import (
    _CDR_LE,
    _MSG_HEAD,
    _MSG_HEAD_DTYPE,
    MAGIC,
    SCHEMA_NAME,
    TOPIC_PREFIX,
    _chunk_records,
    _parse,
    _record_dtype,
)

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["LogFileError", "read_log", "read_metadata"]

class LogFileError(SesSimError, ValueError):
    """A log file is not an MCAP file, or not one written by :class:`LogWriter`."""


# Samples per block of the transposing copy in the reader.
_TRANSPOSE_ROWS = 4096
# The first fields of every Message record, to find runs of them with numpy.
_MESSAGE = int(Opcode.MESSAGE)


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

    ``runs[channel_id]`` gets ``(record length, bytes of the run)``; the runs are found
    by :func:`_record_runs` (the pose messages alone make about ten a block: their
    timestamp varints change size at every whole second).
    """
    starts, stops, opcodes, channel_ids, lengths = _record_runs(np.frombuffer(data, dtype=np.uint8))
    if starts.size and stops[-1] < 0:
        raise McapError("record overruns its chunk")
    for start, stop, opcode, channel_id, length in zip(starts.tolist(), stops.tolist(), opcodes.tolist(),
                                                       channel_ids.tolist(), lengths.tolist()):
        if opcode == _MESSAGE:
            runs.setdefault(channel_id, []).append((length, data[start:stop]))
        elif opcode == Opcode.SCHEMA:
            schema = _parse(data[start + 9 : stop], Schema)
            schemas[schema.id] = schema
        elif opcode == Opcode.CHANNEL:
            channel = _parse(data[start + 9 : stop], Channel)
            channels[channel.id] = channel


def _record_runs(data: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The records of a chunk's bytes, consecutive messages of one channel and length taken together.

    Returns the start and stop offsets, opcode, channel id (messages; 0 otherwise) and
    record length (after the opcode and length fields) of each run; a record that
    overruns the data ends the list with stop -1.
    """
    out = np.empty((_walk_records(data, np.empty((0, 5), dtype=np.int64)), 5), dtype=np.int64)
    _walk_records(data, out)
    return out[:, 0], out[:, 1], out[:, 2], out[:, 3], out[:, 4]


@numba.njit(cache=True)
def _walk_records(data: np.ndarray, out: np.ndarray) -> int:
    """Count the runs of :func:`_record_runs` and, if ``out`` has room, write them there (two passes,
    count then fill: a chunk's few thousand record heads are read twice, in microseconds)."""
    fill = out.shape[0] > 0
    n_runs = 0
    pos = 0
    end = data.size
    while pos + 9 <= end:
        opcode = np.int64(data[pos])
        length = np.int64(0)
        for k in range(8):
            length |= np.int64(data[pos + 1 + k]) << (8 * k)
        stop = pos + 9 + length
        if length < 0 or stop > end:
            if fill:
                out[n_runs, 0] = pos
                out[n_runs, 1] = -1
                out[n_runs, 2] = opcode
                out[n_runs, 3] = 0
                out[n_runs, 4] = length
            return n_runs + 1
        channel_id = np.int64(0)
        if opcode == _MESSAGE and length >= 2:
            channel_id = np.int64(data[pos + 9]) | (np.int64(data[pos + 10]) << 8)
            # the messages that follow with the same head (opcode, length, channel) join the run
            while stop + 9 + length <= end and data[stop] == data[pos] and data[stop + 9] == data[pos + 9] \
                    and data[stop + 10] == data[pos + 10]:
                same = True
                for k in range(8):
                    if data[stop + 1 + k] != data[pos + 1 + k]:
                        same = False
                        break
                if not same:
                    break
                stop += 9 + length
        if fill:
            out[n_runs, 0] = pos
            out[n_runs, 1] = stop
            out[n_runs, 2] = opcode
            out[n_runs, 3] = channel_id
            out[n_runs, 4] = length
        n_runs += 1
        pos = stop
    return n_runs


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
    import xarray as xr

    return xr.Dataset(data_vars, coords=coords, attrs=attrs)
