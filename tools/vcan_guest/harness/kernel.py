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
The guest kernel: Debian's stock kernel package, its vmlinux and the modules the guest needs.

The CI host's own kernel has no CAN, so the guest boots the kernel that Debian's
`linux-image-amd64` depends on (6.1 at the time of writing: CAN, vcan, 9p and overlayfs
are modules there, PVH is built in). The package is downloaded and unpacked, never
installed on the host. Its .deb has no modules.dep and the host has no kmod, so the
dependencies of the modules are read from each module's `.modinfo` (`depends=`).
"""

import lzma
import os
import shutil
import subprocess

from .common import HarnessError
from .elf import elf_section
from .host_tools import apt_update

# Modules the guest needs; their dependency closure is copied too.
BOOT_MODULES = ['virtio_pci', 'virtio_console', 'virtio_rng', '9pnet_virtio', '9p', 'overlay']
# Every module under these directories is added as well, so that e.g. can-isotp,
# can-gw or j1939 load on demand (the kernel calls /sbin/modprobe -> busybox).
MODULE_DIRS = [
    'kernel/net/can',
    'kernel/drivers/net/can/vcan.ko',
    'kernel/drivers/net/can/vxcan.ko',
    'kernel/drivers/net/can/dev',
]


def resolve_kernel_package():
    """Find the linux-image-6.1.0-*-amd64 package that linux-image-amd64 depends on."""
    override = os.environ.get('AZIMUT_VCAN_KERNEL_PKG')
    if override:
        return override
    for attempt in (1, 2):
        p = subprocess.run(
            ['apt-cache', 'depends', 'linux-image-amd64'],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )
        for line in p.stdout.decode(errors='replace').splitlines():
            line = line.strip()
            if line.startswith('Depends:'):
                name = line.split(':', 1)[1].strip()
                if name.startswith('linux-image-') and name.endswith('-amd64'):
                    return name
        if attempt == 1:
            apt_update()
    raise HarnessError(
        'cannot resolve the kernel package: apt-cache depends linux-image-amd64 '
        'gave no linux-image-*-amd64 dependency'
    )


def extract_vmlinux(bzimage_path):
    """
    Uncompressed ELF vmlinux from a bzImage (booted via PVH: ~3 s faster under TCG).

    Returns None if it cannot be extracted; the caller then boots the bzImage.
    """
    with open(bzimage_path, 'rb') as f:
        data = f.read()
    pos = data.find(b'\xfd7zXZ\x00')
    while pos != -1:
        try:
            d = lzma.LZMADecompressor(format=lzma.FORMAT_XZ)
            out = d.decompress(data[pos:])
            if out[:4] == b'\x7fELF':
                return out
        except lzma.LZMAError:
            pass
        pos = data.find(b'\xfd7zXZ\x00', pos + 1)
    return None


def read_module(path):
    """Read a module's bytes, uncompressed (busybox modprobe then needs no decompressor)."""
    with open(path, 'rb') as f:
        data = f.read()
    if path.endswith('.xz'):
        data = lzma.decompress(data)
    elif path.endswith('.gz'):
        import gzip

        data = gzip.decompress(data)
    elif path.endswith('.zst'):
        zstd = shutil.which('zstd')
        if not zstd:
            raise HarnessError('kernel modules are zstd-compressed but zstd is not installed')
        data = subprocess.run([zstd, '-dc', path], check=True, stdout=subprocess.PIPE).stdout
    return data


def mod_name(relpath):
    """Give the module name of a .ko[.xz|.gz|.zst] path, without directory, '-' as '_'."""
    base = os.path.basename(relpath)
    for ext in ('.ko.xz', '.ko.gz', '.ko.zst', '.ko'):
        if base.endswith(ext):
            base = base[: -len(ext)]
            break
    return base.replace('-', '_')


def modinfo_depends(modinfo):
    """List the module names in the `depends=` field(s) of a .modinfo section, '-' as '_'."""
    deps = []
    for field in modinfo.split(b'\0'):
        if field.startswith(b'depends='):
            deps += [d.decode().replace('-', '_') for d in field[8:].split(b',') if d]
    return deps


def module_closure(moddir, boot_modules=None, module_dirs=None):
    """
    Map {relpath -> uncompressed bytes} of the needed modules + dependencies.

    The needed modules are boot_modules (default BOOT_MODULES) and every module in or
    named by module_dirs (default MODULE_DIRS), relative to moddir. The Debian .deb
    ships no modules.dep and the host has no kmod, so the dependencies are read from
    the depends= field of each module's .modinfo. Compression suffixes are dropped
    from the relpaths.
    """
    boot_modules = BOOT_MODULES if boot_modules is None else boot_modules
    module_dirs = MODULE_DIRS if module_dirs is None else module_dirs
    index = {}  # normalized name -> relpath
    for dirpath, _dirs, files in os.walk(moddir):
        for fn in files:
            if '.ko' in fn:
                rel = os.path.relpath(os.path.join(dirpath, fn), moddir)
                index[mod_name(rel)] = rel
    builtin = set()
    try:
        with open(os.path.join(moddir, 'modules.builtin')) as f:
            builtin = {mod_name(line.strip()) for line in f if line.strip()}
    except OSError:
        pass

    todo = [m.replace('-', '_') for m in boot_modules]
    for entry in module_dirs:
        full = os.path.join(moddir, entry)
        if os.path.isdir(full):
            for _dirpath, _dirs, files in os.walk(full):
                todo += [mod_name(fn) for fn in files if '.ko' in fn]
        else:
            todo.append(mod_name(entry))

    result = {}
    seen = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if name not in index:
            if name in builtin:
                continue
            raise HarnessError(
                f'kernel module {name} is neither in the kernel package nor built in'
            )
        rel = index[name]
        data = read_module(os.path.join(moddir, rel))
        todo += modinfo_depends(elf_section(data, '.modinfo'))
        for ext in ('.xz', '.gz', '.zst'):
            if rel.endswith(ext):
                rel = rel[: -len(ext)]
        result[rel] = data
    return result
