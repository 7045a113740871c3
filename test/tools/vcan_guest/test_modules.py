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

"""The guest's kernel modules: names, and the dependency closure read from .modinfo."""

import pytest

from .loader import load
from .synthetic import write_module

common = load('common')
kernel = load('kernel')


@pytest.mark.parametrize(
    ('path', 'name'),
    [
        ('kernel/net/can/can-raw.ko', 'can_raw'),
        ('kernel/net/can/can-raw.ko.xz', 'can_raw'),
        ('kernel/fs/9p/9p.ko.gz', '9p'),
        ('kernel/drivers/net/can/vcan.ko.zst', 'vcan'),
        ('kernel/fs/netfs/netfs.ko', 'netfs'),
    ],
)
def test_mod_name(path, name):
    assert kernel.mod_name(path) == name


def fake_tree(root):
    """Make a module tree like the Debian package's: compressed and plain, nested, builtins."""
    mods = {
        'kernel/net/can/can.ko.xz': [],
        'kernel/net/can/can-raw.ko.xz': ['can'],
        'kernel/net/can/can-bcm.ko.gz': ['can'],
        'kernel/net/can/j1939/can-j1939.ko': ['can', 'can-dev'],
        'kernel/drivers/net/can/dev/can-dev.ko': [],
        'kernel/drivers/net/can/vcan.ko': [],
        'kernel/drivers/net/can/slcan.ko': ['can-dev'],
        'kernel/fs/9p/9p.ko': ['9pnet', 'netfs'],
        'kernel/net/9p/9pnet.ko': [],
        'kernel/net/9p/9pnet_virtio.ko': ['9pnet', 'virtio'],
        'kernel/sound/core/snd.ko': [],
    }
    elfs = {rel: write_module(root, rel, deps) for rel, deps in mods.items()}
    (root / 'modules.builtin').write_text('kernel/fs/netfs/netfs.ko\n\nkernel/virtio/virtio.ko\n')
    return elfs


def test_closure_follows_depends_and_uncompresses(tmp_path):
    elfs = fake_tree(tmp_path)
    got = kernel.module_closure(
        str(tmp_path),
        boot_modules=['9p', '9pnet-virtio'],
        module_dirs=['kernel/net/can', 'kernel/drivers/net/can/vcan.ko'],
    )
    assert sorted(got) == [
        'kernel/drivers/net/can/dev/can-dev.ko',  # via can-j1939
        'kernel/drivers/net/can/vcan.ko',
        'kernel/fs/9p/9p.ko',
        'kernel/net/9p/9pnet.ko',
        'kernel/net/9p/9pnet_virtio.ko',
        'kernel/net/can/can-bcm.ko',
        'kernel/net/can/can-raw.ko',
        'kernel/net/can/can.ko',
        'kernel/net/can/j1939/can-j1939.ko',
    ]
    for rel, data in got.items():
        source = next(r for r in elfs if r == rel or r.startswith(rel + '.'))
        assert data == elfs[source], rel  # uncompressed ELF bytes


def test_missing_dependency_is_a_harness_error(tmp_path):
    write_module(tmp_path, 'kernel/net/can/can-raw.ko', ['can', 'can-missing'])
    write_module(tmp_path, 'kernel/net/can/can.ko', [])
    with pytest.raises(common.HarnessError, match='can_missing is neither'):
        kernel.module_closure(str(tmp_path), boot_modules=['can_raw'], module_dirs=[])


def test_builtin_modules_are_not_needed(tmp_path):
    write_module(tmp_path, 'kernel/fs/overlayfs/overlay.ko', ['netfs'])
    (tmp_path / 'modules.builtin').write_text('kernel/fs/netfs/netfs.ko\n')
    got = kernel.module_closure(str(tmp_path), boot_modules=['overlay', 'netfs'], module_dirs=[])
    assert list(got) == ['kernel/fs/overlayfs/overlay.ko']


def test_default_module_lists(tmp_path):
    """Close the real BOOT_MODULES and MODULE_DIRS, on a tree that has exactly those modules."""
    for name in kernel.BOOT_MODULES:
        write_module(tmp_path, f'kernel/boot/{name}.ko.xz', [])
    for i, entry in enumerate(kernel.MODULE_DIRS):
        write_module(tmp_path, entry if entry.endswith('.ko') else f'{entry}/in_{i}.ko', [])
    write_module(tmp_path, 'kernel/drivers/net/can/unlisted.ko', [])
    got = kernel.module_closure(str(tmp_path))
    assert len(got) == len(kernel.BOOT_MODULES) + len(kernel.MODULE_DIRS)
    assert 'kernel/drivers/net/can/unlisted.ko' not in got
    assert 'kernel/boot/virtio_console.ko' in got
