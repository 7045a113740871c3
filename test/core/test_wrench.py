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

"""Applied-wrench reconstruction against closed-form cases."""

import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.wrench import applied_wrench
import numpy as np
import pytest

GEOMETRY = RobotGeometry()


def torques_for(force_n, beta, geometry=GEOMETRY):
    """DEA torques when each wheel carries force_n[i] of push along u_i (tau = -d f)."""
    return -geometry.d * np.asarray(force_n)


def test_forward_push_with_straight_wheels():
    wrench = applied_wrench(torques_for([5.0] * 4, np.zeros(4)), np.zeros(4), GEOMETRY)
    assert wrench.force_x_n == pytest.approx(20.0)
    assert wrench.force_y_n == pytest.approx(0.0, abs=1e-12)
    assert wrench.torque_z_nm == pytest.approx(0.0, abs=1e-12)


def test_pure_couple_gives_no_force():
    # Wheels tangent to the circle through them: equal forces along u_i make a pure couple.
    beta = np.arctan2(GEOMETRY.x, -GEOMETRY.y)  # direction of z x p_i
    wrench = applied_wrench(torques_for([2.0] * 4, beta), beta, GEOMETRY)
    radius = math.hypot(0.18195, 0.18195)
    assert wrench.force_x_n == pytest.approx(0.0, abs=1e-12)
    assert wrench.force_y_n == pytest.approx(0.0, abs=1e-12)
    # f_i (x sin b - y cos b) = +2 r each (CCW), plus the reaction torques sum(tau) = 0 here.
    assert wrench.torque_z_nm == pytest.approx(4 * 2.0 * radius)


def test_left_right_opposite_pushes_are_a_couple():
    # Left wheels pushed back, right wheels forward (same offsets): forces cancel, CCW couple.
    geometry = RobotGeometry(wheel_contact_offset_m=(0.1, 0.1, 0.1, 0.1))
    beta = np.zeros(4)
    wrench = applied_wrench(np.array([0.5, 0.5, -0.5, -0.5]), beta, geometry)
    assert wrench.force_x_n == pytest.approx(0.0, abs=1e-12)
    # sum(tau) = 0; f = -tau / d = [-5, -5, 5, 5]; moment = sum f (-y) = +4 * 5 * 0.18195
    assert wrench.torque_z_nm == pytest.approx(4 * 5 * 0.18195)


@pytest.mark.parametrize('beta_deg', [-60.0, -20.0, 0.0, 35.0, 80.0])
def test_rotated_wheels_resolve_the_force_along_their_direction(beta_deg):
    beta = np.full(4, math.radians(beta_deg))
    wrench = applied_wrench(torques_for([3.0] * 4, beta), beta, GEOMETRY)
    assert wrench.force_x_n == pytest.approx(12 * math.cos(beta[0]))
    assert wrench.force_y_n == pytest.approx(12 * math.sin(beta[0]))
    # A uniform force through the centre of a symmetric robot: no torque about it.
    assert wrench.torque_z_nm == pytest.approx(0.0, abs=1e-12)


def test_lateral_force_is_invisible_with_straight_wheels():
    # The paper's limit: all sin(beta) = 0 and no torque -> no F_y can be sensed.
    wrench = applied_wrench(np.zeros(4), np.zeros(4), GEOMETRY)
    assert wrench.force_y_n == 0.0


def test_many_samples_at_once_are_each_sample_alone():
    from azimut_force_guide.core.wrench import applied_wrench_arrays

    rng = np.random.default_rng(11)
    torque, beta = rng.normal(size=(50, 4)), rng.uniform(-3.0, 3.0, size=(50, 4))
    geometry = RobotGeometry()
    columns = applied_wrench_arrays(torque, beta, geometry)
    alone = [applied_wrench(t, b, geometry) for t, b in zip(torque, beta, strict=True)]
    for column, name in zip(columns, ('force_x_n', 'force_y_n', 'torque_z_nm'), strict=True):
        expected = [getattr(w, name) for w in alone]
        np.testing.assert_allclose(column, expected, rtol=1e-12, atol=1e-12)
