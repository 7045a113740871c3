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

"""ELF64 reading (static or not, one section's bytes), .modinfo and vmlinux extraction."""

import lzma

import pytest

from .loader import load
from .synthetic import make_elf, make_module, PT_INTERP, PT_LOAD

elf = load('elf')
kernel = load('kernel')


def test_section_bytes_by_name():
    data = make_elf([('.text', b'\x90\x90'), ('.modinfo', b'depends=can\0'), ('.data', b'D')])
    assert elf.elf_section(data, '.modinfo') == b'depends=can\0'
    assert elf.elf_section(data, '.text') == b'\x90\x90'
    assert elf.elf_section(data, '.data') == b'D'


def test_missing_section_is_empty():
    assert elf.elf_section(make_elf([('.text', b'x')]), '.modinfo') == b''
    # a name that is only a suffix of another section's name is no match
    assert elf.elf_section(make_elf([('.modinfo', b'x')]), 'modinfo') == b''


@pytest.mark.parametrize('data', [b'MZ' + bytes(100), make_elf([('.modinfo', b'x')], (), 1)])
def test_section_of_no_elf64_raises(data):
    with pytest.raises(ValueError):
        elf.elf_section(data, '.modinfo')


@pytest.mark.parametrize(
    ('headers', 'static'),
    [((), True), ((PT_LOAD, PT_LOAD), True), ((PT_LOAD, PT_INTERP, PT_LOAD), False)],
)
def test_static_is_no_pt_interp(tmp_path, headers, static):
    path = tmp_path / 'busybox'
    path.write_bytes(make_elf([('.text', b'x')], headers))
    assert elf.is_static_elf(str(path)) is static


def test_no_elf64_file_is_not_static(tmp_path):
    (tmp_path / 'script').write_bytes(b'#!/bin/sh\necho hi\n' + bytes(64))
    (tmp_path / 'elf32').write_bytes(make_elf([], (PT_LOAD,), elf_class=1))
    assert not elf.is_static_elf(str(tmp_path / 'script'))
    assert not elf.is_static_elf(str(tmp_path / 'elf32'))
    assert not elf.is_static_elf(str(tmp_path / 'missing'))


def test_modinfo_depends():
    modinfo = elf.elf_section(make_module(['can', 'can-dev', '9pnet_virtio']), '.modinfo')
    assert kernel.modinfo_depends(modinfo) == ['can', 'can_dev', '9pnet_virtio']
    assert kernel.modinfo_depends(elf.elf_section(make_module([]), '.modinfo')) == []
    assert kernel.modinfo_depends(elf.elf_section(make_module(None), '.modinfo')) == []
    # `depends=` only as a field of its own, never inside another value
    assert kernel.modinfo_depends(b'description=no depends=x\0depends=a\0') == ['a']


def xz(data):
    return lzma.compress(data, format=lzma.FORMAT_XZ)


def test_vmlinux_is_the_first_xz_stream_that_holds_an_elf(tmp_path):
    vmlinux = b'\x7fELF' + bytes(range(256)) * 50
    bz = tmp_path / 'vmlinuz'
    bz.write_bytes(
        b'MZ setup code' + b'\xfd7zXZ\x00 not a stream' + xz(b'no ELF') + xz(vmlinux) + b'tail'
    )
    assert kernel.extract_vmlinux(str(bz)) == vmlinux


def test_no_vmlinux_gives_none(tmp_path):
    bz = tmp_path / 'vmlinuz'
    bz.write_bytes(b'MZ' + xz(b'compressed, but no ELF') + b'\xfd7zXZ\x00')
    assert kernel.extract_vmlinux(str(bz)) is None
    bz.write_bytes(b'MZ no xz at all')
    assert kernel.extract_vmlinux(str(bz)) is None
