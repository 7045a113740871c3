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

"""Sample assembly: any order, wrap-around, duplicates, late frames, missing wheels."""

import itertools

from azimut_force_guide.protocol.assembly import Sample, SampleAssembler, WheelSet
from azimut_force_guide.protocol.messages import SteerState, WheelState
from hypothesis import given, settings
from hypothesis import strategies as st
import pytest


def steer(wheel, counter, torque=0.0):
    return SteerState(wheel, torque, 0.0, 0.0, True, False, False, counter)


def wheel(index, counter):
    return WheelState(index, 0, 0.0, True, False, counter)


def feed(assembler, records, t0=0.0):
    out = []
    for k, record in enumerate(records):
        result = assembler.add(record, t0 + k * 1e-4)
        if result is not None:
            out.append(result)
    return out


@pytest.mark.parametrize('order', list(itertools.permutations(range(4))))
def test_any_arrival_order_completes_on_the_fourth(order):
    assembler = SampleAssembler()
    results = feed(assembler, [steer(i, 9, torque=i) for i in order])
    assert len(results) == 1
    sample = results[0]
    assert sample.counter == 9
    assert [s.wheel for s in sample.steer] == [0, 1, 2, 3]
    assert list(sample.torque_nm) == [0.0, 1.0, 2.0, 3.0]
    assert sample.stamp_s == pytest.approx(3e-4)


def test_a_sample_remembers_when_its_first_frame_came():
    assembler = SampleAssembler()
    # Counter 3 begins at 0 s; counter 4 begins before 3 completes (at 0.2 ms), 3 at 0.4 ms.
    records = [steer(0, 3), steer(1, 3), steer(0, 4), steer(2, 3), steer(3, 3)]
    records += [steer(1, 4), steer(2, 4), steer(3, 4)]
    samples = feed(assembler, records, t0=1.0)
    assert [(s.first_stamp_s, s.stamp_s) for s in samples] == [
        (1.0, pytest.approx(1.0004)),
        (pytest.approx(1.0002), pytest.approx(1.0007)),
    ]
    # A counter given up forgets its first frame: one begun again later counts from then.
    feed(assembler, [steer(0, 5)], t0=2.0)
    feed(assembler, [steer(i, 6) for i in range(4)], t0=2.1)  # gives 5 up
    (again,) = feed(assembler, [steer(0, 7), steer(1, 7), steer(2, 7), steer(3, 7)], t0=2.5)
    assert again.oldest_stamp_s == 2.5
    assert Sample(1, again.steer, 9.0).oldest_stamp_s == 9.0  # made by hand: its stamp


def test_counter_wraps_around():
    assembler = SampleAssembler()
    records = [steer(i, c) for c in (254, 255, 0, 1) for i in range(4)]
    assert [s.counter for s in feed(assembler, records)] == [254, 255, 0, 1]
    assert not assembler.problems


def test_copies_of_a_frame_are_counted_as_duplicates():
    # CAN's double reception: the same frame twice, before and after its sample completes.
    assembler = SampleAssembler()
    records = [steer(0, 5, 1.0), steer(0, 5, 1.0), steer(1, 5), steer(2, 5), steer(3, 5)]
    records.append(steer(2, 5))  # after completion
    results = feed(assembler, records)
    assert len(results) == 1 and results[0].steer[0].torque_nm == 1.0
    assert assembler.problems == {'steer_duplicate_frame': 2}
    assert assembler.conflicts == 0


def test_a_different_frame_for_a_pending_wheel_gives_its_counter_up():
    assembler = SampleAssembler()
    records = [steer(0, 5, 1.0), steer(1, 5), steer(0, 5, 9.0), steer(2, 5), steer(3, 5)]
    assert feed(assembler, records) == []  # which wheel-0 reading is the robot's is unknown
    assert assembler.problems == {
        'steer_conflicting_frame': 1,
        'steer_incomplete': 1,
        'steer_late_frame': 2,  # the counter's later frames are refused
    }
    assert assembler.conflicts == 1
    # The next counter is unaffected.
    assert [s.counter for s in feed(assembler, [steer(i, 6) for i in range(4)])] == [6]


def test_a_frame_ahead_of_the_stream_is_not_merged_stale_into_its_counter():
    # Wheel 2 sends (or someone sends for it) a frame labelled with the next counter during
    # this sample: when the robot's own frame of that counter comes, the two disagree, and the
    # sample is given up rather than made of a reading one period old.
    assembler = SampleAssembler()
    ahead = steer(2, 8, torque=0.5)
    records = [steer(0, 7), steer(1, 7), ahead, steer(2, 7), steer(3, 7)]
    assert [s.counter for s in feed(assembler, records)] == [7]
    results = feed(assembler, [steer(i, 8, torque=1.0) for i in range(4)], t0=0.01)
    assert results == []
    assert assembler.problems['steer_conflicting_frame'] == 1


def test_a_different_frame_for_a_complete_sample_is_a_conflict():
    # The sample already went to the guide: it may have been made of the other sender's frame.
    assembler = SampleAssembler()
    records = [steer(i, 5) for i in range(4)] + [steer(3, 5, torque=2.0)]
    assert len(feed(assembler, records)) == 1
    assert assembler.problems == {'steer_conflicting_frame': 1}


def test_a_payload_given_decides_what_is_a_copy():
    assembler = SampleAssembler()
    same = steer(0, 5)
    assembler.add(same, 0.0, b'\x01')
    assembler.add(same, 1e-4, b'\x02')  # the same reading in other bytes: another frame
    assert assembler.conflicts == 1


def test_missing_wheel_is_reported_when_the_next_sample_completes():
    assembler = SampleAssembler()
    results = feed(assembler, [steer(0, 1), steer(1, 1), steer(3, 1)])
    assert results == [] and not assembler.problems
    results = feed(assembler, [steer(i, 2) for i in range(4)], t0=0.01)
    assert [s.counter for s in results] == [2]
    assert assembler.problems['steer_incomplete'] == 1
    # The missing frame arriving now is late: never act on an older sample.
    assert feed(assembler, [steer(2, 1)], t0=0.02) == []
    assert assembler.problems['steer_late_frame'] == 1


def test_interleaved_samples_both_complete_in_order():
    assembler = SampleAssembler()
    records = [steer(0, 3), steer(1, 3), steer(0, 4), steer(2, 3), steer(3, 3)]
    records += [steer(1, 4), steer(2, 4), steer(3, 4)]
    assert [s.counter for s in feed(assembler, records)] == [3, 4]
    assert not assembler.problems


def test_garbage_counters_do_not_grow_without_bound():
    assembler = SampleAssembler()
    feed(assembler, [steer(0, c) for c in range(0, 100, 7)])
    assert len(assembler._steer._pending) <= 5
    assert assembler.problems['steer_incomplete'] >= 9


def test_silence_resets_the_counter_history():
    assembler = SampleAssembler(stale_after_s=0.5)
    feed(assembler, [steer(i, 100) for i in range(4)])
    # After 10 s of silence the robot restarts at a counter that looks "behind": accept it.
    results = feed(assembler, [steer(i, 50) for i in range(4)], t0=10.0)
    assert [s.counter for s in results] == [50]


def test_wheel_sets_are_attached_when_complete_first():
    assembler = SampleAssembler()
    results = feed(assembler, [wheel(i, 8) for i in range(4)] + [steer(i, 8) for i in range(4)])
    assert isinstance(results[0], WheelSet) and results[0].counter == 8
    assert isinstance(results[1], Sample) and results[1].wheels is results[0]
    # Wheel frames after the steer frames: the sample goes out without them, the set later.
    results = feed(assembler, [steer(i, 9) for i in range(4)] + [wheel(i, 9) for i in range(4)])
    assert isinstance(results[0], Sample) and results[0].wheels is None
    assert isinstance(results[1], WheelSet) and results[1].counter == 9


def test_a_wheel_set_of_the_same_counter_a_lap_ago_is_not_attached():
    assembler = SampleAssembler(stale_after_s=0.64)
    feed(assembler, [wheel(i, 8) for i in range(4)] + [steer(i, 8) for i in range(4)])
    # The wheel modules fall silent; the steer stream runs on through a lap of the counter.
    for lap_counter in range(9, 256 + 8):
        t0 = (lap_counter - 8) * 0.01
        feed(assembler, [steer(i, lap_counter % 256) for i in range(4)], t0=t0)
    (sample,) = feed(assembler, [steer(i, 8) for i in range(4)], t0=2.56)
    assert sample.counter == 8 and sample.wheels is None


def test_replay_mode_keeps_an_older_sample_open_until_it_completes():
    # 5: w0 w1 w2 | 6: w0..w3 | 5: w3  ->  both complete, in completion order.
    assembler = SampleAssembler(drop_older=False)
    records = [steer(0, 5), steer(1, 5), steer(2, 5)] + [steer(i, 6) for i in range(4)]
    records.append(steer(3, 5))
    assert [s.counter for s in feed(assembler, records)] == [6, 5]
    assert not assembler.problems
    # ...and a still older counter is given up once more than four are open.
    for c in range(10, 16):
        feed(assembler, [steer(0, c)])
    assert assembler.problems['steer_incomplete'] >= 1


def test_live_mode_gives_the_older_sample_up():
    assembler = SampleAssembler(drop_older=True)
    records = [steer(0, 5), steer(1, 5), steer(2, 5)] + [steer(i, 6) for i in range(4)]
    records.append(steer(3, 5))
    assert [s.counter for s in feed(assembler, records)] == [6]
    assert assembler.problems['steer_incomplete'] == 1
    assert assembler.problems['steer_late_frame'] == 1
    # Wheel 3's frame of 5 after its frame of 6: not one sender's order. Offline it is only
    # counted (nothing acts on it there).
    assert assembler.conflicts == 1
    offline = SampleAssembler(drop_older=False)
    feed(offline, [steer(i, 5) for i in range(4)] + [steer(i, 6) for i in range(4)])
    feed(offline, [steer(3, 5, torque=1.0)], t0=0.01)
    assert offline.problems['steer_late_frame'] == 1 and offline.conflicts == 0


# A stream of STEER_STATE frames as (counter, wheel, time step): mostly whole samples in
# order, with shuffles, duplicates (copies of a frame) and conflicts (another frame for the
# same wheel), a sample sent twice (the same frames, or other ones), drops, counter jumps and
# silences longer than stale_after_s, between samples and inside one.
_streams = st.lists(
    st.tuples(
        st.sampled_from(
            [
                'whole',
                'whole',
                'whole',
                'shuffled',
                'partial',
                'duplicate',
                'conflict',
                'again',
                'again_other',
                'torn',
            ]
        ),
        st.integers(1, 200),
        st.sampled_from([1e-3, 1e-3, 0.5, 2.0]),
        st.permutations(range(4)),
    ),
    max_size=30,
)


def _frames_of(stream):
    """(counter, wheel, stamp, payload) of each frame; equal payloads are copies of a frame."""
    frames, counter, stamp = [], 0, 0.0
    for kind, jump, gap, order in stream:
        counter = (counter + {'partial': jump, 'again': 0, 'again_other': 0}.get(kind, 1)) % 256
        stamp += 1e-3 if kind == 'torn' else gap  # torn: on time, then a silence inside
        wheels = {
            'partial': list(order[:2]),
            'duplicate': [order[0], order[0], 1, 2, 3, 0],
            'conflict': [order[0], order[0], 1, 2, 3, 0],
        }.get(kind, list(order) if kind == 'shuffled' else [0, 1, 2, 3])
        seen = set()
        for k, index in enumerate(wheels):
            torn = gap if kind == 'torn' and k > 1 else 0.0
            other = kind == 'again_other' or (kind == 'conflict' and index in seen)
            seen.add(index)
            payload = counter * 100 + index * 10 + other
            frames.append((counter, index, stamp + k * 1e-4 + torn, payload))
        if kind == 'torn':
            stamp += gap
    return frames


@settings(max_examples=300, deadline=None)
@given(_streams, st.integers(1, 9), st.booleans())
def test_rows_assemble_as_records_do(stream, block, drop_older):
    import numpy as np

    frames = _frames_of(stream)
    reference = SampleAssembler(stale_after_s=1.0, drop_older=drop_older)
    expected = []
    for row, (counter, index, stamp, payload) in enumerate(frames):
        sample = reference.add(steer(index, counter, torque=float(row)), stamp, payload)
        if sample is not None:
            expected.append((tuple(int(t) for t in sample.torque_nm), row))
    assembler = SampleAssembler(stale_after_s=1.0, drop_older=drop_older)
    got = []
    for start in range(0, len(frames), block):
        part = np.array(frames[start:start + block]).reshape(-1, 4)
        samples, last = assembler.add_rows(
            True,
            part[:, 0].astype(int),
            part[:, 1].astype(int),
            part[:, 2],
            np.arange(start, start + len(part)),
            part[:, 3].astype(int),
        )
        pairs = zip(samples.tolist(), last.tolist(), strict=True)
        got += [(tuple(rows), row) for rows, row in pairs]
    assert got == expected
    assert assembler.problems == reference.problems
    assert sorted(assembler.pending_rows) == sorted(
        int(s.torque_nm) for s in reference._steer.pending_items
    )
