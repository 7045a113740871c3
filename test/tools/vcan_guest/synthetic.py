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

"""Synthetic ELF64 files and kernel module trees for the harness's tests."""

import gzip
import lzma
import struct

PT_LOAD, PT_INTERP = 1, 3


def make_elf(sections=(), program_headers=(), elf_class=2):
    """Make a little-endian ELF64 file: named sections [(name, bytes)], program header types."""
    names = b'\0'
    name_offsets = []
    for name, _data in list(sections) + [('.shstrtab', b'')]:
        name_offsets.append(len(names))
        names += name.encode() + b'\0'
    phoff = 64
    body = bytearray()
    offset = phoff + 56 * len(program_headers)
    placed = []  # (name offset, file offset, size)
    for (_name, data), nm in zip(
        list(sections) + [('.shstrtab', names)], name_offsets, strict=True
    ):
        placed.append((nm, offset + len(body), len(data)))
        body += data
    shoff = offset + len(body)
    shnum = len(placed) + 1  # section 0 is the null section
    header = bytearray(64)
    header[:7] = b'\x7fELF' + bytes([elf_class, 1, 1])
    struct.pack_into('<HHI', header, 0x10, 1, 0x3E, 1)  # ET_REL, x86_64, version
    struct.pack_into('<QQ', header, 0x20, phoff if program_headers else 0, shoff)
    struct.pack_into('<HHH', header, 0x34, 64, 56, len(program_headers))
    struct.pack_into('<HHH', header, 0x3A, 64, shnum, shnum - 1)
    phdrs = b''.join(struct.pack('<IIQQQQQQ', t, 4, 0, 0, 0, 0, 0, 8) for t in program_headers)
    shdrs = bytes(64) + b''.join(
        struct.pack('<IIQQQQIIQQ', nm, 1, 0, 0, off, size, 0, 0, 1, 0) for nm, off, size in placed
    )
    return bytes(header) + phdrs + bytes(body) + shdrs


def make_module(depends=None, extra=b''):
    """Make a kernel module's bytes: an ELF with a .modinfo section (depends= if not None)."""
    fields = [b'license=GPL', b'name=x']
    if depends is not None:
        fields.append(b'depends=' + ','.join(depends).encode())
    fields.append(b'vermagic=6.1.0 SMP mod_unload')
    return make_elf([('.text', b'\x90' * 8 + extra), ('.modinfo', b'\0'.join(fields) + b'\0')])


def write_module(root, relpath, depends=None):
    """Write a module at root/relpath, compressed by its suffix (.xz, .gz); return the ELF."""
    data = make_module(depends, extra=relpath.encode())
    raw = data
    if relpath.endswith('.xz'):
        raw = lzma.compress(data, format=lzma.FORMAT_XZ)
    elif relpath.endswith('.gz'):
        raw = gzip.compress(data)
    path = root / relpath
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(raw)
    return data
