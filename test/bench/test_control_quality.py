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

"""The control-quality benchmark's verdict on its targets."""

import math

from bench.control_quality import verdict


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
