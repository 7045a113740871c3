"""The force-guide node through ROS only: topics, services, parameters as `ros2 param` does."""

from __future__ import annotations

import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, TwistStamped, WrenchStamped
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import SetBool, Trigger

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.velocity_ratio import max_rate
from azimut_force_guide.guide.supervisor import GuideState
from azimut_force_guide.nodes.force_guide import ForceGuideNode
from azimut_force_guide.nodes.ros_common import LATCHED_QOS, time_msg
from test.can_tiers import wait_for

STEER = [
    'front_left_steer_joint',
    'rear_left_steer_joint',
    'rear_right_steer_joint',
    'front_right_steer_joint',
]
PUSH = [-0.6, -0.6, 0.6, 0.6]


class GuideRig:
    def __init__(self, **overrides) -> None:
        # A test thread publishing on a busy 2-core machine can pause for 50 ms: only the stale
        # input test keeps the default timeout.
        overrides.setdefault('input_timeout_s', 0.25)
        self.node = ForceGuideNode(
            parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()]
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
        self.samples = self.probe.create_publisher(JointState, 'joint_states', 10)
        self.estop = self.probe.create_publisher(Bool, 'estop', LATCHED_QOS)
        self.fault = self.probe.create_publisher(DiagnosticStatus, 'robot_fault', LATCHED_QOS)
        self.params = AsyncParameterClient(self.probe, 'force_guide')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()
        self.stamp_ns = 1_765_000_000_000_000_000
        assert wait_for(lambda: self.samples.get_subscription_count() > 0, 5.0)

    def send(self, torque=PUSH, angle=(0.0,) * 4, count=1, period_s=0.01, stamp_step_s=None):
        """Publish samples about every period_s, stamps spaced by stamp_step_s."""
        for _ in range(count):
            self.stamp_ns += round((stamp_step_s or period_s) * 1e9)
            message = JointState()
            message.header.stamp = time_msg(self.stamp_ns)
            message.name = STEER + ['w0', 'w1', 'w2', 'w3']
            message.position = list(angle) + [0.0] * 4
            message.velocity = [0.0] * 8
            message.effort = list(torque) + [0.0] * 4
            self.samples.publish(message)
            time.sleep(period_s)

    def wait_commands(self, count):
        assert wait_for(lambda: len(self.got['icr_command']) >= count, 5.0)

    def call(self, kind, service, request):
        client = self.probe.create_client(kind, service)
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(request)
        assert wait_for(future.done, 5.0)
        return future.result()

    def enable(self, on=True):
        return self.call(SetBool, '/force_guide/enable', SetBool.Request(data=on))

    def set_params(self, **values):
        assert self.params.wait_for_services(timeout_sec=5.0)
        future = self.params.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        assert wait_for(future.done, 5.0)
        return future.result().results

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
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


def test_starts_disabled_estimates_and_commands_zero(rig):
    r = rig()
    r.send(count=50)
    r.wait_commands(50)
    assert all(c.point.y == 0.0 for c in r.got['icr_command'])
    assert r.got['applied_wrench'][-1].wrench.force.x > 5.0
    # Each command carries its sample's stamp: the bridge traces it back to the sample.
    assert r.got['icr_command'][-1].header.stamp == time_msg(r.stamp_ns)


def test_enable_moves_and_reset_zeroes(rig):
    r = rig()
    r.send(count=5)
    response = r.enable()
    assert response.success, response.message
    r.send(count=100)
    r.wait_commands(105)
    assert r.got['icr_command'][-1].point.y != 0.0
    assert r.got['cmd_twist'][-1].twist.linear.x > 0.1
    assert r.call(Trigger, '/force_guide/reset', Trigger.Request()).success
    assert r.node.guide.pipeline.state == (0.0, 0.0)


def test_auto_enable_starts_enabled(rig):
    r = rig(auto_enable=True)
    assert r.node.guide.state is GuideState.ENABLED


def test_live_tuning_accepted_applied_between_samples(rig):
    r = rig()
    r.send(count=3)
    results = r.set_params(filter_cutoff_hz=3.0, translational_mass_kg=20.0)
    assert all(result.successful for result in results)
    r.send(count=2)
    assert wait_for(lambda: r.node.params.filter_cutoff_hz == 3.0, 2.0)
    assert r.node.params.translational_mass_kg == 20.0


@pytest.mark.parametrize(
    ('values', 'reason'),
    [
        ({'filter_cutoff_hz': 60.0}, 'Nyquist'),
        ({'translational_mass_kg': -1.0}, ''),
        ({'filter_order': 0}, ''),
        ({'input_timeout_s': 0.005}, 'sample period'),
        ({'rate_hz': 50.0}, 'read-only'),
        ({'wheel_x_m': [0.2, -0.2, -0.2, 0.2]}, 'read-only'),
    ],
)
def test_rejected_changes_leave_the_configuration_untouched(rig, values, reason):
    r = rig()
    before = r.node.params
    results = r.set_params(**values)
    assert not results[0].successful
    assert reason.lower() in results[0].reason.lower()
    r.send(count=3)
    assert r.node.params == before


def test_wrong_type_is_rejected(rig):
    r = rig()
    results = r.set_params(filter_order=2.5)
    assert not results[0].successful


def test_velocity_stays_within_the_limit_while_it_changes(rig):
    r = rig(auto_enable=True)
    geometry = RobotGeometry()
    r.send(torque=[-2.0, -2.0, 2.0, 2.0], count=150)  # saturating push
    assert r.set_params(max_wheel_speed_m_s=0.2)[0].successful
    mark = len(r.got['icr_command'])
    r.send(torque=[-2.0, -2.0, 2.0, 2.0], count=50)
    r.wait_commands(mark + 50)
    for command in r.got['icr_command'][mark + 1 :]:
        x, p, z = command.point.x, command.point.y, command.point.z
        assert abs(p) <= 1.0
        assert abs(p) * max_rate(x, z, 0.2, geometry) <= 0.2 + 1e-9
    assert r.got['cmd_twist'][-1].twist.linear.x == pytest.approx(0.2)


def fault_reason(r):
    return r.node.guide.supervisor.fault_reason


def assert_faulted(r, words):
    assert wait_for(lambda: r.node.guide.state is GuideState.FAULT, 2.0)
    assert words in fault_reason(r)
    mark = len(r.got['icr_command'])
    assert wait_for(lambda: len(r.got['icr_command']) > mark - 1, 1.0)
    assert r.got['icr_command'][-1].point.y == 0.0
    assert r.node.guide.pipeline.state == (0.0, 0.0)


def test_stale_input_faults_and_publishes_a_stop(rig):
    r = rig(auto_enable=True, input_timeout_s=0.05)
    r.send(count=10)
    r.wait_commands(10)
    time.sleep(0.2)
    assert_faulted(r, 'stale input')
    r.send(count=20)
    assert r.node.guide.state is GuideState.FAULT  # samples are back, but a human re-enables
    assert all(c.point.y == 0.0 for c in r.got['icr_command'][-20:])
    assert r.enable().success


def test_non_finite_sample_faults(rig):
    r = rig(auto_enable=True)
    r.send(count=30)
    r.send(torque=[float('nan'), 0.0, 0.0, 0.0])
    assert_faulted(r, 'non-finite')


def test_sample_rate_far_from_rate_hz_faults(rig):
    r = rig(auto_enable=True)
    r.send(count=60, period_s=0.01, stamp_step_s=0.02)  # the robot says 50 Hz
    assert_faulted(r, 'far from rate_hz')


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
    time.sleep(0.1)
    r.send(count=5)
    assert r.enable().success


def test_estop_faults(rig):
    r = rig(auto_enable=True)
    r.send(count=20)
    r.estop.publish(Bool(data=True))
    assert_faulted(r, 'e-stop')


def test_diagnostics_report_state_rate_and_processing_time(rig):
    r = rig(auto_enable=True, diagnostics_period_s=0.2)
    r.send(count=80)

    def values():
        # The first report made while samples flowed (after them the input goes stale).
        for array in r.got['diagnostics']:
            for status in array.status:
                report = {kv.key: kv.value for kv in status.values}
                if status.name.endswith('force guide') and report['measured_rate_hz'] != 'n/a':
                    return report
        return {}

    assert wait_for(lambda: values().get('measured_rate_hz', 'n/a') != 'n/a', 3.0)
    report = values()
    assert report['state'] == 'enabled'
    assert float(report['measured_rate_hz']) == pytest.approx(100.0, rel=0.01)
    assert float(report['processing_mean_us']) > 0
    assert int(report['samples']) >= 50
    assert np.isfinite(float(report['processing_max_us']))
