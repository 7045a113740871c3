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
