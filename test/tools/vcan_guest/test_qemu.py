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

"""Choosing the accelerator (with injected host probes) and the QEMU command line."""

import errno

import pytest

from .loader import load

common = load('common')
qemu = load('qemu')


def probes(*present, kvm_error=None):
    """exists() and open_kvm() for a host that has the /sys/module entries `present`."""
    opened = []

    def exists(path):
        assert path.startswith('/sys/module/'), path
        return path.rsplit('/', 1)[1] in present

    def open_kvm():
        opened.append(True)
        if kvm_error is not None:
            raise kvm_error

    return exists, open_kvm, opened


def no_probe(*_args):
    raise AssertionError('the host must not be probed')


@pytest.mark.parametrize('value', ['kvm', 'tcg', ' KVM ', 'Tcg'])
def test_forced_accelerator_skips_detection(value):
    want = value.strip().lower()
    got = qemu.detect_accel({'AZIMUT_VCAN_ACCEL': value}, no_probe, no_probe)
    assert got == (want, 'AZIMUT_VCAN_ACCEL=' + want)


def test_bad_forced_accelerator():
    with pytest.raises(common.HarnessError, match="must be kvm or tcg, not 'hvf'"):
        qemu.detect_accel({'AZIMUT_VCAN_ACCEL': 'hvf'}, no_probe, no_probe)


def test_pvm_means_tcg_even_with_kvm_intel():
    exists, open_kvm, opened = probes('kvm_pvm', 'kvm_intel', 'kvm')
    accel, why = qemu.detect_accel({'AZIMUT_VCAN_ACCEL': ''}, exists, open_kvm)
    assert (accel, opened) == ('tcg', [])
    assert 'kvm_pvm' in why


def test_no_hardware_kvm_module_means_tcg():
    exists, open_kvm, opened = probes('kvm')
    assert qemu.detect_accel({}, exists, open_kvm) == ('tcg', 'no kvm_intel/kvm_amd module')
    assert opened == []


def test_unopenable_dev_kvm_means_tcg():
    exists, open_kvm, _ = probes('kvm_amd', kvm_error=PermissionError(errno.EACCES, 'No way'))
    assert qemu.detect_accel({}, exists, open_kvm) == ('tcg', '/dev/kvm not usable (No way)')


@pytest.mark.parametrize('module', ['kvm_intel', 'kvm_amd'])
def test_real_kvm(module):
    exists, open_kvm, opened = probes(module)
    assert qemu.detect_accel({}, exists, open_kvm)[0] == 'kvm'
    assert opened == [True]


def test_kernel_cmdline():
    base = qemu.kernel_cmdline()
    assert 'rdinit=/init' in base.split() and 'console=ttyS0' in base.split()
    assert qemu.kernel_cmdline('') == base
    assert qemu.kernel_cmdline('loglevel=7 debug') == base + ' loglevel=7 debug'


def command(accel='tcg', cwd='/src/project'):
    return qemu.qemu_command(
        '/usr/bin/qemu-system-x86_64',
        '/cache/6.1.0-9-amd64-abc',
        accel,
        1024,
        3,
        'console=ttyS0',
        '/run,1/console.log',
        '/run,1/stdout.fifo',
        '/run,1/stderr.fifo',
        cwd,
        '/run,1/ctl',
    )


def after(argv, option):
    """Give the values that follow each occurrence of option in argv."""
    return [argv[i + 1] for i, a in enumerate(argv) if a == option]


def test_qemu_command_tcg_and_kvm():
    tcg, kvm = command('tcg'), command('kvm')
    assert after(tcg, '-accel') == ['tcg,thread=multi'] and after(tcg, '-cpu') == ['max']
    assert after(kvm, '-accel') == ['kvm'] and after(kvm, '-cpu') == ['host']


def test_qemu_command_devices_and_shares():
    argv = command(cwd='/src/a,b')
    assert argv[0] == '/usr/bin/qemu-system-x86_64'
    assert after(argv, '-m') == ['1024'] and after(argv, '-smp') == ['3']
    assert after(argv, '-nic') == ['none'] and '-nodefaults' in argv
    assert after(argv, '-kernel') == ['/cache/6.1.0-9-amd64-abc/kernel']
    assert after(argv, '-initrd') == ['/cache/6.1.0-9-amd64-abc/initramfs.cpio']
    assert after(argv, '-append') == ['console=ttyS0']
    assert after(argv, '-chardev') == [
        'file,id=con,path=/run,,1/console.log',
        'file,id=gout,path=/run,,1/stdout.fifo',
        'file,id=gerr,path=/run,,1/stderr.fifo',
    ]
    assert after(argv, '-fsdev') == [
        'local,id=hostroot,path=/,readonly=on,security_model=none,multidevs=remap',
        'local,id=cwd,path=/src/a,,b,security_model=none,multidevs=remap',
        'local,id=ctl,path=/run,,1/ctl,security_model=none',
    ]
    devices = after(argv, '-device')
    assert 'virtserialport,bus=vser.0,chardev=gout,name=azimut.stdout' in devices
    assert 'virtserialport,bus=vser.0,chardev=gerr,name=azimut.stderr' in devices
    for tag in ('hostroot', 'cwd', 'ctl'):
        assert f'virtio-9p-pci,fsdev={tag},mount_tag={tag}' in devices


def test_under_timeout_has_a_backstop():
    assert qemu.under_timeout(['qemu', '-x'], 12.7) == [
        'timeout',
        '--kill-after=10',
        '72',
        'qemu',
        '-x',
    ]


def test_qemu_opt():
    assert qemu.qemu_opt('/a,b,,c') == '/a,,b,,,,c'
    assert qemu.qemu_opt('/plain') == '/plain'
