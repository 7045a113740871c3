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
The CAN bridge node fed with the synthetic fixture logs, on the virtual bus and on vcan0.

Where the bridge's timing is the subject (timeouts, the e-stop, its own e-stop frames), the log
is played in lockstep with an injected clock: each frame goes out at its log time on that clock,
the bridge stamps it with that time, and the test moves the clock on by itself where the log is
silent. The bridge then decides exactly as on the robot, whatever the speed of the machine. How
soon it reacts in wall-clock time is measured by bench/, not asserted here.
"""

from __future__ import annotations

import contextlib
import json
import math
import threading
import time

from azimut_force_guide.bridge.bus import open_bus
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.errors import BusError
from azimut_force_guide.guide.supervisor import GuideState
from azimut_force_guide.nodes import can_bridge as can_bridge_module
from azimut_force_guide.nodes.bringup import make_nodes
from azimut_force_guide.nodes.can_bridge import CanBridgeNode
from azimut_force_guide.nodes.ros_common import LATCHED_QOS
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError
from azimut_force_guide.protocol.messages import Estop
import can
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, WrenchStamped
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from ..can_tiers import (
    make_tier,
    Monitor,
    PATIENCE_S,
    play_in_lockstep,
    Player,
    RestampingBus,
    TIERS,
    TIME_SCALE,
    wait_until,
)
from ..support import FakeClock, FIXTURES, log_messages, stop_spinning

CODEC = AzimutCodec()
PC_COMMAND_ID = 0x100
ESTOP_ID = 0x001


class Rig:
    """
    A bridge under test, a probe node, a player, a monitor and an executor thread.

    Args:
        tier: The bus tier.
        fake_force_guide: The probe answers every joint_states sample with a command.
        ratio: The velocity ratio of those commands.
        lockstep: The bridge runs on a FakeClock (``self.clock``) and stamps the frames it
            receives with it; play logs with ``play_in_lockstep``.

    """

    def __init__(
        self, tier, fake_force_guide=False, ratio=-0.3, lockstep=False, autostart=True
    ) -> None:
        self.tier = tier
        scale = TIME_SCALE
        overrides = [
            Parameter('can_bus_type', value=tier.bus_type),
            Parameter('can_interface', value=tier.channel),
            Parameter('rate_hz', value=100.0 / scale),
            Parameter('command_rate_hz', value=100.0 / scale),
            Parameter('diagnostics_period_s', value=0.2 * scale),
            Parameter('estop_release_s', value=0.5 * scale),
            # Slowed down, the logs' wheels roll `scale` times slower than their recorded
            # speeds say: the wheel-speed check's widest tolerance lets that robot pass.
            Parameter('wheel_speed_tolerance_m_s', value=2.0),
            # And their ROBOT_STATUS frames come `scale` times less often.
            Parameter('robot_status_timeout_s', value=0.35 * scale),
        ]
        overrides.append(Parameter('autostart', value=autostart))
        clocks = {}
        factory = tier.bridge_factory(CODEC.frame_ids)
        self.clock = None
        if lockstep:
            # In lockstep the log is not slowed down: the clock is the log's own.
            overrides = overrides[:2] + overrides[-1:]
            overrides.append(Parameter('diagnostics_period_s', value=0.2))
            self.clock = FakeClock()
            clocks = {'clock': self.clock, 'bus_clock': self.clock}
            inner = factory or (lambda: open_bus('socketcan', tier.channel, CODEC.frame_ids))
            factory = lambda: RestampingBus(inner(), self.clock)  # noqa: E731
        self.bridge = CanBridgeNode(bus_factory=factory, parameter_overrides=overrides, **clocks)
        self.probe = rclpy.create_node(f'probe_{tier.name}')
        self.received = {
            'joint_states': [],
            'odom': [],
            'handle_wrench': [],
            'estop': [],
            'diagnostics': [],
        }
        for topic, kind in (
            ('joint_states', JointState),
            ('odom', Odometry),
            ('handle_wrench', WrenchStamped),
            ('estop', Bool),
            ('/diagnostics', DiagnosticArray),
        ):
            self.probe.create_subscription(
                kind, topic, self.received[topic.strip('/')].append, 1000
            )
        if fake_force_guide:
            publisher = self.probe.create_publisher(PointStamped, 'icr_command', 10)

            def respond(message: JointState) -> None:
                command = PointStamped()
                command.header.stamp = message.header.stamp
                command.point.x, command.point.y, command.point.z = 1.0, ratio, 0.0
                publisher.publish(command)

            self.probe.create_subscription(JointState, 'joint_states', respond, 1000)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.bridge)
        self.executor.add_node(self.probe)
        self._spinner = threading.Thread(target=self.executor.spin, daemon=True)
        self._spinner.start()
        self.player_bus = tier.bus()
        self.monitor = Monitor(tier.bus())
        self.monitor.start()
        if autostart:
            wait_until(lambda: self.bridge.bus_up, 'the bridge opening the bus')
        if fake_force_guide:
            wait_until(
                lambda: (
                    self.bridge.count_subscribers('joint_states') > 0
                    and self.bridge.count_publishers('icr_command') > 0
                ),
                'the bridge and the stand-in force guide discovering each other',
            )

    def messages(self, name: str, **kwargs) -> list:
        # The log's own PC commands stay out (they would be another commander on the bus);
        # frames that are not valid commands (the damaged ones) go in.
        scale = 1.0 if self.clock is not None else TIME_SCALE
        return [m for m in log_messages(name, scale, **kwargs) if not _pc_command(m)]

    def play(self, name: str, wait: bool = True, **kwargs) -> list:
        messages = self.messages(name, **kwargs)
        player = Player(self.player_bus, messages)
        player.start()
        if wait:
            player.join()
        return messages

    def lockstep(self, messages: list) -> None:
        play_in_lockstep(self.player_bus, messages, self.monitor, self.clock)

    def call(self, service: str) -> Trigger.Response:
        client = self.probe.create_client(Trigger, service)
        assert client.wait_for_service(timeout_sec=30.0 * TIME_SCALE)
        future = client.call_async(Trigger.Request())
        wait_until(future.done, f'the answer of {service}')
        return future.result()

    def commands_after(self, mark: int) -> list:
        """Decode the ICR_COMMAND frames the monitor saw after frame number mark."""
        return [
            CODEC.decode(m.arbitration_id, m.data)
            for m in self.monitor.frames[mark:]
            if m.arbitration_id == PC_COMMAND_ID and not m.is_error_frame
        ]

    def rx_frames(self) -> int:
        """Count the frames the bridge has read."""
        return self.bridge.bridge.summary_counts()['rx_frames']

    def estop_frames(self) -> list:
        return [
            CODEC.decode(m.arbitration_id, m.data)
            for m in list(self.monitor.frames)
            if m.arbitration_id == ESTOP_ID and not m.is_error_frame
        ]

    def close(self) -> None:
        self.bridge.close()
        self.monitor.stop()
        stop_spinning(self.executor, self._spinner)
        self.bridge.destroy_node()
        self.probe.destroy_node()
        self.player_bus.shutdown()
        self.monitor._bus.shutdown()


@pytest.fixture(params=TIERS)
def tier(request, ros):
    return make_tier(request.param)


# In lockstep the bridge's clock and the stamps of the frames it reads are a FakeClock's on
# either bus: such a test measures the bridge's logic, the same on both, and runs on the
# virtual bus only. The vcan tier (an emulated guest, 13-50x slower) keeps the tests whose
# outcome SocketCAN changes: kernel stamps, kernel filters, error frames, the link going down,
# the receive buffer.
logic_only = pytest.mark.parametrize('tier', ['virtual'], indirect=True)


@pytest.fixture
def rig_factory(tier):
    rigs = []

    def make(**kwargs):
        rigs.append(Rig(tier, **kwargs))
        return rigs[-1]

    yield make
    for rig in rigs:
        rig.close()
    if tier.name == 'vcan':
        tier.set_link(True)


def _pc_command(message) -> bool:
    if message.arbitration_id != PC_COMMAND_ID or message.is_error_frame:
        return False
    try:
        CODEC.decode(message.arbitration_id, message.data)
    except DecodeError:
        return False
    return True


def last_steer_stamps(frames) -> list[int]:
    """Receive time (ns) of the frame completing each sample, from the monitor's view."""
    pending, stamps = {}, []
    for frame in frames:
        if 0x110 <= frame.arbitration_id <= 0x113 and not frame.is_error_frame:
            counter = frame.data[7]
            pending.setdefault(counter, set()).add(frame.arbitration_id)
            if len(pending[counter]) == 4:
                del pending[counter]
                stamps.append(round(frame.timestamp * 1e9))
    return stamps


def stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def bus_report(rig) -> dict:
    """Read the key values of the newest CAN bus status in /diagnostics."""
    for array in reversed(rig.received['diagnostics']):
        for status in array.status:
            if status.name.endswith('CAN bus'):
                return {'message': status.message, **{kv.key: kv.value for kv in status.values}}
    return {}


class TestCanBridge:
    def test_normal_push_publishes_one_message_per_sample(self, rig_factory):
        rig = rig_factory()
        sent = rig.play('push_forward.log')
        joints = rig.received['joint_states']
        wait_until(lambda: len(joints) >= 300, '300 joint_states')
        wait_until(lambda: len(rig.received['odom']) >= 300, '300 odom')
        wait_until(lambda: len(rig.received['handle_wrench']) >= 300, '300 handle_wrench')
        time.sleep(0.2 * TIME_SCALE)  # nothing more comes
        assert len(joints) == 300
        # Stamps: the receive time of each sample's last STEER frame, as an independent socket
        # on the same bus saw it (the kernel stamps the frame once for every socket).
        assert [stamp_ns(j.header) for j in joints] == last_steer_stamps(rig.monitor.frames)
        last = [m for m in sent if 0x110 <= m.arbitration_id <= 0x113][-4:]
        decoded = [CODEC.decode(m.arbitration_id, m.data) for m in last]
        assert list(joints[-1].effort[:4]) == [d.torque_nm for d in decoded]
        assert list(joints[-1].position[:4]) == [d.steer_angle_rad for d in decoded]
        assert list(joints[-1].name[:4]) == [
            'front_left_steer_joint',
            'rear_left_steer_joint',
            'rear_right_steer_joint',
            'front_right_steer_joint',
        ]
        wrench = rig.received['handle_wrench'][-1].wrench
        truth = CODEC.decode(0x130, [m for m in sent if m.arbitration_id == 0x130][-1].data)
        assert (wrench.force.x, wrench.torque.z) == (truth.force_x_n, truth.torque_z_nm)

    def test_dropped_reordered_and_malformed_frames_are_counted(self, rig_factory):
        rig = rig_factory()
        manifest = json.loads((FIXTURES / 'push_lossy.json').read_text())
        rig.play('push_lossy.log')
        broken = len(manifest['dropped_steer_samples'] + manifest['wrong_dlc_samples'])
        joints = rig.received['joint_states']
        wait_until(lambda: len(joints) >= 300 - broken, f'{300 - broken} joint_states')
        time.sleep(0.2 * TIME_SCALE)
        assert len(joints) == 300 - broken
        stamps = [stamp_ns(j.header) for j in joints]
        assert stamps == sorted(stamps)
        expected = {
            'malformed_wrong_dlc': len(manifest['wrong_dlc_samples']),
            'malformed_out_of_range': len(manifest['out_of_range_commands']),
            'error_frames': manifest['error_frames'],
            'assembly_steer_incomplete': broken,
            'assembly_steer_duplicate_frame': manifest['duplicated_frames'],
        }
        # On SocketCAN the kernel filters pass only our 11-bit ids (and error frames); the
        # virtual bus has no kernel, so the bridge itself sees and counts the strangers.
        foreign = rig.tier.name == 'virtual'
        expected['malformed_unknown_id'] = manifest['unknown_id_frames'] if foreign else None
        expected['malformed_extended_id'] = manifest['extended_id_frames'] if foreign else None

        def matches():
            values = bus_report(rig)
            return all(
                values.get(k) == (None if v is None else str(v)) for k, v in expected.items()
            )

        wait_until(matches, f'the counts {expected} in /diagnostics')

    def test_error_frames_drive_the_bus_state(self, rig_factory):
        rig = rig_factory()
        manifest = json.loads((FIXTURES / 'bus_errors.json').read_text())
        seen = []
        errors = [m for m in log_messages('bus_errors.log', TIME_SCALE) if m.is_error_frame]
        for error in errors:
            rig.player_bus.send(error)
            wait_until(
                lambda: rig.bridge.bridge.summary_counts()['error_frames'] > len(seen),
                f'error frame {len(seen) + 1} to be read',
            )
            seen.append(rig.bridge.bridge.bus_state.value)
        assert seen == [e['state'] for e in manifest['events']]

    def test_odometry_of_a_known_circle(self, rig_factory):
        rig = rig_factory()
        manifest = json.loads((FIXTURES / 'drive_circle.json').read_text())
        rig.play('drive_circle.log')
        odometry = rig.received['odom']
        wait_until(lambda: len(odometry) >= manifest['samples'], 'the odometry of every sample')
        v, w = manifest['v_m_s'], manifest['w_rad_s']
        twist = odometry[-1].twist.twist
        assert (twist.linear.x, twist.linear.y, twist.angular.z) == pytest.approx(
            (v, 0.0, w), abs=2e-3
        )
        # Integrated over the robot's own sample clock: (N - 1) periods of 1 / rate_hz,
        # whatever the receive times were (slow motion stretches the period by TIME_SCALE).
        t = (manifest['samples'] - 1) * 0.01 * TIME_SCALE
        pose = odometry[-1].pose.pose
        assert pose.position.x == pytest.approx(v / w * math.sin(w * t), abs=5e-3 * TIME_SCALE)
        assert pose.position.y == pytest.approx(
            v / w * (1 - math.cos(w * t)), abs=5e-3 * TIME_SCALE
        )
        assert odometry[-1].header.frame_id == 'odom'
        assert odometry[-1].child_frame_id == 'base_link'
        assert odometry[-1].twist.covariance[0] > 0.0

    @logic_only
    def test_every_command_goes_out_traced_to_its_sample(self, rig_factory):
        rig = rig_factory(fake_force_guide=True, ratio=-0.3, lockstep=True)
        mark = len(rig.monitor.frames)
        rig.lockstep(rig.messages('push_forward.log'))
        forwarded = [c for c in rig.commands_after(mark) if c.enable]
        assert [c.sample_counter for c in forwarded] == [(200 + k) % 256 for k in range(300)]
        assert all(c.icr_x == 1.0 and c.icr_z == 0.0 for c in forwarded)
        assert all(c.velocity_ratio == pytest.approx(-0.3, abs=0.5 / 32767) for c in forwarded)
        assert rig.bridge.bridge.summary_counts()['commands_forwarded'] == 300

    @logic_only
    def test_silence_leads_to_stop_commands_then_recovery(self, rig_factory):
        rig = rig_factory(fake_force_guide=True, lockstep=True)
        manifest = json.loads((FIXTURES / 'silence.json').read_text())
        messages = rig.messages('silence.log')
        first = messages[0].timestamp
        gap_from = first + manifest['silent_from_s']
        before = [m for m in messages if m.timestamp < gap_from]
        after = [m for m in messages if m.timestamp >= gap_from]
        rig.lockstep(before)
        mark = len(rig.monitor.frames)
        assert rig.bridge.bridge.summary_counts()['command_timeouts'] == 0
        # The robot goes silent: the force guide has nothing to answer, so its commands stop.
        # Within command_timeout_s (0.05 s) the bridge sends nothing of its own ...
        rig.clock.advance(0.049)
        time.sleep(0.1 * TIME_SCALE)
        assert rig.commands_after(mark) == []
        # ... after it, stop commands, one per command period of its clock.
        for periods in range(1, 4):
            rig.clock.advance(0.01)
            wait_until(lambda n=periods: len(rig.commands_after(mark)) >= n, f'stop {periods}')
        stops = rig.commands_after(mark)
        assert len(stops) == 3 and all(not c.enable and c.velocity_ratio == 0.0 for c in stops)
        assert rig.bridge.bridge.summary_counts()['command_timeouts'] == 1
        # The robot speaks again: commands are forwarded for every sample from its first
        # ROBOT_STATUS on (silent for longer than robot_status_timeout_s, its state is unknown
        # until it says it).
        mark = len(rig.monitor.frames)
        rig.lockstep(after)
        resumed = [c for c in rig.commands_after(mark) if c.enable]
        first_status = next(k for k, m in enumerate(after) if m.arbitration_id == 0x140)
        held = [m for m in after[:first_status] if m.arbitration_id == 0x113]
        assert len(held) == 1  # the status is the last frame of the tenth samples
        assert len(resumed) == manifest['samples'] - len(held) - len(
            [m for m in before if m.arbitration_id == 0x113]
        )

    @logic_only
    def test_stop_command_on_shutdown(self, rig_factory):
        rig = rig_factory(fake_force_guide=True, lockstep=True)
        messages = rig.messages('push_forward.log')[:80]
        rig.lockstep(messages)
        samples = len([m for m in messages if m.arbitration_id == 0x113])
        assert rig.bridge.bridge.summary_counts()['commands_forwarded'] == samples > 0
        rig.bridge.close()
        wait_until(lambda: not rig.monitor.commands(CODEC)[-1][1].enable, 'the final stop')
        time.sleep(0.2 * TIME_SCALE)  # nothing follows it
        commands = rig.monitor.commands(CODEC)
        assert commands[-1][1].enable is False and commands[-1][1].velocity_ratio == 0.0
        assert any(c.enable for _, c in commands[:-1])

    @logic_only
    def test_estop_is_latched_published_and_reset_by_service(self, rig_factory):
        rig = rig_factory(fake_force_guide=True, lockstep=True)
        messages = rig.messages('estop.log')
        estops = [
            (k, CODEC.decode(m.arbitration_id, m.data))
            for k, m in enumerate(messages)
            if m.arbitration_id == ESTOP_ID
        ]
        latched_at = next(k for k, e in estops if e.latched)
        released_at = next(k for k, e in estops if not e.latched)
        rig.lockstep(messages[:latched_at])
        mark = len(rig.monitor.frames)
        rig.lockstep(messages[latched_at:released_at])
        assert rig.bridge.bridge.estop.latched
        wait_until(lambda: any(m.data for m in rig.received['estop']), 'estop true published')
        # The bridge reads frames in order: from the latched ESTOP frame on, every sample is
        # answered by a stop naming it (and the bridge sends stops of its own at its command
        # rate while latched), until the release and our reset.
        window_frames = messages[latched_at:released_at]
        samples = [m.data[7] for m in window_frames if m.arbitration_id == 0x113]
        window = rig.commands_after(mark)
        assert len(samples) == 100 and set(samples) <= {c.sample_counter for c in window}
        assert all(not c.enable and c.velocity_ratio == 0.0 for c in window)
        refused = rig.call('/can_bridge/reset_estop')
        assert not refused.success and 'still asserts' in refused.message
        mark = len(rig.monitor.frames)
        rig.lockstep(messages[released_at:])
        assert rig.bridge.bridge.estop.latched  # the release does not unlatch us
        assert all(not c.enable for c in rig.commands_after(mark))
        done = rig.call('/can_bridge/reset_estop')  # quiet for 1 s of the bridge's clock now
        assert done.success, done.message
        wait_until(lambda: rig.received['estop'][-1].data is False, 'estop false published')

    @logic_only
    def test_own_estop_service_sends_estop_frames_at_10_hz(self, rig_factory):
        rig = rig_factory(lockstep=True)
        assert rig.call('/can_bridge/estop').success
        wait_until(lambda: len(rig.estop_frames()) == 1, 'the first ESTOP frame')
        for count in (2, 3):
            rig.clock.advance(0.1)
            wait_until(lambda n=count: len(rig.estop_frames()) >= n, f'ESTOP frame {count}')
        time.sleep(0.1 * TIME_SCALE)
        estops = rig.estop_frames()
        assert len(estops) == 3 and all(e.latched and e.source_node_id == 16 for e in estops)
        assert rig.call('/can_bridge/reset_estop').success
        wait_until(lambda: len(rig.estop_frames()) == 4, 'the release frame')
        rig.clock.advance(0.5)
        time.sleep(0.1 * TIME_SCALE)
        estops = rig.estop_frames()
        assert len(estops) == 4 and estops[-1].latched is False

    def test_recovers_after_the_interface_goes_down_and_up(self, rig_factory):
        rig = rig_factory()
        rig.play('push_forward.log')
        joints = rig.received['joint_states']
        wait_until(lambda: len(joints) >= 300, '300 joint_states')
        rig.tier.set_link(False)
        try:
            wait_until(lambda: not rig.bridge.bus_up, 'the bridge noticing the link is down')
            wait_until(
                lambda: bus_report(rig).get('message', '').startswith('bus down'),
                'bus down in /diagnostics',
            )
        finally:
            rig.tier.set_link(True)  # a failure here must not leave vcan0 down for the rest
        wait_until(lambda: rig.bridge.bus_up, 'the bridge reopening the bus')
        before = len(joints)
        rig.play('push_forward.log')
        # The first frame after the interface came back can be lost (the socket reports the
        # outage on its next call): one sample at most.
        wait_until(lambda: len(joints) >= before + 299, 'the samples after the outage')
        assert rig.bridge.bus_opened_count >= 2

    def test_socketcan_receive_buffer_and_kernel_filters(self, rig_factory):
        rig = rig_factory()
        if rig.tier.name != 'vcan':
            pytest.skip('the virtual bus has no socket: this is SocketCAN only')
        # SO_RCVBUFFORCE of 32 MiB (root in the guest); the kernel doubles what it is given for
        # its bookkeeping, and /diagnostics shows what it gave.
        wait_until(lambda: 'receive_buffer_bytes' in bus_report(rig), 'a CAN bus report')
        report = bus_report(rig)
        assert int(report['receive_buffer_bytes']) >= 2 * 32 * 1024 * 1024, report
        assert report['receive_buffer_requested_bytes'] == str(32 * 1024 * 1024)
        before = rig.rx_frames()
        for frame_id in (0x555, 0x7FF, 0x101):
            rig.player_bus.send(
                can.Message(arbitration_id=frame_id, data=bytes(8), is_extended_id=False)
            )
        rig.player_bus.send(can.Message(arbitration_id=0x110, data=bytes(8), is_extended_id=False))
        wait_until(
            lambda: rig.rx_frames() == before + 1, 'the one frame of ours'
        )
        time.sleep(0.1 * TIME_SCALE)
        assert rig.rx_frames() == before + 1  # only our id got through


class Lifecycle:
    """The bridge's lifecycle services, as `ros2 lifecycle` calls them."""

    def __init__(self, rig) -> None:
        self.rig = rig
        node = rig.probe
        self._get = node.create_client(GetState, '/can_bridge/get_state')
        self._change = node.create_client(ChangeState, '/can_bridge/change_state')
        assert self._get.wait_for_service(timeout_sec=30.0 * TIME_SCALE)
        assert self._change.wait_for_service(timeout_sec=30.0 * TIME_SCALE)

    def state(self) -> str:
        future = self._get.call_async(GetState.Request())
        wait_until(future.done, 'the answer of get_state')
        return future.result().current_state.label

    def change(self, transition: int) -> bool:
        request = ChangeState.Request()
        request.transition.id = transition
        future = self._change.call_async(request)
        wait_until(future.done, f'the answer of change_state {transition}')
        return future.result().success


def test_the_bridge_is_a_managed_node_driven_through_its_lifecycle_services(ros):
    rig = Rig(make_tier('virtual'), fake_force_guide=True, lockstep=True, autostart=False)
    try:
        lifecycle = Lifecycle(rig)
        messages = rig.messages('push_forward.log')
        assert lifecycle.state() == 'unconfigured'
        assert not rig.bridge.bus_up and rig.monitor.frames == []

        assert not any(timer.is_canceled() for timer in rig.bridge.timers)  # /diagnostics
        assert lifecycle.change(Transition.TRANSITION_CONFIGURE)
        assert lifecycle.state() == 'inactive'
        wait_until(lambda: rig.bridge.bus_up, 'the bus open')
        # Configured, the bus thread's ticks publish /diagnostics: the executor sleeps.
        assert all(timer.is_canceled() for timer in rig.bridge.timers)
        reports = len(rig.received['diagnostics'])
        # Inactive: the bus is read, nothing is published or forwarded, stops go out.
        mark = len(rig.monitor.frames)
        for message in messages[:200]:
            rig.clock.now_s = message.timestamp
            rig.player_bus.send(message)
        wait_until(lambda: rig.rx_frames() >= 200, 'the frames read')
        wait_until(lambda: rig.commands_after(mark), 'a stop command while inactive')
        assert all(not c.enable for c in rig.commands_after(mark))
        assert rig.received['joint_states'] == []
        wait_until(lambda: len(rig.received['diagnostics']) > reports, 'the ticks reporting')

        assert lifecycle.change(Transition.TRANSITION_ACTIVATE)
        assert lifecycle.state() == 'active'
        mark = len(rig.monitor.frames)
        rig.lockstep(messages[200:600])
        forwarded = [c for c in rig.commands_after(mark) if c.enable]
        assert len(forwarded) == sum(m.arbitration_id == 0x113 for m in messages[200:600])
        wait_until(lambda: rig.received['joint_states'], 'joint_states while active')

        mark = len(rig.monitor.frames)
        assert lifecycle.change(Transition.TRANSITION_DEACTIVATE)
        assert lifecycle.state() == 'inactive'
        wait_until(lambda: rig.commands_after(mark), 'the stop of deactivate')
        assert rig.commands_after(mark)[0].enable is False
        # Nothing forwarded while inactive: the stand-in guide's answers are dropped.
        mark = len(rig.monitor.frames)
        for message in messages[600:700]:
            rig.clock.now_s = message.timestamp
            rig.player_bus.send(message)
        rig.clock.advance(0.04)  # within the command timeout: no stop of the timeout yet
        wait_until(lambda: rig.rx_frames() >= 700, 'the frames read')
        assert all(not c.enable for c in rig.commands_after(mark))

        assert lifecycle.change(Transition.TRANSITION_CLEANUP)
        assert lifecycle.state() == 'unconfigured'
        assert not rig.bridge.bus_up
        # No bus thread: the executor's timer reports again.
        assert not any(timer.is_canceled() for timer in rig.bridge.timers)
        reports = len(rig.received['diagnostics'])
        wait_until(lambda: len(rig.received['diagnostics']) > reports, 'the timer reporting')
        commands = rig.monitor.commands(CODEC)
        assert commands[-1][1].enable is False  # the last frame before the bus closed

        assert lifecycle.change(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert lifecycle.state() == 'finalized'
    finally:
        rig.close()


def _diagnostics_probe(name: str):
    """Make a node that keeps every /diagnostics array; give it and the list."""
    probe = rclpy.create_node(name)
    arrays = []
    probe.create_subscription(DiagnosticArray, '/diagnostics', arrays.append, 10)
    return probe, arrays


def _spin(*nodes):
    """Spin the nodes in a thread; give the executor and the thread (for stop_spinning)."""
    executor = SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    return executor, spinner


def test_the_in_process_guide_reports_on_after_the_bus_thread_dies(ros):
    # In bringup the guide's stale check and /diagnostics ride on the bus thread's ticks; when
    # the thread dies its own timers take over: it faults on the silence and keeps reporting.
    bus = _DriverThatBreaks()
    bridge, guide = make_nodes(
        bus_factory=lambda: bus,
        parameter_overrides=[
            Parameter('diagnostics_period_s', value=0.1),
            Parameter('auto_enable', value=True),
        ],
    )
    probe, arrays = _diagnostics_probe('probe_dead_bus_thread_guide')
    executor, spinner = _spin(bridge, guide, probe)

    def guide_reports():
        return [s for a in arrays for s in a.status if s.name.startswith('force_guide')]

    try:
        wait_until(lambda: bridge.bus_up, 'the bus open')
        assert all(timer.is_canceled() for timer in guide.timers)
        wait_until(guide_reports, 'a guide report from the bus thread')
        bus.broken.set()
        wait_until(lambda: not any(t.is_canceled() for t in guide.timers), 'timers back')
        seen = len(guide_reports())
        wait_until(lambda: len(guide_reports()) >= seen + 2, 'the guide reporting on')
        # No sample ever came, so there is no silence to fault on.
        assert guide.guide.state is GuideState.ENABLED
    finally:
        bridge.close()
        stop_spinning(executor, spinner)
        bridge.destroy_node()
        guide.destroy_node()
        probe.destroy_node()


def test_a_bus_that_never_opens_holds_the_robot_and_is_an_error_said_once(ros):
    clock = FakeClock()
    attempts = []

    def factory():
        attempts.append(clock.now_s)
        raise BusError('cannot open socketcan channel can0: No such device')

    bridge = CanBridgeNode(bus_factory=factory, clock=clock, bus_clock=clock)
    probe, arrays = _diagnostics_probe('probe_no_bus')
    faults = []
    probe.create_subscription(DiagnosticStatus, 'robot_fault', faults.append, LATCHED_QOS)
    executor, spinner = _spin(bridge, probe)
    try:
        for k in range(1, 4):
            wait_until(lambda k=k: len(attempts) >= k, f'open attempt {k}')
            clock.advance(60.0)  # past the longest back-off
        held = 'CAN bus down: cannot open socketcan channel can0: No such device'
        wait_until(lambda: any(f.message == held for f in faults), 'the hold on robot_fault')
        assert [f.message for f in faults].count(held) == 1  # once, not once per attempt

        def bus_status():
            for array in reversed(arrays):
                for status in array.status:
                    if status.name.endswith('CAN bus'):
                        return status
            return None

        wait_until(lambda: bus_status() is not None, 'a CAN bus report')
        status = bus_status()
        assert status.level == DiagnosticStatus.ERROR and 'No such device' in status.message
    finally:
        bridge.close()
        stop_spinning(executor, spinner)
        bridge.destroy_node()
        probe.destroy_node()


class _DriverThatBreaks:
    """A bus whose driver raises what no bus should (a bug): the bus thread dies of it."""

    def __init__(self) -> None:
        self.broken = threading.Event()

    def recv(self, timeout=None):
        if self.broken.is_set():
            raise RuntimeError('driver bug')
        time.sleep(min(timeout or 0.0, 0.01))
        return None

    def send(self, message, timeout=None) -> None:
        pass

    def shutdown(self) -> None:
        pass


def test_a_dead_bus_thread_is_reported_by_the_executor_again(ros):
    # While the bus thread runs, its ticks publish /diagnostics; when it dies, the executor's
    # timer takes over, so the death is seen there and not only in the log.
    bus = _DriverThatBreaks()
    bridge = CanBridgeNode(
        bus_factory=lambda: bus,
        parameter_overrides=[Parameter('diagnostics_period_s', value=0.1)],
    )
    probe, arrays = _diagnostics_probe('probe_dead_bus_thread')
    executor, spinner = _spin(bridge, probe)

    def bus_messages():
        return [s.message for a in arrays for s in a.status if s.name.endswith('CAN bus')]

    try:
        wait_until(lambda: bridge.bus_up, 'the bus open')
        assert all(timer.is_canceled() for timer in bridge.timers)
        wait_until(bus_messages, 'a report from the bus thread')
        bus.broken.set()
        wait_until(
            lambda: any('bus thread died' in m for m in bus_messages()), 'the death reported'
        )
        assert not any(timer.is_canceled() for timer in bridge.timers)
        seen = len(arrays)
        wait_until(lambda: len(arrays) >= seen + 2, 'the executor reporting on')
    finally:
        bridge.close()
        stop_spinning(executor, spinner)
        bridge.destroy_node()
        probe.destroy_node()


class _Said:
    """A logger that keeps the warnings and fatal lines said (the others go nowhere)."""

    def __init__(self, warnings: list) -> None:
        self._warnings = warnings

    def warning(self, message: str, **kwargs) -> None:
        self._warnings.append(message)

    fatal = warning

    def __getattr__(self, name: str):
        return lambda *args, **kwargs: None


class _MovingAnswer:
    """The guide in-process (the SampleController), answering every sample with p = 0.5."""

    def __init__(self, clock: FakeClock, stall_s: float) -> None:
        self.samples = 0
        self._clock, self._stall_s = clock, stall_s

    def on_sample(self, sample) -> tuple[float, float, float]:
        self.samples += 1
        self._clock.advance(self._stall_s)  # a guide that stalls (a collection, swapping)
        return 1.0, 0.0, 0.5

    def observe(self) -> None:
        pass

    def on_tick(self, now_s: float) -> None:
        pass

    def on_hold(self, source: str, reason: str) -> None:
        pass

    def on_ticking(self, ticking: bool) -> None:
        pass


@contextlib.contextmanager
def _bridge_with(controller, clock: FakeClock, behind_s: float = 0.0, wrap=lambda bus: bus):
    """
    Run a bridge node on the virtual tier with the guide in-process, on the clock given.

    The frames it reads are stamped behind_s before that clock (a bridge behind its socket);
    wrap may stand in for the bus it opens. No controller: the two-process layout. Gives the
    node, a bus to play on and a monitor of the bus; all closed after.
    """
    tier = make_tier('virtual')
    factory = tier.bridge_factory(CODEC.frame_ids)
    bridge = CanBridgeNode(
        bus_factory=lambda: wrap(RestampingBus(factory(), lambda: clock() - behind_s)),
        clock=clock,
        bus_clock=clock,
        controller=controller,
    )
    player, monitor = tier.bus(), Monitor(tier.bus())
    monitor.start()
    try:
        wait_until(lambda: bridge.bus_up, 'the bridge opening the bus')
        yield bridge, player, monitor
    finally:
        bridge.close()
        bridge.destroy_node()
        monitor.stop()
        player.shutdown()
        monitor._bus.shutdown()


def _log_samples() -> tuple[list, list]:
    """Give the log's frames (its PC commands left out) and where each sample ends in them."""
    messages = [m for m in log_messages('push_forward.log') if not _pc_command(m)]
    steer = [k for k, m in enumerate(messages) if 0x110 <= m.arbitration_id <= 0x113]
    return messages, [k + 1 for k in steer[3::4]]


def _send_as_the_robot(player, messages: list, clock: FakeClock) -> None:
    """Send frames without waiting for answers, the clock at each one's time."""
    for message in messages:
        clock.now_s = message.timestamp
        player.send(message)


@pytest.mark.parametrize(
    ('behind_s', 'stall_s', 'moves'),
    [
        (0.0, 0.0, True),
        (0.03, 0.0, True),
        (0.07, 0.0, False),
        (0.0, 0.06, False),
        (0.03, 0.03, False),
    ],
    ids=['on time', 'read 30 ms late', 'read 70 ms late', 'guide 60 ms', 'read late, guide slow'],
)
def test_a_sample_taken_too_long_before_its_answer_is_answered_by_a_stop(
    ros, behind_s, stall_s, moves
):
    # The frames' stamps are behind_s older than the bus clock when the bridge reads them (a
    # bridge that fell behind, its socket full of what came meanwhile), and the guide takes
    # stall_s on the steady clock: both count against the command timeout (0.05 s).
    clock = FakeClock()
    answer = _MovingAnswer(clock, stall_s)
    with _bridge_with(answer, clock, behind_s) as (bridge, player, monitor):
        warned = []
        bridge.get_logger = lambda: _Said(warned)  # what the log says
        messages, ends = _log_samples()
        play_in_lockstep(player, messages[: ends[4]], monitor, clock)  # five samples
        counters = {m.data[7] for m in messages[: ends[4]] if 0x110 <= m.arbitration_id <= 0x113}
        answers = [c for _, c in monitor.commands(CODEC) if c.sample_counter in counters]
        assert answer.samples == 5 and {c.sample_counter for c in answers} == counters
        assert any(c.enable for c in answers) is moves
        assert all(c.enable for c in answers) is moves
        assert (bridge.bridge.gate.counts['stops_stale_sample'] == 5) is not moves
        # Said once (at most once a second: every sample's would cost the bus thread 1 ms).
        assert (warned == ['command replaced by a stop: stale_sample']) is not moves


def test_a_command_over_dds_is_judged_at_its_decision_not_its_arrival(ros):
    # Two processes: the command arrives 10 ms after its sample, then its callback waits
    # (the publisher count, the locks: here 50 ms) before the decision. Judged at its arrival,
    # the sample looked fresh (and a hold would have begun early); at the decision it is 60 ms
    # old, past the command timeout (50 ms).
    clock = FakeClock()
    with _bridge_with(None, clock) as (bridge, player, _):
        messages, ends = _log_samples()
        _send_as_the_robot(player, messages[: ends[0]], clock)
        wait_until(lambda: bridge.bridge.counts['rx_frames'] >= ends[0], 'the sample read')
        steer = [m for m in messages[: ends[0]] if 0x110 <= m.arbitration_id <= 0x113]
        answer = PointStamped()
        stamp_ns = round(steer[-1].timestamp * 1e9)
        answer.header.stamp.sec, answer.header.stamp.nanosec = divmod(stamp_ns, 10**9)
        answer.point.x, answer.point.y, answer.point.z = 1.0, 0.5, 0.0
        subscription = bridge._command_subscription
        count = subscription.get_publisher_count

        def slow_count() -> int:
            clock.advance(0.05)
            return count()

        subscription.get_publisher_count = slow_count
        clock.advance(0.01)
        bridge._on_command(answer)
        assert bridge.bridge.gate.counts['stops_stale_sample'] == 1
        assert bridge.bridge.gate.counts['commands_forwarded'] == 0


class _GuideThatRaises(_MovingAnswer):
    """The guide in-process answering with p = 0.5, until a bug raises on sample ``fails_at``."""

    def __init__(self, clock: FakeClock, fails_at: int) -> None:
        super().__init__(clock, 0.0)
        self._fails_at = fails_at

    def on_sample(self, sample) -> tuple[float, float, float]:
        if self.samples + 1 == self._fails_at:
            raise RuntimeError('guide bug')
        return super().on_sample(sample)


def test_a_bus_thread_that_dies_after_a_moving_command_sends_a_stop(ros):
    # The guide raises on the bus thread, which dies of it (said loudly): the command before
    # moved the robot, so a stop follows it at once, not only the firmware's watchdog later.
    clock = FakeClock()
    with _bridge_with(_GuideThatRaises(clock, fails_at=4), clock) as (bridge, player, monitor):
        said = []
        bridge.get_logger = lambda: _Said(said)
        messages, ends = _log_samples()
        play_in_lockstep(player, messages[: ends[2]], monitor, clock)
        _send_as_the_robot(player, messages[ends[2]: ends[3]], clock)

        def after_the_last_moving():
            commands = [c for _, c in monitor.commands(CODEC)]
            last = max(k for k, c in enumerate(commands) if c.enable)
            return commands[last + 1:]

        wait_until(after_the_last_moving, 'a command after the last moving one')
        assert all(not c.enable and c.velocity_ratio == 0.0 for c in after_the_last_moving())
        assert any('bus thread died' in line and 'guide bug' in line for line in said), said


class _GuideHeldUp(_MovingAnswer):
    """The guide in-process answering p = 0.5; on sample ``held_at`` it waits to be let go."""

    def __init__(self, clock: FakeClock, held_at: int) -> None:
        super().__init__(clock, 0.0)
        self._held_at = held_at
        self.inside, self.go_on, self.observed = (threading.Event() for _ in range(3))
        self.holds: list[tuple[str, str]] = []

    def on_sample(self, sample) -> tuple[float, float, float]:
        if self.samples + 1 == self._held_at:
            self.inside.set()
            assert self.go_on.wait(PATIENCE_S)
        return super().on_sample(sample)

    def observe(self) -> None:
        if self.samples == self._held_at:
            self.observed.set()

    def on_hold(self, source: str, reason: str) -> None:
        self.holds.append((source, reason))


def test_a_command_decided_while_the_bridge_deactivates_does_not_follow_its_stop(ros):
    # The bus thread is inside the guide (sample 3) when deactivate sends its stop: the
    # guide's answer, moving, must not go out after that stop.
    clock = FakeClock()
    guide = _GuideHeldUp(clock, held_at=3)
    try:
        with _bridge_with(guide, clock) as (bridge, player, monitor):
            messages, ends = _log_samples()
            play_in_lockstep(player, messages[: ends[1]], monitor, clock)
            _send_as_the_robot(player, messages[ends[1]: ends[2]], clock)
            assert guide.inside.wait(PATIENCE_S)
            mark = len(monitor.commands(CODEC))
            bridge.trigger_deactivate()
            guide.go_on.set()
            assert guide.observed.wait(PATIENCE_S)
            wait_until(lambda: monitor.commands(CODEC)[mark:], "the deactivate's stop")
            after = [c for _, c in monitor.commands(CODEC)[mark:]]
            assert after and not any(c.enable for c in after), after
    finally:
        guide.go_on.set()


def test_an_estop_frame_read_while_a_reset_runs_keeps_the_guide_held(ros):
    # ~/reset_estop releases our own latch; the robot's button latches again before the reset
    # tells the guide (a frame the bus thread read meanwhile): the guide must stay held, and
    # /estop say latched, as the bridge is.
    clock = FakeClock()
    guide = _GuideHeldUp(clock, held_at=0)
    with _bridge_with(guide, clock) as (bridge, _, _):
        published = []
        bridge._estop_pub.publish = published.append
        bridge._on_estop_request(Trigger.Request(), Trigger.Response())
        clock.advance(1.0)
        reset = bridge.bridge.reset_estop

        def reset_then_the_button(now_s):
            result = reset(now_s)
            button = can.Message(
                timestamp=now_s,
                arbitration_id=0x001,
                is_extended_id=False,
                data=CODEC.encode(Estop(1, 1, True, 0))[1],
            )
            bridge.bridge.on_frame(button, now_s, now_s)
            return result

        bridge.bridge.reset_estop = reset_then_the_button
        answer = bridge._on_reset_estop(Trigger.Request(), Trigger.Response())
        assert answer.success, answer.message
        assert bridge.bridge.estop.latched
        assert guide.holds[-1] == ('estop', 'e-stop latched'), guide.holds
        assert published[-1].data is True


def test_the_link_callback_holds_at_once_and_leaves_the_due_frames_to_the_ticks(ros):
    # It had ticked the bridge and dropped what the tick decided: a stop and our e-stop's
    # repeat, due then, went out a period late (the next ones). Now it only judges the faults.
    clock = FakeClock()
    with _bridge_with(None, clock) as (bridge, _, _):
        ticked = []
        tick = bridge.bridge.tick

        def spy(now_s):
            ticked.append(threading.current_thread())
            return tick(now_s)

        bridge.bridge.tick = spy
        bridge._on_link_state(BusState.DOWN, 'No such device')
        assert bridge.bridge.faults.reason == 'CAN bus down: No such device'
        bridge._on_link_state(BusState.ACTIVE, '')
        assert bridge.bridge.faults.reason == ''
        assert threading.current_thread() not in ticked


class _BreakableBus:
    """A bus (wrapped) whose receive raises what no bus should once ``broken`` is set."""

    def __init__(self, bus) -> None:
        self._bus = bus
        self.broken = threading.Event()
        self.sent: list[can.Message] = []

    def recv(self, timeout=None):
        if self.broken.is_set():
            raise RuntimeError('driver bug')
        return self._bus.recv(timeout)

    def send(self, message, timeout=None) -> None:
        self.sent.append(message)
        self._bus.send(message, timeout)

    def __getattr__(self, name: str):
        return getattr(self._bus, name)


class _StuckDriver:
    """A bus (wrapped) whose receive, once ``stuck`` is set, hangs until ``released`` is."""

    def __init__(self, bus) -> None:
        self._bus = bus
        self.stuck, self.inside, self.released = (threading.Event() for _ in range(3))

    def recv(self, timeout=None):
        if self.stuck.is_set():
            self.inside.set()
            self.released.wait()
            return None
        return self._bus.recv(timeout)

    def __getattr__(self, name: str):
        return getattr(self._bus, name)


def test_a_bus_thread_that_outlived_its_join_refuses_a_new_configuration(ros, monkeypatch):
    # A cleanup gives up on a bus thread stuck in a driver after _JOIN_TIMEOUT_S. Configured
    # again, it had woken into the new configuration: two threads reading and ticking.
    monkeypatch.setattr(can_bridge_module, '_JOIN_TIMEOUT_S', 0.05)
    clock, drivers = FakeClock(), []

    def stuck(bus):
        drivers.append(_StuckDriver(bus))
        return drivers[-1]

    with _bridge_with(None, clock, wrap=stuck) as (bridge, _, _):
        try:
            wait_until(lambda: bridge.bus_up, 'the bus open')
            drivers[-1].stuck.set()
            wait_until(drivers[-1].inside.is_set, 'the bus thread stuck in the driver')
            old = bridge._reader
            bridge.trigger_deactivate()
            bridge.trigger_cleanup()
            assert bridge.lifecycle_state == 'unconfigured' and old.is_alive()
            bridge.trigger_configure()
            assert bridge.lifecycle_state == 'unconfigured' and bridge._reader is old
        finally:
            drivers[-1].released.set()
        old.join()
        bridge.trigger_configure()
        assert bridge.lifecycle_state == 'inactive' and bridge._reader is not old


def test_a_command_over_dds_after_the_bus_thread_died_is_not_forwarded(ros):
    # Two processes: the bridge read a sample and published it, then its thread died (and
    # sent its last stop); the guide's answer to that sample arrives after. Forwarded, it
    # would stand with no tick left to stop it.
    clock, buses = FakeClock(), []

    def breakable(bus):
        buses.append(_BreakableBus(bus))
        return buses[-1]

    with _bridge_with(None, clock, wrap=breakable) as (bridge, player, monitor):
        said = []
        bridge.get_logger = lambda: _Said(said)
        messages, ends = _log_samples()
        _send_as_the_robot(player, messages[: ends[0]], clock)
        wait_until(
            lambda: bridge.bridge.counts['rx_frames'] >= ends[0], 'the first sample read'
        )
        buses[-1].broken.set()
        wait_until(lambda: any('bus thread died' in line for line in said), 'the death')
        sent = buses[-1].sent
        last_stop = CODEC.decode(sent[-1].arbitration_id, sent[-1].data)
        assert not last_stop.enable and last_stop.velocity_ratio == 0.0
        mark = len(sent)
        steer = [m for m in messages[: ends[0]] if 0x110 <= m.arbitration_id <= 0x113]
        stamp_ns = round(steer[-1].timestamp * 1e9)
        answer = PointStamped()
        answer.header.stamp.sec, answer.header.stamp.nanosec = divmod(stamp_ns, 10**9)
        answer.point.x, answer.point.y, answer.point.z = 1.0, 0.5, 0.0
        bridge._on_command(answer)  # sends, if at all, before it returns
        after = [CODEC.decode(m.arbitration_id, m.data) for m in sent[mark:]]
        assert not any(c.enable for c in after), after


def test_commanders_are_counted_on_the_command_topic_as_remapped(ros):
    # Remapped (icr_command:=guide/icr_command), the bridge listens on guide/icr_command: two
    # publishers there are two commanders. Counting /icr_command by name (count_publishers
    # ignores remappings) had found none and forwarded both.
    remap = ['--ros-args', '-r', 'icr_command:=guide/icr_command']
    bridge = CanBridgeNode(
        bus_factory=make_tier('virtual').bridge_factory(CODEC.frame_ids),
        clock=FakeClock(),
        cli_args=remap,
    )
    probe = rclpy.create_node('remap_probe')
    try:
        assert bridge._command_subscription.topic_name == '/guide/icr_command'
        publishers = [probe.create_publisher(PointStamped, 'guide/icr_command', 1)]
        publishers.append(probe.create_publisher(PointStamped, 'guide/icr_command', 1))
        wait_until(
            lambda: bridge._command_subscription.get_publisher_count() == 2, 'both commanders'
        )
        bridge._on_command(PointStamped())
        assert bridge.bridge.gate.counts['stops_second_commander'] == 1
    finally:
        bridge.close()
        bridge.destroy_node()
        probe.destroy_node()


def test_two_commanders_answering_each_sample_hold_the_robot(ros):
    # Two processes, and a second publisher on icr_command answering every sample too (a
    # stray force guide, a `ros2 topic pub` copying the stamps): the two had been forwarded
    # in turn, so a faulted guide's stop was followed by the other's motion.
    rig = Rig(make_tier('virtual'), fake_force_guide=True, ratio=-0.3, lockstep=True)
    try:
        stray = rig.probe.create_publisher(PointStamped, 'icr_command', 10)

        def answer(message: JointState) -> None:
            command = PointStamped()
            command.header.stamp = message.header.stamp
            command.point.x, command.point.y, command.point.z = -1.0, -0.9, 0.5
            stray.publish(command)

        listening = rig.probe.create_subscription(JointState, 'joint_states', answer, 1000)
        wait_until(lambda: rig.bridge.count_publishers('icr_command') == 2, 'both commanders')
        mark = len(rig.monitor.frames)
        rig.lockstep(rig.messages('push_forward.log')[:400])
        wait_until(
            lambda: rig.bridge.bridge.gate.counts['stops_second_commander'] > 0,
            'a command refused for its second commander',
        )
        moving = [c for c in rig.commands_after(mark) if c.enable]
        counters = [c.sample_counter for c in moving]
        assert len(counters) == len(set(counters)), 'a sample answered twice on the bus'
        # Known to the graph before the first sample: no moving command at all.
        assert moving == []
        assert 'a second commander' in rig.bridge.bridge.faults.reason
        # The stray gone, the hold ends foreign_command_hold_s (1 s of the log) later.
        rig.probe.destroy_subscription(listening)
        rig.probe.destroy_publisher(stray)
        wait_until(lambda: rig.bridge.count_publishers('icr_command') == 1, 'the stray gone')
        mark = len(rig.monitor.frames)
        rig.lockstep(rig.messages('push_forward.log')[400:2400])
        assert any(c.enable for c in rig.commands_after(mark))
    finally:
        rig.close()
