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
The e-stop latch of the bridge: ESTOP frames of any node latch it, a person releases it.

A latched ESTOP frame from any node on the bus latches the bridge; so does our own request
(``~/estop``), which we then repeat on the bus every ``estop_period_s`` until reset. A reset
is refused while some node still asserts its e-stop (a latched frame within
``estop_release_s`` of the request, on the bridge's steady clock).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from azimut_force_guide.protocol.messages import Estop, EstopReason

__all__ = ['EstopLatch', 'EstopState']


@dataclass(frozen=True)
class EstopState:
    """
    What the latch says.

    Attributes:
        latched: An e-stop holds.
        source_node_id: The node that latched it (None when released).
        reason: Its reason byte (None when released).
        ours: We latched it ourselves (our frames repeat).

    """

    latched: bool
    source_node_id: int | None
    reason: int | None
    ours: bool


_RELEASED = EstopState(False, None, None, False)


class EstopLatch:
    """
    Latched by ESTOP frames or our own request; released only by a reset nobody opposes.

    Args:
        node_id: Our source id in ESTOP frames.
        release_s: Quiet time (no latched frame from the bus) a reset needs, s.
        repeat_period_s: Our own ESTOP frame repeats this often while we hold it, s.

    """

    def __init__(self, node_id: int, release_s: float, repeat_period_s: float = 0.1) -> None:
        self._node_id = node_id
        self._release_s = release_s
        self._repeat_period_s = repeat_period_s
        self.state = _RELEASED
        self._seen_s = -math.inf  # the last latched frame from the bus came then, steady
        self._sent_s = -math.inf
        self._counter = 0
        self.frames_seen = 0

    @property
    def latched(self) -> bool:
        """Whether an e-stop holds."""
        return self.state.latched

    def on_frame(self, record: Estop, stamp_s: float) -> bool:
        """
        Take an ESTOP frame from the bus; return True when it latched a released latch.

        Args:
            record: The decoded frame.
            stamp_s: When the bridge read it, on the steady clock the quiet time runs on.

        """
        self.frames_seen += 1
        if not record.latched:
            return False
        self._seen_s = stamp_s
        if self.state.latched:
            return False
        self.state = EstopState(True, record.source_node_id, record.reason, False)
        return True

    def on_unreadable(self, data: bytes, stamp_s: float) -> bool:
        """
        Take an ESTOP frame the codec cannot read (a wrong length, a remote frame) as latched.

        Fail-safe: an e-stop is never lost to an odd frame; a person resets it as any other.
        Its source is its first byte if it has one, its reason unknown.

        Returns:
            True when it latched a released latch.

        """
        self.frames_seen += 1
        self._seen_s = stamp_s
        if self.state.latched:
            return False
        self.state = EstopState(True, data[0] if data else None, None, False)
        return True

    def trigger(self) -> None:
        """Latch an e-stop of our own (a software request); its frames are then due."""
        self.state = EstopState(True, self._node_id, EstopReason.SOFTWARE_REQUEST, True)
        self._sent_s = -math.inf

    def reset(self, now_s: float) -> tuple[bool, str, bool]:
        """
        Release the latch if nobody on the bus still asserts an e-stop.

        Args:
            now_s: The request's time on the steady clock (that of on_frame's stamp_s).

        Returns:
            (released, message, whether our release frame is due).

        """
        if not self.state.latched:
            return True, 'e-stop was not latched', False
        quiet_s = now_s - self._seen_s
        if quiet_s < self._release_s:
            return (
                False,
                f'node {self.state.source_node_id} still asserts the e-stop '
                f'(latched frame {quiet_s:.2f} s ago): release it there first',
                False,
            )
        ours = self.state.ours
        self.state = _RELEASED
        return True, 'e-stop released', ours

    def due(self, now_s: float) -> bool:
        """Tell whether our own latched ESTOP frame is due now (steady clock)."""
        return self.state.ours and now_s - self._sent_s >= self._repeat_period_s * 0.999

    def own_frame(self, now_s: float, latched: bool) -> Estop:
        """Make our next ESTOP frame (latched, or the release), counted and timed."""
        self._sent_s = now_s
        self._counter = (self._counter + 1) % 256
        return Estop(self._node_id, EstopReason.SOFTWARE_REQUEST, latched, self._counter)
