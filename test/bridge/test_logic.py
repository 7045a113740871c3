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

"""The bridge's decisions, driven with recorded frames and no ROS."""

import copy
import json
import math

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
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError
from azimut_force_guide.protocol.messages import Estop, IcrCommand, WheelState
import can
import numpy as np
import pytest

from ..support import FIXTURES, log_messages

CODEC = AzimutCodec()


def run(logic, messages):
    events = []
    for message in messages:
        if message.arbitration_id == 0x100 and not message.is_error_frame:
            try:
                CODEC.decode(message.arbitration_id, message.data)
                continue  # the PC's own (valid) commands in the log: not another commander
            except DecodeError:
                pass
        events += logic.on_frame(message)
    return events


@pytest.fixture
def logic():
    return BridgeLogic(CODEC, BridgeConfig())


def test_one_joint_sample_per_complete_sample_with_decoded_values(logic):
    messages = log_messages('push_forward.log')
    events = run(logic, messages)
    samples = [e for e in events if isinstance(e, JointSample)]
    assert len(samples) == 300
    last_steer = [m for m in messages if 0x110 <= m.arbitration_id <= 0x113][-4:]
    decoded = [CODEC.decode(m.arbitration_id, m.data) for m in last_steer]
    assert [s.torque_nm for s in samples[-1].steer] == [d.torque_nm for d in decoded]
    assert samples[-1].stamp_ns == round(last_steer[-1].timestamp * 1e9)
    assert len([e for e in events if isinstance(e, WrenchUpdate)]) == 300
    assert len([e for e in events if isinstance(e, OdometryUpdate)]) == 300
    assert logic.robot_status.battery_voltage_v == pytest.approx(25.2)
    assert not any(k.startswith('malformed') for k in logic.summary_counts())


def test_lossy_log_is_counted_not_raised(logic):
    manifest = json.loads((FIXTURES / 'push_lossy.json').read_text())
    events = run(logic, log_messages('push_lossy.log'))
    broken = len(manifest['dropped_steer_samples'] + manifest['wrong_dlc_samples'])
    assert len([e for e in events if isinstance(e, JointSample)]) == 300 - broken
    counts = logic.summary_counts()
    assert counts['malformed_unknown_id'] == manifest['unknown_id_frames']
    assert counts['malformed_wrong_dlc'] == len(manifest['wrong_dlc_samples'])
    assert counts['malformed_out_of_range'] == len(manifest['out_of_range_commands'])
    assert counts['error_frames'] == manifest['error_frames']
    assert counts['assembly_steer_incomplete'] == broken


def test_bus_error_states_follow_the_error_frames(logic):
    manifest = json.loads((FIXTURES / 'bus_errors.json').read_text())
    seen = []
    for message in log_messages('bus_errors.log'):
        logic.on_frame(message)
        if message.is_error_frame:
            seen.append(logic.bus_state.value)
    assert seen == [e['state'] for e in manifest['events']]
    assert logic.error_causes['bus_off'] == 1


def test_odometry_on_a_known_circle(logic):
    manifest = json.loads((FIXTURES / 'drive_circle.json').read_text())
    odometry = [
        e for e in run(logic, log_messages('drive_circle.log')) if isinstance(e, OdometryUpdate)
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


def test_wheel_positions_unwrap_the_int32_encoder(logic):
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
    run(logic, wheel_frames(2**31 - 100, 200, 0.0) + steer[:4])
    events = run(logic, wheel_frames(-(2**31) + 200, 201, 0.01) + steer[4:8])
    sample = [e for e in events if isinstance(e, JointSample)][-1]
    np.testing.assert_allclose(sample.wheel_position_rad, 300 * 2 * math.pi / 60000)


def test_odometry_integrates_over_the_robot_clock_not_the_receive_times():
    # The same log read by a reader that stalls: every tenth sample's frames arrive 90 ms
    # late and the nine after it in a burst. The robot's motion does not change with that.
    def last_pose(messages):
        logic = BridgeLogic(CODEC, BridgeConfig())
        return [e for e in run(logic, messages) if isinstance(e, OdometryUpdate)][-1].pose

    messages = log_messages('drive_circle.log')
    start = messages[0].timestamp
    stalled = []
    for message in messages:
        late = copy.copy(message)
        sample = int((message.timestamp - start) / 0.01)
        late.timestamp = start + (sample // 10 * 10 + 9) * 0.01  # burst at the end of ten
        stalled.append(late)
    assert last_pose(stalled) == last_pose(messages)


def traced_stamp(logic):
    samples = [
        e for e in run(logic, log_messages('push_forward.log')[:40]) if isinstance(e, JointSample)
    ]
    return samples[-1]


def test_a_command_answering_a_sample_read_too_long_ago_is_a_stop_naming_it():
    logic = BridgeLogic(CODEC, BridgeConfig(command_timeout_s=0.1))
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    samples = []
    for k, message in enumerate(steer[:8]):
        # Read on the steady clock at 50.0 s (first sample) and 50.01 s (second).
        events = logic.on_frame(message, now_s=50.0 + k // 4 * 0.01)
        samples += [e for e in events if isinstance(e, JointSample)]
    first, second = samples
    assert logic.on_command(1.0, 0.0, -0.5, second.stamp_ns, now_s=50.1099).forwarded
    late = logic.on_command(1.0, 0.0, -0.5, second.stamp_ns, now_s=50.1101)
    assert not late.forwarded and late.reason == 'stale_sample'
    assert CODEC.decode(*late.frame).sample_counter == second.counter


def test_a_command_never_answers_a_sample_older_than_one_answered():
    logic = BridgeLogic(CODEC, BridgeConfig())
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    events = [e for m in steer[:8] for e in logic.on_frame(m, now_s=1.0)]
    first, second = [e for e in events if isinstance(e, JointSample)]
    assert logic.on_command(1.0, 0.0, -0.5, second.stamp_ns, now_s=1.0).forwarded
    old = logic.on_command(1.0, 0.0, -0.5, first.stamp_ns, now_s=1.0)
    assert not old.forwarded and old.reason == 'out_of_order'
    # The stop repeats the newest counter named on the bus: counters never go back.
    assert CODEC.decode(*old.frame).sample_counter == second.counter


def test_commands_are_traced_to_their_sample(logic):
    sample = traced_stamp(logic)
    decision = logic.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s=10.0)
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
def test_bad_commands_become_stops(logic, args, reason):
    sample = traced_stamp(logic)
    icr_x, icr_z, ratio, stamp = args
    decision = logic.on_command(icr_x, icr_z, ratio, stamp or sample.stamp_ns, now_s=1.0)
    assert not decision.forwarded and decision.reason == reason
    stop = CODEC.decode(*decision.frame)
    assert (stop.enable, stop.velocity_ratio) == (False, 0.0)


def test_zero_ratio_goes_out_with_enable_off(logic):
    sample = traced_stamp(logic)
    command = CODEC.decode(*logic.on_command(0.6, 0.8, 0.0, sample.stamp_ns, 1.0).frame)
    assert (command.enable, command.icr_x, command.icr_z) == (
        False,
        pytest.approx(0.6, abs=1e-4),
        pytest.approx(0.8, abs=1e-4),
    )


def test_command_timeout_sends_stops_at_the_command_rate(logic):
    sample = traced_stamp(logic)
    logic.on_command(0.6, 0.8, -0.4, sample.stamp_ns, now_s=1.0)
    assert logic.tick(1.05) == []  # within the timeout: the force guide feeds the bus
    frames = []
    for k in range(1, 31):
        frames += logic.tick(1.1 + k * 0.01)
    stops = [CODEC.decode(*f) for f in frames]
    assert len(stops) == 30 and all(not s.enable and s.velocity_ratio == 0.0 for s in stops)
    # The stop holds the last ICR and repeats the last sample counter.
    assert stops[0].icr_x == pytest.approx(0.6, abs=1e-4)
    assert stops[0].sample_counter == sample.counter
    assert logic.summary_counts()['command_timeouts'] == 1


def estop_frame(latched, t):
    return can.Message(
        timestamp=t,
        arbitration_id=0x001,
        is_extended_id=False,
        data=CODEC.encode(Estop(1, 1, latched, 0))[1],
    )


def test_estop_latches_forces_stops_and_needs_a_quiet_reset(logic):
    sample = traced_stamp(logic)
    events = logic.on_frame(estop_frame(True, 100.0))
    assert events == [EstopUpdate(100.0, True, 1, 1)]
    assert logic.on_frame(estop_frame(True, 100.1)) == []  # repeats do not re-announce
    decision = logic.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s=5.0)
    assert not decision.forwarded and decision.reason == 'estop'
    assert logic.tick(5.2)  # still stops while latched even with commands gone
    logic.on_frame(estop_frame(False, 100.2))  # the button released: still latched here
    done, message, _ = logic.reset_estop(6.0, bus_now_s=100.3)
    assert not done and 'still asserts' in message
    done, _, frames = logic.reset_estop(6.0, bus_now_s=100.7)
    assert done and frames == [] and not logic.estop_latched
    assert logic.on_command(1.0, 0.0, -0.5, sample.stamp_ns, now_s=6.1).forwarded


def test_own_estop_repeats_at_10_hz_and_release_is_announced(logic):
    frame = logic.trigger_estop(1.0)
    assert CODEC.decode(*frame) == Estop(16, 4, True, 1)
    repeats = [f for k in range(1, 51) for f in logic.tick(1.0 + k * 0.01) if f[0] == 0x001]
    assert len(repeats) == 5
    done, _, frames = logic.reset_estop(2.0, bus_now_s=1e9)
    assert done and CODEC.decode(*frames[0]).latched is False


def test_foreign_icr_commands_are_noticed(logic):
    data = CODEC.encode(IcrCommand(1.0, 0.0, 0.1, 1, True, 0))[1]
    logic.on_frame(can.Message(arbitration_id=0x100, data=data, is_extended_id=False))
    assert logic.summary_counts()['foreign_icr_commands'] == 1


def test_link_state_is_reported(logic):
    logic.bus_state = BusState.DOWN
    assert logic.bus_state.value == 'down'


def test_drive_fault_is_raised_when_its_wheel_set_completes(logic):
    steer = [m for m in log_messages('push_forward.log') if 0x110 <= m.arbitration_id <= 0x113]
    sample = run(logic, steer[:4])[0]  # sample 200, no wheel frames yet
    faulty = [
        can.Message(
            arbitration_id=0x120 + i,
            is_extended_id=False,
            timestamp=0.01,
            data=CODEC.encode(WheelState(i, 0, 0.0, True, i == 2, 200))[1],
        )
        for i in range(4)
    ]
    events = run(logic, faulty)
    assert [e.reason for e in events if isinstance(e, FaultUpdate)] == ['drive fault on wheel 2']
    assert logic.on_command(1.0, 0.0, -0.5, sample.stamp_ns, 1.0).reason == 'robot_fault'


def test_unknown_robot_state_is_a_fault(logic):
    data = bytes.fromhex('0107000000000000')  # state 7: not in the protocol
    events = logic.on_frame(can.Message(arbitration_id=0x140, data=data, is_extended_id=False))
    assert events and 'state 7' in events[0].reason


def test_own_estop_keeps_repeating_when_another_node_latches_too(logic):
    logic.trigger_estop(1.0)
    logic.on_frame(estop_frame(True, 100.0))  # the robot's button as well
    repeats = [f for k in range(1, 31) for f in logic.tick(1.0 + k * 0.01) if f[0] == 0x001]
    assert len(repeats) == 3 and all(CODEC.decode(*f).source_node_id == 16 for f in repeats)
    done, _, frames = logic.reset_estop(2.0, bus_now_s=101.0)
    assert done and CODEC.decode(*frames[0]).latched is False
