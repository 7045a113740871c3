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

"""The command gate: what it forwards, what it replaces by a stop, and its own stops."""

from azimut_force_guide.bridge.command_gate import CommandGate
from azimut_force_guide.protocol.codec import AzimutCodec
import pytest

CODEC = AzimutCodec()
TIMEOUT_S = 0.05


@pytest.fixture
def gate():
    gate = CommandGate(CODEC.encode, TIMEOUT_S, command_period_s=0.01)
    # Samples 10, 11, 12 read at 1.00, 1.01, 1.02 s (steady clock), stamped 100.x s.
    for k in range(3):
        gate.remember(stamp_ns=stamp(k), counter=10 + k, sampled_s=1.0 + k * 0.01)
    return gate


def stamp(k):
    """Stamp of sample k, integer ns."""
    return 100_000_000_000 + k * 10_000_000


def decoded(decision):
    return CODEC.decode(*decision.frame)


def test_a_fresh_traced_command_goes_out_naming_its_sample(gate):
    decision = gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03)
    assert decision.forwarded and decision.reason == ''
    command = decoded(decision)
    assert command.sample_counter == 12 and command.enable and command.mode == 1
    assert command.icr_x == pytest.approx(0.6, abs=1e-4)
    assert gate.counts['commands_forwarded'] == 1


@pytest.mark.parametrize(('now_s', 'forwarded'), [(1.0699, True), (1.0701, False)])
def test_staleness_is_the_read_time_plus_the_timeout(gate, now_s, forwarded):
    decision = gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=now_s)
    assert decision.forwarded is forwarded
    if not forwarded:
        assert decision.reason == 'stale_sample' and decoded(decision).sample_counter == 12


def test_a_hold_replaces_the_command_by_a_stop_that_still_names_the_sample(gate):
    decision = gate.decide(0.6, 0.8, -0.4, stamp(1), now_s=1.02, held_by='estop')
    stop = decoded(decision)
    assert not decision.forwarded and decision.reason == 'estop'
    assert (stop.enable, stop.velocity_ratio, stop.sample_counter) == (False, 0.0, 11)


def test_a_second_moving_answer_to_one_sample_is_a_stop(gate):
    # Two commanders on icr_command (a stray guide, a publisher copying the stamps): the
    # second's command had followed the first's, a faulted guide's stop included.
    assert gate.decide(0.6, 0.8, 0.0, stamp(1), now_s=1.02).reason == ''  # a stop, answered
    second = gate.decide(-0.9, 0.1, -0.9, stamp(1), now_s=1.02)
    assert (second.forwarded, second.reason) == (False, 'second_answer')
    assert decoded(second).sample_counter == 11 and not decoded(second).enable
    # A guide's own stop after its answer (a fault, a disable) still goes out as a stop.
    assert gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03).forwarded
    stop = gate.decide(0.6, 0.8, 0.0, stamp(2), now_s=1.03)
    assert stop.forwarded and not decoded(stop).enable
    assert gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03).reason == 'second_answer'
    assert gate.counts['stops_second_answer'] == 2


def test_counters_on_the_bus_never_go_back(gate):
    assert gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03).forwarded
    old = gate.decide(0.6, 0.8, -0.4, stamp(1), now_s=1.03)
    assert old.reason == 'out_of_order' and decoded(old).sample_counter == 12
    held = gate.decide(0.6, 0.8, -0.4, stamp(0), now_s=1.03, held_by='robot_fault')
    assert decoded(held).sample_counter == 12


def test_the_order_is_the_read_times_not_the_stamps_a_clock_step_would_upset(gate):
    # The wall clock stepped back 2 s after sample 12 (an NTP step): sample 13 is stamped
    # before all three, read after them. It is the newest: answered, not out of order.
    stepped = stamp(3) - 2_000_000_000
    gate.remember(stamp_ns=stepped, counter=13, sampled_s=1.03)
    assert gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03).forwarded
    decision = gate.decide(0.6, 0.8, -0.4, stepped, now_s=1.035)
    assert decision.forwarded and decoded(decision).sample_counter == 13
    # And the one read before it, answered late, still is out of order.
    assert gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.036).reason == 'out_of_order'


def test_an_unknown_stamp_is_untraceable(gate):
    assert gate.decide(0.6, 0.8, -0.4, stamp(7), now_s=1.03).reason == 'untraceable_stamp'


def test_a_forgotten_sample_is_untraceable(gate):
    gate.forget_samples()
    assert gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03).reason == 'untraceable_stamp'


def test_the_trace_keeps_only_the_newest_samples(gate):
    for k in range(3, 200):
        gate.remember(stamp(k), (10 + k) % 256, 1.0 + k * 0.01)
    assert gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=2.99).reason == 'untraceable_stamp'
    assert gate.decide(0.6, 0.8, -0.4, stamp(199), now_s=2.99).forwarded


@pytest.mark.parametrize(
    ('icr', 'reason'),
    [
        ((float('inf'), 0.0, 0.5), 'not_finite'),
        ((0.6, float('nan'), 0.5), 'not_finite'),
        ((1.5, 0.0, 0.5), 'out_of_range'),
        ((0.6, 0.8, 1.5), 'out_of_range'),
    ],
)
def test_values_the_protocol_cannot_carry_become_stops(gate, icr, reason):
    decision = gate.decide(*icr, stamp(2), now_s=1.03)
    assert decision.reason == reason and decoded(decision).velocity_ratio == 0.0


def test_a_stop_holds_the_last_forwarded_icr(gate):
    gate.decide(0.6, 0.8, -0.4, stamp(1), now_s=1.02)
    stop = decoded(gate.decide(0.0, 1.0, 0.3, stamp(2), now_s=1.2))  # stale
    assert (stop.icr_x, stop.icr_z) == (pytest.approx(0.6, abs=1e-4), pytest.approx(0.8, abs=1e-4))


def test_without_commands_stops_go_out_at_the_command_period(gate):
    gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03)
    assert gate.tick(1.079) is None  # within the timeout: not yet
    stops = [gate.tick(1.08 + k * 0.005) for k in range(20)]
    sent = [CODEC.decode(*s) for s in stops if s is not None]
    assert len(sent) == 10 and all(not s.enable for s in sent)
    assert gate.timed_out and gate.counts['command_timeouts'] == 1


def test_a_hold_sends_stops_even_while_commands_come(gate):
    gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03)
    assert gate.tick(1.04) is None
    assert gate.tick(1.04, held_by='estop') is not None
    assert gate.counts['stops_estop'] == 1


def test_a_hold_that_begins_after_a_moving_command_stops_at_once(gate):
    # Not at the next command period: the robot must not run on the last moving command.
    gate.decide(0.6, 0.8, -0.4, stamp(2), now_s=1.03)
    assert gate.tick(1.031) is None
    assert not CODEC.decode(*gate.tick(1.031, held_by='estop')).enable
    assert gate.tick(1.032, held_by='estop') is None  # then at the command rate
    assert gate.tick(1.041, held_by='estop') is not None
    # A hold after a stop waits for the command period, as before.
    gate.decide(0.6, 0.8, 0.0, stamp(2), now_s=1.045)  # ratio 0: a stop
    assert gate.tick(1.046, held_by='estop') is None
