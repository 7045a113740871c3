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

"""The command line: options, `--`, errors and the exit status of each kind of failure."""

import os
from pathlib import Path
import subprocess
import sys

import pytest

from .loader import load, TOOL_DIR

cli = load('cli')
common = load('common')


@pytest.fixture
def runs(monkeypatch):
    """Replace the guest run; collect (args, command) of each call."""
    calls = []

    def fake_run_guest(args, argv):
        calls.append((args, argv))
        return 7

    monkeypatch.setattr(cli, 'run_guest', fake_run_guest)
    return calls


def test_defaults(monkeypatch):
    monkeypatch.delenv('AZIMUT_VCAN_TIMEOUT', raising=False)
    args = cli.make_parser().parse_args(['--', 'true'])
    assert (args.timeout, args.memory, args.cpus, args.check, args.prepare) == (
        1800.0,
        2048,
        2,
        False,
        False,
    )


def test_timeout_default_from_the_environment(monkeypatch):
    monkeypatch.setenv('AZIMUT_VCAN_TIMEOUT', '90')
    assert cli.make_parser().parse_args(['true']).timeout == 90.0


@pytest.mark.parametrize(
    ('argv', 'command'),
    [
        (['--', 'sh', '-c', 'exit 3'], ['sh', '-c', 'exit 3']),
        (['true'], ['true']),
        (['--', 'ls', '--cpus', '3', '--'], ['ls', '--cpus', '3', '--']),
    ],
)
def test_the_command_is_everything_after_the_options(runs, argv, command):
    assert cli.main(argv) == 7
    args, got = runs[0]
    assert got == command
    assert args.cpus == 2


def test_options(runs):
    cli.main(['--timeout', '12.5', '--memory', '512', '--cpus', '1', '--', 'true'])
    args, _ = runs[0]
    assert (args.timeout, args.memory, args.cpus) == (12.5, 512, 1)


@pytest.mark.parametrize(
    ('argv', 'error'),
    [
        ([], 'no COMMAND given'),
        (['--'], 'no COMMAND given'),
        (['--memory', '127', '--', 'true'], 'bad --timeout/--memory/--cpus value'),
        (['--cpus', '0', '--', 'true'], 'bad --timeout/--memory/--cpus value'),
        (['--timeout', '0', '--', 'true'], 'bad --timeout/--memory/--cpus value'),
        (['--timeout', 'x', '--', 'true'], "argument --timeout: invalid float value: 'x'"),
    ],
)
def test_bad_arguments_exit_2(runs, capsys, argv, error):
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith('usage: tools/vcan_guest/run [--timeout SECONDS]')
    assert f'tools/vcan_guest/run: error: {error}' in err
    assert runs == []


@pytest.mark.parametrize(
    ('exc', 'status', 'line'),
    [
        (common.HarnessError('no qemu'), 125, 'vcan_guest: ERROR: no qemu\n'),
        (
            OSError(28, 'No space left'),
            125,
            'vcan_guest: ERROR: internal harness error: OSError: [Errno 28] No space left\n',
        ),
        (common.Interrupted(15), 143, 'vcan_guest: interrupted by signal 15\n'),
        (KeyboardInterrupt(), 130, 'vcan_guest: interrupted\n'),
    ],
)
def test_failures_map_to_exit_statuses(monkeypatch, capsys, exc, status, line):
    monkeypatch.delenv('AZIMUT_VCAN_VERBOSE', raising=False)

    def fail(_args, _argv):
        raise exc

    monkeypatch.setattr(cli, 'run_guest', fail)
    assert cli.main(['--', 'true']) == status
    assert capsys.readouterr().err == line


def test_prepare_prints_the_cache_dir(monkeypatch, capsys, runs):
    monkeypatch.setattr(cli, 'ensure_host_tools', lambda: ('/q', '/bb', '/ip'))
    monkeypatch.setattr(cli, 'ensure_guest', lambda busybox: f'/cache/for{busybox}')
    assert cli.main(['--prepare']) == 0
    assert capsys.readouterr().out == '/cache/for/bb\n'
    assert runs == []


def test_check_execs_the_selftest(monkeypatch):
    execs = []

    def fake_execv(path, argv):
        execs.append((path, argv))
        raise SystemExit(0)

    monkeypatch.setattr(os, 'execv', fake_execv)
    with pytest.raises(SystemExit):
        cli.main(['--check'])
    path = str(TOOL_DIR / 'selftest')
    assert execs == [(path, [path])]
    assert os.access(path, os.X_OK)


SYSTEM_PYTHON = '/usr/bin/python3' if os.access('/usr/bin/python3', os.X_OK) else sys.executable


@pytest.mark.parametrize(
    'entry',
    [
        [SYSTEM_PYTHON, '-I', str(TOOL_DIR / 'vcan_guest.py')],  # what `run` does
        [str(TOOL_DIR / 'run')],
        ['symlink'],
    ],
)
def test_entry_point_finds_its_package_from_anywhere(tmp_path, entry):
    """`python3 -I` puts no script dir on sys.path: the entry script must add its own."""
    if entry == ['symlink']:
        link = Path(tmp_path / 'elsewhere.py')
        link.symlink_to(TOOL_DIR / 'vcan_guest.py')
        entry = [SYSTEM_PYTHON, '-I', str(link)]
    (tmp_path / 'harness').mkdir()  # a decoy in the cwd must not be imported
    (tmp_path / 'harness' / '__init__.py').write_text('raise SystemExit(99)\n')
    done = subprocess.run(
        [*entry, '--help'], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith('usage: tools/vcan_guest/run [--timeout SECONDS]')
