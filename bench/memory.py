#!/usr/bin/env python3
# Copyright 2026 The azimut_force_guide authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Memory: resident size of each node over --minutes at 100 Hz, and its growth (must be flat).

- force_guide: the real ``python3 -m azimut_force_guide force-guide`` process, fed joint_states
  at 100 Hz over DDS by this process.
- can_bridge: a process running the bridge node on an in-process virtual bus, with a player
  thread sending the example trial's frames at 100 Hz (the player holds one lap of them at a
  time: its own memory is constant and small).

RSS (VmRSS from /proc) is sampled every --period seconds; growth is the slope of a straight
line fitted after the first --warm-up minutes.

Writes bench/results/memory.json.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import threading
import time

from bench.common import (
    JointStateFeeder,
    play,
    python,
    rss_kib,
    sample_frames,
    start_force_guide,
    StreamedLaps,
    table,
    write_result,
)
import numpy as np


def _drain(bus) -> None:
    while True:
        bus.recv(1.0)


def bridge_child() -> int:
    """Run the bridge on a virtual bus with its own 100 Hz player, until killed."""
    from azimut_force_guide.nodes.can_bridge import CanBridgeNode
    import can
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    rclpy.init()
    channel = 'bench-memory'
    bridge = CanBridgeNode(
        bus_factory=lambda: can.Bus(interface='virtual', channel=channel),
        parameter_overrides=[Parameter('can_bus_type', value='virtual')],
    )
    player = can.Bus(interface='virtual', channel=channel)
    # A virtual bus queues every frame of the others (here the bridge's commands) until read:
    # drained, or the player's queue would be the leak this benchmark measures.
    threading.Thread(target=_drain, args=(player,), daemon=True).start()
    # Lap after lap made as it comes (one in memory): prepared beforehand, 80 laps of the
    # trial's messages took 160 MiB of this process, which the table would have called the
    # bridge's.
    traffic = StreamedLaps(sample_frames(), 100.0)
    threading.Thread(target=play, args=(player, traffic, 100.0, 10**9), daemon=True).start()
    executor = SingleThreadedExecutor()
    executor.add_node(bridge)
    try:
        executor.spin()
    except KeyboardInterrupt:
        pass
    return 0


def feed_guide(stop: threading.Event) -> None:
    """Publish joint_states at 100 Hz until stopped (in this process)."""
    from bench.core_cost import inputs
    import rclpy

    rclpy.init()
    node = rclpy.create_node('bench_memory_feeder')
    data = inputs()
    JointStateFeeder(node, data['torque_nm'], data['steer_angle_rad']).run(100.0, stop=stop)
    node.destroy_node()
    rclpy.shutdown()


def growth_kib_per_min(times_s: list[float], rss: list[int], warm_up_s: float) -> float:
    """Slope of RSS after the warm-up, KiB per minute."""
    t = np.array(times_s)
    keep = t >= warm_up_s
    slope, _ = np.polyfit(t[keep] / 60.0, np.array(rss, dtype=float)[keep], 1)
    return float(slope)


def main() -> int:
    """Run both nodes, sample their RSS, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--period', type=float, default=10.0)
    parser.add_argument('--warm-up', type=float, default=2.0, help='minutes not fitted')
    parser.add_argument('--child', choices=['bridge'], help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child == 'bridge':
        return bridge_child()
    children = {
        'force_guide': start_force_guide(),
        'can_bridge': subprocess.Popen(
            [python(), '-m', 'bench.memory', '--child', 'bridge'],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        ),
    }
    stop = threading.Event()
    feeder = threading.Thread(target=feed_guide, args=(stop,), daemon=True)
    feeder.start()
    samples = {name: ([], []) for name in children}
    start = time.monotonic()
    try:
        while time.monotonic() - start < args.minutes * 60:
            time.sleep(args.period)
            for name, child in children.items():
                if child.poll() is not None:
                    raise SystemExit(f'{name} exited with {child.returncode}')
                samples[name][0].append(time.monotonic() - start)
                samples[name][1].append(rss_kib(child.pid))
    finally:
        stop.set()
        for child in children.values():
            child.terminate()
            child.wait(30)
    result, rows = {}, []
    for name, (times_s, rss) in samples.items():
        growth = growth_kib_per_min(times_s, rss, args.warm_up * 60)
        result[name] = {
            'rss_kib_first': rss[0],
            'rss_kib_last': rss[-1],
            'rss_kib_max': max(rss),
            'growth_kib_per_min': growth,
            'samples': list(zip(times_s, rss, strict=True)),
        }
        rows.append([name, f'{rss[0] / 1024:.1f}', f'{rss[-1] / 1024:.1f}', f'{growth:+.1f}'])
    print(
        table(
            rows,
            [
                'node',
                f'RSS at {args.period:g} s MiB',
                f'RSS at {args.minutes:g} min MiB',
                'growth KiB/min',
            ],
        )
    )
    path = write_result('memory', {'minutes': args.minutes, 'rate_hz': 100.0, **result})
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
