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
    robot_fault (diagnostic_msgs/DiagnosticStatus, out, latched): ERROR with the reason while
        anything holds the robot (its fault bits or status, the bus, a second master, lost
        samples), OK otherwise; published on change, before the sample that shows it.
    /diagnostics (diagnostic_msgs/DiagnosticArray, out): bus, robot, commands.
    icr_command (geometry_msgs/PointStamped, in): only in the two-process layout (no in-process
        controller): see README "ICR command topic".
Services: ~/estop (std_srvs/Trigger) latches an e-stop of our own; ~/reset_estop releases it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import threading
import time
from typing import Protocol

from azimut_force_guide.bridge.bridge import (
    Bridge,
    EstopUpdate,
    FaultUpdate,
    JointSample,
    OdometryUpdate,
    WrenchUpdate,
)
from azimut_force_guide.bridge.bus import BusLink, open_bus
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.bridge.report import bridge_statuses, LinkInfo
from azimut_force_guide.node_config import BridgeNodeConfig
from azimut_force_guide.nodes import messages
from azimut_force_guide.nodes.ros_common import (
    CONTROL_QOS,
    declare_validated,
    LATCHED_QOS,
    Periodic,
    publish_when_heard,
    run_node,
    SAMPLE_QOS,
)
from azimut_force_guide.parameter_fields import build
from azimut_force_guide.parameters import BRIDGE_PARAMETERS, CAN_BRIDGE_NODE_NAME
from azimut_force_guide.protocol.codec import AzimutCodec
import can
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

__all__ = ['CanBridgeNode', 'SampleController', 'main']

_JOIN_TIMEOUT_S = 30.0
_REPLACED_LOG_PERIOD_S = 1.0  # a command replaced by a stop is said at most this often


class SampleController(Protocol):
    """
    The force guide as the bridge calls it in-process (bringup): no DDS in the control loop.

    The bridge calls it from its bus thread: every complete sample (the command it returns
    goes out at once, then ``observe`` publishes for observers), every command period (the
    guide's stale-input check), whenever something holds or releases the robot, and when the
    bus thread starts or stops ticking (``on_ticking``).
    """

    def on_sample(self, sample: JointSample) -> tuple[float, float, float]:
        """Return (X, Z, p) for a sample."""

    def observe(self) -> None:
        """Publish what the last sample produced (its command is out)."""

    def on_tick(self, now_s: float) -> None:
        """Check the clock (a stale input is a fault); publish /diagnostics when due."""

    def on_hold(self, source: str, reason: str) -> None:
        """Take a condition that holds the robot ('' releases it): 'robot' or 'estop'."""

    def on_ticking(self, ticking: bool) -> None:
        """Take whether the bus thread calls on_tick (True) or has stopped (False: tick alone)."""


def _config(values: dict) -> BridgeNodeConfig:
    return build(BridgeNodeConfig, values)


class _RateMeter:
    """Frame rates between two diagnostics reports, from the bridge's own frame counts."""

    def __init__(self, clock: Callable[[], float]) -> None:
        self._clock = clock
        self._last: dict[str, int] = {}
        self._since = clock()

    def rates(self, counts: dict[str, int]) -> dict[str, float]:
        now = self._clock()
        span = max(now - self._since, 1e-6)
        rates = {k: (v - self._last.get(k, 0)) / span for k, v in counts.items()}
        self._last = dict(counts)
        self._since = now
        return rates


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
    SocketCAN's kernel stamps): a frame's age when read, which puts it on the steady clock,
    where the fault holds and timeouts run. Neither is ROS time, so ``use_sim_time`` cannot
    stop them.
    With a ``controller`` (bringup) every sample goes to it in the bus thread and its answer
    straight to the bus; then nothing received from DDS commands the robot.
    """

    def __init__(
        self,
        bus_factory: Callable[[], can.BusABC] | None = None,
        node_name: str = CAN_BRIDGE_NODE_NAME,
        clock: Callable[[], float] = time.monotonic,
        bus_clock: Callable[[], float] = time.time,
        controller: SampleController | None = None,
        **node_kwargs,
    ) -> None:
        """Declare parameters, build the bridge; configure and activate if autostart."""
        super().__init__(node_name, **node_kwargs)
        self._now_s = clock
        self._bus_now_s = bus_clock
        self._controller = controller
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._config = config = _config(declare_validated(self, BRIDGE_PARAMETERS, _config))
        codec = AzimutCodec(config.link.dbc_file or None)
        self._bridge = Bridge(codec, config.bridge)
        self._period_s = 1.0 / config.bridge.command_rate_hz
        self._lock = threading.Lock()
        names = config.names
        self._joint_names = list(names.steer_joint_names) + list(names.wheel_joint_names)
        self._rates = _RateMeter(clock)
        # Samples while active only; the safety state and /diagnostics in every state.
        self._joint_pub = self.create_lifecycle_publisher(JointState, 'joint_states', SAMPLE_QOS)
        self._odom_pub = self.create_lifecycle_publisher(Odometry, 'odom', 10)
        self._wrench_pub = self.create_lifecycle_publisher(WrenchStamped, 'handle_wrench', 10)
        self._estop_pub = self.create_publisher(Bool, 'estop', LATCHED_QOS)
        self._fault_pub = self.create_publisher(DiagnosticStatus, 'robot_fault', LATCHED_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        if controller is None:
            self._command_subscription = self.create_subscription(
                PointStamped, 'icr_command', self._on_command, CONTROL_QOS
            )
        self.create_service(Trigger, '~/estop', self._on_estop_request)
        self.create_service(Trigger, '~/reset_estop', self._on_reset_estop)
        # /diagnostics from the bus thread's tick while it runs: an executor wake-up costs
        # 1.2-1.7 ms of CPU in Python (measured in the 1 kHz bench), during which the bus
        # thread can wait for the GIL. This timer serves while no bus thread runs.
        self._diagnostics_due = Periodic(names.diagnostics_period_s)
        self._replaced_due = Periodic(_REPLACED_LOG_PERIOD_S)
        self._diagnostics_timer = self.create_timer(
            names.diagnostics_period_s, self._on_diagnostics, clock=self._steady
        )
        self._estop_pub.publish(Bool(data=False))
        self._fault_pub.publish(self._fault_message(''))

        if bus_factory is None:

            def bus_factory():
                return open_bus(
                    config.link.can_bus_type,
                    config.link.can_interface,
                    codec.frame_ids,
                    config.link.receive_buffer_bytes,
                    logger=self.get_logger(),
                )

        self._bus_factory = bus_factory
        self._link: BusLink | None = None
        self._reader: threading.Thread | None = None
        self._running = False
        self._finalizing = False
        self._forwarding = False
        self._closed = True  # no bus: nothing may be sent
        self._send_lock = threading.Lock()
        self._tell_lock = threading.Lock()  # the guide, /estop, /robot_fault told in turn
        self._reader_failure = ''
        self.lifecycle_state = 'unconfigured'
        if config.autostart:
            self.trigger_configure()
            self.trigger_activate()

    # ---------------------------------------------------------------- lifecycle
    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Open the bus (retried with back-off while it cannot) and start reading it."""
        if self._reader is not None and self._reader.is_alive():
            # The last configuration's bus thread outlived its join (stuck in a driver): it
            # would wake into the new configuration and read and tick beside its thread.
            self.get_logger().error(
                'cannot configure: the bus thread of the last configuration is still running '
                '(stuck in the CAN driver); configure again once it has stopped'
            )
            return TransitionCallbackReturn.FAILURE
        config = self._config
        watch = config.link.can_interface if config.link.can_bus_type == 'socketcan' else ''
        self._link = BusLink(
            self._bus_factory,
            watch,
            self._on_link_state,
            logger=self.get_logger(),
            clock=self._now_s,
        )
        with self._send_lock:
            self._closed = False
        self._running = True
        self._diagnostics_timer.cancel()
        if self._controller is not None:
            self._controller.on_ticking(True)
        self._reader = threading.Thread(target=self._bus_loop, name='can_bus', daemon=True)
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
        self._decide_and_send(self._stop_forwarding)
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
        self._finalizing = True  # the process is ending: nobody takes the ticks over
        self._close_bus()
        self.lifecycle_state = 'finalized'
        return TransitionCallbackReturn.SUCCESS

    def close(self) -> None:
        """Shut the node down: a last stop command, the bus thread stopped, the bus closed."""
        if self.lifecycle_state != 'finalized':
            self.trigger_shutdown()

    # ---------------------------------------------------------------- the bus thread
    def _bus_loop(self) -> None:
        """Read frames, answer samples (in-process), tick every command period."""
        next_tick_s = self._now_s()
        try:
            while self._running:
                wait_s = min(max(next_tick_s - self._now_s(), 0.0), self._period_s)
                message = self._link.recv(wait_s)
                if message is not None:
                    self._on_frame(message)
                now_s = self._now_s()
                if now_s >= next_tick_s:
                    next_tick_s = max(next_tick_s + self._period_s, now_s - self._period_s)
                    self._on_tick(now_s)
        except Exception as error:
            # Not swallowed: said loudly, shown in /diagnostics. A last stop goes out (the
            # command before may have moved the robot); then nothing, and the firmware's
            # watchdog holds it.
            self._reader_failure = f'bus thread died: {error!r}'
            self.get_logger().fatal(self._reader_failure)
            try:
                self._decide_and_send(self._stop_forwarding)
            except Exception as late:  # noqa: BLE001 - the bus itself may be what broke
                self.get_logger().error(f'no last stop sent: {late!r}')
            try:
                self._diagnostics_to_executor()
            except Exception as late:  # noqa: BLE001 - a node torn down under a dying thread
                self.get_logger().error(f'/diagnostics not handed to the executor: {late!r}')
        finally:
            # In-process, the guide's stale check and /diagnostics rode on these ticks: after
            # a cleanup or a death its own timers take over (the samples stopped: a fault).
            if self._controller is not None and not self._finalizing:
                try:
                    self._controller.on_ticking(False)
                except Exception as late:  # noqa: BLE001 - as above
                    self.get_logger().error(f'ticks not handed to the guide: {late!r}')

    def _stop_forwarding(self) -> tuple[list, None]:
        # Under the bridge's lock (decide_and_send): nothing forwarded after this stop, not an
        # answer the guide was computing (a deactivate) nor one over DDS for a sample read
        # before the bus thread died (it would stand with no tick left to stop it).
        self._forwarding = False
        return [self._bridge.stop_frame(self._now_s())], None

    def _diagnostics_to_executor(self) -> None:
        self._diagnostics_timer.reset()
        executor = self.executor
        if executor is not None:
            executor.wake()  # its wait began without the timer

    def _on_frame(self, message: can.Message) -> None:
        # Both clocks at once, before the lock: a wait for it between the two reads would
        # count as the frame's age.
        now_s, bus_now_s = self._now_s(), self._bus_now_s()
        with self._lock:
            events = self._bridge.on_frame(message, now_s, bus_now_s)
        for event in events:
            if isinstance(event, JointSample):
                self._answer(event)
            elif isinstance(event, (FaultUpdate, EstopUpdate)):
                # A hold may have begun: its stop goes out now, not at the next tick.
                self._send_stops(now_s)
        # Observers after the command: nothing on the control path waits for DDS. close()
        # stops the loop before the node and its context go away.
        for event in events:
            if self._running:
                self._publish(event)

    def _answer(self, sample: JointSample) -> None:
        if self._controller is None or not self._forwarding:
            return
        icr_x, icr_z, ratio = self._controller.on_sample(sample)
        decision = self._decide_and_send(
            lambda: self._forwarded(icr_x, icr_z, ratio, sample.stamp_ns)
        )
        self._controller.observe()
        if decision is not None and not decision.forwarded:
            self._warn_replaced(decision.reason, self._now_s())

    def _forwarded(
        self, icr_x, icr_z, ratio, stamp_ns, commanders: int = 1
    ) -> tuple[list, object]:
        # Deactivated while the guide ran (or the command crossed DDS): its stop went out,
        # and nothing may follow it but stops.
        if not self._forwarding:
            return [], None
        # The clock at the decision, under the lock: after the guide (one that stalled, a
        # collection, swapping, answered late) and after any wait for the lock, so that
        # neither makes the sample look fresher nor a hold begin earlier than it is.
        now_s = self._now_s()
        decision = self._bridge.on_command(icr_x, icr_z, ratio, stamp_ns, now_s, commanders)
        return [decision.frame], decision

    def _decide_and_send(self, decide: Callable[[], tuple[list, object]]):
        """
        Decide under the bridge's lock and send what was decided before anything else goes.

        The send lock is held from the decision to the send: a moving command decided before
        a stop (a deactivate, an e-stop) cannot go out after it. Gives what decide gave
        beside its frames; once the bus is closed the decision stands (an e-stop latches) and
        nothing is sent.
        """
        with self._send_lock:
            with self._lock:
                frames, result = decide()
            if not self._closed:
                self._send_unlocked(frames)
        return result

    def _warn_replaced(self, reason: str, now_s: float) -> None:
        # At most once a second, gated here: rclpy's own throttle inspects the caller's stack
        # on every call (1.1 ms, measured), and a bridge behind its queue, answering every
        # sample with a stop, then fell further behind for good (the busy-PC bench at 1 kHz).
        if self._replaced_due.due(now_s):
            self.get_logger().warning(f'command replaced by a stop: {reason}')

    def _send_stops(self, now_s: float) -> None:
        with self._lock:
            stop = self._bridge.stop_due(now_s)
        if stop is not None:
            self._send([stop])

    def _on_tick(self, now_s: float) -> None:
        with self._lock:
            was_timed_out = self._bridge.gate.timed_out
            frames, events = self._bridge.tick(now_s)
            timed_out = self._bridge.gate.timed_out
        self._send(frames)
        if self._controller is not None:
            self._controller.on_tick(now_s)
        if timed_out and not was_timed_out:
            self.get_logger().warning(
                f'no command for {self._bridge.gate.command_timeout_s} s: sending stop commands'
            )
        for event in events:
            self._publish(event)
        if self._diagnostics_due.due(now_s):
            self._on_diagnostics()

    # ---------------------------------------------------------------- to ROS
    def _publish(self, event) -> None:
        config = self._config
        names = config.names
        if isinstance(event, JointSample):
            publish_when_heard(
                self._joint_pub,
                lambda: messages.joint_state(event, self._joint_names, names.base_frame_id),
            )
        elif isinstance(event, OdometryUpdate):
            publish_when_heard(
                self._odom_pub,
                lambda: messages.odometry(event, names.odom_frame_id, names.base_frame_id),
            )
        elif isinstance(event, WrenchUpdate):
            w = event.wrench
            publish_when_heard(
                self._wrench_pub,
                lambda: messages.wrench(
                    round(event.stamp_s * 1e9),
                    names.base_frame_id,
                    w.force_x_n,
                    w.force_y_n,
                    w.torque_z_nm,
                ),
            )
        elif isinstance(event, FaultUpdate):
            self._tell_fault()
            if event.reason:
                self.get_logger().error(f'robot held: {event.reason}: stop commands')
            else:
                self.get_logger().info('nothing holds the robot any more')
        elif isinstance(event, EstopUpdate):
            self._tell_estop()
            self.get_logger().error(
                f'E-STOP latched by node {event.state.source_node_id} (reason '
                f'{event.state.reason}): stop commands until ~/reset_estop'
            )

    def _hold(self, source: str, reason: str) -> None:
        if self._controller is not None:
            self._controller.on_hold(source, reason)

    def _fault_message(self, reason: str) -> DiagnosticStatus:
        level = DiagnosticStatus.ERROR if reason else DiagnosticStatus.OK
        return DiagnosticStatus(
            level=level, name=f'{self.get_name()}: robot fault', message=reason or 'ok'
        )

    def _on_link_state(self, state: BusState, why: str) -> None:
        with self._lock:
            events = self._bridge.on_link_state(state, self._now_s(), why)
        for event in events:
            self._publish(event)
        if state is BusState.DOWN:
            self.get_logger().error(f'CAN link down: {why}; retrying with back-off')
        else:
            self.get_logger().info(f'CAN link up on {self._config.link.can_interface}')

    # ---------------------------------------------------------------- send
    def _send(self, frames: Sequence[tuple[int, bytes]]) -> None:
        # One lock around "closed?" and the send: after close()'s final stop nothing else goes
        # out, even from a callback that decided before close() was called.
        with self._send_lock:
            if self._closed:
                return
            self._send_unlocked(frames)

    def _send_unlocked(self, frames: Sequence[tuple[int, bytes]]) -> None:
        for frame in frames:
            frame_id, data = frame
            message = can.Message(arbitration_id=frame_id, data=data, is_extended_id=False)
            # Noted before the send: on a bus that echoes, the bus thread may read the echo
            # before this thread returns from the send (a command sent from a callback).
            with self._lock:
                self._bridge.expect_echo(frame, self._now_s())
            accepted = self._link.send(message)
            with self._lock:
                self._bridge.note_sent(frame, accepted)

    def _close_bus(self) -> None:
        with self._send_lock:
            if self._closed:
                return
            with self._lock:
                frame = self._bridge.stop_frame(self._now_s())
            self._send_unlocked([frame])
            self._closed = True
        self._running = False
        # The loop ends within one command period; an emulated or loaded machine may take
        # far longer than that, and the context must outlive the thread.
        self._reader.join(timeout=_JOIN_TIMEOUT_S)
        if self._reader.is_alive():
            self.get_logger().error('the bus thread did not stop')
        self._link.close()
        self._diagnostics_to_executor()

    # ---------------------------------------------------------------- from ROS
    def _on_command(self, message: PointStamped) -> None:
        if not self._forwarding:
            return  # inactive: the command timeout's stops go out instead
        point, stamp_ns = message.point, messages.stamp_ns_from_msg(message.header.stamp)
        # Two publishers matched on icr_command are two commanders (a stray guide, a bag
        # played): keep-last 1 would forward whichever came last, a faulted guide's stop then
        # followed by the other's motion. The subscription's own count (remappings applied).
        commanders = self._command_subscription.get_publisher_count()
        decision = self._decide_and_send(
            lambda: self._forwarded(point.x, point.z, point.y, stamp_ns, commanders)
        )
        if decision is not None and not decision.forwarded:
            self._warn_replaced(decision.reason, self._now_s())

    def _on_estop_request(self, request, response):
        self._decide_and_send(lambda: ([self._bridge.trigger_estop(self._now_s())], None))
        self._send_stops(self._now_s())
        self._tell_estop()
        response.success, response.message = True, 'e-stop latched'
        return response

    def _on_reset_estop(self, request, response):
        def reset() -> tuple[list, tuple[bool, str]]:
            done, text, frames = self._bridge.reset_estop(self._now_s())
            return frames, (done, text)

        done, text = self._decide_and_send(reset)
        if done:
            self._tell_estop()
        response.success, response.message = done, text
        return response

    def _tell_estop(self) -> None:
        # The latch as it is now, not as an event said: a reset on the executor and an ESTOP
        # frame on the bus thread each tell it, one at a time, the last one the latest state.
        with self._tell_lock:
            with self._lock:
                latched = self._bridge.estop.state.latched
            self._hold('estop', 'e-stop latched' if latched else '')
            self._estop_pub.publish(Bool(data=latched))

    def _tell_fault(self) -> None:
        # As _tell_estop: the link's state may change on the thread of a send that failed.
        with self._tell_lock:
            with self._lock:
                reason = self._bridge.faults.reason
            self._hold('robot', reason)
            self._fault_pub.publish(self._fault_message(reason))

    def _on_diagnostics(self) -> None:
        config, link = self._config, self._link
        with self._lock:
            counts = self._bridge.counts
            rates = self._rates.rates({'rx': counts['rx_frames'], 'tx': counts['tx_frames']})
        info = LinkInfo(
            interface=config.link.can_interface,
            bus_type=config.link.can_bus_type,
            configured=link is not None and self.lifecycle_state in ('inactive', 'active'),
            up=link is not None and link.up,
            last_error=link.last_error if link is not None else '',
            opened=link.reopen_count if link is not None else 0,
            receive_buffer_bytes=link.receive_buffer_bytes if link is not None else None,
            receive_buffer_requested_bytes=config.link.receive_buffer_bytes,
            rx_frames_per_s=rates['rx'],
            tx_frames_per_s=rates['tx'],
            reader_failure=self._reader_failure,
        )
        with self._lock:
            statuses = bridge_statuses(self.get_name(), self._bridge, info, self._forwarding)
        self._diag_pub.publish(
            messages.diagnostic_array(self.get_clock().now().to_msg(), statuses)
        )

    # ---------------------------------------------------------------- for tests and bringup
    @property
    def bus_up(self) -> bool:
        """Whether the bus is open."""
        return self._link is not None and self._link.up

    @property
    def bus_opened_count(self) -> int:
        """How many times the bus was opened (1 + reopenings after failures)."""
        return self._link.reopen_count if self._link is not None else 0

    @property
    def bridge(self) -> Bridge:
        """ROS-free bridge state (for tests and diagnostics; hold no reference across calls)."""
        return self._bridge


def main(args: Sequence[str] | None = None) -> int:
    """Run `ros2 run azimut_force_guide can_bridge` / `python3 -m azimut_force_guide bridge`."""
    return run_node(CanBridgeNode, args)
