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

"""Velocity ratio: m_max from the wheel-speed limit, and saturation."""

import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.icr import icr_to_twist
from azimut_force_guide.core.velocity_ratio import (
    axis_speed_per_rate,
    max_rate,
    speed_cap_m_s,
    velocity_ratio,
)
from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest

GEOMETRY = RobotGeometry()


def axis_speeds(v, w, geometry=GEOMETRY):
    """Speed of each steering axis for a chassis twist, straight from rigid-body kinematics."""
    return np.hypot(v - w * geometry.y, w * geometry.x)


@pytest.mark.parametrize('angle', [0.0, 0.3, 1.0, math.pi / 2, 2.5])
def test_at_ratio_one_the_fastest_axis_moves_at_max_speed(angle):
    icr_x, icr_z = math.cos(angle), math.sin(angle)
    m_max = max_rate(icr_x, icr_z, 0.5, GEOMETRY)
    v, w = icr_to_twist(icr_x, icr_z, 1.0 * m_max)
    assert axis_speeds(v, w).max() == pytest.approx(0.5, rel=1e-12)


def test_straight_line_m_max_is_max_speed():
    assert max_rate(1.0, 0.0, 0.5, GEOMETRY) == pytest.approx(0.5)
    np.testing.assert_allclose(axis_speed_per_rate(1.0, 0.0, GEOMETRY), np.ones(4))


def test_spin_in_place_m_max_uses_the_wheel_radius():
    assert max_rate(0.0, 1.0, 0.5, GEOMETRY) == pytest.approx(0.5 / math.hypot(0.18195, 0.18195))


def test_within_limit_is_unscaled_and_beyond_is_saturated():
    assert velocity_ratio(0.25, 0.5) == (0.5, 1.0)
    assert velocity_ratio(-1.0, 0.5) == (-1.0, 0.5)
    assert velocity_ratio(0.0, 0.5) == (0.0, 1.0)


def test_an_axis_on_the_icr_sets_no_limit():
    geometry = RobotGeometry(wheel_x_m=(0.0, -0.2, -0.2, 0.2), wheel_y_m=(0.5, 0.2, -0.2, -0.2))
    # ICR at (0, 0.5): wheel 0 does not move; the others still bound m.
    icr_x, icr_z = 0.5 / math.hypot(0.5, 1), 1 / math.hypot(0.5, 1)
    speeds = axis_speed_per_rate(icr_x, icr_z, geometry)
    assert speeds[0] == pytest.approx(0.0, abs=1e-15)
    assert max_rate(icr_x, icr_z, 0.5, geometry) == pytest.approx(0.5 / speeds.max())


@given(st.floats(0, math.pi), st.floats(-50, 50, allow_nan=False))
def test_ratio_never_exceeds_one(angle, rate):
    icr_x, icr_z = math.cos(angle), math.sin(angle)
    ratio, scale = velocity_ratio(rate, max_rate(icr_x, icr_z, 0.5, GEOMETRY))
    assert abs(ratio) <= 1.0
    v, w = icr_to_twist(icr_x, icr_z, rate * scale)
    assert axis_speeds(v, w).max() <= 0.5 * (1 + 1e-12)


@pytest.mark.parametrize(
    ('limit', 'cap'),
    [(0.0, 0.5), (0.2, 0.2), (0.5, 0.5), (0.8, 0.5)],  # 0: none; above the scale: none
)
def test_the_speed_limit_only_ever_lowers_the_cap(limit, cap):
    assert speed_cap_m_s(0.5, limit) == cap
