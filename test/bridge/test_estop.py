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

"""The e-stop latch: any node latches it; a reset needs quiet on the bus; ours repeats."""

from azimut_force_guide.bridge.estop import EstopLatch, EstopState
from azimut_force_guide.protocol.messages import Estop, EstopReason
import pytest


@pytest.fixture
def latch():
    return EstopLatch(node_id=0x10, release_s=0.5, repeat_period_s=0.1)


def test_a_latched_frame_from_any_node_latches_once(latch):
    assert latch.on_frame(Estop(3, EstopReason.BUTTON, True, 0), 10.0)
    assert latch.state == EstopState(True, 3, EstopReason.BUTTON, False)
    assert not latch.on_frame(Estop(4, EstopReason.BUTTON, True, 0), 10.1)  # already latched
    assert latch.state.source_node_id == 3  # the first one is who to ask


def test_a_released_frame_does_not_release(latch):
    latch.on_frame(Estop(3, EstopReason.BUTTON, True, 0), 10.0)
    assert not latch.on_frame(Estop(3, EstopReason.BUTTON, False, 1), 10.2)
    assert latch.latched


@pytest.mark.parametrize(('request_s', 'released'), [(10.49, False), (10.51, True)])
def test_reset_needs_the_release_time_of_quiet_on_the_bus(latch, request_s, released):
    latch.on_frame(Estop(3, EstopReason.BUTTON, True, 0), 10.0)
    done, message, release_due = latch.reset(request_s)
    assert done is released and not release_due
    assert latch.latched is not released
    if not released:
        assert 'node 3 still asserts' in message


def test_a_frame_during_the_quiet_time_restarts_it(latch):
    latch.on_frame(Estop(3, EstopReason.BUTTON, True, 0), 10.0)
    latch.on_frame(Estop(3, EstopReason.BUTTON, True, 1), 10.4)
    assert not latch.reset(10.6)[0]
    assert latch.reset(10.91)[0]


def test_reset_of_a_released_latch_is_a_success_saying_so(latch):
    assert latch.reset(0.0) == (True, 'e-stop was not latched', False)


def test_our_own_estop_repeats_at_its_period_until_reset(latch):
    latch.trigger()
    assert latch.state == EstopState(True, 0x10, EstopReason.SOFTWARE_REQUEST, True)
    sent = []
    for k in range(100):
        now_s = 5.0 + k * 0.01
        if latch.due(now_s):
            sent.append(latch.own_frame(now_s, latched=True))
    assert len(sent) == 10
    assert [f.counter for f in sent] == list(range(1, 11))
    done, _, release_due = latch.reset(now_s=1e9)
    assert done and release_due and not latch.due(7.0)
    release = latch.own_frame(7.0, latched=False)
    assert release == Estop(0x10, EstopReason.SOFTWARE_REQUEST, False, 11)


def test_a_frame_latched_by_the_bus_is_not_repeated_by_us(latch):
    latch.on_frame(Estop(3, EstopReason.BUTTON, True, 0), 10.0)
    assert not latch.due(11.0)


def test_our_counter_wraps_at_one_byte(latch):
    latch.trigger()
    counters = [latch.own_frame(k * 0.1, latched=True).counter for k in range(257)]
    assert counters[254:] == [255, 0, 1]
