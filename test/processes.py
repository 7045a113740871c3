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

"""A program under test in its own process: its output read as it comes, its exit checked."""

from __future__ import annotations

import os
import queue
import subprocess
import threading


class Watched:
    """
    Start a program; read what it prints (stdout and stderr) in a thread.

    Args:
        command: The command line.
        env: Extra environment (added to this process's; output unbuffered).

    """

    def __init__(self, command: list[str], env: dict[str, str] | None = None) -> None:
        self.process = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env={**os.environ, 'PYTHONUNBUFFERED': '1', **(env or {})},
        )
        self._lines: queue.Queue = queue.Queue()
        self.printed: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.process.stdout:
            self._lines.put(line)

    def said(self, words: str) -> bool:
        """Tell whether a line so far holds the words."""
        while not self._lines.empty():
            self.printed.append(self._lines.get())
        return any(words in line for line in self.printed)

    def running(self) -> bool:
        """Tell whether the program still runs."""
        return self.process.poll() is None

    def stop(self, signal_number: int, timeout_s: float = 120.0) -> int:
        """Send a signal; wait for the exit and the last of the output; return the status."""
        self.process.send_signal(signal_number)
        return self.wait(timeout_s)

    def wait(self, timeout_s: float = 120.0) -> int:
        """Wait for the exit and the last of the output; return the status."""
        status = self.process.wait(timeout=timeout_s)
        self._reader.join(timeout=10)
        self.said('')
        return status

    def kill(self) -> None:
        """Kill it if it still runs (a test's cleanup)."""
        if self.running():
            self.process.kill()
            self.process.wait()

    @property
    def text(self) -> str:
        """Give everything it printed so far."""
        self.said('')
        return ''.join(self.printed)
