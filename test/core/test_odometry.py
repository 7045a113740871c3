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

"""Odometry fit and integration against rigid-body kinematics and the circle's closed form."""

import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.kinematics import wheel_setpoints
from azimut_force_guide.core.odometry import fit_chassis_twist, integrate_pose, Pose2D
from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest

GEOMETRY = RobotGeometry()


@given(st.floats(0.05, math.pi - 0.05), st.floats(-1.0, 1.0).filter(lambda p: abs(p) > 0.01))
def test_fit_recovers_the_commanded_twist(angle, ratio):
    setpoints = wheel_setpoints(math.cos(angle), math.sin(angle), ratio, 0.5, GEOMETRY)
    fit = fit_chassis_twist(
        setpoints.steer_angle_rad, np.zeros(4), setpoints.wheel_speed_m_s, GEOMETRY
    )
    np.testing.assert_allclose(
        fit.twist, [setpoints.velocity_m_s, 0.0, setpoints.yaw_rate_rad_s], atol=1e-12
    )
    assert fit.rms_residual_m_s < 1e-12


def test_lateral_motion_with_wheels_at_90_degrees():
    beta = np.full(4, math.pi / 2)
    fit = fit_chassis_twist(beta, np.zeros(4), np.full(4, 0.3), GEOMETRY)
    np.testing.assert_allclose(fit.twist, [0.0, 0.3, 0.0], atol=1e-12)


def test_steering_in_place_is_not_mistaken_for_motion():
    # Steering rotates the offset contact about the axis: the wheel rolls by -d beta_dot.
    rate = np.array([0.5, -0.5, 0.5, -0.5])
    fit = fit_chassis_twist(np.zeros(4), rate, -GEOMETRY.d * rate, GEOMETRY)
    np.testing.assert_allclose(fit.twist, np.zeros(3), atol=1e-12)


def test_a_slipping_wheel_shows_in_the_residual_and_covariance():
    speeds = np.full(4, 0.2)
    good = fit_chassis_twist(np.zeros(4), np.zeros(4), speeds, GEOMETRY)
    speeds[2] = 0.5
    bad = fit_chassis_twist(np.zeros(4), np.zeros(4), speeds, GEOMETRY)
    assert bad.rms_residual_m_s > 0.05 > good.rms_residual_m_s
    assert np.trace(bad.covariance) > 100 * np.trace(good.covariance)
    assert np.all(np.linalg.eigvalsh(good.covariance) > 0)


def test_integration_on_a_circle_is_exact():
    v, w = 0.2, 0.1
    pose = Pose2D()
    for _ in range(300):
        pose = integrate_pose(pose, np.array([v, 0.0, w]), 0.01)
    t = 3.0
    assert pose.x_m == pytest.approx(v / w * math.sin(w * t), abs=1e-12)
    assert pose.y_m == pytest.approx(v / w * (1 - math.cos(w * t)), abs=1e-12)
    assert pose.yaw_rad == pytest.approx(w * t)


def test_integration_straight_and_sideways():
    pose = integrate_pose(Pose2D(1.0, 2.0, math.pi / 2), np.array([0.5, 0.1, 0.0]), 2.0)
    assert (pose.x_m, pose.y_m) == pytest.approx((1.0 - 0.2, 3.0))


def _numpy_fit(angle, rate, speed, geometry):
    """Fit by numpy's least squares; the covariance from the inverse normal matrix."""
    cos_b, sin_b = np.cos(angle), np.sin(angle)
    contact_x = geometry.x - geometry.d * sin_b
    contact_y = geometry.y + geometry.d * cos_b
    design = np.block(
        [
            [cos_b[:, None], sin_b[:, None], (contact_x * sin_b - contact_y * cos_b)[:, None]],
            [-sin_b[:, None], cos_b[:, None], (contact_x * cos_b + contact_y * sin_b)[:, None]],
        ]
    )
    measured = np.concatenate([speed + geometry.d * rate, np.zeros(4)])
    twist = np.linalg.lstsq(design, measured, rcond=None)[0]
    residual = measured - design @ twist
    variance = max(residual @ residual / 5, (0.001 / math.sqrt(12.0)) ** 2)
    return twist, variance * np.linalg.inv(design.T @ design), math.sqrt(np.mean(residual**2))


_FOUR = st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4)


@given(_FOUR, _FOUR, _FOUR)
def test_the_float_fit_is_numpys_least_squares(angle, rate, speed):
    # Any steer angles, rates and speeds, consistent or not (slip, lies): the same twist,
    # covariance and residual as numpy's least squares, to rounding.
    angle, rate, speed = np.array(angle), np.array(rate), np.array(speed)
    twist, covariance, rms = _numpy_fit(angle, rate, speed, GEOMETRY)
    fit = fit_chassis_twist(angle.tolist(), rate.tolist(), speed.tolist(), GEOMETRY)
    np.testing.assert_allclose(fit.twist, twist, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fit.covariance, covariance, rtol=1e-9, atol=1e-15)
    assert fit.rms_residual_m_s == pytest.approx(rms, rel=1e-9, abs=1e-12)
