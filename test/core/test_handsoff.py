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

"""Hands-off detection: quiet long enough -> hands off; loud long enough -> hands on."""

from azimut_force_guide.core.handsoff import hands_off_step, HandsOffState, HandsOffThresholds
import pytest

THRESHOLDS = HandsOffThresholds(1.0, 0.6, 0.3, 2.0, 0.9, 0.1)
DT = 0.01


def run(state, samples):
    for force, torque in samples:
        state = hands_off_step(state, force, torque, DT, THRESHOLDS)
    return state


def steps_until(state, sample, flag):
    for k in range(1, 1000):
        state = hands_off_step(state, *sample, DT, THRESHOLDS)
        if state.hands_off is flag:
            return k
    raise AssertionError('never')


def test_a_quiet_handle_is_free_after_the_off_time():
    # 0.3 s at 100 Hz, accumulated in float steps of 0.01 s.
    assert steps_until(HandsOffState(False), (0.5, 0.1), True) == pytest.approx(30, abs=1)


def test_a_push_takes_the_handle_back_after_the_on_time():
    assert steps_until(HandsOffState(True), (2.5, 0.0), False) == pytest.approx(10, abs=1)
    assert steps_until(HandsOffState(True), (0.0, -1.0), False) == pytest.approx(10, abs=1)


def test_between_the_thresholds_nothing_changes_and_the_timers_restart():
    state = run(HandsOffState(False), [(0.5, 0.0)] * 29 + [(1.5, 0.0)])
    assert not state.hands_off and state.quiet_s == 0.0
    state = run(state, [(0.5, 0.0)] * 29)
    assert not state.hands_off  # the quiet time started again
    off = run(HandsOffState(True), [(2.5, 0.0)] * 9 + [(1.5, 0.0)] + [(2.5, 0.0)] * 9)
    assert off.hands_off


def test_either_component_keeps_the_hands_on():
    assert not run(HandsOffState(False), [(0.0, 0.7)] * 100).hands_off
    assert not run(HandsOffState(False), [(1.2, 0.0)] * 100).hands_off


def test_a_handle_switch_decides_alone():
    assert hands_off_step(HandsOffState(False), 50.0, 5.0, DT, THRESHOLDS, False).hands_off
    assert not hands_off_step(HandsOffState(True), 0.0, 0.0, DT, THRESHOLDS, True).hands_off
