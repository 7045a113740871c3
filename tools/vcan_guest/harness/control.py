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
The per-run control share: the files the guest reads to set itself up and run the command.

The host writes, into a fresh directory that QEMU exports as the 9p share `ctl`:

- `stage2.sh`: the guest-side setup (copied for every run, so editing it needs no
  rebuild of the initramfs);
- `params.sh`: `VG_*=value` settings for stage2.sh, each value shell-quoted;
- `cmd.sh`: `cd` to the caller's cwd, then `env -i` with exactly the caller's environment
  and the command, every word shell-quoted (values may hold quotes, newlines, any byte).

The guest answers on the same share (`started`, `rc`, `error`, see stage2.sh).
"""

import os
import shutil

from .common import HarnessError, TOOL_DIR, verbose

MSIZE = 512000  # 9p message size; virtio transport in 6.1 allows up to ~512 KiB


def sh_quote(b):
    """POSIX sh single-quoting of bytes (env values may be arbitrary bytes)."""
    return b"'" + b.replace(b"'", b"'\\''") + b"'"


def write_control_files(ctl, cwd, argv, ip, token):
    """Put stage2.sh, params.sh and cmd.sh (command + environment) on the control share."""
    shutil.copyfile(os.path.join(TOOL_DIR, 'stage2.sh'), os.path.join(ctl, 'stage2.sh'))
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
