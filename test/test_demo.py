"""The demo end to end: a few seconds of a simulated trial, its summary, plots and bag.

In one process on the virtual bus here; as separate processes over vcan0 in the vcan tier.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from azimut_force_guide.analysis.bag_reader import read_trial_bag
from azimut_force_guide.analysis.plots import PLOT_FILES
from azimut_force_guide.cli import main
from test.can_tiers import TIME_SCALE, make_tier

PNG = b'\x89PNG\r\n\x1a\n'


def trial_folder(out: Path) -> Path:
    folders = [p for p in out.iterdir() if p.is_dir()]
    assert len(folders) == 1, folders
    return folders[0]


def check_trial(folder: Path, printed: str, simulated_s: float, logs=None) -> None:
    assert 'Trial summary:' in printed and 'mean speed' in printed and 'push force' in printed
    assert (folder / 'summary.txt').read_text().startswith('goal reached: NO')  # time limit
    for name in PLOT_FILES.values():
        assert (folder / name).read_bytes().startswith(PNG)
    metadata = yaml.safe_load((folder / 'bag' / 'metadata.yaml').read_text())
    info = metadata['rosbag2_bagfile_information']
    counts = {
        t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']
    }
    samples = simulated_s * 100
    assert counts['/sim/ground_truth/odom'] >= 0.95 * samples
    assert counts['/joint_states'] >= 0.8 * samples, counts
    assert counts['/icr_command'] >= 0.8 * samples, counts
    assert counts['/sim/course'] == 1
    data = read_trial_bag(folder / 'bag')
    moved_m = data.true_pose.values[-1, 1] - data.true_pose.values[0, 1]
    assert moved_m > 0.1  # the user pushed from 1 s on and the robot went ahead (+y)
    assert data.guide_faults == 0, logs


def test_a_short_demo_in_one_process(tmp_path, capsys):
    status = main(['demo', '--course', 'straight_4m', '--out', str(tmp_path), '--max-time', '3.5'])
    assert status == 0
    printed = capsys.readouterr().out
    assert ' s  x ' in printed  # progress lines
    folder = trial_folder(tmp_path)
    check_trial(folder, printed, 3.5)
    # analyze reads the demo's bag back into the same numbers the demo printed.
    assert main(['analyze', str(folder / 'bag'), '--out', str(tmp_path / 'again')]) == 0
    again = json.loads((tmp_path / 'again' / 'metrics.json').read_text())
    assert again == {
        **json.loads((folder / 'metrics.json').read_text()),
        'source': again['source'],
    }
    assert again['force_delay_s'] is not None and again['force_rms_n'] is not None


def test_an_unknown_course_is_a_clear_error_and_leaves_nothing(tmp_path, capsys):
    assert main(['demo', '--course', 'nowhere', '--out', str(tmp_path / 'out')]) == 1
    assert "unknown course 'nowhere'" in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


@pytest.mark.vcan
def test_the_demo_as_separate_processes_over_vcan(tmp_path, capsys):
    tier = make_tier('vcan')
    tier.set_link(True)
    scaled = tmp_path / 'scaled.yaml'
    # Slow motion for the emulated guest: the robot's rate and every timeout, for every node.
    parameters = {
        'rate_hz': 100.0 / TIME_SCALE,
        'command_rate_hz': 100.0 / TIME_SCALE,
        'command_timeout_s': 0.1 * TIME_SCALE,
        'input_timeout_s': 0.2 * TIME_SCALE,
        'watchdog_s': 0.1 * TIME_SCALE,
        # The guest runs the simulator's 1 kHz physics at about half real time: the robot's
        # sample rate drops below rate_hz, which is a fault the guide must not see here.
        'rate_tolerance': 0.9,
    }
    scaled.write_text(yaml.safe_dump({'/**': {'ros__parameters': parameters}}))
    simulated_s = 6.0
    status = main(
        [
            'demo',
            '--processes',
            '--can-interface',
            tier.channel,
            '--course',
            'straight_4m',
            '--out',
            str(tmp_path / 'out'),
            '--max-time',
            str(simulated_s),
            '--params-file',
            str(scaled),
            '--quiet',
        ]
    )
    captured = capsys.readouterr()
    printed = captured.out
    folder = trial_folder(tmp_path / 'out')
    logs = {p.name: p.read_text() for p in folder.glob('*.log')}
    assert status == 0, (printed, captured.err, logs)
    assert sorted(logs) == ['can_bridge.log', 'force_guide.log', 'simulator.log']
    assert not any('Traceback' in text for text in logs.values()), logs
    check_trial(folder, printed, simulated_s / TIME_SCALE, logs)  # samples at rate_hz / TIME_SCALE
