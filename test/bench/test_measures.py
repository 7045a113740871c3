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

"""The benchmarks' own arithmetic on hand-made inputs (their numbers are never asserted)."""

import os
import subprocess
import sys
import time

from azimut_force_guide.protocol import AzimutCodec, IcrCommand, SteerState
from bench.common import ICR_COMMAND_ID, ROOT, sample_frames, STEER_IDS
from bench.latency import (
    answered,
    condition_label,
    condition_suffix,
    FixedAnswer,
    read_queued,
    ReceiveStamps,
    Robot,
    run_bringup,
    run_relay,
    split_cpus,
    stages_us,
    WARM_UP_S,
)
from bench.memory import growth_kib_per_min
import can
import pytest

CODEC = AzimutCodec()


def steer(wheel, counter):
    return CODEC.encode(SteerState(wheel, 0.0, 0.0, 0.0, True, False, False, counter))


def command(counter):
    return CODEC.encode(IcrCommand(1.0, 0.0, 0.0, 1, False, counter))


def test_latency_is_last_steer_frame_to_the_first_command_of_that_sample():
    frames = []
    t = 0.0
    for n in range(400):
        counter = n % 256
        for wheel in range(4):
            frames.append((t + 0.0001 * wheel, *steer(wheel, counter)))
        last = t + 0.0003
        if n % 10 != 9:  # every tenth sample is superseded: no command of its own
            frames.append((last + 0.002, *command(counter)))
            frames.append((last + 0.004, *command(counter)))  # a repeat: not counted again
        t += 0.01
    pairs, samples = answered(frames, CODEC)
    values, unanswered = [command - sent for sent, command in pairs], samples - len(pairs)
    assert [sent for sent, _ in pairs] == pytest.approx(
        [n * 0.01 + 0.0003 for n in range(400) if n * 0.01 + 0.0003 > WARM_UP_S and n % 10 != 9]
    )
    after_warm_up = sum(1 for n in range(400) if n * 0.01 + 0.0003 > WARM_UP_S)
    assert samples == after_warm_up
    assert unanswered == sum(
        1 for n in range(400) if n * 0.01 + 0.0003 > WARM_UP_S and n % 10 == 9
    )
    assert values == pytest.approx([0.002] * (samples - unanswered))


def test_the_monitor_reads_after_the_run_every_frame_with_its_send_stamp():
    channel = 'test-read-queued'
    with can.Bus(interface='virtual', channel=channel) as monitor, can.Bus(
        interface='virtual', channel=channel
    ) as sender:
        stamps = []
        for n in range(300):
            frame_id, data = steer(n % 4, n % 256)
            sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
            stamps.append(time.time())
        frames = read_queued(monitor)
    assert [row[1:] for row in frames] == [steer(n % 4, n % 256) for n in range(300)]
    # Stamped when sent (before the clock read that follows each send), not when read.
    assert all(row[0] <= stamp for row, stamp in zip(frames, stamps, strict=True))
    assert all(row[0] >= stamp for row, stamp in zip(frames[1:], stamps[:-1], strict=True))


def test_memory_growth_is_the_fitted_slope_after_the_warm_up():
    times = [10.0 * i for i in range(60)]
    rss = [100_000 + (0 if t < 120 else 5 * (t - 120) / 60) for t in times]
    assert growth_kib_per_min(times, rss, 120.0) == pytest.approx(5.0)


def test_a_latency_result_is_filed_and_labelled_by_the_condition_it_ran_under():
    assert condition_suffix(False, 0) == ''
    assert condition_suffix(True, 0) == '-pm-qos'
    assert condition_suffix(True, 2) == '-pm-qos-load2'
    assert condition_label({'pm_qos': False}) == 'as is'  # results written before the option
    assert condition_label({'pm_qos': True, 'cpu_load': 2}) == 'PM QoS 0 us, 2 busy processes'
    assert condition_suffix(False, 0, robot_pinned=True) == '-pinned'
    assert condition_label({'robot_cpu': None}) == 'as is'
    assert condition_label({'robot_cpu': 1}) == 'the robot alone on CPU 1'


def test_pinning_gives_the_robot_the_last_cpu_and_this_process_the_others():
    assert split_cpus({0, 1}) == (1, {0})
    assert split_cpus({3, 0, 5}) == (5, {0, 3})
    with pytest.raises(SystemExit, match='two CPUs'):
        split_cpus({0})


def test_the_bridge_alone_hands_every_sample_to_the_fixed_answer_and_sends_its_command():
    # --bridge-alone: the bridge node with FixedAnswer in the guide's place, on the virtual
    # bus. Its command (ratio 0) is also what a stop looks like on the bus: the answer's own
    # count says that the samples reached it (the guide's answers would leave it at 0).
    answer = FixedAnswer()
    count = int(WARM_UP_S * 100) + 20
    frames, faults = run_bringup(
        100.0, count, sample_frames(100.0), {}, 'virtual', fixed_answer=answer
    )
    assert faults is None  # no guide
    pairs, samples = answered(frames, CODEC)
    assert samples > 0 and len(pairs) == samples
    assert answer.samples >= samples  # the warm-up's samples too
    commands = [CODEC.decode(frame_id, data) for _, frame_id, data in frames
                if frame_id == ICR_COMMAND_ID]
    assert {(c.icr_x, c.icr_z, c.velocity_ratio) for c in commands} == {FixedAnswer.COMMAND}


def test_a_bringup_run_leaves_no_dds_participant_behind_for_the_runs_after_it():
    # Each run's nodes are frozen with the heap (freeze_heap, as run_node does); before the
    # fix every run left its context's DDS participant and 8 threads alive.
    def threads():
        return len(os.listdir('/proc/self/task'))

    count = int(WARM_UP_S * 100) + 5
    after = []
    for answer in (FixedAnswer(), None, FixedAnswer()):  # the bridge alone, bringup, again
        run_bringup(100.0, count, sample_frames(100.0), {}, 'virtual', fixed_answer=answer)
        after.append(threads())
    assert after[2] - after[0] < 8  # a leak: 16 more (a thread ending elsewhere: fewer)


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason='one CPU: nothing to pin away')
def test_pinned_threads_stay_on_their_cpu_and_so_do_threads_started_after():
    # In a child: pinning this test process would pin the rest of the suite.
    cpu = min(os.sched_getaffinity(0))
    script = (
        'import os, threading\n'
        'from bench.latency import pin_threads\n'
        'started = threading.Event()\n'
        'before = threading.Thread(target=started.wait, daemon=True)\n'
        'before.start()\n'
        f'pin_threads({{{cpu}}})\n'
        'after = threading.Thread(target=started.wait, daemon=True)\n'
        'after.start()\n'
        'for task in sorted(os.listdir("/proc/self/task")):\n'
        '    print(sorted(os.sched_getaffinity(int(task))))\n'
        'started.set()\n'
    )
    done = subprocess.run(
        [sys.executable, '-c', script],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
        timeout=60,
    )
    lines = done.stdout.splitlines()
    assert len(lines) >= 3  # the main thread, one started before and one after the pinning
    assert set(lines) == {f'[{cpu}]'}


def test_the_answering_thread_notes_when_it_took_each_steer_state_frame():
    channel = f'stamps-{time.monotonic_ns()}'
    sender = can.Bus(interface='virtual', channel=channel)
    taken = {}
    bus = can.Bus(interface='virtual', channel=channel)
    reader = ReceiveStamps(bus, taken, clock=lambda: 42.0)
    try:
        for frame_id, data in (steer(0, 5), command(5)):
            sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        first, second = reader.recv(1.0), reader.recv(1.0)
        assert taken == {first.timestamp: 42.0}  # the command is no STEER_STATE frame
        assert second.arbitration_id == command(5)[0]
        assert reader.channel_info == bus.channel_info  # the rest is the bus's
    finally:
        sender.shutdown()
        reader.shutdown()


def test_the_latency_splits_into_the_wait_for_the_frame_and_the_answer():
    pairs = [(1.0, 1.0003), (2.0, 2.0005), (3.0, 3.0001)]
    taken = {1.0: 1.0001, 2.0: 2.0002}  # the third never taken through the stamps: left out
    stages = stages_us(pairs, taken)
    assert stages['wait_p50_us'] == pytest.approx(150.0)
    assert stages['answer_p50_us'] == pytest.approx(250.0)
    assert stages_us(pairs, {}) == {}


def test_on_udp_multicast_the_robots_process_sees_its_samples_and_every_answer():
    # The plumbing of --bus udp_multicast: the robot and the monitor in a process of their
    # own, the relay here; the monitor's frames come back, the relay's answers among them.
    count = int(WARM_UP_S * 100) + 20
    frames = run_relay(100.0, count, sample_frames(100.0), CODEC, {}, 'udp_multicast')
    pairs, samples = answered(frames, CODEC)
    assert samples >= 19  # the samples after the warm-up (the first may straddle it)
    assert len(pairs) == samples  # the relay answers each
    assert all(command > sent for sent, command in pairs)


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason='pinning the robot needs two CPUs')
@pytest.mark.parametrize('pinned', [True, False])
def test_the_robots_process_runs_on_the_cpu_it_was_given_and_only_then(pinned):
    cpus = os.sched_getaffinity(0)
    cpu = max(cpus) if pinned else None
    # A multicast group of this test's own (the bench draws its groups from 239.77.x.y).
    channel = f'239.78.{os.getpid() % 250 + 1}.{int(pinned) + 1}'
    robot = Robot('udp_multicast', channel, cpu)
    robot.play(sample_frames(100.0), 100.0, 5)
    frames = robot.frames()
    assert sum(frame_id in STEER_IDS for _, frame_id, _ in frames) == 20  # its own, watched
    assert robot.cpus == ({cpu} if pinned else cpus)
