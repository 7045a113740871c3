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

"""The initramfs's cpio writer: the archive is parsed back field by field ('newc' format)."""

import io

from .loader import load

initramfs = load('initramfs')

FIELDS = (
    'ino',
    'mode',
    'uid',
    'gid',
    'nlink',
    'mtime',
    'filesize',
    'devmajor',
    'devminor',
    'rdevmajor',
    'rdevminor',
    'namesize',
    'check',
)


def parse_newc(data):
    """Entries of a 'newc' archive up to TRAILER!!!, checking magic, padding and the end."""
    entries = []
    pos = 0
    while True:
        assert pos % 4 == 0
        assert data[pos:pos + 6] == b'070701'
        raw = data[pos + 6:pos + 110]
        e = {k: int(raw[8 * i:8 * i + 8], 16) for i, k in enumerate(FIELDS)}
        name_end = pos + 110 + e['namesize']
        name = data[pos + 110:name_end]
        assert name.endswith(b'\0') and b'\0' not in name[:-1]
        e['name'] = name[:-1].decode()
        body = name_end + (-name_end) % 4
        assert data[name_end:body] == b'\0' * (body - name_end)
        e['data'] = data[body:body + e['filesize']]
        end = body + e['filesize']
        pos = end + (-end) % 4
        assert data[end:pos] == b'\0' * (pos - end)
        if e['name'] == 'TRAILER!!!':
            assert pos == len(data), 'bytes after the trailer'
            return entries, e
        entries.append(e)


def write(build):
    f = io.BytesIO()
    w = initramfs.CpioWriter(f)
    build(w)
    w.close()
    return f.getvalue()


def test_entries_read_back_with_their_type_mode_and_contents():
    def build(w):
        w.directory('bin')
        for n in range(6):  # every padding length of name and data
            w.file('f' * (n + 1), b'x' * n, 0o600 + n)
        w.symlink('bin/sh', 'busybox')
        w.chardev('dev/null', 1, 3, 0o666)

    entries, trailer = parse_newc(write(build))
    by_name = {e['name']: e for e in entries}
    assert [e['name'] for e in entries] == ['bin'] + ['f' * (n + 1) for n in range(6)] + [
        'bin/sh',
        'dev/null',
    ]
    assert by_name['bin']['mode'] == 0o040755 and by_name['bin']['filesize'] == 0
    for n in range(6):
        e = by_name['f' * (n + 1)]
        assert e['mode'] == 0o100000 | (0o600 + n)
        assert e['data'] == b'x' * n
    assert by_name['bin/sh']['mode'] == 0o120777 and by_name['bin/sh']['data'] == b'busybox'
    null = by_name['dev/null']
    assert (null['mode'], null['rdevmajor'], null['rdevminor']) == (0o020666, 1, 3)
    assert [e['ino'] for e in entries] == list(range(1, len(entries) + 1))
    assert trailer['ino'] == len(entries) + 1 and trailer['mode'] == 0
    for e in entries + [trailer]:
        assert (e['uid'], e['gid'], e['nlink'], e['mtime'], e['check']) == (0, 0, 1, 0, 0)


def test_default_modes():
    entries, _ = parse_newc(write(lambda w: (w.file('a', b'1'), w.chardev('c', 5, 1))))
    assert entries[0]['mode'] == 0o100644
    assert entries[1]['mode'] == 0o020600


def test_initramfs_layout(tmp_path):
    kmods = tmp_path / 'lib' / 'modules' / '6.1.0-9-amd64'
    (kmods / 'kernel' / 'net' / 'can').mkdir(parents=True)
    (kmods / 'kernel' / 'net' / 'can' / 'can.ko').write_bytes(b'CAN')
    (kmods / 'kernel' / 'net' / 'can' / 'can-raw.ko').write_bytes(b'RAW')
    (kmods / 'modules.dep').write_bytes(b'kernel/net/can/can-raw.ko: kernel/net/can/can.ko\n')
    f = io.BytesIO()
    initramfs.write_initramfs(f, b'BUSYBOX', b'#!/bin/busybox sh\n', str(tmp_path))
    entries, _ = parse_newc(f.getvalue())
    names = [e['name'] for e in entries]
    by_name = {e['name']: e for e in entries}

    assert len(names) == len(set(names))
    assert by_name['init']['data'] == b'#!/bin/busybox sh\n'
    assert by_name['init']['mode'] == 0o100755
    assert by_name['bin/busybox']['data'] == b'BUSYBOX'
    assert by_name['bin/busybox']['mode'] == 0o100755
    assert by_name['bin/sh']['data'] == b'busybox'
    console = by_name['dev/console']
    assert (console['mode'], console['rdevmajor'], console['rdevminor']) == (0o020600, 5, 1)
    for d in ('bin', 'sbin', 'usr/bin', 'usr/sbin', 'proc', 'sys', 'tmp', 'etc', 'lib'):
        assert by_name[d]['mode'] == 0o040755
    base = 'lib/modules/6.1.0-9-amd64'
    assert by_name[f'{base}/kernel/net/can/can.ko']['data'] == b'CAN'
    assert by_name[f'{base}/kernel/net/can/can-raw.ko']['data'] == b'RAW'
    assert by_name[f'{base}/modules.dep']['data'].startswith(b'kernel/net/can/can-raw.ko:')
    # Every entry's parent directory comes before it (the kernel creates no parents).
    for i, name in enumerate(names):
        if '/' in name:
            assert name.rsplit('/', 1)[0] in names[:i], name
