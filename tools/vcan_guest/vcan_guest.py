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
Run a command inside a small QEMU guest that has SocketCAN vcan0/vcan1.

The host kernel of our CI machines has no CAN support at all, so tests that
need real SocketCAN run in a throw-away guest booted from Debian's stock
kernel (CAN, vcan, 9p and overlayfs are modules there). The guest sees the
host's root filesystem read-only (with a tmpfs overlay on top) and the
caller's working directory read-write, runs the command as root with the
caller's environment and reports its exit status.

This file is only the entry script (tools/vcan_guest/run execs it with the
system python3 in isolated mode); the harness is the package `harness/`
beside it, one module per job (see harness/__init__.py and README.md).
Only the python3 standard library is used.
"""

import os
import sys

# `python3 -I` does not put the script's directory on sys.path: put it first
# ourselves (resolving symlinks), so `harness` is always the package beside this
# file. Write no bytecode next to the sources (-I ignores PYTHONDONTWRITEBYTECODE).
sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
sys.dont_write_bytecode = True

from harness.cli import main  # noqa: E402

if __name__ == '__main__':
    sys.exit(main())
