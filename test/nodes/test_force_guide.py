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

"""The force-guide node through ROS only: topics, services, parameters as `ros2 param` does."""

from __future__ import annotations

import math
import threading
import time

from azimut_force_guide.bridge.bridge import JointSample
from azimut_force_guide.core.geometry import RobotGeometry, WheelEncoders
from azimut_force_guide.core.lowpass import design_chebyshev_sos
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.core.velocity_ratio import max_rate
from azimut_force_guide.guide.supervisor import GuideState
from azimut_force_guide.node_config import RosNames
from azimut_force_guide.nodes.force_guide import ForceGuideNode
from azimut_force_guide.nodes.messages import time_msg
from azimut_force_guide.nodes.ros_common import LATCHED_QOS
from azimut_force_guide.protocol.messages import SteerState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, TwistStamped, WrenchStamped
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from scipy.signal import sosfilt
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import SetBool, Trigger

from ..can_tiers import wait_until
from ..support import FakeClock, stop_spinning

STEER = [
    'front_left_steer_joint',
    'rear_left_steer_joint',
    'rear_right_steer_joint',
    'front_right_steer_joint',
]
PUSH = [-0.6, -0.6, 0.6, 0.6]


class GuideRig:
    """
    The force guide under test, fed sample by sample on an injected clock.

    Each sample is published and answered before the next goes (the guide answers every sample
    with a command), and the clock reads the sample's stamp: the guide decides as it would at
    100 Hz on the robot, whatever the speed of this machine. Tests move the clock on themselves
    to make the input go stale.
    """

    def __init__(self, **overrides) -> None:
        self.clock = FakeClock()
        self.node = ForceGuideNode(
            parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()],
            clock=self.clock,
        )
        self.probe = rclpy.create_node('guide_probe')
        self.got = {'icr_command': [], 'applied_wrench': [], 'cmd_twist': [], 'diagnostics': []}
        for topic, kind in (
            ('icr_command', PointStamped),
            ('applied_wrench', WrenchStamped),
            ('cmd_twist', TwistStamped),
            ('/diagnostics', DiagnosticArray),
        ):
            self.probe.create_subscription(kind, topic, self.got[topic.strip('/')].append, 1000)
        self.samples = self.probe.create_publisher(JointState, 'joint_states', 100)
        self.estop = self.probe.create_publisher(Bool, 'estop', LATCHED_QOS)
        self.fault = self.probe.create_publisher(DiagnosticStatus, 'robot_fault', LATCHED_QOS)
        self.contact = self.probe.create_publisher(Bool, 'handle_contact', 10)
        self.params = AsyncParameterClient(self.probe, 'force_guide')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()
        self.stamp_ns = 1_765_000_000_000_000_000
        self.sent = 0
        wait_until(
            lambda: (
                self.samples.get_subscription_count() > 0
                and self.probe.count_publishers('icr_command') > 0
            ),
            'the force guide and the probe discovering each other',
        )

    def send(
        self, torque=PUSH, angle=(0.0,) * 4, count=1, stamp_step_s=0.01, wheel_speed_m_s=None
    ):
        """
        Publish samples stamp_step_s apart, each once the one before is answered.

        Every other sample reads one LSB (0.001 N m) more, in the pattern of a forward push
        (no twist): a live load cell's noise; a bit-for-bit constant torque is a stuck sensor.
        The wheel joints are named as the guide expects only when wheel_speed_m_s is given
        (their velocity then that speed over the wheel radius): otherwise the guide reads no
        wheel speeds.
        """
        for _ in range(count):
            self.sent += 1
            dither = 0.001 * (self.sent % 2) * np.sign(PUSH)
            self.stamp_ns += round(stamp_step_s * 1e9)
            self.clock.now_s = self.stamp_ns * 1e-9
            message = JointState()
            message.header.stamp = time_msg(self.stamp_ns)
            message.name = STEER + ['w0', 'w1', 'w2', 'w3']
            message.position = list(angle) + [0.0] * 4
            message.velocity = [0.0] * 8
            if wheel_speed_m_s is not None:
                radius_m = WheelEncoders().wheel_radius_m
                message.name = STEER + list(RosNames().wheel_joint_names)
                message.velocity = [0.0] * 4 + [v / radius_m for v in wheel_speed_m_s]
            message.effort = list(np.asarray(torque) + dither) + [0.0] * 4
            answered = len(self.got['icr_command'])
            self.samples.publish(message)
            wait_until(
                lambda n=answered: len(self.got['icr_command']) > n, 'the answer to a sample'
            )

    def call(self, kind, service, request):
        client = self.probe.create_client(kind, service)
        assert client.wait_for_service(timeout_sec=30.0)
        future = client.call_async(request)
        wait_until(future.done, f'the answer of {service}')
        return future.result()

    def enable(self, on=True):
        return self.call(SetBool, '/force_guide/enable', SetBool.Request(data=on))

    def set_params(self, **values):
        assert self.params.wait_for_services(timeout_sec=30.0)
        future = self.params.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        wait_until(future.done, f'the answer to set_parameters {values}')
        return future.result().results

    def close(self):
        stop_spinning(self.executor, self._thread)
        self.node.destroy_node()
        self.probe.destroy_node()


@pytest.fixture
def rig(ros):
    rigs = []

    def make(**overrides):
        rigs.append(GuideRig(**overrides))
        return rigs[-1]

    yield make
    for each in rigs:
        each.close()


def settled_push_force_n(samples: int) -> float:
    """
    F_x the guide reads after ``samples`` samples of PUSH (beta = 0), in closed form.

    Each DEA torque loses the 0.1 N m dead band (0.6 -> 0.5 N m, 0.601 -> 0.501 N m on the
    dithered samples), the low-pass filters that sequence, and the four rolling forces
    torque / 0.0875 N add up along x.
    """
    params = PipelineParams()
    sos = design_chebyshev_sos(
        params.filter_order, params.filter_ripple_db, params.filter_cutoff_hz, params.rate_hz
    )
    sequence = 0.5 + 0.001 * (np.arange(1, samples + 1) % 2)
    return 4 / 0.0875 * sosfilt(sos, sequence)[-1]


def test_starts_disabled_estimates_and_commands_zero(rig):
    r = rig()
    r.send(count=100)
    assert len(r.got['icr_command']) == 100
    assert all(c.point.y == 0.0 for c in r.got['icr_command'])
    wait_until(lambda: len(r.got['applied_wrench']) == 100, 'the 100th applied_wrench')
    force = r.got['applied_wrench'][-1].wrench.force.x
    assert force == pytest.approx(settled_push_force_n(100), rel=1e-9)
    assert force == pytest.approx(21.6, abs=0.1)  # 4 x 5.71 N x 10^(-0.5/20), settled
    assert r.got['cmd_twist'][-1].twist.linear.x == 0.0  # disabled: nothing moves
    # Each command carries its sample's stamp: the bridge traces it back to the sample.
    assert r.got['icr_command'][-1].header.stamp == time_msg(r.stamp_ns)


def test_enable_moves_and_reset_zeroes(rig):
    r = rig()
    r.send(count=5)
    response = r.enable()
    assert response.success, response.message
    r.send(count=100)
    # Forward: v = -p m_max X > 0 (X = 1 with p < 0, or X = -1 with p > 0 when a yaw rate
    # of 1e-19 rad/s puts Z >= 0 on the other side).
    command = r.got['icr_command'][-1].point
    assert command.x * command.y < 0.0
    assert r.got['cmd_twist'][-1].twist.linear.x > 0.1
    assert r.call(Trigger, '/force_guide/reset', Trigger.Request()).success
    assert r.node.guide.pipeline.state == (0.0, 0.0)


def test_a_disable_stops_the_robot_at_once_not_at_the_next_sample(rig):
    # Over DDS the last moving command had stood until a next sample, if one ever came.
    r = rig(auto_enable=True)
    r.send(count=100)
    assert r.got['icr_command'][-1].point.y != 0.0
    answered = len(r.got['icr_command'])
    assert r.enable(False).success
    wait_until(lambda: len(r.got['icr_command']) > answered, 'a command after the disable')
    stop = r.got['icr_command'][-1]
    assert stop.point.y == 0.0 and stop.header.stamp == time_msg(r.stamp_ns)


def test_a_second_enable_while_enabled_leaves_the_push_alone(rig):
    r = rig(auto_enable=True)
    r.send(count=100)
    before = r.got['icr_command'][-1].point.y
    response = r.enable(True)
    assert response.success and response.message == 'already enabled'
    r.send(count=1)
    assert abs(r.got['icr_command'][-1].point.y) >= abs(before) > 0.0  # not zeroed


def test_auto_enable_starts_enabled(rig):
    r = rig(auto_enable=True)
    assert r.node.guide.state is GuideState.ENABLED


def test_live_tuning_accepted_applied_between_samples(rig):
    r = rig()
    r.send(count=3)
    results = r.set_params(filter_cutoff_hz=3.0, translational_mass_kg=15.0)
    assert all(result.successful for result in results)
    assert r.node.params.filter_cutoff_hz == 5.0  # not before the next sample
    r.send(count=1)
    assert r.node.params.filter_cutoff_hz == 3.0
    assert r.node.params.translational_mass_kg == 15.0


@pytest.mark.parametrize(
    ('values', 'reason'),
    [
        ({'filter_cutoff_hz': 60.0}, 'Nyquist'),
        ({'translational_mass_kg': -1.0}, 'translational_mass_kg'),
        ({'filter_order': 0}, 'filter_order'),
        # An ICR between the wheels: a mode change the robot must stop for.
        ({'min_icr_distance_m': 0.1}, 'min_icr_distance_m'),
        # Safety thresholds are not live-tunable.
        ({'input_timeout_s': 0.5}, 'read-only'),
        ({'rate_tolerance': 0.5}, 'read-only'),
        ({'max_dea_torque_nm': 30.0}, 'read-only'),
        ({'rate_hz': 50.0}, 'read-only'),
        ({'wheel_x_m': [0.2, -0.2, -0.2, 0.2]}, 'read-only'),
        # The scale of p the firmware keeps too: changed live, p would mean another speed.
        ({'max_wheel_speed_m_s': 0.25}, 'read-only'),
        # The tare's length and bounds: changed live, a tare began mid-push (the robot braked
        # under a hand), and raised bounds would take a push at enable for offsets.
        ({'torque_tare_samples': 40}, 'read-only'),
        ({'torque_tare_max_force_n': 50.0}, 'read-only'),
        ({'torque_tare_limit_nm': 5.0}, 'read-only'),
    ],
)
def test_rejected_changes_leave_the_configuration_untouched(rig, values, reason):
    r = rig()
    before = r.node.params
    results = r.set_params(**values)
    assert not results[0].successful
    assert reason.lower() in results[0].reason.lower(), results[0].reason
    r.send(count=3)
    assert r.node.params == before


@pytest.mark.parametrize(
    ('steps', 'named'),
    [
        ({'hands_off_deceleration_m_s2': 0.001}, 'hands_off_deceleration_m_s2'),
        ({'hands_off_damping_n_s_per_m': 0.01}, 'hands_off_damping_n_s_per_m'),
        (
            {'translational_damping_n_s_per_m': 60.0, 'translational_mass_kg': 100.0},
            'hands_off_damping_n_s_per_m',
        ),
        # The review's second run: each of these left a robot let go moving for 8.5 s to more
        # than 57 s (the paper's pipeline, hands-off detection off or switched off live).
        ({'filter_cutoff_hz': 0.01}, 'filter_cutoff_hz'),
        ({'filter_cutoff_hz': 0.3}, 'filter_cutoff_hz'),
        ({'translational_damping_n_s_per_m': 0.01}, 'translational_damping_n_s_per_m'),
        (
            {'hands_off_force_n': 0.0, 'translational_damping_n_s_per_m': 0.01},
            'translational_damping_n_s_per_m',
        ),
    ],
)
def test_hands_off_braking_cannot_be_weakened_live_to_let_the_robot_coast(rig, steps, named):
    # ros2 param set while the robot moves, one value at a time: every step but the last is
    # accepted, the last one is refused and names the parameter the robot would coast on.
    r = rig(auto_enable=True, hands_off_force_n=1.5)
    r.send(count=3)
    *accepted, (name, value) = steps.items()
    for earlier, earlier_value in accepted:
        assert r.set_params(**{earlier: earlier_value})[0].successful
        r.send(count=1)
    before = r.node.params
    (result,) = r.set_params(**{name: value})
    assert not result.successful and named in result.reason, result.reason
    r.send(count=3)
    assert r.node.params == before


def test_wrong_type_is_rejected(rig):
    r = rig()
    results = r.set_params(filter_order=2.5)
    assert not results[0].successful
    assert r.node.params.filter_order == 4


def test_velocity_stays_within_the_wheel_speed_scale(rig):
    r = rig(auto_enable=True)
    geometry = RobotGeometry()
    r.send(torque=[-2.0, -2.0, 2.0, 2.0], count=150)  # saturating push
    for command in r.got['icr_command']:
        x, p, z = command.point.x, command.point.y, command.point.z
        assert abs(p) <= 1.0
        assert abs(p) * max_rate(x, z, 0.5, geometry) <= 0.5 + 1e-9
    wait_until(lambda: len(r.got['cmd_twist']) == 150, 'the last cmd_twist')
    assert r.got['cmd_twist'][-1].twist.linear.x == pytest.approx(0.5)


def test_a_live_speed_limit_slows_a_moving_robot_and_keeps_p_on_the_firmwares_scale(rig):
    r = rig(auto_enable=True)
    push = [-2.0, -2.0, 2.0, 2.0]  # saturating at max_wheel_speed_m_s (0.5 m/s) alone
    r.send(torque=push, count=150)
    assert all(result.successful for result in r.set_params(speed_limit_m_s=0.2))
    r.send(torque=push, count=50)
    wait_until(lambda: len(r.got['cmd_twist']) == 200, 'the last cmd_twist')
    # The first sample after the change is at the limit already: it takes the robot down to it.
    assert r.got['cmd_twist'][150].twist.linear.x == pytest.approx(0.2)
    assert r.got['cmd_twist'][-1].twist.linear.x == pytest.approx(0.2)
    # p = 0.4 of the 0.5 m/s the firmware turns p = 1 into: the axes move at 0.2 m/s.
    assert abs(r.got['icr_command'][-1].point.y) == pytest.approx(0.4)


def fault_reason(r):
    return r.node.guide.supervisor.fault_reason


def assert_faulted(r, words):
    wait_until(lambda: r.node.guide.state is GuideState.FAULT, f'the fault "{words}"')
    assert words in fault_reason(r)
    wait_until(lambda: r.got['icr_command'][-1].point.y == 0.0, 'a stop command')
    assert r.node.guide.pipeline.state == (0.0, 0.0)


def test_stale_input_faults_and_publishes_a_stop(rig):
    r = rig(auto_enable=True, input_timeout_s=0.05)
    r.send(count=10)
    assert r.got['icr_command'][-1].point.y != 0.0
    r.clock.advance(0.049)
    time.sleep(0.1)  # the check runs on a timer: within the timeout nothing happens
    assert r.node.guide.state is GuideState.ENABLED
    mark = len(r.got['icr_command'])
    r.clock.advance(0.002)
    assert_faulted(r, 'stale input: no complete sample for 51 ms')
    assert len(r.got['icr_command']) == mark + 1  # one stop, at once
    r.send(count=20)
    assert r.node.guide.state is GuideState.FAULT  # samples are back, but a person re-enables
    assert all(c.point.y == 0.0 for c in r.got['icr_command'][-20:])
    refused = r.enable()  # ... once a rate window of samples has come since the fault
    assert not refused.success and '20 of the 50 samples' in refused.message
    r.send(count=30)
    assert r.enable().success


def test_non_finite_sample_faults(rig):
    r = rig(auto_enable=True)
    r.send(count=30)
    r.send(torque=[float('nan'), 0.0, 0.0, 0.0])
    assert_faulted(r, 'non-finite')


def test_a_wheel_speed_glitch_over_dds_faults(rig):
    # The review's probe: one sample's wheel 1 2.9 m/s off (within the 3 m/s bound) had moved
    # the command to -0.71 m/s through the inertia compensation, with no fault.
    r = rig(auto_enable=True)
    r.send(count=30, wheel_speed_m_s=[0.2] * 4)
    assert r.node.guide.state is GuideState.ENABLED
    r.send(wheel_speed_m_s=[0.2, -2.7, 0.2, 0.2])
    assert_faulted(r, 'wheel speed jumped by more than 0.4 m/s since the last sample on rear_left')


def test_sample_rate_far_from_rate_hz_faults(rig):
    r = rig(auto_enable=True)
    r.send(count=49, stamp_step_s=1 / 150)  # the robot runs at 150 Hz
    assert r.node.guide.state is GuideState.ENABLED  # the window is not full yet
    r.send(count=2, stamp_step_s=1 / 150)
    assert_faulted(r, 'sample rate 150.0 Hz is far from rate_hz 100 Hz')


def test_samples_lost_before_the_guide_fault(rig):
    r = rig(auto_enable=True)
    r.send(count=20)
    r.send(count=2, stamp_step_s=0.03)  # two samples lost before each of these two
    assert r.node.guide.state is GuideState.ENABLED  # 4 lost: within 5 % of 100
    r.send(count=1, stamp_step_s=0.03)
    assert_faulted(r, '6 of the last 29 samples lost before the guide (more than 5%), or a robot')


def test_robot_fault_faults_and_blocks_re_enable_until_cleared(rig):
    r = rig(auto_enable=True)
    r.send(count=20)
    r.fault.publish(
        DiagnosticStatus(level=DiagnosticStatus.ERROR, message='steering fault on wheel 2')
    )
    assert_faulted(r, 'steering fault on wheel 2')
    r.send(count=5)
    refused = r.enable()
    assert not refused.success and 'steering fault' in refused.message
    r.fault.publish(DiagnosticStatus(level=DiagnosticStatus.OK, message='ok'))
    wait_until(lambda: not r.node.guide.supervisor.external_reasons, 'the fault to clear')
    r.send(count=45)  # 50 samples since the fault
    assert r.enable().success


def test_a_robot_fault_without_words_is_a_fault_still(rig):
    r = rig(auto_enable=True)
    r.send(count=20)
    r.fault.publish(DiagnosticStatus(level=DiagnosticStatus.ERROR, message='x'))
    assert_faulted(r, 'x')
    r.fault.publish(DiagnosticStatus(level=DiagnosticStatus.ERROR, message=''))
    wait_until(
        lambda: 'no reason given' in ''.join(r.node.guide.supervisor.external_reasons),
        'the wordless fault taken',
    )
    r.send(count=50)
    assert not r.enable().success


def test_estop_faults(rig):
    r = rig(auto_enable=True)
    r.send(count=20)
    r.estop.publish(Bool(data=True))
    assert_faulted(r, 'e-stop')


def test_diagnostics_report_state_rate_and_processing_time(rig):
    r = rig(auto_enable=True, diagnostics_period_s=0.2)
    r.send(count=80)

    def values():
        for array in reversed(r.got['diagnostics']):
            for status in array.status:
                report = {kv.key: kv.value for kv in status.values}
                if status.name.endswith('force guide') and report['samples'] == '80':
                    return report
        return {}

    wait_until(lambda: values(), 'a report after the 80 samples')
    report = values()
    assert report['state'] == 'enabled'
    assert float(report['measured_rate_hz']) == pytest.approx(100.0, rel=1e-6)
    assert report['faults'] == '0'
    assert 0 < float(report['processing_max_us']) < math.inf


HANDS_OFF_DETECTION = {
    'hands_off_force_n': 1.5,
    'hands_off_torque_nm': 0.6,
    'hands_off_time_s': 0.3,
    'hands_on_force_n': 2.5,
    'hands_on_torque_nm': 0.9,
    'hands_on_time_s': 0.25,
    'hands_off_damping_n_s_per_m': 300.0,
}


def test_a_handle_switch_decides_hands_off_and_a_silent_switch_is_hands_off(rig):
    r = rig(auto_enable=True, use_handle_contact=True, **HANDS_OFF_DETECTION)
    speed = lambda: r.got['cmd_twist'][-1].twist.linear.x  # noqa: E731

    def held(on: bool, samples: int) -> None:
        # The switch says so with every sample (its reading ages on the guide's clock, which
        # the rig sets to each sample's stamp). The order of a reading and a sample is not
        # guaranteed across two topics: the assertions come well after each change.
        for _ in range(samples):
            r.contact.publish(Bool(data=on))
            r.send()

    held(True, 60)
    pushed = speed()
    assert pushed > 0.05
    held(False, 20)  # the hands leave: zero input, hands-off damping, whatever the torques say
    assert speed() < 0.2 * pushed
    held(True, 30)
    assert speed() > 0.05
    # The switch goes silent: after handle_contact_timeout_s (0.1 s) it is hands off.
    moving = speed()
    r.send(count=30)
    assert speed() < 0.2 * moving


def test_in_process_the_sample_counter_counts_the_periods(ros):
    # A 7 N m step on a sample stamped 6 ms late (16 ms after the one before): two periods by
    # the stamps (10 N m allowed), one by the counter the bridge hands over (5 N m): a fault.
    clock = FakeClock()
    node = ForceGuideNode(
        in_process=True, clock=clock, parameter_overrides=[Parameter('auto_enable', value=True)]
    )
    try:
        for k in range(21):
            stamp_s = 1000.0 + (0.206 if k == 20 else 0.01 * k)
            torque = 7.0 if k == 20 else 0.001 * (k % 2)
            steer = tuple(
                SteerState(i, torque if i == 0 else 0.0, 0.0, 0.0, True, False, False, k)
                for i in range(4)
            )
            clock.now_s = stamp_s
            still = (0.0,) * 4
            stamp_ns = round(stamp_s * 1e9)
            node.on_sample(JointSample(stamp_ns, k, steer, still, still, still, stamp_s))
        assert node.guide.state is GuideState.FAULT
        assert 'DEA torque jumped' in node.guide.supervisor.fault_reason
    finally:
        node.destroy_node()
