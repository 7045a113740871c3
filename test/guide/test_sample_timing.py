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

"""Sample timing: the rate over a window and the samples missing from its span."""

from azimut_force_guide.guide.sample_timing import SampleTiming
import pytest


def timing(stamps, window=10):
    measured = SampleTiming(window, rate_hz=100.0, max_gap_s=0.05)
    for stamp in stamps:
        measured.add(stamp)
    return measured


def test_rate_once_the_window_is_full():
    assert timing([k * 0.01 for k in range(9)]).measured_rate_hz is None
    assert timing([k * 0.0125 for k in range(10)]).measured_rate_hz == pytest.approx(80.0)


def test_missing_samples_in_the_span():
    measured = timing([k * 0.01 for k in range(12) if k not in (3, 7)])
    assert (measured.span_samples, measured.lost_in_window, measured.lost_total) == (12, 2, 2)


def test_jitter_and_bursts_are_not_loss():
    stamps = [0.0, 0.013, 0.018, 0.03, 0.07, 0.0701, 0.0702, 0.0703, 0.08]
    assert timing(stamps).lost_in_window == 0


def test_a_silence_or_a_clock_going_back_starts_afresh():
    measured = timing([0.0, 0.01, 0.02, 5.0, 5.01])
    assert measured.span_samples == 2 and measured.lost_total == 0
    measured.add(1.0)
    assert measured.span_samples == 1


def test_adding_a_stamp_gives_the_periods_since_the_newest_one():
    measured = SampleTiming(5, 100.0, 0.05)
    # The first; one period; two lost; a burst (at least 1); a silence of 296 periods, and
    # after its fresh start a clock going back (at least 1).
    stamps = [0.0, 0.01, 0.04, 0.0401, 3.0, 2.0]
    assert [measured.add(stamp) for stamp in stamps] == [1, 1, 3, 1, 296, 1]
    assert measured.lost_total == 2  # the silence is the stale check's, not loss


def test_a_shorter_window_keeps_the_newest_stamps():
    measured = timing([k * 0.01 for k in range(10)])
    measured.set_window(4)
    assert measured.full and measured.span_samples == 4
