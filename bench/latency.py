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
End-to-end latency: last STEER_STATE frame of a sample -> the ICR_COMMAND it caused.

Seen by an independent monitor socket on the bus (kernel receive timestamps on SocketCAN, send
timestamps on python-can's virtual bus). On the virtual bus the monitor reads its queue only
after the run: a thread reading it live would compete for the interpreter with the code under
test, in the same process (it did: after a sample's burst it often ran first, and the answer
waited for it). The robot's traffic is the example trial's motion sampled at the rate under
test (bench.common.sample_frames), cycled with continuous counters; the nodes run with rate_hz
set to it. On the virtual bus its frames are prepared, then frozen out of the garbage
collector's way (``gc.freeze``, with the garbage of preparing them collected) before the play:
they are the bench's, not the PC's.

    python3 -m bench.latency --bus virtual                # host: bringup in this process
    python3 -m bench.latency --bus virtual --mode relay   # host: the floor, a bare relay
    python3 -m bench.latency --bus virtual --mode pair    # host: the floor and bringup, in turn
    python3 -m bench.latency --bus udp_multicast --mode pair  # the robot in its own process
    python3 -m bench.latency --bus udp_multicast --mode pair --bridge-alone  # + the bridge alone
    python3 -m bench.latency --bus vcan --mode bringup    # one process (python3 -m ... bringup)
    python3 -m bench.latency --bus vcan --mode processes  # bridge, force guide: two processes

    python3 -m bench.latency --bus virtual --mode pair --pm-qos   # the same, CPUs kept awake
    python3 -m bench.latency --bus virtual --mode pair --cpu-load 2   # a busy robot PC

On udp_multicast (python-can's bus across processes, over the host's multicast loopback) the
robot plays in a process of its own, as a robot on a CAN bus is outside the PC's processes:
no player holds this process's interpreter while it sends the rest of its sample. The
monitor runs in the robot's process (kernel receive stamps; read live there, it competes with
nothing under test); the stage split is the virtual bus's only (the answering socket's
stamps are not the monitor's). That process's garbage collector is off while it plays: a
robot never pauses, and its collector's passes over the monitor's growing list did.

Writes bench/results/latency-<bus>-<mode>.json (-pm-qos, -load2, -pinned before .json for the
conditions below), one machine record for all the files of a run. ``--mode pair`` writes the
relay's and the bringup's files: for each rate it runs the relay, then the bringup, ``--pairs``
times in turn (the samples split among them), so that the floor and the nodes meet the same
machine. This VM's speed changes by 2x within minutes; two runs minutes apart compare the
minutes.

``--bridge-alone`` (pair) adds a member to each turn, run between the relay and the bringup:
the bridge node alone, answering every sample with one fixed command (the relay's) in place of
the guide's (FixedAnswer). Its frames, checks, command gate and send are all there; the guide's
checks and pipeline are not. It writes latency-<bus>-bridge.json: what the bridge's share of
the answer costs against the same floor, so that the guide's share is the bringup's latency
less this one. The report takes it only beside the floor of its own run (their records agree).

``--pm-qos`` holds the kernel's CPU latency request (/dev/cpu_dma_latency, root) at 0 us for
the run: an idle CPU polls instead of halting, as a real-time tuning of the robot's PC would
have it. On this VM the same code, after a 10 ms sleep, then cost about half what it cost with
the CPUs left to halt (a halted virtual CPU most likely comes back to caches other work has
filled).

``--cpu-load N`` runs N busy processes (one Python loop each, normal scheduling) for the
runs: a robot PC doing other work at the same time (a visualiser, a recorder, a planner), here
as much of it as there are CPUs. (The player shares the nodes' process on the virtual bus, so
the load delays it too, and a player preempted in its burst holds the interpreter meanwhile.
Running the whole process under SCHED_FIFO, as ``chrt -f 50`` would, was tried and dropped:
Fast-DDS's two ``dds.asyn`` threads then took 99 % of both CPUs each, and the machine stalled.)

``--pin-robot`` (udp_multicast) runs the robot's process on a CPU of its own (the last one) and
this process on the others. The robot's process stands in for a robot on a CAN bus, whose frames
cost the PC no CPU time, yet at 1 kHz its player and monitor take about 70 % of a core; on two CPUs
that competes with the bridge's bus thread (about 50 % of a core at 1 kHz), which, once preempted,
works through the queued frames at half its speed (measured, 2026-12-24, four rounds of probes in
turn: the bringup's samples over 1 ms were 41-92 of 4,000 pinned against 82-249 as is; the bench's
own pairs showed no clear difference, bench/README.md). The nodes then have one CPU fewer than the
machine's, not more: the condition takes the stand-in's cost off the PC without handing the nodes
anything a robot's PC would not have.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
import contextlib
import gc
import json
import os
from pathlib import Path
import random
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time

from azimut_force_guide.bridge.bus import open_bus
from bench.common import (
    ICR_COMMAND_ID,
    looped_messages,
    machine,
    paced_send,
    percentiles_us,
    python,
    ROOT,
    sample_frames,
    STEER_IDS,
    table,
    write_result,
)
from bench.common import play as play_prepared
import can
import numpy as np

WARM_UP_S = 2.0


def frame_row(message: can.Message) -> tuple[float, int, bytes]:
    """Give what the monitor keeps of a frame: (timestamp, id, data)."""
    return (message.timestamp, message.arbitration_id, message.data)


def read_queued(bus: can.BusABC) -> list[tuple[float, int, bytes]]:
    """
    Read every frame a virtual bus holds (after the run).

    python-can's virtual bus stamps a frame when it is sent and queues it for every other bus
    on the channel without bound, so reading late loses nothing and changes no stamp.
    """
    frames = []
    while (message := bus.recv(0.0)) is not None:
        if not message.is_error_frame:
            frames.append(frame_row(message))
    return frames


class Monitor(threading.Thread):
    """Records (timestamp, id, data) of every frame, live (SocketCAN: the socket's buffer)."""

    def __init__(self, bus: can.BusABC) -> None:
        super().__init__(daemon=True)
        self.bus = bus
        self.frames: list[tuple[float, int, bytes]] = []
        self.running = True

    def run(self) -> None:
        """Receive until stopped."""
        while self.running:
            message = self.bus.recv(0.05)
            if message is not None and not message.is_error_frame:
                self.frames.append(frame_row(message))


class ReceiveStamps:
    """
    A bus that notes when each STEER_STATE frame was taken off it, by its send stamp.

    The thread that answers (the bridge's bus thread, the relay) reads through it: the time
    from a sample's last STEER_STATE frame to the command splits into the wait before that
    thread had the frame and the answer after (see stages_us). The virtual bus stamps a frame
    with the wall clock when it is sent, and the copies it hands out keep that stamp.
    """

    def __init__(
        self, bus: can.BusABC, taken: dict[float, float], clock: Callable[[], float] = time.time
    ) -> None:
        self._bus = bus
        self._taken = taken
        self._clock = clock  # the clock of the virtual bus's stamps

    def recv(self, timeout: float | None = None) -> can.Message | None:
        """Receive as the bus does; note a STEER_STATE frame's time (send stamp -> taken)."""
        message = self._bus.recv(timeout)
        if message is not None and message.arbitration_id in STEER_IDS:
            self._taken[message.timestamp] = self._clock()
        return message

    def __getattr__(self, name: str):
        return getattr(self._bus, name)


def stages_us(answered_pairs, taken: dict[float, float]) -> dict:
    """
    Give the p50 of the two stages of the answered samples, us.

    wait: from the last STEER_STATE frame's send to the answering thread taking it off the
    bus; answer: from there to the command's send.

    Args:
        answered_pairs: (last STEER_STATE stamp, command stamp) of each sample (answered).
        taken: When the answering thread took each STEER_STATE frame, by its send stamp.

    """
    wait, answer = [], []
    for sent, command in answered_pairs:
        if sent in taken:
            wait.append(taken[sent] - sent)
            answer.append(command - taken[sent])
    if not wait:
        return {}
    return {
        'wait_p50_us': float(np.percentile(wait, 50)) * 1e6,
        'answer_p50_us': float(np.percentile(answer, 50)) * 1e6,
    }


def answered(frames, codec) -> tuple[list[tuple[float, float]], int]:
    """
    Give each answered sample's (last STEER_STATE stamp, first command stamp); samples seen.

    The latency is the difference. A sample goes unanswered when the bridge sent a newer
    sample's command first: it keeps only the newest command (keep-last 1), by design.
    """
    steer_count: dict[int, int] = {}
    steer_times = [stamp for stamp, frame_id, _ in frames if frame_id in STEER_IDS]
    result, samples, first_time = [], 0, steer_times[0] if steer_times else 0.0
    pending: dict[int, float] = {}
    for stamp, frame_id, data in frames:
        if frame_id in STEER_IDS:
            counter = codec.decode(frame_id, data).counter
            steer_count[counter] = steer_count.get(counter, 0) + 1
            if steer_count[counter] == 4:
                steer_count[counter] = 0
                pending[counter] = stamp
                if stamp - first_time > WARM_UP_S:
                    samples += 1
        elif frame_id == ICR_COMMAND_ID:
            counter = codec.decode(frame_id, data).sample_counter
            start = pending.pop(counter, None)
            if start is not None and start - first_time > WARM_UP_S:
                result.append((start, stamp))
    return result, samples


def _overrides(rate_hz: float) -> dict:
    return {
        'rate_hz': rate_hz,
        'command_rate_hz': rate_hz,
        'auto_enable': True,
        # Under the firmware's watchdog of 10 sample periods, as the bridge requires.
        'command_timeout_s': min(0.05, 8.0 / rate_hz),
        # A VM stalls whole processes for 40-50 ms: the guide must not fault on that here.
        'input_timeout_s': 0.2,
        # And the player falls behind with it (it shares the process on the virtual bus, by
        # 130 ms once at 1 kHz); the robot never does. A guide faulted by that answers with
        # stops for the rest of the run: rate and loss are judged over a second here, and
        # half of it may be missing. (The faults are counted: guide_faults.)
        'rate_window_samples': int(rate_hz),
        'sample_loss_window': int(rate_hz),
        'max_sample_loss_fraction': 0.5,
    }


class FixedAnswer:
    """
    A stand-in for the guide in the bridge's bus thread: one fixed command for every sample.

    The relay's command (X = 1 m, Z = 0, p = 0): the bridge still assembles, checks, gates and
    sends it, the guide computes nothing (the SampleController of nodes/can_bridge.py).
    """

    COMMAND = (1.0, 0.0, 0.0)

    def __init__(self) -> None:
        self.samples = 0

    def on_sample(self, sample) -> tuple[float, float, float]:
        """Answer a sample with the fixed command."""
        self.samples += 1
        return self.COMMAND

    def observe(self) -> None:
        """Publish nothing: there is no guide output."""

    def on_tick(self, now_s: float) -> None:
        """Check nothing: there is no guide."""

    def on_hold(self, source: str, reason: str) -> None:
        """Ignore holds: the bridge's gate stops the commands itself."""

    def on_ticking(self, ticking: bool) -> None:
        """Keep no timers of its own."""


def run_bringup(
    rate_hz: float,
    count: int,
    traffic: list,
    taken: dict,
    bus: str = 'virtual',
    robot_cpu: int | None = None,
    fixed_answer: FixedAnswer | None = None,
) -> tuple[list, int | None]:
    """
    Run bringup in this process; give the monitor's frames and the guide's faults.

    On the virtual bus the bridge reads through ReceiveStamps, which fills taken; on
    udp_multicast the bridge opens its bus from its parameters, as on the robot. Given a
    fixed_answer the bridge node runs alone with it in the guide's place (no faults: None).
    The nodes are destroyed and the context shut down after the run.
    """
    from azimut_force_guide.nodes.bringup import make_nodes
    from azimut_force_guide.nodes.can_bridge import CanBridgeNode
    from azimut_force_guide.nodes.ros_common import freeze_heap
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    channel = _channel(bus)
    context = rclpy.Context()
    rclpy.init(context=context)
    params = {**_overrides(rate_hz), 'can_bus_type': bus, 'can_interface': channel}

    def stamped():
        return ReceiveStamps(can.Bus(interface='virtual', channel=channel), taken)

    node_kwargs = {
        'bus_factory': stamped if bus == 'virtual' else None,
        'context': context,
        'parameter_overrides': [Parameter(k, value=v) for k, v in params.items()],
    }
    if fixed_answer is not None:
        nodes = [CanBridgeNode(controller=fixed_answer, **node_kwargs)]
    else:
        nodes = make_nodes(**node_kwargs)
    freeze_heap()  # as run_node() does once the nodes are built
    executor = SingleThreadedExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    spinning = threading.Thread(target=executor.spin, daemon=True)
    spinning.start()
    robot = Robot(bus, channel, robot_cpu)
    time.sleep(1.0)
    robot.play(traffic, rate_hz, count)
    # Faults while the robot played (its silence after the last sample is a stale input).
    faults = None if fixed_answer is not None else nodes[1].guide.supervisor.fault_count
    time.sleep(0.5)
    for node in nodes:
        getattr(node, 'close', lambda: None)()
        node.destroy_node()
    executor.shutdown()
    spinning.join()
    context.try_shutdown()
    # Frozen with the heap (freeze_heap), the nodes' and the context's cycles would never be
    # collected: every run left its DDS participant and 8 threads behind (measured).
    del nodes, node, executor, context, node_kwargs
    gc.unfreeze()
    gc.collect()
    return robot.frames(), faults


def _channel(bus: str) -> str:
    if bus == 'virtual':
        return f'bench-latency-{os.getpid()}'
    # A multicast group of the run's own: nothing of another run or test reaches it.
    return f'239.77.{random.randrange(1, 251)}.{random.randrange(1, 251)}'


class Robot:
    """
    The robot of a run and the monitor that sees its frames and the answers.

    On the virtual bus both are in this process (they must be): the monitor's queue keeps
    every frame and is read after the run (a live reader would compete for the interpreter).
    On udp_multicast both run in a process of their own (``--play``), as a robot on a CAN
    bus is outside the PC's processes; the monitor reads live there, kernel-stamped.
    """

    def __init__(self, bus: str, channel: str, cpu: int | None = None) -> None:
        self._bus, self._channel, self._cpu = bus, channel, cpu
        self._monitor = can.Bus(interface=bus, channel=channel) if bus == 'virtual' else None
        self._process: subprocess.Popen | None = None
        self._dir = None if bus == 'virtual' else Path(tempfile.mkdtemp())
        self.cpus: set[int] | None = None  # the robot's process's, once it played (udp)

    def play(self, traffic: list, rate_hz: float, count: int) -> None:
        """Send count samples of traffic at rate_hz; return once the last one is out."""
        from azimut_force_guide.nodes.ros_common import freeze_heap

        prepared = looped_messages(traffic, rate_hz, count) if self._monitor is not None else None
        # Everything this process holds so far out of the collector's way, in the relay's turns
        # as in the bringup's: a bare relay program would not have numpy, scipy, rclpy and the
        # last turn's nodes for a full collection to scan. On the virtual bus that includes the
        # robot's frames, the bench's, not the PC's, with the garbage of preparing them
        # collected first (a full collection of 35-63 ms had fallen inside the 1 kHz play).
        freeze_heap()
        if prepared is not None:
            player = can.Bus(interface='virtual', channel=self._channel)
            play_prepared(player, prepared, rate_hz, count)
            player.shutdown()
            return
        # That process plays the very traffic given (written for it), cycled as here.
        samples = [[(frame_id, data.hex()) for frame_id, data in sample] for sample in traffic]
        (self._dir / 'traffic.json').write_text(json.dumps(samples))
        command = [python(), '-m', 'bench.latency', '--play', self._bus, self._channel]
        command += [f'{rate_hz!r}', str(count), str(self._dir), _cpu_arg(self._cpu)]
        self._process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, text=True)
        # The robot's process says when its last sample is out (it watches the answers on).
        if self._process.stdout.readline().strip() != PLAYED:
            raise SystemExit(f'the robot process failed (exit {self._process.wait()})')

    def frames(self) -> list:
        """Give (stamp, id, data) of every frame seen (call once, after play)."""
        if self._monitor is not None:
            frames = read_queued(self._monitor)
            self._monitor.shutdown()
            return frames
        if self._process.wait(timeout=60) != 0:
            raise SystemExit(f'the robot process failed (exit {self._process.returncode})')
        seen = json.loads((self._dir / 'frames.json').read_text())
        self.cpus = set(json.loads((self._dir / 'cpus.json').read_text()))
        shutil.rmtree(self._dir)
        return [(t, i, bytes.fromhex(d)) for t, i, d in seen]


PLAYED = 'played'
NO_CPU = '-'  # --play's CPU when the robot's process is not pinned


def _cpu_arg(cpu: int | None) -> str:
    return NO_CPU if cpu is None else str(cpu)


def pin_threads(cpus: set[int]) -> None:
    """Keep every thread of this process on cpus (threads started later inherit it)."""
    os.sched_setaffinity(0, cpus)  # this one first: what it starts from now on inherits it
    for task in os.listdir('/proc/self/task'):
        try:
            os.sched_setaffinity(int(task), cpus)
        except ProcessLookupError:
            continue  # it ended since the listing


def split_cpus(cpus: set[int]) -> tuple[int, set[int]]:
    """
    Give the robot's CPU (the last) and the others, this process's, for ``--pin-robot``.

    Raises:
        SystemExit: Fewer than two CPUs to split.

    """
    ordered = sorted(cpus)
    if len(ordered) < 2:
        raise SystemExit(f'--pin-robot needs two CPUs, this process may use {ordered}')
    return ordered[-1], set(ordered[:-1])


def play_robot(
    bus: str, channel: str, rate_hz: float, count: int, folder: Path, cpu: int | None = None
) -> None:
    """
    Play folder's traffic.json, watch the bus (``--play``); write what it saw (frames.json).

    With a cpu, the process runs on that CPU alone (``--pin-robot``), its threads all made
    after this.
    """
    if cpu is not None:
        pin_threads({cpu})
    traffic = [
        [(frame_id, bytes.fromhex(data)) for frame_id, data in sample]
        for sample in json.loads((folder / 'traffic.json').read_text())
    ]
    monitor = Monitor(can.Bus(interface=bus, channel=channel))
    monitor.start()
    player = can.Bus(interface=bus, channel=channel)
    # A robot's firmware never pauses. This process would: the monitor keeps every frame, and
    # the cyclic collector's full passes over that growing list stopped the player, which then
    # sent the late samples in a burst; working through it one sample at a time, the bridge
    # took samples off its socket up to 25 ms late at 1 kHz (measured). Nothing here is
    # garbage before the process ends.
    gc.disable()
    try:
        time.sleep(0.5)  # both sockets joined before the first sample
        paced_send(player, traffic, rate_hz, count)
        print(PLAYED, flush=True)
        time.sleep(0.5)  # the last answers
    finally:
        monitor.running = False
        monitor.join()
        player.shutdown()
        monitor.bus.shutdown()
    seen = [(t, i, d.hex()) for t, i, d in monitor.frames]
    (folder / 'frames.json').write_text(json.dumps(seen))
    (folder / 'cpus.json').write_text(json.dumps(sorted(os.sched_getaffinity(0))))


class Relay(threading.Thread):
    """
    The floor: a bare python-can relay, no ROS and no pipeline.

    It receives on the bus and, on a sample's fourth STEER_STATE frame, sends at once one
    ICR_COMMAND carrying that sample's counter (the frames are encoded beforehand): what any
    Python answer on this bus and machine costs at least.
    """

    def __init__(self, bus: can.BusABC, codec) -> None:
        super().__init__(daemon=True)
        from azimut_force_guide.protocol.messages import IcrCommand

        self.bus = bus
        self.running = True
        self._answers = {}
        for counter in range(256):
            frame_id, data = codec.encode(IcrCommand(1.0, 0.0, 0.0, 1, False, counter))
            self._answers[counter] = can.Message(
                arbitration_id=frame_id, data=data, is_extended_id=False
            )

    def run(self) -> None:
        """Answer until stopped."""
        seen: dict[int, int] = {}
        while self.running:
            message = self.bus.recv(0.05)
            if message is None or message.arbitration_id not in STEER_IDS:
                continue
            counter = message.data[7]  # STEER_STATE's counter byte (the DBC's last byte)
            seen[counter] = seen.get(counter, 0) + 1
            if seen[counter] == 4:
                seen[counter] = 0
                self.bus.send(self._answers[counter])


def run_relay(
    rate_hz: float,
    count: int,
    traffic: list,
    codec,
    taken: dict,
    bus: str = 'virtual',
    robot_cpu: int | None = None,
) -> list:
    """Run the bare relay (on the virtual bus reading through ReceiveStamps); give the frames."""
    channel = _channel(bus)
    answering = can.Bus(interface=bus, channel=channel)
    relay = Relay(ReceiveStamps(answering, taken) if bus == 'virtual' else answering, codec)
    relay.start()
    robot = Robot(bus, channel, robot_cpu)
    time.sleep(0.5)
    robot.play(traffic, rate_hz, count)
    time.sleep(0.5)
    relay.running = False
    relay.join()
    relay.bus.shutdown()
    return robot.frames()


def run_vcan(
    rate_hz: float, count: int, traffic: list, mode: str, channel: str, log_dir: Path
) -> list:
    """Run the nodes as processes on SocketCAN; return the monitor's frames."""
    args = ['--ros-args', '-p', f'can_interface:={channel}']
    for key, value in _overrides(rate_hz).items():
        args += ['-p', f'{key}:={str(value).lower() if isinstance(value, bool) else value}']
    commands = ['bringup'] if mode == 'bringup' else ['bridge', 'force-guide']
    processes = [
        subprocess.Popen(
            [python(), '-m', 'azimut_force_guide', command, *args],
            stdout=open(log_dir / f'latency-{command}-{rate_hz:g}.log', 'w'),
            stderr=subprocess.STDOUT,
        )
        for command in commands
    ]
    # The monitor must lose nothing: the bridge's receive buffer (32 MiB), set the same way.
    monitor_bus = open_bus(
        'socketcan', channel, (*sorted(STEER_IDS), ICR_COMMAND_ID), 32 * 1024 * 1024
    )
    monitor = Monitor(monitor_bus)
    monitor.start()
    player = can.Bus(interface='socketcan', channel=channel, receive_own_messages=False)
    # Until the bridge sends (its stop commands) and discovery has settled.
    deadline = time.monotonic() + 120
    while not any(f[1] == ICR_COMMAND_ID for f in list(monitor.frames)):
        if time.monotonic() > deadline:
            raise SystemExit('the nodes never came up')
        time.sleep(0.2)
    time.sleep(5.0)
    monitor.frames.clear()
    paced_send(player, traffic, rate_hz, count)
    time.sleep(1.0)
    monitor.running = False
    monitor.join()
    for process in processes:
        process.send_signal(signal.SIGINT)
    for process in processes:
        process.wait(60)
    player.shutdown()
    monitor_bus.shutdown()
    return monitor.frames


@contextlib.contextmanager
def cpu_latency_held(microseconds: int):
    """
    Hold the kernel's PM QoS CPU latency request at microseconds while the block runs.

    The request lasts while /dev/cpu_dma_latency stays open; closing it gives it back.

    Raises:
        SystemExit: The device cannot be opened (it needs root) or written.

    """
    try:
        device = open('/dev/cpu_dma_latency', 'wb', buffering=0)  # noqa: SIM115 - held open
    except OSError as error:
        raise SystemExit(f'--pm-qos needs /dev/cpu_dma_latency (root): {error}') from error
    try:
        device.write(struct.pack('i', microseconds))
        yield
    finally:
        device.close()


@contextlib.contextmanager
def busy_processes(count: int):
    """Run count busy processes (normal scheduling) while the block runs."""
    hogs = [
        subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(count)
    ]
    try:
        yield
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


def condition_suffix(pm_qos: bool, cpu_load: int, robot_pinned: bool = False) -> str:
    """Give the result files' suffix for the machine's condition ('' as is)."""
    return (
        ('-pm-qos' if pm_qos else '')
        + (f'-load{cpu_load}' if cpu_load else '')
        + ('-pinned' if robot_pinned else '')
    )


def condition_label(result: dict) -> str:
    """Say under which condition a result was measured ('as is' for none)."""
    parts = []
    if result.get('pm_qos'):
        parts.append('PM QoS 0 us')
    if result.get('cpu_load'):
        parts.append(f'{result["cpu_load"]} busy processes')
    if result.get('robot_cpu') is not None:
        parts.append(f'the robot alone on CPU {result["robot_cpu"]}')
    return ', '.join(parts) or 'as is'


def run_row(run: dict) -> list:
    """Give the rate, samples, unanswered, p50 / p99 / max ms of one rate's run."""
    return [
        f'{run["rate_hz"]:g}',
        run['samples'],
        run['unanswered'],
        f'{run.get("p50_us", 0) / 1e3:.2f}',
        f'{run.get("p99_us", 0) / 1e3:.2f}',
        f'{run.get("max_us", 0) / 1e3:.2f}',
    ]


def main() -> int:
    """Run the rates, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--bus', choices=['virtual', 'udp_multicast', 'vcan'], default='virtual')
    parser.add_argument(
        '--mode',
        choices=['bringup', 'processes', 'relay', 'pair'],
        default='bringup',
        help='relay: the floor, a bare python-can relay on the same bus (not vcan); '
        'pair: the relay and bringup in turn (not vcan)',
    )
    parser.add_argument(
        '--play',
        nargs=6,
        metavar=('BUS', 'CHANNEL', 'RATE_HZ', 'COUNT', 'FOLDER', 'CPU'),
        help=argparse.SUPPRESS,  # the robot's process of a udp_multicast run
    )
    parser.add_argument('--pairs', type=int, default=3, help='pair: relay/bringup turns')
    parser.add_argument('--rates', type=float, nargs='+', default=[100.0, 500.0, 1000.0])
    parser.add_argument('--samples', type=int, default=10_000)
    parser.add_argument('--channel', default='vcan0')
    parser.add_argument(
        '--pm-qos',
        action='store_true',
        help='hold /dev/cpu_dma_latency at 0 us during the runs (CPUs poll, never halt)',
    )
    parser.add_argument(
        '--cpu-load', type=int, default=0, help='run this many busy processes during the runs'
    )
    parser.add_argument(
        '--bridge-alone',
        action='store_true',
        help='pair: the bridge node with a fixed answer in place of the guide, run in each turn',
    )
    parser.add_argument(
        '--pin-robot',
        action='store_true',
        help="udp_multicast: the robot's process alone on the last CPU, this one on the others",
    )
    args = parser.parse_args()
    if args.play:
        bus, channel, rate_hz, count, folder, cpu = args.play
        robot_cpu = None if cpu == NO_CPU else int(cpu)
        play_robot(bus, channel, float(rate_hz), int(count), Path(folder), robot_cpu)
        return 0
    if args.pin_robot and (args.bus != 'udp_multicast' or args.cpu_load):
        parser.error('--pin-robot is for udp_multicast (a robot process), without --cpu-load')
    if args.bridge_alone and args.mode != 'pair':
        parser.error('--bridge-alone is a member of the pairs (--mode pair)')
    if args.bus == 'vcan' and args.cpu_load:
        parser.error('--cpu-load is for the host runs (virtual)')
    if args.bus != 'vcan' and args.mode == 'processes':
        parser.error('--mode processes runs on vcan')
    if args.bus == 'vcan' and args.mode in ('relay', 'pair'):
        parser.error('--mode relay and pair run on the host (virtual, udp_multicast)')
    from azimut_force_guide.protocol.codec import AzimutCodec

    codec = AzimutCodec()
    log_dir = Path(__file__).resolve().parent / 'results'
    log_dir.mkdir(exist_ok=True)
    args.robot_cpu = None
    if args.pin_robot:
        args.robot_cpu, own = split_cpus(os.sched_getaffinity(0))
        pin_threads(own)
    with contextlib.ExitStack() as conditions:
        conditions.enter_context(busy_processes(args.cpu_load))
        if args.pm_qos:
            conditions.enter_context(cpu_latency_held(0))
        runs = measure(args, codec, log_dir)
    suffix = condition_suffix(args.pm_qos, args.cpu_load, args.pin_robot)
    where = machine()  # one record for the run's files: the report pairs them by it
    for mode, mode_runs in runs.items():
        rows = [[mode, *run_row(run)] for run in mode_runs]
        header = ['nodes', 'rate Hz', 'samples', 'unanswered', 'p50 ms', 'p99 ms', 'max ms']
        print(table(rows, header))
        result = {
            'bus': args.bus,
            'mode': mode,
            'pm_qos': args.pm_qos,
            'cpu_load': args.cpu_load,
            'robot_cpu': args.robot_cpu,
            'runs': mode_runs,
        }
        path = write_result(f'latency-{args.bus}-{mode}{suffix}', result, where)
        print(f'wrote {path}')
    return 0


def measure(args, codec, log_dir: Path) -> dict[str, list]:
    """Run every rate (pair: the relay, the bridge alone, bringup in turn); give the runs."""
    modes = [args.mode]
    if args.mode == 'pair':
        modes = ['relay', 'bridge', 'bringup'] if args.bridge_alone else ['relay', 'bringup']
    turns = args.pairs if args.mode == 'pair' else 1
    runs: dict[str, list] = {mode: [] for mode in modes}
    for rate_hz in args.rates:
        traffic = sample_frames(rate_hz)
        values: dict[str, list] = {mode: [] for mode in modes}
        pairs: dict[str, list] = {mode: [] for mode in modes}
        taken: dict[str, dict] = {mode: {} for mode in modes}  # the virtual bus only
        counts = {mode: [0, 0, 0.0] for mode in modes}  # samples, unanswered, wall s
        guide_faults: dict[str, int] = {}  # a faulted guide answers with stops
        for _ in range(turns):
            for mode in modes:
                count = args.samples // turns + int(WARM_UP_S * rate_hz)
                started = time.monotonic()
                faults = None  # the relay has no guide; the processes' are not visible here
                if mode == 'relay':
                    frames = run_relay(
                        rate_hz, count, traffic, codec, taken[mode], args.bus, args.robot_cpu
                    )
                elif args.bus != 'vcan':
                    frames, faults = run_bringup(
                        rate_hz,
                        count,
                        traffic,
                        taken[mode],
                        args.bus,
                        args.robot_cpu,
                        fixed_answer=FixedAnswer() if mode == 'bridge' else None,
                    )
                else:
                    frames = run_vcan(rate_hz, count, traffic, mode, args.channel, log_dir)
                answered_pairs, samples = answered(frames, codec)
                unanswered = samples - len(answered_pairs)
                values[mode] += [command - sent for sent, command in answered_pairs]
                pairs[mode] += answered_pairs
                counts[mode][0] += samples
                counts[mode][1] += unanswered
                counts[mode][2] += time.monotonic() - started
                if faults is not None:
                    guide_faults[mode] = guide_faults.get(mode, 0) + faults
        for mode in modes:
            samples, unanswered, wall_s = counts[mode]
            run = {
                'rate_hz': rate_hz,
                'samples': samples,
                'unanswered': unanswered,
                'wall_s': wall_s,
                'turns': turns,
                **({'guide_faults': guide_faults[mode]} if mode in guide_faults else {}),
                **percentiles_us(values[mode]),
                **stages_us(pairs[mode], taken[mode]),
            }
            runs[mode].append(run)
            print(f'{args.bus} {mode} {rate_hz:g} Hz: {run}', flush=True)
    return runs


if __name__ == '__main__':
    sys.exit(main())
