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
QEMU: which accelerator, the kernel and QEMU command lines, and stopping QEMU.

KVM is used only where it can boot a stock kernel: kvm_intel or kvm_amd loaded, no
kvm_pvm (PVM's /dev/kvm hangs a stock kernel) and /dev/kvm openable; otherwise TCG.
The guest gets no network device; its devices are the serial console (to a log file),
two virtio-serial ports (stdout, stderr) and three 9p shares (the host root read-only,
the caller's cwd read-write, the per-run control share).
"""

import os
import signal
import subprocess

from .common import HarnessError


def _open_kvm():
    """Open and close /dev/kvm read-write; raise OSError if that fails."""
    fd = os.open('/dev/kvm', os.O_RDWR | os.O_CLOEXEC)
    os.close(fd)


def detect_accel(environ=None, exists=os.path.exists, open_kvm=_open_kvm):
    """
    ('kvm'|'tcg', reason). PVM's /dev/kvm cannot boot a stock kernel: use TCG there.

    AZIMUT_VCAN_ACCEL in environ (default os.environ) overrides the detection. exists
    (a path test) and open_kvm (raises OSError if /dev/kvm cannot be opened) are the
    probes of the host; tests pass their own.
    """
    env = os.environ if environ is None else environ
    want = env.get('AZIMUT_VCAN_ACCEL', '').strip().lower()
    if want in ('kvm', 'tcg'):
        return want, 'AZIMUT_VCAN_ACCEL=' + want
    if want:
        raise HarnessError(f'AZIMUT_VCAN_ACCEL must be kvm or tcg, not {want!r}')
    if exists('/sys/module/kvm_pvm'):
        return 'tcg', 'kvm_pvm loaded (PVM cannot boot a stock kernel)'
    if not (exists('/sys/module/kvm_intel') or exists('/sys/module/kvm_amd')):
        return 'tcg', 'no kvm_intel/kvm_amd module'
    try:
        open_kvm()
    except OSError as e:
        return 'tcg', f'/dev/kvm not usable ({e.strerror})'
    return 'kvm', 'kvm_intel/kvm_amd + usable /dev/kvm'


def qemu_opt(path):
    """Escape a value for a QEMU -option (',' is the separator, ',,' a literal comma)."""
    return path.replace(',', ',,')


def kernel_cmdline(append=None):
    """Make the guest kernel's command line, plus `append` (AZIMUT_VCAN_APPEND) if given."""
    # mitigations=off, cryptomgr.notests: a throw-away test VM; under TCG they
    # save ~1 s of boot (crypto self-tests alone take 0.6-0.8 s).
    cmdline = (
        'console=ttyS0 quiet loglevel=3 panic=-1 rdinit=/init mitigations=off '
        'i8042.noaux i8042.nokbd i8042.nopnp 8250.nr_uarts=1 random.trust_cpu=on '
        'tsc=reliable no_timer_check cryptomgr.notests'
    )
    if append:  # extra kernel parameters, for debugging
        cmdline += ' ' + append
    return cmdline


def qemu_command(
    qemu, guest, accel, memory, cpus, cmdline, console_log, stdout_fifo, stderr_fifo, cwd, ctl
):
    """Make the QEMU argv: guest build dir `guest` (kernel, initramfs.cpio), devices, shares."""
    qargs = [
        qemu,
        '-nodefaults',
        '-no-user-config',
        '-display',
        'none',
        '-no-reboot',
        '-machine',
        'q35',
        '-m',
        str(memory),
        '-smp',
        str(cpus),
        '-nic',
        'none',
    ]
    if accel == 'kvm':
        qargs += ['-accel', 'kvm', '-cpu', 'host']
    else:
        # -cpu max: all TCG-emulated features (SSE4/AVX2...), which current
        # numpy & co. wheels expect; the default qemu64 model lacks them.
        qargs += ['-accel', 'tcg,thread=multi', '-cpu', 'max']
    qargs += [
        '-kernel',
        os.path.join(guest, 'kernel'),
        '-initrd',
        os.path.join(guest, 'initramfs.cpio'),
        '-append',
        cmdline,
        '-chardev',
        'file,id=con,path=' + qemu_opt(console_log),
        '-serial',
        'chardev:con',
        '-device',
        'virtio-serial-pci,id=vser',
        '-chardev',
        'file,id=gout,path=' + qemu_opt(stdout_fifo),
        '-device',
        'virtserialport,bus=vser.0,chardev=gout,name=azimut.stdout',
        '-chardev',
        'file,id=gerr,path=' + qemu_opt(stderr_fifo),
        '-device',
        'virtserialport,bus=vser.0,chardev=gerr,name=azimut.stderr',
        '-fsdev',
        'local,id=hostroot,path=/,readonly=on,security_model=none,multidevs=remap',
        '-device',
        'virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot',
        '-fsdev',
        f'local,id=cwd,path={qemu_opt(cwd)},security_model=none,multidevs=remap',
        '-device',
        'virtio-9p-pci,fsdev=cwd,mount_tag=cwd',
        '-fsdev',
        f'local,id=ctl,path={qemu_opt(ctl)},security_model=none',
        '-device',
        'virtio-9p-pci,fsdev=ctl,mount_tag=ctl',
        '-device',
        'virtio-rng-pci',
    ]
    return qargs


def under_timeout(qargs, timeout):
    """Return qargs run under coreutils `timeout`, with a backstop of timeout + 60 s."""
    # Backstop bound: even if the harness is stopped or its timer fails, QEMU
    # (which may sit paused after an internal error) cannot run forever.
    # `timeout` also puts QEMU in its own process group, so Ctrl-C on the
    # terminal does not reach QEMU: the runner handles INT/TERM and stops it.
    hard_limit = int(timeout) + 60
    return ['timeout', '--kill-after=10', str(hard_limit)] + qargs


def set_pdeathsig():
    """preexec_fn: the child gets SIGTERM if we die, so QEMU never outlives us."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:
        pass


def stop_qemu(proc):
    """SIGTERM `timeout` (it forwards to QEMU), then SIGKILL the whole group."""
    try:
        proc.terminate()
        proc.wait(5)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # timeout made its own process group
        except OSError:
            proc.kill()
        proc.wait()
    except OSError:
        pass
