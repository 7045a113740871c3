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

"""The command line: exit codes and one-line errors that name the file and the line."""

import csv
import ipaddress
import os
from pathlib import Path
import signal
import stat
import subprocess
import sys
import textwrap

from azimut_force_guide.cli import (
    _default_channel,
    _sim_arguments,
    _terminate_as_interrupt,
    main,
)
import pytest
import rclpy

FIXTURES = Path(__file__).resolve().parent / 'fixtures'
LOG = FIXTURES / 'push_forward.log'


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(['--help'])
    assert exit_.value.code == 0
    assert 'replay' in capsys.readouterr().out


def test_replay_writes_csv_and_summary(tmp_path, capsys):
    out = tmp_path / 'out.csv'
    assert main(['replay', str(LOG), '--csv', str(out)]) == 0
    rows = list(csv.reader(out.open()))
    assert len(rows) == 301 and rows[0][0] == 't_s'
    assert '300 complete samples' in capsys.readouterr().out


def test_replay_to_stdout_keeps_the_summary_on_stderr(capsys):
    assert main(['replay', str(LOG), '--csv', '-']) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith('t_s,tau_0,')
    assert 'complete samples' in captured.err


def one_line_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_missing_log(tmp_path, capsys):
    assert main(['replay', str(tmp_path / 'none.log')]) == 1
    assert one_line_error(capsys).startswith(f'error: {tmp_path / "none.log"}: cannot open')


def test_bad_line_fails_without_leaving_half_a_csv(tmp_path, capsys):
    log = tmp_path / 'bad.log'
    log.write_text(LOG.read_text()[:20000] + 'garbage here\n')
    out = tmp_path / 'out.csv'
    assert main(['replay', str(log), '--csv', str(out)]) == 1
    line = LOG.read_text()[:20000].count('\n') + 1
    assert one_line_error(capsys).startswith(f'error: {log}:{line}: not a candump -l frame')
    assert list(tmp_path.iterdir()) == [log]


@pytest.mark.parametrize(
    ('body', 'expected'),
    [
        ('rate_hz: fast', "params.yaml:3: parameter 'rate_hz': expected double"),
        ('bogus_gain: 1.0', "params.yaml:3: parameter 'bogus_gain': unknown parameter"),
        ('filter_cutoff_hz: 80.0', "params.yaml: parameter 'filter_cutoff_hz': 80.0 Hz must be"),
        ('rate_hz: 2000.0', 'outside the allowed range'),
    ],
)
def test_bad_params_file(tmp_path, capsys, body, expected):
    params = tmp_path / 'params.yaml'
    params.write_text(
        textwrap.dedent(f"""\
        force_guide:
          ros__parameters:
            {body}
    """)
    )
    assert main(['replay', str(LOG), '--params-file', str(params)]) == 1
    assert expected in one_line_error(capsys)


def _replay_example(*options, **popen):
    from azimut_force_guide.resources import package_data_file

    command = [sys.executable, '-m', 'azimut_force_guide', 'replay']
    command += [str(package_data_file('example_push.log')), *options]
    return subprocess.Popen(command, stderr=subprocess.PIPE, **popen)


def test_a_reader_that_stops_early_ends_the_replay_quietly():
    # The CSV is several times the pipe's 64 KiB: the reader leaves after the first line.
    with _replay_example('--csv', '-', '--quiet', stdout=subprocess.PIPE) as replay:
        first = replay.stdout.readline()
        replay.stdout.close()
        errors = replay.stderr.read().decode()
        code = replay.wait()
    assert first.count(b',') > 10
    assert (code, errors) == (141, '')


def test_a_summary_nobody_reads_ends_the_replay_quietly(tmp_path):
    read_end, write_end = os.pipe()
    os.close(read_end)  # before it starts: every write meets a closed pipe
    try:
        with _replay_example('--csv', str(tmp_path / 'o.csv'), stdout=write_end) as replay:
            errors = replay.stderr.read().decode()
            code = replay.wait()
    finally:
        os.close(write_end)
    assert (code, errors) == (141, '')
    assert (tmp_path / 'o.csv').stat().st_size > 100_000  # the CSV itself is whole


def test_python_dash_m_entry_point(tmp_path):
    out = tmp_path / 'o.csv'
    done = subprocess.run(
        [
            sys.executable,
            '-m',
            'azimut_force_guide',
            'replay',
            str(LOG),
            '--csv',
            str(out),
            '--quiet',
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == '' and out.exists()
    done = subprocess.run(
        [sys.executable, '-m', 'azimut_force_guide', 'nope'],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 2


@pytest.mark.parametrize('mode', ['w', 'a'])
def test_a_csv_to_dev_stdout_redirected_to_a_file_is_the_csv_alone(tmp_path, mode):
    # The diff review's run: /dev/stdout resolved to /proc/PID/fd/... and failed; once written
    # through a second handle, the summary on stdout wrote over the CSV's first lines, and
    # a >> redirect lost the file's earlier content.
    out = tmp_path / 'redirected.csv'
    out.write_text('earlier\n')
    with open(out, mode) as stdout:
        command = ['replay', str(LOG), '--csv', '/dev/stdout']
        done = subprocess.run(
            [sys.executable, '-m', 'azimut_force_guide', *command],
            stdout=stdout,
            stderr=subprocess.PIPE,
            text=True,
            check=False,
        )
    assert done.returncode == 0, done.stderr
    lines = out.read_text().splitlines()
    assert lines[: 1 if mode == 'a' else 0] == (['earlier'] if mode == 'a' else [])
    csv_lines = lines[1:] if mode == 'a' else lines
    assert csv_lines[0].startswith('t_s,') and len(csv_lines) == 301
    assert 'complete samples' in done.stderr


def test_sim_takes_plain_options_as_parameters():
    assert _sim_arguments(['--course', 's_bend', '--can-interface', 'vcan1']) == [
        '--ros-args',
        '-p',
        "can_interface:='vcan1'",
        '-p',
        "course:='s_bend'",
    ]
    # ROS arguments stay as they are; plain options come after them (and so win).
    assert _sim_arguments(['--seed', '3', '--ros-args', '-p', 'seed:=1']) == [
        '--ros-args',
        '-p',
        'seed:=1',
        '-p',
        'seed:=3',
    ]
    assert _sim_arguments(['--ros-args', '-p', 'course:=s_bend']) == [
        '--ros-args',
        '-p',
        'course:=s_bend',
    ]
    with pytest.raises(SystemExit):
        _sim_arguments(['--speed', 'fast'])


def test_the_demo_s_default_multicast_group_is_the_run_s_own():
    # python-can's default group is everyone's: two demos on one LAN had taken each other's
    # commands.
    from can.interfaces.udp_multicast import UdpMulticastBus

    groups = {_default_channel('udp_multicast') for _ in range(20)}
    assert UdpMulticastBus.DEFAULT_GROUP_IPv4 not in groups
    assert all(ipaddress.ip_address(g) in ipaddress.ip_network('239.74.0.0/16') for g in groups)
    assert len(groups) > 1  # all 20 draws the same group: a chance of 62,500^-19
    assert _default_channel('socketcan') == 'vcan0'


def test_sim_options_reach_rcl_with_their_parameters_types():
    # `sim --max-time 60` had passed max_time_s:=60, an integer for a double: refused.
    plain = ['--max-time', '60', '--rate-hz', '100', '--seed', '3', '--course', '12']
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(
        'sim_options_probe',
        context=context,
        cli_args=_sim_arguments(plain),
        automatically_declare_parameters_from_overrides=True,
    )
    try:
        values = {p.name: p.value for p in node.get_parameters(['max_time_s', 'rate_hz'])}
        assert values == {'max_time_s': 60.0, 'rate_hz': 100.0}
        assert all(isinstance(v, float) for v in values.values())
        assert node.get_parameter('seed').value == 3
        assert node.get_parameter('course').value == '12'  # a string still
    finally:
        node.destroy_node()
        context.try_shutdown()
    with pytest.raises(SystemExit):
        _sim_arguments(['--max-time', 'soon'])


@pytest.mark.parametrize('content', ['', '(1.000000) can0 7FF#0102030405060708\n' * 30])
def test_a_log_without_a_sample_is_an_error_and_leaves_no_csv(tmp_path, capsys, content):
    # Empty, or another bus's traffic: it had given rc 0 and a CSV of its header alone.
    log = tmp_path / 'other.log'
    log.write_text(content)
    assert main(['replay', str(log), '--csv', str(tmp_path / 'out.csv')]) == 1
    assert 'no complete sample' in one_line_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['other.log']
    assert main(['replay', str(log)]) == 1


@pytest.mark.parametrize(
    ('text', 'says'),
    [
        # Another namespace's section, a typo in the node's name: both had replayed the
        # defaults silently, as did a parameter written beside ros__parameters.
        (
            '/azimut/force_guide:\n  ros__parameters:\n    filter_cutoff_hz: 2.0\n',
            'params.yaml:1: no section applies to /force_guide (sections: /azimut/force_guide)',
        ),
        (
            'forceguide:\n  ros__parameters:\n    filter_cutoff_hz: 2.0\n',
            'no section applies to /force_guide (sections: forceguide)',
        ),
        (
            'force_guide:\n  rate_hz: 100.0\n  ros__parameters:\n    filter_order: 2\n',
            "params.yaml:1: node 'force_guide': rate_hz beside ros__parameters",
        ),
    ],
)
def test_a_params_file_that_sets_nothing_for_the_guide_is_an_error(tmp_path, capsys, text, says):
    params = tmp_path / 'params.yaml'
    params.write_text(text)
    assert main(['replay', str(LOG), '--params-file', str(params)]) == 1
    assert says in one_line_error(capsys)


@pytest.mark.parametrize(
    ('shift_s', 'says'),
    [
        # An NTP step back mid-log: the mean speed had read 0.575 m/s for 0.334.
        (-3.0, 'times go back 1 times (a clock step, or trials joined)'),
        # A stamp jump of 1e7 s: the 100 Hz grids had asked for 7.45 GiB.
        (1e7, 'spans 1e+07 s, more than 21600 s'),
    ],
)
def test_analyze_refuses_times_that_are_not_one_trials(tmp_path, capsys, shift_s, says):
    lines = LOG.read_text().splitlines()
    half = len(lines) // 2
    log = tmp_path / 'joined.log'
    log.write_text(
        '\n'.join(
            f'({float(line[1:18]) + shift_s:.6f}){line[19:]}' if k >= half else line
            for k, line in enumerate(lines)
        )
        + '\n'
    )
    assert main(['analyze', str(log), '--out', str(tmp_path / 'report')]) == 1
    assert says in one_line_error(capsys)


def test_csv_onto_a_directory_is_a_clear_error(tmp_path, capsys):
    target = tmp_path / 'a_directory'
    target.mkdir()
    assert main(['replay', str(LOG), '--csv', str(target)]) == 1
    assert 'cannot write' in one_line_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['a_directory']


@pytest.mark.parametrize('via_link', [False, True])
def test_a_csv_over_its_own_input_is_refused_and_the_input_kept(tmp_path, capsys, via_link):
    # The review's run: replay same.log --csv same.log left only the CSV.
    log = tmp_path / 'trial.log'
    log.write_bytes(LOG.read_bytes())
    target = log
    if via_link:
        target = tmp_path / 'latest.csv'
        target.symlink_to(log)
    assert main(['replay', str(log), '--csv', str(target)]) == 1
    assert 'is the input' in one_line_error(capsys)
    assert log.read_bytes() == LOG.read_bytes()


def test_a_csv_through_a_symlink_writes_the_linked_file(tmp_path):
    run = tmp_path / 'run5.csv'
    run.write_text('old\n')
    latest = tmp_path / 'latest.csv'
    latest.symlink_to(run.name)
    assert main(['replay', str(LOG), '--csv', str(latest)]) == 0
    assert latest.is_symlink() and run.read_text().startswith('t_s,')


def test_an_output_that_is_not_a_file_is_written_to_not_replaced(tmp_path):
    # As /dev/null or /dev/stdout would be (the review's --csv /dev/full, run as root, had
    # replaced the device node with a file): a FIFO, whose reader takes the text.
    fifo = tmp_path / 'pipe'
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    try:
        assert main(['params-file', '--out', str(fifo)]) == 0  # 15 kB: within a pipe's buffer
        text = os.read(reader, 1 << 20).decode()
    finally:
        os.close(reader)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert text.startswith('# The parameters of the azimut_force_guide nodes')


def known_trial_bag(path, delay_s=0.1, offset_n=0.5):
    """Make a bag by hand: the estimate is the handle force delayed by delay_s plus an offset."""
    import numpy as np

    from .bag_support import odometry, T0_NS, twist, wrench, write_bag

    messages = []
    step_ns = 10_000_000
    for i in range(1000):
        t = i * 0.01
        ns = T0_NS + i * step_ns

        def push(t):
            return 5.0 * np.sin(0.7 * t) + 3.0 * np.sin(1.9 * t + 1.0)

        messages += [
            ('/handle_wrench', 'geometry_msgs/msg/WrenchStamped', wrench(ns, push(t), 0, 0)),
            (
                '/applied_wrench',
                'geometry_msgs/msg/WrenchStamped',
                wrench(ns, push(t - delay_s) + offset_n, 0, 0),
            ),
            ('/cmd_twist', 'geometry_msgs/msg/TwistStamped', twist(ns, 0.1, 0.0)),
            ('/odom', 'nav_msgs/msg/Odometry', odometry(ns, 0.1 * t, 0, 0, 0.1, 0)),
        ]
    write_bag(path, messages)


def test_analyze_a_hand_made_bag_with_a_known_delay_and_error(tmp_path, capsys):
    import json

    known_trial_bag(tmp_path / 'bag')
    assert main(['analyze', str(tmp_path / 'bag')]) == 0
    out = tmp_path / 'bag_analysis'
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['force_delay_s'] == pytest.approx(0.1, abs=0.004)
    # RMS of a 0.5 N offset plus the delay's own difference: bounded by offset + |dF/dt| d.
    assert 0.5 < metrics['force_rms_n'] < 0.5 + 0.1 * (5 * 0.7 + 3 * 1.9)
    assert metrics['mean_speed_m_s'] == pytest.approx(0.1, rel=0.01)
    assert metrics['response_delay_s'] is None  # the yaw-rate command never changes
    assert len(list(out.glob('fig*.png'))) == 4
    printed = capsys.readouterr().out
    assert 'force estimate delay (x-corr): 100 ms' in printed
    # The .mcap file itself names the same bag.
    mcap = next((tmp_path / 'bag').glob('*.mcap'))
    assert main(['analyze', str(mcap), '--out', str(tmp_path / 'again')]) == 0


def test_analyze_a_candump_log(tmp_path, capsys):
    assert (
        main(['analyze', str(LOG), '--out', str(tmp_path / 'a'), '--course', 'straight_4m']) == 0
    )
    printed = capsys.readouterr().out
    assert '(candump log)' in printed and 'largest distance from the course' in printed


def test_analyze_a_candump_log_beside_its_replay(tmp_path, capsys):
    import json

    assert main(['analyze', str(LOG), '--out', str(tmp_path / 'a'), '--replay']) == 0
    printed = capsys.readouterr().out
    assert 'sent vs the pipeline on the same samples: 0 of 300 differ' in printed
    assert json.loads((tmp_path / 'a' / 'metrics.json').read_text())['replay']['samples'] == 300


def test_analyze_replay_of_a_bag_is_a_one_line_error(tmp_path, capsys):
    known_trial_bag(tmp_path / 'bag')
    assert main(['analyze', str(tmp_path / 'bag'), '--replay']) == 1
    assert '--replay compares the frames of a candump log' in one_line_error(capsys)


@pytest.mark.parametrize(
    'make, expected',
    [
        (lambda p: None, 'no such file or folder'),
        (lambda p: p.write_text('not a log\n'), ':1:'),
        (lambda p: p.mkdir(), 'cannot read the bag'),
    ],
)
def test_analyze_bad_input_is_a_one_line_error(tmp_path, capsys, make, expected):
    target = tmp_path / 'input'
    make(target)
    assert main(['analyze', str(target), '--out', str(tmp_path / 'out')]) == 1
    assert expected in one_line_error(capsys)


def test_sigterm_interrupts_once_and_the_cleanup_it_began_is_not_broken_off():
    # The demo's cleanup (the bag finished, its children stopped) runs in the interrupt's
    # handling: a second SIGTERM (a supervisor that repeats it) must not end it half done.
    # raise_signal runs the handler before it returns: no waiting on a delivery.
    previous = signal.getsignal(signal.SIGTERM)
    cleaned = False
    with pytest.raises(KeyboardInterrupt):
        with _terminate_as_interrupt():
            try:
                signal.raise_signal(signal.SIGTERM)
            except KeyboardInterrupt:
                signal.raise_signal(signal.SIGTERM)  # during the cleanup: ignored
                cleaned = True
                raise
    assert cleaned and signal.getsignal(signal.SIGTERM) is previous
