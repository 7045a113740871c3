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
The host programs the harness needs, and installing them with apt when missing.

QEMU (qemu-system-x86_64), a statically linked busybox (it becomes the initramfs) and the
host's iproute2 `ip` (run inside the guest's chroot: busybox `ip` cannot create vcan links).
apt-get runs as root, or through `sudo -n`; `apt-get update` only when there are no package
lists or an install failed, and at most once per harness process.
"""

import os
import shutil

from .common import HarnessError, msg, run_quiet
from .elf import is_static_elf


def as_root(argv):
    """Return argv as is when root, else prefixed with `sudo -n`; raise if neither."""
    if os.geteuid() == 0:
        return argv
    if shutil.which('sudo'):
        return ['sudo', '-n'] + argv
    raise HarnessError('need root (or passwordless sudo) to run: ' + ' '.join(argv))


def apt_env():
    """Give the caller's environment plus DEBIAN_FRONTEND=noninteractive, for apt-get."""
    env = dict(os.environ)
    env['DEBIAN_FRONTEND'] = 'noninteractive'
    return env


_apt_updated = False


def apt_update():
    """Run `apt-get update`, at most once per harness process."""
    global _apt_updated
    if not _apt_updated:
        msg('running apt-get update (one-time preparation)')
        run_quiet(as_root(['apt-get', 'update', '-q']), 'apt-get update', env=apt_env())
        _apt_updated = True


def apt_lists_present():
    """Whether apt has any package lists (without them, install needs an update)."""
    d = '/var/lib/apt/lists'
    try:
        return any(
            n.endswith(('_Packages', '_Packages.lz4', '_Packages.gz', '_Packages.xz'))
            for n in os.listdir(d)
        )
    except OSError:
        return False


def apt_install(pkgs):
    """Install pkgs without recommends; on failure refresh the lists and retry once."""
    msg(f'installing host packages: {" ".join(pkgs)} (one-time preparation)')
    if not apt_lists_present():
        apt_update()
    argv = as_root(['apt-get', 'install', '-y', '-q', '--no-install-recommends'] + pkgs)
    try:
        run_quiet(argv, 'apt-get install ' + ' '.join(pkgs), env=apt_env())
    except HarnessError:
        # Stale package lists are the usual cause (404 on the mirror): refresh once.
        apt_update()
        run_quiet(argv, 'apt-get install ' + ' '.join(pkgs), env=apt_env())


def find_static_busybox():
    """Real path of a statically linked busybox on the host, or None."""
    for cand in ('/bin/busybox', '/usr/bin/busybox', shutil.which('busybox') or ''):
        if cand and os.path.exists(cand) and is_static_elf(cand):
            return os.path.realpath(cand)
    return None


def find_qemu():
    """Path of an executable qemu-system-x86_64, or None."""
    return shutil.which('qemu-system-x86_64') or (
        '/usr/bin/qemu-system-x86_64'
        if os.access('/usr/bin/qemu-system-x86_64', os.X_OK)
        else None
    )


def find_host_ip():
    """Path of the host's iproute2 `ip` (not a busybox applet), or None."""
    # Runs inside the chroot (= the host root), so it must be a host path, and
    # it must be iproute2: busybox ip cannot create vcan links.
    for cand in ('/usr/sbin/ip', '/sbin/ip', '/usr/bin/ip', '/bin/ip'):
        real = os.path.realpath(cand)
        if os.access(real, os.X_OK) and 'busybox' not in os.path.basename(real):
            return cand
    return None


def ensure_host_tools():
    """Install qemu / static busybox / iproute2 if missing. Returns the paths."""
    missing = []
    if not find_qemu():
        missing.append('qemu-system-x86')
    if not find_static_busybox():
        missing.append('busybox-static')
    if not find_host_ip():
        missing.append('iproute2')
    if missing:
        apt_install(missing)
    qemu, busybox, ip = find_qemu(), find_static_busybox(), find_host_ip()
    if not qemu:
        raise HarnessError('qemu-system-x86_64 not found even after installing qemu-system-x86')
    if not busybox:
        raise HarnessError(
            'no statically linked busybox found even after installing busybox-static'
        )
    if not ip:
        raise HarnessError("iproute2's ip not found on the host (needed inside the guest)")
    return qemu, busybox, ip
