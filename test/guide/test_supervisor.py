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

"""Supervisor: every fault condition, and the rule that a human re-enables."""

from azimut_force_guide.guide.supervisor import GuideState, SafetyLimits, SafetySupervisor
import numpy as np
import pytest

GOOD = np.zeros(4)


def feed(supervisor, count, period_s=0.01, start_s=0.0):
    problems = []
    for k in range(count):
        t = start_s + k * period_s
        problems.append(supervisor.check_sample(t, t, GOOD, GOOD))
    return problems


def test_starts_disabled_unless_auto_enabled():
    assert SafetySupervisor(SafetyLimits()).state is GuideState.DISABLED
    assert SafetySupervisor(SafetyLimits(), enabled=True).state is GuideState.ENABLED


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_non_finite_input_is_a_fault(bad):
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    torque = np.array([0.0, bad, 0.0, 0.0])
    assert 'non-finite' in supervisor.check_sample(0.0, 0.0, torque, GOOD)


def test_stale_input():
    supervisor = SafetySupervisor(SafetyLimits(input_timeout_s=0.05), enabled=True)
    assert supervisor.check_stale(10.0) == ''  # nothing received yet: nothing to be stale
    supervisor.check_sample(1.0, 1.0, GOOD, GOOD)
    assert supervisor.check_stale(1.04) == ''
    assert 'stale input' in supervisor.check_stale(1.06)


def test_sample_rate_far_from_rate_hz():
    supervisor = SafetySupervisor(SafetyLimits(rate_hz=100.0, rate_tolerance=0.3, rate_window=10))
    assert all(p == '' for p in feed(supervisor, 11, period_s=0.0125))  # 80 Hz: within 30 %
    assert supervisor.measured_rate_hz == pytest.approx(80.0)
    problems = feed(supervisor, 11, period_s=0.02, start_s=1.0)  # 50 Hz
    assert 'far from rate_hz 100' in problems[-1]


def test_gaps_beyond_the_input_timeout_are_not_a_rate():
    supervisor = SafetySupervisor(SafetyLimits(rate_window=10, input_timeout_s=0.05))
    feed(supervisor, 6)
    problems = feed(supervisor, 6, start_s=5.0)  # a 5 s pause: stale, not "0.2 Hz"
    assert problems == [''] * 6 and supervisor.measured_rate_hz == pytest.approx(100.0)


def test_fault_needs_a_re_enable_refused_while_the_cause_persists():
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    supervisor.set_external('robot', 'steering fault on wheel 2')
    assert supervisor.fault('steering fault on wheel 2')
    assert not supervisor.fault('again')  # one fault at a time
    assert supervisor.state is GuideState.FAULT
    ok, message = supervisor.enable(True, now_s=0.0)
    assert not ok and 'steering fault on wheel 2' in message
    supervisor.set_external('robot', '')
    ok, message = supervisor.enable(True, now_s=0.0)
    assert ok and supervisor.state is GuideState.ENABLED and supervisor.fault_count == 1
    assert supervisor.enable(False, now_s=0.0) == (True, 'disabled')


def test_enable_refused_on_stale_input():
    supervisor = SafetySupervisor(SafetyLimits())
    supervisor.check_sample(0.0, 0.0, GOOD, GOOD)
    ok, message = supervisor.enable(True, now_s=1.0)
    assert not ok and 'stale' in message
