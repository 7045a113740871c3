"""The CAN bridge node fed with recorded CAN traffic, on the virtual bus and on vcan0."""

from __future__ import annotations

import json
import math
import socket
import threading
import time

import can
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from azimut_force_guide.nodes.can_bridge import CanBridgeNode
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError
from test.can_tiers import TIERS, TIME_SCALE, Monitor, Player, make_tier, wait_for
from test.support import FIXTURES, log_messages

CODEC = AzimutCodec()
PC_COMMAND_ID = 0x100


class Rig:
    """A bridge under test, a probe node, a player, a monitor and an executor thread."""

    def __init__(self, tier, fake_force_guide: bool = False, ratio: float = -0.3) -> None:
        self.tier = tier
        scale = TIME_SCALE
        overrides = [
            Parameter('can_bus_type', value=tier.bus_type),
            Parameter('can_interface', value=tier.channel),
            Parameter('rate_hz', value=100.0 / scale),
            Parameter('command_rate_hz', value=100.0 / scale),
            Parameter('command_timeout_s', value=0.1 * scale),
            Parameter('diagnostics_period_s', value=0.2 * scale),
            Parameter('estop_release_s', value=0.5 * scale),
        ]
        self.bridge = CanBridgeNode(
            bus_factory=tier.bridge_factory(CODEC.frame_ids), parameter_overrides=overrides
        )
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
        self.commands_sent = 0
        if fake_force_guide:
            publisher = self.probe.create_publisher(PointStamped, 'icr_command', 10)

            def respond(message: JointState) -> None:
                command = PointStamped()
                command.header.stamp = message.header.stamp
                command.point.x, command.point.y, command.point.z = 1.0, ratio, 0.0
                publisher.publish(command)
                self.commands_sent += 1

            self.probe.create_subscription(JointState, 'joint_states', respond, 1000)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.bridge)
        self.executor.add_node(self.probe)
        self._spinner = threading.Thread(target=self.executor.spin, daemon=True)
        self._spinner.start()
        self.player_bus = tier.bus()
        self.monitor = Monitor(tier.bus())
        self.monitor.start()
        assert wait_for(lambda: self.bridge._link.up, 10.0), 'bridge never opened the bus'

    def play(self, name: str, wait: bool = True, **kwargs) -> list:
        # The log's own PC commands stay out (they would be another commander on the bus);
        # frames that are not valid commands (the damaged ones) go in.
        messages = [m for m in log_messages(name, TIME_SCALE, **kwargs) if not _pc_command(m)]
        player = Player(self.player_bus, messages)
        player.start()
        if wait:
            player.join()
        return messages

    def call(self, service: str) -> Trigger.Response:
        client = self.probe.create_client(Trigger, service)
        assert client.wait_for_service(timeout_sec=10.0 * TIME_SCALE)
        future = client.call_async(Trigger.Request())
        assert wait_for(future.done, 10.0)
        return future.result()

    def close(self) -> None:
        self.bridge.close()
        self.monitor.stop()
        self.executor.shutdown(timeout_sec=2.0)
        self.bridge.destroy_node()
        self.probe.destroy_node()
        self.player_bus.shutdown()
        self.monitor._bus.shutdown()


@pytest.fixture(params=TIERS)
def tier(request, ros):
    return make_tier(request.param)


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


class TestCanBridge:
    def test_normal_push_publishes_one_message_per_sample(self, rig_factory):
        rig = rig_factory()
        sent = rig.play('push_forward.log')
        joints = rig.received['joint_states']
        assert wait_for(lambda: len(joints) >= 300, 10.0)
        time.sleep(0.2 * TIME_SCALE)
        assert len(joints) == 300
        assert wait_for(lambda: len(rig.received['odom']) >= 300, 5.0)
        assert wait_for(lambda: len(rig.received['handle_wrench']) >= 300, 5.0)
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
        assert wait_for(lambda: len(joints) >= 300 - broken, 10.0)
        time.sleep(0.2 * TIME_SCALE)
        assert len(joints) == 300 - broken
        stamps = [stamp_ns(j.header) for j in joints]
        assert stamps == sorted(stamps)

        def bus_values():
            for array in reversed(rig.received['diagnostics']):
                for status in array.status:
                    if status.name.endswith('CAN bus'):
                        return {kv.key: kv.value for kv in status.values}
            return {}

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
            values = bus_values()
            return all(
                values.get(k) == (None if v is None else str(v)) for k, v in expected.items()
            )

        assert wait_for(matches, 5.0), (sorted(bus_values().items()), expected)

    def test_error_frames_drive_the_bus_state(self, rig_factory):
        rig = rig_factory()
        manifest = json.loads((FIXTURES / 'bus_errors.json').read_text())
        seen = []
        messages = log_messages('bus_errors.log', TIME_SCALE)
        errors = [m for m in messages if m.is_error_frame]
        for error in errors:
            rig.player_bus.send(error)
            assert wait_for(lambda: rig.bridge.logic.counts['error_frames'] > len(seen), 5.0)
            seen.append(rig.bridge.logic.bus_state.value)
        assert seen == [e['state'] for e in manifest['events']]

    def test_odometry_of_a_known_circle(self, rig_factory):
        rig = rig_factory()
        manifest = json.loads((FIXTURES / 'drive_circle.json').read_text())
        rig.play('drive_circle.log')
        odometry = rig.received['odom']
        assert wait_for(lambda: len(odometry) >= manifest['samples'], 10.0)
        v, w = manifest['v_m_s'], manifest['w_rad_s']
        twist = odometry[-1].twist.twist
        assert (twist.linear.x, twist.linear.y, twist.angular.z) == pytest.approx(
            (v, 0.0, w), abs=2e-3
        )
        # Integrated over the real receive times (slow motion stretches them, not the speeds).
        t = (stamp_ns(odometry[-1].header) - stamp_ns(odometry[0].header)) * 1e-9
        pose = odometry[-1].pose.pose
        assert pose.position.x == pytest.approx(v / w * math.sin(w * t), rel=0.03)
        assert pose.position.y == pytest.approx(v / w * (1 - math.cos(w * t)), rel=0.05)
        assert odometry[-1].header.frame_id == 'odom'
        assert odometry[-1].child_frame_id == 'base_link'
        assert odometry[-1].twist.covariance[0] > 0.0

    def test_commands_go_out_traced_to_their_sample(self, rig_factory):
        rig = rig_factory(fake_force_guide=True, ratio=-0.3)
        rig.play('push_forward.log')
        # Wait for the stream to end: the last sample's command, then the timeout's stops.
        assert wait_for(lambda: rig.bridge.logic.command_timed_out, 10.0)
        time.sleep(0.2 * TIME_SCALE)
        forwarded = [c for _, c in rig.monitor.commands(CODEC) if c.enable]
        # The bridge keeps only the newest command (keep-last 1): on a loaded machine one can
        # be superseded before it is sent (in the emulated guest, several percent). Every frame
        # that goes out names its own sample, in order, and most samples get one.
        sample_counters = [(200 + k) % 256 for k in range(300)]
        positions = iter(range(300))
        for command in forwarded:
            assert any(sample_counters[i] == command.sample_counter for i in positions)
        # On the host nearly all; in the emulated guest, with player, monitor, bridge and the
        # stand-in force guide sharing one slow interpreter, measured: see the count.
        assert len(forwarded) >= (285 if TIME_SCALE == 1 else 150), len(forwarded)
        assert all(c.icr_x == 1.0 and c.icr_z == 0.0 for c in forwarded)
        assert all(c.velocity_ratio == pytest.approx(-0.3, abs=0.5 / 32767) for c in forwarded)

    def test_silence_leads_to_stop_commands_then_recovery(self, rig_factory):
        rig = rig_factory(fake_force_guide=True)
        manifest = json.loads((FIXTURES / 'silence.json').read_text())
        start = time.time()
        rig.play('silence.log')
        assert wait_for(lambda: len(rig.received['joint_states']) >= manifest['samples'], 10.0)
        gap_from = start + manifest['silent_from_s'] * TIME_SCALE
        gap_until = start + manifest['silent_until_s'] * TIME_SCALE
        commands = rig.monitor.commands(CODEC)
        in_gap = [
            c
            for t, c in commands
            if gap_from + 0.3 * TIME_SCALE < t < gap_until - 0.1 * TIME_SCALE
        ]
        assert in_gap and all(not c.enable and c.velocity_ratio == 0.0 for c in in_gap)
        # About one stop per command period (generous: timers jitter on a busy machine).
        expected = (gap_until - gap_from - 0.4 * TIME_SCALE) / (0.01 * TIME_SCALE)
        assert 0.5 * expected < len(in_gap) < 1.2 * expected
        after = [c for t, c in commands if t > gap_until + 0.1 * TIME_SCALE]
        assert after and any(c.enable for c in after)
        assert rig.bridge.logic.counts['command_timeouts'] >= 1  # the gap

    def test_stop_command_on_shutdown(self, rig_factory):
        rig = rig_factory(fake_force_guide=True)
        rig.play('push_forward.log', wait=False)
        assert wait_for(lambda: rig.bridge.logic.counts['commands_forwarded'] >= 50, 10.0)
        rig.bridge.close()
        time.sleep(0.2 * TIME_SCALE)
        commands = rig.monitor.commands(CODEC)
        assert commands[-1][1].enable is False and commands[-1][1].velocity_ratio == 0.0
        assert any(c.enable for _, c in commands[:-1])

    def test_estop_is_latched_published_and_reset_by_service(self, rig_factory):
        rig = rig_factory(fake_force_guide=True)
        start = time.time()
        rig.play('estop.log', wait=False)
        assert wait_for(lambda: rig.bridge.logic.estop_latched, 10.0)
        assert wait_for(lambda: any(m.data for m in rig.received['estop']), 5.0)
        refused = rig.call('/can_bridge/reset_estop')
        assert not refused.success and 'still asserts' in refused.message
        assert wait_for(lambda: time.time() > start + 3.5 * TIME_SCALE, 10.0)
        # From the first latched ESTOP frame to the release frame, as the bus saw them.
        estops = [
            (m.timestamp, CODEC.decode(m.arbitration_id, m.data))
            for m in list(rig.monitor.frames)
            if m.arbitration_id == 0x001
        ]
        latched_at = min(t for t, e in estops if e.latched)
        released_at = min(t for t, e in estops if not e.latched)
        # The bridge acts on the ESTOP frame when its receive thread reads it: a command it
        # was already forwarding may still go out; from its first stop on, only stops, until
        # the release (and our reset).
        window = [(t, c) for t, c in rig.monitor.commands(CODEC) if latched_at < t < released_at]
        first_stop = next(k for k, (_, c) in enumerate(window) if not c.enable)
        assert window[first_stop][0] - latched_at < 0.2 * TIME_SCALE
        assert all(not c.enable for _, c in window[first_stop:])
        assert rig.bridge.logic.estop_latched  # the release at 2.0 s does not unlatch us
        done = rig.call('/can_bridge/reset_estop')
        assert done.success, done.message
        assert wait_for(lambda: rig.received['estop'][-1].data is False, 5.0)

    def test_own_estop_service_sends_estop_frames(self, rig_factory):
        rig = rig_factory()
        assert rig.call('/can_bridge/estop').success
        time.sleep(0.35 * TIME_SCALE)
        estops = [
            CODEC.decode(m.arbitration_id, m.data)
            for m in list(rig.monitor.frames)
            if m.arbitration_id == 0x001
        ]
        assert len(estops) >= 3 and all(e.latched and e.source_node_id == 16 for e in estops)
        assert rig.call('/can_bridge/reset_estop').success
        time.sleep(0.1 * TIME_SCALE)
        last = [m for m in list(rig.monitor.frames) if m.arbitration_id == 0x001][-1]
        assert CODEC.decode(last.arbitration_id, last.data).latched is False

    def test_recovers_after_the_interface_goes_down_and_up(self, rig_factory):
        rig = rig_factory()
        rig.play('push_forward.log')
        joints = rig.received['joint_states']
        assert wait_for(lambda: len(joints) >= 300, 10.0)
        rig.tier.set_link(False)
        try:
            assert wait_for(lambda: not rig.bridge._link.up, 5.0)

            def bus_message():
                for array in reversed(rig.received['diagnostics']):
                    for status in array.status:
                        if status.name.endswith('CAN bus'):
                            return status.message
                return ''

            assert wait_for(lambda: bus_message().startswith('bus down'), 5.0), bus_message()
        finally:
            rig.tier.set_link(True)  # a failure here must not leave vcan0 down for the rest
        assert wait_for(lambda: rig.bridge._link.up, 10.0)
        before = len(joints)
        rig.play('push_forward.log')
        # The first frame after the interface came back can be lost (the socket reports the
        # outage on its next call): one sample at most.
        assert wait_for(lambda: len(joints) >= before + 299, 10.0)
        assert rig.bridge._link.reopen_count >= 2

    def test_socketcan_receive_buffer_and_kernel_filters(self, rig_factory):
        rig = rig_factory()
        if rig.tier.name != 'vcan':
            pytest.skip('the virtual bus has no socket: this is SocketCAN only')
        sock = rig.bridge._link._bus.socket
        # SO_RCVBUFFORCE of 32 MiB; the kernel doubles what it is given for its bookkeeping.
        assert sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF) >= 2 * 32 * 1024 * 1024
        before = rig.bridge.logic.counts['rx_frames']
        for frame_id in (0x555, 0x7FF, 0x101):
            rig.player_bus.send(
                can.Message(arbitration_id=frame_id, data=bytes(8), is_extended_id=False)
            )
        rig.player_bus.send(can.Message(arbitration_id=0x110, data=bytes(8), is_extended_id=False))
        assert wait_for(lambda: rig.bridge.logic.counts['rx_frames'] == before + 1, 5.0)
        time.sleep(0.1 * TIME_SCALE)
        assert rig.bridge.logic.counts['rx_frames'] == before + 1  # only our id got through
