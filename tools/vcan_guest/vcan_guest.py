"""Run a command inside a small QEMU guest that has SocketCAN vcan0/vcan1.

The host kernel of our CI machines has no CAN support at all, so tests that
need real SocketCAN run in a throw-away guest booted from Debian's stock
kernel (CAN, vcan, 9p and overlayfs are modules there). The guest sees the
host's root filesystem read-only (with a tmpfs overlay on top) and the
caller's working directory read-write, runs the command as root with the
caller's environment and reports its exit status.

Background and measurements: /work/shared/notes/vcan-in-ci.md and README.md.
Only the python3 standard library is used. Entry point: tools/vcan_guest/run.
"""

import argparse
import fcntl
import hashlib
import json
import lzma
import os
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PROG = 'vcan_guest'

EXIT_TIMEOUT = 124
EXIT_HARNESS = 125

# Bump when the initramfs layout changes in a way the content hash below
# would not notice.
BUILD_FORMAT = '1'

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

MSIZE = 512000  # 9p message size; virtio transport in 6.1 allows up to ~512 KiB


class HarnessError(Exception):
    """Something in the harness (not in the user's command) failed."""


def msg(text):
    """Write one `vcan_guest: TEXT` line to stderr and flush it."""
    sys.stderr.write(f'{PROG}: {text}\n')
    sys.stderr.flush()


def verbose():
    """Whether AZIMUT_VCAN_VERBOSE is set to something other than '' or '0'."""
    return os.environ.get('AZIMUT_VCAN_VERBOSE', '0') not in ('', '0')


def vlog(text):
    """Like msg(), but only in verbose mode (AZIMUT_VCAN_VERBOSE=1)."""
    if verbose():
        msg(text)


def run_quiet(argv, what, cwd=None, env=None):
    """Run a helper command; on failure raise HarnessError with its output tail."""
    vlog('+ ' + ' '.join(argv))
    p = subprocess.run(
        argv,
        cwd=cwd,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    if p.returncode != 0:
        tail = p.stdout.decode(errors='replace').strip().splitlines()[-3:]
        raise HarnessError(f'{what} failed (exit {p.returncode}): {" | ".join(tail)}')
    return p.stdout.decode(errors='replace')


# ---------------------------------------------------------------------------
# Host preparation: packages
# ---------------------------------------------------------------------------


def as_root(argv):
    """Return argv as is when root, else prefixed with `sudo -n`; raise if neither."""
    if os.geteuid() == 0:
        return argv
    if shutil.which('sudo'):
        return ['sudo', '-n'] + argv
    raise HarnessError('need root (or passwordless sudo) to run: ' + ' '.join(argv))


def apt_env():
    """The caller's environment plus DEBIAN_FRONTEND=noninteractive, for apt-get."""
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


def is_static_elf(path):
    """True if path is an ELF without a PT_INTERP program header (static)."""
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


# ---------------------------------------------------------------------------
# Guest kernel + initramfs, cached
# ---------------------------------------------------------------------------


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
    with open(os.path.join(HERE, 'guest_init.sh'), 'rb') as f:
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


def resolve_kernel_package():
    """The linux-image-6.1.0-*-amd64 package that linux-image-amd64 depends on."""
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
    strtab = data[stroff : stroff + strsize]
    want = name.encode()
    for i in range(shnum):
        nm, _t, _f, _a, off, size = sh(i)
        end = strtab.index(b'\0', nm)
        if strtab[nm:end] == want:
            return data[off : off + size]
    return b''


def read_module(path):
    """Module bytes, uncompressed (busybox modprobe then needs no decompressor)."""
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
    """Module name of a .ko[.xz|.gz|.zst] path, without directory, '-' as '_'."""
    base = os.path.basename(relpath)
    for ext in ('.ko.xz', '.ko.gz', '.ko.zst', '.ko'):
        if base.endswith(ext):
            base = base[: -len(ext)]
            break
    return base.replace('-', '_')


def module_closure(moddir):
    """Map {relpath -> uncompressed bytes} of the needed modules + dependencies.

    The Debian .deb ships no modules.dep and the host has no kmod, so the
    dependencies are read from the depends= field of each module's .modinfo.
    """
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

    todo = [m.replace('-', '_') for m in BOOT_MODULES]
    for entry in MODULE_DIRS:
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
        modinfo = elf_section(data, '.modinfo')
        for field in modinfo.split(b'\0'):
            if field.startswith(b'depends='):
                todo += [d.decode().replace('-', '_') for d in field[8:].split(b',') if d]
        for ext in ('.xz', '.gz', '.zst'):
            if rel.endswith(ext):
                rel = rel[: -len(ext)]
        result[rel] = data
    return result


def extract_vmlinux(bzimage_path):
    """Uncompressed ELF vmlinux from a bzImage (booted via PVH: ~3 s faster under TCG).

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

    def dir(self, name):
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

        with open(os.path.join(HERE, 'guest_init.sh'), 'rb') as f:
            init = f.read()
        with open(busybox, 'rb') as f:
            bb = f.read()
        with open(os.path.join(out, 'initramfs.cpio'), 'wb') as f:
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
                w.dir(d)
            w.chardev('dev/console', 5, 1)
            w.chardev('dev/null', 1, 3, 0o666)
            w.file('bin/busybox', bb, 0o755)
            w.symlink('bin/sh', 'busybox')
            w.file('init', init, 0o755)
            for dirpath, dirs, files in os.walk(os.path.join(stage, 'lib')):
                dirs.sort()
                rel_dir = os.path.relpath(dirpath, stage)
                if rel_dir != 'lib' and rel_dir != 'lib/modules':
                    w.dir(rel_dir)
                for fn in sorted(files):
                    with open(os.path.join(dirpath, fn), 'rb') as mf:
                        w.file(os.path.join(rel_dir, fn), mf.read())
            w.close()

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


# ---------------------------------------------------------------------------
# Running the guest
# ---------------------------------------------------------------------------


def detect_accel():
    """('kvm'|'tcg', reason). PVM's /dev/kvm cannot boot a stock kernel: use TCG there."""
    want = os.environ.get('AZIMUT_VCAN_ACCEL', '').strip().lower()
    if want in ('kvm', 'tcg'):
        return want, 'AZIMUT_VCAN_ACCEL=' + want
    if want:
        raise HarnessError(f'AZIMUT_VCAN_ACCEL must be kvm or tcg, not {want!r}')
    if os.path.exists('/sys/module/kvm_pvm'):
        return 'tcg', 'kvm_pvm loaded (PVM cannot boot a stock kernel)'
    if not (os.path.exists('/sys/module/kvm_intel') or os.path.exists('/sys/module/kvm_amd')):
        return 'tcg', 'no kvm_intel/kvm_amd module'
    try:
        fd = os.open('/dev/kvm', os.O_RDWR | os.O_CLOEXEC)
        os.close(fd)
    except OSError as e:
        return 'tcg', f'/dev/kvm not usable ({e.strerror})'
    return 'kvm', 'kvm_intel/kvm_amd + usable /dev/kvm'


def sh_quote(b):
    """POSIX sh single-quoting of bytes (env values may be arbitrary bytes)."""
    return b"'" + b.replace(b"'", b"'\\''") + b"'"


def qemu_opt(path):
    """Escape a value for a QEMU -option (',' is the separator, ',,' a literal comma)."""
    return path.replace(',', ',,')


def write_control_files(ctl, cwd, argv, ip, token):
    """Put stage2.sh, params.sh and cmd.sh (command + environment) on the control share."""
    shutil.copyfile(os.path.join(HERE, 'stage2.sh'), os.path.join(ctl, 'stage2.sh'))
    ifaces = os.environ.get('AZIMUT_VCAN_IFACES', 'vcan0 vcan1').split()
    for i in ifaces:
        if not i.replace('_', '').replace('-', '').isalnum() or len(i) > 15:
            raise HarnessError(f'bad interface name in AZIMUT_VCAN_IFACES: {i!r}')
    txq = os.environ.get('AZIMUT_VCAN_TXQUEUELEN', '1000')
    if not txq.isdigit():
        raise HarnessError('AZIMUT_VCAN_TXQUEUELEN must be a number')
    params = {
        'VG_CWD': os.fsencode(cwd),
        'VG_MSIZE': str(MSIZE).encode(),
        'VG_IP': ip.encode(),
        'VG_IFACES': ' '.join(ifaces).encode(),
        'VG_TXQUEUELEN': txq.encode(),
        'VG_HOSTNAME': os.uname().nodename.encode(),
        'VG_VERBOSE': b'1' if verbose() else b'0',
        'VG_EOF_TOKEN': token.encode(),
    }
    with open(os.path.join(ctl, 'params.sh'), 'wb') as f:
        for k, v in params.items():
            f.write(k.encode() + b'=' + sh_quote(v) + b'\n')
    # cmd.sh runs under the host's /bin/sh inside the chroot. `env -i` gives the
    # command exactly the caller's environment (also names that are no valid
    # shell identifiers) and resolves the command with the caller's PATH.
    lines = [
        b'cd -- ' + sh_quote(os.fsencode(cwd)) + b' || exit 125',
        b'exec /usr/bin/env -i -- \\',
    ]
    for k, v in sorted(os.environb.items()):
        if b'=' in k or not k:
            continue
        lines.append(b'  ' + sh_quote(k + b'=' + v) + b' \\')
    args = [os.fsencode(a) for a in argv]
    if b'=' in args[0]:
        # env would take it for an assignment; let sh exec it instead.
        args = [b'/bin/sh', b'-c', b'exec "$@"', b'sh'] + args
    lines.append(b'  ' + b' '.join(sh_quote(a) for a in args))
    with open(os.path.join(ctl, 'cmd.sh'), 'wb') as f:
        f.write(b'\n'.join(lines) + b'\n')


class Pump(threading.Thread):
    """Copies a guest output FIFO to a host fd.

    The FIFO is opened O_RDWR so QEMU's open never blocks and we never see EOF;
    the thread stops once QEMU has exited and the FIFO is drained. If writing
    to the destination fails (e.g. the caller's pipe was closed), it keeps
    reading and discards: a FIFO nobody reads would block the guest forever.

    End-of-output handshake: virtio-serial writes return in the guest before
    QEMU has passed the data on (asynchronously with KVM's ioeventfd), so a
    guest that powers off right after the command could lose its last output.
    After the command, the guest writes `marker` on the port and waits until
    we create `ack_path` on the control share; we strip the marker.
    """

    def __init__(self, fifo_fd, dest_fd, marker, ack_path):
        super().__init__(daemon=True)
        self.fifo_fd, self.dest_fd = fifo_fd, dest_fd
        self.marker, self.ack_path = marker, ack_path
        self.stop = threading.Event()
        self.discard = False
        self.pending = b''  # a tail that might be the start of the marker

    def _write(self, data):
        while data and not self.discard:
            try:
                n = os.write(self.dest_fd, data)
                data = data[n:]
            except BlockingIOError:
                select.select([], [self.dest_fd], [], 1.0)
            except OSError:
                self.discard = True

    def _feed(self, data):
        data = self.pending + data
        self.pending = b''
        i = data.find(self.marker)
        if i >= 0:
            self._write(data[:i])
            data = data[i + len(self.marker) :]
            try:
                with open(self.ack_path, 'w'):
                    pass
            except OSError:
                pass
        # Hold back only a tail that is a proper prefix of the marker (it starts
        # with NUL, so in practice ordinary output is never delayed).
        for k in range(min(len(self.marker) - 1, len(data)), 0, -1):
            if self.marker.startswith(data[-k:]):
                self.pending = data[-k:]
                data = data[:-k]
                break
        self._write(data)

    def run(self):
        """Copy FIFO data to the destination until stopped and the FIFO is drained."""
        while True:
            r, _, _ = select.select([self.fifo_fd], [], [], 0.1)
            if r:
                try:
                    data = os.read(self.fifo_fd, 65536)
                except BlockingIOError:
                    continue
                self._feed(data)
            elif self.stop.is_set():
                self._write(self.pending)
                return


def set_pdeathsig():
    """preexec_fn: the child gets SIGTERM if we die, so QEMU never outlives us."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:
        pass


class Interrupted(Exception):
    """SIGINT/SIGTERM/SIGHUP arrived; signum is the signal number."""

    def __init__(self, signum):
        self.signum = signum


def tail(path, n=15):
    """The last n non-blank lines of a file, or [] if it cannot be read."""
    try:
        with open(path, 'rb') as f:
            lines = f.read().decode(errors='replace').splitlines()
        return [line for line in lines if line.strip()][-n:]
    except OSError:
        return []


def keep_log(cache, src, label):
    """Keep a failed run's console log (latest few) and return its path."""
    logs = os.path.join(cache, 'logs')
    os.makedirs(logs, exist_ok=True)
    dst = os.path.join(logs, f'{time.strftime("%Y%m%d-%H%M%S")}-{label}-{os.getpid()}.log')
    try:
        shutil.copyfile(src, dst)
    except OSError:
        return src
    old = sorted(os.listdir(logs))[:-10]
    for n in old:
        try:
            os.unlink(os.path.join(logs, n))
        except OSError:
            pass
    return dst


def clean_stale_run_dirs():
    """Remove run dirs left by harness processes that were SIGKILLed."""
    tmp = tempfile.gettempdir()
    try:
        names = os.listdir(tmp)
    except OSError:
        return
    for n in names:
        parts = n.split('-')
        if len(parts) < 4 or parts[0] != 'azimut' or parts[1] != 'vcan' or not parts[2].isdigit():
            continue
        try:
            os.kill(int(parts[2]), 0)
            continue  # owner alive
        except ProcessLookupError:
            pass
        except OSError:
            continue
        shutil.rmtree(os.path.join(tmp, n), ignore_errors=True)


def run_guest(args, argv):
    """Prepare host and cache, boot the guest, run argv there; return its status."""
    qemu, busybox, ip = ensure_host_tools()
    guest = ensure_guest(busybox)
    with open(os.path.join(guest, 'meta.json')) as f:
        meta = json.load(f)
    accel, why = detect_accel()
    vlog(f'accelerator: {accel} ({why}); kernel {meta["kver"]}')

    cwd = os.getcwd()  # physical path; mounted at the same path in the guest
    if cwd == '/':
        raise HarnessError('the working directory must not be / (it is shared read-write)')
    if not os.access(cwd, os.W_OK):
        raise HarnessError(f'the working directory {cwd} is not writable')

    clean_stale_run_dirs()

    def on_signal(signum, _frame):
        raise Interrupted(signum)

    # From here on INT/TERM/HUP raise Interrupted, so cleanup always runs.
    old_handlers = {
        s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    }
    run_dir = tempfile.mkdtemp(prefix=f'azimut-vcan-{os.getpid()}-')
    try:
        return _run_qemu(args, argv, run_dir, qemu, ip, guest, accel, why, cwd)
    finally:
        for s, h in old_handlers.items():
            signal.signal(s, h)
        shutil.rmtree(run_dir, ignore_errors=True)


def _run_qemu(args, argv, run_dir, qemu, ip, guest, accel, why, cwd):
    ctl = os.path.join(run_dir, 'ctl')
    os.mkdir(ctl)
    console_log = os.path.join(run_dir, 'console.log')
    qemu_log = os.path.join(run_dir, 'qemu.log')
    fifos = {}
    for name in ('stdout', 'stderr'):
        p = os.path.join(run_dir, name + '.fifo')
        os.mkfifo(p, 0o600)
        fifos[name] = (p, os.open(p, os.O_RDWR | os.O_NONBLOCK | os.O_CLOEXEC))
    token = os.urandom(8).hex()
    marker = f'\0vcan-guest-eof-{token}\0'.encode()
    write_control_files(ctl, cwd, argv, ip, token)

    # mitigations=off, cryptomgr.notests: a throw-away test VM; under TCG they
    # save ~1 s of boot (crypto self-tests alone take 0.6-0.8 s).
    cmdline = (
        'console=ttyS0 quiet loglevel=3 panic=-1 rdinit=/init mitigations=off '
        'i8042.noaux i8042.nokbd i8042.nopnp 8250.nr_uarts=1 random.trust_cpu=on '
        'tsc=reliable no_timer_check cryptomgr.notests'
    )
    if os.environ.get('AZIMUT_VCAN_APPEND'):  # extra kernel parameters, for debugging
        cmdline += ' ' + os.environ['AZIMUT_VCAN_APPEND']
    qargs = [
        qemu,
        '-nodefaults',
        '-no-user-config',
        '-display',
        'none',
        '-no-reboot',
        '-machine',
        'q35',
        '-m',
        str(args.memory),
        '-smp',
        str(args.cpus),
        '-nic',
        'none',
    ]
    if accel == 'kvm':
        qargs += ['-accel', 'kvm', '-cpu', 'host']
    else:
        # -cpu max: all TCG-emulated features (SSE4/AVX2...), which current
        # numpy & co. wheels expect; the default qemu64 model lacks them.
        qargs += ['-accel', 'tcg,thread=multi', '-cpu', 'max']
    qargs += [
        '-kernel',
        os.path.join(guest, 'kernel'),
        '-initrd',
        os.path.join(guest, 'initramfs.cpio'),
        '-append',
        cmdline,
        '-chardev',
        'file,id=con,path=' + qemu_opt(console_log),
        '-serial',
        'chardev:con',
        '-device',
        'virtio-serial-pci,id=vser',
        '-chardev',
        'file,id=gout,path=' + qemu_opt(fifos['stdout'][0]),
        '-device',
        'virtserialport,bus=vser.0,chardev=gout,name=azimut.stdout',
        '-chardev',
        'file,id=gerr,path=' + qemu_opt(fifos['stderr'][0]),
        '-device',
        'virtserialport,bus=vser.0,chardev=gerr,name=azimut.stderr',
        '-fsdev',
        'local,id=hostroot,path=/,readonly=on,security_model=none,multidevs=remap',
        '-device',
        'virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot',
        '-fsdev',
        f'local,id=cwd,path={qemu_opt(cwd)},security_model=none,multidevs=remap',
        '-device',
        'virtio-9p-pci,fsdev=cwd,mount_tag=cwd',
        '-fsdev',
        f'local,id=ctl,path={qemu_opt(ctl)},security_model=none',
        '-device',
        'virtio-9p-pci,fsdev=ctl,mount_tag=ctl',
        '-device',
        'virtio-rng-pci',
    ]
    # Backstop bound: even if this script is stopped or its timer fails, QEMU
    # (which may sit paused after an internal error) cannot run forever.
    # `timeout` also puts QEMU in its own process group, so Ctrl-C on the
    # terminal does not reach QEMU: we handle INT/TERM and stop it ourselves.
    hard_limit = int(args.timeout) + 60
    full = ['timeout', '--kill-after=10', str(hard_limit)] + qargs
    vlog('+ ' + ' '.join(full))

    proc = None
    pumps = []
    t_start = time.monotonic()  # --timeout counts from QEMU's start, not the one-time build
    try:
        with open(qemu_log, 'wb') as qlog:
            proc = subprocess.Popen(
                full, stdin=subprocess.DEVNULL, stdout=qlog, stderr=qlog, preexec_fn=set_pdeathsig
            )
        pumps = [
            Pump(fifos[n][1], fd, marker, os.path.join(ctl, 'eof.' + n))
            for n, fd in (('stdout', 1), ('stderr', 2))
        ]
        for p in pumps:
            p.start()
        deadline = t_start + args.timeout
        # A guest that does not even reach the command (e.g. a KVM that cannot
        # run it and hangs) is a harness failure, reported long before --timeout.
        boot_deadline = t_start + float(os.environ.get('AZIMUT_VCAN_BOOT_TIMEOUT', 180))
        started_path = os.path.join(ctl, 'started')
        timed_out = boot_hung = False
        while proc.poll() is None:
            now = time.monotonic()
            if now >= deadline:
                timed_out = True
            elif now >= boot_deadline and not os.path.exists(started_path):
                boot_hung = True
            if timed_out or boot_hung:
                stop_qemu(proc)
                break
            try:
                proc.wait(timeout=min(1.0, deadline - now))
            except subprocess.TimeoutExpired:
                pass
        for p in pumps:
            p.stop.set()
        for p in pumps:
            p.join(5)

        started = os.path.exists(started_path)
        if verbose():
            for line in tail(console_log, 200):
                msg('console| ' + line.rstrip())
        if boot_hung:
            log = keep_log(cache_root(), console_log, 'boothang')
            msg(
                'ERROR: the guest did not start the command within '
                f'{int(boot_deadline - t_start)} s (boot hung; accelerator {accel}: {why}); '
                f'QEMU killed (console log: {log})'
            )
            return EXIT_HARNESS
        if timed_out:
            where = (
                'while the command was running'
                if started
                else 'before the command started (boot hung?)'
            )
            log = keep_log(cache_root(), console_log, 'timeout')
            msg(
                f'ERROR: timed out after {int(args.timeout)} s {where}; '
                f'QEMU killed (console log: {log})'
            )
            return EXIT_TIMEOUT
        rc_path = os.path.join(ctl, 'rc')
        if os.path.exists(rc_path):
            with open(rc_path) as f:
                rc = int(f.read().strip() or EXIT_HARNESS)
            vlog(f'guest finished in {time.monotonic() - t_start:.1f} s total, exit status {rc}')
            return rc
        err_path = os.path.join(ctl, 'error')
        log = keep_log(cache_root(), console_log, 'fail')
        if os.path.exists(err_path):
            with open(err_path) as f:
                reason = f.read().strip()
            msg(f'ERROR: guest setup failed: {reason} (console log: {log})')
        else:
            qerr = [line for line in tail(qemu_log, 5) if line.strip()]
            cons = tail(console_log, 3)
            if proc.returncode != 0 and qerr:
                reason = f'QEMU exited with status {proc.returncode}: {qerr[-1].strip()}'
            else:
                last = cons[-1].strip() if cons else ''
                reason = (
                    f'guest stopped without reporting an exit status (last console line: {last!r})'
                )
            msg(f'ERROR: {reason} (console log: {log})')
        return EXIT_HARNESS
    except Interrupted as e:
        if proc is not None:
            stop_qemu(proc)
        msg(f'interrupted by signal {e.signum}; QEMU stopped')
        return 128 + e.signum
    finally:
        if proc is not None and proc.poll() is None:
            stop_qemu(proc)
        for p in pumps:
            p.stop.set()
        for _p, fd in fifos.values():
            try:
                os.close(fd)
            except OSError:
                pass


def stop_qemu(proc):
    """SIGTERM `timeout` (it forwards to QEMU), then SIGKILL the whole group."""
    try:
        proc.terminate()
        proc.wait(5)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # timeout made its own process group
        except OSError:
            proc.kill()
        proc.wait()
    except OSError:
        pass


def main(argv=None):
    """Command-line entry point; returns the exit status (see README.md)."""
    ap = argparse.ArgumentParser(
        prog='tools/vcan_guest/run',
        description='Run COMMAND in a QEMU guest with SocketCAN vcan0/vcan1 '
        '(cwd and environment as on the host).',
        usage='%(prog)s [--timeout SECONDS] [--memory MiB] [--cpus N] -- COMMAND [ARGS...]\n'
        '       %(prog)s --check',
    )
    ap.add_argument(
        '--timeout',
        type=float,
        default=float(os.environ.get('AZIMUT_VCAN_TIMEOUT', 1800)),
        help='kill the guest after this many seconds incl. boot (default 1800); exit 124',
    )
    ap.add_argument('--memory', type=int, default=2048, help='guest RAM in MiB (default 2048)')
    ap.add_argument('--cpus', type=int, default=2, help='guest vCPUs (default 2)')
    ap.add_argument(
        '--check', action='store_true', help='run the self test (tools/vcan_guest/selftest)'
    )
    ap.add_argument(
        '--prepare',
        action='store_true',
        help='only install host packages and build the cached guest kernel/initramfs',
    )
    ap.add_argument('command', nargs=argparse.REMAINDER)
    args = ap.parse_args(argv)

    cmd = args.command
    if cmd and cmd[0] == '--':
        cmd = cmd[1:]
    try:
        if args.check:
            os.execv(os.path.join(HERE, 'selftest'), [os.path.join(HERE, 'selftest')])
        if args.prepare:
            _q, busybox, _ip = ensure_host_tools()
            print(ensure_guest(busybox))
            return 0
        if not cmd:
            ap.error('no COMMAND given (use: run [options] -- COMMAND [ARGS...])')
        if args.timeout <= 0 or args.memory < 128 or args.cpus < 1:
            ap.error('bad --timeout/--memory/--cpus value')
        return run_guest(args, cmd)
    except HarnessError as e:
        msg(f'ERROR: {e}')
        return EXIT_HARNESS
    except (OSError, subprocess.SubprocessError, ValueError) as e:
        if verbose():
            import traceback

            traceback.print_exc()
        msg(f'ERROR: internal harness error: {type(e).__name__}: {e}')
        return EXIT_HARNESS
    except Interrupted as e:
        msg(f'interrupted by signal {e.signum}')
        return 128 + e.signum
    except KeyboardInterrupt:  # during the one-time preparation
        msg('interrupted')
        return 130


if __name__ == '__main__':
    sys.exit(main())
