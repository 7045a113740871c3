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
What the CAN bridge decides, free of ROS and of python-can.

Frames in (anything with python-can Message's attributes), events and frames to send out. The
node wires this to topics and to the bus; tests drive it directly with recorded frames.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field
import math

from azimut_force_guide.bridge.error_frames import BusState, decode_error_frame
from azimut_force_guide.core.geometry import NUM_WHEELS, RobotGeometry
from azimut_force_guide.core.odometry import fit_chassis_twist, integrate_pose, Pose2D, TwistFit
from azimut_force_guide.errors import CodecError
from azimut_force_guide.protocol.assembly import COUNTER_MODULO, Sample, SampleAssembler, WheelSet
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError
from azimut_force_guide.protocol.messages import (
    Estop,
    EstopReason,
    HandleWrench,
    IcrCommand,
    RobotState,
    RobotStatus,
    SteerState,
    WheelState,
)
import numpy as np

__all__ = [
    'BridgeConfig',
    'BridgeLogic',
    'CommandDecision',
    'EstopUpdate',
    'FaultUpdate',
    'JointSample',
    'OdometryUpdate',
    'WrenchUpdate',
    'stamp_ns',
]

_INT32_SPAN = 2**32
# Samples remembered to trace a command back to its sample counter by its stamp.
_TRACE_DEPTH = 64
# Longest run of lost samples the odometry bridges (the twist is assumed constant over it).
_MAX_ODOMETRY_GAP_SAMPLES = 5


@dataclass(frozen=True)
class BridgeConfig:
    """
    Bridge settings (from ROS parameters).

    Attributes:
        command_timeout_s: No command for this long -> stop commands (enable = 0).
        command_period_s: The bus gets an ICR_COMMAND at least this often (the control cycle).
        rate_hz: The robot's sample rate (for the counter window and odometry gaps).
        wheel_radius_m: Wheel radius, to turn wheel speeds into joint velocities.
        counts_per_revolution: Encoder counts per wheel revolution.
        node_id: Our source id in ESTOP frames.
        estop_period_s: Our ESTOP frame repeats this often while we hold it latched.
        estop_quiet_s: A latched e-stop can be reset only after this long without a latched
            ESTOP frame from the bus.
        geometry: Wheel geometry (odometry).

    """

    command_timeout_s: float = 0.1
    command_period_s: float = 0.01
    rate_hz: float = 100.0
    wheel_radius_m: float = 0.0762
    counts_per_revolution: int = 60000
    node_id: int = 0x10
    estop_period_s: float = 0.1
    estop_quiet_s: float = 0.5
    geometry: RobotGeometry = field(default_factory=RobotGeometry)


@dataclass(frozen=True)
class JointSample:
    """
    A complete sample, ready for sensor_msgs/JointState.

    Attributes:
        stamp_ns: Receive time of the sample's last STEER_STATE frame, integer ns (exact: a
            command echoes it to be traced back to this sample).
        counter: The sample counter.
        steer: The four SteerState records.
        wheel_position_rad: Unwrapped wheel joint angles (latest complete wheel set).
        wheel_velocity_rad_s: Wheel joint rates (latest complete wheel set).
        wheels_counter: Counter of the wheel set used, None before the first.

    """

    stamp_ns: int
    counter: int
    steer: tuple[SteerState, ...]
    wheel_position_rad: np.ndarray
    wheel_velocity_rad_s: np.ndarray
    wheels_counter: int | None


@dataclass(frozen=True)
class OdometryUpdate:
    """Chassis twist fitted to one counter's steer and wheel states, and the integrated pose."""

    stamp_s: float
    fit: TwistFit
    pose: Pose2D


@dataclass(frozen=True)
class WrenchUpdate:
    """The ground-truth handle wrench."""

    stamp_s: float
    wrench: HandleWrench


@dataclass(frozen=True)
class EstopUpdate:
    """The e-stop latch changed (or was re-asserted by a frame)."""

    stamp_s: float
    latched: bool
    source_node_id: int | None
    reason: int | None


@dataclass(frozen=True)
class CommandDecision:
    """
    What the bridge sends for one command from the force-guide node.

    Attributes:
        frame: (arbitration id, data) to send.
        forwarded: True when the command went out as given; False when a stop replaced it.
        reason: Why it was replaced ('' when forwarded).

    """

    frame: tuple[int, bytes]
    forwarded: bool
    reason: str = ''


@dataclass(frozen=True)
class FaultUpdate:
    """The robot's fault condition changed: reason '' means no fault."""

    stamp_s: float
    reason: str


Event = JointSample | OdometryUpdate | WrenchUpdate | EstopUpdate | FaultUpdate


class BridgeLogic:
    """
    The bridge's state: sample assembly, odometry, command gating, e-stop latch, statistics.

    Not thread-safe: the node serialises calls with one lock.
    """

    def __init__(self, codec: AzimutCodec, config: BridgeConfig) -> None:
        """Start with nothing received, the e-stop released, commands stale."""
        self.codec = codec
        self.config = config
        self.counts: collections.Counter[str] = collections.Counter()
        self.assembler = SampleAssembler(stale_after_s=COUNTER_MODULO / 4 / config.rate_hz)
        self.bus_state = BusState.ACTIVE
        self.error_causes: collections.Counter[str] = collections.Counter()
        self.robot_status: RobotStatus | None = None
        self.robot_status_stamp_s: float | None = None
        self.estop_latched = False
        self.estop_source: int | None = None
        self.estop_reason: int | None = None
        self._estop_seen_s = -math.inf
        self._own_estop = False  # ours, apart from any other node's: it repeats until reset
        self._own_estop_sent_s = -math.inf
        self._own_estop_counter = 0
        self._last_command_s = -math.inf
        self._last_sent_s = -math.inf
        self._timed_out = True
        self._last_icr = (1.0, 0.0)
        self._last_counter = 0
        # stamp ns -> (sample counter, steady time the sample was read)
        self._trace: collections.OrderedDict[int, tuple[int, float]] = collections.OrderedDict()
        self._received_s = -math.inf
        self._named_ns = -1  # stamp of the last sample a command on the bus named
        self._latest_sample: Sample | None = None
        self._latest_wheel_set: WheelSet | None = None
        self._encoder_raw: np.ndarray | None = None
        self._wheel_position_rad = np.zeros(NUM_WHEELS)
        self._wheel_velocity_rad_s = np.zeros(NUM_WHEELS)
        self._odometry_counter: int | None = None
        self.pose = Pose2D()
        self.fault_reason = ''

    # ------------------------------------------------------------------ receive side
    def on_frame(self, message, now_s: float | None = None) -> list[Event]:
        """
        Take one received frame (a can.Message or alike); return what it completed.

        Nothing raises out of here for a bad frame: it is counted by reason.

        Args:
            message: The frame; its timestamp is the bus's receive time (stamps, odometry).
            now_s: The steady clock when the bridge read it (command staleness is judged on
                that clock); None for offline use, where the frame's own timestamp serves.

        """
        self.counts['rx_frames'] += 1
        stamp_s = float(message.timestamp)
        self._received_s = stamp_s if now_s is None else now_s
        if message.is_error_frame:
            return self._on_error_frame(message)
        try:
            record = self.codec.decode(
                message.arbitration_id,
                bytes(message.data),
                message.is_extended_id,
                message.is_remote_frame,
            )
        except DecodeError as error:
            self.counts[f'malformed_{error.reason}'] += 1
            return []
        if isinstance(record, (SteerState, WheelState)):
            return self._on_state(record, stamp_s)
        if isinstance(record, HandleWrench):
            return [WrenchUpdate(stamp_s, record)]
        if isinstance(record, RobotStatus):
            self.robot_status, self.robot_status_stamp_s = record, stamp_s
            return self._update_fault(stamp_s)
        if isinstance(record, Estop):
            return self._on_estop(record, stamp_s)
        # An ICR_COMMAND we did not send: another node commands the robot.
        self.counts['foreign_icr_commands'] += 1
        return []

    def _on_error_frame(self, message) -> list[Event]:
        self.counts['error_frames'] += 1
        info = decode_error_frame(message.arbitration_id, bytes(message.data))
        self.error_causes.update(info.causes)
        if info.state is not None:
            self.bus_state = info.state
        return []

    def _on_state(self, record: SteerState | WheelState, stamp_s: float) -> list[Event]:
        completed = self.assembler.add(record, stamp_s)
        if completed is None:
            return []
        if isinstance(completed, WheelSet):
            self._take_wheel_set(completed)
            events: list[Event] = self._update_fault(stamp_s)  # drive fault bits
            sample = self._latest_sample
            if sample is not None and sample.counter == completed.counter:
                events += self._odometry(sample, completed)
            return events
        if completed.wheels is not None:
            self._take_wheel_set(completed.wheels)
        # The fault goes out before the sample, so nobody acts on a faulted sample unwarned.
        events: list[Event] = self._update_fault(completed.stamp_s, completed)
        self._latest_sample = completed
        self._remember(completed)
        events.append(
            JointSample(
                stamp_ns(completed.stamp_s),
                completed.counter,
                completed.steer,
                self._wheel_position_rad.copy(),
                self._wheel_velocity_rad_s.copy(),
                self._latest_wheel_set.counter if self._latest_wheel_set else None,
            )
        )
        if completed.wheels is not None:
            events += self._odometry(completed, completed.wheels)
        return events

    def _update_fault(self, stamp_s: float, sample: Sample | None = None) -> list[Event]:
        sample = sample or self._latest_sample
        reasons = []
        if sample is not None:
            reasons += [f'steering fault on wheel {s.wheel}' for s in sample.steer if s.fault]
        if self._latest_wheel_set is not None:
            reasons += [
                f'drive fault on wheel {w.wheel}' for w in self._latest_wheel_set.wheels if w.fault
            ]
        status = self.robot_status
        if status is not None and status.state not in (RobotState.IDLE, RobotState.RUNNING):
            known = status.state in RobotState._value2member_map_
            state = RobotState(status.state).name.lower() if known else f'state {status.state}'
            reasons.append(f'robot reports {state} (fault code {status.fault_code})')
        reason = '; '.join(reasons)
        if reason == self.fault_reason:
            return []
        self.fault_reason = reason
        self.counts['robot_faults'] += bool(reason)
        return [FaultUpdate(stamp_s, reason)]

    def _remember(self, sample: Sample) -> None:
        self._trace[stamp_ns(sample.stamp_s)] = (sample.counter, self._received_s)
        while len(self._trace) > _TRACE_DEPTH:
            self._trace.popitem(last=False)

    def _take_wheel_set(self, wheel_set: WheelSet) -> None:
        if self._latest_wheel_set is wheel_set:
            return
        raw = np.array([w.encoder_counts for w in wheel_set.wheels], dtype=np.int64)
        if self._encoder_raw is not None:
            # int32 counters wrap: the shortest signed difference is the motion.
            delta = (raw - self._encoder_raw + _INT32_SPAN // 2) % _INT32_SPAN - _INT32_SPAN // 2
            self._wheel_position_rad += delta * (2.0 * math.pi / self.config.counts_per_revolution)
        self._encoder_raw = raw
        speeds = np.array([w.wheel_speed_m_s for w in wheel_set.wheels])
        self._wheel_velocity_rad_s = speeds / self.config.wheel_radius_m
        self._latest_wheel_set = wheel_set

    def _odometry(self, sample: Sample, wheel_set: WheelSet) -> list[Event]:
        if self._odometry_counter == sample.counter:
            return []
        fit = fit_chassis_twist(
            sample.steer_angle_rad,
            np.array([s.steer_rate_rad_s for s in sample.steer]),
            np.array([w.wheel_speed_m_s for w in wheel_set.wheels]),
            self.config.geometry,
        )
        stamp_s = max(sample.stamp_s, wheel_set.stamp_s)
        if self._odometry_counter is not None:
            # The robot samples on its own clock: the motion between two samples lasts their
            # counter difference over rate_hz, whatever the bus and the OS did to the receive
            # times (a stalled reader sees a burst). A gap of more than a few lost samples is a
            # silence, not motion that can be reconstructed: it is not integrated.
            periods = (sample.counter - self._odometry_counter) % COUNTER_MODULO
            if 0 < periods <= _MAX_ODOMETRY_GAP_SAMPLES:
                self.pose = integrate_pose(self.pose, fit.twist, periods / self.config.rate_hz)
        self._odometry_counter = sample.counter
        return [OdometryUpdate(stamp_s, fit, self.pose)]

    def _on_estop(self, record: Estop, stamp_s: float) -> list[Event]:
        self.counts['estop_frames'] += 1
        if not record.latched:
            return []
        self._estop_seen_s = stamp_s
        was_latched = self.estop_latched
        self.estop_latched = True
        self.estop_source, self.estop_reason = record.source_node_id, record.reason
        if was_latched:
            return []
        self.counts['estops'] += 1
        return [EstopUpdate(stamp_s, True, record.source_node_id, record.reason)]

    # ------------------------------------------------------------------ send side
    def on_command(
        self, icr_x: float, icr_z: float, velocity_ratio: float, sample_stamp_ns: int, now_s: float
    ) -> CommandDecision:
        """
        Turn one force-guide command into the frame to send (the command, or a stop).

        The command must be traceable to a sample by its stamp (that gives its sample_counter),
        that sample must have been read less than command_timeout_s ago on the steady clock
        (however late the command comes, it never answers an old state of the robot), it must
        not answer a sample older than one already answered, and its values must be within the
        DBC's ranges; the e-stop must be released. Otherwise a stop goes out instead, with the
        reason. velocity_ratio == 0 is sent with enable = 0 (same effect on the robot:
        propulsion stopped, steering held) so that the firmware's re-arm sequence (enable 0
        then 1) happens every time the robot is at rest.
        """
        self._last_command_s = now_s
        self._timed_out = False
        traced = self._trace.get(sample_stamp_ns)
        # A stop that replaces the answer to a sample names that sample, unless it is older
        # than one already named: the counters on the bus never go back.
        named = traced is not None and sample_stamp_ns >= self._named_ns
        answers = (traced[0], sample_stamp_ns) if named else None
        if self.estop_latched:
            return self._stop(now_s, 'estop', answers)
        if self.fault_reason:
            return self._stop(now_s, 'robot_fault', answers)
        if traced is None:
            return self._stop(now_s, 'untraceable_stamp')
        counter, received_s = traced
        if now_s - received_s > self.config.command_timeout_s:
            return self._stop(now_s, 'stale_sample', answers)
        if sample_stamp_ns < self._named_ns:
            return self._stop(now_s, 'out_of_order')
        values = (icr_x, icr_z, velocity_ratio)
        if not all(math.isfinite(v) for v in values):
            return self._stop(now_s, 'not_finite', answers)
        command = IcrCommand(icr_x, icr_z, velocity_ratio, 1, velocity_ratio != 0.0, counter)
        try:
            frame = self.codec.encode(command)
        except CodecError:
            return self._stop(now_s, 'out_of_range', answers)
        self._last_icr = (icr_x, icr_z)
        self._last_counter = counter
        self._named_ns = sample_stamp_ns
        self._last_sent_s = now_s
        self.counts['commands_forwarded'] += 1
        return CommandDecision(frame, True)

    def tick(self, now_s: float) -> list[tuple[int, bytes]]:
        """Give the frames the bus needs now (stops, our e-stop repeats): every command period."""
        frames = []
        stale = now_s - self._last_command_s > self.config.command_timeout_s
        if stale and not self._timed_out:
            self._timed_out = True
            self.counts['command_timeouts'] += 1
        if (stale or self.estop_latched) and now_s - self._last_sent_s >= (
            self.config.command_period_s * 0.999
        ):
            frames.append(self._stop(now_s, 'command_timeout' if stale else 'estop').frame)
        # 0.999: timer ticks land a hair early as often as late.
        repeat_due = now_s - self._own_estop_sent_s >= self.config.estop_period_s * 0.999
        if self._own_estop_latched() and repeat_due:
            frames.append(self._estop_frame(now_s, latched=True))
        return frames

    @property
    def command_timed_out(self) -> bool:
        """Whether no command has arrived for command_timeout_s."""
        return self._timed_out

    def stop_frame(self, now_s: float) -> tuple[int, bytes]:
        """Make a stop command (enable = 0, ratio 0, last ICR held, last counter repeated)."""
        return self._stop(now_s, 'requested').frame

    def _stop(
        self, now_s: float, reason: str, answers: tuple[int, int] | None = None
    ) -> CommandDecision:
        """
        Make a stop command (last ICR held) naming the sample it answers, else the last one.

        Args:
            now_s: Steady time.
            reason: Why (counted as stops_<reason>).
            answers: (counter, stamp ns) of the sample whose command it replaces, if any.

        """
        self.counts[f'stops_{reason}'] += 1
        if answers is not None:
            self._last_counter, self._named_ns = answers
        icr_x, icr_z = self._last_icr
        frame = self.codec.encode(IcrCommand(icr_x, icr_z, 0.0, 1, False, self._last_counter))
        self._last_sent_s = now_s
        return CommandDecision(frame, False, reason)

    # ------------------------------------------------------------------ e-stop
    def trigger_estop(self, now_s: float) -> tuple[int, bytes]:
        """Latch an e-stop of our own (software request); return the ESTOP frame to send."""
        self.estop_latched = True
        self._own_estop = True
        self.estop_source, self.estop_reason = self.config.node_id, EstopReason.SOFTWARE_REQUEST
        self.counts['estops'] += 1
        return self._estop_frame(now_s, latched=True)

    def reset_estop(self, now_s: float, bus_now_s: float) -> tuple[bool, str, list]:
        """
        Release the latch if nobody on the bus still asserts it.

        Args:
            now_s: Monotonic-ish time of the request (our own frames).
            bus_now_s: The same instant on the clock of received frame stamps.

        Returns:
            (done, message, frames to send).

        """
        if not self.estop_latched:
            return True, 'e-stop was not latched', []
        quiet_s = bus_now_s - self._estop_seen_s
        if quiet_s < self.config.estop_quiet_s:
            return (
                False,
                f'node {self.estop_source} still asserts the e-stop '
                f'(latched frame {quiet_s:.2f} s ago): release it there first',
                [],
            )
        frames = []
        if self._own_estop:
            frames.append(self._estop_frame(now_s, latched=False))
        self._own_estop = False
        self.estop_latched = False
        self.estop_source = self.estop_reason = None
        return True, 'e-stop released', frames

    def _own_estop_latched(self) -> bool:
        return self._own_estop and self.estop_latched

    def _estop_frame(self, now_s: float, latched: bool) -> tuple[int, bytes]:
        self._own_estop_sent_s = now_s
        self._own_estop_counter = (self._own_estop_counter + 1) % 256
        record = Estop(
            self.config.node_id,
            EstopReason.SOFTWARE_REQUEST,
            latched,
            self._own_estop_counter,
        )
        return self.codec.encode(record)

    def on_link_state(self, state: BusState) -> None:
        """Take the link going down or coming back: frames of before say nothing about after."""
        self.bus_state = state
        if state is BusState.DOWN:
            self.assembler.reset()
            self._latest_sample = None
            self._trace.clear()
            self._odometry_counter = None

    def note_sent(self, count: int = 1) -> None:
        """Count frames the bus accepted."""
        self.counts['tx_frames'] += count

    def summary_counts(self) -> dict[str, int]:
        """Every counter, assembly problems included (for diagnostics)."""
        merged = dict(self.counts)
        merged.update({f'assembly_{k}': v for k, v in self.assembler.problems.items()})
        return merged


def stamp_ns(stamp_s: float) -> int:
    """Convert a receive time to integer nanoseconds, the one form stamps are compared in."""
    return int(round(stamp_s * 1e9))
