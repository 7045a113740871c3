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

"""The bridge's decisions, driven with the synthetic fixture logs' frames and no ROS."""

import copy
import dataclasses
import json
import math

from azimut_force_guide.bridge.bridge import (
    Bridge,
    BridgeConfig,
    EstopUpdate,
    FaultUpdate,
    JointSample,
    OdometryUpdate,
    WrenchUpdate,
)
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.bridge.estop import EstopState
from azimut_force_guide.errors import ConfigError
from azimut_force_guide.protocol.assembly import WheelSet
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError
from azimut_force_guide.protocol.messages import (
    Estop,
    IcrCommand,
    RobotStatus,
    SteerState,
    WheelState,
)
import can
import numpy as np
import pytest

from ..support import FIXTURES, log_messages

CODEC = AzimutCodec()


def run(bridge, messages):
    events = []
    for message in messages:
        if message.arbitration_id == 0x100 and not message.is_error_frame:
            try:
                CODEC.decode(message.arbitration_id, message.data)
                continue  # the PC's own (valid) commands in the log: not another commander
            except DecodeError:
                pass
        events += bridge.on_frame(message)  # offline: its stamp is the steady clock too
    return events


def frames_at(bridge, now_s):
    """Tick the bridge at now_s (steady); return its frames."""
    frames, _ = bridge.tick(now_s)
    return frames


@pytest.fixture
def bridge():
    return Bridge(CODEC, BridgeConfig())


def test_one_joint_sample_per_complete_sample_with_decoded_values(bridge):
    messages = log_messages('push_forward.log')
    events = run(bridge, messages)
    samples = [e for e in events if isinstance(e, JointSample)]
    assert len(samples) == 300
    last_steer = [m for m in messages if 0x110 <= m.arbitration_id <= 0x113][-4:]
    decoded = [CODEC.decode(m.arbitration_id, m.data) for m in last_steer]
    assert [s.torque_nm for s in samples[-1].steer] == [d.torque_nm for d in decoded]
    assert samples[-1].stamp_ns == round(last_steer[-1].timestamp * 1e9)
    assert len([e for e in events if isinstance(e, WrenchUpdate)]) == 300
    assert len([e for e in events if isinstance(e, OdometryUpdate)]) == 300
    assert bridge.faults.status.battery_voltage_v == pytest.approx(25.2)
    assert not any(k.startswith('malformed') for k in bridge.summary_counts())


def test_lossy_log_is_counted_not_raised(bridge):
    manifest = json.loads((FIXTURES / 'push_lossy.json').read_text())
    events = run(bridge, log_messages('push_lossy.log'))
    broken = len(manifest['dropped_steer_samples'] + manifest['wrong_dlc_samples'])
    assert len([e for e in events if isinstance(e, JointSample)]) == 300 - broken
    counts = bridge.summary_counts()
    assert counts['malformed_unknown_id'] == manifest['unknown_id_frames']
    assert counts['malformed_wrong_dlc'] == len(manifest['wrong_dlc_samples'])
    assert counts['malformed_out_of_range'] == len(manifest['out_of_range_commands'])
    assert counts['error_frames'] == manifest['error_frames']
    assert counts['assembly_steer_incomplete'] == broken


def test_bus_error_states_follow_the_error_frames(bridge):
    manifest = json.loads((FIXTURES / 'bus_errors.json').read_text())
    seen = []
    for message in log_messages('bus_errors.log'):
        bridge.on_frame(message)
        if message.is_error_frame:
            seen.append(bridge.bus_state.value)
    assert seen == [e['state'] for e in manifest['events']]
    assert bridge.error_causes['bus_off'] == 1


def test_odometry_on_a_known_circle(bridge):
    manifest = json.loads((FIXTURES / 'drive_circle.json').read_text())
    odometry = [
        e for e in run(bridge, log_messages('drive_circle.log')) if isinstance(e, OdometryUpdate)
    ]
    assert len(odometry) == manifest['samples']
    v, w = manifest['v_m_s'], manifest['w_rad_s']
    # The log quantises steer angles to 1e-4 rad and speeds to 1e-3 m/s.
    np.testing.assert_allclose(odometry[-1].fit.twist, [v, 0.0, w], atol=2e-3)
    t = (len(odometry) - 1) / 100.0
    pose = odometry[-1].pose
    assert pose.x_m == pytest.approx(v / w * math.sin(w * t), abs=5e-3)
    assert pose.y_m == pytest.approx(v / w * (1 - math.cos(w * t)), abs=5e-3)
    assert pose.yaw_rad == pytest.approx(w * t, abs=5e-3)


def test_wheel_positions_unwrap_the_int32_encoder(bridge):
    def wheel_frames(counts, counter, t):
        return [
            can.Message(
                timestamp=t,
                arbitration_id=0x120 + i,
                is_extended_id=False,
                data=CODEC.encode(WheelState(i, counts, 0.0, True, False, counter))[1],
            )
            for i in range(4)
        ]

    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    run(bridge, wheel_frames(2**31 - 100, 200, 0.0) + steer[:4])
    events = run(bridge, wheel_frames(-(2**31) + 200, 201, 0.01) + steer[4:8])
    sample = [e for e in events if isinstance(e, JointSample)][-1]
    np.testing.assert_allclose(sample.wheel_position_rad, 300 * 2 * math.pi / 60000)


def test_odometry_integrates_over_the_robot_clock_not_the_receive_times():
    # The same log read by a reader that stalls: every tenth sample's frames arrive 90 ms
    # late and the nine after it in a burst. The robot's motion does not change with that.
    def last_pose(messages):
        bridge = Bridge(CODEC, BridgeConfig())
        return [e for e in run(bridge, messages) if isinstance(e, OdometryUpdate)][-1].pose

    messages = log_messages('drive_circle.log')
    start = messages[0].timestamp
    stalled = []
    for message in messages:
        late = copy.copy(message)
        sample = int((message.timestamp - start) / 0.01)
        late.timestamp = start + (sample // 10 * 10 + 9) * 0.01  # burst at the end of ten
        stalled.append(late)
    assert last_pose(stalled) == last_pose(messages)


def traced_samples(bridge):
    return [
        e for e in run(bridge, log_messages('push_forward.log')[:40]) if isinstance(e, JointSample)
    ]


def traced_stamp(bridge):
    return traced_samples(bridge)[-1]


def test_a_command_answering_a_sample_read_too_long_ago_is_a_stop_naming_it():
    bridge = Bridge(CODEC, BridgeConfig(command_timeout_s=0.05))
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    samples = []
    for k, message in enumerate(steer[:8]):
        # Read on the steady clock at 50.0 s (first sample) and 50.01 s (second).
        events = bridge.on_frame(message, now_s=50.0 + k // 4 * 0.01)
        samples += [e for e in events if isinstance(e, JointSample)]
    first, second = samples
    assert bridge.on_command(1.0, 0.0, -0.5, second.stamp_ns, now_s=50.0599).forwarded
    late = bridge.on_command(1.0, 0.0, -0.5, second.stamp_ns, now_s=50.0601)
    assert not late.forwarded and late.reason == 'stale_sample'
    assert CODEC.decode(*late.frame).sample_counter == second.counter


def test_a_command_never_answers_a_sample_older_than_one_answered():
    bridge = Bridge(CODEC, BridgeConfig())
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    events = [e for m in steer[:8] for e in bridge.on_frame(m, now_s=1.0)]
    first, second = [e for e in events if isinstance(e, JointSample)]
    assert bridge.on_command(1.0, 0.0, -0.5, second.stamp_ns, now_s=1.0).forwarded
    old = bridge.on_command(1.0, 0.0, -0.5, first.stamp_ns, now_s=1.0)
    assert not old.forwarded and old.reason == 'out_of_order'
    # The stop repeats the newest counter named on the bus: counters never go back.
    assert CODEC.decode(*old.frame).sample_counter == second.counter


def test_commands_are_traced_to_their_sample(bridge):
    sample = traced_stamp(bridge)
    decision = bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s=10.0)
    assert decision.forwarded
    command = CODEC.decode(*decision.frame)
    assert command.sample_counter == sample.counter and command.enable
    assert command.velocity_ratio == pytest.approx(-0.5, abs=1 / 32767)


@pytest.mark.parametrize(
    ('args', 'reason'),
    [
        ((1.0, 0.0, 0.5, 12345), 'untraceable_stamp'),
        ((1.0, 0.0, math.nan, None), 'not_finite'),
        ((1.2, 0.0, 0.5, None), 'out_of_range'),
        ((1.0, -0.1, 0.5, None), 'out_of_range'),
    ],
)
def test_bad_commands_become_stops(bridge, args, reason):
    sample = traced_stamp(bridge)
    icr_x, icr_z, ratio, stamp = args
    decision = bridge.on_command(icr_x, icr_z, ratio, stamp or sample.stamp_ns, now_s=1.0)
    assert not decision.forwarded and decision.reason == reason
    stop = CODEC.decode(*decision.frame)
    assert (stop.enable, stop.velocity_ratio) == (False, 0.0)


def test_zero_ratio_goes_out_with_enable_off(bridge):
    sample = traced_stamp(bridge)
    command = CODEC.decode(*bridge.on_command(0.6, 0.8, 0.0, sample.stamp_ns, 1.0).frame)
    assert (command.enable, command.icr_x, command.icr_z) == (
        False,
        pytest.approx(0.6, abs=1e-4),
        pytest.approx(0.8, abs=1e-4),
    )


def test_command_timeout_sends_stops_at_the_command_rate(bridge):
    sample = traced_stamp(bridge)
    bridge.on_command(0.6, 0.8, -0.4, sample.stamp_ns, now_s=1.0)
    assert frames_at(bridge, 1.04) == []  # within the timeout: the force guide feeds the bus
    frames = []
    for k in range(1, 31):
        frames += frames_at(bridge, 1.05 + k * 0.01)
    stops = [CODEC.decode(*f) for f in frames]
    assert len(stops) == 30 and all(not s.enable and s.velocity_ratio == 0.0 for s in stops)
    # The stop holds the last ICR and repeats the last sample counter.
    assert stops[0].icr_x == pytest.approx(0.6, abs=1e-4)
    assert stops[0].sample_counter == sample.counter
    assert bridge.summary_counts()['command_timeouts'] == 1


@pytest.mark.parametrize(('gap', 'judged'), [(6, True), (7, False)])
def test_every_gap_the_wheel_silent_hold_lets_pass_is_judged_for_speed(gap, judged):
    # command_timeout_s 0.05 s at 100 Hz: 5 samples without a wheel set pass, so sets up to
    # 6 periods apart are compared with their encoders; 7 apart the robot is held anyway.
    bridge = Bridge(CODEC, BridgeConfig(wheel_speed_window_samples=1))
    bridge.faults.on_wheels(wheel_set(0, 0, 0.0))
    bridge.faults.on_wheels(wheel_set(gap, 1000, 0.0))  # rolled 8 mm, said it stood still
    assert bool(bridge.faults.speeds.reason) is judged


def wheel_set(counter, encoder_counts, speed_m_s):
    states = tuple(
        WheelState(i, encoder_counts, speed_m_s, True, False, counter) for i in range(4)
    )
    return WheelSet(counter, states, counter * 0.01)  # received at 100 Hz


def estop_frame(latched, t):
    return can.Message(
        timestamp=t,
        arbitration_id=0x001,
        is_extended_id=False,
        data=CODEC.encode(Estop(1, 1, latched, 0))[1],
    )


def test_estop_latches_forces_stops_and_needs_a_quiet_reset(bridge):
    # Two samples: the guide answers each once (a second moving answer is a second commander).
    held, sample = traced_samples(bridge)[-2:]
    events = bridge.on_frame(estop_frame(True, 100.0))
    assert events == [EstopUpdate(100.0, EstopState(True, 1, 1, False))]
    assert bridge.on_frame(estop_frame(True, 100.1)) == []  # repeats do not re-announce
    decision = bridge.on_command(1.0, 0.0, -0.5, held.stamp_ns, now_s=5.0)
    assert not decision.forwarded and decision.reason == 'estop'
    assert frames_at(bridge, 5.2)  # still stops while latched even with commands gone
    bridge.on_frame(estop_frame(False, 100.2))  # the button released: still latched here
    done, message, _ = bridge.reset_estop(100.3)
    assert not done and 'still asserts' in message
    done, _, frames = bridge.reset_estop(100.7)
    assert done and frames == [] and not bridge.estop.latched
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s=6.1).forwarded


def test_a_second_moving_answer_to_one_sample_holds_as_a_second_master(bridge):
    sample = traced_stamp(bridge)
    now_s = sample.read_s + 0.001  # read offline: the frames' stamps are the steady clock
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s).forwarded
    second = bridge.on_command(-1.0, 0.3, -0.9, sample.stamp_ns, now_s)
    assert (second.forwarded, second.reason) == (False, 'second_answer')
    # The hold: from the next fault update on (the next sample's completion, or a tick), for
    # foreign_command_hold_s from the command's decision.
    words = 'a second commander on icr_command (two publishers, or two moving answers'
    (update,) = bridge.tick(now_s + 0.001)[1]
    assert update.reason.startswith(words) and bridge.held_by == 'robot_fault'
    hold_s = BridgeConfig().foreign_command_hold_s
    bridge.tick(now_s + hold_s - 0.001)
    assert words in bridge.faults.reason  # (by then the log's ROBOT_STATUS is overdue too)
    bridge.tick(now_s + hold_s + 0.001)
    assert words not in bridge.faults.reason


def test_a_second_publisher_of_the_commands_holds_the_robot(bridge):
    sample = traced_stamp(bridge)
    now_s = sample.read_s + 0.001
    decision = bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s, commanders=2)
    assert (decision.forwarded, decision.reason) == (False, 'second_commander')
    assert not CODEC.decode(*decision.frame).enable
    bridge.tick(now_s + 0.001)
    assert 'a second commander on icr_command' in bridge.faults.reason


def test_own_estop_repeats_at_10_hz_and_release_is_announced(bridge):
    frame = bridge.trigger_estop(1.0)
    assert CODEC.decode(*frame) == Estop(16, 4, True, 1)
    repeats = [f for k in range(1, 51) for f in frames_at(bridge, 1.0 + k * 0.01) if f[0] == 0x001]
    assert len(repeats) == 5
    done, _, frames = bridge.reset_estop(1e9)
    assert done and CODEC.decode(*frames[0]).latched is False


def test_our_own_estop_frames_echoed_back_do_not_keep_the_latch_asserted(bridge):
    # On a bus that echoes (udp_multicast), our 10 Hz repeats come back to us: taken as
    # someone asserting the e-stop, they would refuse every reset for ever.
    sent = [bridge.trigger_estop(1.0)]
    sent += [f for k in range(1, 31) for f in frames_at(bridge, 1.0 + 0.01 * k) if f[0] == 0x001]
    for k, (frame_id, data) in enumerate(sent):
        bridge.expect_echo((frame_id, data), 100.0 + 0.1 * k)
        bridge.note_sent((frame_id, data))
        echo = can.Message(
            timestamp=100.0 + 0.1 * k, arbitration_id=frame_id, data=data, is_extended_id=False
        )
        assert bridge.on_frame(echo) == []
    assert bridge.summary_counts()['echoed_estops'] == len(sent) == 4
    done, _, frames = bridge.reset_estop(100.35)
    assert done and CODEC.decode(*frames[0]).latched is False
    # A copy of one of ours a second time is someone's: it latches.
    assert bridge.on_frame(echo) == [EstopUpdate(100.3, EstopState(True, 16, 4, False))]


def icr_frame(command, t):
    data = CODEC.encode(command)[1]
    return can.Message(timestamp=t, arbitration_id=0x100, data=data, is_extended_id=False)


def test_a_foreign_icr_command_holds_the_robot_for_the_hold_time(bridge):
    sample = traced_stamp(bridge)
    t = sample.read_s + 0.001
    events = bridge.on_frame(icr_frame(IcrCommand(1.0, 0.0, 0.1, 1, True, 0), t))
    second_master = 'another node sends ICR_COMMAND frames (a second master)'
    assert events == [FaultUpdate(t, second_master)]
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, t).reason == 'robot_fault'
    _, events = bridge.tick(t + 1.01)  # BridgeConfig().foreign_command_hold_s later
    # (By then the log's ROBOT_STATUS is overdue: that holds on.)
    assert [e.reason for e in events] == [
        "no ROBOT_STATUS for more than 0.35 s: the robot's state unknown"
    ]
    assert bridge.summary_counts()['foreign_icr_commands'] == 1


def test_our_own_commands_echoed_back_are_not_foreign(bridge):
    sample = traced_stamp(bridge)
    t = sample.read_s + 0.001
    decision = bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, t)
    bridge.expect_echo(decision.frame, t)
    bridge.note_sent(decision.frame)
    echo = can.Message(
        timestamp=t + 0.001, arbitration_id=0x100, data=decision.frame[1], is_extended_id=False
    )
    assert bridge.on_frame(echo) == []
    counts = bridge.summary_counts()
    assert counts['echoed_icr_commands'] == 1 and 'foreign_icr_commands' not in counts
    # A frame is echoed once: the same bytes again are another node's (a replay of ours).
    assert bridge.on_frame(echo) and bridge.summary_counts()['foreign_icr_commands'] == 1
    # The same frame from another node, before we sent it ourselves, is foreign.
    assert Bridge(CODEC, BridgeConfig()).on_frame(echo)


def test_our_echoes_after_a_second_of_sends_unread_are_still_ours(bridge):
    # Two processes at 1 kHz: the executor sends the guide's commands while the bus thread
    # stalls for 2.5 s; then it reads their echoes, oldest first.
    frames = [CODEC.encode(IcrCommand(1.0, 0.0, k / 1000, 1, True, k % 256)) for k in range(1000)]
    for k, frame in enumerate(frames):
        bridge.expect_echo(frame, 1.0 + k * 1e-3)
        bridge.note_sent(frame)
    for k, (frame_id, data) in enumerate(frames):
        echo = can.Message(
            timestamp=3.5 + k * 1e-6, arbitration_id=frame_id, data=data, is_extended_id=False
        )
        assert bridge.on_frame(echo) == []
    assert bridge.summary_counts()['echoed_icr_commands'] == 1000


def test_an_echo_may_come_before_the_send_returns_and_a_frame_never_sent_has_none(bridge):
    sample = traced_stamp(bridge)
    t = sample.read_s + 0.001
    decision = bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, t)
    echo = can.Message(
        timestamp=t, arbitration_id=0x100, data=decision.frame[1], is_extended_id=False
    )
    bridge.expect_echo(decision.frame, t)
    assert bridge.on_frame(echo) == []  # the bus thread read it first
    bridge.note_sent(decision.frame)
    # A send the bus refused: the frame never went out, so a copy of it is another node's.
    again = bridge.on_command(1.0, 0.0, -0.4, sample.stamp_ns, t + 0.001)
    bridge.expect_echo(again.frame, t + 0.001)
    bridge.note_sent(again.frame, accepted=False)
    copy = can.Message(
        timestamp=t + 0.002, arbitration_id=0x100, data=again.frame[1], is_extended_id=False
    )
    assert bridge.on_frame(copy)
    counts = bridge.summary_counts()
    assert counts['tx_frames'] == 1 and counts['tx_failed'] == 1
    assert counts['foreign_icr_commands'] == 1


@pytest.mark.parametrize('kind', ['STEER_STATE', 'WHEEL_STATE'])
def test_a_frame_contradicting_another_of_its_wheel_and_sample_holds_the_robot(bridge, kind):
    messages = log_messages('push_forward.log')[:40]
    first_id = 0x110 if kind == 'STEER_STATE' else 0x120
    sample = traced_stamp(bridge)
    # The last frame of that id again, one torque or speed LSB off: another sender's frame.
    robot_frame = [m for m in messages if m.arbitration_id == first_id + 3][-1]
    other = copy.copy(robot_frame)
    other.data = bytearray(robot_frame.data)
    other.data[0] ^= 1
    other.timestamp = messages[-1].timestamp + 1e-4  # read after the traced sample's frames
    events = bridge.on_frame(other)
    held = (
        'two different frames for one wheel and sample (or one ROBOT_STATUS counter), or a '
        "frame for a sample older than the newest (a second sender of the robot's frames, or a "
        'faulty module)'
    )
    assert events == [FaultUpdate(other.timestamp, held)]
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s=0.4).reason == 'robot_fault'
    # A copy of the robot's own frame (CAN's double reception) is only a duplicate.
    copied = copy.copy(robot_frame)
    assert bridge.on_frame(copied) == []
    assert bridge.summary_counts()[f'assembly_{kind[:5].lower()}_duplicate_frame'] == 1
    later = other.timestamp + BridgeConfig().foreign_command_hold_s + 0.01
    # The robot still says it runs (its silence would hold): its next ROBOT_STATUS frame.
    status = copy.copy([m for m in messages if m.arbitration_id == 0x140][-1])
    record = CODEC.decode(status.arbitration_id, status.data)
    following = dataclasses.replace(record, counter=record.counter + 1)
    status.data = bytearray(CODEC.encode(following)[1])
    status.timestamp = later - 0.1
    bridge.on_frame(status)
    _, events = bridge.tick(later)
    assert events == [FaultUpdate(later, '')]


def test_where_the_bus_gives_nothing_back_a_copy_of_our_command_is_foreign_at_once():
    # SocketCAN and python-can's virtual bus never give a socket its own frames: a frame with
    # the bytes of one we just sent is another node's replay of it.
    bridge = Bridge(CODEC, BridgeConfig(own_frames_echoed=False))
    sample = traced_stamp(bridge)
    t = sample.read_s + 0.001
    decision = bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, t)
    bridge.expect_echo(decision.frame, t)
    bridge.note_sent(decision.frame)
    replay = can.Message(
        timestamp=t + 0.001, arbitration_id=0x100, data=decision.frame[1], is_extended_id=False
    )
    second_master = 'another node sends ICR_COMMAND frames (a second master)'
    assert bridge.on_frame(replay) == [FaultUpdate(t + 0.001, second_master)]
    assert bridge.summary_counts()['foreign_icr_commands'] == 1


def raw_frame(frame_id, data, t=300.0, remote=False):
    return can.Message(
        timestamp=t,
        arbitration_id=frame_id,
        data=data,
        dlc=len(data) if not remote else 8,
        is_remote_frame=remote,
        is_extended_id=False,
    )


def _out_of_range_command():
    data = bytearray(CODEC.encode(IcrCommand(0.5, 0.5, 0.8, 1, True, 7))[1])
    data[2:4] = (-1000).to_bytes(2, 'little', signed=True)  # icr_z = -0.03: below the DBC's 0
    return bytes(data)


@pytest.mark.parametrize(
    'data, remote',
    [(_out_of_range_command(), False), (bytes(6), False), (b'', True)],
    ids=['out of range', 'six bytes', 'remote frame'],
)
def test_an_icr_command_we_cannot_read_is_a_second_master_too(bridge, data, remote):
    sample = traced_stamp(bridge)
    t = sample.read_s + 0.001
    events = bridge.on_frame(raw_frame(0x100, data, t, remote=remote))
    second_master = 'another node sends ICR_COMMAND frames (a second master)'
    assert events == [FaultUpdate(t, second_master)]
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, t).reason == 'robot_fault'


def test_an_estop_frame_we_cannot_read_latches(bridge):
    sample = traced_stamp(bridge)
    events = bridge.on_frame(raw_frame(0x001, bytes([5, 1, 1])))  # node 5, latched, 3 bytes
    assert events == [EstopUpdate(300.0, EstopState(True, 5, None, False))]
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s=0.4).reason == 'estop'
    assert bridge.summary_counts()['malformed_wrong_dlc'] == 1
    # It asserts the e-stop as a latched frame does: a reset needs the quiet time after it.
    assert not bridge.reset_estop(300.1)[0]
    assert bridge.reset_estop(300.6)[0]


def test_a_robot_status_we_cannot_read_holds_until_one_reads(bridge):
    events = bridge.on_frame(raw_frame(0x140, bytes([1, 2, 2, 0])))  # FAULT, in 4 bytes
    assert events == [FaultUpdate(300.0, bridge.faults.reason)]
    assert 'ROBOT_STATUS unreadable' in bridge.faults.reason
    running = bytes.fromhex('0101000000000000')
    assert bridge.on_frame(raw_frame(0x140, running, t=300.1)) == [FaultUpdate(300.1, '')]


def test_frames_we_cannot_read_on_other_ids_hold_nothing(bridge):
    for frame_id in (0x110, 0x120, 0x130, 0x7FF):
        assert bridge.on_frame(raw_frame(frame_id, bytes(3))) == []
    assert bridge.held_by == ''


def test_samples_lost_on_the_bus_hold_the_robot_before_the_sample_goes_out(bridge):
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    run(bridge, steer[:4])
    events = run(bridge, steer[32:36])  # the seven samples between never came
    assert [type(e) for e in events] == [FaultUpdate, JointSample]
    assert events[0].reason == 'samples lost on the bus: more than 5% of the last 100'
    assert bridge.faults.loss.lost_in_window == 7
    assert bridge.held_by == 'robot_fault'


def test_link_state_is_reported(bridge):
    events = bridge.on_link_state(BusState.DOWN, 1.0, 'No such device')
    assert bridge.bus_state is BusState.DOWN and bridge.held_by == 'robot_fault'
    assert events == [FaultUpdate(1.0, 'CAN bus down: No such device')]
    events = bridge.on_link_state(BusState.ACTIVE, 1.01)
    assert events == [FaultUpdate(1.01, '')] and bridge.held_by == ''


def test_drive_fault_is_raised_when_its_wheel_set_completes(bridge):
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    sample = run(bridge, steer[:4])[0]  # sample 200, no wheel frames yet
    faulty = [
        can.Message(
            arbitration_id=0x120 + i,
            is_extended_id=False,
            timestamp=0.01,
            data=CODEC.encode(WheelState(i, 0, 0.0, True, i == 2, 200))[1],
        )
        for i in range(4)
    ]
    events = run(bridge, faulty)
    assert [e.reason for e in events if isinstance(e, FaultUpdate)] == ['drive fault on wheel 2']
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, 1.0).reason == 'robot_fault'


def test_unknown_robot_state_is_a_fault(bridge):
    data = bytes.fromhex('0107000000000000')  # state 7: not in the protocol
    events = bridge.on_frame(can.Message(arbitration_id=0x140, data=data, is_extended_id=False))
    assert events and 'state 7' in events[0].reason


def test_own_estop_keeps_repeating_when_another_node_latches_too(bridge):
    bridge.trigger_estop(1.0)
    bridge.on_frame(estop_frame(True, 100.0))  # the robot's button as well
    repeats = [f for k in range(1, 31) for f in frames_at(bridge, 1.0 + k * 0.01) if f[0] == 0x001]
    assert len(repeats) == 3 and all(CODEC.decode(*f).source_node_id == 16 for f in repeats)
    done, _, frames = bridge.reset_estop(101.0)
    assert done and CODEC.decode(*frames[0]).latched is False


@pytest.mark.parametrize(
    ('timeout_s', 'rate_hz', 'accepted'),
    [(0.09, 100.0, True), (0.1, 100.0, False), (0.8, 12.5, False), (0.7, 12.5, True)],
)
def test_the_command_timeout_stays_under_the_firmware_watchdog(timeout_s, rate_hz, accepted):
    if accepted:
        BridgeConfig(command_timeout_s=timeout_s, rate_hz=rate_hz)
        return
    with pytest.raises(ConfigError, match='under 10'):
        BridgeConfig(command_timeout_s=timeout_s, rate_hz=rate_hz)


@pytest.mark.parametrize(
    ('age_s', 'until_s'),
    [(0.0, 50.05), (0.03, 50.02), (0.06, None), (-2.0, 50.05)],
    ids=['read at once', 'read 30 ms late', 'read 60 ms late', 'stamp ahead of the clock'],
)
def test_the_age_of_a_sample_when_read_counts_against_the_command_timeout(age_s, until_s):
    # Read at 50.0 s on the steady clock, age_s after its first frame's stamp on the frames'
    # clock: a command may answer it until until_s (None: never). A stamp ahead of the bus
    # clock (a clock stepped back) says nothing of the age: the read time alone counts.
    bridge = Bridge(CODEC, BridgeConfig(command_timeout_s=0.05))
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    bus_now_s = steer[0].timestamp + age_s
    events = [e for m in steer[:4] for e in bridge.on_frame(m, 50.0, bus_now_s=bus_now_s)]
    (sample,) = [e for e in events if isinstance(e, JointSample)]
    if until_s is not None:
        assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, until_s - 1e-4).forwarded
        later = until_s + 1e-4
    else:
        later = 50.0
    late = bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, later)
    assert not late.forwarded and late.reason == 'stale_sample'


def test_a_sample_is_as_old_as_its_first_frame():
    # Wheel 0's frame came 40 ms before the other three (held back in a gateway, say); the
    # bridge read the last at once, at 50.0 s: the sample was taken 40 ms ago at least, so a
    # command may answer it for 10 ms more, not the full 50 ms.
    bridge = Bridge(CODEC, BridgeConfig(command_timeout_s=0.05))
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    first = steer[0].timestamp
    frames = [steer[0]] + [
        can.Message(
            arbitration_id=m.arbitration_id,
            data=m.data,
            is_extended_id=False,
            timestamp=first + 0.04,
        )
        for m in steer[1:4]
    ]
    events = [e for m in frames for e in bridge.on_frame(m, 50.0, bus_now_s=m.timestamp)]
    (sample,) = [e for e in events if isinstance(e, JointSample)]
    assert bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, 50.0099).forwarded
    late = bridge.on_command(1.0, 0.0, -0.5, sample.stamp_ns, 50.0101)
    assert not late.forwarded and late.reason == 'stale_sample'


def _sample_frames(counter, torque_nm, stamp_s):
    """Give the four WHEEL_STATE then four STEER_STATE frames of one sample (robot's order)."""
    records = [WheelState(i, 0, 0.0, True, False, counter) for i in range(4)]
    records += [SteerState(i, torque_nm, 0.0, 0.0, True, False, False, counter) for i in range(4)]
    return [
        can.Message(arbitration_id=frame_id, data=data, is_extended_id=False, timestamp=stamp_s)
        for frame_id, data in map(CODEC.encode, records)
    ]


@pytest.mark.parametrize('offset', [None, 2, 100, -2], ids=['robot alone', '+2', '+100', '-2'])
def test_a_second_stream_of_the_robots_frames_holds_the_robot(offset):
    # From sample 10 on, a second sender plays whole samples of its own, counters offset from
    # the robot's and another push (0.5 N m) in them: a replay, or a simulator on the wrong bus.
    # Ahead, it makes every frame of the robot's look late, and its own look newest.
    bridge = Bridge(CODEC, BridgeConfig(own_frames_echoed=False))
    reasons, samples = [], []
    for k in range(30):
        stamp_s = 1000.0 + 0.01 * k
        frames = _sample_frames(k, 0.0, stamp_s)
        if k % 10 == 0:
            frame_id, data = CODEC.encode(RobotStatus(1, 0, 0, 25.0, k // 10))
            frames.append(
                can.Message(
                    arbitration_id=frame_id, data=data, is_extended_id=False, timestamp=stamp_s
                )
            )
        if offset is not None and k >= 10:
            frames += _sample_frames((k + offset) % 256, 0.5, stamp_s + 0.001)
        for frame in frames:
            for event in bridge.on_frame(frame, frame.timestamp, bus_now_s=frame.timestamp):
                if isinstance(event, FaultUpdate):
                    reasons.append((k, event.reason))
                elif isinstance(event, JointSample):
                    samples.append((k, event))
    k_last, last = samples[-1]
    answer = bridge.on_command(1.0, 0.0, -0.5, last.stamp_ns, now_s=last.read_s)
    if offset is None:
        assert reasons == [] and answer.forwarded and len(samples) == 30
        return
    assert reasons and reasons[0][0] <= 11 and 'a second sender' in reasons[0][1]
    assert answer.reason == 'robot_fault' and k_last == 29


def _read_live(bridge, frames, steady_s, wall_s):
    """Read frames as the live bridge does: at steady_s, with the wall clock at wall_s."""
    return [e for f in frames for e in bridge.on_frame(f, steady_s, bus_now_s=wall_s)]


STEPS = pytest.mark.parametrize(
    'step_s', [0.0, -3600.0, 3600.0], ids=['no step', 'back 1 h', 'forward 1 h']
)


@STEPS
def test_the_robot_status_timeout_runs_on_the_steady_clock_across_a_wall_clock_step(step_s):
    # The status module dies, and the PC's wall clock steps (NTP at boot) 50 ms later; the
    # frames' stamps step with it. Judged on the stamps, a step back had kept the timeout
    # from coming for an hour, and a step forward had brought it at once.
    bridge = Bridge(CODEC, BridgeConfig())
    timeouts = []
    for k in range(60):
        wall_s = 1000.0 + 0.01 * k + (step_s if k >= 5 else 0.0)
        frames = _sample_frames(k, 0.0, wall_s)
        if k == 0:
            frame_id, data = CODEC.encode(RobotStatus(1, 0, 0, 25.0, 0))
            frames.append(
                can.Message(
                    arbitration_id=frame_id, data=data, is_extended_id=False, timestamp=wall_s
                )
            )
        for event in _read_live(bridge, frames, 50.0 + 0.01 * k, wall_s):
            if isinstance(event, FaultUpdate):
                timeouts.append((k, event.reason))
    ((k, reason),) = timeouts
    assert k in (35, 36) and reason.startswith('no ROBOT_STATUS for more than 0.35 s')


def _status_frame(counter, stamp_s):
    frame_id, data = CODEC.encode(RobotStatus(1, 0, 0, 25.0, counter))
    return can.Message(arbitration_id=frame_id, data=data, is_extended_id=False, timestamp=stamp_s)


# A frame stamped before a step and read after it ("in flight"): its age is off by the step.
IN_FLIGHT = pytest.mark.parametrize(
    ('step_s', 'in_flight'),
    [(0.0, False), (-3600.0, False), (3600.0, False), (3600.0, True), (-3600.0, True)],
    ids=['no step', 'back 1 h', 'forward 1 h', 'in flight, forward', 'in flight, back'],
)


@IN_FLIGHT
def test_a_second_masters_hold_runs_on_the_steady_clock_across_a_wall_clock_step(
    step_s, in_flight
):
    # The foreign frame, then the robot's ROBOT_STATUS frames (10 Hz), stamped on a wall clock
    # that stepped after the foreign one was stamped (before it was read, if in flight).
    # Judged on the stamps, a step forward had ended the hold at the next frame; judged on
    # its read less its age, the one in flight had ended it at once.
    bridge = Bridge(CODEC, BridgeConfig())
    foreign = icr_frame(IcrCommand(1.0, 0.0, 0.1, 1, True, 0), 1000.0)
    (held,) = _read_live(bridge, [foreign], 50.0, 1000.0 + (step_s if in_flight else 0.0))
    assert 'a second master' in held.reason
    hold_s = BridgeConfig().foreign_command_hold_s
    for k in range(1, 10):
        wall_s = 1000.0 + 0.1 * k + step_s
        assert _read_live(bridge, [_status_frame(k, wall_s)], 50.0 + 0.1 * k, wall_s) == []
        assert bridge.held_by == 'robot_fault'
    assert bridge.tick(50.0 + hold_s - 0.01)[1] == [] and bridge.held_by == 'robot_fault'
    assert bridge.tick(50.0 + hold_s + 0.01)[1] == [FaultUpdate(50.0 + hold_s + 0.01, '')]


@IN_FLIGHT
def test_an_estop_reset_waits_for_quiet_on_the_steady_clock_across_a_wall_clock_step(
    step_s, in_flight
):
    # The robot's button latched (its last latched frame), then released after a step.
    bridge = Bridge(CODEC, BridgeConfig())
    _read_live(bridge, [estop_frame(True, 1000.0)], 50.0, 1000.0 + (step_s if in_flight else 0))
    released = 1000.1 + step_s
    _read_live(bridge, [estop_frame(False, released)], 50.1, released)
    release_s = BridgeConfig().estop_release_s
    assert not bridge.reset_estop(50.0 + release_s - 0.01)[0]
    assert bridge.reset_estop(50.0 + release_s + 0.01)[0]


def test_a_timeout_is_not_undone_by_a_frame_whose_clock_was_read_before_the_tick():
    # The frame's clock read, then the thread waited (the lock, the GIL) while a tick declared
    # the ROBOT_STATUS timeout: judged at its own earlier time, it had released the hold
    # until the next tick.
    bridge = Bridge(CODEC, BridgeConfig())
    _read_live(bridge, [_status_frame(0, 1000.0)], 50.0, 1000.0)
    (timeout,) = bridge.tick(50.36)[1]
    events = _read_live(bridge, _sample_frames(1, 0.0, 1000.30), 50.30, 1000.30)
    assert not any(isinstance(e, FaultUpdate) for e in events)
    assert bridge.held_by == 'robot_fault' and timeout.reason == bridge.faults.reason


def test_a_timeout_a_tick_declared_is_not_undone_by_a_frame_read_late():
    # Judged at each frame's own time, a sample read 0.3 s late (the bridge behind) had
    # cleared the ROBOT_STATUS timeout a tick had declared: held, released, held again.
    bridge = Bridge(CODEC, BridgeConfig())
    _read_live(bridge, [_status_frame(0, 1000.0)], 50.0, 1000.0)
    (timeout,) = bridge.tick(50.36)[1]
    assert timeout.reason.startswith('no ROBOT_STATUS')
    late = _sample_frames(1, 0.0, 1000.05)
    events = _read_live(bridge, late, 50.37, 1000.37)
    assert not any(isinstance(e, FaultUpdate) for e in events)
    assert bridge.held_by == 'robot_fault'


@pytest.mark.parametrize('later', ['next echo', 'no echo for 10 s'])
def test_an_echo_that_never_came_does_not_swallow_another_nodes_frame_later(bridge, later):
    # Our command's echo was lost; later another node sends the same bytes (a second bridge
    # on the multicast group running the same guide): a second master. Known once the echo
    # of our next command came (echoes come in order), or, with none, after the window.
    lost, following = (
        CODEC.encode(IcrCommand(1.0, 0.0, 0.1, 1, True, counter)) for counter in (7, 8)
    )
    bridge.expect_echo(lost, 10.0)
    bridge.expect_echo(following, 10.01)
    if later == 'next echo':
        echo = can.Message(
            timestamp=10.02, arbitration_id=following[0], data=following[1], is_extended_id=False
        )
        assert bridge.on_frame(echo) == []
    copy = can.Message(
        timestamp=10.03 if later == 'next echo' else 20.1,
        arbitration_id=lost[0],
        data=lost[1],
        is_extended_id=False,
    )
    (held,) = bridge.on_frame(copy)
    assert 'a second master' in held.reason


def test_a_frame_read_late_is_as_old_as_its_stamp_says_on_the_steady_clock():
    # A ROBOT_STATUS frame that waited 0.3 s in the socket (the bridge behind) was sent 0.3 s
    # before it was read: its timeout comes 0.05 s after the read, not 0.35 s.
    bridge = Bridge(CODEC, BridgeConfig())
    frame_id, data = CODEC.encode(RobotStatus(1, 0, 0, 25.0, 0))
    status = can.Message(
        arbitration_id=frame_id, data=data, is_extended_id=False, timestamp=1000.0
    )
    _read_live(bridge, [status], 50.0, 1000.3)
    assert bridge.tick(50.04)[1] == []
    (late,) = bridge.tick(50.06)[1]
    assert late.reason.startswith('no ROBOT_STATUS')


def test_a_link_change_gives_its_fault_and_leaves_the_due_frames_to_the_tick(bridge):
    # The link callback had ticked and thrown the frames away: our e-stop's repeat went out
    # 100 ms late.
    bridge.trigger_estop(1.0)
    events = bridge.on_link_state(BusState.ACTIVE, 1.1)
    assert events == [] and bridge.held_by == 'estop'
    frames, _ = bridge.tick(1.1)
    assert [f[0] for f in frames] == [0x100, 0x001]  # the stop, and our e-stop repeated
