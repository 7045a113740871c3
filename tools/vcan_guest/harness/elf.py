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
Reading ELF64 files (little-endian, x86_64): just what the harness needs.

`is_static_elf` tells a statically linked busybox from a dynamic one (no PT_INTERP
program header); `elf_section` returns one section's bytes, e.g. a kernel module's
`.modinfo`.
"""

import struct


def is_static_elf(path):
    """Tell whether path is an ELF without a PT_INTERP program header (static)."""
    try:
        with open(path, 'rb') as f:
            hdr = f.read(64)
            if hdr[:4] != b'\x7fELF' or hdr[4] != 2:  # ELF64 only (we are x86_64)
                return False
            (phoff,) = struct.unpack_from('<Q', hdr, 0x20)
            phentsize, phnum = struct.unpack_from('<HH', hdr, 0x36)
            f.seek(phoff)
            ph = f.read(phentsize * phnum)
        for i in range(phnum):
            (p_type,) = struct.unpack_from('<I', ph, i * phentsize)
            if p_type == 3:  # PT_INTERP
                return False
        return True
    except OSError:
        return False


def elf_section(data, name):
    """Return the bytes of ELF64 section `name` (used for a module's .modinfo)."""
    if data[:4] != b'\x7fELF' or data[4] != 2:
        raise ValueError('not an ELF64 file')
    (shoff,) = struct.unpack_from('<Q', data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from('<HHH', data, 0x3A)

    def sh(i):
        # name, type, flags, addr, offset, size
        return struct.unpack_from('<IIQQQQ', data, shoff + i * shentsize)

    stroff, strsize = sh(shstrndx)[4], sh(shstrndx)[5]
    strtab = data[stroff:stroff + strsize]
    want = name.encode()
    for i in range(shnum):
        nm, _t, _f, _a, off, size = sh(i)
        end = strtab.index(b'\0', nm)
        if strtab[nm:end] == want:
            return data[off:off + size]
    return b''
