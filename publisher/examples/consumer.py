#!/usr/bin/env python3
"""Reads the INS pose from ins-publisher with iceoryx2's own Python bindings.

    pip install iceoryx2==0.10.0
    PYTHONPATH=shared/messages/python python3 publisher/examples/consumer.py --count 10

The pose service ("ins/pose") carries ``ins_messages.NavSolution`` (the ctypes twin of the
Rust type, matched by type name, size and alignment), keeps the latest pose for a late
joiner, and has an event service of the same name that the publisher notifies after each
pose, so this waits on the event instead of polling. Every pose is copied out of shared
memory and checked before use: another process wrote it.
"""

import argparse
import ctypes
import math
import sys

import iceoryx2 as iox2
import ins_messages as ins

# ins_publisher::pose::POSE_STATUS_STALE: the estimator stopped, this is its last pose.
POSE_STATUS_STALE = 1 << 31


def validate(nav):
    """The checks of the Rust NavSolution::validate that this example relies on."""
    header = nav.header
    if header.message_kind != ins.MESSAGE_KIND_NAV_SOLUTION:
        return "wrong message kind"
    if header.layout_version != ins.LAYOUT_VERSION:
        return "wrong layout version"
    if not 1 <= nav.channel_count <= ins.MAX_CHANNELS:
        return "channel count out of range"
    values = [nav.lat_rad, nav.lon_rad, nav.height_m, nav.yaw_rad, *nav.vel_ned_mps]
    if not all(math.isfinite(v) for v in values):
        return "a value is not finite"
    if abs(nav.lat_rad) > math.pi / 2 + 1e-9 or abs(nav.lon_rad) > math.pi + 1e-9:
        return "latitude or longitude out of range"
    norm = math.sqrt(sum(c * c for c in nav.q_nav_from_body))
    if abs(norm - 1.0) > 1e-6:
        return "attitude quaternion not of unit norm"
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prefix", help="iceoryx2 global.prefix of the installation")
    parser.add_argument("--service", default="ins/pose", help="pose service name")
    parser.add_argument("--count", type=int, default=0, help="exit after this many poses")
    parser.add_argument("--timeout-s", type=float, default=0.0,
                        help="exit with an error if no pose comes for this long")
    args = parser.parse_args()

    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    config = iox2.config.default()
    if args.prefix:
        # global_cfg is a view into config: setting its prefix sets the config's.
        config.global_cfg.prefix = iox2.FileName.new(args.prefix)
    node = iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)
    name = iox2.ServiceName.new(args.service)
    subscriber = (
        node.service_builder(name).publish_subscribe(ins.NavSolution).open()
        .subscriber_builder().create()
    )
    listener = node.service_builder(name).event().open().listener_builder().create()

    received = 0
    missed = 0
    last_seq = None
    wait = iox2.Duration.from_secs_f64(args.timeout_s if args.timeout_s > 0 else 1.0)
    while args.count == 0 or received < args.count:
        sample = subscriber.receive()
        if sample is None:
            if not listener.timed_wait(wait) and args.timeout_s > 0:
                print("no pose within the timeout", file=sys.stderr)
                return 1
            continue
        # Copied once out of shared memory, then checked.
        nav = ins.NavSolution.from_buffer_copy(sample.payload().contents)
        sample.delete()
        problem = validate(nav)
        if problem:
            print(f"dropped pose {nav.header.seq}: {problem}", file=sys.stderr)
            continue
        seq = nav.header.seq
        if last_seq is not None and seq > last_seq + 1:
            missed += seq - last_seq - 1
        last_seq = seq
        received += 1
        stale = bool(nav.header.status & POSE_STATUS_STALE)
        print(
            f"pose seq={seq} board_time_us={nav.board_time_us} "
            f"lat_deg={math.degrees(nav.lat_rad):.7f} lon_deg={math.degrees(nav.lon_rad):.7f} "
            f"height_m={nav.height_m:.2f} yaw_deg={math.degrees(nav.yaw_rad):.2f} "
            f"stale={int(stale)} missed={missed}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
