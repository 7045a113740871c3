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
The CAN bridge node: the only code that touches the robot's CAN bus.

Topics (names remappable as usual):
    joint_states (sensor_msgs/JointState, out): one per complete sample, stamped with the kernel
        receive time of the sample's last STEER_STATE frame.
    odom (nav_msgs/Odometry, out): least-squares chassis twist of the eight wheel measurements,
        integrated pose, covariance from the fit's residual.
    handle_wrench (geometry_msgs/WrenchStamped, out): the optional ground-truth handle sensor.
    estop (std_msgs/Bool, out, latched): the e-stop latch.
    robot_fault (diagnostic_msgs/DiagnosticStatus, out, latched): ERROR with the reason while a
        steering or drive fault bit is set or ROBOT_STATUS says fault / estop, OK otherwise;
        published on change, before the sample that shows it.
    /diagnostics (diagnostic_msgs/DiagnosticArray, out): bus, robot, commands.
    icr_command (geometry_msgs/PointStamped, in): see README "ICR command topic".
Services: ~/estop (std_srvs/Trigger) latches an e-stop of our own; ~/reset_estop releases it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import dataclasses
import threading
import time

from azimut_force_guide.bridge.bus import BusLink, open_bus
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.bridge.logic import (
    BridgeConfig,
    BridgeLogic,
    EstopUpdate,
    FaultUpdate,
    JointSample,
    OdometryUpdate,
    WrenchUpdate,
)
from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.nodes.ros_common import (
    CONTROL_QOS,
    declare_validated,
    LATCHED_QOS,
    run_node,
    SAMPLE_QOS,
    stamp_ns_from_msg,
    time_msg,
)
from azimut_force_guide.parameters import BRIDGE_PARAMETERS, CAN_BRIDGE_NODE_NAME
from azimut_force_guide.protocol.codec import AzimutCodec
import can
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

__all__ = ['CanBridgeNode', 'main']

_RECV_TIMEOUT_S = 0.05
_JOIN_TIMEOUT_S = 30.0


def _geometry(values: dict) -> RobotGeometry:
    return RobotGeometry(
        values['wheel_x_m'], values['wheel_y_m'], values['wheel_contact_offset_m']
    )


class CanBridgeNode(LifecycleNode):
    """
    Bridge between the AZIMUT-3 CAN protocol and ROS topics, as a managed (lifecycle) node.

    ``configure`` opens the bus and starts reading it; ``activate`` starts forwarding commands
    and publishing samples; ``deactivate`` sends a stop and forwards nothing (stop commands
    keep going out at the command rate); ``cleanup`` and ``shutdown`` send a last stop and
    close the bus. With ``autostart`` (the default) the node configures and activates itself.

    The bus is injected: pass ``bus_factory`` (any callable returning a python-can bus; called
    again to reopen after a failure) or leave it None to open the bus from the parameters. So
    are the clocks: ``clock`` (steady seconds) times commands, timeouts and our own e-stop
    frames, ``bus_clock`` reads the clock of the received frames' timestamps (wall time, as
    SocketCAN's kernel stamps); neither is ROS time, so ``use_sim_time`` cannot stop them.
    """

    def __init__(
        self,
        bus_factory: Callable[[], can.BusABC] | None = None,
        node_name: str = CAN_BRIDGE_NODE_NAME,
        clock: Callable[[], float] = time.monotonic,
        bus_clock: Callable[[], float] = time.time,
        **node_kwargs,
    ) -> None:
        """Declare parameters, build the logic; configure and activate if autostart."""
        super().__init__(node_name, **node_kwargs)
        self._now_s = clock
        self._bus_now_s = bus_clock
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._values = declare_validated(self, BRIDGE_PARAMETERS, self._cross_check)
        self.add_post_set_parameters_callback(self._apply_parameters)
        values = self._values
        codec = AzimutCodec(values['dbc_file'] or None)
        self._config = BridgeConfig(
            command_timeout_s=values['command_timeout_s'],
            command_period_s=1.0 / values['command_rate_hz'],
            rate_hz=values['rate_hz'],
            wheel_radius_m=values['wheel_radius_m'],
            counts_per_revolution=values['encoder_counts_per_rev'],
            node_id=values['node_id'],
            estop_quiet_s=values['estop_release_s'],
            geometry=_geometry(values),
        )
        self._logic = BridgeLogic(codec, self._config)
        self._lock = threading.Lock()
        self._joint_names = list(values['steer_joint_names']) + list(values['wheel_joint_names'])
        self._rates = _RateMeter()

        # Samples while active only; the safety state and /diagnostics in every state.
        self._joint_pub = self.create_lifecycle_publisher(JointState, 'joint_states', SAMPLE_QOS)
        self._odom_pub = self.create_lifecycle_publisher(Odometry, 'odom', 10)
        self._wrench_pub = self.create_lifecycle_publisher(WrenchStamped, 'handle_wrench', 10)
        self._estop_pub = self.create_publisher(Bool, 'estop', LATCHED_QOS)
        self._fault_pub = self.create_publisher(DiagnosticStatus, 'robot_fault', LATCHED_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(PointStamped, 'icr_command', self._on_command, CONTROL_QOS)
        self.create_service(Trigger, '~/estop', self._on_estop_request)
        self.create_service(Trigger, '~/reset_estop', self._on_reset_estop)
        self.create_timer(self._config.command_period_s, self._on_tick, clock=self._steady)
        self._diag_timer = self.create_timer(
            values['diagnostics_period_s'], self._on_diagnostics, clock=self._steady
        )
        self._estop_pub.publish(Bool(data=False))
        self._fault_pub.publish(_fault_status(self.get_name(), ''))

        if bus_factory is None:

            def bus_factory():
                return open_bus(
                    values['can_bus_type'],
                    values['can_interface'],
                    codec.frame_ids,
                    values['receive_buffer_bytes'],
                    logger=self.get_logger(),
                )

        self._bus_factory = bus_factory
        self._link: BusLink | None = None
        self._reader: threading.Thread | None = None
        self._running = False
        self._forwarding = False
        self._closed = True  # no bus: nothing may be sent
        self._send_lock = threading.Lock()
        self._rx_failure = ''
        self.lifecycle_state = 'unconfigured'
        if values['autostart']:
            self.trigger_configure()
            self.trigger_activate()

    # ---------------------------------------------------------------- lifecycle
    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Open the bus (retried with back-off while it cannot) and start reading it."""
        values = self._values
        watch = values['can_interface'] if values['can_bus_type'] == 'socketcan' else ''
        self._link = BusLink(
            self._bus_factory, watch, self._on_link_state, logger=self.get_logger()
        )
        with self._send_lock:
            self._closed = False
        self._running = True
        self._reader = threading.Thread(target=self._receive_loop, name='can_rx', daemon=True)
        self._reader.start()
        self.lifecycle_state = 'inactive'
        self.get_logger().info('configured: reading the bus, stop commands until activated')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        """Forward commands and publish samples."""
        self._forwarding = True
        self.lifecycle_state = 'active'
        self.get_logger().info('active: forwarding commands')
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        """Stop forwarding: a stop now, then the command timeout's stops at the command rate."""
        self._forwarding = False
        self._send_stop()
        self.lifecycle_state = 'inactive'
        self.get_logger().info('inactive: stop commands, nothing forwarded')
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        """Send a last stop and close the bus."""
        self._close_bus()
        self.lifecycle_state = 'unconfigured'
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        """Send a last stop and close the bus (from any state)."""
        self._forwarding = False
        self._close_bus()
        self.lifecycle_state = 'finalized'
        return TransitionCallbackReturn.SUCCESS

    # ---------------------------------------------------------------- parameters
    def _cross_check(self, merged: dict) -> None:
        _geometry(merged)

    def _apply_parameters(self, parameters) -> None:
        for parameter in parameters:
            self._values[parameter.name] = parameter.value
        with self._lock:
            self._config = dataclasses.replace(
                self._config,
                command_timeout_s=self._values['command_timeout_s'],
                estop_quiet_s=self._values['estop_release_s'],
            )
            self._logic.config = self._config
        if any(p.name == 'diagnostics_period_s' for p in parameters):
            self._diag_timer.cancel()
            self.destroy_timer(self._diag_timer)
            self._diag_timer = self.create_timer(
                self._values['diagnostics_period_s'], self._on_diagnostics, clock=self._steady
            )

    # ---------------------------------------------------------------- receive
    def _receive_loop(self) -> None:
        try:
            while self._running:
                message = self._link.recv(_RECV_TIMEOUT_S)
                if message is None:
                    continue
                self._rates.count('rx')
                with self._lock:
                    events = self._logic.on_frame(message, self._now_s())
                # close() stops the loop before the node and its context go away: nothing is
                # published from here once it has been called.
                for event in events:
                    if self._running:
                        self._publish(event)
        except Exception as error:
            # Not swallowed: said loudly, shown in /diagnostics, and the watchdog keeps
            # sending stops (commands need fresh samples, and none come any more).
            self._rx_failure = f'receive thread died: {error!r}'
            self.get_logger().fatal(self._rx_failure)

    def _publish(self, event) -> None:
        if isinstance(event, JointSample):
            self._joint_pub.publish(self._joint_state(event))
        elif isinstance(event, OdometryUpdate):
            self._odom_pub.publish(self._odometry(event))
        elif isinstance(event, WrenchUpdate):
            self._wrench_pub.publish(self._wrench(event))
        elif isinstance(event, FaultUpdate):
            self._fault_pub.publish(_fault_status(self.get_name(), event.reason))
            if event.reason:
                self.get_logger().error(f'robot fault: {event.reason}: stop commands')
            else:
                self.get_logger().info('robot fault cleared')
        elif isinstance(event, EstopUpdate):
            self._estop_pub.publish(Bool(data=event.latched))
            self.get_logger().error(
                f'E-STOP latched by node {event.source_node_id} (reason {event.reason}): '
                'stop commands until ~/reset_estop'
            )

    def _joint_state(self, sample: JointSample) -> JointState:
        message = JointState()
        message.header.stamp = time_msg(sample.stamp_ns)
        message.header.frame_id = self._values['base_frame_id']
        message.name = self._joint_names
        steer = sample.steer
        message.position = [s.steer_angle_rad for s in steer] + sample.wheel_position_rad.tolist()
        message.velocity = [
            s.steer_rate_rad_s for s in steer
        ] + sample.wheel_velocity_rad_s.tolist()
        message.effort = [s.torque_nm for s in steer] + [0.0] * len(steer)
        return message

    def _odometry(self, update: OdometryUpdate) -> Odometry:
        message = Odometry()
        message.header.stamp = time_msg(round(update.stamp_s * 1e9))
        message.header.frame_id = self._values['odom_frame_id']
        message.child_frame_id = self._values['base_frame_id']
        pose = update.pose
        message.pose.pose.position.x = pose.x_m
        message.pose.pose.position.y = pose.y_m
        message.pose.pose.orientation.z = float(np.sin(pose.yaw_rad / 2.0))
        message.pose.pose.orientation.w = float(np.cos(pose.yaw_rad / 2.0))
        # Dead reckoning: the pose's uncertainty grows without bound; planar only.
        pose_cov = np.diag([1e-2, 1e-2, 1e6, 1e6, 1e6, 1e-2])
        message.pose.covariance = pose_cov.flatten().tolist()
        v_x, v_y, w = update.fit.twist
        message.twist.twist.linear.x = float(v_x)
        message.twist.twist.linear.y = float(v_y)
        message.twist.twist.angular.z = float(w)
        twist_cov = np.diag([0.0, 0.0, 1e6, 1e6, 1e6, 0.0])
        index = [0, 1, 5]
        twist_cov[np.ix_(index, index)] = update.fit.covariance
        message.twist.covariance = twist_cov.flatten().tolist()
        return message

    def _wrench(self, update: WrenchUpdate) -> WrenchStamped:
        message = WrenchStamped()
        message.header.stamp = time_msg(round(update.stamp_s * 1e9))
        message.header.frame_id = self._values['base_frame_id']
        message.wrench.force.x = update.wrench.force_x_n
        message.wrench.force.y = update.wrench.force_y_n
        message.wrench.torque.z = update.wrench.torque_z_nm
        return message

    def _on_link_state(self, state: BusState, why: str) -> None:
        with self._lock:
            self._logic.on_link_state(state)
        if state is BusState.DOWN:
            self.get_logger().error(f'CAN link down: {why}; retrying with back-off')
        else:
            self.get_logger().info(f'CAN link up on {self._values["can_interface"]}')

    # ---------------------------------------------------------------- send
    def _send(self, frames: Sequence[tuple[int, bytes]]) -> None:
        # One lock around "closed?" and the send: after close()'s final stop nothing else goes
        # out, even from a callback that decided before close() was called.
        with self._send_lock:
            if self._closed:
                return
            self._send_unlocked(frames)

    def _send_unlocked(self, frames: Sequence[tuple[int, bytes]]) -> None:
        for frame_id, data in frames:
            message = can.Message(arbitration_id=frame_id, data=data, is_extended_id=False)
            if self._link.send(message):
                self._rates.count('tx')
                with self._lock:
                    self._logic.note_sent()
            else:
                with self._lock:
                    self._logic.counts['tx_failed'] += 1

    def _on_command(self, message: PointStamped) -> None:
        if not self._forwarding:
            return  # inactive: the command timeout's stops go out instead
        with self._lock:
            decision = self._logic.on_command(
                message.point.x,
                message.point.z,
                message.point.y,
                stamp_ns_from_msg(message.header.stamp),
                self._now_s(),
            )
        if not decision.forwarded:
            self.get_logger().warning(
                f'command replaced by a stop: {decision.reason}', throttle_duration_sec=1.0
            )
        self._send([decision.frame])

    def _on_tick(self) -> None:
        if self._closed:
            return
        with self._lock:
            was_timed_out = self._logic.command_timed_out
            frames = self._logic.tick(self._now_s())
            timed_out = self._logic.command_timed_out
        if timed_out and not was_timed_out:
            self.get_logger().warning(
                f'no command for {self._config.command_timeout_s} s: sending stop commands'
            )
        self._send(frames)

    def _on_estop_request(self, request, response):
        with self._lock:
            frame = self._logic.trigger_estop(self._now_s())
        self._send([frame])
        self._estop_pub.publish(Bool(data=True))
        response.success, response.message = True, 'e-stop latched'
        return response

    def _on_reset_estop(self, request, response):
        with self._lock:
            done, text, frames = self._logic.reset_estop(self._now_s(), self._bus_now_s())
        self._send(frames)
        if done:
            self._estop_pub.publish(Bool(data=False))
        response.success, response.message = done, text
        return response

    # ---------------------------------------------------------------- diagnostics
    def _on_diagnostics(self) -> None:
        with self._lock:
            counts = self._logic.summary_counts()
            causes = dict(self._logic.error_causes)
            bus_state = self._logic.bus_state
            status = self._logic.robot_status
            latched = self._logic.estop_latched
            timed_out = self._logic.command_timed_out
        rates = self._rates.rates()
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        if self._rx_failure:
            bus_state = BusState.DOWN
        array.status = [
            _bus_status(
                self.get_name(), self._values, bus_state, self._link, counts, causes, rates
            ),
            _robot_status(self.get_name(), status, latched),
            _command_status(self.get_name(), counts, timed_out, latched),
        ]
        self._diag_pub.publish(array)

    @property
    def bus_up(self) -> bool:
        """Whether the bus is open."""
        return self._link is not None and self._link.up

    @property
    def bus_opened_count(self) -> int:
        """How many times the bus was opened (1 + reopenings after failures)."""
        return self._link.reopen_count if self._link is not None else 0

    @property
    def logic(self) -> BridgeLogic:
        """Bridge state (for tests and diagnostics; hold no reference across calls)."""
        return self._logic

    def close(self) -> None:
        """Shut the node down: a last stop command, the reader stopped, the bus closed."""
        if self.lifecycle_state != 'finalized':
            self.trigger_shutdown()

    def _send_stop(self) -> None:
        with self._lock:
            frame = self._logic.stop_frame(self._now_s())
        self._send([frame])

    def _close_bus(self) -> None:
        with self._send_lock:
            if self._closed:
                return
            with self._lock:
                frame = self._logic.stop_frame(self._now_s())
            self._send_unlocked([frame])
            self._closed = True
        self._running = False
        # The loop ends within one receive timeout; an emulated or loaded machine may take
        # far longer than that, and the context must outlive the thread.
        self._reader.join(timeout=_JOIN_TIMEOUT_S)
        if self._reader.is_alive():
            self.get_logger().error('the receive thread did not stop')
        self._link.close()


class _RateMeter:
    """Frame counts per second between two diagnostics reports."""

    def __init__(self) -> None:
        self._counts = {'rx': 0, 'tx': 0}
        self._since = time.monotonic()

    def count(self, kind: str) -> None:
        self._counts[kind] += 1

    def rates(self) -> dict[str, float]:
        now = time.monotonic()
        span = max(now - self._since, 1e-6)
        rates = {k: v / span for k, v in self._counts.items()}
        self._counts = dict.fromkeys(self._counts, 0)
        self._since = now
        return rates


def _fault_status(name: str, reason: str) -> DiagnosticStatus:
    level = DiagnosticStatus.ERROR if reason else DiagnosticStatus.OK
    return DiagnosticStatus(level=level, name=f'{name}: robot fault', message=reason or 'ok')


def _key_values(items: dict) -> list[KeyValue]:
    return [KeyValue(key=str(k), value=str(v)) for k, v in sorted(items.items())]


def _bus_status(name, values, state, link, counts, causes, rates) -> DiagnosticStatus:
    level = {
        BusState.ACTIVE: DiagnosticStatus.OK,
        BusState.WARNING: DiagnosticStatus.WARN,
        BusState.PASSIVE: DiagnosticStatus.WARN,
    }.get(state, DiagnosticStatus.ERROR)
    problems = {k: v for k, v in counts.items() if k.startswith(('malformed_', 'assembly_'))}
    if level == DiagnosticStatus.OK and (problems or counts.get('error_frames')):
        level = DiagnosticStatus.WARN
    if link is None:
        return DiagnosticStatus(
            level=DiagnosticStatus.STALE,
            name=f'{name}: CAN bus',
            message='bus closed: the node is not configured',
            hardware_id=values['can_interface'],
        )
    message = f'bus {state.value}'
    if not link.up:
        message += f' ({link.last_error})'
    items = {
        'interface': values['can_interface'],
        'bus_type': values['can_bus_type'],
        'state': state.value,
        'rx_frames_per_s': f'{rates["rx"]:.1f}',
        'tx_frames_per_s': f'{rates["tx"]:.1f}',
        'rx_frames': counts.get('rx_frames', 0),
        'tx_frames': counts.get('tx_frames', 0),
        'tx_failed': counts.get('tx_failed', 0),
        'error_frames': counts.get('error_frames', 0),
        'reopened': max(link.reopen_count - 1, 0),
        'receive_buffer_bytes': link.receive_buffer_bytes,
        'receive_buffer_requested_bytes': values['receive_buffer_bytes'],
    }
    buffer, asked = link.receive_buffer_bytes, values['receive_buffer_bytes']
    if buffer is not None and buffer < asked:
        level = max(level, DiagnosticStatus.WARN)
        message += f' (receive buffer {buffer} bytes, below the {asked} asked for)'
    items.update({f'error_{k}': v for k, v in causes.items()})
    items.update(problems)
    return DiagnosticStatus(
        level=level,
        name=f'{name}: CAN bus',
        message=message,
        hardware_id=values['can_interface'],
        values=_key_values(items),
    )


def _robot_status(name, status, latched) -> DiagnosticStatus:
    if status is None:
        return DiagnosticStatus(
            level=DiagnosticStatus.STALE, name=f'{name}: robot', message='no ROBOT_STATUS yet'
        )
    states = {0: 'idle', 1: 'running', 2: 'fault', 3: 'estop'}
    faults = {
        0: 'none',
        1: 'command timeout',
        2: 'steering fault',
        3: 'drive fault',
        4: 'bus error',
    }
    level = DiagnosticStatus.OK
    if status.state in (2, 3) or latched:
        level = DiagnosticStatus.ERROR
    message = f'{states.get(status.state, status.state)}, fault {faults.get(status.fault_code)}'
    items = {
        'mode': status.mode,
        'state': states.get(status.state, status.state),
        'fault_code': status.fault_code,
        'battery_voltage_v': f'{status.battery_voltage_v:.2f}',
        'estop_latched': latched,
    }
    return DiagnosticStatus(
        level=level, name=f'{name}: robot', message=message, values=_key_values(items)
    )


def _command_status(name, counts, timed_out, latched) -> DiagnosticStatus:
    stops = {k: v for k, v in counts.items() if k.startswith('stops_')}
    level = DiagnosticStatus.WARN if (timed_out or latched) else DiagnosticStatus.OK
    if counts.get('foreign_icr_commands'):
        level = DiagnosticStatus.ERROR
    if latched:
        message = 'e-stop latched: stop commands'
    elif timed_out:
        message = 'no commands: stop commands'
    else:
        message = 'forwarding commands'
    items = {
        'commands_forwarded': counts.get('commands_forwarded', 0),
        'command_timeouts': counts.get('command_timeouts', 0),
        'foreign_icr_commands': counts.get('foreign_icr_commands', 0),
    }
    items.update(stops)
    return DiagnosticStatus(
        level=level, name=f'{name}: commands', message=message, values=_key_values(items)
    )


def main(args: Sequence[str] | None = None) -> int:
    """`ros2 run azimut_force_guide can_bridge` / `python3 -m azimut_force_guide bridge`."""
    return run_node(CanBridgeNode, args)
