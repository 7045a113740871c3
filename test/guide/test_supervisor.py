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

"""Supervisor: every fault condition, and the rule that a person re-enables once none holds."""

from azimut_force_guide.guide.plausibility import PlausibilityLimits
from azimut_force_guide.guide.supervisor import (
    GuideState,
    MAX_WHEEL_SPEED_READING_M_S,
    SafetyLimits,
    SafetySupervisor,
)
import numpy as np
import pytest

GOOD = np.zeros(4)
LSB = 0.001 * np.array([-1.0, -1.0, 1.0, 1.0])  # one count of a forward push


def feed(supervisor, count, period_s=0.01, start_s=0.0, torque=GOOD, skip=()):
    """Give count samples; the torque moves by one LSB each sample, as a live sensor's does."""
    problems = []
    for k in range(count):
        if k in skip:
            continue
        t = start_s + k * period_s
        problems.append(supervisor.check_sample(t, t, torque + LSB * (k % 2), GOOD))
    return problems


def test_starts_disabled_unless_auto_enabled():
    assert SafetySupervisor(SafetyLimits()).state is GuideState.DISABLED
    assert SafetySupervisor(SafetyLimits(), enabled=True).state is GuideState.ENABLED


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_non_finite_input_is_a_fault(bad):
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    torque = np.array([0.0, bad, 0.0, 0.0])
    assert 'non-finite' in supervisor.check_sample(0.0, 0.0, torque, GOOD)


@pytest.mark.parametrize('bad', [np.nan, np.inf])
def test_a_non_finite_wheel_speed_is_a_fault_too(bad):
    # The inertia compensation differences and filters the wheel speeds: a NaN would stay.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    speeds = [0.0, 0.0, bad, 0.0]
    problem = supervisor.check_sample(0.0, 0.0, GOOD, GOOD, GOOD, None, speeds)
    assert problem == 'non-finite torque, steer angle, steer rate or wheel speed in the sample'


def test_stale_input():
    supervisor = SafetySupervisor(SafetyLimits(input_timeout_s=0.05), enabled=True)
    assert supervisor.check_stale(10.0) == ''  # nothing received yet: nothing to be stale
    supervisor.check_sample(1.0, 1.0, GOOD, GOOD)
    assert supervisor.check_stale(1.04) == ''
    assert 'stale input' in supervisor.check_stale(1.06)


def test_sample_rate_far_from_rate_hz():
    # The loss check is at its widest: at 80 Hz one sample in five reads as missing.
    limits = SafetyLimits(
        rate_hz=100.0, rate_tolerance=0.3, rate_window_samples=10, max_sample_loss_fraction=0.5
    )
    supervisor = SafetySupervisor(limits)
    assert all(p == '' for p in feed(supervisor, 11, period_s=0.0125))  # 80 Hz: within 30 %
    assert supervisor.measured_rate_hz == pytest.approx(80.0)
    problems = feed(supervisor, 11, period_s=0.02, start_s=1.0)  # 50 Hz
    assert 'far from rate_hz 100' in problems[-1]


def test_gaps_beyond_the_input_timeout_are_not_a_rate():
    supervisor = SafetySupervisor(SafetyLimits(rate_window_samples=10, input_timeout_s=0.05))
    feed(supervisor, 11)
    problems = feed(supervisor, 11, start_s=5.0)  # a 5 s pause: stale, not "0.2 Hz"
    assert problems == [''] * 11 and supervisor.measured_rate_hz == pytest.approx(100.0)


@pytest.mark.parametrize(('every', 'faults'), [(25, False), (10, True)])
def test_samples_lost_beyond_the_fraction_are_a_fault(every, faults):
    # One sample in 25 lost is 4 % (under 5 %); one in 10 is 10 %.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    problems = feed(supervisor, 300, skip=range(every - 1, 300, every))
    assert ('samples lost before the guide' in problems[-1]) is faults
    assert supervisor.samples_lost == len(range(every - 1, 299, every))


def test_a_burst_after_a_stall_is_not_a_loss():
    # The reader stalls 40 ms, then four samples arrive at once: every one of them came.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 100)
    stamps = [1.04, 1.0401, 1.0402, 1.0403, 1.05, 1.06]
    problems = [supervisor.check_sample(t, t, GOOD, GOOD) for t in stamps]
    assert problems == [''] * len(stamps)


def test_an_implausible_sample_is_a_fault_that_holds_while_it_lasts():
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 60)
    stuck_high = np.array([0.0, 32.767, 0.0, 0.0])  # int16 full scale
    problem = supervisor.check_sample(0.6, 0.6, stuck_high, GOOD)
    assert 'DEA torque beyond +-15 N m on rear_left' in problem
    supervisor.fault(problem)
    feed(supervisor, 60, start_s=0.61, torque=stuck_high)
    ok, message = supervisor.enable(True, now_s=1.2)
    assert not ok and 'beyond +-15 N m' in message
    feed(supervisor, 60, start_s=1.21)
    assert supervisor.enable(True, now_s=1.8) == (True, 'enabled after fault')


def test_re_enable_waits_for_a_full_window_of_samples_after_the_fault():
    # The rate fault's cause (50 Hz) persists: the window after the fault measures it again.
    supervisor = SafetySupervisor(SafetyLimits(max_sample_loss_fraction=0.5), enabled=True)
    problems = feed(supervisor, 60, period_s=0.02)
    assert 'far from rate_hz' in problems[-1]
    supervisor.fault(problems[-1])
    assert 'needs since the fault' in supervisor.enable(True, now_s=1.2)[1]
    feed(supervisor, 60, period_s=0.02, start_s=1.2)
    ok, message = supervisor.enable(True, now_s=2.4)
    assert not ok and 'far from rate_hz' in message
    # 100 Hz again: the 50 Hz stamps leave the window after 50 samples, and the re-enable
    # then needs a full window of samples after the last that showed the problem.
    feed(supervisor, 60, start_s=2.41)
    assert not supervisor.enable(True, now_s=3.0)[0]
    feed(supervisor, 50, start_s=3.01)
    assert supervisor.enable(True, now_s=3.5)[0]


def test_fault_needs_a_re_enable_refused_while_the_cause_persists():
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    supervisor.set_external('robot', 'steering fault on wheel 2')
    assert supervisor.fault('steering fault on wheel 2')
    assert not supervisor.fault('again')  # one fault at a time
    assert supervisor.state is GuideState.FAULT
    feed(supervisor, 50)
    ok, message = supervisor.enable(True, now_s=0.49)
    assert not ok and 'steering fault on wheel 2' in message
    supervisor.set_external('robot', '')
    ok, message = supervisor.enable(True, now_s=0.49)
    assert ok and supervisor.state is GuideState.ENABLED and supervisor.fault_count == 1
    assert supervisor.enable(False, now_s=0.5) == (True, 'disabled')


def test_enable_refused_on_stale_input():
    supervisor = SafetySupervisor(SafetyLimits())
    supervisor.check_sample(0.0, 0.0, GOOD, GOOD)
    ok, message = supervisor.enable(True, now_s=1.0)
    assert not ok and 'stale' in message


def test_new_limits_apply_to_the_next_sample():
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 10)
    strict = SafetyLimits(plausibility=PlausibilityLimits(max_dea_torque_nm=0.5))
    supervisor.set_limits(strict)
    assert 'beyond +-0.5 N m' in supervisor.check_sample(0.1, 0.1, GOOD + 0.6, GOOD)


def _late_jump(counters):
    """Give the problem of a 7 N m torque step on a sample stamped 6 ms late (a 16 ms gap)."""
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    for k in range(20):
        supervisor.check_sample(0.01 * k, 0.01 * k, GOOD + LSB * (k % 2), GOOD, None, counters[k])
    step = np.array([7.0, 0.0, 0.0, 0.0])
    return supervisor.check_sample(0.206, 0.206, step, GOOD, None, counters[20])


def test_the_sample_counter_not_a_late_stamp_says_how_many_periods_passed():
    # 7 N m in one period is beyond max_torque_rate_nm_s (500 N m/s: 5 N m a period), within
    # the 10 N m of the two periods the late stamp rounds to.
    counters = [k % 256 for k in range(250, 271)]  # through the wrap, one apart
    assert 'DEA torque jumped' in _late_jump(counters)


def test_without_a_counter_or_with_one_that_went_back_the_stamps_count():
    # Stamped 16 ms after the last, the sample counts as two periods: 7 N m passes there.
    assert _late_jump([None] * 21) == ''
    assert _late_jump(list(range(21))[:-1] + [3]) == ''  # the counter went back: a restart


def test_a_sample_stamped_before_the_last_one_is_a_fault_that_needs_a_re_enable():
    # The wall clock stepped back 2 s (an NTP step): the bridge stops answering until its
    # stamps pass the last one it answered; the guide must not stay enabled meanwhile.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 60)
    problem = supervisor.check_sample(-1.41, 0.6, GOOD, GOOD)
    assert problem == 'sample stamped 2.000 s before the one before it (the clock stepped back?)'
    supervisor.fault(problem)
    # The samples go on from the new time: the condition clears, a re-enable is needed.
    assert set(feed(supervisor, 60, start_s=-1.40)) == {''}
    assert supervisor.state is GuideState.FAULT
    assert supervisor.enable(True, now_s=-0.805) == (True, 'enabled after fault')


def test_a_counter_jump_the_stamps_do_not_show_does_not_widen_the_jump_limits():
    # Counter 19 then 119, stamped a period apart: 100 periods by the counter would allow a
    # 500 N m step; the stamps say one, so 7 N m is a jump.
    counters = list(range(20)) + [119]
    problem = _late_jump(counters)  # stamped 16 ms after: 2 periods by the stamps, 10 N m
    assert problem == ''
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    for k in range(20):
        supervisor.check_sample(0.01 * k, 0.01 * k, GOOD + LSB * (k % 2), GOOD, None, k)
    step = np.array([7.0, 0.0, 0.0, 0.0])
    assert 'DEA torque jumped' in supervisor.check_sample(0.2, 0.2, step, GOOD, None, 119)


@pytest.mark.parametrize('speed', [1e306, -1e20, MAX_WHEEL_SPEED_READING_M_S + 0.01])
def test_a_wheel_speed_no_wheel_reaches_is_a_fault(speed):
    # The review's run: one JointState at 1e306 m/s overflowed the compensation's filters,
    # and the robot went full speed backwards for 15 s with no fault.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 10)
    speeds = [0.0, speed, 0.0, 0.0]
    problem = supervisor.check_sample(0.1, 0.1, GOOD, GOOD, GOOD, None, speeds)
    assert problem.startswith('wheel speed ') and 'beyond any the wheels reach' in problem
    speeds = [0.0, MAX_WHEEL_SPEED_READING_M_S, 0.0, 0.0]
    assert supervisor.check_sample(0.11, 0.11, GOOD, GOOD, GOOD, None, speeds) == ''


def test_a_wheel_speed_glitch_is_a_fault_and_a_lost_sample_widens_the_limit():
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 10)
    cruising = [0.5, 0.5, 0.5, 0.5]
    assert supervisor.check_sample(0.1, 0.1, GOOD, GOOD, GOOD, 10, cruising) == ''
    glitch = [0.5, -2.4, 0.5, 0.5]  # 2.9 m/s off for one sample, within the 3 m/s bound
    problem = supervisor.check_sample(0.11, 0.11, GOOD, GOOD, GOOD, 11, glitch)
    assert problem == (
        'wheel speed jumped by more than 0.4 m/s since the last sample on rear_left (its '
        'steering counted)'
    )
    # Counted by the sample counter: two periods since the last sample, 0.8 m/s possible.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    assert supervisor.check_sample(0.0, 0.0, GOOD, GOOD, GOOD, 0, cruising) == ''
    faster = [0.5, 1.25, 0.5, 0.5]
    assert supervisor.check_sample(0.02, 0.02, GOOD, GOOD, GOOD, 2, faster) == ''


def test_a_sample_twice_is_a_fault():
    # Every JointState twice (a relay, two bridges on one can0: one kernel stamp each frame).
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 10)
    assert supervisor.check_sample(0.09, 0.0905, GOOD, GOOD) == (
        'sample stamped the same as the one before it (a duplicate: a second source?)'
    )


def test_a_silence_in_the_stamps_the_arrivals_do_not_show_is_a_fault():
    # Stamps 60 ms apart arriving every 10 ms (the review's run: with a 50 ms input timeout,
    # each gap restarted the windows, and a 24 N m square wave never faulted).
    supervisor = SafetySupervisor(SafetyLimits(input_timeout_s=0.05), enabled=True)
    feed(supervisor, 10)
    problem = supervisor.check_sample(0.15, 0.10, GOOD, GOOD)
    assert problem == (
        'sample stamped 0.060 s after the one before it but arrived 0.010 s after it (the '
        'clock stepped forward, or a stall hid a silence?)'
    )


def test_a_real_silence_is_the_stale_checks_not_a_stamp_fault():
    # Nothing for 60 ms, stamps and arrivals alike: the stale check's business.
    supervisor = SafetySupervisor(SafetyLimits(input_timeout_s=0.05), enabled=True)
    feed(supervisor, 10)
    assert supervisor.check_sample(0.15, 0.15, GOOD, GOOD) == ''


def test_the_re_enable_window_counts_from_the_last_problem_not_the_first():
    # The review's run: a stale fault, 60 good samples, a 3.4 s silence while in FAULT, one
    # sample: the enable was accepted with no rate measured.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 60)
    supervisor.fault(supervisor.check_stale(0.7))
    feed(supervisor, 60, start_s=0.7)
    supervisor.check_sample(4.7, 4.7, GOOD, GOOD)
    ok, message = supervisor.enable(True, now_s=4.7)
    assert not ok and '1 of the 50 samples a re-enable needs' in message
    # A problem sample during the fault restarts the count too.
    feed(supervisor, 60, start_s=4.71)
    assert 'non-finite' in supervisor.check_sample(5.31, 5.31, GOOD * np.nan, GOOD)
    assert not supervisor.enable(True, now_s=5.31)[0]
    feed(supervisor, 50, start_s=5.32)
    assert supervisor.enable(True, now_s=5.81)[0]


def test_a_disable_after_the_fault_does_not_skip_the_silence_rule():
    # The diff review's run: fault, ~/enable false, 60 samples, 3.4 s of silence, one sample,
    # ~/enable true had been accepted with no rate measured.
    supervisor = SafetySupervisor(SafetyLimits(), enabled=True)
    feed(supervisor, 60)
    supervisor.fault(supervisor.check_stale(0.7))
    assert supervisor.enable(False, now_s=0.7) == (True, 'disabled')
    feed(supervisor, 60, start_s=0.7)
    supervisor.check_sample(4.7, 4.7, GOOD, GOOD)
    ok, message = supervisor.enable(True, now_s=4.7)
    assert not ok and '1 of the 50 samples a re-enable needs' in message


def test_a_burst_after_a_stall_does_not_fault_a_guide_that_is_not_moving():
    # A backlog read at once after a stall of ours (frames lost in between): disabled, it is
    # no fault, only a fresh start of the jump limits; enabled, it is one.
    for enabled, faults in ((False, False), (True, True)):
        supervisor = SafetySupervisor(SafetyLimits(input_timeout_s=0.05), enabled=enabled)
        feed(supervisor, 10)
        problem = supervisor.check_sample(0.19, 0.095, GOOD, GOOD)
        assert bool(problem) is faults, problem
