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

"""Trial summary numbers against closed-form answers."""

from azimut_force_guide.analysis.summary import distance_to_polyline, summarise
import numpy as np
import pytest

COURSE = np.array([[0.0, 0.0], [0.0, 4.0]])


def straight_trial(speed_m_s=0.2, still_s=1.0, moving_s=10.0, rate_hz=100.0, offset_m=0.0):
    """Still for still_s, then along +y at a constant speed, then still again."""
    t = np.arange(0.0, still_s + moving_s + still_s, 1.0 / rate_hz)
    y = speed_m_s * np.clip(t - still_s, 0.0, moving_s)
    return t, np.column_stack([np.full_like(t, offset_m), y])


def test_constant_speed_straight_line():
    t, xy = straight_trial()
    push = np.where((t > 1.0) & (t < 11.0), 9.0 * 0.2, 0.0)  # damping b v
    summary = summarise(t, xy, push, COURSE)
    # Moving from t = 1 s to 11 s: 10 s (one sample period of resolution).
    assert summary.time_s == pytest.approx(10.0, abs=0.011)
    assert summary.path_length_m == pytest.approx(2.0)
    assert summary.mean_speed_m_s == pytest.approx(0.2, rel=2e-3)
    assert summary.max_course_error_m == pytest.approx(0.0)
    assert summary.peak_push_n == pytest.approx(1.8)
    assert summary.mean_push_n == pytest.approx(1.8)
    assert summary.reached_goal is False  # 2 m of a 4 m course


def test_reaching_the_goal_and_the_course_error():
    t, xy = straight_trial(speed_m_s=0.38, offset_m=0.3)
    summary = summarise(t, xy, np.ones_like(t), COURSE, guide_faults=2)
    assert summary.reached_goal  # ends at (0.3, 3.8): 0.36 m from (0, 4)
    assert summary.max_course_error_m == pytest.approx(0.3)
    assert summary.guide_faults == 2
    assert any('faults: 2' in line for line in summary.lines())


def test_no_course_and_no_samples():
    summary = summarise(np.zeros(0), np.zeros((0, 2)), np.zeros(0))
    assert summary.reached_goal is None and summary.time_s == 0.0
    assert 'n/a' in summary.lines()[0]
    t, xy = straight_trial()
    summary = summarise(t, xy, np.zeros_like(t))
    assert summary.max_course_error_m is None and summary.mean_push_n == 0.0


def test_distance_to_polyline_closed_form():
    polyline = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    points = np.array([[1.0, 1.0], [3.0, 1.0], [-1.0, 0.0], [4.0, 5.0], [1.0, -0.5]])
    expected = [1.0, 1.0, 1.0, np.hypot(2.0, 3.0), 0.5]
    np.testing.assert_allclose(distance_to_polyline(points, polyline), expected)
