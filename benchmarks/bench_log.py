"""Log benchmark: write and read a 1-hour, 100 Hz run log with every channel group.

The log is what :class:`ses_sim.log_channels.RunLogWriter` writes for a run: all
the ses35 layout's channels per sample (random normal data, the worst case for zstd),
the hull pose as ``foxglove.FrameTransform`` per sample, the seal outlines at 10 Hz
and the diagnostics per 10 s block, written in 10 s blocks as the run loop does. The
script measures

1. the write time, and per group the time of the writer's building blocks;
2. the read time of :func:`ses_sim.read_log` (its default groups, the scalars
   alone, and with the poses),
   against the write time (goal: reading takes no longer than writing) and against
   mcap's own reader iterating the messages without decoding them;
3. the FrameTransform payloads built in bulk against protobuf's serializer;
4. the file size, compressed and uncompressed;
5. the conversion to a Rerun recording: ``ses_sim.replay.replay_to_rrd`` if that
   module exists (else a note), and Rerun's own ``rerun mcap convert``.

Goals: write and read under 5 s each. Absolute times on a shared machine are noise
(minimum of repeats quoted); the ratios are the result. Results are printed and
written to ``benchmarks/results/bench_log.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_log.py            # about 1 minute
    PYTHONPATH=. python benchmarks/bench_log.py --quick    # one repeat, no mcap reader
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

# benchmarks/ is on sys.path: Python puts a script's directory there when it runs this file
import common
from common import best_time

DURATION_S = 3600.0
LOG_RATE_HZ = 100.0
BLOCK_S = 10.0  #: sim time per write_block call, as the run loop's chunk_s
SEAL_RATE_HZ = 10.0
GOAL_S = 5.0


def _layout():
    from ses_sim.config import load_vessel
    from ses_sim.model import assemble

    return assemble(load_vessel("ses35")).layout


LAYOUT = _layout()  #: the ses35 channels: what a run of the built-in vessel logs


def _data(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample times [s] and random output rows, seal channels non-negative."""
    rows = np.random.default_rng(0).standard_normal((n, LAYOUT.n_out))
    rows[:, LAYOUT.out("pitch")] *= 0.05
    rows[:, LAYOUT.out("bow_immersion")] = np.abs(rows[:, LAYOUT.out("bow_immersion")])
    rows[:, LAYOUT.out("bag_contact_length")] = np.abs(rows[:, LAYOUT.out("bag_contact_length")])
    return np.arange(n) / LOG_RATE_HZ, rows


def write_log(path: Path, t: np.ndarray, rows: np.ndarray, seals, metadata: dict) -> None:
    """The run loop's log calls for the whole record."""
    from ses_sim.log_channels import RunLogWriter

    block = int(round(BLOCK_S * LOG_RATE_HZ))
    with RunLogWriter(path, metadata, seals, LAYOUT.channels, LOG_RATE_HZ, SEAL_RATE_HZ) as w:
        for k in range(0, t.size, block):
            w.write_block(t[k : k + block], rows[k : k + block])
            w.write_diagnostics(float(t[min(k + block, t.size) - 1]), 0.06, 2000, BLOCK_S)


def group_costs(t: np.ndarray, rows: np.ndarray, seals, repeats: int) -> dict[str, float]:
    """Time [s] of the payload building of each group over the whole record, in blocks."""
    from ses_sim.log_channels import hull_pose
    from ses_sim.mcap_log import frame_transform_records

    block = int(round(BLOCK_S * LOG_RATE_HZ))
    t_ns = np.rint(t * 1e9).astype(np.uint64)

    def poses() -> None:
        for k in range(0, t.size, block):
            tr, q = hull_pose(rows[k : k + block, LAYOUT.out("heave")], rows[k : k + block, LAYOUT.out("pitch")])
            frame_transform_records(2, k, t_ns[k : k + block], tr, q, "world", "hull")

    def shapes() -> None:
        every = int(round(LOG_RATE_HZ / SEAL_RATE_HZ))
        for k in range(0, t.size, block):
            r = rows[k : k + block : every]
            seals.points(r[:, LAYOUT.out("bow_immersion")], r[:, LAYOUT.out("bag_contact_length")])

    return {"pose payloads (numpy)": best_time(poses, repeats),
            "seal outline points": best_time(shapes, repeats)}


def protobuf_serializer_us(n: int = 20000) -> float:
    """Cost [µs] per FrameTransform of building and serialising it with protobuf."""
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform

    t0 = time.perf_counter()
    for i in range(n):
        msg = FrameTransform(parent_frame_id="world", child_frame_id="hull")
        msg.timestamp.seconds, msg.timestamp.nanos = divmod(i * 10_000_000, 1_000_000_000)
        msg.translation.z = 0.1 + i
        msg.rotation.y, msg.rotation.w = 0.01, 0.99995
        msg.SerializeToString()
    return (time.perf_counter() - t0) / n * 1e6


def mcap_reader_s(path: Path) -> float:
    """Wall time [s] of mcap's reader iterating every message, without decoding."""
    from mcap.reader import make_reader

    t0 = time.perf_counter()
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages(log_time_order=False):
            pass
    return time.perf_counter() - t0


def replay(path: Path, tmp: Path) -> dict:
    """Conversion of the log to .rrd by the replay module and by Rerun's CLI."""
    out: dict = {}
    try:
        from ses_sim.replay import replay_to_rrd
    except ImportError:
        out["replay_to_rrd"] = "ses_sim.replay not available: not measured"
    else:
        t0 = time.perf_counter()
        replay_to_rrd(path, tmp / "replay.rrd")
        out["replay_to_rrd"] = {"wall_s": time.perf_counter() - t0,
                                "rrd_mb": (tmp / "replay.rrd").stat().st_size / 1e6}
    exe = shutil.which("rerun")
    if exe is None:
        out["rerun_mcap_convert"] = "rerun CLI not installed: not measured"
        return out
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    t0 = time.perf_counter()
    done = subprocess.run([exe, "mcap", "convert", str(path), "-o", str(tmp / "convert.rrd"),
                           "--timeline-type", "duration"], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        out["rerun_mcap_convert"] = f"failed: {done.stderr.strip()[-300:]}"
    else:
        out["rerun_mcap_convert"] = {"wall_s": wall,
                                     "rrd_mb": (tmp / "convert.rrd").stat().st_size / 1e6}
    return out


def run(quick: bool) -> dict:
    from mcap.reader import make_reader

    from ses_sim.config import load_vessel, resolved_toml
    from ses_sim.log_channels import SealGeometry
    from ses_sim.mcap_log import read_log

    repeats = 1 if quick else 3
    n = int(round(DURATION_S * LOG_RATE_HZ))
    t, rows = _data(n)
    vessel = load_vessel("ses35")
    seals = SealGeometry.from_vessel(vessel)
    # The vessel record as the run writes it, so that the replay can rebuild the scene.
    metadata = {"vessel": {"name": vessel.name, "toml": resolved_toml(vessel)},
                "run": {"bench": "bench_log"}}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        path = tmp / "hour.mcap"
        t_write = best_time(lambda: write_log(path, t, rows, seals, metadata), repeats)
        t_read = best_time(lambda: read_log(path), repeats)
        t_read_poses = best_time(lambda: read_log(path, poses=True), repeats)
        t_read_scalars = best_time(lambda: read_log(path, groups=["scalars"]), repeats)
        ds = read_log(path)
        names = list(LAYOUT.channel_names)
        assert np.array_equal(np.stack([ds[c].values for c in names], axis=1), rows)
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        n_messages = summary.statistics.message_count
        per_channel = {summary.channels[i].topic: c
                       for i, c in summary.statistics.channel_message_counts.items()}
        compressed = sum(c.compressed_size for c in summary.chunk_indexes)
        uncompressed = sum(c.uncompressed_size for c in summary.chunk_indexes)
        result = {
            "case": {"duration_s": DURATION_S, "log_rate_hz": LOG_RATE_HZ, "samples": n,
                     "scalar_channels": LAYOUT.n_out, "block_s": BLOCK_S,
                     "seal_rate_hz": SEAL_RATE_HZ, "data": "random normal (incompressible)"},
            "messages": {"total": n_messages, **per_channel},
            "write_s": t_write,
            "read_s": t_read,
            "read_scalars_only_s": t_read_scalars,
            "read_with_poses_s": t_read_poses,
            "read_over_write": t_read / t_write,
            "write_us_per_message": t_write / n_messages * 1e6,
            "read_us_per_message": t_read / n_messages * 1e6,
            "group_costs_s": group_costs(t, rows, seals, repeats),
            "protobuf_serializer_us_per_pose": protobuf_serializer_us(),
            "file_mb": path.stat().st_size / 1e6,
            "chunks": len(summary.chunk_indexes),
            "uncompressed_mb": uncompressed / 1e6,
            "compression_ratio": uncompressed / compressed,
            "bytes_per_sample": path.stat().st_size / n,
        }
        result["pose_bulk_us_per_message"] = (
            result["group_costs_s"]["pose payloads (numpy)"] / n * 1e6)
        if not quick:
            result["mcap_reader_iterate_s"] = mcap_reader_s(path)
        result["replay"] = replay(path, tmp)
    result["goals_met"] = {"write < 5 s": t_write < GOAL_S, "read < 5 s": t_read < GOAL_S,
                           "read <= write": t_read <= t_write}
    result["machine"] = common.versions()
    return result


def markdown(r: dict) -> str:
    c = r["case"]
    lines = [
        "# ses-sim log benchmark",
        "",
        f"{c['duration_s']:.0f} s at {c['log_rate_hz']:.0f} Hz ({c['samples']} samples): "
        f"{c['scalar_channels']} scalar channels ({c['data']}), the hull pose per sample, seal "
        f"outlines at {c['seal_rate_hz']:.0f} Hz, diagnostics per {c['block_s']:.0f} s block; "
        f"{r['messages']['total']} MCAP messages in {r['chunks']} zstd chunks.",
        "",
        f"Machine: {r['machine']['cpus']} CPUs, shared; Python {r['machine']['python']}, "
        f"numpy {r['machine']['numpy']}. Minimum of repeats; ratios are the result.",
        "",
        "| measure | value | goal |",
        "|---|---|---|",
        f"| write (RunLogWriter, 10 s blocks) | {r['write_s']:.2f} s "
        f"({r['write_us_per_message']:.2f} µs/message) | < 5 s |",
        f"| read (read_log default: scalars, seal outlines, diagnostics) | {r['read_s']:.2f} s "
        f"({r['read_us_per_message']:.2f} µs/message) | < 5 s, ≤ write |",
        f"| read, scalars only | {r['read_scalars_only_s']:.2f} s | |",
        f"| read, with the poses (`poses=True`) | {r['read_with_poses_s']:.2f} s | |",
        f"| read / write | {r['read_over_write']:.2f} | ≤ 1 |",
        f"| file | {r['file_mb']:.1f} MB ({r['bytes_per_sample']:.0f} B/sample), "
        f"{r['uncompressed_mb']:.1f} MB uncompressed (×{r['compression_ratio']:.2f}) | |",
    ]
    if "mcap_reader_iterate_s" in r:
        lines.append(f"| mcap's reader, iterating without decoding | "
                     f"{r['mcap_reader_iterate_s']:.2f} s "
                     f"(×{r['mcap_reader_iterate_s'] / r['read_s']:.1f} read_log) | |")
    g = r["group_costs_s"]
    lines += [
        f"| pose payloads built in bulk | {g['pose payloads (numpy)']:.2f} s "
        f"({r['pose_bulk_us_per_message']:.2f} µs/pose) | |",
        f"| protobuf serializer, per pose | {r['protobuf_serializer_us_per_pose']:.2f} µs "
        f"(×{r['protobuf_serializer_us_per_pose'] / r['pose_bulk_us_per_message']:.1f} bulk) | |",
        f"| seal outline points | {g['seal outline points']:.3f} s | |",
    ]
    for name, value in r["replay"].items():
        text = value if isinstance(value, str) else (
            f"{value['wall_s']:.2f} s ({value['rrd_mb']:.1f} MB .rrd, "
            f"×{value['wall_s'] / r['write_s']:.1f} write)")
        lines.append(f"| {name} | {text} | |")
    lines += ["", "Goals: " + ", ".join(f"{k}: {'met' if v else 'NOT met'}"
                                          for k, v in r["goals_met"].items()), ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one repeat, skip mcap's reader")
    args = parser.parse_args()
    result = run(args.quick)
    text = markdown(result)
    common.write_results("bench_log", result, text)
    print(text)


if __name__ == "__main__":
    main()
