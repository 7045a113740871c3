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
Reaction times in wall-clock time: what the tests no longer bound (they assert behaviour).

Measured on python-can's virtual bus (or vcan0 with ``--bus vcan``), seen by an independent
monitor socket:

- e-stop: a latched ESTOP frame from another node -> the first stop command the bridge sends
  after it, while samples stream at 100 Hz and a stand-in force guide answers each one (the
  bridge acts on the frame when its receive thread reads it);
- silence: the robot goes quiet -> the bridge's first stop (its command timeout, 100 ms) and
  the period of its stop commands after that (its command rate, 100 Hz);
- simulator: the period between two samples of the simulated robot at 100 Hz, and its
  overruns (a stalled process resynchronises instead of bursting).

    python3 -m bench.timing [--bus virtual|vcan] [--cycles 20]

Writes bench/results/timing-<bus>.json.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time

from azimut_force_guide.bridge.bus import open_bus
from azimut_force_guide.nodes.can_bridge import CanBridgeNode
from azimut_force_guide.protocol import Estop
from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.resources import config_file
from azimut_force_guide.sim.bus_runner import BusSimulator
from azimut_force_guide.sim.trial import SimulatedRobot
from azimut_force_guide.sim.user import load_course
from bench.common import (
    CYCLE_SAMPLES,
    ICR_COMMAND_ID,
    looped_messages,
    percentiles_us,
    sample_frames,
    STEER_IDS,
    table,
    TRIAL_RATE_HZ,
    write_result,
)
import can
from geometry_msgs.msg import PointStamped
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

CODEC = AzimutCodec()


class Monitor(threading.Thread):
    """Every frame on the bus with its timestamp (send time on virtual, kernel time on vcan)."""

    def __init__(self, bus: can.BusABC) -> None:
        super().__init__(daemon=True)
        self.bus = bus
        self.frames: list[can.Message] = []
        self.running = True

    def run(self) -> None:
        """Receive until stopped."""
        while self.running:
            message = self.bus.recv(0.05)
            if message is not None and not message.is_error_frame:
                self.frames.append(message)


class Streamer(threading.Thread):
    """The example trial's samples at 100 Hz on an absolute schedule, while ``on`` is set."""

    def __init__(self, bus: can.BusABC) -> None:
        super().__init__(daemon=True)
        self.bus = bus
        # Ten laps (77 s) rolling on: a trial here is seconds long, and its count restarts.
        self.samples = looped_messages(sample_frames(), TRIAL_RATE_HZ, 10 * CYCLE_SAMPLES)
        self.on = threading.Event()
        self.running = True

    def run(self) -> None:
        """Send until stopped."""
        n, start = 0, time.monotonic()
        while self.running:
            if not self.on.wait(0.05):
                n, start = 0, time.monotonic()
                continue
            delay = start + n * 0.01 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            for message in self.samples[n % len(self.samples)]:
                self.bus.send(message)
            n += 1


class Buses:
    """Open buses of one kind on one channel."""

    def __init__(self, kind: str, channel: str) -> None:
        self.kind, self.channel = kind, channel

    def connect(self) -> can.BusABC:
        if self.kind == 'virtual':
            return can.Bus(interface='virtual', channel=self.channel)
        return open_bus('socketcan', self.channel, range(0x800), 32 * 1024 * 1024)

    def bridge_parameters(self) -> list[Parameter]:
        bus_type = 'virtual' if self.kind == 'virtual' else 'socketcan'
        return [
            Parameter('can_bus_type', value=bus_type),
            Parameter('can_interface', value=self.channel),
        ]


def _bridge_with_stand_in_guide(buses: Buses):
    """Start the bridge node and a probe that answers every sample with a forward command."""
    factory = buses.connect if buses.kind == 'virtual' else None
    bridge = CanBridgeNode(bus_factory=factory, parameter_overrides=buses.bridge_parameters())
    probe = rclpy.create_node('timing_probe')
    publisher = probe.create_publisher(PointStamped, 'icr_command', 10)

    def respond(message: JointState) -> None:
        command = PointStamped()
        command.header.stamp = message.header.stamp
        command.point.x, command.point.y, command.point.z = 1.0, -0.3, 0.0
        publisher.publish(command)

    probe.create_subscription(JointState, 'joint_states', respond, 100)
    executor = SingleThreadedExecutor()
    executor.add_node(bridge)
    executor.add_node(probe)
    threading.Thread(target=executor.spin, daemon=True).start()
    while not (bridge.bus_up and bridge.count_subscribers('joint_states')):
        time.sleep(0.05)
    time.sleep(1.0)
    return bridge, probe, executor


def _commands(frames, after_s: float) -> list[tuple[float, bool]]:
    return [
        (m.timestamp, CODEC.decode(m.arbitration_id, m.data).enable)
        for m in frames
        if m.arbitration_id == ICR_COMMAND_ID and m.timestamp > after_s
    ]


def measure_estop(buses: Buses, cycles: int) -> dict:
    """Latched ESTOP frame -> the bridge's first stop after it, over several cycles."""
    bridge, probe, executor = _bridge_with_stand_in_guide(buses)
    reset = probe.create_client(Trigger, '/can_bridge/reset_estop')
    monitor = Monitor(buses.connect())
    monitor.start()
    sender = buses.connect()
    streamer = Streamer(buses.connect())
    streamer.start()
    reactions = []
    try:
        for _ in range(cycles):
            streamer.on.set()
            time.sleep(0.5)
            mark = len(monitor.frames)
            frame_id, data = CODEC.encode(Estop(1, 1, True, 0))
            sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
            time.sleep(0.3)
            frames = monitor.frames[mark:]
            latched = next(m.timestamp for m in frames if m.arbitration_id == 0x001)
            first_stop = next(t for t, enable in _commands(frames, latched) if not enable)
            reactions.append(first_stop - latched)
            frame_id, data = CODEC.encode(Estop(1, 1, False, 1))
            sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
            time.sleep(0.6)
            reset.wait_for_service(10.0)
            future = reset.call_async(Trigger.Request())
            while not future.done():
                time.sleep(0.01)
    finally:
        streamer.on.clear()
        streamer.running = False
        monitor.running = False
        monitor.join()
        bridge.close()
        executor.shutdown()
        for node in (bridge, probe):
            node.destroy_node()
        for bus in (monitor.bus, sender, streamer.bus):
            bus.shutdown()
    return {'cycles': cycles, **percentiles_us(reactions)}


def measure_silence(buses: Buses, cycles: int) -> dict:
    """Measure the first stop (command timeout) and the stops' period when the robot is quiet."""
    bridge, probe, executor = _bridge_with_stand_in_guide(buses)
    monitor = Monitor(buses.connect())
    monitor.start()
    streamer = Streamer(buses.connect())
    streamer.start()
    first, periods = [], []
    try:
        for _ in range(cycles):
            streamer.on.set()
            time.sleep(0.5)
            streamer.on.clear()
            time.sleep(0.6)
            frames = list(monitor.frames)
            last_sample = max(m.timestamp for m in frames if m.arbitration_id in STEER_IDS)
            stops = [t for t, enable in _commands(frames, last_sample) if not enable]
            first.append(stops[0] - last_sample)
            periods += list(np.diff(stops))
            monitor.frames.clear()
    finally:
        streamer.running = False
        monitor.running = False
        monitor.join()
        bridge.close()
        executor.shutdown()
        for node in (bridge, probe):
            node.destroy_node()
        for bus in (monitor.bus, streamer.bus):
            bus.shutdown()
    return {
        'cycles': cycles,
        'first_stop': percentiles_us(first),
        'stop_period': percentiles_us(periods),
    }


def measure_simulator(buses: Buses, seconds: float) -> dict:
    """Period between two samples of the simulated robot at 100 Hz (from its 4th STEER)."""
    monitor = Monitor(buses.connect())
    monitor.start()
    course = load_course(config_file('courses/straight_4m.yaml'))
    simulator = BusSimulator(buses.connect(), SimulatedRobot(CODEC, course), max_time_s=seconds)
    simulator.start()
    simulator.finished.wait(seconds * 10)
    time.sleep(0.2)
    monitor.running = False
    monitor.join()
    monitor.bus.shutdown()
    completing = [m.timestamp for m in monitor.frames if m.arbitration_id == max(STEER_IDS)]
    return {
        'seconds': seconds,
        'samples': len(completing),
        'overruns': simulator.overruns,
        'period': percentiles_us(np.diff(completing)),
    }


def main() -> int:
    """Run the three measurements, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--bus', choices=['virtual', 'vcan'], default='virtual')
    parser.add_argument('--channel', default='vcan0')
    parser.add_argument('--cycles', type=int, default=20)
    args = parser.parse_args()
    channel = f'bench-timing-{os.getpid()}' if args.bus == 'virtual' else args.channel
    buses = Buses(args.bus, channel)
    rclpy.init()
    try:
        estop = measure_estop(buses, args.cycles)
        silence = measure_silence(buses, args.cycles)
    finally:
        rclpy.try_shutdown()
    simulator = measure_simulator(buses, 20.0)
    rows = [
        ['latched ESTOP frame -> first stop', estop],
        ['last sample -> first stop (timeout 100 ms)', silence['first_stop']],
        ['stop command period (100 Hz)', silence['stop_period']],
        ['simulated robot sample period (100 Hz)', simulator['period']],
    ]
    print(
        table(
            [
                [what, r['count'], f'{r["p50_us"] / 1e3:.1f}', f'{r["p99_us"] / 1e3:.1f}']
                + [f'{r["max_us"] / 1e3:.1f}']
                for what, r in rows
            ],
            ['what', 'n', 'p50 ms', 'p99 ms', 'max ms'],
        )
    )
    print(f'simulator overruns: {simulator["overruns"]}')
    path = write_result(
        f'timing-{args.bus}',
        {'bus': args.bus, 'estop': estop, 'silence': silence, 'simulator': simulator},
    )
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
