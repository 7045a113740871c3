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
The fault table (README, Safety): each fault injected into a moving robot, in lockstep.

Bringup (bridge and guide in one process, as on the robot) runs on an injected clock; the
robot side is the synthetic push of push_forward.log (test/fixtures/make_logs.py), played
sample by sample (test/can_tiers.py: play_in_lockstep) with the fault written into its frames.
For every row the test asserts the three rules of the README's safety section:

1. zero velocity: from the fault's detection (within ``detect_samples`` of its start; at once
   for most) every ICR_COMMAND on the bus has p = 0 and enable = 0, until a person re-enables;
2. a diagnostic naming the cause in /diagnostics;
3. the re-enable rule: refused, with the cause, while it holds; accepted once it is gone and a
   rate window of samples has come since; then the push moves the robot again.

The rows whose outcome SocketCAN can change run on vcan0 too: error frames (bus-off) and a
second socket sending ICR_COMMAND (a second master; SocketCAN does not echo a socket's own
frames, other sockets see them). In lockstep the frames carry the injected clock's stamps on
either bus, so the e-stop frame and the lost samples test the same logic on both: they run on
the virtual bus only (the vcan tier runs in an emulated guest, 13-50x slower).
"""

from __future__ import annotations

from collections.abc import Callable
import copy
from dataclasses import dataclass, field
import threading
import time

from azimut_force_guide.bridge.bus import open_bus
from azimut_force_guide.nodes.bringup import make_nodes
from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.protocol.messages import Estop, IcrCommand, RobotStatus
import can
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from ..can_tiers import (
    make_tier,
    Monitor,
    play_in_lockstep,
    RestampingBus,
    SampleOrder,
    wait_until,
)
from ..support import FakeClock, log_messages, stop_spinning

CODEC = AzimutCodec()
PERIOD_S = 0.01
FAULT_AT = 90  # sample index: the robot moves by then
FAULT_SAMPLES = 20
RECOVERY_SAMPLES = 60  # the rate window (50 samples) and some


def samples_of(messages: list) -> list[list]:
    """Group the log's frames by sample period (the log's PC commands left out)."""
    start = messages[0].timestamp
    groups: list[list] = []
    for message in messages:
        if message.arbitration_id == 0x100 and not message.is_error_frame:
            continue
        k = int(round((message.timestamp - start) / PERIOD_S - 0.45))
        while len(groups) <= k:
            groups.append([])
        groups[k].append(message)
    return groups


def edited(message, **signals) -> can.Message:
    """Re-encode a frame with some signals changed (through the DBC)."""
    record = CODEC.decode(message.arbitration_id, message.data)
    changed = copy.copy(message)
    changed.data = bytearray(CODEC.encode(type(record)(**{**record.__dict__, **signals}))[1])
    return changed


def frame(record, stamp_s: float) -> can.Message:
    frame_id, data = CODEC.encode(record)
    return can.Message(
        timestamp=stamp_s, arbitration_id=frame_id, data=data, is_extended_id=False
    )


def each_frame(frame_id: int, **signals):
    """Injection: change signals of one frame id in every faulty sample."""

    def inject(group: list, k: int) -> list:
        return [edited(m, **signals) if m.arbitration_id == frame_id else m for m in group]

    return inject


def stuck_torque(group: list, k: int) -> list:
    return [edited(m, torque_nm=0.321) if m.arbitration_id == 0x112 else m for m in group]


def torque_glitch(group: list, k: int) -> list:
    if k != FAULT_AT:
        return group
    return [edited(m, torque_nm=8.0) if m.arbitration_id == 0x113 else m for m in group]


def wheel_speed_glitch(group: list, k: int) -> list:
    # One sample's wheel 1 reads 2.9 m/s slower than it rolls (within the 3 m/s bound).
    if k != FAULT_AT:
        return group
    return reads_more(0x121, 'wheel_speed_m_s', -2.9)(group, k)


def reads_more(frame_id: int, name: str, delta: float):
    """Injection: one frame id's signal reads delta more than the robot's own reading."""

    def inject(group: list, k: int) -> list:
        return [
            edited(m, **{name: getattr(CODEC.decode(m.arbitration_id, m.data), name) + delta})
            if m.arbitration_id == frame_id
            else m
            for m in group
        ]

    return inject


def wheel_module_silent(group: list, k: int) -> list:
    return [m for m in group if m.arbitration_id != 0x123]


def robot_status_silent(group: list, k: int) -> list:
    return [m for m in group if m.arbitration_id != 0x140]


def robot_reports_fault(group: list, k: int) -> list:
    stamp = group[0].timestamp
    return [frame(RobotStatus(1, 2, 2, 25.2, k % 256), stamp - 0.0005)] + group


def button_estop(group: list, k: int) -> list:
    return [frame(Estop(1, 1, True, k % 256), group[0].timestamp - 0.0005)] + group


def second_master(group: list, k: int) -> list:
    command = IcrCommand(1.0, 0.0, -1.0, 1, True, k % 256)
    return [frame(command, group[0].timestamp + 0.0001)] + group


def second_sender_of_steer_frames(group: list, k: int) -> list:
    # Another node sends wheel 3's STEER_STATE just before the module does, 0.5 N m more: its
    # frame completes the sample, the module's own then contradicts it.
    out = []
    for message in group:
        if message.arbitration_id == 0x113:
            torque = CODEC.decode(message.arbitration_id, message.data).torque_nm
            forged = edited(message, torque_nm=torque + 0.5)
            forged.timestamp = message.timestamp - 1e-5
            out.append(forged)
        out.append(message)
    return out


def second_stream_ahead(group: list, k: int) -> list:
    # Another sender plays whole samples of its own two counters ahead of the robot's, 0.5 N m
    # more on every steering joint (a replay, a simulator on the wrong bus): its samples come
    # out newest, and the robot's own frames all look late.
    out = list(group)
    for message in group:
        if 0x110 <= message.arbitration_id <= 0x113 or 0x120 <= message.arbitration_id <= 0x123:
            record = CODEC.decode(message.arbitration_id, message.data)
            signals = {'counter': (record.counter + 2) % 256}
            if message.arbitration_id <= 0x113:
                signals['torque_nm'] = record.torque_nm + 0.5
            out.append(_shifted(edited(message, **signals), 0.001))
    return out


def two_of_three_lost(group: list, k: int) -> list:
    return group if (k - FAULT_AT) % 3 == 0 else []


def bus_off(group: list, k: int) -> list:
    if k != FAULT_AT:
        return group
    error = can.Message(
        timestamp=group[0].timestamp - 0.001,
        arbitration_id=0x040,
        is_error_frame=True,
        data=bytes(8),
    )
    return [error] + group


def silence(group: list, k: int) -> list:
    return []


def at_50_hz(group: list, k: int) -> list:
    # The robot samples every 20 ms: each sample comes a period later than the one before
    # would have (counters consecutive: nothing is lost on the bus).
    delay_s = (k - FAULT_AT) * PERIOD_S
    return [_shifted(m, delay_s) for m in group]


def _shifted(message, delay_s: float) -> can.Message:
    late = copy.copy(message)
    late.timestamp = message.timestamp + delay_s
    return late


@dataclass(frozen=True)
class Row:
    """
    One fault of the table.

    Attributes:
        name: What goes wrong.
        inject: Rewrites one sample's frames while the fault lasts (sample index given).
        cause: What /diagnostics and the refused re-enable must say.
        detect_samples: Samples from the fault's start to its detection.
        recovery_samples: Healthy samples after the fault before the re-enable.
        during: An action half-way through the fault (before the re-enable is tried).
        after: Frames (or actions) that end the fault, run when its samples are over.
        vcan: The row depends on the bus itself: run it on vcan0 too.
        parameters: Parameters of the rig (read-only ones set at start).
        delay_after_s: The samples after the fault come this much later than in the log.

    """

    name: str
    inject: Callable[[list, int], list]
    cause: str
    detect_samples: int = 0
    recovery_samples: int = RECOVERY_SAMPLES
    during: Callable[[BringupRig], None] | None = None
    after: Callable[[BringupRig, float], None] | None = None
    vcan: bool = False
    parameters: dict = field(default_factory=dict)
    delay_after_s: float = 0.0


def bus_restarted(rig: BringupRig, stamp_s: float) -> None:
    restarted = can.Message(
        timestamp=stamp_s, arbitration_id=0x100, is_error_frame=True, data=bytes(8)
    )
    rig.clock.now_s = stamp_s
    rig.player_bus.send(restarted)


def release_and_reset_estop(rig: BringupRig, stamp_s: float) -> None:
    rig.clock.now_s = stamp_s
    rig.player_bus.send(frame(Estop(1, 1, False, 0), stamp_s))
    rig.pending_reset = True


def go_quiet(rig: BringupRig) -> None:
    """Let the steady clock run through the silence, so that the bus thread's ticks see it."""
    start = rig.clock.now_s
    for k in range(1, FAULT_SAMPLES + 1):
        rig.clock.now_s = start + k * PERIOD_S
        time.sleep(0.02)  # pacing only: the assertions wait for events, not for time
    wait_until(lambda: rig.guide.guide.supervisor.fault_count, 'the stale-input fault')


ROWS = [
    Row('steering module fault bit', each_frame(0x112, fault=True), 'steering fault on wheel 2'),
    # The WHEEL_STATE frames follow the STEER_STATE frames that complete a sample: the answer
    # to the first faulty sample went out before its wheels were read.
    Row(
        'drive module fault bit',
        each_frame(0x121, fault=True),
        'drive fault on wheel 1',
        detect_samples=1,
    ),
    # Judged on the mean of 10 periods: beyond 0.05 m/s on the fourth wheel set that says so
    # (the first period's mean speed is half faulty), which comes after its sample's answer.
    Row(
        'a wheel speed its encoder does not show',
        reads_more(0x122, 'wheel_speed_m_s', 0.2),  # wheel 2's, a drifting speed sensor
        'wheel speed disagrees with the encoder on wheel 2',
        detect_samples=4,
    ),
    # The newest complete wheel set is the one before the fault: the sixth sample without one
    # holds (command_timeout_s, 50 ms, is five periods).
    Row(
        'a wheel module goes silent',
        wheel_module_silent,
        'no complete WHEEL_STATE set for more than 5 samples',
        detect_samples=6,
    ),
    Row('ROBOT_STATUS in fault', robot_reports_fault, 'robot reports fault (fault code 2)'),
    # ROBOT_STATUS comes with every tenth sample, the last one with the one before the fault:
    # the sixth sample without it is more than 0.15 s after it.
    Row(
        'ROBOT_STATUS goes silent',
        robot_status_silent,
        'no ROBOT_STATUS for more than 0.15 s',
        detect_samples=6,
        parameters={'robot_status_timeout_s': 0.15},
    ),
    Row(
        'e-stop button (ESTOP frame of node 1)',
        button_estop,
        'e-stop latched',
        after=release_and_reset_estop,
    ),
    Row(
        'a second ICR_COMMAND master on the bus',
        second_master,
        'second master',
        vcan=True,
        parameters={'foreign_command_hold_s': 0.1},
    ),
    # The first forged sample is answered before the module's frame shows the conflict.
    Row(
        "a second sender of the robot's STEER_STATE frames",
        second_sender_of_steer_frames,
        'two different frames for one wheel and sample',
        detect_samples=1,
        parameters={'foreign_command_hold_s': 0.1},
    ),
    # Its first sample is answered before the robot's next frames show the stream.
    Row(
        "a second stream of the robot's frames, counters ahead",
        second_stream_ahead,
        'a frame for a sample older than the newest',
        detect_samples=1,
        parameters={'foreign_command_hold_s': 0.1},
    ),
    Row(
        'two of three samples lost on the bus',
        two_of_three_lost,
        'samples lost on the bus',
        detect_samples=9,
        recovery_samples=110,  # the lost samples must leave the 100-sample window
    ),
    Row('CAN bus-off', bus_off, 'CAN bus bus-off', after=bus_restarted, vcan=True),
    Row(
        'DEA torque at the int16 limit',
        each_frame(0x110, torque_nm=32.767),
        'DEA torque beyond +-15 N m on front_left',
    ),
    Row(
        'steer angle beyond the mechanical stop',
        each_frame(0x111, steer_angle_rad=3.2767),
        'steer angle beyond +-1.621 rad',
    ),
    Row('a torque glitch of 8 N m', torque_glitch, 'DEA torque jumped'),
    # 10 m/s fits the wire (32.767 m/s): a broken encoder's reading, or a forged frame. The
    # guide reads the latest complete wheel set, whose frames follow the sample's steer frames.
    Row(
        'a wheel speed no wheel reaches',
        each_frame(0x121, wheel_speed_m_s=10.0),
        'beyond any the wheels reach',
        detect_samples=1,
    ),
    # A one-sample glitch the inertia compensation would read as a push. The bridge's encoder
    # check holds on the glitched wheel set itself (a mean of 10 periods: 0.29 m/s); the
    # guide's jump check (the separate nodes' only one) would see it with the next sample.
    Row(
        'a one-sample wheel speed glitch of 2.9 m/s',
        wheel_speed_glitch,
        'wheel speed disagrees with the encoder on wheel 1',
        detect_samples=1,
    ),
    # Judged on the mean over 0.1 s (10 periods) beyond 1 rad/s: 1.5 rad/s in the first
    # faulty period, 3 in each after, so on the fourth (the log's own residuals are within
    # 0.11 rad/s on that mean); five leave room for them.
    Row(
        'a steer rate its angle does not show',
        reads_more(0x112, 'steer_rate_rad_s', 3.0),  # wheel 2's, a drifting rate sensor
        'steer rate disagrees with the steer angle',
        detect_samples=5,
    ),
    Row(
        'the robot samples at 50 Hz',
        at_50_hz,
        'or a robot slower than rate_hz',
        detect_samples=6,
        # The missing periods must leave the 100-sample window, and then a rate window (50)
        # of samples must follow the last one that showed the loss.
        recovery_samples=160,
        delay_after_s=FAULT_SAMPLES * PERIOD_S,
    ),
    Row(
        'a stuck DEA torque',
        stuck_torque,
        'DEA torque stuck',
        detect_samples=20,
        parameters={'stuck_samples': 20},
    ),
    # The robot's counter ran on through the silence: 20 samples lost on the bus, which hold
    # the robot until they leave the bridge's 100-sample window.
    Row(
        'the robot goes silent',
        silence,
        'stale input',
        during=go_quiet,
        recovery_samples=110,
    ),
]


class BringupRig:
    """Bringup on an injected clock; a player, a monitor, a probe for services and diagnostics."""

    def __init__(self, tier, **parameters) -> None:
        self.clock = FakeClock()
        self.tier = tier
        overrides = [
            Parameter('auto_enable', value=True),
            Parameter('can_bus_type', value=tier.bus_type),
            Parameter('can_interface', value=tier.channel),
            Parameter('diagnostics_period_s', value=0.05),
        ] + [Parameter(k, value=v) for k, v in parameters.items()]
        factory = tier.bridge_factory(CODEC.frame_ids) or (
            lambda: open_bus('socketcan', tier.channel, CODEC.frame_ids)
        )
        self.nodes = make_nodes(
            bus_factory=lambda: RestampingBus(factory(), self.clock),
            clock=self.clock,
            parameter_overrides=overrides,
        )
        self.bridge, self.guide = self.nodes
        self.probe = rclpy.create_node('fault_table_probe')
        self.diagnostics: list[DiagnosticArray] = []
        self.probe.create_subscription(
            DiagnosticArray, '/diagnostics', self.diagnostics.append, 100
        )
        self.executor = SingleThreadedExecutor()
        for node in [*self.nodes, self.probe]:
            self.executor.add_node(node)
        self._spinner = threading.Thread(target=self.executor.spin, daemon=True)
        self._spinner.start()
        self.player_bus = tier.bus()
        self.monitor = Monitor(tier.bus())
        self.monitor.start()
        self.order = SampleOrder()
        self.pending_reset = False
        wait_until(lambda: self.bridge.bus_up, 'the bridge opening the bus')

    def play(self, groups: list[list]) -> list[IcrCommand]:
        """Play samples in lockstep; return the bridge's ICR_COMMAND frames that followed."""
        mark = len(self.monitor.frames)
        messages = [m for g in groups for m in g]
        play_in_lockstep(self.player_bus, messages, self.monitor, self.clock, self.order)
        injected = {bytes(m.data) for m in messages if m.arbitration_id == 0x100}
        return [
            CODEC.decode(m.arbitration_id, m.data)
            for m in self.monitor.frames[mark:]
            if m.arbitration_id == 0x100
            and not m.is_error_frame
            and bytes(m.data) not in injected  # a second master's frames: not the bridge's
        ]

    def call(self, kind, service: str, request):
        client = self.probe.create_client(kind, service)
        assert client.wait_for_service(timeout_sec=30.0)
        future = client.call_async(request)
        wait_until(future.done, f'the answer of {service}')
        return future.result()

    def enable(self):
        return self.call(SetBool, '/force_guide/enable', SetBool.Request(data=True))

    def set_parameters(self, node: str, **values):
        """Set parameters as `ros2 param set` does; return the results."""
        client = AsyncParameterClient(self.probe, node)
        assert client.wait_for_services(timeout_sec=30.0)
        future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        wait_until(future.done, f'the answer to set_parameters {values}')
        return future.result().results

    def guide_samples(self) -> int:
        """Count the samples the guide took."""
        return self.guide.samples_taken

    def said(self, words: str) -> bool:
        return any(
            words in status.message for array in self.diagnostics for status in array.status
        )

    def close(self) -> None:
        for node in self.nodes:
            getattr(node, 'close', lambda: None)()
        self.monitor.stop()
        stop_spinning(self.executor, self._spinner)
        for node in [*self.nodes, self.probe]:
            node.destroy_node()
        self.player_bus.shutdown()
        self.monitor._bus.shutdown()


def moving(commands: list[IcrCommand]) -> bool:
    return any(c.enable and c.velocity_ratio != 0.0 for c in commands)


def stopped(commands: list[IcrCommand]) -> bool:
    return bool(commands) and all(not c.enable and c.velocity_ratio == 0.0 for c in commands)


def check_row(tier, row: Row) -> None:
    rig = BringupRig(tier, **row.parameters)
    try:
        groups = samples_of(log_messages('push_forward.log'))
        end = FAULT_AT + FAULT_SAMPLES
        groups[end:] = [[_shifted(m, row.delay_after_s) for m in g] for g in groups[end:]]
        assert moving(rig.play(groups[:FAULT_AT])), 'the push moves the robot before the fault'

        faulty = [row.inject(groups[k], k) for k in range(FAULT_AT, end)]
        rig.play(faulty[: row.detect_samples])  # the fault is not known yet
        halfway = (FAULT_SAMPLES + row.detect_samples) // 2
        detected = row.detect_samples
        held = rig.play(faulty[detected:halfway])
        if row.during is not None:
            row.during(rig)
        refused = rig.enable()
        held += rig.play(faulty[halfway:])
        if row.after is not None:
            row.after(rig, groups[end][0].timestamp - 0.002)
        recovery_end = end + row.recovery_samples
        recovery = groups[end:recovery_end]
        held += rig.play(recovery)
        assert stopped(held), f'{row.name}: the robot moved while held'
        assert not refused.success and row.cause in refused.message, refused.message
        wait_until(lambda: rig.said(row.cause), f'/diagnostics naming "{row.cause}"')

        if rig.pending_reset:
            reset = rig.call(Trigger, '/can_bridge/reset_estop', Trigger.Request())
            assert reset.success, reset.message
        enabled = rig.enable()
        assert enabled.success, enabled.message
        after = end + row.recovery_samples
        assert moving(rig.play(groups[after:][:30])), 'the push moves it again'
    finally:
        rig.close()


@pytest.mark.parametrize('row', ROWS, ids=[row.name for row in ROWS])
def test_every_fault_stops_the_robot_says_why_and_holds_until_it_is_gone(ros, row):
    check_row(make_tier('virtual'), row)


VCAN_ROWS = [row for row in ROWS if row.vcan]


@pytest.mark.vcan
@pytest.mark.parametrize('row', VCAN_ROWS, ids=[row.name for row in VCAN_ROWS])
def test_the_bus_faults_on_socketcan(ros, row):
    check_row(make_tier('vcan'), row)


def test_a_hold_stops_the_robot_at_once_not_at_the_next_tick_or_sample(ros):
    # The steady clock stands still after the push: no tick falls due and no sample comes,
    # so the stop can only be the hold's own.
    rig = BringupRig(make_tier('virtual'))
    try:
        groups = samples_of(log_messages('push_forward.log'))
        assert moving(rig.play(groups[:FAULT_AT]))
        mark = len(rig.monitor.frames)
        rig.player_bus.send(frame(Estop(1, 1, True, 0), groups[FAULT_AT][0].timestamp))

        def stop_sent() -> bool:
            frames = [m for m in rig.monitor.frames[mark:] if m.arbitration_id == 0x100]
            return any(not CODEC.decode(m.arbitration_id, m.data).enable for m in frames)

        wait_until(stop_sent, 'a stop after the ESTOP frame')
    finally:
        rig.close()


# ---------------------------------------------------------------- attacks over DDS
def test_nothing_received_from_dds_commands_the_robot(ros):
    # A hostile node publishes icr_command at full speed, stamped with the latest sample, and
    # forged joint_states with +-30 N m efforts. Bringup subscribes to neither.
    rig = BringupRig(make_tier('virtual'), auto_enable=False)
    hostile = rig.probe
    command_pub = hostile.create_publisher(PointStamped, 'icr_command', 10)
    forged_pub = hostile.create_publisher(JointState, 'joint_states', 10)

    def attack(sample: JointState) -> None:
        command = PointStamped()
        command.header.stamp = sample.header.stamp
        command.point.x, command.point.y, command.point.z = 1.0, -1.0, 0.0
        command_pub.publish(command)
        forged = copy.deepcopy(sample)
        forged.effort = [30.0, 30.0, -30.0, -30.0] + list(sample.effort[4:])
        forged_pub.publish(forged)

    hostile.create_subscription(JointState, 'joint_states', attack, 100)
    try:
        groups = samples_of(log_messages('push_forward.log'))
        disabled = rig.play(groups[:150])
        assert stopped(disabled), 'a disabled guide: stops only, whatever DDS says'
        assert rig.enable().success
        enabled = rig.play(groups[150:250])
        assert moving(enabled) and all(c.velocity_ratio != -1.0 for c in enabled)
        assert rig.guide.guide.supervisor.fault_count == 0
        # The guide took the bridge's 250 samples, and only those.
        assert rig.guide_samples() == 250
    finally:
        rig.close()


def test_use_sim_time_does_not_stop_the_safety_timers(ros):
    rig = BringupRig(make_tier('virtual'))
    try:
        groups = samples_of(log_messages('push_forward.log'))
        assert moving(rig.play(groups[:FAULT_AT]))
        for node in ('can_bridge', 'force_guide'):
            results = rig.set_parameters(node, use_sim_time=True)  # and no /clock anywhere
            assert all(r.successful for r in results)
        mark = len(rig.monitor.frames)
        go_quiet(rig)  # the robot goes silent: stale input, and the bridge's own stops
        assert 'stale input' in rig.guide.guide.supervisor.fault_reason
        wait_until(
            lambda: any(m.arbitration_id == 0x100 for m in rig.monitor.frames[mark:]),
            'stop commands of the bridge during the silence',
        )
    finally:
        rig.close()


@pytest.mark.parametrize(
    ('node', 'name', 'value'),
    [
        ('can_bridge', 'command_timeout_s', 2.0),
        ('can_bridge', 'max_sample_loss_fraction', 0.5),
        ('force_guide', 'input_timeout_s', 5.0),
        ('force_guide', 'rate_tolerance', 0.5),
        ('force_guide', 'max_wheel_speed_m_s', 0.25),
        ('force_guide', 'max_dea_torque_nm', 30.0),
    ],
)
def test_safety_thresholds_cannot_be_changed_live(ros, node, name, value):
    rig = BringupRig(make_tier('virtual'))
    try:
        (result,) = rig.set_parameters(node, **{name: value})
        assert not result.successful and 'read-only' in result.reason
    finally:
        rig.close()
