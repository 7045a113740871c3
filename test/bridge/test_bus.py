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

"""BusLink: the link survives failures, backs off, and recovers; filters pass only ours."""

from azimut_force_guide.bridge.bus import BusLink, open_bus, protocol_filters
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.errors import BusError
import can
import pytest


class FlakyBus(can.BusABC):
    """A bus that fails while `down` is set (like an interface taken down)."""

    def __init__(self, state):
        self.flags = state
        self.sent = []
        super().__init__(channel='flaky')

    def _recv_internal(self, timeout):
        if self.flags['down']:
            raise can.CanOperationError('Network is down', error_code=100)
        return can.Message(arbitration_id=0x110, data=bytes(8)), False

    def send(self, msg, timeout=None):
        if self.flags['down']:
            raise can.CanOperationError('Network is down', error_code=100)
        self.sent.append(msg)


def test_link_goes_down_backs_off_and_recovers():
    state = {'down': False, 'opens': 0}
    events = []

    def factory():
        state['opens'] += 1
        if state['down']:
            raise BusError('cannot open: down')
        return FlakyBus(state)

    link = BusLink(
        factory, on_state=lambda s, why: events.append(s), min_backoff_s=0.01, max_backoff_s=0.02
    )
    assert link.recv(0.01) is not None and link.up
    state['down'] = True
    assert link.recv(0.01) is None and not link.up
    assert not link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    for _ in range(20):
        link.recv(0.01)
    assert not link.up
    opens_while_down = state['opens']
    state['down'] = False
    for _ in range(20):
        if link.recv(0.01) is not None:
            break
    assert link.up and link.reopen_count == 2
    assert events == [BusState.ACTIVE, BusState.DOWN, BusState.ACTIVE]
    assert 2 <= opens_while_down < 20  # retried, but with back-off, not every call
    assert link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    link.close()
    assert link.recv(0.01) is None


def test_filters_are_exact_11_bit_matches():
    assert protocol_filters([0x110, 0x001]) == [
        {'can_id': 0x110, 'can_mask': 0x7FF, 'extended': False},
        {'can_id': 0x001, 'can_mask': 0x7FF, 'extended': False},
    ]


def test_virtual_bus_passes_error_frames_to_the_bridge():
    bus = open_bus('virtual', 'errors', [0x110])
    sender = can.Bus(interface='virtual', channel='errors')
    try:
        sender.send(can.Message(arbitration_id=0x040, is_error_frame=True, data=bytes(8)))
        assert bus.recv(0.5).is_error_frame
    finally:
        bus.shutdown()
        sender.shutdown()


def test_open_bus_failure_is_a_bus_error():
    with pytest.raises(BusError, match='cannot open nosuchinterface bus'):
        open_bus('nosuchinterface', 'x', [0x110])
