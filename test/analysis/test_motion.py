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

"""Motion measures on hand-made signals and trials (closed form)."""

import math

from azimut_force_guide.analysis.motion import (
    band_amplitude,
    motion_quality,
    rise_time_s,
    stop_time_s,
)
from azimut_force_guide.analysis.trial_data import Series, TrialData
import numpy as np
import pytest

RATE_HZ = 100.0
T = np.arange(0, 20.0, 1 / RATE_HZ)


def test_a_sine_in_the_band_has_its_amplitude_and_one_outside_almost_none():
    assert band_amplitude(0.02 * np.sin(2 * np.pi * 3.0 * T), RATE_HZ, 1.0, 6.0) == pytest.approx(
        0.02, rel=0.03
    )
    assert band_amplitude(0.02 * np.sin(2 * np.pi * 0.2 * T), RATE_HZ, 1.0, 6.0) < 0.002
    assert band_amplitude(np.full_like(T, 5.0), RATE_HZ, 1.0, 6.0) == 0.0


def test_the_rise_time_of_a_first_order_step_is_tau_ln_10_over_9():
    tau = 0.1
    response = np.where(T >= 5.0, 1.0 - np.exp(-(T - 5.0) / tau), 0.0)
    # 10 % of the value at +2 s (1 - e^-20, i.e. 1): first sample at or past tau ln(10/9).
    expected = math.ceil(tau * math.log(10 / 9) * RATE_HZ) / RATE_HZ
    assert rise_time_s(T, response, 5.0, 2.0) == pytest.approx(expected, abs=1e-9)
    assert math.isnan(rise_time_s(T, np.zeros_like(T), 5.0, 2.0))


def test_the_stop_time_is_until_the_speed_stays_below_the_threshold():
    speed = np.where(T < 8.0, 0.2, 0.2 * np.exp(-(T - 8.0) / 0.2))
    # 0.2 e^{-t / 0.2} < 0.01 from t = 0.2 ln 20 on.
    assert stop_time_s(T, speed, 8.0, 0.01) == pytest.approx(0.2 * math.log(20), abs=0.011)
    assert stop_time_s(T, np.full_like(T, 0.2), 8.0, 0.01) == math.inf
    assert stop_time_s(T, np.zeros_like(T), 8.0, 0.01) == 0.0
    bump = np.where((T > 12.0) & (T < 12.5), 0.02, 0.0)
    assert stop_time_s(T, bump, 8.0, 0.01) == pytest.approx(4.5, abs=0.011)


def trial(speed_m_s: np.ndarray, push_n: np.ndarray) -> TrialData:
    """Make a straight trial along x at the given speeds, with the given push (handle sensor)."""
    x = np.concatenate([[0.0], np.cumsum(speed_m_s[:-1]) / RATE_HZ])
    pose = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    wrench = np.column_stack([push_n, np.zeros_like(push_n), np.zeros_like(push_n)])
    empty = Series.empty(2)
    return TrialData(
        estimated_wrench=Series(T, wrench),
        measured_wrench=Series(T, wrench),
        command_twist=empty,
        odom_pose=Series(T, pose),
        odom_twist=empty,
    )


def test_a_trial_s_limit_cycle_stop_and_drift_in_closed_form():
    # Pushed for 10 s at 0.2 m/s with a 3 Hz wobble of 5 mm/s, let go: the speed decays with
    # a 0.2 s time constant to a 3 mm/s drift.
    released = T >= 10.0
    speed = np.where(released, 0.2 * np.exp(-(T - 10.0) / 0.2) + 0.003, 0.2)
    speed = speed + np.where(released, 0.0, 0.005 * np.sin(2 * np.pi * 3.0 * T))
    quality = motion_quality(trial(speed, np.where(released, 0.0, 8.0)))
    assert quality.limit_cycle_m_s == pytest.approx(0.005, rel=0.1)
    assert quality.let_goes == 1
    # 0.2 e^{-t / 0.2} + 0.003 < 0.01 from t = 0.2 ln(0.2 / 0.007) on.
    assert quality.stop_time_s == pytest.approx(0.2 * math.log(0.2 / 0.007), abs=0.02)
    assert quality.drift_m_s == pytest.approx(0.2 * math.exp(-1.0 / 0.2) + 0.003, rel=0.05)
    assert 'after letting go (1x)' in quality.line()


def test_a_regrip_shorter_than_the_let_go_time_is_no_let_go():
    push = np.where((T > 5.0) & (T < 6.0), 0.0, 8.0)
    quality = motion_quality(trial(np.full_like(T, 0.2), push))
    assert quality.let_goes == 0 and quality.stop_time_s is None
    assert quality.line().endswith('the hands never let go')
