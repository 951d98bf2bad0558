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

Messages are built and decoded in bulk with numpy (``mcap``'s own writer and reader
cost about 6-10 us per message in Python); the other records use the ``mcap`` record
classes, so the layout follows the MCAP specification: header, schemas, channels,
metadata (outside chunks, so that even a truncated file keeps them), chunks each
followed by its message indexes, and on :meth:`LogWriter.close` the data end, the
summary and the footer. A run killed before ``close`` leaves a file without summary
or footer; :func:`read_log` still reads every chunk that was completely written, and
warns.

Submodules
----------
records
    File constants (:data:`MAGIC`, :data:`SCHEMA_NAME`, :data:`SCHEMA_TEXT`,
    :data:`TOPIC_PREFIX`, :data:`LIBRARY`), the Float64MultiArray message record
    layout, and the record codec both sides share: serialising and parsing
    ``mcap.records``, message indexes, chunk decompression and CRC check.
frames
    The protobuf ``foxglove.FrameTransform`` payloads of frame groups
    (:func:`frame_transform_records`, :data:`POSE_FIELDS`,
    :data:`FRAME_SCHEMA_NAME`) and their schema.
writer
    :class:`LogWriter`: incremental writing in chunks, metadata, ``close`` (summary
    and footer) and ``abort``.
reader
    :func:`read_log`, :func:`read_metadata` and :class:`LogFileError`: the record
    walk that recovers truncated files and skips corrupt chunks, and the decoding of
    both group kinds into an ``xarray.Dataset``.

Every name is importable from ``ses_sim.mcap_log`` as before the split.
"""

from __future__ import annotations

from .frames import FRAME_SCHEMA_NAME, POSE_FIELDS, frame_transform_records
from .reader import LogFileError, read_log, read_metadata
from .records import LIBRARY, MAGIC, SCHEMA_NAME, SCHEMA_TEXT, TOPIC_PREFIX
from .writer import LogWriter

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
