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

"""Helpers the tests share: fixture paths, logs as python-can messages, a clock to drive."""

from __future__ import annotations

from pathlib import Path

from azimut_force_guide import ros_domain
from azimut_force_guide.protocol.candump import as_can_message, read_candump

ROOT = Path(__file__).resolve().parents[1]  # the package's source tree
FIXTURES = ROOT / 'test' / 'fixtures'


def log_messages(name: str, time_scale: float = 1.0, start_s: float | None = None) -> list:
    """
    Read a fixture log as can.Message objects, timestamps stretched by time_scale.

    Args:
        name: File name under test/fixtures.
        time_scale: Slow motion factor (2.0 = half speed).
        start_s: New time of the first frame (default: unchanged).

    """
    frames = list(read_candump(FIXTURES / name))
    origin = frames[0].timestamp_s
    shift = start_s if start_s is not None else origin
    return [as_can_message(f, shift + (f.timestamp_s - origin) * time_scale) for f in frames]


class FakeClock:
    """
    A steady clock that moves only when a test says so (inject it where time.monotonic was).

    Args:
        start_s: The time it reads at first.

    """

    def __init__(self, start_s: float = 1000.0) -> None:
        self.now_s = start_s

    def __call__(self) -> float:
        return self.now_s

    def advance(self, seconds: float) -> float:
        """Move on by seconds; return the new time."""
        self.now_s += seconds
        return self.now_s


# What a starved process may stop the robot for: its input's or its own timing, never the
# samples' values (the guide's timing faults, the bridge's command timeout and stale-command
# stops). A real-time test on a busy machine accepts a stop only with one of these in the log.
TIMING_CAUSES = ('stale input', 'sample rate', 'samples lost', 'no command for', 'stale_sample')


def stop_spinning(executor, spinner, timeout_s: float = 120.0) -> None:
    """
    Stop an executor and wait for its spin thread, before the caller destroys the nodes.

    Destroying a node that a spin thread is still waiting on kills that thread (InvalidHandle);
    in the emulated guest an executor takes seconds to notice its shutdown, so it is waited for.
    """
    executor.shutdown(timeout_sec=timeout_s)
    spinner.join(timeout_s)


def another_private_domain(offset: int) -> str:
    """
    Give a DDS domain for a test's own processes: neither the session's nor the shell's.

    The session's nodes (force_guide, can_bridge, made by other tests) would share their
    names on the session's domain; offset sets tests apart from each other.
    """
    return str(ros_domain.another_private_domain(offset))
