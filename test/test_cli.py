"""The command line: exit codes and one-line errors that name the file and the line."""

import csv
from pathlib import Path
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from azimut_force_guide.cli import _sim_arguments, main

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


def test_sim_takes_plain_options_as_parameters():
    assert _sim_arguments(['--course', 's_bend', '--can-interface', 'vcan1']) == [
        '--ros-args',
        '-p',
        'can_interface:=vcan1',
        '-p',
        'course:=s_bend',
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


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_node_commands_take_ros_args_and_stop_cleanly(signum):
    process = subprocess.Popen(
        [
            sys.executable,
            '-m',
            'azimut_force_guide',
            'bringup',
            '--ros-args',
            '-p',
            'can_bus_type:=virtual',
            '-p',
            'can_interface:=cli-test',
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    deadline = time.monotonic() + 30
    lines = []
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        lines.append(line)
        if 'CAN link up' in line:
            break
    process.send_signal(signum)
    output, _ = process.communicate(timeout=30)
    assert process.returncode == 0, ''.join(lines) + output


def test_csv_onto_a_directory_is_a_clear_error(tmp_path, capsys):
    target = tmp_path / 'a_directory'
    target.mkdir()
    assert main(['replay', str(LOG), '--csv', str(target)]) == 1
    assert 'cannot write' in one_line_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['a_directory']
