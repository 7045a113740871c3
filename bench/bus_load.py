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

The frames are the robot's own: the example trial's motion sampled at the rate that makes that
many frames (888 samples/s, nine times the robot's rate; see robot_traffic), cycled with
continuous counters, so the bridge decodes, assembles, checks and publishes every one of them.
Frames lost = frames sent - frames the bridge received; CPU = the bridge process's user +
system time from the first frame sent until the bridge has received everything, over the
sending time (so a little on the high side).

    python3 -m bench.bus_load --bus virtual       # host: bridge in this process, sender thread
    python3 -m bench.bus_load --bus vcan          # SocketCAN: the sender is a separate process
    python3 -m bench.bus_load --bus vcan --frames-per-s 1000 --foreign-per-s 7000

On the virtual bus the sender is a thread of this process: its own CPU time (the thread's
clock) is subtracted and shown. With ``--foreign-per-s`` (vcan) the run is made twice, without
and with that many frames/s of ids outside the protocol from another process: with the kernel
receive filters the bridge sets, they never reach it, and the ratio of the two CPU figures
says what they cost.

Writes bench/results/bus_load-<bus>.json (bus_load-vcan-foreign.json with --foreign-per-s).
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import struct
import subprocess
import sys
import threading
import time

from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.protocol.messages import RobotStatus
from bench.common import (
    cpu_seconds,
    looped_messages,
    play,
    python,
    sample_frames,
    STATUS_RATE_HZ,
    table,
    write_result,
)
import can

DRAIN_S = 60.0
COMMAND_TIMEOUT_S = 0.008  # under the firmware's watchdog of 10 periods at 888 Hz


def robot_traffic(frames_per_s: float, seconds: float) -> tuple[list, float, int]:
    """
    Give the robot's samples at the rate whose frames make frames_per_s, that rate, and a count.

    The example trial's motion sampled at that rate (sample_frames): a robot running at
    888 Hz for 8,000 frames/s. Its 100 Hz samples played that fast would be a robot whose
    wheels turn 8.9 times faster than their speeds say, which the bridge's wheel-speed check
    rightly holds for the whole run: a load no robot gives. ROBOT_STATUS stays at its own
    10 Hz.

    Returns:
        The cycle of samples, the sample rate (Hz) and the number of samples in seconds.

    """
    trial = sample_frames()
    status_id = AzimutCodec().frame_id(RobotStatus)
    per_sample = sum(i != status_id for s in trial for i, _ in s) / len(trial)
    rate_hz = (frames_per_s - STATUS_RATE_HZ) / per_sample
    return sample_frames(rate_hz), rate_hz, int(rate_hz * seconds)


def send(channel: str, frames_per_s: float, seconds: float) -> dict:
    """Send paced frames on SocketCAN (the sender process); report what went out."""
    samples, rate_hz, count = robot_traffic(frames_per_s, seconds)
    prepared = looped_messages(samples, rate_hz, count)  # before the clock starts
    bus = can.Bus(interface='socketcan', channel=channel, receive_own_messages=False)
    started = time.monotonic()
    lost = play(bus, prepared, rate_hz, count)
    wall_s = time.monotonic() - started
    sent = sum(len(samples[n % len(samples)]) for n in range(count)) - lost
    bus.shutdown()
    return {'sent': sent, 'send_failures': lost, 'send_wall_s': wall_s}


# Ids no protocol frame uses (the DBC's are 0x001-0x140): another device's traffic.
FOREIGN_IDS = tuple(range(0x500, 0x580))
_CAN_FRAME = struct.Struct('=IB3x8s')  # struct can_frame (linux/can.h)
_BURST_S = 0.01


def send_foreign(channel: str, frames_per_s: float, seconds: float) -> dict:
    """
    Send foreign frames on a raw CAN socket, in 10 ms bursts (the sender process).

    A raw socket and prepacked frames, not python-can: an emulated guest must keep the rate.
    """
    sock = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    sock.bind((channel,))
    frames = [
        _CAN_FRAME.pack(frame_id, 8, (frame_id * 2654435761 % 2**64).to_bytes(8, 'little'))
        for frame_id in FOREIGN_IDS
    ]
    per_burst = max(int(round(frames_per_s * _BURST_S)), 1)
    sent = failures = 0
    started = time.monotonic()
    for burst in range(int(seconds / _BURST_S)):
        delay = started + burst * _BURST_S - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        for k in range(per_burst):
            try:
                sock.send(frames[(sent + k) % len(frames)])
            except OSError:
                failures += 1  # ENOBUFS: the interface's queue is full
        sent += per_burst
    wall_s = time.monotonic() - started
    sock.close()
    return {
        'foreign_sent': sent - failures,
        'foreign_failures': failures,
        'foreign_wall_s': wall_s,
    }


def _sender(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [python(), '-m', 'bench.bus_load', *args], stdout=subprocess.PIPE, text=True
    )


def _report(process: subprocess.Popen) -> dict:
    out, _ = process.communicate()
    if process.returncode:
        raise SystemExit(f'a sender process failed ({process.returncode})')
    return json.loads(out.strip().splitlines()[-1])


def run(
    bus_type: str, channel: str, frames_per_s: float, seconds: float, foreign_per_s: float = 0.0
) -> dict:
    """Bridge here, sender there; return the counts and the CPU."""
    from azimut_force_guide.nodes.can_bridge import CanBridgeNode
    from azimut_force_guide.nodes.ros_common import freeze_heap
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    samples, rate_hz, count = robot_traffic(frames_per_s, seconds)
    context = rclpy.Context()
    rclpy.init(context=context)
    overrides = [
        Parameter('can_bus_type', value=bus_type),
        Parameter('can_interface', value=channel),
        # The rate the traffic was sampled at (8,000 frames/s: 888 Hz): the odometry's periods
        # and the wheel-speed check's are its periods.
        Parameter('rate_hz', value=rate_hz),
        # Under the firmware's watchdog of 10 sample periods, as the bridge requires.
        Parameter('command_timeout_s', value=COMMAND_TIMEOUT_S),
    ]

    def virtual_bus():
        return can.Bus(interface='virtual', channel=channel)

    factory = virtual_bus if bus_type == 'virtual' else None

    bridge = CanBridgeNode(bus_factory=factory, context=context, parameter_overrides=overrides)
    freeze_heap()  # as run_node() does once the nodes are built
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(bridge)
    threading.Thread(target=executor.spin, daemon=True).start()
    # Prepared before the clocks start: the play itself is what the sender costs.
    prepared = looped_messages(samples, rate_hz, count) if bus_type == 'virtual' else None
    time.sleep(2.0)
    rx_before = bridge.bridge.counts['rx_frames']
    cpu_before, wall_before = cpu_seconds(), time.monotonic()
    if bus_type == 'virtual':
        sender_bus = can.Bus(interface='virtual', channel=channel)
        sender_cpu_s, started = time.thread_time(), time.monotonic()
        lost = play(sender_bus, prepared, rate_hz, count)
        send_wall_s = time.monotonic() - started
        # The sender's share of this process: its own thread's CPU clock.
        sender_cpu_s = time.thread_time() - sender_cpu_s
        sent = sum(len(samples[n % len(samples)]) for n in range(count)) - lost
        report = {
            'sent': sent,
            'send_failures': lost,
            'send_wall_s': send_wall_s,
            'sender_cpu_s': sender_cpu_s,
        }
        sender_bus.shutdown()
    else:
        rate = ['--channel', channel, '--seconds', str(seconds)]
        foreign = None
        if foreign_per_s:
            foreign = _sender('--send-foreign', *rate, '--frames-per-s', str(foreign_per_s))
        report = _report(_sender('--send', *rate, '--frames-per-s', str(frames_per_s)))
        report['sender_cpu_s'] = 0.0  # another process
        if foreign is not None:
            report.update(_report(foreign))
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
        # Over the sending time, though the CPU includes the drain after it: on the high side.
        'cpu_share': cpu_s / report['send_wall_s'],
        'bridge_cpu_share': (cpu_s - report['sender_cpu_s']) / report['send_wall_s'],
        'foreign_per_s': foreign_per_s,
        'bridge_counts': {k: v for k, v in counts.items() if v},
        'sender_in_this_process': bus_type == 'virtual',
    }


def result_row(bus: str, result: dict) -> list:
    """One run as a row of HEADER (results of before the sender's share was separated too)."""
    foreign_per_s = result.get('foreign_per_s', 0.0)
    # A separate sender's process was never counted: then the share is the bridge's alone.
    share = result.get('bridge_cpu_share', result['cpu_share'])
    sender = f' ({100 * result["cpu_share"]:.0f} % with the sender thread)'
    return [
        bus,
        f'{result["frames_per_s"]:g}',
        f'{foreign_per_s:g}',
        f'{result["seconds"]:g}',
        result['sent'],
        result['received'],
        result['lost'],
        # Without kernel filters each foreign frame would reach the bridge as an unknown id.
        result['bridge_counts'].get('malformed_unknown_id', 0) if foreign_per_s else '-',
        f'{100 * share:.1f} %' + (sender if result['sender_in_this_process'] else ''),
        f'{result["cpu_s"]:.1f} s in {result["wall_s"]:.0f} s',
    ]


HEADER = [
    'bus',
    'frames/s',
    'foreign frames/s',
    's',
    'sent',
    'received',
    'lost',
    'foreign frames that reached the bridge',
    'bridge CPU over the sending time',
    'bridge CPU until all received',
]


def main() -> int:
    """Run once (twice with --foreign-per-s), print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--bus', choices=['virtual', 'vcan'], default='virtual')
    parser.add_argument('--channel', default=None)
    parser.add_argument('--frames-per-s', type=float, default=8000.0)
    parser.add_argument(
        '--foreign-per-s',
        type=float,
        default=0.0,
        help='vcan: also run with this many frames/s of foreign ids from another process',
    )
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument(
        '--repeats',
        type=int,
        default=3,
        help='runs of --seconds each; the table shows the median run (this VM varies by 2x)',
    )
    parser.add_argument('--send', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--send-foreign', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.send or args.send_foreign:
        sender = send if args.send else send_foreign
        print(json.dumps(sender(args.channel, args.frames_per_s, args.seconds)))
        return 0
    if args.foreign_per_s and args.bus != 'vcan':
        parser.error('--foreign-per-s needs kernel filters: --bus vcan')
    channel = args.channel or ('vcan0' if args.bus == 'vcan' else f'bench-load-{os.getpid()}')
    bus_type = 'socketcan' if args.bus == 'vcan' else 'virtual'
    runs = []
    foreign_rates = (0.0, args.foreign_per_s) if args.foreign_per_s else (0.0,)
    # With foreign frames: without and with them in turn, so that both meet the same machine.
    for _ in range(args.repeats):
        for foreign_per_s in foreign_rates:
            result = run(bus_type, channel, args.frames_per_s, args.seconds, foreign_per_s)
            runs.append({'frames_per_s': args.frames_per_s, 'seconds': args.seconds, **result})
    print(table([result_row(args.bus, r) for r in runs], HEADER))
    shares = [r['bridge_cpu_share'] for r in runs]
    if args.foreign_per_s:
        ratios = sorted(b / a for a, b in zip(shares[0::2], shares[1::2], strict=True))
        ratio = ratios[len(ratios) // 2]
        print(f'bridge CPU with / without the foreign frames, a turn each, sorted: {ratios}')
        name, result = f'bus_load-{args.bus}-foreign', {'bus': args.bus, 'runs': runs}
        result.update(cpu_ratio=ratio, cpu_ratios=ratios)
    else:
        median = sorted(runs, key=lambda r: r['bridge_cpu_share'])[len(runs) // 2]
        print(f'median run: {100 * median["bridge_cpu_share"]:.1f} % of one core')
        name, result = f'bus_load-{args.bus}', {'bus': args.bus, **median}
        result['bridge_cpu_shares'] = shares
    path = write_result(name, result)
    print(f'wrote {path}')
    return 0 if all(r['lost'] == 0 for r in runs) else 1


if __name__ == '__main__':
    sys.exit(main())
