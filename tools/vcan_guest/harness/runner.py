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
One run of a command in the guest, from the run dir to the exit status.

A run gets a temp dir `azimut-vcan-PID-*` (FIFOs, console and QEMU logs, the control
share), boots QEMU under `timeout`, pumps the output, and watches two deadlines: the
boot deadline (the guest must reach the command within AZIMUT_VCAN_BOOT_TIMEOUT, else
exit 125) and --timeout (exit 124), both counted from QEMU's start. SIGINT/SIGTERM/SIGHUP
stop QEMU (exit 128 + signal). Console logs of failed runs are kept in $CACHE/logs.
"""

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time

from .cache import cache_root, ensure_guest
from .common import (
    EXIT_HARNESS,
    EXIT_TIMEOUT,
    HarnessError,
    Interrupted,
    msg,
    verbose,
    vlog,
)
from .control import write_control_files
from .host_tools import ensure_host_tools
from .pump import Pump
from .qemu import (
    detect_accel,
    kernel_cmdline,
    qemu_command,
    set_pdeathsig,
    stop_qemu,
    under_timeout,
)


def tail(path, n=15):
    """Read the last n non-blank lines of a file, or [] if it cannot be read."""
    try:
        with open(path, 'rb') as f:
            lines = f.read().decode(errors='replace').splitlines()
        return [line for line in lines if line.strip()][-n:]
    except OSError:
        return []


def keep_log(cache, src, label):
    """Keep a failed run's console log (latest few) and return its path."""
    logs = os.path.join(cache, 'logs')
    os.makedirs(logs, exist_ok=True)
    dst = os.path.join(logs, f'{time.strftime("%Y%m%d-%H%M%S")}-{label}-{os.getpid()}.log')
    try:
        shutil.copyfile(src, dst)
    except OSError:
        return src
    old = sorted(os.listdir(logs))[:-10]
    for n in old:
        try:
            os.unlink(os.path.join(logs, n))
        except OSError:
            pass
    return dst


def clean_stale_run_dirs():
    """Remove run dirs left by harness processes that were SIGKILLed."""
    tmp = tempfile.gettempdir()
    try:
        names = os.listdir(tmp)
    except OSError:
        return
    for n in names:
        parts = n.split('-')
        if len(parts) < 4 or parts[0] != 'azimut' or parts[1] != 'vcan' or not parts[2].isdigit():
            continue
        try:
            os.kill(int(parts[2]), 0)
            continue  # owner alive
        except ProcessLookupError:
            pass
        except OSError:
            continue
        shutil.rmtree(os.path.join(tmp, n), ignore_errors=True)


def run_guest(args, argv):
    """Prepare host and cache, boot the guest, run argv there; return its status."""
    qemu, busybox, ip = ensure_host_tools()
    guest = ensure_guest(busybox)
    with open(os.path.join(guest, 'meta.json')) as f:
        meta = json.load(f)
    accel, why = detect_accel()
    vlog(f'accelerator: {accel} ({why}); kernel {meta["kver"]}')

    cwd = os.getcwd()  # physical path; mounted at the same path in the guest
    if cwd == '/':
        raise HarnessError('the working directory must not be / (it is shared read-write)')
    if not os.access(cwd, os.W_OK):
        raise HarnessError(f'the working directory {cwd} is not writable')

    clean_stale_run_dirs()

    def on_signal(signum, _frame):
        raise Interrupted(signum)

    # From here on INT/TERM/HUP raise Interrupted, so cleanup always runs.
    old_handlers = {
        s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    }
    run_dir = tempfile.mkdtemp(prefix=f'azimut-vcan-{os.getpid()}-')
    try:
        return _run_qemu(args, argv, run_dir, qemu, ip, guest, accel, why, cwd)
    finally:
        for s, h in old_handlers.items():
            signal.signal(s, h)
        shutil.rmtree(run_dir, ignore_errors=True)


def _run_qemu(args, argv, run_dir, qemu, ip, guest, accel, why, cwd):
    """Boot QEMU for one run in run_dir and wait for it; return the exit status."""
    ctl = os.path.join(run_dir, 'ctl')
    os.mkdir(ctl)
    console_log = os.path.join(run_dir, 'console.log')
    qemu_log = os.path.join(run_dir, 'qemu.log')
    fifos = {}
    for name in ('stdout', 'stderr'):
        p = os.path.join(run_dir, name + '.fifo')
        os.mkfifo(p, 0o600)
        fifos[name] = (p, os.open(p, os.O_RDWR | os.O_NONBLOCK | os.O_CLOEXEC))
    token = os.urandom(8).hex()
    marker = f'\0vcan-guest-eof-{token}\0'.encode()
    write_control_files(ctl, cwd, argv, ip, token)

    cmdline = kernel_cmdline(os.environ.get('AZIMUT_VCAN_APPEND'))
    qargs = qemu_command(
        qemu,
        guest,
        accel,
        args.memory,
        args.cpus,
        cmdline,
        console_log,
        fifos['stdout'][0],
        fifos['stderr'][0],
        cwd,
        ctl,
    )
    full = under_timeout(qargs, args.timeout)
    vlog('+ ' + ' '.join(full))

    proc = None
    pumps = []
    t_start = time.monotonic()  # --timeout counts from QEMU's start, not the one-time build
    try:
        with open(qemu_log, 'wb') as qlog:
            proc = subprocess.Popen(
                full, stdin=subprocess.DEVNULL, stdout=qlog, stderr=qlog, preexec_fn=set_pdeathsig
            )
        pumps = [
            Pump(fifos[n][1], fd, marker, os.path.join(ctl, 'eof.' + n))
            for n, fd in (('stdout', 1), ('stderr', 2))
        ]
        for p in pumps:
            p.start()
        deadline = t_start + args.timeout
        # A guest that does not even reach the command (e.g. a KVM that cannot
        # run it and hangs) is a harness failure, reported long before --timeout.
        boot_deadline = t_start + float(os.environ.get('AZIMUT_VCAN_BOOT_TIMEOUT', 180))
        started_path = os.path.join(ctl, 'started')
        timed_out = boot_hung = False
        while proc.poll() is None:
            now = time.monotonic()
            if now >= deadline:
                timed_out = True
            elif now >= boot_deadline and not os.path.exists(started_path):
                boot_hung = True
            if timed_out or boot_hung:
                stop_qemu(proc)
                break
            try:
                proc.wait(timeout=min(1.0, deadline - now))
            except subprocess.TimeoutExpired:
                pass
        for p in pumps:
            p.stop.set()
        for p in pumps:
            p.join(5)

        started = os.path.exists(started_path)
        if verbose():
            for line in tail(console_log, 200):
                msg('console| ' + line.rstrip())
        if boot_hung:
            log = keep_log(cache_root(), console_log, 'boothang')
            msg(
                'ERROR: the guest did not start the command within '
                f'{int(boot_deadline - t_start)} s (boot hung; accelerator {accel}: {why}); '
                f'QEMU killed (console log: {log})'
            )
            return EXIT_HARNESS
        if timed_out:
            where = (
                'while the command was running'
                if started
                else 'before the command started (boot hung?)'
            )
            log = keep_log(cache_root(), console_log, 'timeout')
            msg(
                f'ERROR: timed out after {int(args.timeout)} s {where}; '
                f'QEMU killed (console log: {log})'
            )
            return EXIT_TIMEOUT
        rc_path = os.path.join(ctl, 'rc')
        if os.path.exists(rc_path):
            with open(rc_path) as f:
                rc = int(f.read().strip() or EXIT_HARNESS)
            vlog(f'guest finished in {time.monotonic() - t_start:.1f} s total, exit status {rc}')
            return rc
        err_path = os.path.join(ctl, 'error')
        log = keep_log(cache_root(), console_log, 'fail')
        if os.path.exists(err_path):
            with open(err_path) as f:
                reason = f.read().strip()
            msg(f'ERROR: guest setup failed: {reason} (console log: {log})')
        else:
            qerr = [line for line in tail(qemu_log, 5) if line.strip()]
            cons = tail(console_log, 3)
            if proc.returncode != 0 and qerr:
                reason = f'QEMU exited with status {proc.returncode}: {qerr[-1].strip()}'
            else:
                last = cons[-1].strip() if cons else ''
                reason = (
                    f'guest stopped without reporting an exit status (last console line: {last!r})'
                )
            msg(f'ERROR: {reason} (console log: {log})')
        return EXIT_HARNESS
    except Interrupted as e:
        if proc is not None:
            stop_qemu(proc)
        msg(f'interrupted by signal {e.signum}; QEMU stopped')
        return 128 + e.signum
    finally:
        if proc is not None and proc.poll() is None:
            stop_qemu(proc)
        for p in pumps:
            p.stop.set()
        for _p, fd in fifos.values():
            try:
                os.close(fd)
            except OSError:
                pass
