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

"""The control-quality benchmark's own measures on hand-made signals (closed form)."""

import math

from bench.control_quality import (
    band_amplitude,
    rise_time_s,
    stop_time_s,
    verdict,
)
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


def test_the_verdict_names_each_missed_target():
    row = {
        'limit_cycle_speed_m_s': 0.001,
        'stop_time_s': 0.8,
        'drift_m_s': 0.002,
        'force_delay_s': 0.05,
        'response_s': 0.04,
        'force_rms_pct_straight': 20.0,
        'completed': 6,
        'winding_trials': 6,
        'mean_speed_min_m_s': 0.16,
        'mean_speed_max_m_s': 0.2,
    }
    assert verdict(row) == []
    assert verdict({**row, 'stop_time_s': math.inf, 'completed': 5}) == [
        'stop_time_s',
        'completed',
    ]
    assert verdict({**row, 'response_s': math.nan}) == ['response_s']
    assert verdict({**row, 'mean_speed_min_m_s': 0.14}) == ['mean_speed']
