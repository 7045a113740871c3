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

"""Plausibility: range, jumps per elapsed period, and a stuck torque, each on its wheel."""

import math

from azimut_force_guide.guide.plausibility import PlausibilityLimits, SensorPlausibility
import numpy as np
import pytest

ZERO = np.zeros(4)


@pytest.fixture
def check():
    return SensorPlausibility(PlausibilityLimits()).check


@pytest.mark.parametrize(('torque', 'ok'), [(15.0, True), (15.001, False), (-15.001, False)])
def test_torque_range(check, torque, ok):
    assert (check(np.array([0.0, 0.0, torque, 0.0]), ZERO) == '') is ok


def test_the_wire_full_scale_is_out_of_range_and_names_the_wheel(check):
    assert check(np.array([32.767, 0.0, 0.0, 0.0]), ZERO) == (
        'DEA torque beyond +-15 N m on front_left'
    )


@pytest.mark.parametrize(
    ('angle', 'ok'), [(math.pi / 2 + 0.049, True), (3.28, False), (-1.63, False)]
)
def test_steer_angle_beyond_the_mechanical_stop(check, angle, ok):
    assert (check(ZERO, np.array([0.0, angle, 0.0, 0.0])) == '') is ok


def test_jumps_are_judged_per_elapsed_period(check):
    check(ZERO, ZERO)
    assert check(np.full(4, 4.9), ZERO) == ''  # 5 N m per 10 ms at most
    assert 'jumped by more than 5 N m' in check(np.full(4, -0.2), ZERO)
    # Two periods (a sample lost in between): twice the change is possible.
    assert check(np.full(4, 9.7), ZERO, periods=2) == ''
    assert 'steer angle jumped by more than 0.1 rad' in check(np.full(4, 9.7), np.full(4, 0.11))


def test_the_condition_clears_with_the_next_plausible_sample(check):
    check(ZERO, ZERO)
    assert check(np.full(4, 6.0), ZERO)
    assert check(np.full(4, 6.001), ZERO) == ''


def test_a_torque_reading_that_never_changes_is_stuck():
    plausibility = SensorPlausibility(PlausibilityLimits(stuck_samples=100))
    noise = np.array([0.0, 0.001, 0.0, 0.0])
    conditions = [plausibility.check(0.5 + noise * (k % 2), ZERO) for k in range(100)]
    # Wheels 0, 2 and 3 read 0.5 N m a hundred times in a row; wheel 1 moves by an LSB.
    assert conditions[:99] == [''] * 99
    assert conditions[99] == (
        'DEA torque stuck (the same reading 100 samples in a row) on '
        'front_left, rear_right, front_right'
    )
    assert plausibility.check(np.array([0.501, 0.5, 0.501, 0.501]), ZERO) == ''


def test_the_stuck_check_can_be_switched_off():
    plausibility = SensorPlausibility(PlausibilityLimits(stuck_samples=0))
    assert all(plausibility.check(ZERO, ZERO) == '' for _ in range(1000))


def test_restart_forgets_the_previous_sample(check):
    plausibility = SensorPlausibility(PlausibilityLimits())
    plausibility.check(ZERO, ZERO)
    plausibility.restart()
    assert plausibility.check(np.full(4, 10.0), ZERO) == ''


# ---------------------------------------------------------------- wheel speeds
def speeds_check(plausibility, speeds, periods=1, rates=ZERO):
    return plausibility.check(ZERO, ZERO, periods, rates, False, speeds)


def test_a_wheel_speed_jump_is_judged_per_elapsed_period():
    plausibility = SensorPlausibility(PlausibilityLimits())
    # 40 m/s^2 over a 10 ms period: 0.4 m/s at most between two samples.
    assert speeds_check(plausibility, [0.0, 0.0, 0.0, 0.0]) == ''
    assert speeds_check(plausibility, [0.0, 0.399, 0.0, -0.399]) == ''
    assert speeds_check(plausibility, [0.0, 0.8, 0.0, -0.399]) == (
        'wheel speed jumped by more than 0.4 m/s since the last sample on rear_left (its '
        'steering counted)'
    )
    # Two periods (a sample lost in between): twice the change is possible.
    assert speeds_check(plausibility, [0.0, 1.599, 0.0, -0.399], periods=2) == ''
    assert 'front_left, front_right' in speeds_check(plausibility, [-0.5, 1.599, 0.0, 0.1])


def test_a_steering_module_rolls_its_wheel_and_that_is_no_jump():
    # Steering about an offset contact rolls the wheel by -d_i beta_dot_i: a module reversing
    # from 5 to -5 rad/s changes front_left's reading by 0.875 m/s (d = 0.0875 m), with the
    # steering axis's own speed unchanged.
    plausibility = SensorPlausibility(PlausibilityLimits())
    turning = np.array([5.0, 0.0, 0.0, 0.0])
    assert speeds_check(plausibility, [0.2, 0.2, 0.2, 0.2], rates=turning) == ''
    assert speeds_check(plausibility, [1.075, 0.2, 0.2, 0.2], rates=-turning) == ''
    # The same readings without the steering that explains them are a jump.
    plausibility = SensorPlausibility(PlausibilityLimits())
    assert speeds_check(plausibility, [0.2, 0.2, 0.2, 0.2], rates=-turning) == ''
    assert 'front_left' in speeds_check(plausibility, [1.075, 0.2, 0.2, 0.2], rates=-turning)


def test_the_review_s_wheel_speed_glitch_is_a_fault_on_both_of_its_edges():
    # A one-sample 2.9 m/s glitch on one wheel (the review's probe over DDS moved the
    # command to -0.71 m/s through the inertia compensation).
    plausibility = SensorPlausibility(PlausibilityLimits())
    results = [
        speeds_check(plausibility, [0.5, 0.5 + glitch, 0.5, 0.5]) for glitch in (0, 2.9, 0, 0)
    ]
    assert [bool(r) for r in results] == [False, True, True, False]


def test_a_sample_without_wheel_speeds_or_steer_rates_ends_the_comparison():
    plausibility = SensorPlausibility(PlausibilityLimits())
    speeds_check(plausibility, [0.0] * 4)
    assert speeds_check(plausibility, None) == ''
    assert speeds_check(plausibility, [1.0] * 4) == ''
    assert speeds_check(plausibility, [2.0] * 4, rates=None) == ''
    assert speeds_check(plausibility, [3.0] * 4) == ''
    plausibility.restart()
    assert speeds_check(plausibility, [4.0] * 4) == ''
    with pytest.raises(ValueError):
        speeds_check(plausibility, [4.0] * 3)


def test_at_1_khz_a_wheel_speed_may_move_by_its_noise_floor():
    # 40 m/s^2 over 1 ms is 0.04 m/s, five encoder counts: the readings' own noise (a count
    # or two, a steer rate a sample off) gets 0.1 m/s whatever the rate.
    plausibility = SensorPlausibility(PlausibilityLimits(rate_hz=1000.0))
    assert speeds_check(plausibility, [0.5] * 4) == ''
    assert speeds_check(plausibility, [0.599, 0.5, 0.401, 0.5]) == ''
    assert speeds_check(plausibility, [0.701, 0.5, 0.401, 0.5]) == (
        'wheel speed jumped by more than 0.1 m/s since the last sample on front_left (its '
        'steering counted)'
    )
    # Ten samples lost (counted): the acceleration bound, 0.44 m/s over 11 ms, is above it.
    assert speeds_check(plausibility, [1.14, 0.5, 0.401, 0.5], periods=11) == ''


def test_the_wheel_speed_limit_is_a_parameter():
    plausibility = SensorPlausibility(PlausibilityLimits(max_wheel_accel_m_s2=100.0))
    speeds_check(plausibility, [0.0] * 4)
    assert speeds_check(plausibility, [0.999, 0.0, 0.0, 0.0]) == ''
    assert speeds_check(plausibility, [2.0, 0.0, 0.0, 0.0]).startswith('wheel speed jumped')


# ---------------------------------------------------------------- steer rates
def steering(rates, angles, periods=None, plausibility=None, counted=False):
    """Feed samples of (rates, angles), wheel 0 as given, the others at rest; the last result."""
    plausibility = plausibility or SensorPlausibility(PlausibilityLimits())
    result = ''
    for k, (rate, angle) in enumerate(zip(rates, angles, strict=True)):
        step = 1 if periods is None else periods[k]
        result = plausibility.check(
            ZERO, [angle, 0.0, 0.0, 0.0], step, [rate, 0.0, 0.0, 0.0], counted
        )
    return result


def test_a_steer_rate_the_angles_show_is_plausible():
    # Steering at 1.5 rad/s, the angle advancing 15 mrad a period: residuals of zero.
    rates = [0.0] + [1.5] * 30
    angles = [0.0] + [0.015 * k for k in range(1, 31)]
    # The first period is a step of the rate: half of it (0.75 rad/s) in one period, a tenth
    # of that on the window's mean.
    assert steering(rates, angles) == ''


def test_a_steer_rate_the_angles_do_not_show_is_a_fault_once_its_mean_is_beyond():
    # The wheel stands still; its rate reads 1.2 rad/s: residuals of 0.6 then 1.2 a period.
    # The mean of ten is 1.14 > 1.0 on the tenth period (0.6 + 9 x 1.2 = 11.4), and on the
    # ninth it has only nine.
    rates = [0.0] + [1.2] * 10
    angles = [0.0] * 11
    assert steering(rates[:10], angles[:10]) == ''
    result = steering(rates, angles)
    assert result == (
        'steer rate disagrees with the steer angle (mean over 0.1 s beyond 1 rad/s) on '
        'front_left'
    )


def test_a_steer_rate_within_the_tolerance_is_no_fault():
    # 1.0 rad/s of error on the mean is the tolerance itself: not beyond it.
    rates = [0.0] + [1.0] * 30
    assert steering(rates, [0.0] * 31) == ''


def test_a_steer_rate_faster_than_any_angle_may_change_is_a_fault_at_once():
    result = SensorPlausibility(PlausibilityLimits()).check(ZERO, ZERO, 1, [0, 0, 12.0, 0])
    assert result == 'steer rate reading beyond +-10 rad/s on rear_right'


def test_lost_samples_the_counter_tells_are_compared_over_their_gap():
    # A wheel standing still that reads 1.2 rad/s, every fifth period spanning two (a lost
    # sample): judged across the gaps as across single periods, it faults on the tenth.
    rates = [0.0] + [1.2] * 40
    periods = [1] + [2 if k % 5 == 0 else 1 for k in range(1, 41)]
    assert 'steer rate disagrees' in steering(rates, [0.0] * 41, periods, counted=True)
    # A wheel turning at 3 rad/s, as its rate says, every other sample after a lost one: the
    # advance over a gap of two is two periods' worth (taken as one period's, the mean
    # residual would be 1.5 rad/s), and nothing disagrees.
    periods = [1] + [2 if k % 2 == 0 else 1 for k in range(1, 41)]
    angles = [-0.9]
    for gap in periods[1:]:
        angles.append(angles[-1] + 0.03 * gap)
    assert steering([3.0] * 41, angles, periods, counted=True) == ''


def test_a_gap_only_the_stamps_tell_restarts_the_steer_rate_comparison():
    # Receive stamps a few ms late round to 2 periods with nothing lost: compared over two,
    # a wheel steering at 6 rad/s every period would read 3 rad/s of residual on them.
    periods = [1] + [2 if k % 2 == 0 else 1 for k in range(1, 41)]
    angles = [0.06 * k - 1.0 for k in range(41)]
    assert steering([6.0] * 41, angles, periods) == ''
    assert 'steer rate disagrees' in steering([6.0] * 41, angles, periods, counted=True)


def test_a_gap_as_long_as_the_window_restarts_the_steer_rate_comparison():
    # The window is 10 periods: a gap of 10 says nothing of the rate between its ends.
    rates = [0.0] + [1.2] * 40
    periods = [1] + [10 if k % 5 == 0 else 1 for k in range(1, 41)]
    assert 'steer rate disagrees' not in steering(rates, [0.0] * 41, periods, counted=True)


def test_the_steer_rate_window_is_a_time():
    # At 1 kHz the window is 100 periods: a rate step seen in one period (0.87 rad/s of
    # residual, as the bench's resampled trial has) is a hundredth of that on the mean. (No
    # stuck-torque check: the torques are zeros all along.)
    fast = SensorPlausibility(PlausibilityLimits(rate_hz=1000.0, stuck_samples=0))
    rates = [0.0] + [1.74] * 200
    angles = [0.0] + [1.74e-3 * k for k in range(1, 201)]
    assert steering(rates, angles, plausibility=fast) == ''
    # And the same stuck-at-1.2 reading faults after 100 periods, not 10.
    fast = SensorPlausibility(PlausibilityLimits(rate_hz=1000.0, stuck_samples=0))
    assert steering([0.0] + [1.2] * 99, [0.0] * 100, plausibility=fast) == ''
    assert steering([1.2], [0.0], plausibility=fast) != ''


def test_a_steer_rate_disagreement_clears_once_it_leaves_the_window():
    # A wheel at rest reading 1.2 rad/s faults on its tenth period (0.6 + 9 x 1.2 = 11.4 on
    # the window's sum). The reading back at 0: 0.6 then 0 a period come in, 0.6 and 1.2 go
    # out (11.4, 10.2: beyond 10 still), then 1.2 more goes out (9.0): clear.
    plausibility = SensorPlausibility(PlausibilityLimits())
    assert steering([0.0] + [1.2] * 10, [0.0] * 11, plausibility=plausibility)
    assert steering([0.0], [0.0], plausibility=plausibility)
    assert steering([0.0], [0.0], plausibility=plausibility)
    assert steering([0.0], [0.0], plausibility=plausibility) == ''
