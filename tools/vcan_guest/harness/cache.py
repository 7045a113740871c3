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
The cached guest build (kernel + initramfs.cpio + meta.json), made once per content hash.

Layout: $AZIMUT_VCAN_CACHE (default ~/.cache/azimut-vcan-guest) holds one directory
`KVER-HASH` per build and a file `current` naming the one to use. A build happens in a
`.build-*` temp dir and becomes `KVER-HASH` by an atomic rename, so a killed build is
never taken for a cache. Warm runs read `current` without apt or a lock; concurrent
first runs serialise on flock(.lock), and the later ones find the finished build.
"""

import fcntl
import hashlib
import json
import os
import shutil
import tempfile
import time

from .common import HarnessError, msg, run_quiet, TOOL_DIR
from .initramfs import write_initramfs
from .kernel import (
    BOOT_MODULES,
    extract_vmlinux,
    module_closure,
    MODULE_DIRS,
    resolve_kernel_package,
)

# Bump when the initramfs layout changes in a way the content hash below
# would not notice.
BUILD_FORMAT = '1'


def cache_root():
    """Create and return the cache dir ($AZIMUT_VCAN_CACHE or ~/.cache/azimut-vcan-guest)."""
    d = os.environ.get('AZIMUT_VCAN_CACHE') or os.path.join(
        os.path.expanduser('~'), '.cache', 'azimut-vcan-guest'
    )
    os.makedirs(d, exist_ok=True)
    return d


def build_hash(busybox):
    """Content hash of everything that goes into the initramfs except the kernel."""
    h = hashlib.sha256()
    h.update(BUILD_FORMAT.encode())
    with open(os.path.join(TOOL_DIR, 'guest_init.sh'), 'rb') as f:
        h.update(f.read())
    h.update(json.dumps([BOOT_MODULES, MODULE_DIRS]).encode())
    st = os.stat(busybox)
    h.update(f'{busybox}:{st.st_size}:{int(st.st_mtime)}'.encode())
    return h.hexdigest()[:12]


def is_complete(d):
    """Whether build dir d holds kernel, initramfs.cpio and meta.json."""
    return all(
        os.path.isfile(os.path.join(d, n)) for n in ('kernel', 'initramfs.cpio', 'meta.json')
    )


def build_guest(cache, key_hash, busybox):
    """Download + unpack the kernel .deb and build vmlinux + initramfs. Returns the dir."""
    pkg = resolve_kernel_package()
    t0 = time.monotonic()
    msg(f'preparing the guest kernel from {pkg} (one-time, cached in {cache})')
    tmp = tempfile.mkdtemp(prefix='.build-', dir=cache)
    try:
        # Sandbox user root: $HOME/.cache is usually not reachable for _apt.
        run_quiet(
            ['apt-get', 'download', '-q', '-o', 'APT::Sandbox::User=root', pkg],
            'apt-get download ' + pkg,
            cwd=tmp,
        )
        debs = [n for n in os.listdir(tmp) if n.endswith('.deb')]
        if len(debs) != 1:
            raise HarnessError(f'apt-get download {pkg} produced {debs!r}')
        root = os.path.join(tmp, 'root')
        run_quiet(['dpkg-deb', '-x', os.path.join(tmp, debs[0]), root], 'dpkg-deb -x ' + debs[0])
        os.unlink(os.path.join(tmp, debs[0]))
        mods_base = os.path.join(root, 'lib', 'modules')
        if not os.path.isdir(mods_base):
            mods_base = os.path.join(root, 'usr', 'lib', 'modules')
        kvers = os.listdir(mods_base) if os.path.isdir(mods_base) else []
        if len(kvers) != 1:
            raise HarnessError(f'unexpected module directories in {debs[0]}: {kvers!r}')
        kver = kvers[0]
        moddir = os.path.join(mods_base, kver)
        bz = os.path.join(root, 'boot', 'vmlinuz-' + kver)
        if not os.path.isfile(bz):
            raise HarnessError(f'no boot/vmlinuz-{kver} in {debs[0]}')

        out = os.path.join(tmp, 'out')
        os.mkdir(out)
        vmlinux = extract_vmlinux(bz)
        if vmlinux is not None:
            kernel_kind = 'vmlinux (PVH)'
            with open(os.path.join(out, 'kernel'), 'wb') as f:
                f.write(vmlinux)
        else:
            kernel_kind = 'bzImage'
            shutil.copyfile(bz, os.path.join(out, 'kernel'))

        modules = module_closure(moddir)
        stage = os.path.join(tmp, 'stage')  # only for busybox depmod
        for rel, data in modules.items():
            p = os.path.join(stage, 'lib', 'modules', kver, rel)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, 'wb') as f:
                f.write(data)
        for extra in ('modules.builtin', 'modules.order', 'modules.builtin.modinfo'):
            src = os.path.join(moddir, extra)
            if os.path.isfile(src):
                shutil.copyfile(src, os.path.join(stage, 'lib', 'modules', kver, extra))
        # modules.dep + modules.alias: needed for modprobe and for the kernel's
        # on-demand loads (net-pf-29, can-proto-1, rtnl-link-vcan ...).
        run_quiet([busybox, 'depmod', '-b', stage, kver], 'busybox depmod')

        with open(os.path.join(TOOL_DIR, 'guest_init.sh'), 'rb') as f:
            init = f.read()
        with open(busybox, 'rb') as f:
            bb = f.read()
        with open(os.path.join(out, 'initramfs.cpio'), 'wb') as f:
            write_initramfs(f, bb, init, stage)

        meta = {
            'package': pkg,
            'kver': kver,
            'kernel': kernel_kind,
            'modules': sorted(modules),
            'busybox': busybox,
            'built': time.strftime('%Y-%m-%dT%H:%M:%S%z'),
            'build_seconds': round(time.monotonic() - t0, 1),
        }
        with open(os.path.join(out, 'meta.json'), 'w') as f:
            json.dump(meta, f, indent=1)

        final = os.path.join(cache, f'{kver}-{key_hash}')
        if os.path.exists(final):  # an incomplete leftover; complete ones are never rebuilt
            shutil.rmtree(final)
        os.rename(out, final)  # atomic: a dir with this name is always complete
        msg(
            f'guest kernel {kver} ready ({kernel_kind}, {len(modules)} modules, '
            f'{time.monotonic() - t0:.1f} s)'
        )
        return final
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def ensure_guest(busybox):
    """Return the cache dir with kernel + initramfs.cpio, building it if needed."""
    cache = cache_root()
    key_hash = build_hash(busybox)
    current = os.path.join(cache, 'current')

    def cached():
        # Fast path without apt or a lock: `current` names a complete build
        # dir; those are created by an atomic rename, so they are never partial.
        try:
            with open(current) as f:
                name = f.read().strip()
        except OSError:
            return None
        d = os.path.join(cache, name)
        if name.endswith('-' + key_hash) and is_complete(d):
            return d
        return None

    d = cached()
    if d:
        return d
    with open(os.path.join(cache, '.lock'), 'w') as lockf:
        fcntl.flock(lockf, fcntl.LOCK_EX)  # concurrent first runs: one builds, others wait
        d = cached()
        if d:
            return d
        for n in os.listdir(cache):  # leftovers of builds that were killed
            if n.startswith('.build-'):
                shutil.rmtree(os.path.join(cache, n), ignore_errors=True)
        d = build_guest(cache, key_hash, busybox)
        with open(current + '.tmp', 'w') as f:
            f.write(os.path.basename(d) + '\n')
        os.replace(current + '.tmp', current)
        return d
