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

"""The control share: shell quoting, params.sh and cmd.sh, run back through a real sh."""

import os
import subprocess

import pytest

from .loader import load, TOOL_DIR

common = load('common')
control = load('control')

AWKWARD = [
    b'',
    b"'",
    b"''",
    b'it\'s "quoted" $HOME\nsecond line',
    b'back\\slash `cmd` $(cmd) ${x} * ? [a] ~ # ; & | < > !',
    b'\n\n',
    b'tab\there',
    bytes(range(1, 256)),  # every byte but NUL (no shell or environment can hold NUL)
]


def sh(*args, **kw):
    """Run /bin/sh with args; return its stdout bytes (it must exit 0)."""
    done = subprocess.run(['/bin/sh', *args], capture_output=True, check=False, **kw)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.parametrize('value', AWKWARD)
def test_sh_quote_round_trips(value):
    assert sh('-c', b"printf '%s' " + control.sh_quote(value)) == value


@pytest.fixture
def harness_env(monkeypatch):
    for name in ('AZIMUT_VCAN_IFACES', 'AZIMUT_VCAN_TXQUEUELEN', 'AZIMUT_VCAN_VERBOSE'):
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


@pytest.fixture
def dirs(tmp_path):
    cwd = tmp_path / 'it\'s a "dir" $HOME, with\nnewline'
    ctl = tmp_path / 'ctl'
    cwd.mkdir()
    ctl.mkdir()
    return cwd, ctl


def write(dirs, argv, token='0123abcd'):
    cwd, ctl = dirs
    control.write_control_files(str(ctl), str(cwd), argv, '/usr/sbin/ip', token)
    return ctl


def test_cmd_sh_gives_exactly_the_callers_environment(harness_env, dirs):
    harness_env.setenv('VG_TEST_QUOTES', 'it\'s "quoted" $HOME\nsecond line')
    harness_env.setenv('VG_TEST_EMPTY', '')
    harness_env.setenv('NOT-AN-IDENTIFIER', 'a b')  # env -i passes such names too
    harness_env.setitem(os.environb, b'VG_TEST_BYTES', bytes(range(1, 256)))
    expected = {k: v for k, v in os.environb.items() if k and b'=' not in k}
    ctl = write(dirs, ['/usr/bin/env', '-0'])
    # The guest runs cmd.sh with an environment of its own: none of it may leak through.
    out = sh(str(ctl / 'cmd.sh'), env={'PATH': '/usr/bin:/bin', 'LEAK': '1'})
    got = dict(item.split(b'=', 1) for item in out.split(b'\0') if item)
    assert got == expected


def test_cmd_sh_runs_the_command_in_the_cwd_with_its_arguments(harness_env, dirs):
    args = ["a'b", 'c\nd', '$HOME', '', '"', '*']
    ctl = write(dirs, ['/bin/sh', '-c', 'pwd -P; printf "[%s]" "$@"', 'sh', *args])
    out = sh(str(ctl / 'cmd.sh'), cwd='/')
    assert out == os.fsencode(dirs[0]) + b'\n' + b''.join(b'[' + a.encode() + b']' for a in args)


def test_a_command_with_equals_sign_is_no_assignment(harness_env, dirs, tmp_path):
    prog = tmp_path / 'bin=1'
    prog.write_text('#!/bin/sh\necho "ran $# $1"\n')
    prog.chmod(0o755)
    ctl = write(dirs, [str(prog), 'x=y'])
    assert sh(str(ctl / 'cmd.sh')) == b'ran 1 x=y\n'


def test_cmd_sh_stops_if_the_cwd_is_missing(harness_env, dirs):
    ctl = write(dirs, ['/bin/true'])
    dirs[0].rmdir()
    done = subprocess.run(['/bin/sh', str(ctl / 'cmd.sh')], capture_output=True, check=False)
    assert done.returncode == 125


def test_params_sh(harness_env, dirs):
    harness_env.setenv('AZIMUT_VCAN_IFACES', ' vcan0  can_x-1 ')
    harness_env.setenv('AZIMUT_VCAN_TXQUEUELEN', '500')
    harness_env.setenv('AZIMUT_VCAN_VERBOSE', '1')
    ctl = write(dirs, ['true'], token='feedbeef')
    names = ['VG_CWD', 'VG_MSIZE', 'VG_IP', 'VG_IFACES', 'VG_TXQUEUELEN', 'VG_VERBOSE']
    names += ['VG_EOF_TOKEN', 'VG_HOSTNAME']
    script = '. "$1"; printf "%s\\0" ' + ' '.join(f'"${n}"' for n in names)
    out = sh('-c', script, 'sh', str(ctl / 'params.sh'), env={})
    assert out.split(b'\0')[:-1] == [
        os.fsencode(dirs[0]),
        str(control.MSIZE).encode(),
        b'/usr/sbin/ip',
        b'vcan0 can_x-1',
        b'500',
        b'1',
        b'feedbeef',
        os.uname().nodename.encode(),
    ]
    assert (ctl / 'stage2.sh').read_bytes() == (TOOL_DIR / 'stage2.sh').read_bytes()


def test_params_defaults(harness_env, dirs):
    ctl = write(dirs, ['true'])
    script = '. "$1"; printf "%s|%s|%s" "$VG_IFACES" "$VG_TXQUEUELEN" "$VG_VERBOSE"'
    out = sh('-c', script, 'sh', str(ctl / 'params.sh'), env={})
    assert out == b'vcan0 vcan1|1000|0'


@pytest.mark.parametrize(
    ('name', 'value', 'error'),
    [
        ('AZIMUT_VCAN_IFACES', 'vcan0 bad;name', 'bad interface name'),
        ('AZIMUT_VCAN_IFACES', 'a' * 16, 'bad interface name'),
        ('AZIMUT_VCAN_IFACES', "x'y", 'bad interface name'),
        ('AZIMUT_VCAN_TXQUEUELEN', '1e3', 'must be a number'),
        ('AZIMUT_VCAN_TXQUEUELEN', '', 'must be a number'),
    ],
)
def test_bad_settings_are_harness_errors(harness_env, dirs, name, value, error):
    harness_env.setenv(name, value)
    with pytest.raises(common.HarnessError, match=error):
        write(dirs, ['true'])
