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
Copying the guest's output to ours: one thread per stream (stdout, stderr).

QEMU writes each virtio-serial port to a host FIFO; a Pump copies one FIFO to a host fd,
strips the guest's end-of-output marker and acknowledges it on the control share.
"""

import os
import select
import threading


class Pump(threading.Thread):
    """
    Copies a guest output FIFO to a host fd.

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
            data = data[i + len(self.marker):]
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
