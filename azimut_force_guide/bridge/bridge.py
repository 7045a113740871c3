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
The CAN bridge, free of ROS and of python-can: frames in, events and frames out.

It routes each frame to the piece whose job it is (sample assembly, wheel odometry, the fault
conditions, the e-stop latch, the command gate) and says what came of it. The node wires it
to topics and to the bus; tests drive it directly with recorded frames and their own clock.
Not thread-safe: the node serialises calls with one lock.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field
import math

from azimut_force_guide.bridge.command_gate import CommandDecision, CommandGate
from azimut_force_guide.bridge.error_frames import BusState, decode_error_frame
from azimut_force_guide.bridge.estop import EstopLatch, EstopState
from azimut_force_guide.bridge.faults import RobotFaults, SampleLoss, WheelSpeedCheck
from azimut_force_guide.bridge.odometry import OdometryUpdate, WheelOdometry
from azimut_force_guide.core.geometry import RobotGeometry, WheelEncoders
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.errors import ConfigError
from azimut_force_guide.guide.supervisor import SafetyLimits
from azimut_force_guide.parameter_fields import check_fields, parameter, same_as
from azimut_force_guide.protocol.assembly import (
    COUNTER_MODULO,
    Sample,
    SampleAssembler,
    SteerReadings,
    WheelSet,
)
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError
from azimut_force_guide.protocol.messages import (
    Estop,
    HandleWrench,
    IcrCommand,
    RobotStatus,
    SteerState,
    WheelState,
)

__all__ = [
    'Bridge',
    'BridgeConfig',
    'EstopUpdate',
    'FIRMWARE_WATCHDOG_PERIODS',
    'FaultUpdate',
    'JointSample',
    'OdometryUpdate',
    'WrenchUpdate',
    'stamp_ns',
]


# The firmware's command watchdog (100 ms) in periods of its 100 Hz sample clock.
FIRMWARE_WATCHDOG_PERIODS = 10

# Our last ICR_COMMAND payloads, to recognise our own frames echoed back: a second of sends
# at the highest rate_hz (1 kHz), for the echoes of commands sent from the executor while the
# bus thread stalled. At 32, a stall of 0.3 s at 100 Hz evicted our own and held the robot 1 s.
# Each echo matches the oldest entries first: a deep list costs nothing per frame.
_ECHO_DEPTH = 1024
# Echoes come back in the order sent (one socket; sends serialised by the node's send lock):
# an echo matched drops the entries before it, whose echoes were lost. Entries older than
# this go too, where echoes stopped altogether: none may swallow another node's identical
# frame for long (a second bridge running the same guide on the group). Long beside any
# stall of the bus thread: read after a 1.2 s stall, our own echoes had been a second master's.
_ECHO_WINDOW_S = 10.0


@dataclass(frozen=True)
class BridgeConfig:
    """What the bridge needs to know (each field's declaration says what it is)."""

    command_timeout_s: float = parameter(
        0.05,
        'A command answers a sample taken less than this ago (its age when the bridge read it, '
        "from its first frame's receive stamp, and the time since); no command for this long -> "
        "stop commands. Under 10 sample periods (the firmware's 100 ms watchdog at 100 Hz), so "
        'that the bridge stops the robot first, s',
        0.005,
        1.0,
        read_only=True,
    )
    command_rate_hz: float = parameter(
        100.0,
        'Rate of the stop commands the bridge sends on its own (timeout, e-stop), Hz',
        1.0,
        1000.0,
        read_only=True,
    )
    rate_hz: float = same_as(PipelineParams, 'rate_hz')
    wheel_radius_m: float = same_as(WheelEncoders, 'wheel_radius_m')
    encoder_counts_per_rev: int = same_as(WheelEncoders, 'encoder_counts_per_rev')
    node_id: int = parameter(16, 'Our source id in ESTOP frames', 0, 255, read_only=True)
    estop_release_s: float = parameter(
        0.5,
        'A latched e-stop can be reset only when no latched ESTOP frame came for this long, s',
        0.05,
        60.0,
        read_only=True,
    )
    sample_loss_window: int = same_as(SafetyLimits, 'sample_loss_window')
    max_sample_loss_fraction: float = same_as(SafetyLimits, 'max_sample_loss_fraction')
    foreign_command_hold_s: float = parameter(
        1.0,
        'An ICR_COMMAND from another node (a second master), a second publisher of '
        'icr_command or a second moving answer to one sample (a second commander), or a frame '
        'of the robot that '
        'contradicts another of its wheel and sample or comes for a sample older than the '
        'newest (a second sender), holds the robot this long, s',
        0.1,
        60.0,
        read_only=True,
    )
    wheel_speed_tolerance_m_s: float = parameter(
        0.05,
        "A wheel whose reported speed differs from its encoder's advance by more than this, "
        'on the mean of wheel_speed_window_samples wheel sets, holds the robot (a speed sensor '
        'fault), m/s',
        0.005,
        2.0,
        read_only=True,
    )
    wheel_speed_window_samples: int = parameter(
        10,
        'Wheel sets (one a period; fewer when frames are lost) over which a wheel speed is '
        'compared with its encoder',
        1,
        1000,
        read_only=True,
    )
    robot_status_timeout_s: float = parameter(
        0.35,
        'No ROBOT_STATUS frame (10 Hz) for this long (from the first sample while none has '
        'come) holds the robot: its fault and e-stop states are unknown, s',
        0.15,
        60.0,
        read_only=True,
    )
    geometry: RobotGeometry = field(default_factory=RobotGeometry)
    # Not a parameter: whether the bus gives our frames back (the node knows it from its bus
    # type). Where it cannot, every ICR_COMMAND or ESTOP received is another node's, a replay
    # of ours included.
    own_frames_echoed: bool = True

    def __post_init__(self) -> None:
        """Check each value against its declaration; refuse a timeout the watchdog beats."""
        check_fields(self)
        # The firmware brakes and faults after 100 ms without ICR_COMMAND, ten periods of its
        # 100 Hz sample clock; the bridge's own stops must come first. Counted in periods, so
        # that slow motion (a test's rate_hz / 8) scales it with the robot.
        periods = self.command_timeout_s * self.rate_hz
        if periods >= FIRMWARE_WATCHDOG_PERIODS:
            raise ConfigError(
                'command_timeout_s',
                f'{self.command_timeout_s} s is {periods:g} sample periods at {self.rate_hz:g}'
                f' Hz: it must be under {FIRMWARE_WATCHDOG_PERIODS} (the firmware watchdog, '
                f'{FIRMWARE_WATCHDOG_PERIODS / self.rate_hz:g} s), or the robot faults first',
            )


@dataclass(frozen=True)
class JointSample(SteerReadings):
    """
    A complete sample, ready for the force guide and for sensor_msgs/JointState.

    Attributes:
        stamp_ns: Receive time of the sample's last STEER_STATE frame, integer ns (exact: a
            command echoes it to be traced back to this sample).
        counter: The sample counter.
        steer: The four SteerState records.
        wheel_position_rad: Unwrapped wheel joint angles (latest complete wheel set).
        wheel_velocity_rad_s: Wheel joint rates (latest complete wheel set).
        wheel_speed_m_s: Wheel speeds along u_i of the same wheel set.
        read_s: Steady time when the bridge read the frame that completed it.

    """

    stamp_ns: int
    counter: int
    steer: tuple[SteerState, ...]
    wheel_position_rad: tuple[float, ...]
    wheel_velocity_rad_s: tuple[float, ...]
    wheel_speed_m_s: tuple[float, ...]
    read_s: float


@dataclass(frozen=True)
class WrenchUpdate:
    """The ground-truth handle wrench."""

    stamp_s: float
    wrench: HandleWrench


@dataclass(frozen=True)
class EstopUpdate:
    """The e-stop latch changed (stamp_s: when, on the bridge's steady clock)."""

    stamp_s: float
    state: EstopState


@dataclass(frozen=True)
class FaultUpdate:
    """What holds the robot changed (stamp_s: when, steady clock); '' means nothing does."""

    stamp_s: float
    reason: str


Event = JointSample | OdometryUpdate | WrenchUpdate | EstopUpdate | FaultUpdate


def stamp_ns(stamp_s: float) -> int:
    """Convert a receive time to integer nanoseconds, the one form stamps are compared in."""
    return int(round(stamp_s * 1e9))


class Bridge:
    """
    The bridge's pieces, wired: assembly, odometry, faults, e-stop, command gate.

    A bridge is offline (frames without ``now_s``: their stamps are its clock) or live (every
    frame with ``now_s``, every call on the steady clock), never both: what holds the robot
    is judged at the latest time it was given, and a wall-clock stamp among steady times
    would end every hold at once.

    Args:
        codec: The protocol's codec (the DBC).
        config: Settings.

    """

    def __init__(self, codec: AzimutCodec, config: BridgeConfig) -> None:
        self.codec = codec
        self.config = config
        self.counts: collections.Counter[str] = collections.Counter()
        self.error_causes: collections.Counter[str] = collections.Counter()
        # The live bridge gives up an older incomplete sample once a newer one completes: it
        # never acts on data older than what it already used.
        self.assembler = SampleAssembler(stale_after_s=COUNTER_MODULO / 4 / config.rate_hz)
        self.odometry = WheelOdometry(
            config.geometry, config.rate_hz, config.wheel_radius_m, config.encoder_counts_per_rev
        )
        loss = SampleLoss(config.sample_loss_window, config.max_sample_loss_fraction)
        # Wheel data older than a command may be are as stale as the sample would be.
        wheel_timeout_samples = math.ceil(config.command_timeout_s * config.rate_hz - 1e-9)
        speeds = WheelSpeedCheck(
            config.rate_hz,
            config.wheel_radius_m,
            config.encoder_counts_per_rev,
            config.wheel_speed_tolerance_m_s,
            config.wheel_speed_window_samples,
            # Up to wheel_timeout_samples samples without a set pass: a gap of one more.
            max_gap_periods=wheel_timeout_samples + 1,
        )
        self.faults = RobotFaults(
            loss,
            config.foreign_command_hold_s,
            speeds,
            wheel_timeout_samples,
            config.robot_status_timeout_s,
        )
        self.estop = EstopLatch(config.node_id, config.estop_release_s)
        self.gate = CommandGate(
            codec.encode, config.command_timeout_s, 1.0 / config.command_rate_hz
        )
        self.bus_state = BusState.ACTIVE
        self._latest: Sample | None = None
        self._judged_s = -math.inf  # the faults' last judgement, steady clock: never undone
        self._conflicts = 0
        self._command_id = codec.frame_id(IcrCommand)
        self._estop_id = codec.frame_id(Estop)
        self._status_id = codec.frame_id(RobotStatus)
        # What we sent of the frames a bus may give back (each once): by id, (steady time of
        # the send, payload).
        self._sent: dict[int, collections.deque[tuple[float, bytes]]] = {
            frame_id: collections.deque(maxlen=_ECHO_DEPTH)
            for frame_id in (self._command_id, self._estop_id)
        }

    # ------------------------------------------------------------------ receive
    def on_frame(
        self, message, now_s: float | None = None, bus_now_s: float | None = None
    ) -> list[Event]:
        """
        Take one received frame (a can.Message or alike); return what it completed.

        Nothing raises out of here for a bad frame: it is counted by reason.

        Args:
            message: The frame; its timestamp is the bus's receive time (stamps, odometry).
            now_s: The steady clock when the bridge read it (command staleness, holds and
                timeouts are judged on that clock); None for offline use, where the frame's
                own timestamp serves.
            bus_now_s: The clock of the frames' stamps when the bridge read it: a sample's age
                then (frames waiting in the socket while the bridge was behind) counts against
                the command timeout too. None: judged from the read alone.

        """
        self.counts['rx_frames'] += 1
        stamp_s = float(message.timestamp)
        read_s = stamp_s if now_s is None else now_s
        # Holds, timeouts and the e-stop's quiet time run on the steady clock, not on the
        # frames' stamps: those are wall time, which steps (NTP at boot, a clock set by hand).
        # A step back of D had blinded the ROBOT_STATUS timeout and refused an e-stop reset
        # for D; a step forward had cut a second master's hold short. Holds and the quiet
        # time start at the read (never shorter for a frame that waited, nor for one whose
        # age a step inflated); a sign of life counts from the frame's stamp on the steady
        # clock, its read less its age (never longer).
        sent_s = read_s
        if now_s is not None and bus_now_s is not None:
            sent_s -= max(bus_now_s - stamp_s, 0.0)
        if message.is_error_frame:
            self.counts['error_frames'] += 1
            info = decode_error_frame(message.arbitration_id, bytes(message.data))
            self.error_causes.update(info.causes)
            if info.state is not None:
                self.bus_state = info.state
                self.faults.on_bus_state(info.state)
            return self._fault_events(read_s)
        data = bytes(message.data)
        try:
            record = self.codec.decode(
                message.arbitration_id, data, message.is_extended_id, message.is_remote_frame
            )
        except DecodeError as error:
            self.counts[f'malformed_{error.reason}'] += 1
            if error.reason in ('extended_id', 'unknown_id'):
                return []
            return self._on_unreadable(message.arbitration_id, data, read_s, sent_s)
        if isinstance(record, (SteerState, WheelState)):
            return self._on_state(record, data, stamp_s, read_s, bus_now_s, sent_s)
        if isinstance(record, HandleWrench):
            return [WrenchUpdate(stamp_s, record)]
        if isinstance(record, RobotStatus):
            self.faults.on_status(record, sent_s, read_s)
            return self._fault_events(read_s)
        if isinstance(record, Estop):
            if self._our_echo(message.arbitration_id, data, read_s):
                # Ours, echoed: taken as asserted by someone, our own repeats would keep the
                # latch from ever being reset on a bus that echoes.
                self.counts['echoed_estops'] += 1
                return []
            if self.estop.on_frame(record, read_s):
                self.counts['estops'] += 1
                return [EstopUpdate(read_s, self.estop.state)]
            return []
        if isinstance(record, IcrCommand):
            if self._our_echo(message.arbitration_id, data, read_s):
                self.counts['echoed_icr_commands'] += 1
                return []
            return self._foreign_command(read_s)
        return []

    def _our_echo(self, frame_id: int, data: bytes, read_s: float) -> bool:
        # Some buses (udp_multicast, adapters that echo) give a socket its own frames back,
        # each once: a second copy is another node's (a replay of ours).
        return self.config.own_frames_echoed and self._take_sent(frame_id, data, read_s)

    def _take_sent(self, frame_id: int, data: bytes, read_s: float | None = None) -> bool:
        # One of the payloads we sent (or are sending) on this id, taken off the list with
        # those before it and those past the window of read_s. None: only that one (a send
        # that failed: the ones before it may still be echoed).
        sent = self._sent.get(frame_id)
        if sent is None:
            return False
        if read_s is not None:
            while sent and sent[0][0] < read_s - _ECHO_WINDOW_S:
                sent.popleft()
        for index, (_, payload) in enumerate(sent):
            if payload == data:
                if read_s is None:
                    del sent[index]
                else:
                    for _ in range(index + 1):
                        sent.popleft()
                return True
        return False

    def _foreign_command(self, read_s: float) -> list[Event]:
        # An ICR_COMMAND we did not send: a second master.
        self.counts['foreign_icr_commands'] += 1
        self.faults.on_foreign_command(read_s)
        return self._fault_events(read_s)

    def _on_unreadable(
        self, frame_id: int, data: bytes, read_s: float, sent_s: float
    ) -> list[Event]:
        # A frame of ours the codec cannot read (a wrong length, a remote frame, a value out
        # of range): for the frames that hold the robot, taken the safe way, never dropped.
        if frame_id == self._estop_id:
            if self.estop.on_unreadable(data, read_s):
                self.counts['estops'] += 1
                return [EstopUpdate(read_s, self.estop.state)]
            return []
        if frame_id == self._status_id:
            self.faults.on_unreadable_status(sent_s)
            return self._fault_events(read_s)
        if frame_id == self._command_id:
            return self._foreign_command(read_s)  # we send only what the codec encoded
        return []

    def _on_state(
        self,
        record,
        data: bytes,
        stamp_s: float,
        read_s: float,
        bus_now_s: float | None,
        sent_s: float,
    ) -> list[Event]:
        completed = self.assembler.add(record, stamp_s, data)
        if completed is None:
            if self.assembler.conflicts != self._conflicts:
                # Two different frames for one wheel and sample: a second sender of the
                # robot's frames (or a module gone wrong); its data may be what we acted on.
                self._conflicts = self.assembler.conflicts
                self.faults.on_conflicting_frame(read_s)
                return self._fault_events(read_s)
            return []
        if isinstance(completed, WheelSet):
            self.odometry.take(completed)
            self.faults.on_wheels(completed)
            events = self._fault_events(read_s)
            latest = self._latest
            if latest is not None and latest.counter == completed.counter:
                update = self.odometry.update(latest, completed)
                if update is not None:
                    events.append(update)
            return events
        if completed.wheels is not None:
            self.odometry.take(completed.wheels)
            self.faults.on_wheels(completed.wheels)
        self.faults.on_sample(completed, sent_s)
        # The fault goes out before the sample, so nobody acts on a faulted sample unwarned.
        events = self._fault_events(read_s)
        self._latest = completed
        sample_stamp_ns = stamp_ns(completed.stamp_s)
        age_s = 0.0 if bus_now_s is None else bus_now_s - completed.oldest_stamp_s
        # Its age when read is time gone too: a command answers it within the timeout of when
        # it was sampled, not of when a bridge that was behind got to it. The sample is as old
        # as its first frame at least (one frame held back must not make it look fresh). A
        # stamp ahead of the bus clock (a clock stepped back) leaves the read time alone.
        self.gate.remember(sample_stamp_ns, completed.counter, read_s - max(age_s, 0.0))
        wheels = self.odometry.wheels
        # Tuples of floats (the odometry's own, immutable): no numpy before the command.
        speeds = (
            tuple([w.wheel_speed_m_s for w in wheels.wheels])
            if wheels is not None
            else (0.0,) * len(completed.steer)
        )
        events.append(
            JointSample(
                sample_stamp_ns,
                completed.counter,
                completed.steer,
                self.odometry.position_rad,
                self.odometry.velocity_rad_s,
                speeds,
                read_s,
            )
        )
        if completed.wheels is not None:
            update = self.odometry.update(completed, completed.wheels)
            if update is not None:
                events.append(update)
        return events

    def _fault_events(self, now_s: float) -> list[Event]:
        # Judged at the latest time yet: a frame read late, or a thread that took its time
        # reading the clock, must not undo a timeout a tick declared (held, released, held).
        now_s = self._judged_s = max(now_s, self._judged_s)
        if not self.faults.update(now_s):
            return []
        self.counts['robot_faults'] += bool(self.faults.reason)
        return [FaultUpdate(now_s, self.faults.reason)]

    def on_link_state(self, state: BusState, now_s: float, why: str = '') -> list[Event]:
        """
        Take the link going down or coming back: frames of before say nothing of after.

        Args:
            state: The link's state (DOWN, or ACTIVE when it came back).
            now_s: Steady time.
            why: What the link said (the error that took it down).

        Returns:
            The fault update it made (what holds the robot changed), if any. Nothing is
            sent: the stops a hold asks for are the next tick's, which decides them.

        """
        self.bus_state = state
        self.faults.on_bus_state(state, why)
        if state is BusState.DOWN:
            self.assembler.reset()
            self._latest = None
            self.gate.forget_samples()
            self.odometry.restart()
        return self._fault_events(now_s)

    # ------------------------------------------------------------------ send
    @property
    def held_by(self) -> str:
        """Name what holds the robot now: 'estop', 'robot_fault' or '' for nothing."""
        if self.estop.latched:
            return 'estop'
        if self.faults.reason:
            return 'robot_fault'
        return ''

    def on_command(
        self, icr_x: float, icr_z: float, velocity_ratio: float, sample_stamp_ns: int,
        now_s: float, commanders: int = 1,
    ) -> CommandDecision:
        """
        Decide the frame for one force-guide command (see CommandGate.decide).

        Two commanders (commanders: the publishers of the command topic, over DDS; or a
        second moving answer to one sample) hold the robot as a second master on the bus
        does: this command is a stop, and the hold begins with the next fault update (the
        next sample's completion, or a tick).
        """
        held_by = self.held_by
        if commanders > 1:
            held_by = held_by or 'second_commander'
        decision = self.gate.decide(
            icr_x, icr_z, velocity_ratio, sample_stamp_ns, now_s, held_by=held_by
        )
        if commanders > 1 or decision.reason == 'second_answer':
            # Held from the command's decision (steady clock), not its stamp, which its sender
            # chose: a stamp in the future would hold for as long as it liked.
            self.faults.on_second_commander(now_s)
        return decision

    def stop_due(self, now_s: float) -> tuple[int, bytes] | None:
        """
        Give the stop due now, if any: at once when a hold began since a moving command.

        The command timeout's and a hold's stops at the command rate are due too (see tick).
        """
        return self.gate.tick(now_s, held_by=self.held_by)

    def tick(self, now_s: float) -> tuple[list[tuple[int, bytes]], list[Event]]:
        """
        Do what the clock asks for (call it every command period).

        Args:
            now_s: Steady time.

        Returns:
            (frames to send: stops and our e-stop repeats, events: a fault that cleared).

        """
        events = self._fault_events(now_s)
        frames = []
        stop = self.gate.tick(now_s, held_by=self.held_by)
        if stop is not None:
            frames.append(stop)
        if self.estop.due(now_s):
            frames.append(self.codec.encode(self.estop.own_frame(now_s, latched=True)))
        return frames, events

    def stop_frame(self, now_s: float) -> tuple[int, bytes]:
        """Make a stop command (enable = 0, ratio 0, last ICR held, last counter repeated)."""
        return self.gate.stop_frame(now_s)

    # ------------------------------------------------------------------ e-stop
    def trigger_estop(self, now_s: float) -> tuple[int, bytes]:
        """Latch an e-stop of our own (software request); return the ESTOP frame to send."""
        self.estop.trigger()
        self.counts['estops'] += 1
        return self.codec.encode(self.estop.own_frame(now_s, latched=True))

    def reset_estop(self, now_s: float) -> tuple[bool, str, list]:
        """
        Release the latch if nobody on the bus still asserts it.

        Args:
            now_s: Steady time.

        Returns:
            (done, message, frames to send: our release frame if the e-stop was ours).

        """
        done, message, release_due = self.estop.reset(now_s)
        if not release_due:
            return done, message, []
        return done, message, [self.codec.encode(self.estop.own_frame(now_s, latched=False))]

    # ------------------------------------------------------------------ reports
    def expect_echo(self, frame: tuple[int, bytes], now_s: float) -> None:
        """Take a frame about to be sent at now_s (steady): its echo is not another node's."""
        sent = self._sent.get(frame[0])
        if sent is not None:
            sent.append((now_s, bytes(frame[1])))

    def note_sent(self, frame: tuple[int, bytes], accepted: bool = True) -> None:
        """Take the outcome of a send (expect_echo came first: the echo may beat this)."""
        if accepted:
            self.counts['tx_frames'] += 1
            return
        self.counts['tx_failed'] += 1
        self._take_sent(frame[0], bytes(frame[1]))  # never on the bus: a copy is another's

    def summary_counts(self) -> collections.Counter[str]:
        """Every counter (diagnostics), assembly problems and lost samples included."""
        merged = collections.Counter(self.counts)
        merged.update(self.gate.counts)
        merged.update({f'assembly_{k}': v for k, v in self.assembler.problems.items()})
        merged['samples_lost'] = self.faults.loss.lost
        return merged
