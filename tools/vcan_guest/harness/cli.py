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
The command line of tools/vcan_guest/run, and which failure gives which exit status.

    run [--timeout SECONDS] [--memory MiB] [--cpus N] -- COMMAND [ARGS...]
    run --check      (execs tools/vcan_guest/selftest)
    run --prepare    (installs host packages, builds the cache, prints its dir)

Exit status: the command's own; 124 on --timeout; 125 for a harness failure (one
`vcan_guest: ERROR: ...` line); 128 + signal when interrupted; 2 for bad arguments.
"""

import argparse
import os
import subprocess

from .cache import ensure_guest
from .common import EXIT_HARNESS, HarnessError, Interrupted, msg, TOOL_DIR, verbose
from .host_tools import ensure_host_tools
from .runner import run_guest


def make_parser():
    """Make the argparse parser (the --timeout default comes from AZIMUT_VCAN_TIMEOUT)."""
    ap = argparse.ArgumentParser(
        prog='tools/vcan_guest/run',
        description='Run COMMAND in a QEMU guest with SocketCAN vcan0/vcan1 '
        '(cwd and environment as on the host).',
        usage='%(prog)s [--timeout SECONDS] [--memory MiB] [--cpus N] -- COMMAND [ARGS...]\n'
        '       %(prog)s --check',
    )
    ap.add_argument(
        '--timeout',
        type=float,
        default=float(os.environ.get('AZIMUT_VCAN_TIMEOUT', 1800)),
        help='kill the guest after this many seconds incl. boot (default 1800); exit 124',
    )
    ap.add_argument('--memory', type=int, default=2048, help='guest RAM in MiB (default 2048)')
    ap.add_argument('--cpus', type=int, default=2, help='guest vCPUs (default 2)')
    ap.add_argument(
        '--check', action='store_true', help='run the self test (tools/vcan_guest/selftest)'
    )
    ap.add_argument(
        '--prepare',
        action='store_true',
        help='only install host packages and build the cached guest kernel/initramfs',
    )
    ap.add_argument('command', nargs=argparse.REMAINDER)
    return ap


def main(argv=None):
    """Command-line entry point; returns the exit status (see README.md)."""
    ap = make_parser()
    args = ap.parse_args(argv)

    cmd = args.command
    if cmd and cmd[0] == '--':
        cmd = cmd[1:]
    try:
        if args.check:
            os.execv(os.path.join(TOOL_DIR, 'selftest'), [os.path.join(TOOL_DIR, 'selftest')])
        if args.prepare:
            _q, busybox, _ip = ensure_host_tools()
            print(ensure_guest(busybox))
            return 0
        if not cmd:
            ap.error('no COMMAND given (use: run [options] -- COMMAND [ARGS...])')
        if args.timeout <= 0 or args.memory < 128 or args.cpus < 1:
            ap.error('bad --timeout/--memory/--cpus value')
        return run_guest(args, cmd)
    except HarnessError as e:
        msg(f'ERROR: {e}')
        return EXIT_HARNESS
    except (OSError, subprocess.SubprocessError, ValueError) as e:
        if verbose():
            import traceback

            traceback.print_exc()
        msg(f'ERROR: internal harness error: {type(e).__name__}: {e}')
        return EXIT_HARNESS
    except Interrupted as e:
        msg(f'interrupted by signal {e.signum}')
        return 128 + e.signum
    except KeyboardInterrupt:  # during the one-time preparation
        msg('interrupted')
        return 130
