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

"""A trial from a candump log: the fixtures' known wrench and motion come back."""

from azimut_force_guide.analysis.can_log import read_trial_log
from azimut_force_guide.analysis.metrics import measure
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.errors import CanLogError
import numpy as np
import pytest
from scipy import signal

from ..support import FIXTURES


def test_push_log_estimate_lags_the_handle_by_the_filter_s_group_delay():
    data = read_trial_log(FIXTURES / 'push_forward.log')
    assert len(data.estimated_wrench) == len(data.measured_wrench) == 300
    assert len(data.command_twist) == 300 and len(data.odom_pose) == 300
    # The fixture's DEA torques are the quasi-static image of the handle wrench: what is left
    # between the two is the Chebyshev filter, whose low-frequency group delay is closed form.
    params = PipelineParams()
    b, a = signal.cheby1(
        params.filter_order, params.filter_ripple_db, params.filter_cutoff_hz, fs=params.rate_hz
    )
    _, delay_samples = signal.group_delay((b, a), w=[0.5], fs=params.rate_hz)
    metrics = measure(data)
    assert metrics.force_delay_s == pytest.approx(delay_samples[0] / params.rate_hz, abs=0.015)
    # The delay is most of the error: it stays well below the push itself (RMS 5.4 N).
    measured = data.measured_wrench.values[:, 0]
    assert metrics.force_rms_n < 0.5 * np.sqrt(np.mean(measured**2))


def test_circle_log_odometry_gives_the_known_speed():
    data = read_trial_log(FIXTURES / 'drive_circle.log')
    np.testing.assert_allclose(data.odom_twist.values[10:, 0], 0.2, atol=2e-3)
    np.testing.assert_allclose(data.odom_twist.values[10:, 1], 0.1, atol=2e-3)
    summary = measure(data).summary
    assert summary.mean_speed_m_s == pytest.approx(0.2, abs=0.005)


def test_not_a_log_is_a_clear_error(tmp_path):
    bad = tmp_path / 'bad.log'
    bad.write_text('this is not candump\n')
    with pytest.raises(CanLogError, match='bad.log:1'):
        read_trial_log(bad)
