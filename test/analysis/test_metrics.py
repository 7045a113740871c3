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

"""The paper's numbers against signals with known delays, errors and admittance."""

from azimut_force_guide.analysis.metrics import admittance_delay_s, delay_s, measure, rms_error
from azimut_force_guide.analysis.trial_data import Series, TrialData
import numpy as np
import pytest
from scipy import signal

RATE_HZ = 100.0
T = np.arange(0.0, 20.0, 1.0 / RATE_HZ)
RNG = np.random.default_rng(7)


def push_profile(t):
    """Make a smooth, varied push: a sum of slow sines (no single period to alias a delay)."""
    return 5.0 * np.sin(0.7 * t) + 3.0 * np.sin(1.9 * t + 1.0) + 1.5 * np.sin(4.3 * t + 2.0)


@pytest.mark.parametrize('true_delay_s', [0.0, 0.05, 0.1, 0.137, 0.3])
def test_delay_recovers_a_known_delay(true_delay_s):
    reference = push_profile(T)
    delayed = push_profile(T - true_delay_s) + RNG.normal(0.0, 0.2, T.size)
    assert delay_s(T, reference, T, delayed) == pytest.approx(true_delay_s, abs=0.004)


def test_a_leading_signal_has_a_negative_delay_and_flat_ones_none():
    reference = push_profile(T)
    assert delay_s(T, reference, T, push_profile(T + 0.08)) == pytest.approx(-0.08, abs=0.004)
    assert delay_s(T, reference, T, np.zeros_like(T)) is None
    assert delay_s(T[:10], reference[:10], T[:10], reference[:10]) is None


def test_rms_error_closed_form():
    # A constant offset of 0.5 plus a sine of amplitude 1: RMS = sqrt(0.25 + 0.5).
    reference = push_profile(T)
    estimate = reference + 0.5 + np.sin(2 * np.pi * T)
    assert rms_error(T, reference, T, estimate) == pytest.approx(np.sqrt(0.75), rel=1e-3)
    assert rms_error(T, reference, T + 100.0, estimate) is None  # no overlap


def admittance_response(torque, inertia=5.0, damping=30.0):
    """W from J dw/dt + D w = T, exactly discretised (zero-order hold)."""
    system = signal.cont2discrete(([1.0], [inertia, damping]), 1.0 / RATE_HZ, method='zoh')
    b, a = np.squeeze(system[0]), system[1]
    return signal.lfilter(b, a, torque)


@pytest.mark.parametrize('true_delay_s', [0.0, 0.05, 0.12])
def test_admittance_delay_is_the_pure_delay_not_the_law_s_own_lag(true_delay_s):
    torque = push_profile(T)
    yaw_rate = admittance_response(push_profile(T - true_delay_s))
    # The law's time constant J / D = 0.167 s is much longer than the delays: a
    # cross-correlation would mix the two, the fit separates them.
    found = admittance_delay_s(T, torque, T, yaw_rate)
    assert found == pytest.approx(true_delay_s, abs=0.006)


def test_measure_says_what_is_missing():
    estimated = Series(T, np.column_stack([push_profile(T), 0 * T, push_profile(T) / 5]))
    data = TrialData(
        estimated_wrench=estimated,
        measured_wrench=Series.empty(3),
        command_twist=Series.empty(2),
        odom_pose=Series.empty(3),
        odom_twist=Series.empty(2),
    )
    metrics = measure(data)
    assert metrics.force_delay_s is None and metrics.response_delay_s is None
    text = '\n'.join(metrics.lines())
    assert 'no ground-truth force (/handle_wrench)' in text
    assert 'no odometry' in text and 'no estimated torque or no command' in text
    assert metrics.as_dict()['force_delay_s'] is None


def test_measure_on_a_complete_trial():
    truth = np.column_stack([push_profile(T), 0 * T, push_profile(T) / 5])
    estimate = np.column_stack([push_profile(T - 0.1), 0 * T, push_profile(T - 0.1) / 5])
    twist = np.column_stack([0 * T, admittance_response(push_profile(T - 0.1) / 5)])
    pose = np.column_stack([0 * T, 0.2 * T, 0 * T])
    data = TrialData(
        estimated_wrench=Series(T, estimate),
        measured_wrench=Series(T, truth),
        command_twist=Series(T, twist),
        odom_pose=Series(T, pose),
        odom_twist=Series(T, pose[:, :2]),
    )
    metrics = measure(data)
    assert metrics.force_delay_s == pytest.approx(0.1, abs=0.004)
    assert metrics.torque_delay_s == pytest.approx(0.1, abs=0.004)
    assert metrics.response_delay_s == pytest.approx(0.0, abs=0.006)
    assert metrics.response_delay_measured_s == pytest.approx(0.1, abs=0.006)
    assert metrics.summary.mean_speed_m_s == pytest.approx(0.2, rel=1e-3)
    assert not metrics.missing
