"""The force-guide node: joint_states in, ICR command out, once per complete sample.

Topics (remappable):
    joint_states (sensor_msgs/JointState, in, keep-last 5): the bridge's samples, every one.
    estop (std_msgs/Bool, in, latched), robot_fault (diagnostic_msgs/DiagnosticStatus, in,
        latched): from the bridge; either one faults the guide.
    icr_command (geometry_msgs/PointStamped, out, keep-last 1): point.x = X, point.z = Z,
        point.y = velocity ratio p, stamped with the sample it was computed from.
    applied_wrench (geometry_msgs/WrenchStamped, out): the user's reconstructed wrench.
    cmd_twist (geometry_msgs/TwistStamped, out): the admittance twist after the Mode-1 and
        wheel-speed limits (zero unless enabled).
    /diagnostics (diagnostic_msgs/DiagnosticArray, out).
Services: ~/enable (std_srvs/SetBool), ~/reset (std_srvs/Trigger).
"""

from __future__ import annotations

from collections.abc import Sequence
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, TwistStamped, WrenchStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import SetBool, Trigger

from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.errors import ConfigError
from azimut_force_guide.guide.controller import ForceGuide, GuideCommand
from azimut_force_guide.guide.supervisor import GuideState, SafetyLimits
from azimut_force_guide.nodes.ros_common import (
    LATCHED_QOS,
    SAMPLE_INPUT_QOS,
    SAMPLE_QOS,
    declare_validated,
    run_node,
)
from azimut_force_guide.parameters import (
    FORCE_GUIDE_NODE_NAME,
    FORCE_GUIDE_PARAMETERS,
    pipeline_params_from_values,
)

__all__ = ['ForceGuideNode', 'main']


def _limits(values: dict) -> SafetyLimits:
    return SafetyLimits(
        input_timeout_s=values['input_timeout_s'],
        rate_hz=values['rate_hz'],
        rate_tolerance=values['rate_tolerance'],
        rate_window=values['rate_window_samples'],
    )


class ForceGuideNode(Node):
    """Runs the force-guide pipeline on every complete sample of the bridge."""

    def __init__(self, node_name: str = FORCE_GUIDE_NODE_NAME, **node_kwargs) -> None:
        """Declare parameters (validated as a whole), wire topics, services and timers."""
        super().__init__(node_name, **node_kwargs)
        self._values = declare_validated(self, FORCE_GUIDE_PARAMETERS, self._cross_check)
        self.add_post_set_parameters_callback(self._apply_parameters)
        values = self._values
        self._guide = ForceGuide(
            pipeline_params_from_values(values), _limits(values), values['auto_enable']
        )
        self._steer_names = list(values['steer_joint_names'])
        self._wheel_names = list(values['wheel_joint_names'])
        self._wheel_radius_m = values['wheel_radius_m']
        self._index_cache: tuple[tuple[str, ...], np.ndarray | None] = ((), None)
        self._wheel_index_cache: tuple[tuple[str, ...], np.ndarray | None] = ((), None)
        self._last_stamp = None
        self._stats = _Stats()

        self._command_pub = self.create_publisher(PointStamped, 'icr_command', SAMPLE_QOS)
        self._wrench_pub = self.create_publisher(WrenchStamped, 'applied_wrench', 10)
        self._twist_pub = self.create_publisher(TwistStamped, 'cmd_twist', 10)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(JointState, 'joint_states', self._on_sample, SAMPLE_INPUT_QOS)
        self.create_subscription(Bool, 'estop', self._on_estop, LATCHED_QOS)
        self.create_subscription(
            DiagnosticStatus, 'robot_fault', self._on_robot_fault, LATCHED_QOS
        )
        self.create_service(SetBool, '~/enable', self._on_enable)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self._stale_timer = self.create_timer(values['input_timeout_s'] / 5, self._on_stale_check)
        self._diag_timer = self.create_timer(values['diagnostics_period_s'], self._on_diagnostics)
        self.get_logger().info(f'force guide {self._guide.state.value}')

    # ---------------------------------------------------------------- parameters
    @staticmethod
    def _cross_check(merged: dict) -> None:
        pipeline_params_from_values(merged)  # raises ConfigError naming the parameter
        if merged['input_timeout_s'] <= 1.0 / merged['rate_hz']:
            raise ConfigError(
                'input_timeout_s',
                f'{merged["input_timeout_s"]} s must exceed one sample period '
                f'1 / rate_hz = {1.0 / merged["rate_hz"]:g} s',
            )

    def _apply_parameters(self, parameters) -> None:
        for parameter in parameters:
            self._values[parameter.name] = parameter.value
        # Applied by the guide just before the next sample: never in the middle of one.
        self._guide.request_params(pipeline_params_from_values(self._values))
        self._guide.supervisor.set_limits(_limits(self._values))
        names = {p.name for p in parameters}
        if 'input_timeout_s' in names:
            self._restart_timer(
                '_stale_timer', self._values['input_timeout_s'] / 5, self._on_stale_check
            )
        if 'diagnostics_period_s' in names:
            self._restart_timer(
                '_diag_timer', self._values['diagnostics_period_s'], self._on_diagnostics
            )
        self.get_logger().info(
            'parameters: ' + ', '.join(f'{p.name}={p.value}' for p in parameters)
        )

    def _restart_timer(self, attribute: str, period_s: float, callback) -> None:
        timer = getattr(self, attribute)
        timer.cancel()
        self.destroy_timer(timer)
        setattr(self, attribute, self.create_timer(period_s, callback))

    @property
    def params(self) -> PipelineParams:
        """The pipeline parameters in force."""
        return self._guide.pipeline.params

    @property
    def guide(self) -> ForceGuide:
        """The ROS-free force guide (state, counters)."""
        return self._guide

    # ---------------------------------------------------------------- samples
    def _indices(self, names: Sequence[str]) -> np.ndarray | None:
        key = tuple(names)
        if key != self._index_cache[0]:
            try:
                index = np.array([key.index(n) for n in self._steer_names])
            except ValueError:
                index = None
            self._index_cache = (key, index)
        return self._index_cache[1]

    def _wheel_indices(self, names: Sequence[str]) -> np.ndarray | None:
        key = tuple(names)
        if key != self._wheel_index_cache[0]:
            try:
                index = np.array([key.index(n) for n in self._wheel_names])
            except ValueError:
                index = None
            self._wheel_index_cache = (key, index)
        return self._wheel_index_cache[1]

    def _motion(self, message: JointState, steer_index: np.ndarray | None):
        # Steer rates and wheel speeds for the inertia compensation (None: not in the sample,
        # and the compensation waits for them).
        wheel_index = self._wheel_indices(message.name)
        if steer_index is None or wheel_index is None or len(message.velocity) < len(message.name):
            return None, None
        velocity = np.asarray(message.velocity)
        return velocity[wheel_index] * self._wheel_radius_m, velocity[steer_index]

    def _on_sample(self, message: JointState) -> None:
        index = self._indices(message.name)
        if (
            index is None
            or len(message.effort) < len(message.name)
            or len(message.position) < len(message.name)
        ):
            torque = angle = np.full(4, np.nan)  # a sample we cannot read is a fault
        else:
            torque = np.asarray(message.effort)[index]
            angle = np.asarray(message.position)[index]
        stamp_s = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        wheel_speed, steer_rate = self._motion(message, index)
        output = self._guide.on_sample(stamp_s, torque, angle, wheel_speed, steer_rate)
        self._last_stamp = message.header.stamp
        self._publish_command(output.command)
        if output.new_fault:
            self.get_logger().error(f'FAULT: {output.new_fault}: zero velocity, re-enable needed')
        result = output.result
        if result is not None:
            self._publish_wrench_and_twist(result, output.state is GuideState.ENABLED)
        self._stats.sample(output.processing_s)

    def _publish_command(self, command: GuideCommand) -> None:
        if self._last_stamp is None:
            return
        message = PointStamped()
        message.header.stamp = self._last_stamp
        message.header.frame_id = 'icr_projection'
        message.point.x = command.icr_x
        message.point.y = command.velocity_ratio
        message.point.z = command.icr_z
        self._command_pub.publish(message)

    def _publish_wrench_and_twist(self, result, enabled: bool) -> None:
        wrench = WrenchStamped()
        wrench.header.stamp = self._last_stamp
        wrench.header.frame_id = 'base_link'
        wrench.wrench.force.x = result.wrench.force_x_n
        wrench.wrench.force.y = result.wrench.force_y_n
        wrench.wrench.torque.z = result.wrench.torque_z_nm
        self._wrench_pub.publish(wrench)
        twist = TwistStamped()
        twist.header = wrench.header
        if enabled:
            twist.twist.linear.x = result.velocity_m_s
            twist.twist.angular.z = result.yaw_rate_rad_s
        self._twist_pub.publish(twist)

    def _on_stale_check(self) -> None:
        problem = self._guide.check_stale(time.monotonic())
        if problem:
            self.get_logger().error(f'FAULT: {problem}: zero velocity, re-enable needed')
            self._publish_command(self._guide.stop_command())

    def _external(self, source: str, reason: str) -> None:
        problem = self._guide.external_fault(source, reason)
        if problem:
            self.get_logger().error(f'FAULT: {problem}: zero velocity, re-enable needed')
            self._publish_command(self._guide.stop_command())

    def _on_estop(self, message: Bool) -> None:
        self._external('estop', 'e-stop latched' if message.data else '')

    def _on_robot_fault(self, message: DiagnosticStatus) -> None:
        faulty = message.level >= DiagnosticStatus.ERROR
        self._external('robot', message.message if faulty else '')

    # ---------------------------------------------------------------- services
    def _on_enable(self, request, response):
        response.success, response.message = self._guide.enable(request.data)
        self.get_logger().info(f'~/enable {request.data}: {response.message}')
        return response

    def _on_reset(self, request, response):
        self._guide.reset()
        response.success, response.message = True, 'filters and admittance state zeroed'
        return response

    # ---------------------------------------------------------------- diagnostics
    def _on_diagnostics(self) -> None:
        guide = self._guide
        rate = guide.supervisor.measured_rate_hz
        mean_us, max_us, samples = self._stats.report()
        state = guide.state
        level = {
            GuideState.ENABLED: DiagnosticStatus.OK,
            GuideState.DISABLED: DiagnosticStatus.WARN,
        }.get(state, DiagnosticStatus.ERROR)
        message = state.value + (
            f': {guide.supervisor.fault_reason}' if state is GuideState.FAULT else ''
        )
        items = {
            'state': state.value,
            'fault_reason': guide.supervisor.fault_reason,
            'faults': guide.supervisor.fault_count,
            'rate_hz': self._values['rate_hz'],
            'measured_rate_hz': f'{rate:.2f}' if rate is not None else 'n/a',
            'samples': samples,
            'saturated_samples': guide.saturated_count,
            'mode1_clamped_samples': guide.clamped_count,
            'processing_mean_us': f'{mean_us:.0f}',
            'processing_max_us': f'{max_us:.0f}',
        }
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [
            DiagnosticStatus(
                level=level,
                name=f'{self.get_name()}: force guide',
                message=message,
                values=[KeyValue(key=k, value=str(v)) for k, v in items.items()],
            )
        ]
        self._diag_pub.publish(array)


class _Stats:
    """Processing time per sample between two diagnostics reports."""

    def __init__(self) -> None:
        self._total_s = 0.0
        self._max_s = 0.0
        self._count = 0
        self.samples = 0

    def sample(self, processing_s: float) -> None:
        self._total_s += processing_s
        self._max_s = max(self._max_s, processing_s)
        self._count += 1
        self.samples += 1

    def report(self) -> tuple[float, float, int]:
        mean = self._total_s / self._count if self._count else 0.0
        report = (mean * 1e6, self._max_s * 1e6, self.samples)
        self._total_s, self._max_s, self._count = 0.0, 0.0, 0
        return report


def main(args: Sequence[str] | None = None) -> int:
    """`ros2 run azimut_force_guide force_guide` / `python3 -m azimut_force_guide force-guide`."""
    return run_node(ForceGuideNode, args)
