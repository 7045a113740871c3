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

"""The force guide's diagnostics: the tare's state and refusals."""

from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.guide.controller import ForceGuide
from azimut_force_guide.guide.report import guide_status, ProcessingStats
from azimut_force_guide.guide.supervisor import SafetyLimits
import numpy as np

from ..support import FakeClock

PUSH = np.array([-0.6, -0.6, 0.6, 0.6])  # forward push, wheels straight


def feed(guide, count, torque, start_s):
    for k in range(count):
        noisy = torque + 0.001 * (k % 2)  # a live sensor's LSB (constant would be stuck)
        guide.on_sample(start_s + k * 0.01, noisy, np.zeros(4))


def test_the_tare_state_and_its_refusals_are_reported():
    clock = FakeClock()
    params = PipelineParams(torque_tare_samples=10, torque_deadband_nm=0.01)
    guide = ForceGuide(params, SafetyLimits(), auto_enable=True, clock=clock)
    feed(guide, 20, PUSH, 0.0)
    status = guide_status('g', guide, ProcessingStats(), clock())
    values = dict(status.values)
    assert values['tare'] == 'measuring' and values['tare_refusals'] == '2'
    assert status.message == 'enabled; tare refused 2 times: a hand on the handle?'
    feed(guide, 10, np.zeros(4), 0.2)
    status = guide_status('g', guide, ProcessingStats(), clock())
    assert dict(status.values)['tare'] == 'done' and status.message == 'enabled'


def test_no_tare_reads_off():
    guide = ForceGuide(PipelineParams(), SafetyLimits(), auto_enable=True, clock=FakeClock())
    assert dict(guide_status('g', guide, ProcessingStats(), 0.0).values)['tare'] == 'off'
