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
Host side of the vcan QEMU guest (tools/vcan_guest), one module per job.

Entry point: `tools/vcan_guest/run`, which execs the system python3 in isolated mode on
`vcan_guest.py`; that script puts this package's parent directory on sys.path and calls
`cli.main`. Only the python3 standard library is used.

Modules, in the order a run uses them:

- `common`: exit statuses, the harness's error type, `vcan_guest: ...` messages,
  running helper commands.
- `cli`: the command line (options, `--check`, `--prepare`) and the mapping of
  failures to exit statuses.
- `host_tools`: QEMU, a static busybox and iproute2 on the host; installs them with apt.
- `elf`: reading ELF64 files (is a binary static, the bytes of one section).
- `kernel`: the guest kernel: which Debian package, vmlinux out of the bzImage, the
  modules the guest needs and their dependency closure.
- `initramfs`: the 'newc' cpio writer and the initramfs layout.
- `cache`: the cached build of kernel + initramfs (hash, lock, atomic rename).
- `control`: the per-run control share (stage2.sh, params.sh, cmd.sh with the command
  and the caller's environment, shell-quoted).
- `qemu`: choosing the accelerator, the kernel and QEMU command lines, stopping QEMU.
- `pump`: copying the guest's stdout/stderr FIFOs to ours, with the end-of-output
  handshake.
- `runner`: one run: run dir, signals, QEMU under `timeout`, boot and run deadlines,
  the exit status, logs of failed runs.
"""
