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

"""What holds the robot: each condition holds while its cause is there, and only then."""

import dataclasses
import math

from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.bridge.faults import RobotFaults, SampleLoss, WheelSpeedCheck
from azimut_force_guide.protocol.assembly import Sample, WheelSet
from azimut_force_guide.protocol.messages import RobotState, RobotStatus, SteerState, WheelState
import pytest


def sample(counter, steer_fault=(), disabled=(), at_limit=()):
    steer = tuple(
        SteerState(i, 0.0, 0.0, 0.0, i not in disabled, i in steer_fault, i in at_limit, counter)
        for i in range(4)
    )
    return Sample(counter, steer, 0.0)


def wheels(counter, drive_fault=()):
    states = tuple(WheelState(i, 0, 0.0, True, i in drive_fault, counter) for i in range(4))
    return WheelSet(counter, states, 0.0)


# One encoder count is 1 mm of rolling here (radius 1000 / (2 pi) mm, 1000 counts a turn).
RADIUS_M = 1.0 / (2 * math.pi)


def speed_check(window=10, max_gap_periods=6):
    return WheelSpeedCheck(
        100.0, RADIUS_M, 1000, tolerance_m_s=0.05, window=window, max_gap_periods=max_gap_periods
    )


@pytest.fixture
def faults():
    loss = SampleLoss(window=100, max_fraction=0.05)
    return RobotFaults(
        loss,
        foreign_hold_s=1.0,
        speeds=speed_check(),
        wheel_timeout_samples=5,
        status_timeout_s=0.35,
    )


def rolling(counter, counts, speeds, stamp_s=None):
    """Make a wheel set received at counter x 10 ms (100 Hz) unless stamped otherwise."""
    states = tuple(
        WheelState(i, c, v, True, False, counter % 256)
        for i, (c, v) in enumerate(zip(counts, speeds, strict=True))
    )
    return WheelSet(counter % 256, states, counter * 0.01 if stamp_s is None else stamp_s)


def test_nothing_holds_a_healthy_robot(faults):
    faults.on_sample(sample(0), 0.0)
    faults.on_wheels(wheels(0))
    faults.on_status(RobotStatus(1, RobotState.RUNNING, 0, 25.0, 0), 0.0, 0.0)
    assert not faults.update(0.0) and faults.reason == ''


def test_a_silent_robot_status_holds_once_one_has_come(faults):
    running = RobotStatus(1, RobotState.RUNNING, 0, 25.0, 0)
    assert not faults.update(10.0)  # none yet (a robot without one is the stale check's)
    faults.on_status(running, 10.0, 10.0)
    assert not faults.update(10.35) and faults.reason == ''
    assert faults.update(10.36)
    assert faults.reason == "no ROBOT_STATUS for more than 0.35 s: the robot's state unknown"
    assert not faults.update(11.0)  # the same words while it lasts
    faults.on_status(dataclasses.replace(running, counter=1), 11.0, 11.0)
    assert faults.update(11.0) and faults.reason == ''
    faults.on_unreadable_status(11.1)  # a frame came: the robot is not silent, but unread
    assert faults.update(11.2) and 'unreadable' in faults.reason
    assert 'no ROBOT_STATUS' not in faults.reason


def test_the_same_robot_status_frame_again_is_no_sign_of_life(faults):
    # A gateway repeating its cached frame (the robot's status module dead behind it): the
    # counter stands still, and the robot's state is as unknown as with no frame at all.
    running = RobotStatus(1, RobotState.RUNNING, 0, 25.0, 7)
    faults.on_status(running, 10.0, 10.0)
    for k in range(1, 5):
        faults.on_status(running, 10.0 + 0.1 * k, 10.0 + 0.1 * k)
    assert faults.update(10.4) and 'no ROBOT_STATUS for more than 0.35 s' in faults.reason
    faults.on_status(dataclasses.replace(running, counter=8), 10.5, 10.5)  # the robot again
    assert faults.update(10.5) and faults.reason == ''


def test_another_robot_status_frame_with_the_same_counter_is_a_second_sender(faults):
    # A forged "running" between the robot's own frames had cleared the hold of its fault.
    faults.on_status(RobotStatus(1, RobotState.FAULT, 3, 25.0, 7), 10.0, 10.0)
    assert faults.update(10.0) and faults.reason == 'robot reports fault (fault code 3)'
    faults.on_status(RobotStatus(1, RobotState.RUNNING, 0, 25.0, 7), 10.05, 10.05)
    faults.update(10.05)
    assert 'or one ROBOT_STATUS counter' in faults.reason
    # Held for foreign_hold_s (1 s) after the last conflict, whatever the frames say since.
    faults.on_status(RobotStatus(1, RobotState.RUNNING, 0, 25.0, 8), 10.1, 10.1)
    faults.update(11.04)
    assert 'or one ROBOT_STATUS counter' in faults.reason
    faults.on_status(RobotStatus(1, RobotState.RUNNING, 0, 25.0, 9), 11.06, 11.06)
    assert faults.update(11.06) and faults.reason == ''


def test_after_a_link_down_robot_status_is_awaited_from_the_first_sample(faults):
    faults.on_status(RobotStatus(1, RobotState.RUNNING, 0, 25.0, 0), 10.0, 10.0)
    faults.on_bus_state(BusState.DOWN, 'No such device')
    faults.on_bus_state(BusState.ACTIVE)
    # The last status is 10 s old, but the outage is not the robot's silence: nothing yet.
    assert not faults.update(20.0) and faults.reason == ''
    faults.on_sample(Sample(0, sample(0).steer, 20.0), 20.0)
    assert not faults.update(20.3)
    # No status within the timeout of the first sample after: the robot's state is unknown.
    assert faults.update(20.4) and 'no ROBOT_STATUS for more than 0.35 s' in faults.reason
    faults.on_status(RobotStatus(1, RobotState.RUNNING, 0, 25.0, 1), 20.45, 20.45)
    assert faults.update(20.45) and faults.reason == ''


@pytest.mark.parametrize('outage', [False, True], ids=['from the start', 'after a link down'])
def test_a_robot_that_never_sent_robot_status_is_held_from_its_first_sample(faults, outage):
    # The protocol has the robot send it at 10 Hz: never one is its state unknown, as after
    # one that stopped coming (a status module dead since power-up).
    if outage:
        faults.on_bus_state(BusState.DOWN, 'No such device')
        faults.on_bus_state(BusState.ACTIVE)
    faults.on_sample(Sample(0, sample(0).steer, 20.0), 20.0)
    assert not faults.update(20.34) and faults.reason == ''
    assert faults.update(20.36)
    assert faults.reason == "no ROBOT_STATUS for more than 0.35 s: the robot's state unknown"


def test_steering_and_drive_bits_hold_while_set(faults):
    faults.on_sample(sample(0, steer_fault=(1,)), 0.0)
    faults.on_wheels(wheels(0, drive_fault=(3,)))
    assert faults.update(0.0)
    assert faults.reason == 'steering fault on wheel 1; drive fault on wheel 3'
    faults.on_sample(sample(1), 0.0)
    faults.on_wheels(wheels(1))
    assert faults.update(0.01) and faults.reason == ''


def test_disabled_and_at_limit_steering_modules_are_named_but_hold_nothing(faults):
    faults.on_sample(sample(0, disabled=(0, 2), at_limit=(3,)), 0.0)
    assert faults.steering_disabled == (0, 2) and faults.steering_at_limit == (3,)
    assert faults.reason == ''
    faults.on_sample(sample(1), 0.0)
    assert faults.steering_disabled == () == faults.steering_at_limit


@pytest.mark.parametrize(
    ('state', 'reason'),
    [
        (RobotState.FAULT, 'robot reports fault (fault code 2)'),
        (RobotState.ESTOP, 'robot reports estop (fault code 2)'),
        (9, 'robot reports state 9 (fault code 2)'),
        (RobotState.RUNNING, 'robot reports running (fault code 2)'),
        (RobotState.IDLE, 'robot reports idle (fault code 2)'),
    ],
)
def test_robot_status_other_than_idle_or_running_or_with_a_fault_code_holds(
    faults, state, reason
):
    faults.on_status(RobotStatus(1, state, 2, 25.0, 0), 0.0, 0.0)
    faults.update(0.0)
    assert faults.reason == reason


@pytest.mark.parametrize('state', [BusState.BUS_OFF, BusState.DOWN])
def test_a_bus_that_cannot_carry_frames_holds(faults, state):
    faults.on_bus_state(state, 'why')
    faults.update(0.0)
    assert faults.reason == f'CAN bus {state.value}: why'
    faults.on_bus_state(BusState.ACTIVE)
    faults.update(0.0)
    assert faults.reason == ''


def test_warning_and_passive_do_not_hold(faults):
    for state in (BusState.WARNING, BusState.PASSIVE):
        faults.on_bus_state(state)
        faults.update(0.0)
        assert faults.reason == ''


@pytest.mark.parametrize(('now_s', 'held'), [(11.0, True), (11.01, False)])
def test_a_foreign_command_holds_for_the_hold_time_after_the_last(faults, now_s, held):
    faults.on_foreign_command(9.0)
    faults.on_foreign_command(10.0)
    faults.update(10.0)
    faults.update(now_s)
    assert ('second master' in faults.reason) is held


def test_losses_within_the_fraction_do_not_hold():
    loss = SampleLoss(window=100, max_fraction=0.05)
    counter = 0
    for k in range(300):
        counter = (counter + (2 if k % 20 == 0 else 1)) % 256  # one lost in twenty: 5 %
        loss.on_sample(counter)
    assert loss.reason == '' and loss.lost == 14  # 14 gaps after the first sample


def test_losses_beyond_the_fraction_hold_until_the_window_forgets_them():
    loss = SampleLoss(window=100, max_fraction=0.05)
    loss.on_sample(0)
    loss.on_sample(7)  # six lost
    held = 'samples lost on the bus: more than 5% of the last 100'
    assert loss.reason == held and loss.lost_in_window == 6
    loss.on_sample(9)  # one more: the same words (a new reason would be a new log line)
    assert loss.reason == held and loss.lost_in_window == 7
    for counter in range(10, 10 + 92):
        loss.on_sample(counter % 256)
    assert loss.reason and loss.lost_in_window == 6  # one lost has left the last 100
    loss.on_sample(102)
    assert loss.reason == '' and loss.lost_in_window == 5


def test_counters_wrap_without_a_loss():
    loss = SampleLoss(window=100, max_fraction=0.05)
    for counter in [254, 255, 0, 1]:
        loss.on_sample(counter)
    assert loss.lost == 0


def test_a_gap_the_counter_cannot_measure_is_not_counted():
    # Half a lap or more behind: a late or repeated sample, not 200 lost ones.
    loss = SampleLoss(window=100, max_fraction=0.05)
    loss.on_sample(10)
    loss.on_sample(5)
    assert loss.lost == 0


def test_the_link_coming_back_is_not_a_loss(faults):
    faults.on_sample(sample(10), 0.0)
    faults.on_bus_state(BusState.DOWN)
    faults.on_bus_state(BusState.ACTIVE)
    faults.on_sample(sample(90), 0.0)
    assert faults.loss.lost == 0


def test_speeds_their_encoders_show_hold_nothing_across_wraps_and_a_lost_set():
    check = speed_check()
    # 0.5 m/s is 5 counts a period; wheels 2 and 3 go through the int32 wrap, both ways.
    start = [0, 100, -(2**31) + 20, 2**31 - 20]
    direction = [1, 1, -1, 1]
    for k in range(300):
        if k == 150:
            continue  # a wheel set lost: two periods between the next and the one before
        moved = [c + 5 * k * d for c, d in zip(start, direction, strict=True)]
        counts = [(c + 2**31) % 2**32 - 2**31 for c in moved]  # int32, as on the wire
        check.on_wheels(rolling(k, counts, [0.5 * d for d in direction]))
        assert check.reason == ''
    assert counts[2] > 0 and counts[3] < 0  # both wrapped


def test_a_speed_its_encoder_does_not_show_holds_after_the_mean_passes_the_tolerance():
    check = speed_check()
    for k in range(20):
        check.on_wheels(rolling(k, [0] * 4, [0.0] * 4))
    # Wheel 2 says 0.2 m/s and its encoder stands still: the mean over 10 periods passes
    # 0.05 m/s on the fourth set that says so (0.1 + 0.2 + 0.2 over 10 is 0.05, not beyond;
    # the first period's mean speed is half 0 m/s).
    held = []
    reasons = []
    for k in range(20, 40):
        check.on_wheels(rolling(k, [0] * 4, [0.0, 0.0, 0.2, 0.0]))
        held.append(bool(check.reason))
        reasons.append(check.reason)
    assert held.index(True) == 3
    assert len(set(reasons[3:])) == 1  # the same words while the same wheels disagree
    assert check.reason == (
        'wheel speed disagrees with the encoder on wheel 2 (mean of 10 samples beyond '
        '0.05 m/s): a speed sensor fault'
    )
    assert check.mean_disagreement_m_s[2] == pytest.approx(0.2)  # a window of them
    # It clears once the window holds only agreeing periods again.
    for k in range(40, 60):
        check.on_wheels(rolling(k, [0] * 4, [0.0] * 4))
    assert check.reason == ''


def test_a_moving_encoder_under_a_speed_of_zero_holds_too():
    check = speed_check(window=1)
    check.on_wheels(rolling(0, [0] * 4, [0.0] * 4))
    check.on_wheels(rolling(1, [0, 0, 0, 3], [0.0] * 4))  # 3 mm in 10 ms: 0.3 m/s
    assert 'on wheel 3 (' in check.reason
    assert check.mean_disagreement_m_s[3] == pytest.approx(-0.3)


def test_sets_a_few_periods_apart_are_judged_over_their_gap():
    check = speed_check(window=1)
    check.on_wheels(rolling(0, [0] * 4, [0.5] * 4))
    check.on_wheels(rolling(3, [15] * 4, [0.5] * 4))  # 15 mm in 3 periods: 0.5 m/s, agreed
    assert check.reason == ''
    check.on_wheels(rolling(9, [915] * 4, [0.5] * 4))  # 6 periods (the longest judged)
    assert 'on wheel 0, 1, 2, 3 (' in check.reason
    assert check.mean_disagreement_m_s[0] == pytest.approx(0.5 - 0.9 / 0.06)


def test_a_gap_longer_than_the_wheel_silent_hold_or_a_restart_is_not_judged():
    check = speed_check(window=1)
    check.on_wheels(rolling(0, [0] * 4, [0.0] * 4))
    check.on_wheels(rolling(7, [900] * 4, [0.0] * 4))  # 7 periods: a silence, not judged
    assert check.reason == ''
    check.restart()
    check.on_wheels(rolling(8, [0] * 4, [0.0] * 4))  # the first after a restart: nothing
    assert check.reason == ''


def test_a_gap_the_stamps_put_a_counter_wrap_further_is_not_judged():
    # Counters 0 then 3, received 2.59 s apart: 259 periods (the counter wraps at 256), an
    # advance no speed of the two sets explains. Judged only where the stamps agree.
    check = speed_check(window=1)
    check.on_wheels(rolling(0, [0] * 4, [0.5] * 4))
    check.on_wheels(rolling(3, [1295] * 4, [0.5] * 4, stamp_s=2.59))  # 259 x 5 counts
    assert check.reason == '' and check.mean_disagreement_m_s == []
    # Half a period of jitter is no reason to skip: 3 periods received 35 ms apart, judged.
    check.on_wheels(rolling(6, [1295] * 4, [0.0] * 4, stamp_s=2.625))
    assert 'on wheel 0, 1, 2, 3 (' in check.reason


def test_a_gap_judged_needs_a_period():
    with pytest.raises(ValueError, match='max_gap_periods 0'):
        speed_check(max_gap_periods=0)


def test_a_drifting_speed_holds_though_its_sets_come_one_in_three(faults):
    # A module that delivers one wheel set in three (its other frames lost, or sent at a
    # third of the rate) passes the wheel-silent hold (5 samples here); its speed reading
    # drifts while the encoder stands still: the inertia compensation would read a push.
    held = ''
    for counter in range(0, 120):
        faults.on_sample(sample(counter), 0.0)
        if counter % 3 == 0:
            drift = 0.5 * max(counter - 30, 0) * 0.01  # 0.5 m/s^2 from the 30th sample
            faults.on_wheels(rolling(counter, [0] * 4, [0.0, 0.0, drift, 0.0]))
        if faults.update(0.0):
            held = faults.reason
    assert held.startswith('wheel speed disagrees with the encoder on wheel 2 (')


def test_a_speed_sensor_fault_holds_the_robot(faults):
    faults.on_wheels(rolling(0, [0] * 4, [0.0] * 4))
    for k in range(1, 12):
        faults.on_wheels(rolling(k, [0] * 4, [0.3, 0.0, 0.0, 0.0]))
    assert faults.update(0.0)
    assert 'wheel speed disagrees with the encoder on wheel 0' in faults.reason


def test_samples_without_their_wheel_sets_hold_once_more_than_the_timeout(faults):
    # Nothing holds before any wheel set came (a robot that sends none has no wheel data).
    faults.on_sample(sample(0), 0.0)
    assert not faults.update(0.0)
    faults.on_wheels(wheels(0))
    for counter in range(1, 6):  # five samples (the fixture's timeout) without a wheel set
        faults.on_sample(sample(counter), 0.0)
        assert not faults.update(0.0)
    faults.on_sample(sample(6), 0.0)
    assert faults.update(0.0)
    assert faults.reason == 'no complete WHEEL_STATE set for more than 5 samples'
    faults.on_sample(sample(7), 0.0)
    assert not faults.update(0.0)  # the same words: not a change
    faults.on_wheels(wheels(6))
    assert faults.update(0.0) and faults.reason == ''


def test_after_a_link_down_wheel_sets_are_awaited_from_the_first_sample(faults):
    faults.on_wheels(wheels(0))
    for counter in range(1, 6):
        faults.on_sample(sample(counter), 0.0)
    faults.on_bus_state(BusState.DOWN, 'unplugged')
    faults.on_bus_state(BusState.ACTIVE)
    # The five samples before the outage do not count; five after it pass, the sixth holds.
    for counter in range(6, 11):
        faults.on_sample(sample(counter), 0.0)
        assert not faults.update(0.0)
    faults.on_sample(sample(11), 0.0)
    assert faults.update(0.0)
    assert faults.reason == 'no complete WHEEL_STATE set for more than 5 samples'


@pytest.mark.parametrize('outage', [False, True], ids=['from the start', 'after a link down'])
def test_a_robot_that_never_sent_wheel_sets_is_held_from_its_first_samples(faults, outage):
    # Its drive fault bits and speeds are unknown from the start as after a silence.
    if outage:
        faults.on_bus_state(BusState.DOWN, 'unplugged')
        faults.on_bus_state(BusState.ACTIVE)
    for counter in range(5):
        faults.on_sample(sample(counter), 0.0)
        assert not faults.update(0.0)
    faults.on_sample(sample(5), 0.0)
    assert faults.update(0.0)
    assert faults.reason == 'no complete WHEEL_STATE set for more than 5 samples'
