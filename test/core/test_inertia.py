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

"""Inertia compensation: Mode-1 odometry, the mass band, the delayed accelerations."""

import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.inertia import (
    AccelerationObserver,
    band_compensation,
    lag_band_compensation,
    mode1_chassis_rates,
)
from azimut_force_guide.core.kinematics import wheel_setpoints
import numpy as np
import pytest

GEOMETRY = RobotGeometry()


def test_straight_wheels_rolling_alike_give_the_forward_speed_and_no_yaw():
    v, w = mode1_chassis_rates(np.zeros(4), np.zeros(4), np.full(4, 0.3), GEOMETRY)
    assert v == pytest.approx(0.3, abs=1e-12)
    assert w == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(('icr_x', 'icr_z'), [(-0.8, 0.6), (0.6, 0.8), (-1.0, 0.0)])
def test_the_setpoints_of_a_mode1_twist_give_that_twist_back(icr_x, icr_z):
    norm = math.hypot(icr_x, icr_z)
    setpoints = wheel_setpoints(icr_x / norm, icr_z / norm, 0.5, 0.5, GEOMETRY)
    v, w = mode1_chassis_rates(
        setpoints.steer_angle_rad, np.zeros(4), setpoints.wheel_speed_m_s, GEOMETRY
    )
    assert v == pytest.approx(setpoints.velocity_m_s, abs=1e-12)
    assert w == pytest.approx(setpoints.yaw_rate_rad_s, abs=1e-12)


def test_a_steering_wheel_swings_its_contact_and_the_fit_removes_it():
    # At rest, wheel 0 steering at 1 rad/s moves its contact by -d beta_dot along u: the wheel
    # reads that speed, the chassis does not move.
    rate = np.array([1.0, 0.0, 0.0, 0.0])
    speeds = -GEOMETRY.d * rate
    assert mode1_chassis_rates(np.zeros(4), rate, speeds, GEOMETRY) == pytest.approx((0, 0))


def test_wheels_all_sideways_leave_the_twist_undetermined():
    assert mode1_chassis_rates(np.full(4, math.pi / 2), np.zeros(4), np.zeros(4), GEOMETRY) == (
        0.0,
        0.0,
    )


@pytest.mark.parametrize(
    ('sensed', 'accel', 'expected', 'mass'),
    [
        (20.0, -0.5, 0.0, 40.0),  # a braking 40 kg robot, hands off: explained away
        (40.0, -0.5, 40.0 - 69.0 * 0.5, 69.0),  # heavier than the band: the rest stays
        (10.0, -0.5, 0.0, 20.0),
        (-10.0, 0.5, 0.0, 20.0),
        (5.0, 0.5, 5.0 + 10.0 * 0.5, 10.0),  # pushing while accelerating: lightest mass
        (7.0, 0.0, 7.0, 10.0),
    ],
)
def test_the_band_takes_the_force_as_close_to_zero_as_a_plausible_mass_can(
    sensed, accel, expected, mass
):
    compensated, used = band_compensation(sensed, accel, 10.0, 69.0)
    assert compensated == pytest.approx(expected)
    assert used == pytest.approx(mass)


def test_a_band_of_one_mass_is_a_fixed_compensation():
    assert band_compensation(3.0, 0.2, 35.0, 35.0) == pytest.approx((3.0 + 7.0, 35.0))


def test_constant_acceleration_comes_out_through_the_lag():
    dt, lag, accel = 0.01, 0.05, 0.4
    pole = math.exp(-dt / lag)
    observer = AccelerationObserver(lag, dt)
    outputs = [observer.step(accel * k * dt, -accel * k * dt) for k in range(50)]
    # The first sample has no predecessor (zero acceleration), then a first-order rise.
    for k, (a_x, alpha) in enumerate(outputs):
        expected = accel * (1.0 - pole**k)
        assert a_x == pytest.approx(expected, abs=1e-12)
        assert alpha == pytest.approx(-expected, abs=1e-12)


def test_without_a_lag_the_acceleration_is_the_difference_quotient():
    observer = AccelerationObserver(0.0, 0.01)
    observer.step(0.10, 0.0)
    assert observer.step(0.13, 0.02) == pytest.approx((3.0, 2.0))
    observer.reset()
    assert observer.step(5.0, 5.0) == (0.0, 0.0)


@pytest.mark.parametrize(
    ('sensed', 'accel_a', 'accel_b', 'expected'),
    [
        (20.0, -0.5, -0.5, 0.0),  # both lags explain it
        (40.0, -0.1, -0.5, 40.0 - 69.0 * 0.5),  # the longer lag explains more
        (5.0, 0.2, -0.2, 0.0),  # the two explanations bracket zero
        (5.0, 0.0, 0.0, 5.0),  # no motion, nothing to explain
    ],
)
def test_two_lags_explain_away_whatever_either_can(sensed, accel_a, accel_b, expected):
    assert lag_band_compensation(sensed, accel_a, accel_b, 10.0, 69.0) == pytest.approx(expected)
