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
Bus load: the CAN bridge receiving a fully loaded 1 Mbit/s bus (8,000 frames/s) for 60 s.

The frames are the robot's own (the example trial's samples, cycled with continuous counters),
so the bridge decodes, assembles and publishes every one of them: about 880 samples/s, nine
times the robot's rate. Frames lost = frames sent - frames the bridge received; CPU = the
bridge process's user + system time over the run.

    python3 -m bench.bus_load --bus virtual       # host: bridge in this process, sender thread
    python3 -m bench.bus_load --bus vcan          # SocketCAN: the sender is a separate process

Writes bench/results/bus_load-<bus>.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time

from bench.common import (
    cpu_seconds,
    paced_send,
    python,
    sample_frames,
    table,
    write_result,
)
import can

DRAIN_S = 60.0


def _samples_for(frames_per_s: float, seconds: float) -> tuple[list, float, int]:
    samples = sample_frames()
    per_sample = sum(len(s) for s in samples) / len(samples)
    rate_hz = frames_per_s / per_sample
    return samples, rate_hz, int(rate_hz * seconds)


def send(channel: str, frames_per_s: float, seconds: float) -> dict:
    """Send paced frames on SocketCAN (the sender process); report what went out."""
    samples, rate_hz, count = _samples_for(frames_per_s, seconds)
    bus = can.Bus(interface='socketcan', channel=channel, receive_own_messages=False)
    started = time.monotonic()
    lost = paced_send(bus, samples, rate_hz, count)
    wall_s = time.monotonic() - started
    sent = sum(len(samples[n % len(samples)]) for n in range(count)) - lost
    bus.shutdown()
    return {'sent': sent, 'send_failures': lost, 'send_wall_s': wall_s}


def run(bus_type: str, channel: str, frames_per_s: float, seconds: float) -> dict:
    """Bridge here, sender there; return the counts and the CPU."""
    from azimut_force_guide.nodes.can_bridge import CanBridgeNode
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    context = rclpy.Context()
    rclpy.init(context=context)
    overrides = [
        Parameter('can_bus_type', value=bus_type),
        Parameter('can_interface', value=channel),
        # The samples come nine times faster than a robot's: the odometry must not call that
        # a gap, and the diagnostics report rates.
        Parameter('rate_hz', value=1000.0),
    ]

    def virtual_bus():
        return can.Bus(interface='virtual', channel=channel)

    factory = virtual_bus if bus_type == 'virtual' else None

    bridge = CanBridgeNode(bus_factory=factory, context=context, parameter_overrides=overrides)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(bridge)
    threading.Thread(target=executor.spin, daemon=True).start()
    time.sleep(2.0)
    rx_before = bridge.bridge.counts['rx_frames']
    cpu_before, wall_before = cpu_seconds(), time.monotonic()
    if bus_type == 'virtual':
        samples, rate_hz, count = _samples_for(frames_per_s, seconds)
        sender_bus = can.Bus(interface='virtual', channel=channel)
        lost = paced_send(sender_bus, samples, rate_hz, count)
        sent = sum(len(samples[n % len(samples)]) for n in range(count)) - lost
        report = {'sent': sent, 'send_failures': lost}
        sender_bus.shutdown()
    else:
        done = subprocess.run(
            [
                python(),
                '-m',
                'bench.bus_load',
                '--send',
                '--channel',
                channel,
                '--frames-per-s',
                str(frames_per_s),
                '--seconds',
                str(seconds),
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        report = json.loads(done.stdout.strip().splitlines()[-1])
    # Let the receive queue drain (what arrives late is not lost), for at most DRAIN_S: a
    # bridge that needs longer is not keeping up, whatever its buffer.
    previous, drain_until = -1, time.monotonic() + DRAIN_S
    while bridge.bridge.counts['rx_frames'] != previous and time.monotonic() < drain_until:
        previous = bridge.bridge.counts['rx_frames']
        time.sleep(1.0)
    cpu_s, wall_s = cpu_seconds() - cpu_before, time.monotonic() - wall_before
    received = bridge.bridge.counts['rx_frames'] - rx_before
    counts = bridge.bridge.summary_counts()
    executor.shutdown()
    bridge.close()
    bridge.destroy_node()
    context.try_shutdown()
    return {
        **report,
        'received': received,
        'lost': report['sent'] - received,
        'cpu_s': cpu_s,
        'wall_s': wall_s,
        'cpu_share': cpu_s / wall_s,
        'bridge_counts': {k: v for k, v in counts.items() if v},
        'sender_in_this_process': bus_type == 'virtual',
    }


def main() -> int:
    """Run once, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--bus', choices=['virtual', 'vcan'], default='virtual')
    parser.add_argument('--channel', default=None)
    parser.add_argument('--frames-per-s', type=float, default=8000.0)
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--send', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.send:
        print(json.dumps(send(args.channel, args.frames_per_s, args.seconds)))
        return 0
    channel = args.channel or ('vcan0' if args.bus == 'vcan' else f'bench-load-{os.getpid()}')
    bus_type = 'socketcan' if args.bus == 'vcan' else 'virtual'
    result = run(bus_type, channel, args.frames_per_s, args.seconds)
    print(
        table(
            [
                [
                    args.bus,
                    f'{args.frames_per_s:g}',
                    f'{args.seconds:g}',
                    result['sent'],
                    result['received'],
                    result['lost'],
                    f'{100 * result["cpu_share"]:.0f} %',
                ]
            ],
            ['bus', 'frames/s', 's', 'sent', 'received', 'lost', 'bridge CPU'],
        )
    )
    path = write_result(
        f'bus_load-{args.bus}',
        {'bus': args.bus, 'frames_per_s': args.frames_per_s, 'seconds': args.seconds, **result},
    )
    print(f'wrote {path}')
    return 0 if result['lost'] == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
