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
What every module of the harness shares: exit statuses, errors, messages, helpers.

Messages go to stderr as one `vcan_guest: TEXT` line each; verbose ones only with
AZIMUT_VCAN_VERBOSE set (to anything but '' or '0').
"""

import os
import subprocess
import sys

# tools/vcan_guest: guest_init.sh, stage2.sh and selftest live there.
TOOL_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROG = 'vcan_guest'

EXIT_TIMEOUT = 124
EXIT_HARNESS = 125


class HarnessError(Exception):
    """Something in the harness (not in the user's command) failed."""


class Interrupted(Exception):
    """SIGINT/SIGTERM/SIGHUP arrived; signum is the signal number."""

    def __init__(self, signum):
        self.signum = signum


def msg(text):
    """Write one `vcan_guest: TEXT` line to stderr and flush it."""
    sys.stderr.write(f'{PROG}: {text}\n')
    sys.stderr.flush()


def verbose():
    """Whether AZIMUT_VCAN_VERBOSE is set to something other than '' or '0'."""
    return os.environ.get('AZIMUT_VCAN_VERBOSE', '0') not in ('', '0')


def vlog(text):
    """Like msg(), but only in verbose mode (AZIMUT_VCAN_VERBOSE=1)."""
    if verbose():
        msg(text)


def run_quiet(argv, what, cwd=None, env=None):
    """Run a helper command; on failure raise HarnessError with its output tail."""
    vlog('+ ' + ' '.join(argv))
    p = subprocess.run(
        argv,
        cwd=cwd,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    if p.returncode != 0:
        tail = p.stdout.decode(errors='replace').strip().splitlines()[-3:]
        raise HarnessError(f'{what} failed (exit {p.returncode}): {" | ".join(tail)}')
    return p.stdout.decode(errors='replace')
