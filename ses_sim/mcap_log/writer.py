"""Incremental writing of a run log: :class:`LogWriter`.

Samples are appended in blocks, cut into zstd-compressed chunks (each followed by
its message indexes) as they fill; :meth:`LogWriter.close` writes the summary and
footer, :meth:`LogWriter.abort` leaves an older log at the path untouched.

A writer builds its records, and gathers its chunk, in buffers of its own that it
reuses, and writes mcap's Chunk record head and the compressed data apart (no copy
of the data into the record): fresh buffers of a megabyte for every chunk come from
the OS page by page, and in a 3-hour run at 100 Hz their page faults took a third of
the logging time.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import re
import struct
import zlib
from types import TracebackType

import numpy as np
import zstandard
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

from .frames import FRAME_SCHEMA_NAME, _MAX_SECONDS, _frame_descriptor_set, frame_records_bound, frame_transform_records
from .records import (
    LIBRARY,
    MAGIC,
    SCHEMA_NAME,
    SCHEMA_TEXT,
    TOPIC_PREFIX,
    _float64_records,
    _message_index,
    _record_dtype,
    _serialise,
)

__all__ = ["LogWriter"]

_GROUP_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def _check_str_dict(name: str, data: dict[str, str]) -> None:
    if not isinstance(name, str) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in data.items()
    ):
        raise TypeError(f"metadata {name!r}: the name, keys and values must be str")


#: writers opened in this process: each one's partial file has its own name
_WRITERS = itertools.count()
#: room in the chunk buffer beyond the chunk size: a chunk ends with the record that reaches the size
_CHUNK_SLACK = 1 << 16


class LogWriter:
    """Incremental writer of one run log.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; replaced when the log closes (written beside it until then).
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
        zstd level of the chunks. The default -3 (one of zstd's fast levels) rewrote a
        3-hour run's log in 0.85 of level -1's time in two of three runs of
        benchmarks/bench_long.py (1.10 in the third: that rewrite is noisy), 4.9 % and
        2.7 % larger than levels 1 and -1 (416, 425 -> 436 MB); level -5 is 8 % larger
        again (472 MB); level 1 compresses float64 samples about as well as level 3 at
        about twice the speed (benchmarks/bench_log.py).

    Notes
    -----
    Use as a context manager: the log is closed (summary and footer written) when the
    block ends, also when it raises, and renamed into place; when it raised, an older
    log at the path stays as it was (as after :meth:`abort`), so it is never replaced by
    a cut one.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        groups: dict[str, tuple],
        metadata: dict[str, dict[str, str]] | None = None,
        chunk_size: int = 1 << 20,
        frames: dict[str, tuple[str, str]] | None = None,
        compression_level: int = -3,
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
        # The log is written beside the path and renamed into place when it ends, so a
        # file at the path is never half-replaced: an older log there is replaced only by
        # a complete one. A process killed outright leaves STEM.PID-N.partial.mcap (N
        # counts this process's writers), readable up to its last complete chunk (the
        # suffix kept, for the tools that go by it).
        self._path = os.path.abspath(os.fspath(path))
        stem, suffix = os.path.splitext(self._path)
        self._writing = f"{stem}.{os.getpid()}-{next(_WRITERS)}.partial{suffix}"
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
        # the pending chunk's records, and the scratch a block's records are built in (both reused)
        self._buffer = np.empty(chunk_size + _CHUNK_SLACK, dtype=np.uint8)
        self._scratch = np.empty(0, dtype=np.uint8)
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
        data = _float64_records(self._ids[group], self._sequence[group], log_time, values,
                                out=self._scratch_of(n * dtype.itemsize))
        ends = np.arange(1, n + 1, dtype=np.uint64) * np.uint64(dtype.itemsize)
        self._append(group, log_time, data, ends)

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
            parent, child, out=self._scratch_of(frame_records_bound(n, parent, child)),
        )
        self._append(group, log_time, data, ends)

    def _scratch_of(self, nbytes: int) -> np.ndarray:
        """The writer's scratch, at least ``nbytes`` long."""
        if self._scratch.size < nbytes:
            self._scratch = np.empty(nbytes, dtype=np.uint8)
        return self._scratch

    def _append(self, group: str, log_time: np.ndarray, data: bytes | np.ndarray, ends: np.ndarray) -> None:
        """Add message records to the pending chunk, writing chunks as they fill.

        Parameters
        ----------
        group : str
            Group of the records.
        log_time : numpy.ndarray
            ``(n,)`` log times [ns].
        data : bytes or numpy.ndarray
            The ``n`` records back to back (bytes, or uint8).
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
        data = np.frombuffer(data, dtype=np.uint8) if isinstance(data, bytes) else data

        # Split the block so that each chunk just reaches chunk_size.
        start = 0
        while start < n:
            base = int(starts[start])
            room = self._chunk_size - self._size
            # The first record ending at or past the room closes the chunk.
            stop = min(n, start + 1 + int(np.searchsorted(ends[start:] - base, room)))
            offsets = starts[start:stop] - base + np.uint64(self._size)
            self._index.setdefault(channel_id, []).append((log_time[start:stop], offsets))
            end = self._size + int(ends[stop - 1]) - base
            if end > self._buffer.size:  # a record longer than the room left
                self._buffer = np.concatenate([self._buffer[: self._size], np.empty(end, dtype=np.uint8)])
            self._buffer[self._size : end] = data[base : int(ends[stop - 1])]
            self._size = end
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
        if not self._size:
            return
        data = memoryview(self._buffer)[: self._size]
        times = [t for parts in self._index.values() for t, _ in parts]
        t_start = int(min(t.min() for t in times))
        t_end = int(max(t.max() for t in times))
        compressed = self._compressor.compress(data)
        compressed_size = len(compressed)
        chunk_start = self._file.tell()
        # mcap's own Chunk record without its data, then the data's two lengths (the record's,
        # after the opcode, and the data's own prefix, its last 8 bytes) set to the compressed size
        head = bytearray(_serialise(
            Chunk(
                compression="zstd",
                data=b"",
                message_start_time=t_start,
                message_end_time=t_end,
                uncompressed_crc=zlib.crc32(data),
                uncompressed_size=self._size,
            )
        ))
        struct.pack_into("<Q", head, 1, len(head) - 9 + compressed_size)
        struct.pack_into("<Q", head, len(head) - 8, compressed_size)
        self._file.write(head)
        self._file.write(compressed)
        chunk_length = len(head) + compressed_size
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
                chunk_length=chunk_length,
                message_index_offsets=index_offsets,
                message_index_length=self._file.tell() - index_start,
                compression="zstd",
                compressed_size=compressed_size,
                uncompressed_size=self._size,
            )
        )
        # Hand the chunk to the OS now: a killed process keeps every finished chunk.
        self._file.flush()
        self._reset_chunk()

    def close(self) -> None:
        """Write the last chunk, the summary and the footer, and close the file.

        Calling it again does nothing.
        """
        self._finish(failed=False)

    def _finish(self, failed: bool) -> None:
        """Write the tail and close; then rename into place, or after a failure settle as :meth:`abort` does."""
        if self._closed:
            return
        self._closed = True
        try:
            self._write_chunk()
            self._file.write(_serialise(DataEnd(data_section_crc=0)))
            self._write_summary()
        except BaseException:  # a full disk at the end, an interrupt: as after any failure
            self._close_after_failure()
            self._settle_after_failure()
            raise
        self._file.close()
        if failed:
            self._settle_after_failure()
        else:
            os.replace(self._writing, self._path)

    def abort(self) -> None:
        """Stop writing after a failure: a file at the path (an older log) stays as it was.

        Without one, the log so far moves to the path, readable up to its last complete
        chunk; beside one it is removed.
        """
        if self._closed:
            return
        self._closed = True
        self._close_after_failure()
        self._settle_after_failure()

    def _close_after_failure(self) -> None:
        # what is still buffered cannot reach a full disk either: the file closes all the same (the
        # buffer's flush raises after the file is closed), and the failure to report is the first one
        with contextlib.suppress(OSError):
            self._file.close()

    def _settle_after_failure(self) -> None:
        # decided now, not when the log was opened: another run may have closed its log there since
        with contextlib.suppress(OSError):  # else the partial file stays; the failure is what to report
            if os.path.isfile(self._path):
                os.unlink(self._writing)
            else:
                os.replace(self._writing, self._path)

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
        self._finish(failed=exc_type is not None)

