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
The guest's initramfs: a minimal 'newc' cpio writer and the archive's layout.

The archive holds a static busybox (also /bin/sh), `guest_init.sh` as /init, two device
nodes and the kernel modules staged under lib/modules/KVER (with busybox depmod's
indexes). It stays uncompressed: the kernel unpacks it faster under TCG.
"""

import os


class CpioWriter:
    """Minimal 'newc' cpio archive writer (the initramfs format); no cpio binary needed."""

    def __init__(self, f):
        self.f = f
        self.ino = 1

    def _entry(self, name, mode, data=b'', rdev=(0, 0)):
        name_b = name.encode() + b'\0'
        hdr = '070701' + ''.join(
            f'{v:08X}'
            for v in (
                self.ino,
                mode,
                0,
                0,
                1,
                0,
                len(data),
                0,
                0,
                rdev[0],
                rdev[1],
                len(name_b),
                0,
            )
        )
        self.ino += 1
        self.f.write(hdr.encode() + name_b)
        self.f.write(b'\0' * ((4 - (110 + len(name_b)) % 4) % 4))
        self.f.write(data)
        self.f.write(b'\0' * ((4 - len(data) % 4) % 4))

    def directory(self, name):
        """Add a directory entry (mode 0755)."""
        self._entry(name, 0o040755)

    def file(self, name, data, mode=0o644):
        """Add a regular file with contents data."""
        self._entry(name, 0o100000 | mode, data)

    def symlink(self, name, target):
        """Add a symbolic link name -> target."""
        self._entry(name, 0o120777, target.encode())

    def chardev(self, name, major, minor, mode=0o600):
        """Add a character device node."""
        self._entry(name, 0o020000 | mode, rdev=(major, minor))

    def close(self):
        """Write the TRAILER!!! entry that ends the archive (the file stays open)."""
        self._entry('TRAILER!!!', 0)


def write_initramfs(f, busybox, init, stage):
    """
    Write the initramfs to the binary file f.

    busybox and init are the bytes of the static busybox and of /init; everything
    under stage/lib (the staged modules) is added with the same relative paths.
    """
    w = CpioWriter(f)
    for d in (
        'bin',
        'sbin',
        'usr',
        'usr/bin',
        'usr/sbin',
        'dev',
        'proc',
        'sys',
        'tmp',
        'etc',
        'lib',
        'lib/modules',
    ):
        w.directory(d)
    w.chardev('dev/console', 5, 1)
    w.chardev('dev/null', 1, 3, 0o666)
    w.file('bin/busybox', busybox, 0o755)
    w.symlink('bin/sh', 'busybox')
    w.file('init', init, 0o755)
    for dirpath, dirs, files in os.walk(os.path.join(stage, 'lib')):
        dirs.sort()
        rel_dir = os.path.relpath(dirpath, stage)
        if rel_dir != 'lib' and rel_dir != 'lib/modules':
            w.directory(rel_dir)
        for fn in sorted(files):
            with open(os.path.join(dirpath, fn), 'rb') as mf:
                w.file(os.path.join(rel_dir, fn), mf.read())
    w.close()
