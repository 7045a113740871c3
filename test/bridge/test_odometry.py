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

"""Wheel joints and odometry: encoder unwrapping, the sample clock, gaps and outages."""

import math

from azimut_force_guide.bridge.odometry import WheelOdometry
from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.protocol.assembly import Sample, WheelSet
from azimut_force_guide.protocol.messages import SteerState, WheelState
import numpy as np
import pytest

COUNTS_PER_REV = 60000
RADIUS_M = 0.0762
SPEED_M_S = 0.5  # straight ahead, every wheel


def sample_and_wheels(counter, encoder_counts, stamp_s):
    steer = tuple(SteerState(i, 0.0, 0.0, 0.0, True, False, False, counter) for i in range(4))
    wheels = tuple(
        WheelState(i, encoder_counts, SPEED_M_S, True, False, counter) for i in range(4)
    )
    wheel_set = WheelSet(counter, wheels, stamp_s)
    return Sample(counter, steer, stamp_s, wheel_set), wheel_set


@pytest.fixture
def odometry():
    return WheelOdometry(RobotGeometry(), 100.0, RADIUS_M, COUNTS_PER_REV)


def feed(odometry, counter, counts, stamp_s):
    sample, wheels = sample_and_wheels(counter, counts, stamp_s)
    odometry.take(wheels)
    return odometry.update(sample, wheels)


def test_encoders_unwrap_across_the_int32_limit(odometry):
    feed(odometry, 0, 2**31 - 100, 0.0)
    feed(odometry, 1, -(2**31) + 50, 0.01)
    np.testing.assert_allclose(odometry.position_rad, 150 * 2 * math.pi / COUNTS_PER_REV)
    np.testing.assert_allclose(odometry.velocity_rad_s, SPEED_M_S / RADIUS_M)


def test_pose_integrates_over_counter_periods_not_stamps(odometry):
    feed(odometry, 0, 0, 0.0)
    update = feed(odometry, 1, 0, 5.0)  # received 5 s later: one period of motion still
    assert update.pose.x_m == pytest.approx(SPEED_M_S * 0.01, rel=1e-9)
    update = feed(odometry, 4, 0, 5.01)  # two samples lost: three periods
    assert update.pose.x_m == pytest.approx(SPEED_M_S * 0.04, rel=1e-9)


def test_a_long_silence_is_not_integrated(odometry):
    feed(odometry, 0, 0, 0.0)
    update = feed(odometry, 20, 0, 0.2)
    assert update.pose.x_m == 0.0
    assert feed(odometry, 21, 0, 0.21).pose.x_m == pytest.approx(SPEED_M_S * 0.01)


def test_a_sample_is_integrated_once(odometry):
    feed(odometry, 0, 0, 0.0)
    sample, wheels = sample_and_wheels(1, 0, 0.01)
    assert odometry.update(sample, wheels) is not None
    assert odometry.update(sample, wheels) is None


def test_restart_keeps_the_pose_and_does_not_bridge_the_outage(odometry):
    feed(odometry, 0, 0, 0.0)
    feed(odometry, 1, 0, 0.01)
    odometry.restart()
    update = feed(odometry, 2, 0, 3.0)
    assert update.pose.x_m == pytest.approx(SPEED_M_S * 0.01)
