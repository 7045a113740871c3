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

"""ICR command -> wheel setpoints: each wheel rolls without side slip about the ICR."""

import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.kinematics import fold_steer_angle, wheel_setpoints
from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest

GEOMETRY = RobotGeometry()


def test_fold_keeps_angles_within_quarter_turn():
    folded, sign = fold_steer_angle(np.array([0.0, 1.0, 2.0, -2.0, math.pi]))
    np.testing.assert_allclose(folded, [0.0, 1.0, 2.0 - math.pi, -2.0 + math.pi, 0.0])
    np.testing.assert_array_equal(sign, [1, 1, -1, -1, -1])


def test_straight_forward_at_full_ratio():
    setpoints = wheel_setpoints(1.0, 0.0, -1.0, 0.5, GEOMETRY)
    np.testing.assert_allclose(setpoints.steer_angle_rad, np.zeros(4))
    np.testing.assert_allclose(setpoints.axis_speed_m_s, np.full(4, 0.5))
    np.testing.assert_allclose(setpoints.wheel_speed_m_s, np.full(4, 0.5))
    assert setpoints.velocity_m_s == pytest.approx(0.5)


def test_stopped_command_still_points_the_wheels_at_the_icr():
    radius = 2.0
    icr_x, icr_z = radius / math.hypot(radius, 1), 1 / math.hypot(radius, 1)
    setpoints = wheel_setpoints(icr_x, icr_z, 0.0, 0.5, GEOMETRY)
    np.testing.assert_array_equal(setpoints.wheel_speed_m_s, np.zeros(4))
    assert np.all(np.abs(setpoints.steer_angle_rad) > 0)


@given(st.floats(0.0, math.pi), st.floats(-1.0, 1.0))
def test_no_side_slip_and_speed_limit(angle, ratio):
    icr_x, icr_z = math.cos(angle), math.sin(angle)
    setpoints = wheel_setpoints(icr_x, icr_z, ratio, 0.5, GEOMETRY)
    v, w = setpoints.velocity_m_s, setpoints.yaw_rate_rad_s
    beta = setpoints.steer_angle_rad
    assert np.all(np.abs(beta) <= math.pi / 2 + 1e-12)
    u = np.stack([np.cos(beta), np.sin(beta)])
    n = np.stack([-np.sin(beta), np.cos(beta)])
    axis_velocity = np.stack([v - w * GEOMETRY.y, w * GEOMETRY.x])
    contact = np.stack([GEOMETRY.x, GEOMETRY.y]) + GEOMETRY.d * n
    contact_velocity = np.stack([v - w * contact[1], w * contact[0]])
    np.testing.assert_allclose(np.sum(axis_velocity * n, axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(contact_velocity * n, axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        np.sum(axis_velocity * u, axis=0), setpoints.axis_speed_m_s, atol=1e-12
    )
    np.testing.assert_allclose(
        np.sum(contact_velocity * u, axis=0), setpoints.wheel_speed_m_s, atol=1e-12
    )
    assert np.max(np.abs(setpoints.axis_speed_m_s)) <= 0.5 * abs(ratio) + 1e-12
