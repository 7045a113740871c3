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

"""
The demo end to end: a few seconds of a simulated trial, its summary, plots and bag.

In one process on the virtual bus here; as separate processes over vcan0 in the vcan tier.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
import signal
import subprocess
import sys
import types
import uuid

from azimut_force_guide import demo, ros_domain
from azimut_force_guide.analysis.bag_reader import read_trial_bag
from azimut_force_guide.analysis.plots import PLOT_FILES
from azimut_force_guide.cli import main
from azimut_force_guide.errors import AzimutError
from azimut_force_guide.parameters import ROBOT_PROFILE
import pytest
import yaml

from .support import another_private_domain, TIMING_CAUSES

PNG = b'\x89PNG\r\n\x1a\n'


def trial_folder(out: Path) -> Path:
    folders = [p for p in out.iterdir() if p.is_dir()]
    assert len(folders) == 1, folders
    return folders[0]


def topic_counts(folder: Path) -> dict[str, int]:
    metadata = yaml.safe_load((folder / 'bag' / 'metadata.yaml').read_text())
    info = metadata['rosbag2_bagfile_information']
    return {
        t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']
    }


def check_trial(folder: Path, printed: str) -> None:
    assert 'Trial summary:' in printed and 'mean speed' in printed and 'push force' in printed
    assert (folder / 'summary.txt').read_text().startswith('goal reached: NO')  # time limit
    for name in PLOT_FILES.values():
        assert (folder / name).read_bytes().startswith(PNG)
    assert topic_counts(folder)['/sim/course'] == 1


def test_progress_lines_follow_the_trials_clock_and_the_last_is_always_printed():
    # The clock is injected: in lockstep it is the simulated one, and a trial of seconds may
    # be over in less than a second of wall time (no line was printed then).
    now = [0.0]
    out = io.StringIO()
    progress = demo._Progress(
        types.SimpleNamespace(latest={}, error=''), 1.0, out, lambda: now[0]
    )
    for time_s in (0.5, 1.0, 1.2, 3.7):
        now[0] = time_s
        progress.tick()
    progress.tick(last=True)
    assert [line.split()[0] for line in out.getvalue().splitlines()] == ['1.0', '3.7', '3.7']


def test_a_recording_that_stopped_stops_the_trial():
    # A full disk: the recorder stops writing (its executor spins on); the trial must not
    # go on unrecorded until its end.
    recorder = types.SimpleNamespace(latest={}, error='')
    progress = demo._Progress(recorder, 1.0, io.StringIO(), lambda: 0.0)
    progress.tick()
    recorder.error = 'bag: recording stopped: [Errno 28] No space left on device'
    with pytest.raises(AzimutError, match='demo: bag: recording stopped: .*No space'):
        progress.tick()


def test_a_short_demo_in_one_process_in_lockstep(tmp_path, capsys):
    # Lockstep: the simulated robot waits for each answer and every node runs on its clock,
    # so the trial is the same whatever the load of the machine: strict numbers.
    args = ['demo', '--course', 'straight_4m', '--max-time', '3.5', '--lockstep']
    args += ['--domain-id', another_private_domain(97)]  # not a demo's the user runs
    assert main([*args, '--out', str(tmp_path / 'a')]) == 0
    printed = capsys.readouterr().out
    assert ' s  x ' in printed  # progress lines
    folder = trial_folder(tmp_path / 'a')
    check_trial(folder, printed)
    counts = topic_counts(folder)
    # 350 samples of 10 ms, every one answered: one message per sample on each topic.
    for topic in ('/sim/ground_truth/odom', '/joint_states', '/icr_command', '/cmd_twist'):
        assert counts[topic] >= 350, counts
    data = read_trial_bag(folder / 'bag')
    assert data.guide_faults == 0
    assert not any(str(key).startswith('demo-') for key in ros_domain._CLAIMS)  # released
    moved_m = data.true_pose.values[-1, 1] - data.true_pose.values[0, 1]
    assert moved_m > 0.1  # the user pushed from 1 s on and the robot went ahead (+y)
    # analyze reads the demo's bag back into the same numbers the demo printed.
    assert main(['analyze', str(folder / 'bag'), '--out', str(tmp_path / 'again')]) == 0
    again = json.loads((tmp_path / 'again' / 'metrics.json').read_text())
    first = json.loads((folder / 'metrics.json').read_text())
    assert again == {**first, 'source': again['source']}
    assert again['force_delay_s'] is not None and again['force_rms_n'] is not None
    # The same trial again (same seed): the same numbers.
    assert main([*args, '--out', str(tmp_path / 'b')]) == 0
    repeat = json.loads((trial_folder(tmp_path / 'b') / 'metrics.json').read_text())
    assert repeat == {**first, 'source': repeat['source']}


def test_lockstep_needs_one_process(tmp_path, capsys):
    args = ['demo', '--lockstep', '--processes', '--out', str(tmp_path / 'out')]
    assert main(args) == 1
    assert 'one process' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('domain', ['0', '102', '-1'])
def test_a_domain_that_cannot_be_a_demos_is_a_clear_error_and_leaves_nothing(
    tmp_path, capsys, domain
):
    # 0 is ROS's default, where a robot's nodes run: the demo's commands would reach them.
    args = ['demo', '--domain-id', domain, '--out', str(tmp_path / 'out')]
    assert main(args) == 1
    assert f'DDS domain {domain}: choose one in 1..101' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


def test_an_unknown_course_is_a_clear_error_and_leaves_nothing(tmp_path, capsys):
    assert main(['demo', '--course', 'nowhere', '--out', str(tmp_path / 'out')]) == 1
    assert "unknown course 'nowhere'" in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


# Slow motion on the host too: the test must pass on a machine busy with other work.
PROCESSES_SLOW_MOTION = 4.0


def test_the_demo_as_separate_processes_over_udp_multicast(tmp_path, capsys):
    # Real time across processes: what holds at any speed of the machine. The processes start,
    # talk over python-can's udp_multicast (the robot's layout on a machine without CAN; the
    # nodes' SocketCAN path is the vcan tier's), record the trial and stop cleanly; the robot
    # moves. How well they keep up is not asserted.
    scale = PROCESSES_SLOW_MOTION
    scaled = tmp_path / 'scaled.yaml'
    # The robot's rate and every timeout, for every node.
    parameters = {
        'rate_hz': 100.0 / scale,
        'command_rate_hz': 100.0 / scale,
        'command_timeout_s': 0.05 * scale,
        'input_timeout_s': 0.2 * scale,
        'watchdog_s': 0.1 * scale,
        # The simulated firmware's ROBOT_STATUS comes every tenth sample: slowed down with it.
        'robot_status_timeout_s': 0.35 * scale,
    }
    # The robot's torque low-pass (12 Hz) must stay below the slowed rate's Nyquist frequency.
    guide = {'filter_cutoff_hz': ROBOT_PROFILE['filter_cutoff_hz'].value / scale}
    scaled.write_text(
        yaml.safe_dump(
            {'/**': {'ros__parameters': parameters}, '/**/force_guide': {'ros__parameters': guide}}
        )
    )
    group = f'239.77.{uuid.uuid4().int % 250 + 1}.{uuid.uuid4().int % 250 + 1}'
    status = main(
        [
            'demo',
            '--processes',
            '--bus-type',
            'udp_multicast',
            '--can-interface',
            group,
            '--course',
            'straight_4m',
            '--out',
            str(tmp_path / 'out'),
            '--max-time',
            '5.0',
            '--params-file',
            str(scaled),
            '--quiet',
            '--domain-id',
            another_private_domain(80),
        ]
    )
    captured = capsys.readouterr()
    printed = captured.out
    folder = trial_folder(tmp_path / 'out')
    logs = {p.name: p.read_text() for p in folder.glob('*.log')}
    assert status == 0, (printed, captured.err, logs)
    assert f'separate processes over udp_multicast {group}' in printed
    assert sorted(logs) == ['bringup.log', 'simulator.log']
    assert not any('Traceback' in text or 'FATAL' in text for text in logs.values()), logs
    check_trial(folder, printed)
    counts = topic_counts(folder)
    assert all(counts[t] > 0 for t in ('/joint_states', '/icr_command', '/odom')), counts
    data = read_trial_bag(folder / 'bag')
    moved_m = data.true_pose.values[-1, 1] - data.true_pose.values[0, 1]
    # Commands reached the simulated robot and it went ahead; on a machine too busy to keep
    # real time a timing fault may hold it instead, and then the log must say so.
    timing_fault = any(cause in logs['bringup.log'] for cause in TIMING_CAUSES)
    assert moved_m > 0.0 or timing_fault, logs


def test_sigterm_finishes_the_bag_as_ctrl_c_does(tmp_path):
    # kill, timeout, a cancelled CI job: the demo's cleanup must run (the bag's metadata and
    # last chunk written). Python's default had ended the process at once, the bag unreadable.
    command = [sys.executable, '-m', 'azimut_force_guide', 'demo', '--course', 'straight_4m']
    command += ['--max-time', '120', '--out', str(tmp_path / 'out')]
    command += ['--domain-id', another_private_domain(70)]
    demo_process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    try:
        for line in demo_process.stdout:
            if line.split()[-1:] == ['s'] or ' s  ' in line:
                break  # a progress line: the trial runs, the bag is being written
        demo_process.send_signal(signal.SIGTERM)
        assert demo_process.wait(timeout=120) == 130  # as after Ctrl-C
    finally:
        demo_process.kill()
        demo_process.wait()
    counts = topic_counts(trial_folder(tmp_path / 'out'))  # metadata.yaml is there
    assert counts['/joint_states'] > 0 and counts['/icr_command'] > 0
